// k-d tree radius search over any PointSet (so also any SphereSet), built on nanoflann (Blanco & Rai 2014,
// https://github.com/jlblancoc/nanoflann; this is the one place agglo calls it, written against the 1.4 API that
// Debian ships, NANOFLANN_VERSION 0x142). The points are read through agglo::sphere_access, not copied.
// Cost: O(N log N) to build; a radius query costs O(log N + k) for k points found.
//
// nanoflann's index keeps a reference to its dataset adaptor, so both live on the heap and the tree stays movable.
// The tree reads the points when built: rebuild it after the points move.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <nanoflann.hpp>

#include "agglo/core/concepts.hpp"
#include "agglo/core/error.hpp"
#include "agglo/core/vec.hpp"

namespace agglo {

namespace detail {

// nanoflann's dataset hooks over a PointSet.
template <PointSet Points>
struct kdtree_points {
    const Points* points;

    [[nodiscard]] std::size_t kdtree_get_point_count() const { return sphere_count(*points); }
    [[nodiscard]] double kdtree_get_pt(std::size_t i, std::size_t dim) const {
        return sphere_position(*points, i)[static_cast<Eigen::Index>(dim)];
    }
    template <class BoundingBox>
    bool kdtree_get_bbox(BoundingBox&) const {
        return false;  // let nanoflann compute it
    }
};

// A nanoflann result set that hands every point found to a callable instead of storing it.
template <class Visit>
struct kdtree_visitor {
    double squared_radius;
    Visit* visit;
    std::size_t found = 0;

    [[nodiscard]] double worstDist() const noexcept { return squared_radius; }
    [[nodiscard]] bool full() const noexcept { return true; }
    [[nodiscard]] std::size_t size() const noexcept { return found; }
    bool addPoint(double squared_distance, std::uint32_t index) {
        ++found;
        (*visit)(static_cast<std::size_t>(index), squared_distance);
        return true;
    }
};

}  // namespace detail

template <PointSet Points>
class kdtree {
    using adaptor = detail::kdtree_points<Points>;
    using index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, adaptor>, adaptor, 3,
                                                      std::uint32_t>;

public:
    // leaf_size: points per leaf; 10 to 20 suits radius queries that find a few tens of points.
    explicit kdtree(const Points& points, std::size_t leaf_size = 16)
        : adaptor_(std::make_unique<adaptor>(adaptor{&points})) {
        if (leaf_size == 0) throw invalid_parameter("leaf_size", 0.0, "[1, inf)");
        if (sphere_count(points) >= std::numeric_limits<std::uint32_t>::max())
            throw invalid_parameter("point_count", static_cast<double>(sphere_count(points)), "[0, 4294967295)");
        for (std::size_t i = 0; i < sphere_count(points); ++i)
            if (!sphere_position(points, i).allFinite())
                throw invalid_parameter("position", "point " + std::to_string(i) + " is not finite");
        index_ = std::make_unique<index>(3, *adaptor_, nanoflann::KDTreeSingleIndexAdaptorParams(leaf_size));
    }

    [[nodiscard]] std::size_t size() const { return adaptor_->kdtree_get_point_count(); }

    // Calls visit(j, squared_distance) for every point j with |x_j - centre| <= radius (m; the ball is closed), in
    // the tree's order (deterministic for a given point set). Returns the number of points visited.
    template <class Visit>
    std::size_t for_each_within(const vec3& centre, double radius, Visit&& visit) const {
        require_non_negative("radius", radius);
        if (!centre.allFinite()) throw invalid_parameter("centre", "query centre is not finite");
        // nanoflann keeps points strictly closer than its bound; the next double up closes the ball.
        const double bound = std::nextafter(radius * radius, std::numeric_limits<double>::infinity());
        detail::kdtree_visitor<std::remove_reference_t<Visit>> result{bound, &visit};
        const double query[3] = {centre.x(), centre.y(), centre.z()};
        index_->findNeighbors(result, query, nanoflann::SearchParams());
        return result.found;
    }

    // The points within `radius` of `centre` as (index, squared distance), sorted by index.
    [[nodiscard]] std::vector<std::pair<std::size_t, double>> radius_search(const vec3& centre, double radius) const {
        std::vector<std::pair<std::size_t, double>> found;
        for_each_within(centre, radius, [&](std::size_t j, double d2) { found.emplace_back(j, d2); });
        std::sort(found.begin(), found.end());
        return found;
    }

private:
    std::unique_ptr<adaptor> adaptor_;
    std::unique_ptr<index> index_;
};

}  // namespace agglo
