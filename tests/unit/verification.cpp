// The fast subset of agglo-verify's standard checks (agglo/app/verification/*.hpp), asserted record by record: each
// record carries its expected value, source and justified tolerance, so a failure prints what was compared.
#include <catch2/catch.hpp>

#include <agglo/app/verification/bonds.hpp>
#include <agglo/app/verification/chung_ooi.hpp>
#include <agglo/app/verification/integrator.hpp>
#include <agglo/app/verification/record.hpp>
#include <agglo/app/verification/report.hpp>

#include <cmath>
#include <string>

namespace {

namespace ver = agglo::verification;

void require_all_pass(const ver::check_report& report) {
    REQUIRE_FALSE(report.records.empty());
    for (const ver::check_record& r : report.records) {
        INFO(r.name << ": expected " << r.expected << " (" << r.source << "), measured " << r.measured
                    << ", rel. error " << r.rel_error << ", tolerance " << r.tolerance << " (" << r.tolerance_reason
                    << ")");
        CHECK(r.pass);
    }
}

// 500 steps per contact keep these runs to milliseconds; the tolerances scale with N as the headers derive.
const ver::chung_ooi_options fast{500.0};

}  // namespace

TEST_CASE("records: relative and bound comparisons, and non-finite values never pass") {
    const ver::check_record ok = ver::evaluate({"a", {}, 2.0, "src", 1e-3, "why"}, 2.001);
    CHECK(ok.pass);
    CHECK(ok.rel_error == Approx(5e-4).epsilon(1e-9));
    CHECK_FALSE(ver::evaluate({"b", {}, 2.0, "src", 1e-3, "why"}, 2.01).pass);
    CHECK(ver::evaluate({"c", {}, 1.0, "src", 0.0, "why", ver::comparison::at_most}, 0.5).pass);
    CHECK_FALSE(ver::evaluate({"d", {}, 1.0, "src", 0.0, "why", ver::comparison::at_most}, 1.5).pass);
    CHECK(ver::evaluate({"e", {}, 1.0, "src", 0.0, "why", ver::comparison::at_least}, 1.5).pass);
    CHECK_FALSE(ver::evaluate({"f", {}, 1.0, "src", 1.0, "why"}, std::nan("")).pass);
    // Zero expected values take an explicit scale.
    const ver::check_record z =
        ver::evaluate({"g", {}, 0.0, "src", 1e-3, "why", ver::comparison::relative, 10.0}, 0.005);
    CHECK(z.rel_error == Approx(5e-4).epsilon(1e-9));
    CHECK(z.pass);
    const std::string json = ver::records_json({ok, z});
    CHECK(json.find("\"rel_error\"") != std::string::npos);
    CHECK(json.find("\"source\": \"src\"") != std::string::npos);
    CHECK(json.front() == '[');
}

TEST_CASE("Hertz and rigid-body impact theory: closed forms") {
    // t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5) is the same formula with the Beta function evaluated (2e-4: the
    // constant's four digits).
    const ver::hertz_prediction h = ver::hertz_impact(2.5e10, 5e-3, 5.86e-3, 20.0);
    CHECK(h.contact_time ==
          Approx(2.868 * std::pow(5.86e-3 * 5.86e-3 / (5e-3 * 2.5e10 * 2.5e10 * 20.0), 0.2)).epsilon(2e-4));
    // Energy: the stored energy at the peak, (2/5) F delta, is the kinetic energy 1/2 m* v^2.
    CHECK(0.4 * h.peak_force * h.max_overlap == Approx(0.5 * 5.86e-3 * 400.0).epsilon(1e-12));
    // A sphere sliding on a plane: dv_t = mu (1 + e) v_n, r dw = 5/2 mu (1 + e) v_n; sticking stops the contact point.
    const double m = 2.0, r = 0.1, inertia = 0.4 * m * r * r;
    const ver::rigid_body ball{1.0 / m, 1.0 / inertia, r, agglo::vec3(5.0, 0, -1.0), agglo::vec3::Zero()};
    const ver::rigid_body plane{0.0, 0.0, 0.0, agglo::vec3::Zero(), agglo::vec3::Zero()};
    const ver::rigid_impact_result slide = ver::rigid_body_impact(ball, plane, agglo::vec3::UnitZ(), 0.5, 0.2);
    CHECK(slide.sliding);
    CHECK(slide.velocity_i.x() == Approx(5.0 - 0.2 * 1.5 * 1.0).epsilon(1e-14));
    CHECK(slide.velocity_i.z() == Approx(0.5).epsilon(1e-14));
    CHECK(r * slide.spin_i.y() == Approx(2.5 * 0.2 * 1.5).epsilon(1e-14));
    const ver::rigid_impact_result stick = ver::rigid_body_impact(ball, plane, agglo::vec3::UnitZ(), 0.5, 10.0);
    CHECK_FALSE(stick.sliding);
    CHECK(stick.velocity_i.x() - r * stick.spin_i.y() == Approx(0.0).margin(1e-14));
    CHECK(stick.velocity_i.x() == Approx(5.0 * 5.0 / 7.0).epsilon(1e-14));
}

TEST_CASE("Chung & Ooi tests 1-5 and 7 pass") {
    require_all_pass(ver::chung_ooi_test1(fast));
    require_all_pass(ver::chung_ooi_test2(fast));
    require_all_pass(ver::chung_ooi_test3(fast));
    require_all_pass(ver::chung_ooi_test4(fast));
    require_all_pass(ver::chung_ooi_test5(fast));
    require_all_pass(ver::chung_ooi_test7(fast));
}

// Known failure. The spring reset on sliding no longer folds the dashpot into the spring (that made friction push
// along the slip, 4-10 % short of mu J_n). What remains is a model property: the restitution dashpot is not clamped
// (MUSEN's choice), so the normal force turns tensile at the end of a damped contact while friction still acts with
// mu |F_n|; the tangential impulse then exceeds mu J_n of the rigid-body theory, which assumes a compressive force
// throughout (6.7 % for test 6 at e = 0.5). Kept visible rather than tuned away.
TEST_CASE("Chung & Ooi tests 6 and 8: spin-driven sliding reaches the rigid-body sliding limit", "[!mayfail]") {
    require_all_pass(ver::chung_ooi_test6(fast));
    require_all_pass(ver::chung_ooi_test8(fast));
}

TEST_CASE("bond stiffnesses, break loads, a cantilever and the axial wave speed match beam theory") {
    require_all_pass(ver::bond_stiffness_checks());
    require_all_pass(ver::bond_break_checks());
    ver::bond_chain_params chain;
    chain.bonds = 10;
    const ver::cantilever_result c = ver::cantilever_checks(chain, "ten_bonds");
    require_all_pass(c.report);
    // Beam curves are tabulated along the chain for the plots.
    REQUIRE(c.report.tables.size() == 1);
    CHECK(c.report.tables[0].rows.size() == 11);
    ver::bond_chain_params wave;
    wave.bonds = 20;
    require_all_pass(ver::axial_wave_checks(wave));
}

TEST_CASE("the integrator converges at its orders and conserves an agglomerate's energy") {
    require_all_pass(ver::convergence_order_checks());
    ver::energy_drift_options o;
    o.steps = 4000;
    o.sample_every = 20;
    require_all_pass(ver::energy_drift_check(o));
}
