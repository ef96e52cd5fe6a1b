// Session 20: curve segments the curve tolerance forces short get the size of their length
// around them (MeshOptions::short_segment_factor).
#include <catch2/catch.hpp>

#include <vector>

#include "engine/mesher/advancing_front.h"
#include "engine/repair/diagnose.h"
#include "fixtures.h"

using namespace engine;

namespace {

void check_clean(const MeshResult& r)
{
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(r.quality.self_intersecting_pairs == 0);
}

// A convex polygon extruded by `height`: bottom and top fans around the centroid, two triangles
// per wall quad, outward facing.
IndexedSoup prism(const std::vector<Vec3>& outline, double height)
{
    IndexedSoup s;
    const auto n = static_cast<std::uint32_t>(outline.size());
    Vec3 c(0.0);
    for (const Vec3& p : outline)
    {
        s.positions.push_back(p);
        c += p;
    }
    for (const Vec3& p : outline)
        s.positions.push_back(p + Vec3(0, 0, height));
    c /= static_cast<double>(n);
    s.positions.push_back(c);
    s.positions.push_back(c + Vec3(0, 0, height));
    for (std::uint32_t i = 0; i < n; ++i)
    {
        const std::uint32_t j = (i + 1) % n;
        s.triangles.push_back({2 * n, j, i});                 // bottom, facing -z
        s.triangles.push_back({2 * n + 1, n + i, n + j});     // top, facing +z
        s.triangles.push_back({i, j, n + j});                 // wall
        s.triangles.push_back({i, n + j, n + i});
    }
    return s;
}

} // namespace

TEST_CASE("mesher: a curve segment forced short by the curve tolerance gets small triangles around it",
          "[mesher][session20]")
{
    // A 10 × 10 plate 0.4 thick whose outline turns by 9° at (0.05, -0.008), 0.05 from a
    // corner: the turn is 0.008 off the chord (curve tolerance 1e-4 × diagonal = 0.0014), so it
    // is pinned, and the curve gets a 0.05 segment where h is 0.4 (the wall's narrow rule).
    const IndexedSoup s = prism({{0, 0, 0}, {0.05, -0.008, 0}, {10, 0, 0}, {10, 10, 0}, {0, 10, 0}}, 0.4);
    MeshOptions o;
    o.size.h = 1.0;
    const MeshResult graded = mesh_surface(s, o);
    CAPTURE(graded.quality.triangles, graded.quality.min_angle_below_30, graded.quality.min_angle);
    check_clean(graded);
    CHECK(graded.report.count("short_curve_segments") == 2); // bottom and top outline
    o.short_segment_factor = 0.0;
    const MeshResult plain = mesh_surface(s, o);
    CAPTURE(plain.quality.triangles, plain.quality.min_angle_below_30, plain.quality.min_angle);
    check_clean(plain);
    CHECK(plain.report.count("short_curve_segments") == 0);
    CHECK(graded.quality.min_angle_below_30 < plain.quality.min_angle_below_30);
    CHECK(graded.quality.min_angle > plain.quality.min_angle);
}

TEST_CASE("mesher: the PLA symbol's short outline segments no longer leave needles on its walls "
          "(prusa-slicer/shapes-PLA_recycling_symbol.stl)",
          "[mesher][corpus][session20]")
{
    // At diagonal/40 (0.937) its 0.4-high walls follow outlines with kinks 0.03–0.1 from their
    // corners: 36 of the 60 triangles below 30° sat on such segments (99.18 % >= 30°).
    const IndexedSoup s = fixtures::repaired_corpus("prusa-slicer/shapes-PLA_recycling_symbol.stl");
    MeshOptions o;
    o.size.h = 0.9368003296915912;
    const MeshResult graded = mesh_surface(s, o);
    CAPTURE(graded.quality.triangles, graded.quality.min_angle_below_30, graded.report.count("short_curve_segments"));
    check_clean(graded);
    CHECK(graded.report.count("short_curve_segments") > 10);
    CHECK(double(graded.quality.min_angle_below_30) <= 0.005 * double(graded.quality.triangles));
    o.short_segment_factor = 0.0;
    const MeshResult plain = mesh_surface(s, o);
    CAPTURE(plain.quality.triangles, plain.quality.min_angle_below_30);
    check_clean(plain);
    CHECK(double(plain.quality.min_angle_below_30) > 0.005 * double(plain.quality.triangles));
    CHECK(graded.quality.min_angle_below_30 * 2 < plain.quality.min_angle_below_30);
    // Local refinement, not a finer mesh.
    CHECK(double(graded.quality.triangles) < 1.25 * double(plain.quality.triangles));
}
