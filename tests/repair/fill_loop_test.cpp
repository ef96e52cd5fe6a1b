// fill_loop(): one chosen boundary loop filled by the gaps stage's hole filler (session 9).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <span>

#include "engine/core/error.h"
#include "engine/io/read.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/fill_loop.h"
#include "engine/repair/gaps.h"
#include "engine/repair/weld.h"
#include "fixtures.h"

using namespace engine;

namespace {

// The boundary loops of a surface whose boundary is a set of simple loops, each in the order a
// fill runs (the reverse of the facet beside each edge).
std::vector<std::vector<std::uint32_t>> boundary_loops(const IndexedSoup& s)
{
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> count; // undirected edge -> uses
    for (const Tri& t : s.triangles)
        for (int c = 0; c < 3; ++c)
        {
            const auto a = t[static_cast<std::size_t>(c)], b = t[static_cast<std::size_t>((c + 1) % 3)];
            ++count[{std::min(a, b), std::max(a, b)}];
        }
    std::map<std::uint32_t, std::uint32_t> next; // fill direction: b -> a for a facet edge a -> b
    for (const Tri& t : s.triangles)
        for (int c = 0; c < 3; ++c)
        {
            const auto a = t[static_cast<std::size_t>(c)], b = t[static_cast<std::size_t>((c + 1) % 3)];
            if (count[{std::min(a, b), std::max(a, b)}] == 1)
                next[b] = a;
        }
    std::vector<std::vector<std::uint32_t>> loops;
    while (!next.empty())
    {
        std::vector<std::uint32_t> loop;
        std::uint32_t v = next.begin()->first;
        while (next.count(v))
        {
            loop.push_back(v);
            const auto w = next[v];
            next.erase(v);
            v = w;
        }
        loops.push_back(loop);
    }
    return loops;
}

// The surface with the fill appended (what the viewer's edit does).
IndexedSoup with_fill(IndexedSoup s, const FillLoopResult& fill)
{
    s.materialize();
    for (const Vec3& p : fill.new_positions)
        s.positions.push_back(p);
    for (std::size_t k = 0; k < fill.facets.size(); ++k)
    {
        s.triangles.push_back(fill.facets[k]);
        s.part.push_back(s.part[fill.like_facet[k]]);
        s.source_facet.push_back(s.source_facet[fill.like_facet[k]]);
    }
    return s;
}

// An n x n grid on the square [0,1]^2 at z = 0, facing +z, without the facets whose centre lies
// within the square [lo, hi]^2: one hole.
IndexedSoup holed_grid(int n, double lo, double hi)
{
    IndexedSoup s;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i)
            s.positions.push_back({double(i) / n, double(j) / n, 0.0});
    auto id = [&](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i)
        {
            const double cx = (i + 0.5) / n, cy = (j + 0.5) / n;
            if (cx > lo && cx < hi && cy > lo && cy < hi)
                continue;
            s.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
            s.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
        }
    return s;
}

const std::vector<std::uint32_t>& ids_of(const StageReport& r, bool changed, const char* kind)
{
    static const std::vector<std::uint32_t> none;
    const ElementSet* set = changed ? r.find_changed(kind) : r.find_flagged(kind);
    return set ? set->ids : none;
}

} // namespace

TEST_CASE("fill_loop: a hole in a grid, unrefined and refined", "[repair][fill_loop]")
{
    // 10 x 10 grid without the 4 x 4 squares in the middle: a 16-edge square loop.
    const IndexedSoup s = holed_grid(10, 0.3, 0.7);
    const auto loops = boundary_loops(s);
    REQUIRE(loops.size() == 2); // the grid's rim and the hole
    const auto hole = *std::min_element(loops.begin(), loops.end(),
                                        [](const auto& a, const auto& b) { return a.size() < b.size(); });
    REQUIRE(hole.size() == 16);

    FillLoopOptions plain;
    plain.refine = false;
    const FillLoopResult fill = fill_loop(s, hole, plain);
    REQUIRE(fill.filled());
    CHECK(fill.facets.size() == 14); // n - 2
    CHECK(fill.new_positions.empty());
    CHECK(fill.fold_check_passed);
    CHECK(fill.crossing_check_passed);
    // The report names the new facets by the ids they get once appended.
    const auto& added = ids_of(fill.report, true, "hole_fill");
    REQUIRE(added.size() == 14);
    for (std::size_t k = 0; k < added.size(); ++k)
        CHECK(added[k] == s.facet_count() + k);
    CHECK(fill.report.find_flagged("fill_folded") == nullptr);
    CHECK(fill.report.find_flagged("fill_crossing") == nullptr);
    CHECK(fill.report.count("fill_area") == Approx(0.16));
    // Appended: only the rim is left open, oriented like the grid (+z).
    const IndexedSoup after = with_fill(s, fill);
    const Diagnosis d = diagnose(after);
    CHECK(d.boundary_edges == 40);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.degenerate_facets == 0);
    CHECK(d.area == Approx(1.0));
    for (const Tri& t : fill.facets)
    {
        const Vec3 n = glm::cross(after.positions[t[1]] - after.positions[t[0]], after.positions[t[2]] - after.positions[t[0]]);
        CHECK(n.z > 0.0);
    }

    // Either way round gives the same facets, oriented the same.
    std::vector<std::uint32_t> reversed(hole.rbegin(), hole.rend());
    const FillLoopResult back = fill_loop(s, reversed, plain);
    REQUIRE(back.filled());
    CHECK(diagnose(with_fill(s, back)).inconsistent_edges == 0);

    // Refined: new vertices inside the square, the same area, still clean.
    const FillLoopResult fine = fill_loop(s, hole);
    REQUIRE(fine.filled());
    CHECK(fine.facets.size() > 14);
    CHECK(!fine.new_positions.empty());
    for (const Vec3& p : fine.new_positions)
    {
        CHECK(p.x > 0.3 - 1e-12);
        CHECK(p.x < 0.7 + 1e-12);
        CHECK(p.z == Approx(0.0).margin(1e-12));
    }
    CHECK(fine.fold_check_passed);
    CHECK(fine.crossing_check_passed);
    const Diagnosis dr = diagnose(with_fill(s, fine));
    CHECK(dr.boundary_edges == 40);
    CHECK(dr.inconsistent_edges == 0);
    CHECK(dr.area == Approx(1.0));
}

TEST_CASE("fill_loop: a fill crossing the surface away from the loop is reported", "[repair][fill_loop]")
{
    // The holed grid and, through the middle of its hole, a separate triangle standing up: not
    // within two rings of the loop (the stage's own check sees only those), but the fill of the
    // hole crosses it.
    IndexedSoup s = holed_grid(10, 0.3, 0.7);
    const auto loops = boundary_loops(s);
    const auto hole = *std::min_element(loops.begin(), loops.end(),
                                        [](const auto& a, const auto& b) { return a.size() < b.size(); });
    const auto base = static_cast<std::uint32_t>(s.vertex_count());
    s.positions.push_back({0.45, 0.5, -0.2});
    s.positions.push_back({0.55, 0.5, -0.2});
    s.positions.push_back({0.5, 0.5, 0.3});
    s.triangles.push_back({base, base + 1, base + 2});
    FillLoopOptions plain;
    plain.refine = false;
    const FillLoopResult fill = fill_loop(s, hole, plain);
    REQUIRE(fill.filled());
    CHECK(fill.fold_check_passed);
    CHECK(!fill.crossing_check_passed);
    const auto& crossing = ids_of(fill.report, false, "fill_crossing");
    CHECK(!crossing.empty());
    for (const auto f : crossing)
        CHECK(f >= s.facet_count());
    CHECK(fill.report.count("crossing_check_passed", -1.0) == 0.0);
    // Without the spike the same loop passes (the check is what failed, not the fill).
    s.triangles.pop_back();
    s.positions.resize(base);
    CHECK(fill_loop(s, hole, plain).crossing_check_passed);
}

TEST_CASE("fill_loop: a single sheet's rim is left open (every fill folds)", "[repair][fill_loop]")
{
    // One triangle: its only cover is its own back face, folded by 180 degrees along every edge.
    IndexedSoup s;
    s.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    s.triangles = {{0, 1, 2}};
    const std::vector<std::uint32_t> loop = {0, 2, 1};
    const FillLoopResult fill = fill_loop(s, loop);
    CHECK(!fill.filled());
    CHECK(!fill.fold_check_passed);
    CHECK(!fill.why_not.empty());
    CHECK(ids_of(fill.report, false, "hole_left_open").size() == 3);
}

TEST_CASE("fill_loop: bad input is an error, before anything is done", "[repair][fill_loop]")
{
    const IndexedSoup s = holed_grid(4, 0.3, 0.7);
    const std::vector<std::uint32_t> short_loop = {0, 1};
    CHECK_THROWS_AS(fill_loop(s, short_loop), InvalidInput);
    const std::vector<std::uint32_t> out_of_range = {0, 1, 999};
    CHECK_THROWS_AS(fill_loop(s, out_of_range), InvalidInput);
    // 6-7-12: edge 6-7 is inside the grid (two facets), not a boundary edge.
    const std::vector<std::uint32_t> inner = {6, 7, 12};
    CHECK_THROWS_WITH(fill_loop(s, inner), Catch::Contains("not a boundary edge"));
    FillLoopOptions none;
    none.rings = 0;
    const auto loops = boundary_loops(s);
    CHECK_THROWS_AS(fill_loop(s, loops[0], none), InvalidInput);
}

TEST_CASE("fill_loop: the bent hole of a cube without two adjacent sides", "[repair][fill_loop]")
{
    // One 6-vertex loop bent round the edge x = z = 1: not planar, the fill must follow it.
    IndexedSoup s = fixtures::cube_surface();
    std::vector<Tri> kept;
    for (const Tri& t : s.triangles)
    {
        auto all = [&](int axis) {
            return s.positions[t[0]][axis] == 1.0 && s.positions[t[1]][axis] == 1.0 && s.positions[t[2]][axis] == 1.0;
        };
        if (!all(2) && !all(0))
            kept.push_back(t);
    }
    s.triangles = kept;
    const auto loops = boundary_loops(s);
    REQUIRE(loops.size() == 1);
    REQUIRE(loops[0].size() == 6);
    FillLoopOptions plain;
    plain.refine = false;
    const FillLoopResult fill = fill_loop(s, loops[0], plain);
    REQUIRE(fill.filled());
    CHECK(fill.facets.size() == 4);
    CHECK(fill.fold_check_passed);
    CHECK(fill.crossing_check_passed);
    const Diagnosis d = diagnose(with_fill(s, fill));
    CHECK(d.topologically_clean());
    CHECK(d.signed_volume > 0.49);
}

TEST_CASE("fill_loop: corpus holes (admesh hourglass, libigl camelhead)", "[repair][fill_loop][corpus]")
{
    struct Case
    {
        const char* file;
        std::size_t loop_edges; // of its one hole (MANIFEST: boundary edges, 1 loop)
    };
    for (const Case c : {Case{"admesh/hourglass-fill-holes-bad.stl", 3}, Case{"libigl/camelhead.off.stl", 56}})
    {
        INFO(c.file);
        const IndexedSoup s = weld_vertices(read_model(fixtures::corpus(c.file))).surface;
        const Diagnosis before = diagnose(s);
        REQUIRE(before.boundary_edges == c.loop_edges);
        const auto loops = boundary_loops(s);
        REQUIRE(loops.size() == 1);
        REQUIRE(loops[0].size() == c.loop_edges);
        for (const bool refine : {false, true})
        {
            INFO("refine " << refine);
            FillLoopOptions options;
            options.refine = refine;
            const FillLoopResult fill = fill_loop(s, loops[0], options);
            REQUIRE(fill.filled());
            if (!refine)
                CHECK(fill.facets.size() == c.loop_edges - 2);
            // The gaps stage on the whole surface (its one loop, the same settings) makes the
            // same fill, and flags it exactly when fill_loop's checks fail.
            GapOptions gap;
            gap.merge_nodes = false;
            gap.close_cracks = false;
            gap.crack_ratio = 0.0;
            gap.refine = refine;
            const GapResult stage = fill_gaps(s, gap);
            const auto& stage_fill = ids_of(stage.report, true, "hole_fill");
            CHECK(stage_fill.size() == fill.facets.size());
            if (!refine)
            {
                auto key = [](Tri t) { std::sort(t.begin(), t.end()); return t; };
                std::vector<Tri> ours, theirs;
                for (const Tri& t : fill.facets)
                    ours.push_back(key(t));
                for (const auto f : stage_fill)
                    theirs.push_back(key(stage.surface.triangles[f]));
                std::sort(ours.begin(), ours.end());
                std::sort(theirs.begin(), theirs.end());
                CHECK(ours == theirs);
            }
            const bool stage_flagged = !ids_of(stage.report, false, "fill_fold_or_crossing").empty();
            INFO("folded " << ids_of(fill.report, false, "fill_folded").size() << ", crossing "
                           << ids_of(fill.report, false, "fill_crossing").size() << ", stage flagged "
                           << ids_of(stage.report, false, "fill_fold_or_crossing").size());
            CHECK(stage_flagged == !(fill.fold_check_passed && fill.crossing_check_passed));
            // camelhead's 56-edge neck unrefined folds onto the neck at some loop edges; refined
            // (and the hourglass's triangle) it passes both.
            const bool expect_pass = refine || c.loop_edges == 3;
            CHECK(fill.fold_check_passed == expect_pass);
            CHECK(fill.crossing_check_passed);
            CHECK(ids_of(fill.report, true, "hole_fill").size() == fill.facets.size());
            CHECK(fill.report.count("patch_facets") < static_cast<double>(s.facet_count()));
            const Diagnosis d = diagnose(with_fill(s, fill));
            CHECK(d.boundary_edges == 0);
            CHECK(d.nonmanifold_edges == 0);
            CHECK(d.inconsistent_edges == before.inconsistent_edges);
            CHECK(d.degenerate_facets == before.degenerate_facets);
            CHECK(d.area > before.area);
        }
    }
}

TEST_CASE("fill_loop: a refined planar fill is Delaunay and sized like its rim", "[repair][fill_loop]")
{
    // A 40 x 40 grid without its middle 24 x 24 squares: a 96-edge loop (cut into pieces of <= 32
    // nodes first), refined to the rim's edge size. Lawson's flips run until no edge fails, so
    // every edge inside the fill must satisfy the empty-circle test (the two angles facing it sum
    // to at most pi), and the refinement must reach the rim's size, not stop at a few big facets.
    const IndexedSoup s = holed_grid(40, 0.2, 0.8);
    const auto loops = boundary_loops(s);
    const auto hole = *std::min_element(loops.begin(), loops.end(),
                                        [](const auto& a, const auto& b) { return a.size() < b.size(); });
    REQUIRE(hole.size() == 96);
    const FillLoopResult fill = fill_loop(s, hole);
    REQUIRE(fill.filled());
    CHECK(fill.fold_check_passed);
    CHECK(fill.crossing_check_passed);
    const IndexedSoup after = with_fill(s, fill);
    const Diagnosis d = diagnose(after);
    CHECK(d.boundary_edges == 160);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.degenerate_facets == 0);
    CHECK(d.area == Approx(1.0));
    // The hole's area 0.36 at the rim's size 1/40: about 0.36 / (sqrt(3)/4 / 1600) = 1330 equilateral
    // facets; the centroid splits land within a factor 2 of that.
    CHECK(fill.facets.size() > 650);
    CHECK(fill.facets.size() < 2700);
    std::map<std::pair<std::uint32_t, std::uint32_t>, std::vector<std::uint32_t>> opposite;
    for (const Tri& t : fill.facets)
        for (int c = 0; c < 3; ++c)
        {
            const auto a = t[static_cast<std::size_t>(c)], b = t[static_cast<std::size_t>((c + 1) % 3)];
            opposite[{std::min(a, b), std::max(a, b)}].push_back(t[static_cast<std::size_t>((c + 2) % 3)]);
        }
    auto angle = [&](std::uint32_t at, std::uint32_t a, std::uint32_t b) {
        const Vec3 u = glm::normalize(after.positions[a] - after.positions[at]);
        const Vec3 v = glm::normalize(after.positions[b] - after.positions[at]);
        return std::acos(std::clamp(glm::dot(u, v), -1.0, 1.0));
    };
    std::size_t inner = 0, failing = 0;
    for (const auto& [e, opp] : opposite)
    {
        if (opp.size() != 2)
            continue;
        ++inner;
        if (angle(opp[0], e.first, e.second) + angle(opp[1], e.first, e.second) > std::acos(-1.0) + 1e-9)
            ++failing;
    }
    CHECK(inner > 900);
    CHECK(failing == 0);
}
