#include <catch2/catch.hpp>

#include <agglo/microstructure/stochastic_agglomerate.hpp>
#include <agglo/app/model_io/agglomerate_files.hpp>

#include <filesystem>
#include <string>

namespace fs = std::filesystem;

namespace {

// A folder of its own for each test case, emptied first.
fs::path scratch(const std::string& name) {
    const fs::path dir = fs::temp_directory_path() / ("agglo_files_test_" + name);
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

fs::path write(const fs::path& dir, const std::string& name, const std::string& text) {
    agglo::io::write_file_atomically(dir / name, text);
    return dir / name;
}

// What a reader throws for `load`, or "" when it reads the file.
template <class Load>
std::string error_of(Load&& load) {
    try {
        (void)load();
    } catch (const agglo::error& e) {
        return e.what();
    }
    return "";
}

// Three spheres of radius 1 mm in a row, 0.1 mm apart, and one 18 mm beyond (lines 2 to 5 of the file).
const std::string four_particles = "x,y,z,radius\n0,0,0,1e-3\n2.1e-3,0,0,1e-3\n4.2e-3,0,0,1e-3\n24.2e-3,0,0,1e-3\n";

}  // namespace

TEST_CASE("bonds.csv names its gap column for what it is and writes the centre distance, both headers read") {
    const fs::path dir = scratch("columns");
    agglo::agglomerate_params p;
    p.agglomerate_radius = 1.5e-3;
    const auto agg = agglo::generate_agglomerate(p, 3);
    agglo::io::save_particles_csv(dir / "particles.csv", agg.spheres);
    agglo::io::save_bonds_csv(dir / "bonds.csv", agg.spheres, agg.bonds);
    const auto table = agglo::io::csv_table::load(dir / "bonds.csv");
    CHECK(table.columns() == std::vector<std::string>{"i", "j", "radius", "gap", "centre_distance", "volume"});
    const auto gap = table.column("gap"), distance = table.column("centre_distance");
    for (std::size_t k = 0; k < agg.bonds.size(); ++k) {
        const auto& b = agg.bonds.bonds[k];
        CHECK(gap[k] == b.gap);
        CHECK(distance[k] == Approx(b.gap + agg.spheres.radii[b.i] + agg.spheres.radii[b.j]).epsilon(1e-12));
    }
    const auto spheres = agglo::io::load_particles_csv(dir / "particles.csv");
    CHECK(agglo::io::load_bonds_csv(dir / "bonds.csv", spheres).size() == agg.bonds.size());
    // A file of the earlier format, with the gap under the name length.
    const auto old = agglo::io::load_bonds_csv(write(dir, "old.csv", "i,j,radius,length,volume\n0,1,1e-4,1e-4,0\n"),
                                               agglo::io::load_particles_csv(write(dir, "p.csv", four_particles)));
    REQUIRE(old.size() == 1);
    CHECK(old.bonds[0].gap == Approx(1e-4));
    fs::remove_all(dir);
}

TEST_CASE("bonds.csv: a bond listed twice, a gap no calibration makes and a fractional index are refused by line") {
    const fs::path dir = scratch("bonds");
    const auto spheres = agglo::io::load_particles_csv(write(dir, "particles.csv", four_particles));
    const auto load = [&](const std::string& text) {
        const fs::path file = write(dir, "bonds.csv", text);
        return error_of([&] { return agglo::io::load_bonds_csv(file, spheres); });
    };
    CHECK(load("i,j,radius\n0,1,1e-4\n1,2,1e-4\n0,2,1e-4\n").empty());

    const std::string twice = load("i,j,radius\n0,1,1e-4\n# the same bond, the other way round\n1,0,1e-4\n");
    CHECK_THAT(twice, Catch::Contains("bonds.csv:4: bond 0-1 is listed twice (first at"));
    CHECK_THAT(twice, Catch::Contains("bonds.csv:2)"));

    // 2 and 3 are 18 mm apart, more than 5 x 1 mm; 0 and 2 (2.2 mm) are far, but within it.
    const std::string far = load("i,j,radius\n0,1,1e-4\n2,3,1e-4\n");
    CHECK_THAT(far, Catch::Contains("bonds.csv:3: bond 2-3 spans a surface gap of 0.018 m"));
    CHECK_THAT(far, Catch::Contains("more than 5 times the larger radius"));

    CHECK_THAT(load("i,j,radius\n0.5,1,1e-4\n"), Catch::Contains("bonds.csv:2: column 'i': particle index 0.5 is not an integer"));
    CHECK_THAT(load("i,j,radius\n0,7,1e-4\n"), Catch::Contains("bonds.csv:2: column 'j': particle index 7 out of range [0, 4)"));
    CHECK_THAT(load("i,j,radius\n1,1,1e-4\n"), Catch::Contains("two different particles"));
    fs::remove_all(dir);
}

TEST_CASE("particles.csv: overlapping or coincident particles are refused naming both, small overlaps are measured") {
    const fs::path dir = scratch("particles");
    const auto load = [&](const std::string& text) {
        const fs::path file = write(dir, "particles.csv", text);
        return error_of([&] { return agglo::io::load_particles_csv(file); });
    };
    // 0 and 2 overlap by 1.5 radii of the smaller (0.5 mm), 0 and 1 not at all.
    const std::string overlap = load("x,y,z,radius\n0,0,0,1e-3\n5e-3,0,0,1e-3\n0.75e-3,0,0,0.5e-3\n");
    CHECK_THAT(overlap, Catch::Contains("particles.csv:2 and "));
    CHECK_THAT(overlap, Catch::Contains("particles.csv:4: particles 0 and 2 overlap by 0.00075 m, 1.5 of the smaller "
                                        "radius (at most 0.05"));
    CHECK_THAT(load("x,y,z,radius\n1,2,3,1e-3\n1,2,3,1e-3\n1,2,3,1e-3\n"),
               Catch::Contains("particles 0 and 1 are at the same point"));

    // 1 % of the radius is a packing: read, and its overlap measured as the force-biased algorithm reports it.
    REQUIRE(load("x,y,z,radius\n0,0,0,1e-3\n1.99e-3,0,0,1e-3\n4.2e-3,0,0,1e-3\n").empty());
    const auto overlaps = agglo::io::measure_overlaps(agglo::io::load_particles_csv(dir / "particles.csv"));
    CHECK(overlaps.overlapping_pairs == 1);
    CHECK(overlaps.max_overlap_rel == Approx(0.01));
    CHECK(overlaps.mean_overlap_rel == Approx(0.01));
    fs::remove_all(dir);
}
