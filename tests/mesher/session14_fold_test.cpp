// Session 14: sheets closer than the float32 spacing (a flap lying back on its neighbour, a fin of
// no thickness) and the rounding of the mesh to float32 (MeshOptions::round_to_float).
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "engine/mesher/advancing_front.h"
#include "engine/repair/diagnose.h"
#include "intersect/arrangement.h"

using namespace engine;

namespace {

// A 10 x 10 x 10 box whose top carries a fin 3 high along y: its two sides leave the top 2 eps
// apart at x = 5 -+ eps and meet in a knife edge at z = 13, so they face each other eps (1 - z/3)
// apart, normals opposite, across a fold of the background at the knife edge.
IndexedSoup box_with_fin(double eps)
{
    IndexedSoup s;
    auto v = [&](double x, double y, double z)
    {
        s.positions.push_back({x, y, z});
        return static_cast<std::uint32_t>(s.positions.size() - 1);
    };
    const std::uint32_t b0 = v(0, 0, 0), b1 = v(10, 0, 0), b2 = v(10, 10, 0), b3 = v(0, 10, 0);
    const std::uint32_t t0 = v(0, 0, 10), t1 = v(10, 0, 10), t2 = v(10, 10, 10), t3 = v(0, 10, 10);
    const std::uint32_t l0 = v(5 - eps, 0, 10), l1 = v(5 - eps, 10, 10);
    const std::uint32_t r0 = v(5 + eps, 0, 10), r1 = v(5 + eps, 10, 10);
    const std::uint32_t k0 = v(5, 0, 13), k1 = v(5, 10, 13);
    auto tri = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c) { s.triangles.push_back({a, b, c}); };
    auto quad = [&](std::uint32_t a, std::uint32_t b, std::uint32_t c, std::uint32_t d)
    {
        tri(a, b, c);
        tri(a, c, d);
    };
    quad(b0, b3, b2, b1); // bottom
    tri(b0, b1, t1), tri(b0, t1, r0), tri(b0, r0, l0), tri(b0, l0, t0), tri(l0, r0, k0); // y = 0
    tri(b3, t3, l1), tri(b3, l1, r1), tri(b3, r1, t2), tri(b3, t2, b2), tri(l1, k1, r1); // y = 10
    quad(b1, b2, t2, t1);  // x = 10
    quad(b0, t0, t3, b3);  // x = 0
    quad(t0, l0, l1, t3);  // top, left of the fin
    quad(r0, t1, t2, r1);  // top, right of the fin
    quad(l0, k0, k1, l1);  // fin, left side
    quad(r0, r1, k1, k0);  // fin, right side
    return s;
}

bool all_float(const std::vector<Vec3>& P)
{
    for (const Vec3& p : P)
        for (int k = 0; k < 3; ++k)
            if (intersect::float_value(p[k]) != p[k])
                return false;
    return true;
}

} // namespace

TEST_CASE("box_with_fin: the fixture is clean in double and in float32", "[mesher][fold]")
{
    const IndexedSoup s = box_with_fin(1e-6);
    CHECK(diagnose(s).topologically_clean());
    CHECK(intersect::self_intersections(s.positions, s.triangles).empty());
    IndexedSoup f = s;
    for (Vec3& p : f.positions)
        p = Vec3(intersect::float_value(p.x), intersect::float_value(p.y), intersect::float_value(p.z));
    CHECK(intersect::self_intersections(f.positions, f.triangles).empty());
}

TEST_CASE("mesh_surface: the rounding to float32 keeps the two sides of a fin 1e-6 thin apart", "[mesher][fold]")
{
    // Meshed at h = 1, the fin's sides are 2e-6 apart at their foot and meet at the knife edge:
    // each new node rounded to its nearest float (4.8e-7 apart at x = 5) landed on the far side
    // of the other sheet, and the mesh that was clean in double (4 crossing pairs, 0 after a
    // retry) had ~620 crossing pairs once rounded (every one on the fin; no retry: more than 2 %
    // of the triangles). The rounding now moves those nodes by a float spacing or two away from
    // the facing sheet: 0 pairs.
    MeshOptions o;
    o.size.h = 1.0;
    o.round_to_float = true;
    const MeshResult r = mesh_surface(box_with_fin(1e-6), o);
    CAPTURE(r.report.count("crossing_pairs_first_round"), r.report.count("float_rounding_bad_facets"),
            r.report.count("float_rounding_descent_moves"), r.report.count("remesh_used"));
    CHECK(all_float(r.surface.positions));
    CHECK(diagnose(r.surface).topologically_clean());
    CHECK(r.quality.self_intersecting_pairs == 0);
    CHECK(intersect::self_intersections(r.surface.positions, r.surface.triangles).empty());
    CHECK(r.report.count("float_rounding_bad_nearest") > 0);
    CHECK(r.report.count("float_rounding_descent_moves") > 0);
    CHECK(r.report.count("remesh_used") == 0); // the front's own mesh
    // Every node to its nearest float, as before: the front's mesh crosses on the fin.
    MeshOptions plain = o;
    plain.round_to_float_search = false;
    const MeshResult p = mesh_surface(box_with_fin(1e-6), plain);
    CHECK(p.quality.self_intersecting_pairs > 100);
    CHECK(p.report.count("float_rounding_bad_nearest") == 0); // (not looked at)
    // The rounding moves nothing where the nearest floats are clean (a fin 0.5 thick).
    const MeshResult thick = mesh_surface(box_with_fin(0.25), o);
    CHECK(thick.quality.self_intersecting_pairs == 0);
    CHECK(thick.report.count("float_rounding_bad_nearest") == 0);
    CHECK(thick.report.count("float_rounding_bad_facets") == 0);
    CHECK(thick.report.count("float_rounding_descent_moves") == 0);
    CHECK(thick.report.count("float_rounding_snapped_elsewhere") == 0);
    CHECK(all_float(thick.surface.positions));
}
