// Per-stage tests on small fixtures built for the figures of Ito & Nakahashi 2002 (§4.1-4.2).
#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numbers>

#include "engine/core/error.h"
#include "engine/io/read.h"
#include "engine/pipeline.h"
#include "engine/repair/aspect.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/gaps.h"
#include "engine/repair/orient.h"
#include "engine/repair/overlap.h"
#include "engine/repair/separate.h"
#include "engine/repair/sticking.h"
#include "engine/repair/weld.h"
#include "fixtures.h"

using namespace engine;

namespace {

double area_of(const IndexedSoup& s)
{
    return diagnose(s).area;
}

IndexedSoup make(std::vector<Vec3> p, std::vector<Tri> t)
{
    IndexedSoup s;
    s.positions = std::move(p);
    s.triangles = std::move(t);
    return s;
}

// The unit cube split into 2x2 quads per face would be nicer; a closed box of 12 facets is
// enough for most cases.
IndexedSoup cube()
{
    return fixtures::cube_surface();
}

IndexedSoup without(IndexedSoup s, std::vector<std::size_t> drop)
{
    std::sort(drop.rbegin(), drop.rend());
    for (const auto f : drop)
        s.triangles.erase(s.triangles.begin() + static_cast<std::ptrdiff_t>(f));
    return s;
}

struct StopNow final : Progress
{
    void begin_phase(std::string_view, std::uint64_t) override {}
    void advance(std::uint64_t) override {}
    bool stop_requested() const noexcept override { return true; }
};

// An octahedron-based sphere (subdivided twice), closed and outward.
IndexedSoup sphere(int levels, double radius = 1.0, Vec3 centre = {0, 0, 0})
{
    IndexedSoup s = make({{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}},
                         {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}});
    for (int l = 0; l < levels; ++l) {
        std::vector<Tri> next;
        std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
        auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
            const auto key = std::minmax(a, b);
            auto it = mid.find(key);
            if (it != mid.end())
                return it->second;
            s.positions.push_back(glm::normalize((s.positions[a] + s.positions[b]) * 0.5));
            const auto id = static_cast<std::uint32_t>(s.positions.size() - 1);
            mid[key] = id;
            return id;
        };
        for (const auto& t : s.triangles) {
            const auto ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
            next.push_back({t[0], ab, ca});
            next.push_back({ab, t[1], bc});
            next.push_back({ca, bc, t[2]});
            next.push_back({ab, bc, ca});
        }
        s.triangles = next;
    }
    for (auto& p : s.positions)
        p = centre + p * radius;
    return s;
}

} // namespace

// ---- §4.1.1 high aspect ratio -------------------------------------------------------------

TEST_CASE("revise_high_aspect: Fig. 4 isolated flat facet is swapped with its neighbour", "[repair][aspect]")
{
    // a-b is the long edge, c sits 0.01 above it (angle at c ~ 179°), d below, e above.
    const IndexedSoup s = make({{0, 0, 0}, {2, 0, 0}, {1, 0.01, 0}, {1, -1, 0}, {1, 1, 0}},
                               {{0, 1, 2}, {1, 0, 3}, {0, 2, 4}, {2, 1, 4}});
    const auto r = revise_high_aspect(s);
    CHECK(r.report.count("found_isolated") == 1);
    CHECK(r.report.count("swapped") == 1);
    CHECK(diagnose(r.surface).high_aspect_facets == 0);
    CHECK(r.surface.facet_count() == 4);
    CHECK(area_of(r.surface) == Approx(area_of(s)));
    REQUIRE(r.report.find_changed("swapped_diagonal"));
}

TEST_CASE("revise_high_aspect: Fig. 5 connecting needles are removed with their short edge", "[repair][aspect]")
{
    const IndexedSoup s = make({{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}, {1, 1, 0}, {1.0001, 1, 0}},
                               {{0, 1, 5}, {1, 2, 5}, {2, 3, 4}, {3, 0, 4}, {0, 5, 4}, {2, 4, 5}});
    REQUIRE(diagnose(s).high_aspect_facets == 2);
    const auto r = revise_high_aspect(s);
    CHECK(r.report.count("found_connecting") >= 1);
    CHECK(r.report.count("collapsed") == 1);
    CHECK(r.surface.facet_count() == 4);
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.high_aspect_facets == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.area == Approx(4.0));
}

TEST_CASE("revise_high_aspect: a change that would fold is not made, and is reported", "[repair][aspect]")
{
    // The quad a-d-b-c is not convex: the new diagonal c-d would miss a-b and fold a facet.
    const IndexedSoup s = make({{0, 0, 0}, {2, 0, 0}, {1.9, 0.01, 0}, {4, -0.1, 0}},
                               {{0, 1, 2}, {1, 0, 3}});
    REQUIRE(diagnose(s).high_aspect_facets >= 1);
    const auto r = revise_high_aspect(s);
    CHECK(r.report.count("swapped") == 0);
    CHECK(r.surface.triangles == s.triangles);
    REQUIRE(r.report.find_flagged("unrevised_high_aspect"));
}

TEST_CASE("revise_high_aspect: zero-area facet with a repeated vertex is removed", "[repair][aspect]")
{
    IndexedSoup s = cube();
    s.triangles.push_back({0, 0, 1});
    const auto r = revise_high_aspect(s);
    CHECK(r.report.count("found_repeated_vertex") == 1);
    CHECK(r.surface.facet_count() == 12);
    CHECK(diagnose(r.surface).topologically_clean());
}

// ---- §4.1.2 sticking ----------------------------------------------------------------------

TEST_CASE("revise_sticking: Fig. 9 inside protruding pair is swapped away", "[repair][sticking]")
{
    // (a, b, c) faces +z; (b, a, d) has d folded back over it: they face each other.
    const IndexedSoup s = make({{0, 0, 0}, {2, 0, 0}, {1, 1, 0}, {1, 0.5, 0.01}}, {{0, 1, 2}, {1, 0, 3}});
    const auto r = revise_sticking(s);
    CHECK(r.report.count("flagged_edges_before") == 1);
    CHECK(r.report.count("kind_inside_protruding") == 1);
    CHECK(r.report.count("edges_swapped") == 1);
    CHECK(r.report.count("flagged_edges_after") == 0);
    REQUIRE(r.report.find_changed("swapped_edge"));
}

namespace {

// All facet normals of a planar (z = 0) patch point to +z.
bool all_up(const IndexedSoup& s)
{
    for (const auto& t : s.triangles) {
        const Vec3 n = glm::cross(s.positions[t[1]] - s.positions[t[0]], s.positions[t[2]] - s.positions[t[0]]);
        if (!(n.z > 0.0))
            return false;
    }
    return true;
}

// Triangle B C D with a centre node A and one outer facet on each of its edges, in z = 0.
IndexedSoup fig6_patch(Vec3 a)
{
    //           B          C          D             A  X (below BC)  Y            Z
    return make({{0, 0, 0}, {4, 0, 0}, {2, 3.5, 0}, a, {2, -3, 0}, {4.5, 3, 0}, {-0.5, 3, 0}},
                {{0, 1, 3}, {1, 2, 3}, {2, 0, 3}, {1, 0, 4}, {2, 1, 5}, {0, 2, 6}});
}

} // namespace

TEST_CASE("revise_sticking: Fig. 6 a node in the wrong place is moved back", "[repair][sticking]")
{
    // Node A lies in the plane of B, C, D but beyond edge BC: facet (B, C, A) is folded over and
    // faces against all three of its neighbours (a flagged facet surrounded by flagged ones).
    const IndexedSoup s = fig6_patch({2, -0.8, 0});
    REQUIRE_FALSE(all_up(s));
    const auto r = revise_sticking(s);
    CHECK(r.report.count("flagged_edges_before") == 3);
    CHECK(r.report.count("nodes_moved") == 1);
    CHECK(r.report.count("edges_swapped") == 0);
    CHECK(r.report.count("flagged_edges_after") == 0);
    CHECK(r.surface.triangles == s.triangles); // only the node moved
    CHECK(all_up(r.surface));
    const auto* moved = r.report.find_changed("moved_node");
    REQUIRE(moved);
    CHECK(moved->ids == std::vector<std::uint32_t>{3});
    // A now lies inside B C D: the patch covers the area it covers when A is right.
    CHECK(area_of(r.surface) == Approx(area_of(fig6_patch({2, 1.2, 0}))));
}

TEST_CASE("revise_sticking: Fig. 8 an outside protruding facet is revised by swapping its longest edge", "[repair][sticking]")
{
    // Quad A B C D with C reflex, split along the wrong diagonal BD: (D, B, C) lies inside
    // (A, B, D) facing down, against (A, B, D) and the fan (C, B, E), (C, E, F), (C, F, D) beyond
    // it; (B, A, G) and (A, D, H) close the patch so no node has only flagged facets around it
    // (that would be Fig. 6, a node in the wrong place).
    //                       A          B          C          D          E            F
    const IndexedSoup s = make({{0, 0, 0}, {4, 0, 0}, {1, 1, 0}, {0, 4, 0}, {4, 2.5, 0}, {2.5, 4, 0},
                                //  G       H
                                {2, -2, 0}, {-2, 2, 0}},
                               {{0, 1, 3}, {3, 1, 2}, {2, 1, 4}, {2, 4, 5}, {2, 5, 3}, {1, 0, 6}, {0, 3, 7}});
    REQUIRE_FALSE(all_up(s));
    const auto r = revise_sticking(s);
    CHECK(r.report.count("flagged_edges_before") == 3);
    CHECK(r.report.count("kind_outside_protruding") == 3);
    CHECK(r.report.count("edges_swapped") == 1);
    CHECK(r.report.count("nodes_moved") == 0);
    CHECK(r.report.count("flagged_edges_after") == 0);
    CHECK(all_up(r.surface));
    // The longest edge B-D became A-C; nothing overlaps any more (sum of the facets' areas
    // with (A, B, C) and (A, C, D) in place of the overlapping pair).
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.area == Approx(2.0 + 2.0 + 3.75 + 3.375 + 3.75 + 4.0 + 4.0));
    CHECK(r.surface.triangles.size() == s.triangles.size());
    REQUIRE(r.report.find_changed("swapped_edge"));
}

TEST_CASE("revise_sticking: Fig. 7 completely overlapping pair is classified, left to overlap", "[repair][sticking]")
{
    IndexedSoup s = make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}},
                         {{0, 1, 2}, {0, 2, 1}});
    const auto r = revise_sticking(s);
    CHECK(r.report.count("kind_overlapping") == 1);
    REQUIRE(r.report.find_flagged("overlapping_pair"));
}

TEST_CASE("revise_sticking: a clean sphere flags nothing", "[repair][sticking]")
{
    const auto r = revise_sticking(sphere(2));
    CHECK(r.report.count("flagged_edges_before") == 0);
    CHECK(r.surface.triangles == sphere(2).triangles);
}

TEST_CASE("revise_sticking: a swap may not fold a thin V flat (the surface keeps its area)", "[repair][sticking]")
{
    // manifold/Offset1.obj (session 7): three of its sticking swaps turned pairs folded back
    // far into flat pairs over new ground and added 1.1 % to the model's area; the area of
    // every other stage stayed within 0.06 %. A swap may now grow its pair's area by 25 % at most.
    RepairOptions o;
    o.until = "aspect";
    const auto before = run_repair(read_model(fixtures::corpus("manifold/Offset1.obj")), o);
    const auto r = revise_sticking(before.surface);
    const double a0 = r.report.count("area_before"), a1 = r.report.count("area_after");
    REQUIRE(a0 > 0.0);
    CHECK(std::abs(a1 / a0 - 1.0) <= 1e-3);
    CHECK(r.report.count("flagged_edges_before") > 0); // it still has sticking edges to revise
}

// ---- §4.2.1 overlap -----------------------------------------------------------------------

TEST_CASE("remove_overlaps: exact duplicate facets go, the cube stays closed", "[repair][overlap]")
{
    IndexedSoup s = cube();
    s.triangles.push_back(s.triangles[3]);
    s.triangles.push_back(s.triangles[7]);
    const auto r = remove_overlaps(s);
    CHECK(r.report.count("duplicates_removed") == 2);
    CHECK(r.surface.facet_count() == 12);
    CHECK(diagnose(r.surface).topologically_clean());
}

TEST_CASE("remove_overlaps: an opposite copy on a closed cube is removed", "[repair][overlap]")
{
    IndexedSoup s = cube();
    const Tri t = s.triangles[0];
    s.triangles.push_back({t[0], t[2], t[1]});
    const auto r = remove_overlaps(s);
    CHECK(r.surface.facet_count() == 12);
    CHECK(diagnose(r.surface).topologically_clean());
}

TEST_CASE("remove_overlaps: a double-sided sheet keeps one side (never deletes everything)", "[repair][overlap]")
{
    IndexedSoup s = make({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {{0, 1, 2}, {0, 2, 3}});
    s.triangles.push_back({0, 2, 1});
    s.triangles.push_back({0, 3, 2});
    const auto r = remove_overlaps(s);
    CHECK(r.surface.facet_count() == 2);
    CHECK(area_of(r.surface) == Approx(1.0));
}

TEST_CASE("remove_overlaps: Fig. 11 a zone lying on the kept zone is removed", "[repair][overlap]")
{
    // The cube's bottom face covered a second time, triangulated with the other diagonal, as a
    // separate open zone of two facets. Either it is removed (it lies on the cube) or, if the
    // pairing mixes the coincident facets, whatever is not removed is flagged: never silent.
    IndexedSoup s = cube();
    const auto& P = s.positions;
    auto at = [&](double x, double y) {
        for (std::uint32_t v = 0; v < P.size(); ++v)
            if (P[v].x == x && P[v].y == y && P[v].z == 0.0)
                return v;
        return invalid_id;
    };
    const auto a = at(0, 0), b = at(1, 0), c = at(1, 1), d = at(0, 1);
    bool uses_ac = false;
    for (const auto& t : s.triangles)
        for (int k = 0; k < 3; ++k)
            if ((t[static_cast<std::size_t>(k)] == a && t[static_cast<std::size_t>((k + 1) % 3)] == c) ||
                (t[static_cast<std::size_t>(k)] == c && t[static_cast<std::size_t>((k + 1) % 3)] == a))
                uses_ac = true;
    if (uses_ac) {
        s.triangles.push_back({a, d, b});
        s.triangles.push_back({b, d, c});
    } else {
        s.triangles.push_back({a, c, b});
        s.triangles.push_back({a, d, c});
    }
    const auto r = remove_overlaps(s);
    if (r.surface.facet_count() == 12) {
        CHECK(r.report.count("zones_removed") == 1);
        CHECK(diagnose(r.surface).topologically_clean());
        CHECK(area_of(r.surface) == Approx(6.0));
    } else {
        CHECK(r.surface.facet_count() == 14);
        CHECK((r.report.find_flagged("overlap_kept") != nullptr ||
               r.report.find_flagged("overlap_within_zone") != nullptr));
    }
}

TEST_CASE("remove_overlaps: a zone that shares nodes but does not lie on the kept one stays", "[repair][overlap]")
{
    // A tent over the bottom face: shares the edge nodes, but bulges 0.3 out.
    IndexedSoup s = cube();
    std::vector<std::uint32_t> bottom;
    for (std::uint32_t v = 0; v < s.positions.size(); ++v)
        if (s.positions[v].z == 0.0)
            bottom.push_back(v);
    auto at = [&](double x, double y) {
        for (const auto v : bottom)
            if (s.positions[v].x == x && s.positions[v].y == y)
                return v;
        return invalid_id;
    };
    const auto a = at(0, 0), b = at(1, 0), c = at(1, 1), d = at(0, 1);
    s.positions.push_back({0.5, 0.5, -0.3});
    const auto e = static_cast<std::uint32_t>(s.positions.size() - 1);
    s.triangles.push_back({a, b, e});
    s.triangles.push_back({b, c, e});
    s.triangles.push_back({c, d, e});
    s.triangles.push_back({d, a, e});
    const double before = area_of(s);
    const auto r = remove_overlaps(s);
    CHECK(r.report.count("zones_removed") == 0);
    CHECK(r.surface.facet_count() == 16);
    CHECK(area_of(r.surface) == Approx(before));
    CHECK(r.report.find_flagged("overlap_kept") != nullptr);
}

TEST_CASE("remove_overlaps: Fig. 10 two solids on one edge are split into manifold fans", "[repair][overlap]")
{
    IndexedSoup a = cube();
    const IndexedSoup b = fixtures::cube_surface({1, 1, 0});
    // Weld b's vertices onto a's where they coincide (the shared edge x = y = 1).
    const auto base = static_cast<std::uint32_t>(a.positions.size());
    std::vector<std::uint32_t> map(b.positions.size());
    for (std::uint32_t v = 0; v < b.positions.size(); ++v) {
        map[v] = invalid_id;
        for (std::uint32_t u = 0; u < base; ++u)
            if (a.positions[u] == b.positions[v])
                map[v] = u;
        if (map[v] == invalid_id) {
            map[v] = static_cast<std::uint32_t>(a.positions.size());
            a.positions.push_back(b.positions[v]);
        }
    }
    for (const auto& t : b.triangles)
        a.triangles.push_back({map[t[0]], map[t[1]], map[t[2]]});
    REQUIRE(diagnose(a).nonmanifold_edges == 1);
    const auto r = remove_overlaps(a);
    CHECK(r.report.count("vertices_split") == 2);
    CHECK(diagnose(r.surface).topologically_clean());
    CHECK(r.surface.facet_count() == 24);
}

// ---- §4.2.2 gaps --------------------------------------------------------------------------

TEST_CASE("fill_gaps: Fig. 13a/14a a hole in a sphere is covered, sized like its neighbours", "[repair][gaps]")
{
    IndexedSoup s = sphere(3);
    // Remove the cap around +z (a non-planar loop).
    std::vector<std::size_t> cap;
    for (std::size_t f = 0; f < s.triangles.size(); ++f) {
        const auto& t = s.triangles[f];
        if (s.positions[t[0]].z > 0.8 && s.positions[t[1]].z > 0.8 && s.positions[t[2]].z > 0.8)
            cap.push_back(f);
    }
    REQUIRE(cap.size() > 10);
    const IndexedSoup open = without(s, cap);
    REQUIRE(diagnose(open).boundary_edges > 8);
    const auto r = fill_gaps(open);
    CHECK(r.report.count("holes") == 1);
    CHECK(r.report.count("cracks") == 0);
    CHECK(r.report.count("fills_refused_crossing") + r.report.count("fills_refused_fold") == 0);
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.topologically_clean());
    CHECK(d.area == Approx(area_of(s)).epsilon(0.05));
    // Sized like the neighbours: no new facet much bigger than the removed ones.
    double max_removed = 0.0;
    for (const auto f : cap) {
        const auto& t = s.triangles[f];
        max_removed = std::max(max_removed, 0.5 * glm::length(glm::cross(s.positions[t[1]] - s.positions[t[0]],
                                                                          s.positions[t[2]] - s.positions[t[0]])));
    }
    const auto* fill = r.report.find_changed("hole_fill");
    REQUIRE(fill);
    for (const auto f : fill->ids) {
        const auto& t = r.surface.triangles[f];
        const double a = 0.5 * glm::length(glm::cross(r.surface.positions[t[1]] - r.surface.positions[t[0]],
                                                      r.surface.positions[t[2]] - r.surface.positions[t[0]]));
        CHECK(a < 4.0 * max_removed);
    }
}

TEST_CASE("fill_gaps: fills are checked: a crossing fill is flagged, a sheet's back face is not made", "[repair][gaps]")
{
    // The sphere without its cap, and a flat sheet inside it that sticks out through the hole:
    // every cover of the hole is crossed by it (filled, the crossing facets flagged), and the
    // sheet's own "hole" (its boundary) could only be covered by its back face (left open).
    IndexedSoup s = sphere(3);
    std::vector<std::size_t> cap;
    for (std::size_t f = 0; f < s.triangles.size(); ++f) {
        const auto& t = s.triangles[f];
        if (s.positions[t[0]].z > 0.8 && s.positions[t[1]].z > 0.8 && s.positions[t[2]].z > 0.8)
            cap.push_back(f);
    }
    IndexedSoup open = without(s, cap);
    const auto base = static_cast<std::uint32_t>(open.positions.size());
    open.positions.push_back({-0.45, 0, 0.3});
    open.positions.push_back({0.45, 0, 0.3});
    open.positions.push_back({0, 0, 1.5});
    open.positions.push_back({0, 0, 0.1});
    // Two facets (a lone one, sharing no vertex, would be removed as part of no solid).
    open.triangles.push_back({base, base + 1, base + 2});
    open.triangles.push_back({base + 1, base, base + 3});
    const auto r = fill_gaps(open);
    CHECK(r.report.count("holes") == 2);
    CHECK(r.report.count("fills_refused_fold") == 1);
    CHECK(r.report.count("fills_refused_crossing") == 0);
    CHECK(r.report.count("fills_kept_folding_or_crossing") == 1);
    const auto* left = r.report.find_flagged("hole_left_open");
    REQUIRE(left);
    CHECK(left->offsets.size() == 2); // one loop: the sheet's
    CHECK(left->ids.size() == 4);
    // The flagged fill facets are the ones the triangle passes through: they meet its plane
    // y = 0 on both sides, within its reach.
    const auto* crossing = r.report.find_flagged("fill_fold_or_crossing");
    REQUIRE(crossing);
    REQUIRE_FALSE(crossing->ids.empty());
    for (const auto f : crossing->ids) {
        const auto& t = r.surface.triangles[f];
        double lo = 1e300, hi = -1e300;
        for (const auto v : t) {
            lo = std::min(lo, r.surface.positions[v].y);
            hi = std::max(hi, r.surface.positions[v].y);
        }
        CHECK(lo <= 0.0);
        CHECK(hi >= 0.0);
    }
    // The cap is covered; only the sheet's rim stays open.
    CHECK(diagnose(r.surface).boundary_edges == 4);
}

TEST_CASE("fill_gaps: a single flat sheet stays an open sheet (no back face)", "[repair][gaps]")
{
    // Its only "fill" would lie on it, facing the other way: a fold doubling its area.
    const IndexedSoup quad = make({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}}, {{0, 1, 2}, {0, 2, 3}});
    const auto r = fill_gaps(quad);
    CHECK(r.report.count("fills_refused_fold") == 1);
    CHECK(r.surface.triangles == quad.triangles);
    CHECK(area_of(r.surface) == Approx(1.0));
    REQUIRE(r.report.find_flagged("hole_left_open"));
}

TEST_CASE("fill_gaps: a lone facet beside a closed solid is removed, a lone facet alone is kept", "[repair][gaps]")
{
    // admesh/block-remove-unconnected-bad: a stray triangle sharing no vertex with the solid.
    IndexedSoup s = cube();
    fixtures::append_part(s, make({{3, 0, 0}, {4, 0, 0}, {3, 1, 0}}, {{0, 1, 2}}), 0, "");
    s.part.clear(); // all part 0 (append_part gave only the new facet a part entry)
    const auto r = fill_gaps(s);
    CHECK(r.report.count("isolated_facets_removed") == 1);
    CHECK(r.report.count("isolated_area_removed") == Approx(0.5));
    CHECK(r.surface.facet_count() == 12);
    CHECK(diagnose(r.surface).topologically_clean());
    CHECK(area_of(r.surface) == Approx(6.0));
    // A facet that shares a vertex with the solid is not lone: it is the solid's business.
    IndexedSoup touching = cube();
    touching.positions.push_back({2, 0, 0});
    touching.positions.push_back({2, 1, 0});
    touching.triangles.push_back({1, 8, 9});
    CHECK(fill_gaps(touching).report.count("isolated_facets_removed") == 0);
    // Nothing else: the facet is the model (stl-models/broken/singleFace).
    const IndexedSoup single = make({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}});
    const auto alone = fill_gaps(single);
    CHECK(alone.report.count("isolated_facets_removed") == 0);
    CHECK(alone.surface.facet_count() == 1);
}

TEST_CASE("fill_gaps: a big non-planar loop is cut into pieces and covered without crossings", "[repair][gaps]")
{
    // A finer sphere, a wide cap removed: the loop has more nodes than one dynamic programme takes.
    IndexedSoup s = sphere(5);
    std::vector<std::size_t> cap;
    for (std::size_t f = 0; f < s.triangles.size(); ++f) {
        const auto& t = s.triangles[f];
        if (s.positions[t[0]].z > 0.5 && s.positions[t[1]].z > 0.5 && s.positions[t[2]].z > 0.5)
            cap.push_back(f);
    }
    const IndexedSoup open = without(s, cap);
    const auto r = fill_gaps(open);
    REQUIRE(r.report.count("holes") == 1);
    const auto* hole = r.report.find_flagged("hole");
    REQUIRE(hole);
    CHECK(hole->ids.size() > GapOptions{}.max_dp_nodes);
    CHECK(r.report.count("fills_refused_crossing") + r.report.count("fills_refused_fold") == 0);
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.topologically_clean());
    // The cover spans the rim (radius ~0.87 at z ~0.5): at least about the flat disc, at most
    // about the cap that was removed.
    const double fill = r.report.count("hole_fill_area");
    CHECK(fill > 0.95 * std::numbers::pi * 0.75);
    CHECK(fill < 1.05 * (area_of(s) - area_of(open)));
}

TEST_CASE("fill_gaps: a missing cube face is a hole and is covered", "[repair][gaps]")
{
    const IndexedSoup s = without(cube(), {0, 1});
    const auto r = fill_gaps(s);
    CHECK(r.report.count("holes") >= 1);
    CHECK(diagnose(r.surface).topologically_clean());
    CHECK(area_of(r.surface) == Approx(6.0));
}

// A cube whose facet edge u-v carries extra nodes on one side only (T-junctions).
IndexedSoup cube_with_t_junction(int extra)
{
    IndexedSoup s = cube();
    // Find two facets sharing an edge.
    const Tri t0 = s.triangles[0];
    const std::uint32_t u = t0[0], v = t0[1], w = t0[2];
    std::vector<std::uint32_t> mids;
    for (int i = 1; i <= extra; ++i) {
        const double f = static_cast<double>(i) / (extra + 1);
        s.positions.push_back(s.positions[u] * (1 - f) + s.positions[v] * f);
        mids.push_back(static_cast<std::uint32_t>(s.positions.size() - 1));
    }
    // Facet 0 (u, v, w) becomes a fan (u, m1, w), (m1, m2, w), ..., (mk, v, w).
    std::vector<std::uint32_t> chain{u};
    chain.insert(chain.end(), mids.begin(), mids.end());
    chain.push_back(v);
    s.triangles.erase(s.triangles.begin());
    for (std::size_t i = 0; i + 1 < chain.size(); ++i)
        s.triangles.push_back({chain[i], chain[i + 1], w});
    return s;
}

TEST_CASE("fill_gaps: Fig. 13b/14b a crack with T-junctions (more nodes on one side) is closed", "[repair][gaps]")
{
    for (int extra : {1, 3}) {
        INFO("extra nodes " << extra);
        const IndexedSoup s = cube_with_t_junction(extra);
        REQUIRE(diagnose(s).boundary_edges == static_cast<std::size_t>(extra + 2));
        const auto r = fill_gaps(s);
        CHECK(r.report.count("cracks") == 1);
        CHECK(r.report.count("holes") == 0);
        CHECK(r.report.count("cracks_closed") == 1);
        const Diagnosis d = diagnose(r.surface);
        CHECK(d.topologically_clean());
        CHECK(d.area == Approx(6.0));
        CHECK(r.surface.facet_count() == s.facet_count() + static_cast<std::size_t>(extra));
    }
}

TEST_CASE("fill_gaps: Fig. 12 nodes across a tiny gap are merged", "[repair][gaps]")
{
    // A cube whose top face is shifted by 1e-9 (not welded): the seams are closed by merging.
    IndexedSoup s = cube();
    const auto n = static_cast<std::uint32_t>(s.positions.size());
    std::vector<std::uint32_t> copy(n, invalid_id);
    for (auto& t : s.triangles) {
        const bool top = s.positions[t[0]].z == 1.0 && s.positions[t[1]].z == 1.0 && s.positions[t[2]].z == 1.0;
        if (!top)
            continue;
        for (auto& v : t) {
            if (copy[v] == invalid_id) {
                copy[v] = static_cast<std::uint32_t>(s.positions.size());
                s.positions.push_back(s.positions[v] + Vec3(1e-9, 0, 0));
            }
            v = copy[v];
        }
    }
    REQUIRE(diagnose(s).boundary_edges == 8);
    const auto r = fill_gaps(s);
    CHECK(r.report.count("nodes_merged") == 4);
    CHECK(r.report.count("facets_added") == 0);
    CHECK(std::abs(r.report.count("merge_area_change", 1.0)) < 1e-6); // a 1e-9 move adds nothing
    CHECK(diagnose(r.surface).topologically_clean());
}

// A pot of radius 1.1 (closed bottom, open top) and a conical lid of radius 1.0 whose rim lies
// in the pot's rim plane: a ring-shaped gap 0.1 wide between two loops of n nodes each, the
// common3d/teapot.obj case. The nodes across the ring are closer than the rims' edges (0.26), so
// the paper's merge would pull one rim onto the other.
IndexedSoup pot_and_lid(std::uint32_t n)
{
    IndexedSoup s;
    auto ring = [&](double radius, double z) {
        const auto first = static_cast<std::uint32_t>(s.positions.size());
        for (std::uint32_t i = 0; i < n; ++i) {
            const double a = 2.0 * std::numbers::pi * i / n;
            s.positions.push_back({radius * std::cos(a), radius * std::sin(a), z});
        }
        return first;
    };
    const std::uint32_t lid = ring(1.0, 1.0), top = ring(1.1, 1.0), bottom = ring(1.1, 0.0);
    const auto apex = static_cast<std::uint32_t>(s.positions.size());
    s.positions.push_back({0, 0, 1.2});
    const auto base = static_cast<std::uint32_t>(s.positions.size());
    s.positions.push_back({0, 0, 0});
    for (std::uint32_t i = 0; i < n; ++i) {
        const std::uint32_t j = (i + 1) % n;
        s.triangles.push_back({apex, lid + i, lid + j});
        s.triangles.push_back({bottom + i, bottom + j, top + j});
        s.triangles.push_back({bottom + i, top + j, top + i});
        s.triangles.push_back({base, bottom + j, bottom + i});
    }
    return s;
}

TEST_CASE("fill_gaps: a ring-shaped gap between two rims is filled, not closed by dragging a rim", "[repair][gaps]")
{
    const IndexedSoup s = pot_and_lid(24);
    REQUIRE(diagnose(s).boundary_edges == 48);
    const auto r = fill_gaps(s);
    CHECK(r.report.count("nodes_merged") == 0);
    CHECK(r.report.count("loop_pairs_bridged") == 1);
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.topologically_clean());
    // The ring between the two 24-gons, and nothing else: the area added is the fill's.
    const double ring = 0.5 * 24 * std::sin(2.0 * std::numbers::pi / 24) * (1.1 * 1.1 - 1.0);
    CHECK(r.report.count("hole_fill_area") == Approx(ring).epsilon(1e-6));
    CHECK(d.area == Approx(area_of(s) + ring).epsilon(1e-9));
    for (std::size_t v = 0; v < s.positions.size(); ++v)
        CHECK(r.surface.positions[v] == s.positions[v]); // no rim moved
}

// A narrow ring (a crack by the rule: 0.1 wide, rims of 8 edges of 0.77) whose pot has a lip
// 0.05 below its rim: merging across the ring would move a node twice as far as the lip facets
// reach and fold them (trimesh/teapot.stl). The rims are bridged and the ring filled instead.
TEST_CASE("fill_gaps: a narrow ring whose rim facets are shorter than the ring is bridged, not merged", "[repair][gaps]")
{
    const std::uint32_t n = 8;
    IndexedSoup s = pot_and_lid(n);
    // Cut the pot wall at z = 0.95: the top ring (ids n..2n-1) now stands on a lip 0.05 tall.
    const auto lip = static_cast<std::uint32_t>(s.positions.size());
    for (std::uint32_t i = 0; i < n; ++i) {
        Vec3 p = s.positions[n + i];
        p.z = 0.95;
        s.positions.push_back(p);
    }
    std::vector<Tri> tris;
    for (const auto& t : s.triangles) {
        const bool wall = std::any_of(t.begin(), t.end(), [&](auto v) { return v >= n && v < 2 * n; }) &&
                          std::any_of(t.begin(), t.end(), [&](auto v) { return v >= 2 * n && v < 3 * n; });
        if (!wall)
            tris.push_back(t);
    }
    for (std::uint32_t i = 0; i < n; ++i) {
        const std::uint32_t j = (i + 1) % n;
        const std::uint32_t bi = 2 * n + i, bj = 2 * n + j, ti = n + i, tj = n + j;
        for (const auto& [lo_i, lo_j, hi_i, hi_j] :
             {std::array{bi, bj, lip + i, lip + j}, std::array{lip + i, lip + j, ti, tj}}) {
            tris.push_back({lo_i, lo_j, hi_j});
            tris.push_back({lo_i, hi_j, hi_i});
        }
    }
    s.triangles = tris;
    REQUIRE(diagnose(s).boundary_edges == 2 * n);
    const auto r = fill_gaps(s);
    CHECK(r.report.count("nodes_merged") == 0);
    CHECK(r.report.count("loop_pairs_bridged") == 1);
    CHECK(r.report.count("cracks") == 0);
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.topologically_clean());
    const double ring = 0.5 * n * std::sin(2.0 * std::numbers::pi / n) * (1.1 * 1.1 - 1.0);
    CHECK(r.report.count("hole_fill_area") == Approx(ring).epsilon(1e-6));
    CHECK(d.area == Approx(area_of(s) + ring).epsilon(1e-9));
    for (std::size_t v = 0; v < s.positions.size(); ++v)
        CHECK(r.surface.positions[v] == s.positions[v]); // no rim moved
}

// thingi10k/100072: a slot whose wall meets the face at x = -5 along two zero-width slits; the
// slit tips are 4 apart, as far as the loop's shortest edge, but only 0.34 from their own
// neighbours. Merging them dragged a node across the face (+86 area); now only the coincident
// nodes (1e-14 apart) merge.
TEST_CASE("fill_gaps: thingi10k/100072 slit tips are not merged across the face", "[repair][gaps]")
{
    RepairOptions o;
    o.until = "gaps";
    const auto run = run_repair(read_model(fixtures::corpus("thingi10k/100072.stl")), o);
    const StageReport& gaps = run.reports.back();
    REQUIRE(gaps.stage == "gaps");
    CHECK(gaps.count("nodes_merged") > 0);
    CHECK(std::abs(gaps.count("merge_area_change")) < 1e-6 * gaps.count("area_before"));
    const Diagnosis d = diagnose(run.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(std::abs(d.area - gaps.count("area_before") - gaps.count("hole_fill_area")) <
          1e-3 * gaps.count("area_before"));
}

// ---- §4.2.3 orientation -------------------------------------------------------------------

TEST_CASE("orient_surface: Fig. 15 flipped facets and an inside-out cube are made outward", "[repair][orient]")
{
    IndexedSoup s = cube();
    std::swap(s.triangles[2][1], s.triangles[2][2]);
    std::swap(s.triangles[5][1], s.triangles[5][2]);
    REQUIRE(diagnose(s).inconsistent_edges > 0);
    auto r = orient_surface(s);
    CHECK(diagnose(r.surface).topologically_clean());
    CHECK(diagnose(r.surface).signed_volume == Approx(1.0));
    IndexedSoup inside_out = cube();
    for (auto& t : inside_out.triangles)
        std::swap(t[1], t[2]);
    r = orient_surface(inside_out);
    CHECK(diagnose(r.surface).signed_volume == Approx(1.0));
    CHECK(r.report.count("shells_turned") == 1);
}

TEST_CASE("orient_surface: an enclosed cavity shell faces inward", "[repair][orient]")
{
    IndexedSoup s = sphere(2, 2.0);
    const IndexedSoup inner = sphere(2, 0.5);
    const auto base = static_cast<std::uint32_t>(s.positions.size());
    s.positions.insert(s.positions.end(), inner.positions.begin(), inner.positions.end());
    for (const auto& t : inner.triangles)
        s.triangles.push_back({t[0] + base, t[1] + base, t[2] + base}); // outward: wrong for a cavity
    const auto r = orient_surface(s);
    CHECK(r.report.count("cavities") == 1);
    const double v_outer = diagnose(sphere(2, 2.0)).signed_volume;
    const double v_inner = diagnose(inner).signed_volume;
    CHECK(diagnose(r.surface).signed_volume == Approx(v_outer - v_inner));
}

// ---- contracts ----------------------------------------------------------------------------

TEST_CASE("repair stages: stop when asked, input untouched", "[repair][contract]")
{
    const IndexedSoup s = without(cube(), {0});
    StopNow stop;
    CHECK_THROWS_AS(fill_gaps(s, {}, stop), Cancelled);
    CHECK_THROWS_AS(remove_overlaps(s, {}, stop), Cancelled);
    CHECK_THROWS_AS(orient_surface(s, {}, stop), Cancelled);
    CHECK(s.facet_count() == 11);
}

TEST_CASE("repair stages: bad ids are InvalidInput, bad data is reported", "[repair][contract]")
{
    IndexedSoup s = cube();
    s.triangles.push_back({0, 1, 99});
    CHECK_THROWS_AS(revise_high_aspect(s), InvalidInput);
    CHECK_THROWS_AS(revise_sticking(s), InvalidInput);
    CHECK_THROWS_AS(remove_overlaps(s), InvalidInput);
    CHECK_THROWS_AS(fill_gaps(s), InvalidInput);
    CHECK_THROWS_AS(orient_surface(s), InvalidInput);
    IndexedSoup empty;
    CHECK_NOTHROW(run_repair(fixtures::to_soup(empty)));
}

TEST_CASE("run_repair: runs the stages in order and honours --until", "[repair][pipeline]")
{
    const auto& names = repair_stage_names();
    REQUIRE(names == std::vector<std::string>{"weld", "aspect", "sticking", "overlap", "gaps", "orient",
                                              "intersections"});
    TriangleSoup raw = fixtures::cube_soup();
    raw.points.resize(raw.points.size() - 3); // one facet missing
    const RepairRun all = run_repair(raw);
    REQUIRE(all.reports.size() == 8);
    CHECK(all.reports[6].stage == "orient");
    CHECK(all.reports.back().stage == "intersections");
    CHECK(diagnose(all.surface).topologically_clean());
    RepairOptions ro;
    ro.until = "overlap";
    const RepairRun part = run_repair(raw, ro);
    CHECK(part.reports.back().stage == "overlap");
    for (const auto& r : all.reports)
        if (r.stage != "read" && r.stage != "weld" && r.stage != "intersections") {
            CHECK(r.counts.size() > 0);
            CHECK(r.count("facets_in", -1) >= 0);
            CHECK(r.count("area_after", -1) >= 0);
        }
}

// ---- solids touching along an edge ----------------------------------------------------------

namespace {

// Edges by coordinates (vertices welded by exact position, as meshstats does): {one facet,
// more than two facets}.
std::pair<std::size_t, std::size_t> open_and_touching_by_coordinates(const IndexedSoup& s)
{
    std::map<std::array<double, 3>, std::uint32_t> id;
    std::vector<std::uint32_t> canon(s.positions.size());
    for (std::size_t v = 0; v < s.positions.size(); ++v) {
        const auto& p = s.positions[v];
        canon[v] = id.insert({{p.x, p.y, p.z}, static_cast<std::uint32_t>(id.size())}).first->second;
    }
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
    for (const auto& t : s.triangles)
        for (int c = 0; c < 3; ++c) {
            const auto a = canon[t[static_cast<std::size_t>(c)]], b = canon[t[static_cast<std::size_t>((c + 1) % 3)]];
            ++uses[{std::min(a, b), std::max(a, b)}];
        }
    std::size_t open = 0, touching = 0;
    for (const auto& [e, n] : uses) {
        open += n == 1;
        touching += n > 2;
    }
    return {open, touching};
}

} // namespace

TEST_CASE("separate_touching: two cubes sharing an edge become two closed solids a hair apart", "[repair][separate]")
{
    // The union's output for trimesh/shared.STL: the cubes share the vertices of the edge.
    IndexedSoup s = cube();
    fixtures::append_part(s, fixtures::cube_surface({1, 1, 0}), 0, "");
    for (auto& t : s.triangles)
        for (auto& v : t)
            for (std::uint32_t u = 0; u < v; ++u)
                if (s.positions[u] == s.positions[v]) {
                    v = u;
                    break;
                }
    REQUIRE(open_and_touching_by_coordinates(s) == std::pair<std::size_t, std::size_t>{0, 1});
    const auto r = separate_touching(s);
    CHECK(r.report.count("touching_edges_before") == 1);
    CHECK(r.report.count("touching_edges_after") == 0);
    CHECK(r.report.count("vertices_separated") == 4);
    CHECK(open_and_touching_by_coordinates(r.surface) == std::pair<std::size_t, std::size_t>{0, 0});
    CHECK(diagnose(r.surface).topologically_clean());
    CHECK(area_of(r.surface) == Approx(12.0).epsilon(1e-4));
    CHECK(r.report.count("separation_distance") <= 1e-5 * 3.0 + 1e-12);
    // Each copy moved into its own cube: the cubes no longer meet.
    for (const auto& t : r.surface.triangles)
        for (const auto v : t) {
            const Vec3& p = r.surface.positions[v];
            const bool in_a = p.x <= 1.0 && p.y <= 1.0, in_b = p.x >= 1.0 && p.y >= 1.0;
            CHECK((in_a != in_b));
        }
    // Nothing touches: the surface comes back as it was.
    const auto same = separate_touching(cube());
    CHECK(same.report.count("touching_edges_before") == 0);
    CHECK(same.surface.positions == cube().positions);
}

TEST_CASE("separate_touching: a shared wall triangulated twice and tilted apart is removed", "[repair][separate]")
{
    // Two unit cubes side by side; the wall x = 1 is in both, triangulated along the two
    // different diagonals, and one of its corners is a hair off the plane of the other three
    // (thingi10k/96582 after float rounding): a sliver gap between the two faces, which the
    // union keeps as a cavity touching both cubes along the rim. (Moved the other way the faces
    // overlap by the sliver, and the union would have removed both.)
    for (const double off : {-1e-9}) {
        IndexedSoup s = cube();
        IndexedSoup b = fixtures::cube_surface({1, 0, 0});
        b.triangles[8] = {0, 4, 6}; // the x = 1 face along the other diagonal, still outward
        b.triangles[9] = {0, 6, 2};
        fixtures::append_part(s, b, 0, "");
        s.part.clear(); // all part 0 (append_part gave only b's facets a part entry)
        for (auto& t : s.triangles)
            for (auto& v : t)
                for (std::uint32_t u = 0; u < v; ++u)
                    if (s.positions[u] == s.positions[v]) {
                        v = u;
                        break;
                    }
        s.positions[7].x += off; // (1, 1, 1): shared by both cubes
        REQUIRE(open_and_touching_by_coordinates(s) == std::pair<std::size_t, std::size_t>{0, 4});
        const auto r = separate_touching(s);
        CHECK(r.report.count("sliver_shells_removed") == 1);
        CHECK(r.report.count("sliver_area_removed") == Approx(2.0));
        CHECK(r.report.count("touching_edges_after") == 0);
        CHECK(r.surface.facet_count() == 20);
        CHECK(open_and_touching_by_coordinates(r.surface) == std::pair<std::size_t, std::size_t>{0, 0});
        CHECK(diagnose(r.surface).topologically_clean());
        CHECK(area_of(r.surface) == Approx(10.0).epsilon(1e-6));
    }
    // A real wedge between the two faces (0.1 thick at the corner) is not a sliver: it stays.
    IndexedSoup s = cube();
    IndexedSoup b = fixtures::cube_surface({1, 0, 0});
    b.triangles[8] = {0, 4, 6};
    b.triangles[9] = {0, 6, 2};
    fixtures::append_part(s, b, 0, "");
    s.part.clear();
    for (auto& t : s.triangles)
        for (auto& v : t)
            for (std::uint32_t u = 0; u < v; ++u)
                if (s.positions[u] == s.positions[v]) {
                    v = u;
                    break;
                }
    s.positions[7].x += 0.1;
    CHECK(separate_touching(s).report.count("sliver_shells_removed") == 0);
}

TEST_CASE("run_repair: thingi10k/96582 and 68435 (touching solids) are manifold by coordinates as float32", "[repair][separate]")
{
    // 96582: shared walls tilted apart by the input's rounding (sliver shells); 68435: touching
    // edges a float step or two long, which a move of 1 % of the edge cannot separate.
    // Note: in a Debug (-O0, sanitizer) build the float32 union of 96582 is passed through (47
    // defective edges after its rounding, with main's arrangement.cpp too), so 96582 fails there;
    // Release is what the CLI ships and this checks.
    for (const char* f : {"thingi10k/96582.stl", "thingi10k/68435.stl"}) {
        INFO(f);
        const TriangleSoup raw = read_model(fixtures::corpus(f));
        const double area_in = diagnose(weld_vertices(raw).surface).area;
        RepairOptions o;
        o.intersections.round_to_float = true; // as the CLI does for STL output
        o.intersections.round_inputs_to_float = true;
        const auto run = run_repair(raw, o);
        CHECK(open_and_touching_by_coordinates(run.surface) == std::pair<std::size_t, std::size_t>{0, 0});
        CHECK(diagnose(run.surface).topologically_clean());
        CHECK(std::abs(diagnose(run.surface).area - area_in) < 0.03 * area_in);
    }
}

TEST_CASE("run_repair until orient: closed solids touching along an edge are written manifold (shared.STL, 37825, 52069, 73338)",
          "[repair][separate][corpus]")
{
    // Stage 5's edge table holds the two solids' edges apart (paper §4.2.1); STL cannot, so a
    // run that ends with orient moves them a hair apart as the union stage does. Before this,
    // these four were the only failures of issue 3's set after stages 1-5 (1, 1, 4, 8 edges).
    for (const char* file : {"trimesh/shared.STL", "thingi10k/37825.stl", "thingi10k/52069.stl", "thingi10k/73338.stl"}) {
        INFO(file);
        const TriangleSoup raw = read_model(fixtures::corpus(file));
        RepairOptions o;
        o.until = "orient";
        o.intersections.round_inputs_to_float = true; // as the CLI does for STL output
        const auto run = run_repair(raw, o);
        REQUIRE(run.reports.back().stage == "orient");
        CHECK(run.reports.back().count("touching_edges_before") > 0);
        CHECK(open_and_touching_by_coordinates(run.surface) == std::pair<std::size_t, std::size_t>{0, 0});
        const Diagnosis d = diagnose_written(run.surface, WrittenForm{true, true});
        CHECK(d.boundary_edges + d.nonmanifold_edges + d.inconsistent_edges + d.degenerate_facets == 0);
        CHECK(d.self_intersecting_pairs == 0);
        CHECK(diagnose(run.surface).topologically_clean()); // by index too
        for (const auto& set : run.reports.back().changed) // renumbered for the output the viewer shows
            for (const auto id : set.ids)
                CHECK(id < (set.type == ElementType::Facet ? run.surface.facet_count() : run.surface.vertex_count()));
        const double in = run.reports[2].count("area_before"); // aspect, the first stage
        CHECK(std::abs(d.area - in) <= 0.01 * in);
    }
}

TEST_CASE("run_repair: trimesh/shared.STL (cubes touching along an edge) is manifold by coordinates", "[repair][separate]")
{
    const TriangleSoup raw = read_model(fixtures::corpus("trimesh/shared.STL"));
    RepairOptions o;
    o.intersections.round_inputs_to_float = true; // as the CLI does for STL output
    const auto run = run_repair(raw, o);
    CHECK(open_and_touching_by_coordinates(run.surface) == std::pair<std::size_t, std::size_t>{0, 0});
    CHECK(diagnose(run.surface).topologically_clean());
    auto is_float = [](double x) {
        volatile float f = static_cast<float>(x); // not folded away (docs/architecture.md)
        return static_cast<double>(f) == x;
    };
    for (const auto& p : run.surface.positions) // float32 STL holds every point as it is
        CHECK((is_float(p.x) && is_float(p.y) && is_float(p.z)));
}

