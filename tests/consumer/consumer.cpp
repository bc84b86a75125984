// A user's program: includes the umbrella header and the I/O layer and checks one result, so a broken package
// fails loudly.
#include <agglo/agglo.hpp>
#include <agglo/io/json.hpp>

#include <cstdio>

int main() {
    agglo::sphere_packing spheres;
    spheres.push_back(agglo::vec3(0.0, 0.0, 0.0), 1.0);
    const double v = spheres.total_volume();
    if (v < 4.18 || v > 4.19) return 1;
    agglo::io::json_object summary;
    summary.add("volume", v);
    std::printf("agglo %d.%d.%d consumer ok\n%s\n", agglo::version_major, agglo::version_minor, agglo::version_patch,
                summary.str().c_str());
    return 0;
}
