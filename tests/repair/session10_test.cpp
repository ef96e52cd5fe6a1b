// Session 10 repair fixes (repair10b): double-sided fins removed as a whole by `overlap`.
#include <catch2/catch.hpp>

#include <cmath>
#include <string>

#include "engine/io/read.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/overlap.h"
#include "engine/repair/weld.h"
#include "fixtures.h"

using namespace engine;

using fixtures::stage_count;

namespace {

// The unit cube, outward, plus a triangle on the cube edge 0-1 (y = z = 0) standing out of the
// cube to (0.5, -d, -d), once each way: a zero-volume flap hanging off the solid.
IndexedSoup cube_with_fin(double d)
{
    IndexedSoup s;
    s.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
    s.triangles = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                   {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
    {
        s.positions.push_back({0.5, -d, -d});
        s.triangles.push_back({0, 1, 8});
        s.triangles.push_back({1, 0, 8});
    }
    s.materialize();
    return s;
}

} // namespace

TEST_CASE("remove_overlaps: a double-sided fin hanging off a solid goes as a whole", "[repair][overlap]")
{
    const IndexedSoup s = cube_with_fin(0.02); // fin area 0.014, under 0.5 % of 6.03
    const auto r = remove_overlaps(s);
    CHECK(r.surface.facet_count() == 12);
    CHECK(r.report.count("fin_facets_removed") == 2.0);
    const Diagnosis d = diagnose(r.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.area == Approx(6.0));
    // The old rule, one side kept: a flap whose rim (split off the cube edge) is open.
    OverlapOptions old;
    old.remove_fins = false;
    const auto kept = remove_overlaps(s, old);
    CHECK(kept.surface.facet_count() == 13);
    CHECK(diagnose(kept.surface).boundary_edges == 3);
    // A fin holding more than 0.5 % of the area is a feature of the model: one side kept.
    const auto big = remove_overlaps(cube_with_fin(0.5));
    CHECK(big.surface.facet_count() == 13);
    CHECK(big.report.count("fin_facets_removed") == 0.0);
}

TEST_CASE("remove_overlaps: a double-sided sheet on its own keeps one side", "[repair][overlap]")
{
    // Not attached to anything: no inside to keep, but it is all the surface there is.
    IndexedSoup s;
    s.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
    s.triangles = {{0, 1, 2}, {2, 1, 0}, {1, 3, 2}, {2, 3, 1}};
    s.materialize();
    const auto r = remove_overlaps(s);
    CHECK(r.surface.facet_count() == 2);
    CHECK(r.report.count("fin_facets_removed") == 0.0);
    CHECK(diagnose(r.surface).area == Approx(1.0));
}

TEST_CASE("fill_gaps: Offset1.obj.stl's rounded fins leave no crack to fill", "[repair][overlap][gaps][corpus]")
{
    // manifold/Offset1.obj.stl: float32 rounding makes fins a hair thick into exact opposite
    // copies; keeping one side of each left 7 cracks, 6 of them filled by their flap's back face
    // (fill_fold_or_crossing 6), and 8 non-manifold edges at the end. Offset1.obj (double) is
    // clean and must stay so.
    const TriangleSoup raw = read_model(fixtures::corpus("manifold/Offset1.obj.stl"));
    const double in_area = diagnose(weld_vertices(raw).surface).area;
    const RepairRun gaps = fixtures::repaired_as_stl(raw, "gaps");
    CHECK(stage_count(gaps, "overlap", "fin_facets_removed") >= 20.0);
    CHECK(stage_count(gaps, "gaps", "cracks") == 0.0);
    CHECK(stage_count(gaps, "gaps", "fills_kept_folding_or_crossing") == 0.0);
    const Diagnosis d = diagnose(gaps.surface);
    CHECK(d.boundary_edges == 0);
    CHECK(std::abs(d.area - in_area) < 1e-3 * in_area);

    const RepairRun full = fixtures::repaired_as_stl(raw);
    const Diagnosis w = diagnose_written(full.surface, {.float32 = true});
    CHECK(w.boundary_edges == 0);
    CHECK(w.nonmanifold_edges <= 5); // 8 before; the rest are solids touching after rounding
    CHECK(w.self_intersecting_pairs == 0);

    const TriangleSoup twin = read_model(fixtures::corpus("manifold/Offset1.obj"));
    CHECK(diagnose_written(fixtures::repaired_as_stl(twin).surface, {.float32 = true}).clean());
}
