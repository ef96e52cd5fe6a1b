// Session 10: edges where solids still touch after the vertex moves of separate_touching get a
// dent (a new vertex a hair into one solid; the edge keeps the other solid's two facets), and
// pairs of opposite facets on the same corners at such edges are removed. Corpus models through
// run_repair as the CLI runs it for STL output, checked as the written float32 file is seen.
#include <catch2/catch.hpp>

#include <string>

#include "engine/io/read.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/separate.h"
#include "fixtures.h"

using namespace engine;

namespace {

RepairRun repair_as_float_stl(const std::string& model, bool dents)
{
    const TriangleSoup raw = read_model(fixtures::corpus(model));
    RepairOptions o;
    o.intersections.round_to_float = true; // as the CLI does for STL output
    o.intersections.round_inputs_to_float = true;
    o.separate.dents = dents;
    return run_repair(raw, o);
}

Diagnosis written(const RepairRun& run) { return diagnose_written(run.surface, {true, true}); }

double stage_area(const RepairRun& run, const std::string& stage)
{
    for (const auto& r : run.reports)
        if (r.stage == stage)
            return r.count("area_after");
    return 0.0;
}

void check_clean(const Diagnosis& d)
{
    INFO("b/nm/inc/deg/si " << d.boundary_edges << "/" << d.nonmanifold_edges << "/" << d.inconsistent_edges << "/"
                            << d.degenerate_facets << "/" << d.self_intersecting_pairs);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0);
    CHECK(d.degenerate_facets == 0);
    CHECK(d.self_intersecting_pairs == 0);
}

} // namespace

TEST_CASE("separate: touching edges left by the vertex moves are dented (openscad-nonmanifold-crash.obj)",
          "[intersect][separate][corpus]")
{
    // Three edges (4.8e-7, 1.0e-2 and 2.2e-5 long) where a thin fin or a cracked plate touches
    // another solid at z = -204 / -206.9: the fan at one end is shared, the edge is shorter than
    // a float step, or -normal of the fin lies in the other solid's face; the vertex moves left
    // them (0/3/0/0/0 as written).
    const RepairRun without = repair_as_float_stl("manifold/openscad-nonmanifold-crash.obj", false);
    CHECK(written(without).nonmanifold_edges > 0);
    const RepairRun run = repair_as_float_stl("manifold/openscad-nonmanifold-crash.obj", true);
    const auto& rep = run.reports.back();
    INFO("touching " << rep.count("touching_edges_before") << " -> " << rep.count("touching_edges_after")
                     << ", dented " << rep.count("edges_dented") << " by " << rep.count("dent_depth"));
    CHECK(rep.count("edges_dented") > 0);
    CHECK(rep.count("touching_edges_after") == 0);
    CHECK(rep.count("dent_depth") < 1e-4);
    check_clean(written(run));
    // The dents move next to no surface: the area is the one without them to 1e-6.
    CHECK(diagnose(run.surface).area == Approx(diagnose(without.surface).area).epsilon(1e-6));
    CHECK(diagnose(run.surface).area <= stage_area(run, "orient"));
    CHECK(run.surface.part.size() == run.surface.triangles.size());
    CHECK(run.surface.source_facet.size() == run.surface.triangles.size());
}

TEST_CASE("separate: opposite facets on the same corners at a touching edge are removed, then dents "
          "(openscad-nonmanifold-crash.obj.stl)",
          "[intersect][separate][corpus]")
{
    // As float32 input the union leaves a two-facet sheet of no volume (area 2.6e-11) on two
    // touching edges: its rays coincide around both edges, so neither the radial pairing nor a
    // dent can take it apart (0/5/0/0/0 as written before session 10).
    const RepairRun without = repair_as_float_stl("manifold/openscad-nonmanifold-crash.obj.stl", false);
    CHECK(written(without).nonmanifold_edges > 0);
    const RepairRun run = repair_as_float_stl("manifold/openscad-nonmanifold-crash.obj.stl", true);
    const auto& rep = run.reports.back();
    INFO("touching " << rep.count("touching_edges_before") << " -> " << rep.count("touching_edges_after")
                     << ", pairs " << rep.count("opposite_pairs_removed") << ", dented " << rep.count("edges_dented"));
    CHECK(rep.count("opposite_pairs_removed") > 0);
    CHECK(rep.count("edges_dented") > 0);
    CHECK(rep.count("touching_edges_after") == 0);
    check_clean(written(run));
    CHECK(diagnose(run.surface).area == Approx(diagnose(without.surface).area).epsilon(1e-6));
}

TEST_CASE("separate: a touching edge shorter than the float step is collapsed (Offset1.obj.stl)",
          "[intersect][separate][corpus]")
{
    // After the vertex moves and the dents one edge is left, 9.8e-4 long at |y| = 20 170 where
    // the float step is 2e-3: every dent deep enough for the float grid pokes through the other
    // facets at its ends (0/1/0/0/0 as written with the dents, 0/8/0/0/0 without them).
    const RepairRun without = repair_as_float_stl("manifold/Offset1.obj.stl", false);
    CHECK(written(without).nonmanifold_edges > 0);
    const RepairRun run = repair_as_float_stl("manifold/Offset1.obj.stl", true);
    const auto& rep = run.reports.back();
    INFO("touching " << rep.count("touching_edges_before") << " -> " << rep.count("touching_edges_after")
                     << ", dented " << rep.count("edges_dented") << ", collapsed "
                     << rep.count("touching_edges_collapsed"));
    CHECK(rep.count("touching_edges_collapsed") > 0);
    CHECK(rep.count("touching_edges_after") == 0);
    check_clean(written(run));
    CHECK(diagnose(run.surface).area == Approx(diagnose(without.surface).area).epsilon(1e-6));
    CHECK(diagnose(run.surface).signed_volume == Approx(diagnose(without.surface).signed_volume).epsilon(1e-6));
}

TEST_CASE("separate: two cubes touching along an edge, with dents only", "[intersect][separate]")
{
    // Unit cubes [0,1]^3 and [1,2]x[1,2]x[0,1] share the edge x = y = 1. With the vertex moves
    // off (relative_offset 0: no distance; float output, so the dents still try float steps) the
    // dent alone must part them: one cube's two facets on the edge are split at a point a hair
    // inside it, the other keeps the edge.
    auto cube = [](IndexedSoup& s, Vec3 o) {
        const auto b = static_cast<std::uint32_t>(s.positions.size());
        for (int i = 0; i < 8; ++i)
            s.positions.push_back(o + Vec3(i & 1, (i >> 1) & 1, (i >> 2) & 1));
        const std::uint32_t q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
        for (const auto& f : q) {
            s.triangles.push_back({b + f[0], b + f[1], b + f[2]});
            s.triangles.push_back({b + f[0], b + f[2], b + f[3]});
        }
    };
    IndexedSoup s;
    cube(s, Vec3(0.0));
    cube(s, Vec3(1.0, 1.0, 0.0));
    REQUIRE(diagnose(s).signed_volume == Approx(2.0));
    SeparateOptions so;
    so.relative_offset = 0.0; // no vertex moves
    so.to_float = true;
    so.dents = false;
    CHECK(diagnose_written(separate_touching(s, so).surface, {true, true}).nonmanifold_edges == 1);
    so.dents = true;
    const SeparateResult r = separate_touching(s, so);
    INFO("dented " << r.report.count("edges_dented"));
    CHECK(r.report.count("edges_dented") == 1);
    CHECK(r.report.count("touching_edges_after") == 0);
    const Diagnosis d = diagnose_written(r.surface, {true, true});
    check_clean(d);
    CHECK(d.signed_volume == Approx(2.0).epsilon(1e-6));
    CHECK(d.signed_volume < 2.0);
}
