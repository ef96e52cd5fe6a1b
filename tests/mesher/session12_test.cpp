// Session 12: the improvement phase (swaps, smoothing, splits, collapses) keeps a change near the
// fronts' trouble spots only if its new triangles cross no more triangles, of any patch, than the
// ones they replace (exact test on the float32 positions the round is judged on).
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "engine/io/read.h"
#include "engine/mesher/advancing_front.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"

using namespace engine;

namespace {

MeshResult mesh_first_round(const IndexedSoup& surface, double h, bool guard, bool corners = false, int retries = 0)
{
    MeshOptions o;
    o.size.h = h;
    o.crossing_retries = retries; // 0: the first round alone, no retry round chosen by chance
    o.hausdorff = false;
    o.check_improvement = guard;
    o.refuse_corner_chords = corners;
    // The figures below were derived before the session's Hausdorff changes (hd12: the crease
    // floor, the snap pass), which move every node of these organic meshes and so which pairs the
    // first round makes; the guard is tested on the mesh it was measured on.
    o.size.crease_floor_factor = 0.0;
    o.snap_reach = 0.0;
    // And before session 14's rounding search, which removes most of the crossings that only the
    // float32 rounding made, in both runs (bunny: 101 guarded, 150 blind).
    o.round_to_float_search = false;
    // And before session 19's wide creases, which change suzanne's patches, and session 20's
    // short-segment sizing, which changes its curve nodes (suzanne then: 26 guarded, 33 blind).
    o.features.wide_crease_width_fraction = 0.0;
    o.short_segment_factor = 0.0;
    return mesh_surface(surface, o);
}

} // namespace

TEST_CASE("mesher: the improvement phase adds no crossing pairs near the fronts' fills (corpus)", "[mesher][corpus]")
{
    // At the mesh yardstick's size (diagonal/40, %.9g). Session-11 main, first round: bunny 202
    // pairs, suzanne 47; the swaps and splits after the fronts added a third of them next to
    // the ear-clipped and fanned loops. With the guard: 108 and 30.
    struct Case
    {
        const char* file;
        double h;
        double at_most; // guarded pairs / unguarded pairs
    };
    for (const Case c : {Case{"trimesh/bunny.ply.stl", 0.0062352024, 0.65}, Case{"trimesh/suzanne.ply", 0.0943842659, 0.75}})
    {
        const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/" + c.file;
        REQUIRE(std::filesystem::exists(path));
        const IndexedSoup surface = run_repair(read_model(path)).surface;
        const MeshResult guarded = mesh_first_round(surface, c.h, true, false);
        const MeshResult blind = mesh_first_round(surface, c.h, false, false);
        CAPTURE(c.file, guarded.quality.self_intersecting_pairs, blind.quality.self_intersecting_pairs,
                guarded.report.count("improvement_guard_refusals"));
        CHECK(guarded.report.count("improvement_guard_refusals") > 0);
        CHECK(blind.report.count("improvement_guard_refusals") == 0);
        CHECK(blind.quality.self_intersecting_pairs > 0);
        CHECK(double(guarded.quality.self_intersecting_pairs) <= c.at_most * double(blind.quality.self_intersecting_pairs));
        const Diagnosis d = diagnose(guarded.surface);
        CHECK(d.boundary_edges == 0);
        CHECK(d.nonmanifold_edges == 0);
        CHECK(d.inconsistent_edges == 0);
        CHECK(d.degenerate_facets == 0);
        // The refusals cost little quality: triangles below 30° within 5 % of the blind run's.
        CHECK(double(guarded.quality.min_angle_below_30) <= 1.05 * double(blind.quality.min_angle_below_30) + 10.0);
    }
}

TEST_CASE("mesher: a front that needed no help gets no guard (plate_holes unchanged)", "[mesher][corpus]")
{
    // No refusal, recovery, retry spot or fallback fill: the guard stays off, the output is the
    // one without it, and the improvement phase costs what it did.
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/trimesh/plate_holes.STL";
    REQUIRE(std::filesystem::exists(path));
    const IndexedSoup surface = run_repair(read_model(path)).surface;
    const MeshResult with = mesh_first_round(surface, 4.0, true);
    const MeshResult without = mesh_first_round(surface, 4.0, false);
    CHECK(with.report.count("corner_chords_refused") == 0);
    CHECK(with.report.count("improvement_guard_tests") == 0);
    CHECK(with.surface.positions == without.surface.positions);
    CHECK(with.surface.triangles == without.surface.triangles);
}

TEST_CASE("mesher: refuse_corner_chords (off by default) meshes suzanne clean", "[mesher][corpus]")
{
    // At diagonal/40, with the option: the front does not join the two curve nodes beside a
    // corner on an edge's first two tries. Main: 47 pairs in the first round, 14 after the
    // retries (exit 1); with the guard alone 30 and 10.
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/trimesh/suzanne.ply";
    REQUIRE(std::filesystem::exists(path));
    const IndexedSoup surface = run_repair(read_model(path)).surface;
    const double h = 0.0943842659;
    const MeshResult with = mesh_first_round(surface, h, true, true);
    const MeshResult without = mesh_first_round(surface, h, true, false);
    CAPTURE(with.quality.self_intersecting_pairs, without.quality.self_intersecting_pairs,
            with.report.count("corner_chords_refused"));
    CHECK(with.report.count("corner_chords_refused") > 0);
    CHECK(without.report.count("corner_chords_refused") == 0);
    CHECK(double(with.quality.self_intersecting_pairs) <= 0.35 * double(without.quality.self_intersecting_pairs));
    // With the retries (the CLI's default) the mesh is clean.
    const MeshResult full = mesh_first_round(surface, h, true, true, 2);
    CAPTURE(full.quality.self_intersecting_pairs);
    CHECK(full.quality.self_intersecting_pairs == 0);
    const Diagnosis d = diagnose(full.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.degenerate_facets == 0);
    CHECK(double(full.quality.min_angle_below_30) <= 0.006 * double(full.quality.triangles));
}
