// update_draw_data(): the draw arrays of an edited surface, made from those before the edit and
// the edit's SurfaceChange, must equal a full to_draw_data() of the edited surface (on the same
// origin) field by field, and its delta must name every facet, vertex and line index that differs.
#include <catch2/catch.hpp>

#include <algorithm>
#include <memory>
#include <optional>
#include <string>

#include "engine/core/error.h"
#include "edit_search.h"
#include "fixtures.h"
#include "viewer/document.h"
#include "viewer/draw_update.h"
#include "viewer/edits.h"
#include "viewer/load.h"
#include "viewer/mesher.h"
#include "viewer/session.h"

namespace {

using engine::IndexedSoup;

std::shared_ptr<const app::DrawData> full_arrays(const app::Model& model, const glm::dvec3* origin = nullptr)
{
    auto data = std::make_shared<app::DrawData>(app::to_draw_data(model.surface, &model.diagnosis.report, origin));
    app::add_model_draw_data(*data, model);
    return data;
}

void require_same(const app::DrawData& a, const app::DrawData& b)
{
    REQUIRE(a.origin == b.origin);
    REQUIRE(a.corner_positions == b.corner_positions);
    REQUIRE(a.corner_normals == b.corner_normals);
    REQUIRE(a.corner_flags == b.corner_flags);
    REQUIRE(a.vertex_positions == b.vertex_positions);
    REQUIRE(a.line_offsets == b.line_offsets);
    REQUIRE(a.line_indices == b.line_indices);
    REQUIRE(a.wire_facet_offsets == b.wire_facet_offsets);
    REQUIRE(a.corner_deviation == b.corner_deviation);
    REQUIRE(a.corner_min_angle == b.corner_min_angle);
    REQUIRE(a.corner_points == b.corner_points);
    REQUIRE(a.deviation_scale == b.deviation_scale);
    REQUIRE(a.bbox_min == b.bbox_min);
    REQUIRE(a.bbox_max == b.bbox_max);
    REQUIRE(a.skipped_ids == b.skipped_ids);
}

//! Everything outside \p next's delta is what \p base has at the same index.
void require_delta_covers(const app::DrawData& base, const app::DrawData& next)
{
    REQUIRE(next.delta);
    const app::DrawDelta& delta = *next.delta;
    REQUIRE(delta.base.lock().get() == &base);
    std::vector<char> dirty(next.facet_count(), 0);
    std::size_t previous_end = 0;
    for (const auto& [first, last] : delta.facets)
    {
        REQUIRE(first >= previous_end); // sorted, disjoint
        REQUIRE(first < last);
        REQUIRE(last <= next.facet_count());
        std::fill(dirty.begin() + static_cast<std::ptrdiff_t>(first), dirty.begin() + static_cast<std::ptrdiff_t>(last), 1);
        previous_end = last;
    }
    for (std::size_t f = 0; f < next.facet_count(); ++f)
    {
        if (dirty[f])
            continue;
        REQUIRE(f < base.facet_count());
        for (std::size_t c = 3 * f; c < 3 * f + 3; ++c)
        {
            REQUIRE(next.corner_positions[c] == base.corner_positions[c]);
            REQUIRE(next.corner_normals[c] == base.corner_normals[c]);
            REQUIRE(next.corner_flags[c] == base.corner_flags[c]);
        }
    }
    REQUIRE(std::is_sorted(delta.vertices.begin(), delta.vertices.end()));
    for (std::size_t v = 0; v < std::min(base.vertex_positions.size(), next.vertex_positions.size()); ++v)
        if (!std::binary_search(delta.vertices.begin(), delta.vertices.end(), static_cast<std::uint32_t>(v)))
            REQUIRE(next.vertex_positions[v] == base.vertex_positions[v]);
    REQUIRE(delta.first_line <= std::min(base.line_indices.size(), next.line_indices.size()));
    REQUIRE(std::equal(next.line_indices.begin(), next.line_indices.begin() + static_cast<std::ptrdiff_t>(delta.first_line),
                       base.line_indices.begin()));
}

std::vector<app::Edit> edits_for(const app::Model& loaded)
{
    const IndexedSoup& s = loaded.surface;
    const auto n = static_cast<std::uint32_t>(s.facet_count());
    std::vector<app::Edit> edits = {
        app::delete_facets({1, n / 3, n / 2, n - 1}),
        app::flip_facets({0, n / 4}),
        app::merge_vertices(s.triangles[n / 5][0], s.triangles[n / 5][1]),
        app::merge_vertices(s.triangles[n / 7][0], s.triangles[n / 2][2]), // far apart: a pinch
        app::collapse_edge(s.triangles[n / 6][1], s.triangles[n / 6][2]),
        app::split_edge(s.triangles[n / 8][0], s.triangles[n / 8][1]),
        app::split_facet(n / 9),
        app::move_vertex(s.triangles[n / 10][0], s.positions[s.triangles[n / 10][1]]),
        app::move_vertex(s.triangles[n / 11][2], {0.25, -3.0, 7.5}), // off the surface: the box grows
    };
    if (auto swap = test_support::first_applicable(s, app::swap_edge))
        edits.push_back(std::move(*swap));
    for (const auto& loop : loaded.boundary_loops)
        edits.push_back(app::fill_hole(loop));
    if (const auto* degenerate = loaded.diagnosis.report.find_flagged("degenerate_facet"))
        edits.push_back(app::delete_facets({degenerate->ids.begin(), degenerate->ids.end()}));
    if (const auto* duplicate = loaded.diagnosis.report.find_flagged("duplicate_facet"))
        edits.push_back(app::delete_facets({duplicate->ids.front()}));
    if (const auto* nonmanifold = loaded.diagnosis.report.find_flagged("nonmanifold_edge"))
        edits.push_back(app::split_edge(nonmanifold->ids[0], nonmanifold->ids[1]));
    return edits;
}

//! Each edit alone from the loaded arrays, then all of them in a row, each from the previous
//! update's arrays.
void check_updates_on(const std::string& relative)
{
    const app::ModelPtr loaded = app::load_model(fixtures::corpus(relative), engine::no_progress());
    const auto base = full_arrays(*loaded);
    const std::vector<app::Edit> edits = edits_for(*loaded);
    for (app::Edit edit : edits)
    {
        INFO(relative << ": " << edit.label());
        IndexedSoup after = loaded->surface;
        const engine::SurfaceChange change = app::apply_edit(after, edit);
        const auto model = app::derive_edited_model(*loaded, after, change, edit.label(), engine::no_progress());
        const auto updated = app::update_draw_data(base, *loaded, *model, change);
        REQUIRE(updated);
        require_same(*updated, *full_arrays(*model, &base->origin));
        require_delta_covers(*base, *updated);
        // Undone: the inverse match takes the edited arrays back to the loaded ones exactly.
        const app::FacetMatch forward =
            app::match_of_change(change, loaded->surface.facet_count(), model->surface.facet_count(),
                                 loaded->surface.vertex_count(), model->surface.vertex_count());
        const auto undone = app::update_draw_data(updated, *model, *loaded, app::invert_match(forward));
        REQUIRE(undone);
        require_same(*undone, *base);
        require_delta_covers(*updated, *undone);
        // Redone from there: the edited arrays again.
        const auto redone = app::update_draw_data(undone, *loaded, *model, forward);
        REQUIRE(redone);
        require_same(*redone, *updated);
    }
    app::ModelPtr current = loaded;
    std::shared_ptr<const app::DrawData> arrays = base;
    std::size_t applied = 0;
    for (app::Edit edit : edits)
    {
        INFO(relative << ", in a row: " << edit.label());
        IndexedSoup after = current->surface;
        engine::SurfaceChange change;
        try
        {
            change = app::apply_edit(after, edit); // ids of the loaded surface may not fit any more
        }
        catch (const app::EditError&)
        {
            continue;
        }
        const auto model = app::derive_edited_model(*current, after, change, edit.label(), engine::no_progress());
        const auto updated = app::update_draw_data(arrays, *current, *model, change);
        const std::size_t old_facets = current->surface.facet_count(), new_facets = model->surface.facet_count();
        const std::size_t kept = change.kept_count(old_facets);
        const std::size_t touched = old_facets - kept + change.changed_facets.size() + new_facets - kept;
        current = model;
        if (!updated)
        {
            // Only a change of more than a quarter of the facets is built whole.
            CHECK(touched > std::max(old_facets, new_facets) / 4);
            arrays = full_arrays(*model, &base->origin);
            continue;
        }
        require_same(*updated, *full_arrays(*model, &base->origin));
        require_delta_covers(*arrays, *updated);
        arrays = updated;
        ++applied;
    }
    CHECK(applied >= edits.size() / 2);
}

} // namespace

TEST_CASE("update_draw_data: equal to a full build after each kind of edit (fandisk)", "[app][draw][edit]")
{
    check_updates_on("common3d/fandisk.obj");
}

TEST_CASE("update_draw_data: equal to a full build on open, non-manifold, inconsistent and degenerate "
          "surfaces (conveyor-fill-holes-bad, thingi10k 96727, 138207, 42722)",
          "[app][draw][edit]")
{
    check_updates_on("admesh/conveyor-fill-holes-bad.stl");
    check_updates_on("thingi10k/96727.stl");
    check_updates_on("thingi10k/138207.stl");
    check_updates_on("thingi10k/42722.stl");
}

TEST_CASE("update_draw_data: big changes, mesher results and wrong bases are built whole", "[app][draw][edit]")
{
    const app::ModelPtr loaded = app::load_model(fixtures::corpus("common3d/fandisk.obj"), engine::no_progress());
    const auto base = full_arrays(*loaded);
    const auto n = static_cast<std::uint32_t>(loaded->surface.facet_count());
    {
        std::vector<std::uint32_t> half(n / 2);
        for (std::uint32_t f = 0; f < n / 2; ++f)
            half[f] = f;
        IndexedSoup after = loaded->surface;
        app::Edit flip = app::flip_facets(half);
        const auto change = app::apply_edit(after, flip);
        const auto model = app::derive_edited_model(*loaded, after, change, "flip", engine::no_progress());
        CHECK(!app::update_draw_data(base, *loaded, *model, change));
        // Session's helper then builds the whole arrays (no delta).
        app::WorkResult result;
        result.model = model;
        app::add_edited_draw_data(result, *loaded, base, change);
        REQUIRE(result.draw);
        CHECK(!result.draw->delta);
        require_same(*result.draw, *full_arrays(*model));
    }
    IndexedSoup after = loaded->surface;
    app::Edit flip = app::flip_facets({5});
    const auto change = app::apply_edit(after, flip);
    const auto model = app::derive_edited_model(*loaded, after, change, "flip", engine::no_progress());
    CHECK(!app::update_draw_data(nullptr, *loaded, *model, change));
    // arrays of another surface (one facet fewer)
    {
        IndexedSoup other = loaded->surface;
        app::Edit remove = app::delete_facets({3});
        const auto removed = app::apply_edit(other, remove);
        const auto other_model = app::derive_edited_model(*loaded, other, removed, "delete", engine::no_progress());
        CHECK(!app::update_draw_data(full_arrays(*other_model), *loaded, *model, change));
    }
    // a change that does not fit the surfaces
    engine::SurfaceChange wrong = change;
    wrong.changed_facets.push_back(n + 7);
    CHECK_THROWS_AS(app::update_draw_data(base, *loaded, *model, wrong), engine::InvalidInput);
    // colour maps (a mesher result's arrays)
    auto with_maps = std::make_shared<app::DrawData>(*base);
    with_maps->corner_deviation.assign(with_maps->corner_positions.size(), 0.0f);
    with_maps->corner_min_angle.assign(with_maps->corner_positions.size(), 60.0f);
    CHECK(!app::update_draw_data(with_maps, *loaded, *model, change));
}

TEST_CASE("Session::edit: large surfaces' edits update the document's arrays", "[app][draw][edit]")
{
    app::Session session;
    session.sync_limit = 0; // every edit on a job, as for a large model
    const app::ModelPtr loaded = app::load_model(fixtures::corpus("common3d/fandisk.obj"), engine::no_progress());
    app::WorkResult load;
    load.model = loaded;
    app::add_draw_data(load);
    session.loaded(loaded, load.draw);
    const auto before = session.document().draw_data();
    REQUIRE(session.edit(app::delete_facets({10, 11, 500})).empty());
    REQUIRE(session.wait().empty());
    const auto after = session.document().draw_data();
    REQUIRE(after);
    REQUIRE(after->delta);
    CHECK(after->delta->base.lock() == before);
    require_same(*after, *full_arrays(*session.model(), &before->origin));
    // the facets before the first deleted one are not re-uploaded
    REQUIRE(!after->delta->facets.empty());
    CHECK(after->delta->facets.front().first == 10);
}

TEST_CASE("Session undo/redo: the arrays are updated from the shown ones, not built whole (issue 6 §5)",
          "[app][draw][edit][history]")
{
    app::Session session;
    session.sync_limit = 0; // every step on a job, as for a large model
    const app::ModelPtr loaded = app::load_model(fixtures::corpus("common3d/fandisk.obj"), engine::no_progress());
    app::WorkResult load;
    load.model = loaded;
    app::add_draw_data(load);
    session.loaded(loaded, load.draw);
    const auto a0 = session.document().draw_data();
    const auto n = static_cast<std::uint32_t>(loaded->surface.facet_count());
    REQUIRE(session.edit(app::delete_facets({100, 101, n / 2})).empty());
    REQUIRE(session.wait().empty());
    const auto a1 = session.document().draw_data();
    REQUIRE(session.edit(app::split_facet(7)).empty());
    REQUIRE(session.wait().empty());
    const auto a2 = session.document().draw_data();
    REQUIRE(session.edit(app::flip_facets({3, 4})).empty());
    REQUIRE(session.wait().empty());
    const auto a3 = session.document().draw_data();
    auto step = [&](const char* what, const std::shared_ptr<const app::DrawData>& from,
                    const std::shared_ptr<const app::DrawData>& expected) {
        INFO(what);
        REQUIRE(session.wait().empty());
        const auto now = session.document().draw_data();
        REQUIRE(now);
        REQUIRE(now->delta); // an update of the shown arrays
        CHECK(now->delta->base.lock() == from);
        require_same(*now, *expected);
        require_delta_covers(*from, *now);
    };
    REQUIRE(session.undo().empty());
    step("undo the flip", a3, a2);
    const auto b2 = session.document().draw_data();
    REQUIRE(session.undo().empty());
    step("undo the split (vertices go)", b2, a1);
    const auto b1 = session.document().draw_data();
    REQUIRE(session.undo().empty());
    step("undo the delete (facets back between the others)", b1, a0);
    // The facets before the first deleted one stay on the GPU.
    CHECK(session.document().draw_data()->delta->facets.front().first == 100);
    const auto b0 = session.document().draw_data();
    REQUIRE(session.redo().empty());
    step("redo the delete", b0, a1);
    const auto c1 = session.document().draw_data();
    REQUIRE(session.go_to(3).empty()); // two edits at once
    step("go to the flip", c1, a3);
    const auto c3 = session.document().draw_data();
    REQUIRE(session.go_to(0).empty()); // three back at once, through replay from the load
    step("back to the load", c3, a0);
    // A stage run between: built whole.
    REQUIRE(session.run_stage("weld").empty());
    REQUIRE(session.wait().empty());
    REQUIRE(session.undo().empty());
    REQUIRE(session.wait().empty());
    CHECK(!session.document().draw_data()->delta);
    // --whole-arrays: undo builds whole.
    session.update_draw_arrays = false;
    REQUIRE(session.redo().empty());
    REQUIRE(session.wait().empty());
    REQUIRE(session.edit(app::flip_facets({9})).empty());
    REQUIRE(session.wait().empty());
    REQUIRE(session.undo().empty());
    REQUIRE(session.wait().empty());
    CHECK(!session.document().draw_data()->delta);
}

TEST_CASE("add_model_draw_data: intersection curves of a stage report are drawn as their polylines "
          "(issue 6 §2, magenta)",
          "[app][draw]")
{
    app::Model model;
    model.surface = fixtures::cube_surface();
    model.diagnosis = engine::diagnose(model.surface);
    engine::StageReport report;
    report.stage = "intersections";
    engine::ElementSet curves;
    curves.kind = "intersection_curve";
    curves.type = engine::ElementType::Vertex;
    curves.ids = {0, 1, 2, 3, 4, 5, 99}; // two curves: 0-1-2-3 and 4-5-99 (99 is no vertex)
    curves.offsets = {0, 4};
    report.flagged.push_back(curves);
    model.stage_reports.push_back(report);
    app::DrawData data = app::to_draw_data(model.surface, &model.diagnosis.report);
    const std::size_t wire = data.edge_count(app::EdgeKind::Wire);
    app::add_model_draw_data(data, model);
    REQUIRE(data.edge_count(app::EdgeKind::Intersection) == 4); // 3 + 1 (the pair naming 99 is skipped)
    CHECK(data.edge_count(app::EdgeKind::Wire) == wire);
    const std::size_t first = data.first_index(app::EdgeKind::Intersection);
    CHECK(std::vector<std::uint32_t>(data.line_indices.begin() + static_cast<std::ptrdiff_t>(first),
                                     data.line_indices.end()) == std::vector<std::uint32_t>{0, 1, 1, 2, 2, 3, 4, 5});
}
