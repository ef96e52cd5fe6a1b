// Session 12: the Hausdorff distance to the input (issue #5: <= 0.1 % of the diagonal) at the
// mesh yardstick's size h = diagonal/40 (of the input, printed with %.9g).
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "engine/io/read.h"
#include "engine/mesher/advancing_front.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"

using namespace engine;

namespace {

RepairRun repaired(const char* model)
{
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/" + model;
    REQUIRE(std::filesystem::exists(path));
    return run_repair(read_model(path));
}

void check_clean(const MeshResult& r)
{
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(double(r.quality.min_angle_below_30) <= 0.005 * double(r.quality.triangles));
}

} // namespace

TEST_CASE("mesher: nodes snap onto the background vertices the mesh cuts off (trimesh/rabbit.obj.stl)", "[mesher][corpus]")
{
    // A coarse tessellation: the surface-to-mesh maximum sits on its vertices (0.187 % of the
    // diagonal here without the snap, 0.128 % with it; the CLI's 0.191 % before session 12;
    // 0.132 % with it since session 19's splits of edges longer than 1.6 h moved nodes).
    // Session 20's short-segment sizing is off too: it moves the curve nodes of this coarse
    // tessellation (with it: 0.095 % with the snap, 0.179 % without).
    const RepairRun rr = repaired("trimesh/rabbit.obj.stl");
    MeshOptions o;
    o.size.h = 0.144364046;
    o.size.crease_floor_factor = 0.0; // the snap alone
    o.short_segment_factor = 0.0;
    const MeshResult with = mesh_surface(rr.surface, o);
    CAPTURE(with.quality.hausdorff_relative, with.report.count("snapped_to_background_vertices"));
    CHECK(with.report.count("snapped_to_background_vertices") > 0);
    CHECK(with.quality.hausdorff_relative < 1.35e-3);
    check_clean(with);
    o.snap_reach = 0.0;
    o.insert_background_vertices = false; // (session 15: the insertion serves what the snap leaves)
    const MeshResult without = mesh_surface(rr.surface, o);
    CAPTURE(without.quality.hausdorff_relative);
    CHECK(without.quality.hausdorff_relative > 1.8e-3);
}

TEST_CASE("size field: the crease floor follows the tolerance, not 0.3 h (admesh/hourglass.stl)", "[mesher][corpus]")
{
    // Creases just under the 35° feature angle at the plain 0.3 h floor: 0.054 h off the
    // mesh, 0.135 % of the diagonal (also conveyor-basic, thingi10k/100827); 0.104 % with the
    // floor in tol / θ (snap off).
    const RepairRun rr = repaired("admesh/hourglass.stl");
    MeshOptions o;
    o.size.h = 0.00212308737;
    o.snap_reach = 0.0; // the size rule alone
    o.insert_background_vertices = false;
    // (Session 19: its creases are wide creases, features, by default; the floor is tested
    // without them, as it was derived. With them: 0.081 % with or without the floor.)
    o.features.wide_crease_width_fraction = 0.0;
    const MeshResult with = mesh_surface(rr.surface, o);
    CAPTURE(with.quality.hausdorff_relative, with.quality.triangles);
    CHECK(with.quality.hausdorff_relative < 1.1e-3);
    check_clean(with);
    o.size.crease_floor_factor = 0.0;
    const MeshResult without = mesh_surface(rr.surface, o);
    CAPTURE(without.quality.hausdorff_relative, without.quality.triangles);
    CHECK(without.quality.hausdorff_relative > 1.3e-3);
}
