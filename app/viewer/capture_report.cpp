#include "viewer/capture_report.h"

#include "viewer/app_state.h"

#include "viewer/mesher.h"

#include <algorithm>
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
        {"feature_edge", rgb(palette::feature_edge)},
        {"corner", rgb(palette::corner)},
        {"intersection_curve", rgb(palette::intersection_curve)},
        {"stage_flagged", rgb(palette::stage_flagged)},
        {"stage_changed", rgb(palette::stage_changed)},
    };
    j["corner_points"] = info.corner_points;
    j["color_mode"] = color_mode_name(info.view.color_mode);
    j["deviation_max"] = info.deviation_max;
    nlohmann::json ramp = nlohmann::json::array();
    for (int i = 0; i <= 4; ++i)
        ramp.push_back(rgb(color_ramp(0.25f * static_cast<float>(i))));
    j["color_ramp"] = ramp;
    j["mesher"] = {
        {"running", info.mesh_live != nullptr},
        {"paused", info.mesh_live && info.mesh_live->paused()},
        {"phase", info.mesh_live ? info.mesh_live->phase() : std::string()},
        {"preview_revision", info.mesh_live ? info.mesh_live->snapshot.revision() : 0},
        {"preview_triangles", info.preview_triangles},
        {"frames_while_meshing", info.mesh_frames.frames()},
        {"frame_mean_ms", info.mesh_frames.mean_ms()},
        {"frame_p95_ms", info.mesh_frames.p95_ms()},
        {"frame_max_ms", info.mesh_frames.max_ms()},
        {"frames_over_50ms", info.mesh_frames.count_over(50.0)},
        {"idle_frames", info.idle_frames.frames()},
        {"idle_frame_mean_ms", info.idle_frames.mean_ms()},
        {"idle_frame_p95_ms", info.idle_frames.p95_ms()},
        {"idle_frame_max_ms", info.idle_frames.max_ms()},
    };
    if (info.mesh_stats)
    {
        const MeshFrameStats& m = *info.mesh_stats;
        j["mesher"]["preview_uploads"] = m.preview_uploads;
        j["mesher"]["preview_facets"] = m.preview_facets;
        j["mesher"]["preview_facets_uploaded"] = m.preview_facets_uploaded;
        j["mesher"]["preview_bytes"] = m.preview_bytes;
        j["mesher"]["part_frames"] = m.part_frames;
        j["mesher"]["max_part_facets"] = m.max_part_facets;
    }
    if (info.upload)
        j["upload"] = {
            {"frames", info.upload->frames},
            {"max_frame_bytes", info.upload->max_frame_bytes},
            {"last_frames", info.upload->last_frames},
            {"last_bytes", info.upload->last_bytes},
            {"delta_uploads", info.upload->delta_uploads},
            {"pending_bytes", info.upload->total_bytes - info.upload->done_bytes},
            {"chunks", info.cache_chunks},
        };
    j["orbit"] = {
        {"frames", info.orbit_frames.frames()},
        {"frame_mean_ms", info.orbit_frames.mean_ms()},
        {"frame_p95_ms", info.orbit_frames.p95_ms()},
        {"frame_max_ms", info.orbit_frames.max_ms()},
        {"drawn_facets", info.orbit_drawn_facets},
    };
    j["drawn_facets"] = info.drawn_facets;
    j["scene_parts"] = info.scene_parts;
    if (info.doc_parts)
        j["doc_parts"] = {{"part_frames", info.doc_parts->part_frames},
                          {"max_part_facets", info.doc_parts->max_part_facets},
                          {"pictures", info.doc_parts->pictures}};
    j["wireframe"] = info.view.wireframe;
    // Colour by part / zone / shell: how many groups, and the colours of the first ones (id order).
    nlohmann::json groups = nlohmann::json::array();
    for (std::size_t i = 0; i < std::min<std::size_t>(info.group_count, 64); ++i)
        groups.push_back(rgb(group_color(static_cast<std::uint32_t>(i))));
    j["groups"] = {{"count", info.group_count}, {"colors", groups}};
    const StageOverlayInfo& o = info.overlay;
    j["show_before"] = info.showing_before;
    j["stage_overlay"] = {
        {"on", info.view.stage_overlay},
        {"stage", o.stage},
        {"side", info.showing_before ? "before" : "after"},
        {"sets_drawn", o.sets_drawn},
        {"sets_skipped", o.sets_skipped},
        {"skipped", o.skipped_kinds},
        {"flagged_edges", o.flagged_edges},
        {"changed_edges", o.changed_edges},
        {"flagged_facets", o.flagged_facets},
        {"changed_facets", o.changed_facets},
    };
    nlohmann::json drawn = nlohmann::json::object();
    drawn["wire"] = info.drawn_edges[static_cast<std::size_t>(EdgeKind::Wire)];
    for (std::size_t k = 1; k < edge_kind_count; ++k)
        drawn[report_kind(static_cast<EdgeKind>(k))] = info.drawn_edges[k];
    j["drawn_edges"] = drawn;
    if (info.draw)
        j["draw_arrays"] = {{"seconds", info.draw->build_seconds},
                            {"cpu_seconds", info.draw->build_cpu_seconds},
                            {"system_seconds", info.draw->build_system_seconds},
                            {"page_faults", info.draw->build_page_faults},
                            {"updated", info.draw->delta != nullptr},
                            {"touched_facets", info.draw->delta ? info.draw->delta->touched_facets : 0}};
    if (info.model)
    {
        const engine::Diagnosis& d = info.model->diagnosis;
        j["model"] = {
            {"path", info.model->path},
            {"step", info.model->step},
            {"holes", info.model->boundary_loops.size()},
            {"rediagnosed", info.model->rediagnosed},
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
        if (const engine::Features* f = info.model->features.get())
            j["model"]["features"] = {{"feature_edges", f->report.count("feature_edges")},
                             {"curves", f->curves.size()},
                             {"corners", f->report.count("corners")},
                             {"warnings", f->report.warnings}};
        if (const MeshInfo* m = info.model->mesh.get())
        {
            const engine::MeshQuality& q = m->quality;
            j["model"]["mesh"] = {
                {"size", m->settings.size},
                {"triangles", q.triangles},
                {"min_angle", q.min_angle},
                {"max_angle", q.max_angle},
                {"min_angle_below_30", q.min_angle_below_30},
                {"radius_ratio_mean", q.radius_ratio_mean},
                {"radius_ratio_min", q.radius_ratio_min},
                {"min_angle_histogram", q.min_angle_histogram},
                {"radius_ratio_histogram", q.radius_ratio_histogram},
                {"hausdorff", q.hausdorff},
                {"hausdorff_relative", q.hausdorff_relative},
                {"max_deviation", m->max_deviation},
                {"mean_deviation", m->mean_deviation},
                {"input_diagonal", m->input_diagonal},
                {"feature_edges", m->feature_edges.size()},
                {"input_feature_edges", m->input_feature_edges},
                {"closed_manifold_oriented", q.closed_manifold_oriented()},
                {"near_contacts", m->near_contacts},
                {"seconds", m->seconds},
            };
        }
    }
    else
    {
        j["model"] = nullptr;
    }
    j["browser"] = {{"visible", info.browser_visible}, {"dir", info.browser_dir}, {"name", info.browser_name}};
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
