#include "viewer/panels/mesher_panel.h"

#include <algorithm>
#include <cstdio>
#include <string>

#include "imgui.h"

#include "viewer/mesher.h"

namespace app {

namespace {

ImU32 ramp_color(float t)
{
    const glm::vec3 c = color_ramp(t);
    return ImGui::GetColorU32(ImVec4(c.r, c.g, c.b, 1.0f));
}

//! A horizontal colour bar of color_ramp() with its two end labels.
void ramp_legend(const char* low, const char* high, bool reversed)
{
    const float width = ImGui::GetContentRegionAvail().x;
    const float height = ImGui::GetTextLineHeight();
    const ImVec2 p = ImGui::GetCursorScreenPos();
    ImDrawList* draw = ImGui::GetWindowDrawList();
    constexpr int steps = 16;
    for (int i = 0; i < steps; ++i)
    {
        const float t0 = static_cast<float>(i) / steps, t1 = static_cast<float>(i + 1) / steps;
        const float a = reversed ? 1.0f - t0 : t0, b = reversed ? 1.0f - t1 : t1;
        draw->AddRectFilledMultiColor(ImVec2(p.x + t0 * width, p.y), ImVec2(p.x + t1 * width, p.y + height),
                                      ramp_color(a), ramp_color(b), ramp_color(b), ramp_color(a));
    }
    ImGui::Dummy(ImVec2(width, height));
    ImGui::TextUnformatted(low);
    const float high_width = ImGui::CalcTextSize(high).x;
    ImGui::SameLine(std::max(width - high_width, 0.0f));
    ImGui::TextUnformatted(high);
}

template <std::size_t N>
void histogram(const char* label, const std::array<std::size_t, N>& bins, const char* caption)
{
    float values[N];
    float top = 1.0f;
    for (std::size_t i = 0; i < N; ++i)
    {
        values[i] = static_cast<float>(bins[i]);
        top = std::max(top, values[i]);
    }
    ImGui::PlotHistogram(label, values, static_cast<int>(N), 0, caption, 0.0f, top * 1.1f,
                         ImVec2(ImGui::GetContentRegionAvail().x, 70.0f));
}

void row(const char* name, const char* format, double value)
{
    ImGui::TableNextRow();
    ImGui::TableNextColumn();
    ImGui::TextUnformatted(name);
    ImGui::TableNextColumn();
    ImGui::Text(format, value);
}

void draw_settings(MesherPanel& panel, AppState& state)
{
    MesherSettings& s = state.mesher;
    Session& session = state.session;
    ImGui::PushItemWidth(-130.0f);
    ImGui::InputDouble("Size h (0 = auto)", &s.size, 0.0, 0.0, "%.4g");
    float angle = static_cast<float>(s.feature_angle);
    if (ImGui::SliderFloat("Feature angle", &angle, 5.0f, 90.0f, "%.0f deg"))
        s.feature_angle = angle;
    ImGui::InputDouble("Curvature tol", &s.chord_tolerance, 0.0, 0.0, "%.1e");
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip("chord tolerance x bounding-box diagonal; 0 = no curvature sizing");
    ImGui::InputDouble("Wide creases", &s.wide_crease_width, 0.0, 0.0, "%.3g");
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip("a crease from 25 deg up to the feature angle is a ridge where the faces on both\n"
                          "sides stay flat this far from it (x bounding-box diagonal); 0 = off");
    float gradation = static_cast<float>(s.gradation);
    if (ImGui::SliderFloat("Gradation", &gradation, 0.05f, 2.0f, "%.2f"))
        s.gradation = gradation;
    ImGui::PopItemWidth();
    s.size = std::max(s.size, 0.0);
    s.chord_tolerance = std::max(s.chord_tolerance, 0.0);
    s.wide_crease_width = std::max(s.wide_crease_width, 0.0);

    ImGui::BeginDisabled(!session.model() || session.busy());
    if (ImGui::Button("Start meshing"))
    {
        MesherSettings run = s;
        run.pause_at.clear();
        panel.message = session.mesh(run);
    }
    ImGui::EndDisabled();
    if (!panel.message.empty())
        ImGui::TextWrapped("%s", panel.message.c_str());
}

void draw_progress(AppState& state)
{
    Session& session = state.session;
    const auto& live = session.mesh_live();
    if (!live || !session.job())
        return;
    const auto& progress = session.job()->progress();
    const float fraction = progress.fraction();
    std::string phase = live->phase();
    char caption[128];
    std::snprintf(caption, sizeof caption, "%s  %llu", phase.empty() ? "starting" : phase.c_str(),
                  static_cast<unsigned long long>(progress.done()));
    // Unknown length (the fronts): a bar that moves with the triangles made so far.
    const float shown = fraction >= 0.0f ? fraction
                                         : static_cast<float>(state.preview_triangles % 20000) / 20000.0f;
    ImGui::ProgressBar(shown, ImVec2(-1.0f, 0.0f), caption);
    ImGui::Text("triangles so far: %zu", state.preview_triangles);
    if (live->paused())
    {
        ImGui::TextColored(ImVec4(1.0f, 0.8f, 0.3f, 1.0f), "held at phase '%s'", phase.c_str());
        ImGui::SameLine();
        if (ImGui::Button("Resume"))
            session.resume();
    }
    ImGui::BeginDisabled(session.job()->stop_requested());
    if (ImGui::Button("Cancel meshing"))
        session.cancel();
    ImGui::EndDisabled();
    const FrameStats& f = state.mesh_frames.frames;
    ImGui::TextDisabled("frames: %zu, mean %.1f ms, p95 %.1f ms, max %.1f ms", f.frames(), f.mean_ms(), f.p95_ms(),
                        f.max_ms());
}

void draw_result(AppState& state, MesherActions& actions)
{
    const Model* model = state.session.model();
    if (!model || !model->mesh)
    {
        ImGui::TextDisabled("No mesher result: the current surface is not a mesh.");
        return;
    }
    const MeshInfo& m = *model->mesh;
    const engine::MeshQuality& q = m.quality;
    ImGui::Text("Result: %zu triangles in %.2f s", q.triangles, m.seconds);
    if (q.closed_manifold_oriented())
        ImGui::TextColored(ImVec4(0.5f, 0.9f, 0.5f, 1.0f), "closed, manifold, oriented");
    else
        ImGui::TextColored(ImVec4(1.0f, 0.6f, 0.3f, 1.0f), "open: %zu boundary, %zu non-manifold edges",
                           q.boundary_edges, q.nonmanifold_edges);
    if (m.near_contacts > 0)
        ImGui::TextColored(ImVec4(1.0f, 0.6f, 0.3f, 1.0f),
                           "%zu vertices within %.2g of a facet not their own:\nTetGen may refuse it "
                           "(the \"clearance\" report lists them)",
                           m.near_contacts, m.clearance_tolerance);
    const ImGuiTableFlags flags = ImGuiTableFlags_RowBg | ImGuiTableFlags_BordersInnerV;
    if (ImGui::BeginTable("quality", 2, flags))
    {
        row("min angle", "%.1f deg", q.min_angle);
        row("max angle", "%.1f deg", q.max_angle);
        row("min angle < 30 deg", "%.0f", static_cast<double>(q.min_angle_below_30));
        row("radius ratio mean", "%.3f", q.radius_ratio_mean);
        row("radius ratio min", "%.3f", q.radius_ratio_min);
        row("edge / h in [0.7,1.4]", "%.2f", q.edge_ratio_in_range);
        row("Hausdorff / diagonal", "%.2e", q.hausdorff_relative);
        row("max deviation", "%.3g", m.max_deviation);
        row("mean deviation", "%.3g", m.mean_deviation);
        ImGui::EndTable();
    }
    histogram("##min_angle", q.min_angle_histogram, "min angle, 0..60 deg");
    histogram("##radius_ratio", q.radius_ratio_histogram, "radius ratio, 0..1");

    ImGui::TextUnformatted("Colour");
    int mode = static_cast<int>(state.view.color_mode);
    ImGui::RadioButton("shaded", &mode, 0);
    ImGui::SameLine();
    ImGui::RadioButton("deviation", &mode, 1);
    ImGui::SameLine();
    ImGui::RadioButton("min angle", &mode, 2);
    ImGui::RadioButton("part", &mode, static_cast<int>(ColorMode::Part));
    ImGui::SameLine();
    ImGui::RadioButton("zone", &mode, static_cast<int>(ColorMode::Zone));
    ImGui::SameLine();
    ImGui::RadioButton("shell", &mode, static_cast<int>(ColorMode::Shell));
    state.view.color_mode = static_cast<ColorMode>(mode);
    ImGui::Checkbox("Feature edges (blue)", &state.view.feature_edges);
    if (state.view.color_mode == ColorMode::Deviation)
    {
        const double top = state.view.deviation_max > 0.0f ? state.view.deviation_max : m.max_deviation;
        char high[64];
        std::snprintf(high, sizeof high, "%.3g (%.2e diag)", top, m.input_diagonal > 0 ? top / m.input_diagonal : 0.0);
        ramp_legend("0", high, false);
    }
    else if (state.view.color_mode == ColorMode::Quality)
        ramp_legend("0 deg", "60 deg", true);
    if (ImGui::Button("Export mesh..."))
        actions.export_mesh = true;
}

void draw_features(MesherPanel& panel, AppState& state)
{
    Session& session = state.session;
    const Model* model = session.model();
    ImGui::TextUnformatted("Features");
    ImGui::BeginDisabled(!model || session.busy());
    if (ImGui::Button("Detect features"))
        panel.message = session.detect_features(state.mesher.feature_angle, state.mesher.wide_crease_width);
    ImGui::EndDisabled();
    const engine::Features* features = model ? model->features.get() : nullptr;
    if (!features)
    {
        ImGui::SameLine();
        ImGui::TextDisabled("(the mesher detects its own)");
        return;
    }
    ImGui::SameLine();
    ImGui::Text("%.0f edges, %zu curves, %.0f corners", features->report.count("feature_edges"),
                features->curves.size(), features->report.count("corners"));
    const auto& edge = session.selection().edge;
    ImGui::BeginDisabled(!edge || session.busy());
    std::uint32_t curve = engine::invalid_id;
    if (edge)
    {
        const std::uint32_t e = engine::find_edge(features->edges, edge->first, edge->second);
        if (e != engine::invalid_id && e < features->curve_of_edge.size())
            curve = features->curve_of_edge[e];
    }
    if (ImGui::Button("Add picked edge") && edge)
    {
        engine::FeatureEdit edit;
        edit.add_edges = {*edge};
        panel.message = session.edit_features(edit, "add 1 feature edge(s)");
    }
    ImGui::SameLine();
    if (ImGui::Button("Remove it") && edge)
    {
        engine::FeatureEdit edit;
        edit.remove_edges = {*edge};
        panel.message = session.edit_features(edit, "remove 1 feature edge(s)");
    }
    ImGui::SameLine();
    ImGui::BeginDisabled(curve == engine::invalid_id);
    if (ImGui::Button("Remove its curve"))
    {
        engine::FeatureEdit edit;
        edit.remove_curves = {curve};
        panel.message = session.edit_features(edit, "remove 1 feature curve(s)");
    }
    ImGui::EndDisabled();
    ImGui::EndDisabled();
    if (!edge)
        ImGui::TextDisabled("pick an edge in the view (click near it)");
    for (const auto& w : features->report.warnings)
        ImGui::TextWrapped("%s", w.c_str());
}

} // namespace

MesherActions MesherPanel::draw(AppState& state)
{
    MesherActions actions;
    draw_features(*this, state);
    ImGui::Separator();
    draw_settings(*this, state);
    ImGui::Separator();
    draw_progress(state);
    draw_result(state, actions);
    return actions;
}

} // namespace app
