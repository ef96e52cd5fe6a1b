// The exact arrangement union on the paper's cases and the degenerate ones CGAL's autorefinement
// refuses. Every case checks: closed and consistently oriented (edges balanced), no
// self-intersecting pair by the exact check on the returned coordinates, every output point on
// the input surface, and the enclosed volume against an independent figure (exact box-union
// volume by coordinate compression, or grid sampling of point membership).
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>

#include "engine/io/read.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/intersections.h"
#include "fixtures.h"
#include "intersect/arrangement.h"

using namespace engine;

namespace {

struct BoxSpec
{
    Vec3 lo, hi;
};

// An axis-aligned box as 12 outward triangles (cube_surface scaled per axis).
IndexedSoup boxes(const std::vector<BoxSpec>& list, bool single_part = false)
{
    IndexedSoup s;
    for (std::size_t i = 0; i < list.size(); ++i) {
        auto c = fixtures::cube_surface({0, 0, 0}, 1.0);
        for (auto& p : c.positions)
            p = list[i].lo + p * (list[i].hi - list[i].lo);
        fixtures::append_part(s, c, single_part ? 0u : static_cast<std::uint32_t>(i),
                              !single_part || i == 0 ? "box" + std::to_string(i) : "");
    }
    return s;
}

// Exact volume of a union of boxes: the grid of all box coordinates, each cell in or out.
double box_union_volume(const std::vector<BoxSpec>& list)
{
    std::array<std::vector<double>, 3> c;
    for (const auto& b : list)
        for (int k = 0; k < 3; ++k) {
            c[static_cast<std::size_t>(k)].push_back(b.lo[k]);
            c[static_cast<std::size_t>(k)].push_back(b.hi[k]);
        }
    for (auto& v : c) {
        std::sort(v.begin(), v.end());
        v.erase(std::unique(v.begin(), v.end()), v.end());
    }
    double vol = 0.0;
    for (std::size_t i = 0; i + 1 < c[0].size(); ++i)
        for (std::size_t j = 0; j + 1 < c[1].size(); ++j)
            for (std::size_t k = 0; k + 1 < c[2].size(); ++k) {
                const Vec3 m{(c[0][i] + c[0][i + 1]) / 2, (c[1][j] + c[1][j + 1]) / 2, (c[2][k] + c[2][k + 1]) / 2};
                const bool in = std::any_of(list.begin(), list.end(), [&](const BoxSpec& b) {
                    return m.x > b.lo.x && m.x < b.hi.x && m.y > b.lo.y && m.y < b.hi.y && m.z > b.lo.z && m.z < b.hi.z;
                });
                if (in)
                    vol += (c[0][i + 1] - c[0][i]) * (c[1][j + 1] - c[1][j]) * (c[2][k + 1] - c[2][k]);
            }
    return vol;
}

double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c)
{
    // Ericson, Real-Time Collision Detection 5.1.5
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = glm::dot(ab, ap), d2 = glm::dot(ac, ap);
    if (d1 <= 0 && d2 <= 0)
        return glm::length(p - a);
    const Vec3 bp = p - b;
    const double d3 = glm::dot(ab, bp), d4 = glm::dot(ac, bp);
    if (d3 >= 0 && d4 <= d3)
        return glm::length(p - b);
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0)
        return glm::length(p - (a + ab * (d1 / (d1 - d3))));
    const Vec3 cp = p - c;
    const double d5 = glm::dot(ab, cp), d6 = glm::dot(ac, cp);
    if (d6 >= 0 && d5 <= d6)
        return glm::length(p - c);
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0)
        return glm::length(p - (a + ac * (d2 / (d2 - d6))));
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
        return glm::length(p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))));
    const double denom = 1.0 / (va + vb + vc);
    return glm::length(p - (a + ab * (vb * denom) + ac * (vc * denom)));
}

// Largest distance of an output vertex to the input surface, relative to the input's diagonal.
double max_distance_to_input(const IndexedSoup& out, const IndexedSoup& in)
{
    Vec3 lo = in.positions.front(), hi = lo;
    for (const auto& p : in.positions) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    double worst = 0.0;
    for (const auto& p : out.positions) {
        double best = 1e300;
        for (const auto& t : in.triangles)
            best = std::min(best, point_triangle_distance(p, in.positions[t[0]], in.positions[t[1]], in.positions[t[2]]));
        worst = std::max(worst, best);
    }
    return worst / glm::length(hi - lo);
}

struct Checked
{
    Diagnosis d;
    std::size_t si_pairs = 0;
    std::size_t unbalanced_edges = 0;
};

// Closed as a cycle (each undirected edge used equally often in both directions), exact SI.
Checked check(const IntersectionResult& r, const IndexedSoup& in)
{
    Checked c;
    c.d = diagnose(r.surface);
    c.si_pairs = intersect::self_intersections(r.surface.positions, r.surface.triangles).size();
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> bal;
    for (const auto& t : r.surface.triangles)
        for (int k = 0; k < 3; ++k) {
            const auto a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
            bal[{std::min(a, b), std::max(a, b)}] += a < b ? 1 : -1;
        }
    for (const auto& [e, n] : bal)
        c.unbalanced_edges += n != 0;
    CHECK(c.d.boundary_edges == 0);
    CHECK(c.d.inconsistent_edges == 0);
    CHECK(c.d.degenerate_facets == 0);
    CHECK(c.unbalanced_edges == 0);
    CHECK(c.si_pairs == 0);
    CHECK(r.all_fixed);
    // on the surface to double rounding; to float rounding where new points were rounded so
    const double tolerance = r.report.count("rounded_to_float") > 0 ? 2e-7 : 1e-12;
    CHECK(max_distance_to_input(r.surface, in) <= tolerance);
    return c;
}

// Point membership of a union of tetrahedra (each given by 4 corners), grid-sampled.
double tetra_union_volume(const std::vector<std::array<Vec3, 4>>& tets, Vec3 lo, Vec3 hi, int n)
{
    auto orient = [](const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
        return glm::dot(b - a, glm::cross(c - a, d - a));
    };
    std::size_t inside = 0;
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
            for (int k = 0; k < n; ++k) {
                const Vec3 p = lo + (hi - lo) * Vec3{(i + 0.5) / n, (j + 0.5) / n, (k + 0.5) / n};
                for (const auto& t : tets) {
                    const double s = orient(t[0], t[1], t[2], t[3]);
                    if (orient(p, t[1], t[2], t[3]) * s > 0 && orient(t[0], p, t[2], t[3]) * s > 0 &&
                        orient(t[0], t[1], p, t[3]) * s > 0 && orient(t[0], t[1], t[2], p) * s > 0) {
                        ++inside;
                        break;
                    }
                }
            }
    const Vec3 e = hi - lo;
    return static_cast<double>(inside) / (static_cast<double>(n) * n * n) * e.x * e.y * e.z;
}

// Appends tetrahedron (a, b, c, d) outward-oriented, reusing vertex ids where given.
void add_tetra(IndexedSoup& s, const std::array<Vec3, 4>& p)
{
    std::array<std::uint32_t, 4> id{};
    for (int i = 0; i < 4; ++i) {
        const auto it = std::find(s.positions.begin(), s.positions.end(), p[static_cast<std::size_t>(i)]);
        if (it != s.positions.end()) {
            id[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(it - s.positions.begin());
        } else {
            id[static_cast<std::size_t>(i)] = static_cast<std::uint32_t>(s.positions.size());
            s.positions.push_back(p[static_cast<std::size_t>(i)]);
        }
    }
    const double o = glm::dot(p[1] - p[0], glm::cross(p[2] - p[0], p[3] - p[0]));
    // with positive orientation, (0,2,1), (0,1,3), (0,3,2), (1,2,3) face outward
    std::array<std::array<int, 3>, 4> faces{{{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}}};
    for (auto f : faces) {
        if (o < 0)
            std::swap(f[1], f[2]);
        s.triangles.push_back({id[static_cast<std::size_t>(f[0])], id[static_cast<std::size_t>(f[1])],
                               id[static_cast<std::size_t>(f[2])]});
    }
}

} // namespace

TEST_CASE("arrangement union: two crossing cubes (Fig. 16)", "[intersect][arrangement]")
{
    const std::vector<BoxSpec> list = {{{0, 0, 0}, {1, 1, 1}}, {{0.25, 0.5, -0.25}, {1.25, 1.5, 0.75}}};
    const auto in = boxes(list);
    const auto r = remove_intersections(in);
    const auto c = check(r, in);
    CHECK(c.d.nonmanifold_edges == 0);
    CHECK(c.d.signed_volume == Approx(box_union_volume(list)).epsilon(1e-12));
    CHECK(r.report.count("facets_cut") > 0);
    CHECK(r.report.count("pieces_removed_inside") > 0);
    const auto* curves = r.report.find_flagged("intersection_curve");
    REQUIRE(curves);
    CHECK(curves->item_count() >= 1);
}

TEST_CASE("arrangement union: cubes sharing a whole face", "[intersect][arrangement]")
{
    const std::vector<BoxSpec> list = {{{0, 0, 0}, {1, 1, 1}}, {{1, 0, 0}, {2, 1, 1}}};
    const auto in = boxes(list);
    const auto r = remove_intersections(in);
    const auto c = check(r, in);
    CHECK(c.d.nonmanifold_edges == 0);
    CHECK(c.d.signed_volume == Approx(2.0).epsilon(1e-12));
}

TEST_CASE("arrangement union: cubes touching along an edge stay non-manifold there",
          "[intersect][arrangement]")
{
    const std::vector<BoxSpec> list = {{{0, 0, 0}, {1, 1, 1}}, {{1, 1, 0}, {2, 2, 1}}};
    const auto in = boxes(list);
    const auto r = remove_intersections(in);
    const auto c = check(r, in);
    CHECK(c.d.signed_volume == Approx(2.0).epsilon(1e-12));
    CHECK(c.d.nonmanifold_edges > 0);
    CHECK(r.report.count("nonmanifold_edges_by_contact") > 0);
}

TEST_CASE("arrangement union: a fold through a shared vertex of one shell", "[intersect][arrangement]")
{
    // Two tetrahedra with one common vertex (one shell); the second pokes through the first.
    const std::array<Vec3, 4> t1{Vec3{0, 0, 0}, Vec3{1, 0, 0}, Vec3{0, 1, 0}, Vec3{0, 0, 1}};
    const std::array<Vec3, 4> t2{Vec3{0, 0, 0}, Vec3{0.75, 0.75, -0.25}, Vec3{0.75, -0.25, 0.75},
                                 Vec3{-0.25, 0.75, 0.75}};
    IndexedSoup in;
    add_tetra(in, t1);
    add_tetra(in, t2);
    const auto r = remove_intersections(in);
    CHECK(r.report.count("shells") == 1);
    CHECK(r.report.count("facets_cut") > 0);
    const auto c = check(r, in);
    const double sampled = tetra_union_volume({t1, t2}, {-0.25, -0.25, -0.25}, {1, 1, 1}, 120);
    CHECK(c.d.signed_volume == Approx(sampled).epsilon(0.01));
    // more than either tetrahedron, less than both
    CHECK(c.d.signed_volume > 1.0 / 6.0);
}

TEST_CASE("arrangement union: coplanar overlap of offset faces", "[intersect][arrangement]")
{
    const std::vector<BoxSpec> list = {{{0, 0, 0}, {1, 1, 1}}, {{0.5, 0.5, 1}, {1.5, 1.5, 2}},
                                       {{0.25, -0.5, 0}, {0.75, 0.5, 0.5}}};
    const auto in = boxes(list);
    const auto r = remove_intersections(in);
    const auto c = check(r, in);
    CHECK(c.d.signed_volume == Approx(box_union_volume(list)).epsilon(1e-12));
}

TEST_CASE("arrangement union: three boxes meeting along one line", "[intersect][arrangement]")
{
    // Faces of all three lie in z = 0 and z = 1, and their vertical faces cross in the line
    // x = y = 1: three facets meet in points that are corners of none (CGAL 5.5 refuses this).
    const std::vector<BoxSpec> list = {{{0, 0, 0}, {2, 2, 1}}, {{1, 1, 0}, {3, 3, 1}}, {{1, -1, 0}, {3, 1, 1}},
                                       {{-1, 1, 0.5}, {1, 3, 1.5}}};
    const auto in = boxes(list, true);
    const auto r = remove_intersections(in);
    const auto c = check(r, in);
    CHECK(c.d.signed_volume == Approx(box_union_volume(list)).epsilon(1e-12));
}

TEST_CASE("arrangement union: a cube inside a cube, and a void kept", "[intersect][arrangement]")
{
    const std::vector<BoxSpec> list = {{{0, 0, 0}, {3, 3, 3}}, {{1, 1, 1}, {2, 2, 2}}};
    SECTION("inner solid")
    {
        const auto in = boxes(list);
        const auto r = remove_intersections(in);
        const auto c = check(r, in);
        CHECK(c.d.signed_volume == Approx(27.0));
        CHECK(r.surface.facet_count() == 12);
        CHECK(r.report.count("shells_removed_inside") == 1);
    }
    SECTION("inner void")
    {
        auto in = boxes(list, true);
        for (std::size_t f = 12; f < 24; ++f)
            std::swap(in.triangles[f][1], in.triangles[f][2]);
        const auto r = remove_intersections(in);
        const auto c = check(r, in);
        CHECK(c.d.signed_volume == Approx(26.0));
        CHECK(r.surface.facet_count() == 24);
    }
}

TEST_CASE("arrangement union: a duplicated cube is one cube", "[intersect][arrangement]")
{
    const std::vector<BoxSpec> list = {{{0, 0, 0}, {1, 1, 1}}, {{0, 0, 0}, {1, 1, 1}}};
    const auto in = boxes(list);
    const auto r = remove_intersections(in);
    const auto c = check(r, in);
    CHECK(c.d.signed_volume == Approx(1.0));
    CHECK(r.surface.facet_count() == 12);
}

TEST_CASE("arrangement union: an open shell is left as it is", "[intersect][arrangement]")
{
    const std::vector<BoxSpec> list{BoxSpec{{0, 0, 0}, {1, 1, 1}}, BoxSpec{{0.5, 0.5, 0.5}, {1.5, 1.5, 1.5}}};
    auto in = boxes(list);
    in.triangles.pop_back(); // the second box loses a facet
    in.part.pop_back();
    const auto r = remove_intersections(in);
    CHECK(r.report.count("open_facets_untouched") == 11);
    CHECK(r.surface.facet_count() == 23);
    CHECK_FALSE(r.report.warnings.empty());
}

TEST_CASE("arrangement union: new points are rounded to float without new intersections",
          "[intersect][arrangement]")
{
    // A thin tilted box through a cube: its intersection points are not floats.
    const std::vector<BoxSpec> cube{BoxSpec{{0, 0, 0}, {1, 1, 1}}};
    const std::vector<BoxSpec> thin{BoxSpec{{-0.5, 0.3, 0.3}, {1.5, 0.3001, 0.7}}};
    IndexedSoup in = boxes(cube);
    IndexedSoup t = boxes(thin);
    const double a = 0.1;
    for (auto& p : t.positions)
        p = Vec3{p.x, p.y * std::cos(a) - p.z * std::sin(a) + 0.1, p.y * std::sin(a) + p.z * std::cos(a)};
    auto to_float = intersect::float_value;
    for (auto& p : t.positions)
        p = Vec3{to_float(p.x), to_float(p.y), to_float(p.z)};
    fixtures::append_part(in, t, 1, "thin");
    const auto r = remove_intersections(in);
    INFO("float_input " << r.report.count("float_input") << " rounded " << r.report.count("rounded_to_float")
                        << " kept_double " << r.report.count("kept_double") << " other "
                        << r.report.count("rounded_to_other_float"));
    for (const auto& p : r.surface.positions)
        for (int k = 0; k < 3; ++k)
            CHECK(intersect::float_value(p[k]) == p[k]);
    CHECK(intersect::self_intersections(r.surface.positions, r.surface.triangles).empty());
    CHECK(r.report.count("rounded_to_float") > 0);
    const auto d = diagnose(r.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.degenerate_facets == 0);
}

TEST_CASE("arrangement union: a double input is rounded to float with round_inputs_to_float",
          "[intersect][arrangement]")
{
    // Two crossing boxes with coordinates float32 cannot hold (1/3, 0.1...): without the option
    // only the exact new points are checked and every input point keeps its double value; with it
    // every point is a float afterwards, and the float surface is still clean and closed.
    const std::vector<BoxSpec> list = {{{0, 0, 0}, {1.0 / 3.0, 0.7, 0.9}}, {{0.1, 0.2, -0.3}, {0.6, 1.1, 0.4}}};
    const auto in = boxes(list);
    const auto not_float = [](const IndexedSoup& s) {
        std::size_t n = 0;
        for (const auto& p : s.positions)
            n += intersect::float_value(p.x) != p.x || intersect::float_value(p.y) != p.y ||
                 intersect::float_value(p.z) != p.z;
        return n;
    };
    REQUIRE(not_float(in) > 0);
    const auto kept = remove_intersections(in);
    CHECK(kept.report.count("float_input") == 0);
    CHECK(not_float(kept.surface) > 0);

    IntersectionOptions o;
    o.round_inputs_to_float = true;
    const auto r = remove_intersections(in, o);
    CHECK(not_float(r.surface) == 0);
    CHECK(intersect::self_intersections(r.surface.positions, r.surface.triangles).empty());
    const auto d = diagnose(r.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.degenerate_facets == 0);
    // Rounding moves points by at most one float step of the coordinates (< 1e-7 here).
    CHECK(d.signed_volume == Approx(box_union_volume(list)).epsilon(1e-6));
    CHECK(max_distance_to_input(r.surface, in) < 1e-7);
}

TEST_CASE("arrangement union: step 6 removes cut slivers without moving the surface", "[intersect][arrangement]")
{
    // A cube and a box crossing it at a shallow angle (rotated 0.02 rad about x, its top face
    // nearly parallel to the cube's): the curves cross the facets' diagonals close to each other
    // and to corners, which leaves needles in the constrained triangulations of the cut facets.
    const std::vector<BoxSpec> cube{BoxSpec{{0, 0, 0}, {1, 1, 1}}};
    const std::vector<BoxSpec> slab{BoxSpec{{0.2001, -0.5, 0.5}, {1.7, 1.5, 1.0}}};
    IndexedSoup in = boxes(cube);
    IndexedSoup t = boxes(slab);
    const double a = 0.02;
    for (auto& p : t.positions)
        p = Vec3{p.x, 0.5 + (p.y - 0.5) * std::cos(a) - (p.z - 1.0) * std::sin(a),
                 1.0 + (p.y - 0.5) * std::sin(a) + (p.z - 1.0) * std::cos(a) + 0.0004};
    fixtures::append_part(in, t, 1, "slab");
    IntersectionOptions without;
    without.improve_cut_facets = false;
    const auto r0 = remove_intersections(in, without);
    const auto r1 = remove_intersections(in);
    auto slivers = [](const IndexedSoup& s) {
        std::size_t n = 0;
        for (const auto& tr : s.triangles)
            n += intersect::is_sliver(s.positions, tr);
        return n;
    };
    INFO("slivers " << slivers(r0.surface) << " -> " << slivers(r1.surface) << ", collapses "
                    << r1.report.count("step6_collapses") << ", flips " << r1.report.count("step6_flips")
                    << ", reverted " << r1.report.count("step6_reverted"));
    const auto c0 = check(r0, in);
    const auto c1 = check(r1, in);
    CHECK(c1.d.nonmanifold_edges == 0);
    CHECK(r1.report.count("step6_reverted") == 0);
    CHECK(r1.report.count("step6_slivers_before") == Approx(static_cast<double>(slivers(r0.surface))));
    CHECK(slivers(r0.surface) > 0);
    CHECK(slivers(r1.surface) < slivers(r0.surface));
    CHECK(r1.report.count("step6_slivers_after") < r1.report.count("step6_slivers_before"));
    CHECK(r1.surface.triangles.size() <= r0.surface.triangles.size());
    CHECK(c1.d.signed_volume == Approx(c0.d.signed_volume).epsilon(1e-9));
    // the intersection curves are still where they were: same set of curve end points
    const auto* k0 = r0.report.find_flagged("intersection_curve");
    const auto* k1 = r1.report.find_flagged("intersection_curve");
    REQUIRE(k0);
    REQUIRE(k1);
    CHECK(k1->item_count() == k0->item_count());
}

TEST_CASE("arrangement union: crossing cuts in one facet while new points are added",
          "[intersect][arrangement]")
{
    // Three bars along x and three along y through the top of a cube: each cut facet holds
    // cuts that cross each other, so its triangulation makes points (lifted from 2D) while
    // vertex_of() appends the facet's new points. Under ASan this read freed memory when the
    // facet's corners were held by reference into the growing point list
    // (manifold/openscad-nonmanifold-crash.obj.stl showed it first).
    std::vector<BoxSpec> list = {{{0, 0, 0}, {1, 1, 1}}};
    const double xs[3][2] = {{0.12, 0.27}, {0.41, 0.53}, {0.66, 0.83}};
    const double ys[3][2] = {{0.07, 0.22}, {0.36, 0.49}, {0.61, 0.78}};
    for (int i = 0; i < 3; ++i) {
        list.push_back({{xs[i][0], -0.5, 0.5 + 0.03 * i}, {xs[i][1], 1.5, 1.5 - 0.02 * i}});
        list.push_back({{-0.5, ys[i][0], 0.55 + 0.03 * i}, {1.5, ys[i][1], 1.45 - 0.02 * i}});
    }
    const auto in = boxes(list);
    const auto r = remove_intersections(in);
    const auto c = check(r, in);
    CHECK(r.report.count("facets_cut") > 0);
    CHECK(c.d.nonmanifold_edges == 0);
    CHECK(c.d.signed_volume == Approx(box_union_volume(list)).epsilon(1e-12));
}

namespace {

double area_of(const IndexedSoup& s)
{
    double a = 0.0;
    for (const auto& t : s.triangles)
        a += 0.5 * glm::length(glm::cross(s.positions[t[1]] - s.positions[t[0]], s.positions[t[2]] - s.positions[t[0]]));
    return a;
}

IndexedSoup welded_input(const TriangleSoup& raw)
{
    IndexedSoup s;
    std::map<std::array<double, 3>, std::uint32_t> id;
    for (std::size_t f = 0; f < raw.facet_count(); ++f) {
        Tri t{};
        for (int c = 0; c < 3; ++c) {
            const Vec3& p = raw.points[raw.corner(f, c)];
            const auto [it, fresh] = id.try_emplace({p.x + 0.0, p.y + 0.0, p.z + 0.0}, static_cast<std::uint32_t>(s.positions.size()));
            if (fresh)
                s.positions.push_back(p);
            t[static_cast<std::size_t>(c)] = it->second;
        }
        s.triangles.push_back(t);
    }
    return s;
}

// The repaired surface as a float32 STL holds it: closed, no self-intersecting pair (exact, on
// the float coordinates), every point a float, the area and every point kept.
void check_float_output(const std::string& model, bool check_distance)
{
    const TriangleSoup raw = read_model(fixtures::corpus(model));
    RepairOptions o;
    o.intersections.round_inputs_to_float = true; // as the CLI does for STL output
    const auto run = run_repair(raw, o);
    const auto& rep = run.reports.back();
    INFO(model << ": rounding rounds " << rep.count("rounding_rounds") << ", near merges "
               << rep.count("rounding_near_merges") << ", unresolved " << rep.count("unresolved_facets"));
    CHECK(rep.count("unresolved_facets") == 0);
    // as a checker of the STL sees it: vertices welded by coordinates
    IndexedSoup welded = welded_input(fixtures::to_soup(run.surface));
    CHECK(intersect::self_intersections(welded.positions, welded.triangles).empty());
    const auto d = diagnose(run.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.degenerate_facets == 0);
    for (const auto& p : run.surface.positions)
        for (int k = 0; k < 3; ++k)
            CHECK(intersect::float_value(p[k]) == p[k]);
    // the union's area in double precision (no rounding): rounding moves points by a float step
    RepairOptions exact = o;
    exact.intersections.round_to_float = false;
    exact.intersections.round_inputs_to_float = false;
    const auto ref = run_repair(raw, exact);
    CHECK(area_of(run.surface) == Approx(area_of(ref.surface)).epsilon(1e-4));
    const IndexedSoup in = welded_input(raw);
    if (check_distance) // O(output x input points)
        CHECK(max_distance_to_input(run.surface, in) < 1e-6);
}

} // namespace

TEST_CASE("arrangement union: thingi10k/1004825 stays free of intersections as float32 (a new vertex a "
          "float step from its neighbour is merged into it)",
          "[intersect][arrangement][corpus]")
{
    // Ten crossing parts, clean in double; rounded to float32, intersection points a float step
    // from an input vertex in a plane of coplanar facets made 210 intersecting pairs that no
    // float value nearby removed.
    check_float_output("thingi10k/1004825.stl", true);
}

TEST_CASE("arrangement union: trimesh/cycloidal stays free of intersections as float32 (the snap search "
          "runs again after the collapse of points that round together)",
          "[intersect][arrangement][corpus][slow]")
{
    // 100 gear teeth crossing each other (43 k facets, ~20 s in Release): 6 intersecting pairs
    // were left where the collapse of points rounding to one value moved facets onto others.
    check_float_output("trimesh/cycloidal.ply.stl", false);
}

TEST_CASE("arrangement union: openfoam/buildings stays free of intersections as float32 (near vertices "
          "merged within 1e-5 of the diagonal where two float steps were not enough)",
          "[intersect][arrangement][corpus][slow]")
{
    // 26 crossing buildings (400 k facets, double OBJ, ~30 s twice in Release): a cluster of cut
    // facets 1e-4 to 1e-2 across at z = 40 folded when its corners were rounded (22 pairs), and
    // 14 patches stayed unclassified (their seed's double normal had the wrong sign).
    check_float_output("openfoam/buildings.obj.gz", false);
}
