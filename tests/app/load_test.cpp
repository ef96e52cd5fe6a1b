#include <catch2/catch.hpp>

#include "engine/core/error.h"
#include "engine/io/write.h"
#include "fixtures.h"
#include "viewer/capture_report.h"
#include "viewer/load.h"

TEST_CASE("load_model: reads, welds and diagnoses a file", "[app][load]")
{
    const std::string path = fixtures::temp_dir() + "/cube.stl";
    engine::write_model(fixtures::cube_surface(), path);
    const app::ModelPtr model = app::load_model(path, engine::no_progress());
    REQUIRE(model);
    CHECK(model->path == path);
    CHECK(model->file_name() == "cube.stl");
    CHECK(model->surface.facet_count() == 12);
    CHECK(model->surface.vertex_count() == 8); // welded
    CHECK(model->diagnosis.facets == 12);
    CHECK(model->diagnosis.boundary_edges == 0);
    CHECK(model->diagnosis.topologically_clean());
}

TEST_CASE("load_model: an unreadable file throws IoError", "[app][load]")
{
    CHECK_THROWS_AS(app::load_model(fixtures::temp_dir() + "/missing.stl", engine::no_progress()),
                    engine::IoError);
}

TEST_CASE("capture_report_json: the view rectangle and the drawn edge counts", "[app][capture]")
{
    app::CaptureInfo info;
    info.image = "a.png";
    info.width = 1000;
    info.height = 700;
    info.view_x = 330;
    info.drawn_edges[static_cast<std::size_t>(app::EdgeKind::Boundary)] = 54;
    const std::string json = app::capture_report_json(info);
    CHECK_THAT(json, Catch::Matchers::Contains("\"boundary_edge\": 54"));
    CHECK_THAT(json, Catch::Matchers::Contains("\"model\": null"));
    CHECK_THAT(json, Catch::Matchers::Contains("330,"));
}
