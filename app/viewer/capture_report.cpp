#include "viewer/capture_report.h"

#include <cmath>
#include <fstream>

#include <nlohmann/json.hpp>

namespace app {

namespace {

nlohmann::json rgb(const glm::vec3& c)
{
    return {std::lround(c.r * 255.0f), std::lround(c.g * 255.0f), std::lround(c.b * 255.0f)};
}

} // namespace

std::string capture_report_json(const CaptureInfo& info)
{
    nlohmann::json j;
    j["image"] = info.image;
    j["width"] = info.width;
    j["height"] = info.height;
    // x, y, w, h in image pixels, origin top-left (as image tools count).
    j["view_rect"] = {info.view_x, 0, info.view_width >= 0 ? info.view_width : info.width - info.view_x,
                      info.height};
    j["selected_facets"] = info.selected_facets;
    j["highlighted_edges"] = info.highlighted_edges;
    j["max_frame_ms"] = info.max_frame_ms;
    j["colors"] = {
        {"background", rgb(palette::background)},
        {"front_face", rgb(palette::front_face)},
        {"back_face", rgb(palette::back_face)},
        {"boundary_edge", rgb(palette::boundary_edge)},
        {"nonmanifold_edge", rgb(palette::nonmanifold_edge)},
        {"inconsistent_edge", rgb(palette::inconsistent_edge)},
        {"degenerate_facet", rgb(palette::degenerate_facet)},
        {"selection", rgb(palette::selection)},
    };
    j["wireframe"] = info.view.wireframe;
    nlohmann::json drawn = nlohmann::json::object();
    drawn["wire"] = info.drawn_edges[static_cast<std::size_t>(EdgeKind::Wire)];
    for (std::size_t k = 1; k < edge_kind_count; ++k)
        drawn[report_kind(static_cast<EdgeKind>(k))] = info.drawn_edges[k];
    j["drawn_edges"] = drawn;
    if (info.model)
    {
        const engine::Diagnosis& d = info.model->diagnosis;
        j["model"] = {
            {"path", info.model->path},
            {"step", info.model->step},
            {"holes", info.model->boundary_loops.size()},
            {"format", info.model->format},
            {"facets", d.facets},
            {"vertices", d.vertices},
            {"parts", d.parts},
            {"boundary_edges", d.boundary_edges},
            {"nonmanifold_edges", d.nonmanifold_edges},
            {"inconsistent_edges", d.inconsistent_edges},
            {"shells", d.shells},
            {"degenerate_facets", d.degenerate_facets},
            {"duplicate_facets", d.duplicate_facets},
        };
    }
    else
    {
        j["model"] = nullptr;
    }
    return j.dump(2) + "\n";
}

std::string write_capture_report(const std::string& path, const CaptureInfo& info)
{
    std::ofstream out(path, std::ios::binary);
    out << capture_report_json(info);
    out.close();
    if (!out)
        return "cannot write " + path;
    return {};
}

} // namespace app
