#include <catch2/catch.hpp>

#include <chrono>
#include <memory>
#include <thread>

#include "fixtures.h"
#include "viewer/draw_data.h"
#include "viewer/mesher.h"
#include "viewer/session.h"

using fixtures::cube_surface;

namespace {

app::ModelPtr cube_model(double size)
{
    app::Model base;
    base.path = "cube.stl";
    return app::derive_model(base, cube_surface({0, 0, 0}, size), "load", engine::no_progress());
}

} // namespace

TEST_CASE("to_mesh_options: the viewer's defaults are the engine's (what the CLI meshes with)", "[app][mesher]")
{
    const engine::MeshOptions defaults;
    const app::MesherSettings settings;
    const engine::MeshOptions o = app::to_mesh_options(settings);
    CHECK(o.size.chord_tolerance == defaults.size.chord_tolerance); // 4e-4 in the viewer until session 20
    CHECK(o.size.gradation == defaults.size.gradation);
    CHECK(o.features.feature_angle_degrees == defaults.features.feature_angle_degrees);
    CHECK(o.features.continue_angle_degrees == defaults.features.continue_angle_degrees);
    CHECK(o.features.wide_crease_width_fraction == defaults.features.wide_crease_width_fraction);
    app::MesherSettings off = settings;
    off.wide_crease_width = 0.0;
    CHECK(app::to_mesh_options(off).features.wide_crease_width_fraction == 0.0);
}

TEST_CASE("Session::mesh: a checkpoint with quality, deviation and min angles per element", "[app][mesher]")
{
    app::Session session;
    session.loaded(cube_model(10.0));
    app::MesherSettings settings;
    settings.size = 2.0;
    REQUIRE(session.mesh(settings).empty());
    CHECK(session.busy()); // always a job, whatever the size
    CHECK(session.mesh_live() != nullptr);
    REQUIRE(session.wait().empty());
    CHECK(session.mesh_live() == nullptr);
    const app::Model* m = session.model();
    REQUIRE(m);
    REQUIRE(m->mesh);
    CHECK(m->step == "mesh");
    CHECK(m->surface.facet_count() > 12);
    CHECK(m->mesh->quality.triangles == m->surface.facet_count());
    REQUIRE(m->mesh->vertex_deviation.size() == m->surface.vertex_count());
    REQUIRE(m->mesh->facet_min_angle.size() == m->surface.facet_count());
    // A cube is meshed on its faces: every vertex lies on the input surface.
    CHECK(m->mesh->max_deviation < 1e-6 * m->mesh->input_diagonal);
    CHECK(m->mesh->feature_edges.size() > 0);
    CHECK(m->diagnosis.boundary_edges == 0);
    // The stage reports: features, the mesher's, the clearance, the diagnosis.
    REQUIRE(m->stage_reports.size() == 4);
    CHECK(m->stage_reports[1].stage == "advancing_front");
    CHECK(m->stage_reports[2].stage == "clearance");
    CHECK(m->mesh->near_contacts == 0); // one cube: nothing nearly touches
    CHECK(m->mesh->clearance_tolerance == Approx(1e-8 * m->mesh->input_diagonal));
    // Undo goes back to the cube.
    REQUIRE(session.undo().empty());
    session.wait();
    CHECK(session.model()->surface.facet_count() == 12);
    CHECK_FALSE(session.model()->mesh);
}

TEST_CASE("Session::mesh: a mesh that nearly touches itself is counted and its vertices listed", "[app][mesher]")
{
    // Two cubes 1e-9 apart (5e-11 of the diagonal) at x = 0, where float32 keeps the gap (the
    // mesh is rounded to float): closed, nothing crosses, and TetGen merges their facing corners.
    engine::IndexedSoup two = cube_surface({-10.0, 0, 0}, 10.0);
    const engine::IndexedSoup other = cube_surface({1e-9, 0, 0}, 10.0);
    const auto base = static_cast<std::uint32_t>(two.positions.size());
    two.positions.insert(two.positions.end(), other.positions.begin(), other.positions.end());
    for (engine::Tri t : other.triangles)
    {
        for (auto& v : t)
            v += base;
        two.triangles.push_back(t);
    }
    app::Model loaded;
    loaded.path = "two_cubes.stl";
    app::Session session;
    session.loaded(app::derive_model(loaded, two, "load", engine::no_progress()));
    app::MesherSettings settings;
    settings.size = 5.0;
    REQUIRE(session.mesh(settings).empty());
    REQUIRE(session.wait().empty());
    const app::Model* m = session.model();
    REQUIRE(m);
    REQUIRE(m->mesh);
    CHECK(m->mesh->near_contacts >= 8); // at least the corners of the facing squares
    REQUIRE(m->stage_reports.size() == 4);
    const engine::ElementSet* listed = m->stage_reports[2].find_flagged("near_contact_vertex");
    REQUIRE(listed);
    CHECK(listed->ids.size() == m->mesh->near_contacts);
}

TEST_CASE("Session::mesh: held at a phase, the snapshot has the growing mesh; cancel leaves the document",
          "[app][mesher]")
{
    app::Session session;
    session.loaded(cube_model(10.0));
    const std::uint64_t revision = session.document().revision();
    app::MesherSettings settings;
    settings.size = 0.5; // > 4096 triangles: the mesher publishes during the fronts
    settings.pause_at = "improvement";
    REQUIRE(session.mesh(settings).empty());
    const std::shared_ptr<app::MeshLive> live = session.mesh_live();
    REQUIRE(live);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    while (!live->paused() && session.job() && !session.job()->is_ready() &&
           std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    REQUIRE(live->paused());
    CHECK(live->phase() == "improvement");
    std::uint64_t snapshot_revision = 0;
    const engine::IndexedSoup preview = live->snapshot.take(&snapshot_revision);
    CHECK(snapshot_revision > 0);
    CHECK(preview.facet_count() >= 4096);
    session.cancel();
    CHECK(session.wait().empty());
    CHECK(session.status == "mesh cancelled");
    CHECK(session.document().revision() == revision);
    CHECK(session.model()->surface.facet_count() == 12);
    CHECK(session.history().size() == 1);
}

TEST_CASE("Session::mesh: bad settings are refused before anything starts", "[app][mesher]")
{
    app::Session session;
    session.loaded(cube_model(1.0));
    app::MesherSettings settings;
    settings.feature_angle = 0.0;
    CHECK_FALSE(session.mesh(settings).empty());
    CHECK_FALSE(session.busy());
    app::MesherSettings crease;
    crease.wide_crease_width = -0.01;
    CHECK_FALSE(session.mesh(crease).empty());
    CHECK_FALSE(session.detect_features(35.0, -0.01).empty());
    CHECK_FALSE(session.busy());
}

TEST_CASE("Session::mesh: a soup the union's work bound passed through is refused, as by the CLI", "[app][mesher]")
{
    // Session 17: `surfmend-cli mesh` refused such a soup since session 16, but the viewer
    // launched the mesher on it, whose fronts then ran over each other for minutes.
    app::Model base;
    base.path = "scrambled.ply";
    app::Session session;
    session.loaded(app::derive_model(base, fixtures::scrambled(fixtures::icosphere(3)), "load", engine::no_progress()));
    app::MesherSettings settings;
    settings.size = 4.0;
    REQUIRE(session.run_stage("").empty());
    REQUIRE(session.wait().empty());
    REQUIRE(session.model());
    const std::string refusal = session.model()->mesh_refusal;
    CAPTURE(refusal);
    CHECK(refusal.find("not meshed") != std::string::npos);
    CHECK(refusal.find("per facet") != std::string::npos);
    // Kept by the steps that do not run the union: a hand edit, a diagnosis, an undo (replayed
    // from the checkpoint), features; refused before any job starts, with the CLI's option named.
    REQUIRE(session.edit(app::delete_facets({0})).empty());
    REQUIRE(session.wait().empty());
    CHECK(session.model()->mesh_refusal == refusal);
    REQUIRE(session.run_stage("diagnose").empty());
    REQUIRE(session.wait().empty());
    CHECK(session.model()->mesh_refusal == refusal);
    REQUIRE(session.undo().empty());
    REQUIRE(session.wait().empty());
    CHECK(session.model()->mesh_refusal == refusal);
    REQUIRE(session.detect_features(35.0).empty());
    REQUIRE(session.wait().empty());
    REQUIRE(session.model()->features);
    CHECK(session.model()->mesh_refusal == refusal);
    const std::string error = session.mesh(settings);
    CHECK(error.find("not meshed") != std::string::npos);
    CHECK(error.find("--max-pairs-per-facet") != std::string::npos);
    CHECK_FALSE(session.busy());
    CHECK_FALSE(session.model()->mesh);
    // The sphere itself, through the same stages, is meshed.
    app::Session clean;
    clean.loaded(app::derive_model(base, fixtures::icosphere(3), "load", engine::no_progress()));
    REQUIRE(clean.run_stage("").empty());
    REQUIRE(clean.wait().empty());
    CHECK(clean.model()->mesh_refusal.empty());
    REQUIRE(clean.mesh(settings).empty());
    REQUIRE(clean.wait().empty());
    CHECK(clean.model()->mesh);
}

TEST_CASE("add_model_draw_data: per-corner colour-map values and the feature line set", "[app][mesher]")
{
    app::Model model;
    model.surface = cube_surface({0, 0, 0}, 1.0);
    auto info = std::make_shared<app::MeshInfo>();
    info->vertex_deviation.assign(model.surface.vertex_count(), 0.0f);
    info->vertex_deviation[model.surface.triangles[0][1]] = 0.5f;
    info->facet_min_angle = app::facet_min_angles(model.surface);
    info->feature_edges = {{0, 1}, {1, 2}};
    model.mesh = info;
    app::DrawData data = app::to_draw_data(model.surface);
    const std::size_t wire = data.edge_count(app::EdgeKind::Wire);
    app::add_model_draw_data(data, model);
    REQUIRE(data.corner_deviation.size() == 36);
    CHECK(data.corner_deviation[1] == 0.5f);
    CHECK(data.corner_min_angle[0] == Approx(45.0f)); // right isosceles halves of a square
    CHECK(data.edge_count(app::EdgeKind::Feature) == 2);
    CHECK(data.edge_count(app::EdgeKind::Wire) == wire);
}

TEST_CASE("rebase: arrays move to another origin without moving in model space", "[app][mesher]")
{
    app::DrawData data = app::to_draw_data(cube_surface({10, 0, 0}, 1.0));
    const glm::dvec3 before = glm::dvec3(data.vertex_positions[0]) + data.origin;
    app::rebase(data, {0, 0, 0});
    CHECK(data.origin == glm::dvec3(0.0));
    CHECK(glm::dvec3(data.vertex_positions[0]).x == Approx(before.x));
    CHECK(data.bbox_min.x == Approx(10.0f));
}

TEST_CASE("color_ramp: blue at 0, red at 1, clamped", "[app][mesher]")
{
    CHECK(app::color_ramp(0.0f).b > 0.9f);
    CHECK(app::color_ramp(1.0f).r > 0.9f);
    CHECK(app::color_ramp(2.0f) == app::color_ramp(1.0f));
    CHECK(app::color_ramp(-1.0f) == app::color_ramp(0.0f));
}

#include "engine/analysis/deviation.h"

TEST_CASE("vertex_deviation: a vertex moved off the reference, and the facets that cut across it",
          "[app][mesher][deviation]")
{
    const engine::IndexedSoup reference = cube_surface({0, 0, 0}, 1.0);
    engine::IndexedSoup mesh = reference;
    // Find the corner (1,1,1) and pull it out along the diagonal by 0.2·√3.
    std::size_t moved = mesh.vertex_count();
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
        if (mesh.positions[v] == engine::Vec3(1, 1, 1))
            moved = v;
    REQUIRE(moved < mesh.vertex_count());
    mesh.positions[moved] += engine::Vec3(0.2, 0.2, 0.2);
    const std::vector<double> d = engine::vertex_deviation(mesh, reference);
    REQUIRE(d.size() == mesh.vertex_count());
    CHECK(d[moved] == Approx(std::sqrt(3.0) * 0.2).epsilon(1e-9));
    // The opposite corner's facets are untouched.
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v)
        if (mesh.positions[v] == engine::Vec3(0, 0, 0))
            CHECK(d[v] == Approx(0.0).margin(1e-12));
    CHECK(engine::vertex_deviation(mesh, engine::IndexedSoup{}) == std::vector<double>(mesh.vertex_count(), 0.0));
}
