#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>

#include "engine/io/write.h"
#include "fixtures.h"
#include "viewer/draw_data.h"
#include "viewer/load.h"
#include "viewer/overlays.h"
#include "viewer/selection.h"
#include "viewer/session.h"
#include "viewer/view_options.h"

namespace {

float colour_distance(const glm::vec3& a, const glm::vec3& b)
{
    return std::max({std::abs(a.r - b.r), std::abs(a.g - b.g), std::abs(a.b - b.b)});
}

//! A report like the gaps stage's: the loop it flagged (vertex ids, one item) and the facet it
//! added (ids in its output).
engine::StageReport gap_report(const engine::Tri& hole, std::uint32_t fill_facet)
{
    engine::StageReport r;
    r.stage = "gaps";
    engine::ElementSet loop{"hole", engine::ElementType::Vertex, "gap loops", {hole[0], hole[1], hole[2]}, {0, 3}};
    engine::ElementSet fill{"hole_fill", engine::ElementType::Facet, "new facets", {fill_facet}, {0, 1}};
    r.flagged.push_back(loop);
    r.changed.push_back(fill);
    return r;
}

} // namespace

TEST_CASE("facet_groups: parts, shells and zones of two cubes, one facet flipped", "[app][overlays]")
{
    engine::IndexedSoup s;
    fixtures::append_part(s, fixtures::cube_surface(), 0, "a");
    fixtures::append_part(s, fixtures::cube_surface({3, 0, 0}), 1, "b");
    REQUIRE(s.facet_count() == 24);
    std::swap(s.triangles[20][1], s.triangles[20][2]); // facet 20 (second cube) wrong side out

    const app::FacetGroups parts = app::facet_groups(s, app::ColorMode::Part);
    CHECK(parts.count == 2);
    CHECK(parts.facet_group[0] == 0);
    CHECK(parts.facet_group[23] == 1);

    const app::FacetGroups shells = app::facet_groups(s, app::ColorMode::Shell);
    CHECK(shells.count == 2);
    CHECK(shells.facet_group[11] == 0);
    CHECK(shells.facet_group[20] == 1); // connected, whatever its orientation

    // Zones stop at inconsistently oriented edges: the flipped facet is a zone of its own.
    const app::FacetGroups zones = app::facet_groups(s, app::ColorMode::Zone);
    CHECK(zones.count == 3);
    CHECK(zones.facet_group[0] == 0);
    CHECK(zones.facet_group[12] == 1);
    CHECK(zones.facet_group[20] == 2);
    CHECK(zones.facet_group[21] == 1);

    CHECK(app::facet_groups(s, app::ColorMode::Shaded).facet_group.empty());
}

TEST_CASE("zone_list: zones as facet items, largest area first, with their areas", "[app][overlays]")
{
    engine::IndexedSoup s;
    fixtures::append_part(s, fixtures::cube_surface(), 0, "a");               // area 6
    fixtures::append_part(s, fixtures::cube_surface({3, 0, 0}, 2.0), 1, "b"); // area 24
    std::swap(s.triangles[20][1], s.triangles[20][2]); // facet 20 (second cube) its own zone
    const app::ZoneList zones = app::zone_list(s);
    REQUIRE(zones.set.item_count() == 3);
    REQUIRE(zones.area.size() == 3);
    CHECK(zones.set.type == engine::ElementType::Facet);
    CHECK(zones.area[0] == Approx(22.0)); // the big cube less the flipped facet (half a 2x2 face)
    CHECK(zones.area[1] == Approx(6.0));
    CHECK(zones.area[2] == Approx(2.0));
    CHECK(app::item_ids(zones.set, 2) == std::vector<std::uint32_t>{20});
    const std::vector<std::uint32_t> small = app::item_ids(zones.set, 1);
    CHECK(small.size() == 12);
    CHECK(small.front() == 0);
    CHECK(app::item_ids(zones.set, 0).size() == 11);
    CHECK(zones.set.ids.size() == 24); // every facet once
}

TEST_CASE("facet_groups: a facet on a non-manifold edge splits zones but not shells", "[app][overlays]")
{
    engine::IndexedSoup s = fixtures::cube_surface();
    // A fin on the cube edge 0-1: that edge then has three facets.
    s.positions.push_back({0.5, -1.0, -1.0});
    s.triangles.push_back({0, 1, static_cast<std::uint32_t>(s.positions.size() - 1)});
    CHECK(app::facet_groups(s, app::ColorMode::Shell).count == 1);
    CHECK(app::facet_groups(s, app::ColorMode::Zone).count >= 2);
}

TEST_CASE("group_color: stable, distinct for neighbouring ids, away from the background", "[app][overlays]")
{
    for (std::uint32_t i = 0; i < 32; ++i)
    {
        const glm::vec3 c = app::group_color(i);
        CHECK(c == app::group_color(i));
        CHECK(colour_distance(c, app::palette::background) > 0.3f);
        for (std::uint32_t j = 0; j < i && i < 12; ++j)
            CHECK(colour_distance(c, app::group_color(j)) > 0.08f);
    }
    CHECK(colour_distance(app::group_color(0), app::group_color(1)) > 0.3f);
}

TEST_CASE("add_stage_overlay: ids on the stage's output, and on its input where they fit", "[app][overlays]")
{
    const engine::IndexedSoup after = fixtures::cube_surface();
    engine::IndexedSoup before = after;
    const engine::Tri hole = before.triangles.back();
    before.triangles.pop_back(); // the stage's input had a hole; the stage filled it (facet 11)
    const engine::StageReport report = gap_report(hole, 11);

    app::DrawData on_after = app::to_draw_data(after);
    const app::StageOverlayInfo a = app::add_stage_overlay(on_after, after, report, app::OverlaySide::After);
    CHECK(a.stage == "gaps");
    CHECK(a.sets_drawn == 2);
    CHECK(a.sets_skipped == 0);
    CHECK(a.flagged_edges == 3); // the loop, closed
    CHECK(a.changed_facets == 1);
    CHECK(a.changed_edges == 3); // the sides of the new facet
    CHECK(on_after.edge_count(app::EdgeKind::StageFlagged) == 3);
    CHECK(on_after.edge_count(app::EdgeKind::StageChanged) == 3);
    CHECK((on_after.corner_flags[33] & app::facet_stage_changed) != 0);
    CHECK((on_after.corner_flags[0] & app::facet_stage_changed) == 0);
    CHECK(on_after.line_offsets.back() == on_after.line_indices.size());

    CHECK(app::ids_match(report.flagged[0], before, after));
    CHECK_FALSE(app::ids_match(report.changed[0], before, after)); // facet 11 is new

    app::DrawData on_before = app::to_draw_data(before);
    const app::StageOverlayInfo b =
        app::add_stage_overlay(on_before, before, report, app::OverlaySide::Before, &after);
    CHECK(b.sets_drawn == 1);
    CHECK(b.sets_skipped == 1);
    REQUIRE(b.skipped_kinds.size() == 1);
    CHECK(b.skipped_kinds[0] == "changed hole_fill");
    CHECK(b.flagged_edges == 3);
    CHECK(b.changed_facets == 0);
    CHECK(on_before.edge_count(app::EdgeKind::StageChanged) == 0);

    // A vertex that moved no longer fits the input.
    engine::IndexedSoup moved = before;
    moved.positions[hole[0]].x += 0.25;
    CHECK_FALSE(app::ids_match(report.flagged[0], moved, after));

    // Again on the same arrays: replaces, does not add up.
    const app::StageOverlayInfo again = app::add_stage_overlay(on_after, after, report, app::OverlaySide::After);
    CHECK(again.flagged_edges == 3);
    CHECK(on_after.edge_count(app::EdgeKind::StageFlagged) == 3);
}

TEST_CASE("Session::stage_input: the input of the stage run, none for a load or after undo", "[app][overlays]")
{
    engine::IndexedSoup open = fixtures::cube_surface();
    open.triangles.pop_back();
    const std::string path = fixtures::temp_dir() + "/overlay_open_cube.stl";
    engine::write_model(open, path);
    app::Session session;
    session.loaded(app::load_model(path, engine::no_progress()));
    const app::ModelPtr loaded = session.document().share_model();
    CHECK(session.stage_input() == nullptr);
    CHECK(app::stage_report_of(*session.model()) == nullptr);

    REQUIRE(session.run_stage("gaps") == "");
    CHECK(session.model()->surface.facet_count() == 12);
    CHECK(session.stage_input() == loaded);
    const engine::StageReport* report = app::stage_report_of(*session.model());
    REQUIRE(report);
    CHECK(report->stage == "gaps");
    REQUIRE(report->find_flagged("hole"));
    REQUIRE(report->find_changed("hole_fill"));
    // The loop's vertex ids mean the same on the input; the fill only exists in the output.
    CHECK(app::ids_match(*report->find_flagged("hole"), loaded->surface, session.model()->surface));
    CHECK_FALSE(app::ids_match(*report->find_changed("hole_fill"), loaded->surface, session.model()->surface));

    REQUIRE(session.undo() == "");
    CHECK(session.stage_input() == nullptr);
    REQUIRE(session.redo() == "");
    CHECK(session.stage_input() == loaded);

    // An edit after the stage: no stage input any more.
    REQUIRE(session.edit(app::flip_facets({0})) == "");
    CHECK(session.stage_input() == nullptr);
}
