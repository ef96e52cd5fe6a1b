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

    // Without the test the same run crosses.
    MeshOptions blind = o;
    blind.check_other_patches = false;
    const MeshResult without = mesh_surface(rr.surface, blind);
    CHECK(without.report.count("other_patch_tests") == 0);
    CHECK(without.quality.self_intersecting_pairs > 0);
}
