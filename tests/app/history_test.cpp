#include <catch2/catch.hpp>

#include <algorithm>
#include <array>
#include <tuple>

#include "engine/io/write.h"
#include "engine/pipeline.h"
#include "fixtures.h"
#include "viewer/history.h"
#include "viewer/load.h"
#include "viewer/session.h"

namespace {

app::ModelPtr cube_model()
{
    const std::string path = fixtures::temp_dir() + "/history_cube.stl";
    engine::write_model(fixtures::cube_surface(), path);
    return app::load_model(path, engine::no_progress());
}

//! Facets as sorted vertex-position triples, orientation kept: the facet *set*.
std::vector<std::array<double, 9>> facet_set(const engine::IndexedSoup& s)
{
    std::vector<std::array<double, 9>> out;
    for (const auto& t : s.triangles)
    {
        // Rotate so the smallest vertex id... positions compare exactly.
        std::array<engine::Vec3, 3> p = {s.positions[t[0]], s.positions[t[1]], s.positions[t[2]]};
        auto less = [](const engine::Vec3& a, const engine::Vec3& b) {
            return std::tie(a.x, a.y, a.z) < std::tie(b.x, b.y, b.z);
        };
        while (less(p[1], p[0]) || less(p[2], p[0]))
            std::rotate(p.begin(), p.begin() + 1, p.end());
        out.push_back({p[0].x, p[0].y, p[0].z, p[1].x, p[1].y, p[1].z, p[2].x, p[2].y, p[2].z});
    }
    std::sort(out.begin(), out.end());
    return out;
}

} // namespace

TEST_CASE("Session: undo restores the exact previous facet set, redo the edited one", "[app][history]")
{
    app::Session session;
    session.loaded(cube_model());
    const auto original = facet_set(session.model()->surface);
    const auto revision = session.document().revision();

    REQUIRE(session.edit(app::delete_facets({1, 4})) == "");
    CHECK(session.document().revision() > revision);
    CHECK(session.model()->surface.facet_count() == 10);
    CHECK(session.model()->diagnosis.boundary_edges > 0);
    const auto deleted = facet_set(session.model()->surface);

    REQUIRE(session.edit(app::fill_hole(session.model()->boundary_loops.at(0))) == "");
    const auto filled = facet_set(session.model()->surface);
    REQUIRE(session.edit(app::flip_facets({0})) == "");
    REQUIRE(session.edit(app::move_vertex(0, {0.5, 0.5, 0.5})) == "");
    CHECK(session.history().size() == 5);

    REQUIRE(session.undo() == "");
    REQUIRE(session.undo() == "");
    CHECK(facet_set(session.model()->surface) == filled);
    REQUIRE(session.undo() == "");
    CHECK(facet_set(session.model()->surface) == deleted);
    REQUIRE(session.undo() == "");
    CHECK(facet_set(session.model()->surface) == original);
    CHECK(session.undo() == "nothing to undo");
    REQUIRE(session.redo() == "");
    CHECK(facet_set(session.model()->surface) == deleted);
    REQUIRE(session.redo() == "");
    CHECK(facet_set(session.model()->surface) == filled);
    CHECK(session.model()->diagnosis.boundary_edges == 0);

    // A new edit drops the redo tail.
    REQUIRE(session.edit(app::split_facet(2)) == "");
    CHECK_FALSE(session.history().can_redo());
    CHECK(session.redo() == "nothing to redo");
}

TEST_CASE("Session: replay from a checkpoint when the snapshots were thinned", "[app][history]")
{
    app::Session session;
    session.loaded(cube_model());
    std::vector<std::vector<std::array<double, 9>>> states{facet_set(session.model()->surface)};
    for (std::uint32_t i = 0; i < 11; ++i)
    {
        REQUIRE(session.edit(app::split_facet(i)) == "");
        states.push_back(facet_set(session.model()->surface));
    }
    // Load + every 8th edit + the current one keep a snapshot; the others are replayed.
    CHECK(session.history().snapshot_count() < session.history().size());
    for (std::size_t i = states.size() - 1; i-- > 0;)
    {
        REQUIRE(session.undo() == "");
        CHECK(facet_set(session.model()->surface) == states[i]);
    }
    REQUIRE(session.go_to(7) == "");
    CHECK(facet_set(session.model()->surface) == states[7]);
}

TEST_CASE("History: the byte budget evicts the oldest checkpoints", "[app][history]")
{
    const app::ModelPtr base = cube_model();
    const std::size_t one = base->byte_size();
    app::History history(3 * one + one / 2, 1); // every edit a checkpoint, room for three
    history.reset(base);
    for (int i = 0; i < 6; ++i)
    {
        auto next = std::make_shared<app::Model>(*base);
        next->step = "edit " + std::to_string(i);
        history.push_edit(app::split_facet(0), next);
    }
    CHECK(history.bytes() <= history.byte_budget());
    CHECK(history.evicted() > 0);
    CHECK(history.current() == history.size() - 1);
    CHECK(history.entry(0).snapshot != nullptr); // the front is always rebuildable
}

TEST_CASE("Session: stages run and keep their snapshot, step back and forward", "[app][history]")
{
    app::Session session;
    session.loaded(cube_model());
    const auto names = app::Session::stage_names();
    REQUIRE(names.back() == "diagnose");
    REQUIRE(names.size() == engine::repair_stage_names().size() + 1);
    CHECK(session.current_stage() == -1);
    CHECK(session.run_stage("nope").find("unknown stage 'nope'") == 0);

    REQUIRE(session.step_forward() == "");
    CHECK(session.current_stage() == 0);
    CHECK(session.model()->step == "stage " + names[0]);
    CHECK_FALSE(session.model()->stage_reports.empty());
    CHECK(session.model()->surface.facet_count() == 12);

    REQUIRE(session.run_stage("diagnose") == "");
    CHECK(session.current_stage() == static_cast<int>(names.size()) - 1);
    REQUIRE(session.step_back() == "");
    CHECK(session.current_stage() == 0);
    REQUIRE(session.step_forward() == ""); // the redo tail holds the diagnose run
    CHECK(session.current_stage() == static_cast<int>(names.size()) - 1);
    CHECK(session.step_forward() == "the last stage has run");

    REQUIRE(session.run_stage("") == "");
    CHECK(session.model()->step == "run all");
    CHECK(session.model()->stage_reports.back().stage == "diagnose");
}

TEST_CASE("Session: large models run the edit on a job", "[app][history]")
{
    app::Session session;
    session.sync_limit = 0; // everything on the worker
    session.loaded(cube_model());
    REQUIRE(session.edit(app::delete_facets({0})) == "");
    CHECK(session.busy());
    CHECK(session.edit(app::delete_facets({1})).find("busy") == 0);
    CHECK(session.wait() == "");
    CHECK_FALSE(session.busy());
    CHECK(session.model()->surface.facet_count() == 11);
    // A refused edit comes back through poll()/wait().
    REQUIRE(session.edit(app::delete_facets({99})) == "");
    CHECK_THAT(session.wait(), Catch::Matchers::Contains("does not exist"));
    CHECK(session.model()->surface.facet_count() == 11);
}

TEST_CASE("Session: export refuses the input file unless forced, report JSON", "[app][history]")
{
    app::Session session;
    session.loaded(cube_model());
    const std::string input = session.model()->path;
    CHECK(session.is_input_file(input));
    CHECK_THAT(session.export_model(input, engine::WriteFormat::Auto, false),
               Catch::Matchers::Contains("input file"));
    const std::string out = fixtures::temp_dir() + "/exported.obj";
    REQUIRE(session.export_model(out, engine::WriteFormat::Auto, false) == "");
    CHECK(app::load_model(out, engine::no_progress())->surface.facet_count() == 12);
    REQUIRE(session.export_model(input, engine::WriteFormat::StlAscii, true) == "");
    const std::string json = fixtures::temp_dir() + "/report.json";
    REQUIRE(session.export_report(json) == "");
    CHECK_THAT(fixtures::read_file(json), Catch::Matchers::Contains("\"boundary_edges\": 0"));
}
