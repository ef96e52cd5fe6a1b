// Session 11 (repair11): the sides a double-sided sheet keeps in `overlap` agree with each other.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "engine/io/read.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/overlap.h"
#include "fixtures.h"

using namespace engine;

namespace {

// An n x n grid sheet on a bump, every facet twice (both orientations): a render model drawn
// from both sides. Diagonals alternate, so which facet of a pair comes first by vertex order
// changes from facet to facet.
IndexedSoup double_sided_grid(int n)
{
    IndexedSoup s;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            const double x = i / double(n), y = j / double(n);
            s.positions.push_back({x, y, 0.3 * std::sin(3.0 * x) * std::cos(2.0 * y)});
        }
    const auto id = [&](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const auto a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
            const bool flip = (i + j) % 2 == 1;
            const Tri t1 = flip ? Tri{a, b, d} : Tri{a, b, c}, t2 = flip ? Tri{b, c, d} : Tri{a, c, d};
            for (const Tri& t : {t1, t2}) {
                s.triangles.push_back(t);
                s.triangles.push_back({t[0], t[2], t[1]});
            }
        }
    s.materialize();
    return s;
}

} // namespace

TEST_CASE("remove_overlaps: a double-sided sheet keeps sides that agree", "[repair][overlap]")
{
    const int n = 6;
    const IndexedSoup s = double_sided_grid(n);
    const auto r = remove_overlaps(s);
    CHECK(r.surface.facet_count() == static_cast<std::size_t>(2 * n * n));
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.boundary_edges == static_cast<std::size_t>(4 * n)); // its own rim only
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    // Each pair on its own (the old rule): sides that disagree across the sheet.
    OverlapOptions old;
    old.consistent_sides = false;
    const auto o = remove_overlaps(s, old);
    CHECK(o.surface.facet_count() == static_cast<std::size_t>(2 * n * n));
    const Diagnosis od = diagnose(o.surface);
    INFO("old rule: b/nm/inc " << od.boundary_edges << "/" << od.nonmanifold_edges << "/" << od.inconsistent_edges);
    CHECK(od.inconsistent_edges > 0);
}

TEST_CASE("run_repair: trimesh/chair_model.obj.stl is clean once its sheet keeps agreeing sides",
          "[repair][overlap][corpus]")
{
    // Every facet twice, opposite (6 374 pairs): overlap keeps one side of each. Chosen pair by
    // pair, the kept sheet was non-orientable (orient: 86 edges), gaps found no loop on its rim
    // (34 open-chain edges) and the union passed a 1 778-facet open shell through:
    // 10/24/55/0/106 as written.
    const TriangleSoup raw = read_model(fixtures::corpus("trimesh/chair_model.obj.stl"));
    RepairOptions o = fixtures::stl_repair_options();

    o.overlap.consistent_sides = false;
    const RepairRun without = run_repair(raw, o);
    CHECK_FALSE(diagnose_written(without.surface, {true, true}).clean());

    o.overlap.consistent_sides = true;
    const RepairRun run = run_repair(raw, o);
    CHECK(fixtures::stage_count(run, "gaps", "boundary_edges_left") == 0);
    CHECK(fixtures::stage_count(run, "intersections", "open_shells_untouched") == 0);
    const Diagnosis d = diagnose_written(run.surface, {true, true});
    INFO("b/nm/inc/deg/si " << d.boundary_edges << "/" << d.nonmanifold_edges << "/" << d.inconsistent_edges << "/"
                            << d.degenerate_facets << "/" << d.self_intersecting_pairs);
    CHECK(d.clean());
    // One side of each pair: half the input's area, plus the fills, less what the union drops.
    const double after_overlap = fixtures::stage_count(run, "overlap", "area_after");
    CHECK(after_overlap <= 0.5 * fixtures::stage_count(run, "overlap", "area_before") * (1.0 + 1e-9));
    CHECK(after_overlap >= 0.48 * fixtures::stage_count(run, "overlap", "area_before")); // and 8 exact copies
    CHECK(diagnose(run.surface).area <= after_overlap + fixtures::stage_count(run, "gaps", "hole_fill_area") + 1e-9);
    CHECK(d.signed_volume > 0.0);
}
