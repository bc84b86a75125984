// The additions of the contact driver's batches (forces/contact_forces.hpp, batched_contact_forces) four lanes at a
// time in AVX2, for particle arrays of contiguous vec3 (core/detail/avx2_vec3.hpp): the forces and torques, the
// first particle's held in registers while its pairs pass (detail/held_sums.hpp), and the dissipative sums of
// forces/midpoint_work.hpp (dissipative_contact_terms::add_pair), each particle vector one 256-bit access, with the
// first particle's energy terms; the energy sums and the count stay scalar, in a pass of their own after the forces
// (the batch's laws store no rolling energy, whose sum keeps its +0). The sums are the scalar additions', in their
// order: a sum in memory is x less the load (the load's signs flipped to add it), whose lane beyond the vector is
// +0. The moments of the tangential forces, n x F_t, are taken on four lanes' rows with Eigen's cross product's
// operations. Cost: O(pairs), about 10 loads and 10 stores per pair with the dissipative sums, where the scalar
// additions do some 60.
#pragma once

#include <cstddef>
#include <cstdint>

#include "agglo/core/detail/avx2_vec3.hpp"
#include "agglo/forces/detail/contact_batch.hpp"
#include "agglo/forces/midpoint_work.hpp"

namespace agglo::detail {

#if AGGLO_DETAIL_AVX2_VEC3

// The loads of lanes [0, b.size) of the evaluated batch added to f and torque (contiguous vec3 of `particles`), to
// `dissipative` unless null, and to `energy` and `contacts`, lane by lane in order. Spring: the law has a tangential
// spring, whose energy change is booked.
template <bool Spring, class Energy>
[[gnu::target("avx2")]] void add_contact_rows_avx2(const contact_batch& b, double* f, double* torque,
                                                   std::size_t particles, dissipative_contact_terms* dissipative,
                                                   Energy& energy, std::size_t& contacts) {
    using C = contact_batch;
    if (b.size == 0) return;
    held_vec3_sums held(f, torque, particles, b.first[0]);
    for (std::size_t l0 = 0; l0 < b.size; l0 += 4) {
        // A batch holds contact_batch_size (a multiple of 4) lanes, so the last group's rows exist; lanes past
        // b.size are not used.
        const std::size_t count = b.size - l0 < 4 ? b.size - l0 : 4;
        __m256d force[4], torque_i[4], torque_j[4];
        load_columns(b.v[C::force_x] + l0, b.v[C::force_y] + l0, b.v[C::force_z] + l0, force);
        load_columns(b.v[C::torque_i_x] + l0, b.v[C::torque_i_y] + l0, b.v[C::torque_i_z] + l0, torque_i);
        load_columns(b.v[C::torque_j_x] + l0, b.v[C::torque_j_y] + l0, b.v[C::torque_j_z] + l0, torque_j);
        __m256d tangential[4], damping[4], moment_i[4], moment_j[4], rolling_i[4], rolling_j[4];
        if (dissipative != nullptr) {
            const __m256d n0 = _mm256_loadu_pd(b.v[C::normal_x] + l0), n1 = _mm256_loadu_pd(b.v[C::normal_y] + l0),
                          n2 = _mm256_loadu_pd(b.v[C::normal_z] + l0);
            const __m256d t0 = _mm256_loadu_pd(b.v[C::tangential_x] + l0),
                          t1 = _mm256_loadu_pd(b.v[C::tangential_y] + l0),
                          t2 = _mm256_loadu_pd(b.v[C::tangential_z] + l0);
            const __m256d m0 = _mm256_sub_pd(_mm256_mul_pd(n1, t2), _mm256_mul_pd(n2, t1));
            const __m256d m1 = _mm256_sub_pd(_mm256_mul_pd(n2, t0), _mm256_mul_pd(n0, t2));
            const __m256d m2 = _mm256_sub_pd(_mm256_mul_pd(n0, t1), _mm256_mul_pd(n1, t0));
            const __m256d lever_i = _mm256_loadu_pd(b.v[C::lever_i] + l0),
                          lever_j = _mm256_loadu_pd(b.v[C::lever_j] + l0);
            columns_of(_mm256_mul_pd(lever_i, m0), _mm256_mul_pd(lever_i, m1), _mm256_mul_pd(lever_i, m2), moment_i);
            columns_of(_mm256_mul_pd(lever_j, m0), _mm256_mul_pd(lever_j, m1), _mm256_mul_pd(lever_j, m2), moment_j);
            columns_of(t0, t1, t2, tangential);
            load_columns(b.v[C::damping_force_x] + l0, b.v[C::damping_force_y] + l0, b.v[C::damping_force_z] + l0,
                         damping);
            load_columns(b.v[C::rolling_i_x] + l0, b.v[C::rolling_i_y] + l0, b.v[C::rolling_i_z] + l0, rolling_i);
            load_columns(b.v[C::rolling_j_x] + l0, b.v[C::rolling_j_y] + l0, b.v[C::rolling_j_z] + l0, rolling_j);
        }
        for (std::size_t q = 0; q < count; ++q) {
            const std::size_t l = l0 + q;
            const std::size_t i = b.first[l], j = b.second[l];
            held.hold(i);
            held.add(force[q], torque_i[q]);
            subtract_from_vec3(f, j, particles, force[q]);
            add_to_vec3(torque, j, particles, torque_j[q]);
            if (dissipative != nullptr) {
                dissipative_contact_terms& d = *dissipative;
                d.acted[i] = d.acted[j] = 1;
                const bool sliding = b.v[C::sliding][l] != 0.0;
                double* const sum_force = (sliding ? d.slip_force : d.damping_force).data()->data();
                double* const sum_torque = (sliding ? d.slip_torque : d.damping_torque).data()->data();
                double* const damping_force = d.damping_force.data()->data();
                double* const rolling_torque = d.rolling_torque.data()->data();
                add_to_vec3(sum_force, i, particles, tangential[q]);
                subtract_from_vec3(sum_force, j, particles, tangential[q]);
                subtract_from_vec3(sum_torque, i, particles, moment_i[q]);
                subtract_from_vec3(sum_torque, j, particles, moment_j[q]);
                add_to_vec3(damping_force, i, particles, damping[q]);
                subtract_from_vec3(damping_force, j, particles, damping[q]);
                contact_energy_terms& e = d.energy[i];
                const double change =
                    Spring ? b.v[C::spring_energy][l] - b.v[C::spring_energy_before][l] : 0.0;
                (sliding ? e.slip_spring_change : e.damping_spring_change) += change;
                e.normal_elastic += b.v[C::normal_energy][l];
                e.tangential_elastic += b.v[C::spring_energy][l];
                add_to_vec3(rolling_torque, i, particles, rolling_i[q]);
                add_to_vec3(rolling_torque, j, particles, rolling_j[q]);
            }
        }
    }
    held.store();
    // The energy sums lane by lane, in registers: inside the loop above they went through memory, which the
    // stores to the particle arrays might alias, each waiting for the last.
    double normal = energy.normal_elastic, tangential = energy.tangential_elastic, damping = energy.damping_loss,
           friction = energy.friction_loss, rolling = energy.rolling_loss;
    for (std::size_t l = 0; l < b.size; ++l) {
        normal += b.v[C::normal_energy][l];
        tangential += b.v[C::spring_energy][l];
        damping += b.v[C::damping_loss][l];
        friction += b.v[C::friction_loss][l];
        rolling += b.v[C::rolling_loss][l];
    }
    energy.normal_elastic = normal;
    energy.tangential_elastic = tangential;
    energy.damping_loss = damping;
    energy.friction_loss = friction;
    energy.rolling_loss = rolling;
    contacts += b.size;
}

#endif

}  // namespace agglo::detail
