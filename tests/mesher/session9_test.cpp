// Session 9: a patch's fronts and last-resort fills see the triangles of the patches meshed
// before it (MeshOptions::check_other_patches).
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "engine/io/read.h"
#include "engine/mesher/advancing_front.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "intersect/arrangement.h"

using namespace engine;

TEST_CASE("mesher: ears and fronts refuse triangles that cross another patch's", "[mesher][corpus]")
{
    // thingi10k/44901 at diagonal/40: the ear clipping of patch 16 closed loops with ears that
    // crossed the triangles of patch 8 (4 crossing pairs left after the retries, TetGen refuses).
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/thingi10k/44901.stl";
    REQUIRE(std::filesystem::exists(path));
    const RepairRun rr = run_repair(read_model(path));
    const double diag = bounding_box(rr.surface.positions).diagonal();
    MeshOptions o;
    o.size.h = diag / 40.0;
    const MeshResult with = mesh_surface(rr.surface, o);
    CAPTURE(with.report.count("other_patch_tests"), with.report.count("other_patch_refusals"));
    CHECK(with.report.count("other_patch_tests") > 0);
    CHECK(with.quality.self_intersecting_pairs == 0);
    CHECK(intersect::self_intersections(with.surface.positions, with.surface.triangles).empty());
    const Diagnosis d = diagnose(with.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(double(with.quality.min_angle_below_30) <= 0.005 * double(with.quality.triangles));

    // Without the test the same run crosses (and without session 11's off-patch tests, which
    // refuse those ears too: with them alone it meshes clean as well; and without session 12's
    // improvement guard, with which alone the retries end clean too).
    MeshOptions blind = o;
    blind.check_other_patches = false;
    blind.check_off_patch = false;
    blind.check_improvement = false;
    blind.remesh_fallback = false; // (session 12: the fallback would remesh the crossings away)
    blind.round_to_float_search = false; // (session 14: the rounding's search alone ends clean)
    const MeshResult without = mesh_surface(rr.surface, blind);
    CHECK(without.report.count("other_patch_tests") == 0);
    CHECK(without.quality.self_intersecting_pairs > 0);
}

TEST_CASE("mesher: feature curves far shorter than the size merge their end corners", "[mesher][corpus]")
{
    // thingi10k/61459: three corners within 1e-5 of each other (h = 2.1); the fronts made
    // needles between them that crossed (2 pairs). (thingi10k/68254, whose sliver patch gave 2
    // degenerate facets, has no such curve since the repair's zero-area swap of session 9.)
    for (const char* name : {"61459"})
    {
        const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/thingi10k/" + name + ".stl";
        REQUIRE(std::filesystem::exists(path));
        const RepairRun rr = run_repair(read_model(path));
        MeshOptions o;
        o.size.h = bounding_box(rr.surface.positions).diagonal() / 40.0;
        const MeshResult r = mesh_surface(rr.surface, o);
        CAPTURE(name, r.report.count("tiny_curves_merged"), r.quality.self_intersecting_pairs, r.quality.min_angle);
        CHECK(r.report.count("tiny_curves_merged") > 0);
        CHECK(r.quality.self_intersecting_pairs == 0);
        const Diagnosis d = diagnose(r.surface);
        CHECK(d.degenerate_facets == 0);
        CHECK(d.boundary_edges == 0);
        CHECK(d.nonmanifold_edges == 0);
        CHECK(d.inconsistent_edges == 0);
        CHECK(r.quality.hausdorff_relative < 0.001);
        // (99.89 % of the triangles at 30° or more on the session-8 repair; 99.3 % since the
        // repair keeps its needles, which the size field follows: not asserted here.)
    }
}

TEST_CASE("mesher: curves under 5 % of the size merge too (thingi10k/61460)", "[mesher][corpus]")
{
    // Session 10: two corners of thingi10k/61460 carry six feature curves about 0.003 long,
    // 1.4 % of h_min at diagonal/40. Under the 1 % bound of session 9 none merged (this run:
    // 11 972 triangles, 99.51 % at 30° or more; the CLI's float32 file 99.39 %, which fails
    // the yardstick's 99.5 %); with 5 % the CLI's file has 99.65 %.
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/thingi10k/61460.stl";
    REQUIRE(std::filesystem::exists(path));
    const RepairRun rr = run_repair(read_model(path));
    MeshOptions o;
    o.size.h = bounding_box(rr.surface.positions).diagonal() / 40.0;
    const MeshResult r = mesh_surface(rr.surface, o);
    const double good = 1.0 - static_cast<double>(r.quality.min_angle_below_30) / static_cast<double>(r.quality.triangles);
    CAPTURE(r.report.count("tiny_curves_merged"), r.quality.self_intersecting_pairs, r.quality.triangles, good);
    CHECK(r.report.count("tiny_curves_merged") >= 6);
    CHECK(r.quality.self_intersecting_pairs == 0);
    CHECK(good >= 0.995);
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.degenerate_facets == 0);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(r.quality.hausdorff_relative < 0.001);
}

TEST_CASE("mesher: a front crowded with gathered edges ends on its work bound", "[mesher][corpus]")
{
    // manifold/Generic_Twin_7081.1.t0_left at diagonal/40 (h 424, h_min 42 on walls about 1
    // thick), once the repair kept its needles: patch 0's front made a triangle every ~300
    // steps, each gathering ~1 500 front edges and nodes, and the run went on for over 7
    // minutes. The front now stops on its work bound (the rest is closed by ear clipping and
    // reported): the call returns, with the warning naming the bound.
    const std::string path =
        std::string(SURFMEND_SHARED_DIR) + "/data/models/manifold/Generic_Twin_7081.1.t0_left.obj.stl";
    REQUIRE(std::filesystem::exists(path));
    const RepairRun rr = run_repair(read_model(path));
    MeshOptions o;
    o.size.h = bounding_box(rr.surface.positions).diagonal() / 40.0;
    o.crossing_retries = 0;
    o.hausdorff = false;
    const MeshResult r = mesh_surface(rr.surface, o);
    bool work_warning = false;
    for (const std::string& w : r.report.warnings)
        work_warning = work_warning || w.find("too much front work") != std::string::npos;
    CHECK(work_warning);
    CHECK(r.surface.facet_count() > 0);
}
