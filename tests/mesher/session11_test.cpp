// Session 11: ears and front triangles that leave their patch over a neighbour patch (a ledge
// narrower than h between a wall above it and a face below it, both of one patch).
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "engine/io/read.h"
#include "engine/mesher/advancing_front.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "intersect/arrangement.h"

using namespace engine;

TEST_CASE("mesher: ears and front triangles do not lie over a neighbour patch (thingi10k/771610)", "[mesher][corpus]")
{
    // At the mesh yardstick's size (diagonal/40 of the input, printed with %.9g) main ended
    // with 9 crossing pairs (21 in the first round): the last ears of patch 5 (three curve
    // nodes) lay in the plane of the flat patch 13 beside it, across its triangles.
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/thingi10k/771610.stl";
    REQUIRE(std::filesystem::exists(path));
    const RepairRun rr = run_repair(read_model(path));
    for (const int retries : {0, 2})
    {
        MeshOptions o;
        o.size.h = 5.43275109;
        o.crossing_retries = retries;
        o.hausdorff = false;
        const MeshResult r = mesh_surface(rr.surface, o);
        CAPTURE(retries, r.report.count("off_patch_refusals"), r.quality.self_intersecting_pairs);
        CHECK(r.report.count("off_patch_refusals") > 0);
        CHECK(intersect::self_intersections(r.surface.positions, r.surface.triangles).empty());
        const Diagnosis d = diagnose(r.surface);
        CHECK(d.boundary_edges == 0);
        CHECK(d.nonmanifold_edges == 0);
        CHECK(d.inconsistent_edges == 0);
        CHECK(d.degenerate_facets == 0);
        CHECK(double(r.quality.min_angle_below_30) <= 0.005 * double(r.quality.triangles));
    }
    // Without the tests the first round crosses (21 pairs at the end of session 10).
    MeshOptions blind;
    blind.size.h = 5.43275109;
    blind.crossing_retries = 0;
    blind.hausdorff = false;
    blind.check_off_patch = false;
    const MeshResult without = mesh_surface(rr.surface, blind);
    CHECK(without.report.count("off_patch_refusals") == 0);
    CHECK(!intersect::self_intersections(without.surface.positions, without.surface.triangles).empty());
}
