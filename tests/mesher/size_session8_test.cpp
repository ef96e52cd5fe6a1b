// Session 8: the narrow-patch rule may ask for sizes below h_min (a strip narrower than h_min
// is meshed across with good triangles), unless the caller gave h_min.
#include <catch2/catch.hpp>

#include <filesystem>
#include <string>

#include "engine/io/read.h"
#include "engine/mesher/advancing_front.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"

using namespace engine;

TEST_CASE("size field: a strip narrower than h / 10 gets sizes below h_min; a given h_min holds",
          "[mesher][size][corpus]")
{
    // thingi10k/1004825 at diagonal/40: with the narrow rule clamped at h / 10 (before session 8)
    // 99.40 % of the triangles were at 30° or more (the yardstick wants 99.5 %).
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/thingi10k/1004825.stl";
    REQUIRE(std::filesystem::exists(path));
    const RepairRun rr = run_repair(read_model(path));
    const double diag = bounding_box(rr.surface.positions).diagonal();
    MeshOptions o;
    o.size.h = diag / 40.0;
    const MeshResult r = mesh_surface(rr.surface, o);
    const auto& sf = r.size.report;
    CAPTURE(sf.count("narrow_below_h_min_vertices"), sf.count("vertex_h_min"), r.quality.min_angle_below_30,
            r.quality.triangles);
    CHECK(sf.count("narrow_below_h_min_vertices") > 0);
    CHECK(sf.count("vertex_h_min") < 0.99 * o.size.h / 10.0);
    CHECK(sf.count("vertex_h_min") >= 0.999 * o.size.h / 100.0);
    CHECK(double(r.quality.min_angle_below_30) <= 0.005 * double(r.quality.triangles));
    CHECK(r.quality.self_intersecting_pairs == 0);
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);

    // The user's h_min is a floor for every rule.
    MeshOptions given = o;
    given.size.h_min = o.size.h / 10.0;
    const SizeField f = compute_size_field(rr.surface, r.features, given.size);
    CHECK(f.report.count("narrow_below_h_min_vertices") == 0);
    CHECK(f.report.count("vertex_h_min") >= 0.999 * given.size.h_min);
}
