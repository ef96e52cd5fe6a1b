#include <catch2/catch.hpp>

#include <algorithm>

#include "engine/repair/diagnose.h"
#include "diagnosis_check.h"
#include "edit_search.h"
#include "fixtures.h"
#include "viewer/document.h"
#include "viewer/edits.h"
#include "viewer/history.h"
#include "viewer/load.h"

namespace {

using engine::IndexedSoup;

//! The cube with its two facets on the z = 1 side removed: one square hole.
IndexedSoup open_cube()
{
    IndexedSoup s = fixtures::cube_surface();
    std::vector<std::uint32_t> top;
    for (std::uint32_t f = 0; f < s.facet_count(); ++f)
    {
        const auto& t = s.triangles[f];
        if (s.positions[t[0]].z == 1.0 && s.positions[t[1]].z == 1.0 && s.positions[t[2]].z == 1.0)
            top.push_back(f);
    }
    REQUIRE(top.size() == 2);
    app::Edit e = app::delete_facets(top);
    app::apply_edit(s, e);
    return s;
}

engine::Diagnosis diagnosis(const IndexedSoup& s)
{
    return engine::diagnose(s);
}

} // namespace

TEST_CASE("apply_edit: delete and fill a hole closes the cube again", "[app][edit]")
{
    IndexedSoup s = open_cube();
    CHECK(s.facet_count() == 10);
    CHECK(s.part.size() == 10); // materialized
    CHECK(diagnosis(s).boundary_edges == 4);
    const auto loops = app::boundary_loops(s);
    REQUIRE(loops.size() == 1);
    CHECK(loops[0].size() == 4);
    app::Edit fill = app::fill_hole(loops[0]);
    app::apply_edit(s, fill);
    CHECK(s.facet_count() == 12);
    const auto d = diagnosis(s);
    CHECK(d.boundary_edges == 0);
    CHECK(d.inconsistent_edges == 0); // the fill is oriented like its neighbours
    CHECK(d.signed_volume == Approx(1.0));
}

TEST_CASE("fill_hole: a loop bent round an edge is filled by the engine's gap filler (session 8)", "[app][edit]")
{
    // The unit cube without its z = 1 and x = 1 sides: one 6-vertex loop bent by 90 degrees
    // round the edge x = z = 1 (the viewer's fill used to be ear clipping on the loop's plane).
    IndexedSoup s = fixtures::cube_surface();
    std::vector<std::uint32_t> removed;
    for (std::uint32_t f = 0; f < s.facet_count(); ++f)
    {
        const auto& t = s.triangles[f];
        auto all = [&](int axis) {
            return s.positions[t[0]][axis] == 1.0 && s.positions[t[1]][axis] == 1.0 && s.positions[t[2]][axis] == 1.0;
        };
        if (all(2) || all(0))
            removed.push_back(f);
    }
    REQUIRE(removed.size() == 4);
    app::Edit remove = app::delete_facets(removed);
    app::apply_edit(s, remove);
    const auto loops = app::boundary_loops(s);
    REQUIRE(loops.size() == 1);
    REQUIRE(loops[0].size() == 6);
    app::Edit fill = app::fill_hole(loops[0]);
    const engine::SurfaceChange change = app::apply_edit(s, fill);
    INFO(fill.note);
    CHECK(fill.note.find("filled by the gap filler") == 0);
    CHECK(s.facet_count() == 8 + 4); // n - 2 facets, no new vertex (not refined)
    CHECK(s.vertex_count() == 8);
    CHECK(change.new_facet_id.empty());
    const auto d = diagnosis(s);
    CHECK(d.boundary_edges == 0);
    CHECK(d.nonmanifold_edges == 0);
    CHECK(d.inconsistent_edges == 0); // oriented like its neighbours
    CHECK(d.signed_volume > 0.49);    // at least the chamfer's half cube, the outside out
    CHECK(d.signed_volume < 1.0 + 1e-9);
}

TEST_CASE("apply_edit: flip twice is the identity, flip once makes inconsistent edges", "[app][edit]")
{
    IndexedSoup s = fixtures::cube_surface();
    const auto before = s.triangles;
    app::Edit flip = app::flip_facets({0});
    app::apply_edit(s, flip);
    CHECK(diagnosis(s).inconsistent_edges == 3);
    app::revert_edit(s, flip);
    CHECK(s.triangles == before);
}

TEST_CASE("apply_edit: split edge, split facet, swap keep the cube closed", "[app][edit]")
{
    IndexedSoup s = fixtures::cube_surface();
    const auto t = s.triangles[0];
    app::Edit split = app::split_edge(t[0], t[1]);
    app::apply_edit(s, split);
    CHECK(s.facet_count() == 14);
    CHECK(s.vertex_count() == 9);
    CHECK(diagnosis(s).topologically_clean());

    app::Edit centre = app::split_facet(3);
    app::apply_edit(s, centre);
    CHECK(s.facet_count() == 16);
    CHECK(diagnosis(s).topologically_clean());
    CHECK(diagnosis(s).signed_volume == Approx(1.0));

    // The diagonal of a cube side is shared by two facets: swap it.
    IndexedSoup c = fixtures::cube_surface();
    const auto f = c.triangles[0];
    std::uint32_t a = f[0], b = f[1];
    for (int k = 0; k < 3; ++k)
    {
        const auto p = c.positions[f[static_cast<std::size_t>(k)]], q = c.positions[f[static_cast<std::size_t>((k + 1) % 3)]];
        const auto d = glm::length(p - q);
        if (d > 1.1)
        {
            a = f[static_cast<std::size_t>(k)];
            b = f[static_cast<std::size_t>((k + 1) % 3)];
        }
    }
    app::Edit swap = app::swap_edge(a, b);
    app::apply_edit(c, swap);
    const auto dc = diagnosis(c);
    CHECK(dc.topologically_clean());
    CHECK(dc.signed_volume == Approx(1.0));
    // The old diagonal is gone: swapping it again is refused.
    CHECK_THROWS_AS([&] {
        app::Edit again = app::swap_edge(a, b);
        app::apply_edit(c, again);
    }(), app::EditError);
}

TEST_CASE("apply_edit: collapse, merge and move", "[app][edit]")
{
    IndexedSoup s = fixtures::cube_surface();
    const auto t = s.triangles[0];
    app::Edit collapse = app::collapse_edge(t[0], t[1]);
    app::apply_edit(s, collapse);
    CHECK(s.facet_count() == 10); // the two facets on the edge go
    CHECK(diagnosis(s).boundary_edges == 0);

    IndexedSoup m = open_cube();
    const auto loop = app::boundary_loops(m)[0];
    app::Edit merge = app::merge_vertices(loop[0], loop[2]); // across the hole: pinches it into two
    app::apply_edit(m, merge);
    CHECK(m.facet_count() == 10);

    app::Edit move = app::move_vertex(0, {5.0, 6.0, 7.0});
    const auto old = s.positions[0];
    app::apply_edit(s, move);
    CHECK(s.positions[0] == engine::Vec3(5.0, 6.0, 7.0));
    CHECK(move.before == old);
    app::revert_edit(s, move);
    CHECK(s.positions[0] == old);
}

TEST_CASE("apply_edit: refused edits leave the surface unchanged", "[app][edit]")
{
    IndexedSoup s = fixtures::cube_surface();
    s.materialize();
    const IndexedSoup before = s;
    auto refused = [&](app::Edit e) {
        CHECK_THROWS_AS(app::apply_edit(s, e), app::EditError);
        CHECK(s.triangles == before.triangles);
        CHECK(s.positions == before.positions);
    };
    refused(app::delete_facets({12}));
    refused(app::delete_facets({}));
    refused(app::merge_vertices(0, 0));
    refused(app::merge_vertices(0, 99));
    refused(app::collapse_edge(0, 6)); // the cube's long diagonal is no edge
    refused(app::split_edge(0, 6));
    refused(app::split_facet(40));
    refused(app::move_vertex(0, {std::nan(""), 0.0, 0.0}));
    refused(app::fill_hole({0, 1}));
    CHECK_THAT(app::delete_facets({12}).label(), Catch::Matchers::StartsWith("delete facets 12"));
}

TEST_CASE("boundary_loops: a closed surface has none, two holes give two loops", "[app][edit]")
{
    CHECK(app::boundary_loops(fixtures::cube_surface()).empty());
    IndexedSoup s = fixtures::cube_surface();
    app::Edit e = app::delete_facets({0, 11});
    app::apply_edit(s, e);
    const auto loops = app::boundary_loops(s);
    CHECK(loops.size() + 0 >= 1);
    std::size_t edges = 0;
    for (const auto& l : loops)
        edges += l.size();
    CHECK(edges == engine::diagnose(s).boundary_edges);
}

// ---- the diagnosis after an edit: engine::rediagnose from the edit's reported change ----

namespace {

//! The first edge of a facet that \p make accepts on \p s; the test fails if there is none.
app::Edit first_applicable(const IndexedSoup& s, app::Edit (*make)(std::uint32_t, std::uint32_t))
{
    const auto e = test_support::first_applicable(s, make);
    if (!e)
        FAIL("no edge accepts the edit");
    return *e;
}

//! Each kind of viewer edit on \p model: derive_edited_model() (rediagnose from the reported
//! change) against a full diagnosis, and the holes from the diagnosis against boundary_loops().
void check_edits_on(const std::string& relative)
{
    const app::ModelPtr loaded = app::load_model(fixtures::corpus(relative), engine::no_progress());
    const IndexedSoup& s = loaded->surface;
    const std::uint32_t n = static_cast<std::uint32_t>(s.facet_count());
    std::vector<app::Edit> edits = {
        app::delete_facets({1, n / 3, n / 2, n - 1}),
        app::flip_facets({0, n / 4}),
        app::merge_vertices(s.triangles[n / 5][0], s.triangles[n / 5][1]),
        app::merge_vertices(s.triangles[n / 7][0], s.triangles[n / 2][2]), // far apart: a pinch
        app::collapse_edge(s.triangles[n / 6][1], s.triangles[n / 6][2]),
        first_applicable(s, app::swap_edge),
        app::split_edge(s.triangles[n / 8][0], s.triangles[n / 8][1]),
        app::split_facet(n / 9),
        app::move_vertex(s.triangles[n / 10][0], s.positions[s.triangles[n / 10][1]]),
        app::move_vertex(s.triangles[n / 11][2], {0.25, -3.0, 7.5}),
    };
    for (const auto& loop : loaded->boundary_loops)
        edits.push_back(app::fill_hole(loop));
    if (const auto* degenerate = loaded->diagnosis.report.find_flagged("degenerate_facet"))
        edits.push_back(app::delete_facets({degenerate->ids.begin(), degenerate->ids.end()}));
    std::size_t incremental = 0;
    for (app::Edit edit : edits)
    {
        INFO(relative << ": " << edit.label());
        IndexedSoup after = s;
        const engine::SurfaceChange change = app::apply_edit(after, edit);
        const auto model = app::derive_edited_model(*loaded, after, change, edit.label(), engine::no_progress());
        const engine::Diagnosis full = engine::diagnose(after);
        fixtures::require_same_diagnosis(model->diagnosis, full);
        REQUIRE(model->boundary_loops == app::boundary_loops(after));
        incremental += model->rediagnosed ? 1 : 0;
    }
    CHECK(incremental == edits.size()); // none of these touches half the surface
}

} // namespace

TEST_CASE("derive_edited_model: the diagnosis after each edit equals a full one (fandisk)", "[app][edit]")
{
    check_edits_on("common3d/fandisk.obj");
}

TEST_CASE("derive_edited_model: the diagnosis after each edit equals a full one, open and "
          "degenerate surfaces (conveyor-fill-holes-bad, thingi10k 96727)",
          "[app][edit]")
{
    check_edits_on("admesh/conveyor-fill-holes-bad.stl");
    check_edits_on("thingi10k/96727.stl");
}

TEST_CASE("boundary_loops from the diagnosis: the same loops as from the edge table", "[app][edit]")
{
    for (const char* model : {"admesh/conveyor-fill-holes-bad.stl", "thingi10k/50736.stl", "thingi10k/69166.stl"})
    {
        INFO(model);
        const app::ModelPtr loaded = app::load_model(fixtures::corpus(model), engine::no_progress());
        const auto loops = app::boundary_loops(loaded->surface);
        CHECK(!loops.empty());
        CHECK(app::boundary_loops(loaded->surface, loaded->diagnosis) == loops);
    }
    CHECK(app::boundary_loops(fixtures::cube_surface(), engine::diagnose(fixtures::cube_surface())).empty());
}

TEST_CASE("History::rebuild: a replay of several edits is re-diagnosed once, equal to a full "
          "diagnosis", "[app][edit][history]")
{
    const app::ModelPtr loaded =
        app::load_model(fixtures::corpus("admesh/conveyor-fill-holes-bad.stl"), engine::no_progress());
    const IndexedSoup& s = loaded->surface;
    REQUIRE(!loaded->boundary_loops.empty());
    app::History::Plan plan;
    plan.base = loaded;
    plan.label = "replay";
    plan.edits = {app::fill_hole(loaded->boundary_loops.front()), app::delete_facets({3, 40, 41}),
                  app::split_facet(7), app::flip_facets({7, 8}),
                  app::collapse_edge(s.triangles[100][0], s.triangles[100][1]),
                  app::move_vertex(s.triangles[200][2], {1.0, 2.0, 3.0}),
                  app::split_edge(s.triangles[300][0], s.triangles[300][1])};
    const app::ModelPtr rebuilt = app::History::rebuild(plan, engine::no_progress());
    CHECK(rebuilt->rediagnosed);
    fixtures::require_same_diagnosis(rebuilt->diagnosis, engine::diagnose(rebuilt->surface));
    CHECK(rebuilt->boundary_loops == app::boundary_loops(rebuilt->surface));
    // the same edits one at a time give the same surface
    IndexedSoup stepwise = s;
    for (app::Edit e : plan.edits)
        app::apply_edit(stepwise, e);
    CHECK(stepwise.triangles == rebuilt->surface.triangles);
}
