// diagnose_written(): the diagnosis of a surface as its file holds it and as a checker that joins
// vertices by exact coordinates (../shared/tools/meshstats.py) reads it, self-intersections counted.
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include <unistd.h>

#include "engine/io/read.h"
#include "engine/io/write.h"
#include "engine/repair/weld.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "fixtures.h"

using namespace engine;

TEST_CASE("diagnose_written: two cubes touching along an edge are non-manifold by position", "[repair][written]")
{
    IndexedSoup s = fixtures::cube_surface();
    fixtures::append_part(s, fixtures::cube_surface({1, 1, 0}), 0, ""); // shares x = y = 1, own vertices
    const Diagnosis by_index = diagnose(s);
    CHECK(by_index.topologically_clean());
    CHECK(by_index.shells == 2);
    const Diagnosis d = diagnose_written(s);
    CHECK(d.nonmanifold_edges == 1);
    CHECK(d.boundary_edges == 0);
    CHECK(d.shells == 1);
    CHECK(d.vertices == 14);
    CHECK_FALSE(d.clean());
    // The edge is named by the lowest-numbered vertices at its ends (the first cube's).
    const ElementSet* nm = d.report.find_flagged("nonmanifold_edge");
    REQUIRE(nm);
    REQUIRE(nm->ids.size() == 2);
    for (const auto v : nm->ids) {
        CHECK(v < 8);
        CHECK(s.positions[v].x == 1.0);
        CHECK(s.positions[v].y == 1.0);
    }
}

TEST_CASE("diagnose_written: float32 rounding joins vertices that differ in double", "[repair][written]")
{
    IndexedSoup s = fixtures::cube_surface();
    // A copy of one corner 1e-13 off: a separate vertex in double, the same float32.
    std::uint32_t corner = invalid_id;
    for (std::uint32_t v = 0; v < s.positions.size(); ++v)
        if (s.positions[v] == Vec3{1, 1, 1})
            corner = v;
    REQUIRE(corner != invalid_id);
    s.positions.push_back({1.0 + 1e-13, 1.0, 1.0});
    const auto copy = static_cast<std::uint32_t>(s.positions.size() - 1);
    bool replaced = false;
    for (auto& t : s.triangles)
        for (auto& v : t)
            if (v == corner && !replaced) {
                v = copy;
                replaced = true;
            }
    REQUIRE(replaced);
    CHECK(diagnose_written(s, {.float32 = false}).boundary_edges == 4); // 2 each side of the split corner
    const Diagnosis d = diagnose_written(s, {.float32 = true});
    CHECK(d.clean());
    CHECK(d.vertices == 8);
    CHECK(d.report.count("float32") == 1.0);
}

TEST_CASE("diagnose_written: a facet degenerate only in float32 counts", "[repair][written]")
{
    IndexedSoup s;
    s.positions = {{0, 0, 0}, {2, 2, 0}, {1, 1 + 1e-12, 0}}; // 1 + 1e-12 is 1 in float32
    s.triangles = {{0, 1, 2}};
    CHECK(diagnose_written(s, {.float32 = false}).degenerate_facets == 0);
    CHECK(diagnose_written(s, {.float32 = true}).degenerate_facets == 1);
}

TEST_CASE("diagnose_written: overlapping cubes have self-intersecting pairs", "[repair][written]")
{
    IndexedSoup s = fixtures::cube_surface();
    fixtures::append_part(s, fixtures::cube_surface({0.5, 0.5, 0.5}), 1, "second");
    CHECK(diagnose(s).topologically_clean());
    const Diagnosis d = diagnose_written(s);
    CHECK(d.topologically_clean());
    CHECK(d.self_intersections_tested);
    CHECK(d.self_intersecting_pairs > 0);
    CHECK(d.report.count("self_intersecting_pairs") == static_cast<double>(d.self_intersecting_pairs));
    const ElementSet* si = d.report.find_flagged("self_intersecting_pair");
    REQUIRE(si);
    CHECK(si->item_count() == d.self_intersecting_pairs);
    CHECK_FALSE(d.clean());
    const Diagnosis untested = diagnose_written(s, {.self_intersections = false});
    CHECK_FALSE(untested.self_intersections_tested);
    CHECK(untested.clean());
}

TEST_CASE("diagnose_written: thingi10k/73338 as its float32 STL reads back", "[repair][written][corpus]")
{
    // Session 7: meshstats found 2 non-manifold edges in this model's repaired STL where
    // diagnose() on our own vertex ids found none (exit 0 with a defect); the repair now
    // leaves none at all. diagnose_written() must count what the written file, read back and
    // joined by exact coordinates, holds.
    RepairOptions ro;
    ro.intersections.round_to_float = true;
    ro.intersections.round_inputs_to_float = true;
    const RepairRun run = run_repair(read_model(fixtures::corpus("thingi10k/73338.stl")), ro);
    const Diagnosis d = diagnose_written(run.surface, {.float32 = true});
    const std::string path = (std::filesystem::temp_directory_path() /
                              ("surfmend_written_" + std::to_string(::getpid()) + ".stl")).string();
    write_model(run.surface, path);
    const IndexedSoup back = weld_vertices(read_model(path)).surface;
    std::filesystem::remove(path);
    const Diagnosis r = diagnose(back);
    CHECK(d.boundary_edges == r.boundary_edges);
    CHECK(d.nonmanifold_edges == r.nonmanifold_edges);
    CHECK(d.inconsistent_edges == r.inconsistent_edges);
    CHECK(d.degenerate_facets == r.degenerate_facets);
    CHECK(d.vertices == r.vertices);
    CHECK(d.clean());
}

TEST_CASE("diagnose_written: a triangle out of range is an error", "[repair][written]")
{
    IndexedSoup s;
    s.positions = {{0, 0, 0}, {1, 0, 0}};
    s.triangles = {{0, 1, 2}};
    CHECK_THROWS_AS(diagnose_written(s), InvalidInput);
}
