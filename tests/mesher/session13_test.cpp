// Session 13: the tip of a thin cone becomes a corner (FeatureOptions::apex_angle_sum_degrees).
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <string>

#include "engine/features/detect_features.h"
#include "intersect/arrangement.h"
#include "engine/io/read.h"
#include "engine/mesher/advancing_front.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "shapes.h"

using namespace engine;

namespace {

double nearest_vertex(const IndexedSoup& s, const Vec3& p)
{
    double best = 1e300;
    for (const auto& t : s.triangles)
        for (const auto v : t)
            best = std::min(best, glm::length(s.positions[v] - p));
    return best;
}

} // namespace

TEST_CASE("detect_features: the tip of a thin cone is a corner between two cuts to its base", "[features][apex]")
{
    // 32 facets, half-angle 9°: the facets' angles at the tip sum to ~56°; neighbouring side
    // facets meet at ~1.8°, far below the feature angle, so no ridge reaches the tip.
    const IndexedSoup cone = shapes::cone(5.0 * std::tan(9.0 * 3.14159265358979323846 / 180.0), 5.0, 32);
    const std::uint32_t tip = 33;
    const Features f = detect_features(cone);
    CHECK(f.corner[tip] == 1);
    CHECK(f.report.count("apex_cut_edges") == 2);
    const ElementSet* cut = f.report.find_changed("apex_cut_edge");
    REQUIRE(cut != nullptr);
    REQUIRE(cut->ids.size() == 4);
    // Both cuts leave the tip and split its angle in halves (16 facets a side).
    const std::uint32_t a = cut->ids[0] == tip ? cut->ids[1] : cut->ids[0];
    const std::uint32_t b = cut->ids[2] == tip ? cut->ids[3] : cut->ids[2];
    CHECK((cut->ids[0] == tip || cut->ids[1] == tip));
    CHECK((cut->ids[2] == tip || cut->ids[3] == tip));
    CHECK((a + 32 - b) % 32 == 16);
    CHECK(f.report.count("patches") == 3); // the base and two halves of the side

    FeatureOptions off;
    off.apex_angle_sum_degrees = 0.0;
    const Features g = detect_features(cone, off);
    CHECK(g.corner[tip] == 0);
    CHECK(g.report.count("patches") == 2);
}

TEST_CASE("mesh_surface: the tip of a thin cone is a node of the mesh", "[mesher][apex]")
{
    const IndexedSoup cone = shapes::cone(5.0 * std::tan(9.0 * 3.14159265358979323846 / 180.0), 5.0, 32);
    const Vec3 tip{0, 0, 5};
    MeshOptions o;
    o.size.h = 0.4;
    const MeshResult r = mesh_surface(cone, o);
    CAPTURE(r.quality.hausdorff_relative, r.quality.min_angle_below_30, r.quality.triangles);
    CHECK(nearest_vertex(r.surface, tip) == 0.0);
    CHECK(diagnose(r.surface).topologically_clean());
    CHECK(intersect::self_intersections(r.surface.positions, r.surface.triangles).empty());
    // What is left is chord error near the tip, where each half of the side is a narrow strip
    // (measured 0.70 %; the surface-to-mesh side 0.0095 %).
    CHECK(r.quality.hausdorff_relative < 0.01);

    // Without the rule the front closes the cone short of its tip (by 0.21: 3.9 %).
    MeshOptions off = o;
    off.features.apex_angle_sum_degrees = 0.0;
    const MeshResult cut = mesh_surface(cone, off);
    CHECK(nearest_vertex(cut.surface, tip) > 0.05);
    CHECK(cut.quality.hausdorff_relative > 0.03);
}

TEST_CASE("mesh_surface: thingi10k/1004825's ten cone tips are kept", "[mesher][apex][corpus]")
{
    const std::string path = std::string(SURFMEND_SHARED_DIR) + "/data/models/thingi10k/1004825.stl";
    REQUIRE(std::filesystem::exists(path));
    const RepairRun rr = run_repair(read_model(path));
    MeshOptions o;
    o.size.h = 0.5504152087669808; // the mesh yardstick's diagonal/40
    const MeshResult r = mesh_surface(rr.surface, o);
    CAPTURE(r.quality.hausdorff_relative, r.quality.min_angle_below_30, r.quality.triangles);
    CHECK(r.features.report.count("apex_cut_edges") == 20);
    CHECK(diagnose(r.surface).topologically_clean());
    // Session 12 lost the tips by 0.85 (3.9 % of the diagonal); 9 of the 10 are nodes now.
    CHECK(r.quality.hausdorff_relative < 0.012);
}
