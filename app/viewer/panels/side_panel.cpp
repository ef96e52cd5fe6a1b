#include "viewer/panels/side_panel.h"

#include <algorithm>
#include <cstdio>
#include <string>

#include "imgui.h"

namespace app {

namespace {

ImVec4 to_imgui(const glm::vec3& c, float alpha = 1.0f)
{
    return ImVec4(c.r, c.g, c.b, alpha);
}

const ImVec4 error_color(1.0f, 0.45f, 0.40f, 1.0f);
const ImVec4 ok_color(0.45f, 0.85f, 0.45f, 1.0f);

void row(const char* label, const char* value, const ImVec4* color = nullptr)
{
    ImGui::TableNextRow();
    ImGui::TableSetColumnIndex(0);
    ImGui::TextUnformatted(label);
    ImGui::TableSetColumnIndex(1);
    if (color)
        ImGui::TextColored(*color, "%s", value);
    else
        ImGui::TextUnformatted(value);
}

void count_row(const char* label, std::size_t value, const glm::vec3* highlight = nullptr)
{
    const std::string text = std::to_string(value);
    const ImVec4 color = highlight ? to_imgui(*highlight) : ImVec4();
    row(label, text.c_str(), value > 0 && highlight ? &color : nullptr);
}

void draw_open(SidePanel& panel, AppState& state, PanelActions& actions)
{
    ImGui::TextUnformatted("Open a model (or drop a file on the window)");
    ImGui::SetNextItemWidth(-60.0f);
    const bool entered = ImGui::InputText("##path", panel.path_input.data(), panel.path_input.size(),
                                          ImGuiInputTextFlags_EnterReturnsTrue);
    ImGui::SameLine();
    const bool clicked = ImGui::Button("Open", ImVec2(-1.0f, 0.0f));
    if ((entered || clicked) && panel.path_input[0] != '\0')
        actions.open = std::string(panel.path_input.data());

    if (state.load_job)
    {
        const auto& progress = state.load_job->progress();
        const float fraction = progress.fraction();
        std::string phase = progress.phase_name();
        if (phase.empty())
            phase = "starting";
        if (fraction < 0.0f)
            phase += " (" + std::to_string(progress.done()) + ")";
        ImGui::Text("Loading %s", state.loading_path.c_str());
        ImGui::ProgressBar(fraction < 0.0f ? 0.0f : fraction, ImVec2(-1.0f, 0.0f), phase.c_str());
        ImGui::BeginDisabled(state.load_job->stop_requested());
        if (ImGui::Button("Cancel"))
            actions.cancel_load = true;
        ImGui::EndDisabled();
    }
    if (state.upload.total_bytes > 0)
    {
        // A large model's arrays go to the GPU a part per frame (the view shows the part so far).
        const double mb = 1.0 / (1024.0 * 1024.0);
        const std::string label = std::to_string(static_cast<long long>(state.upload.done_bytes * mb)) + " / " +
                                  std::to_string(static_cast<long long>(state.upload.total_bytes * mb)) + " MB";
        ImGui::Text("Uploading to the GPU");
        ImGui::ProgressBar(static_cast<float>(static_cast<double>(state.upload.done_bytes) /
                                              static_cast<double>(state.upload.total_bytes)),
                           ImVec2(-1.0f, 0.0f), label.c_str());
    }
    if (state.upload.preparing)
        ImGui::TextDisabled("Preparing the view's arrays...");
    if (state.upload.groups_pending)
        ImGui::TextDisabled("Colouring by group...");
    if (!state.error.empty())
    {
        ImGui::PushStyleColor(ImGuiCol_Text, error_color);
        ImGui::TextWrapped("%s", state.error.c_str());
        ImGui::PopStyleColor();
    }
    else if (!state.status.empty())
    {
        ImGui::TextDisabled("%s", state.status.c_str());
    }
}

void draw_model(const AppState& state)
{
    const Model* model = state.session.model();
    if (!model)
    {
        ImGui::TextDisabled("No model loaded.");
        return;
    }
    const engine::Diagnosis& d = model->diagnosis;
    ImGui::TextUnformatted(model->file_name().c_str());
    if (ImGui::IsItemHovered())
        ImGui::SetTooltip("%s", model->path.c_str());

    const ImGuiTableFlags table_flags = ImGuiTableFlags_RowBg | ImGuiTableFlags_SizingStretchProp;
    if (ImGui::BeginTable("model", 2, table_flags))
    {
        row("format", model->format.c_str());
        count_row("facets", d.facets);
        count_row("vertices", d.vertices);
        count_row("parts", d.parts);
        char seconds[32];
        std::snprintf(seconds, sizeof seconds, "%.2f s", model->load_seconds);
        row("load time", seconds);
        ImGui::EndTable();
    }

    ImGui::Spacing();
    ImGui::TextUnformatted("Diagnosis");
    if (ImGui::BeginTable("diagnosis", 2, table_flags))
    {
        count_row("boundary edges", d.boundary_edges, &palette::boundary_edge);
        count_row("non-manifold edges", d.nonmanifold_edges, &palette::nonmanifold_edge);
        count_row("inconsistent edges", d.inconsistent_edges, &palette::inconsistent_edge);
        count_row("shells", d.shells);
        count_row("degenerate facets", d.degenerate_facets, &palette::degenerate_facet);
        count_row("duplicate facets", d.duplicate_facets, &palette::duplicate_facet);
        count_row("high-aspect facets", d.high_aspect_facets);
        count_row("slivers", d.slivers);
        ImGui::EndTable();
    }
    if (d.topologically_clean())
        ImGui::TextColored(ok_color, "closed, manifold, consistently oriented");
    else
        ImGui::TextColored(to_imgui(palette::boundary_edge), "has defects (see the counts)");

    if (!model->warnings.empty() &&
        ImGui::CollapsingHeader(("Reader warnings (" + std::to_string(model->warnings.size()) + ")").c_str()))
    {
        for (const auto& warning : model->warnings)
            ImGui::BulletText("%s", warning.c_str());
    }
}

void draw_display(SidePanel& panel, AppState& state, bool shaders_from_disk, PanelActions& actions)
{
    ImGui::TextUnformatted("Display");
    ViewOptions& v = state.view;
    ImGui::Checkbox("Wireframe (W)", &v.wireframe);
    ImGui::Checkbox("Boundary edges", &v.boundary_edges);
    ImGui::Checkbox("Non-manifold edges", &v.nonmanifold_edges);
    ImGui::Checkbox("Inconsistent edges", &v.inconsistent_edges);
    ImGui::Checkbox("Degenerate facets", &v.degenerate_facets);
    ImGui::Checkbox("Features (edges, corners)", &v.feature_edges);
    ImGui::SameLine();
    ImGui::Checkbox("Intersections", &v.intersection_curves);
    ImGui::Checkbox("Flagged edges behind the surface", &v.hidden_edges);

    // Colour by group (any surface); the mesher's maps are in the Mesher tab.
    ImGui::TextUnformatted("Colour");
    ImGui::SameLine();
    int mode = static_cast<int>(v.color_mode);
    ImGui::RadioButton("shaded##groups", &mode, static_cast<int>(ColorMode::Shaded));
    ImGui::SameLine();
    ImGui::RadioButton("part", &mode, static_cast<int>(ColorMode::Part));
    ImGui::SameLine();
    ImGui::RadioButton("zone", &mode, static_cast<int>(ColorMode::Zone));
    ImGui::SameLine();
    ImGui::RadioButton("shell", &mode, static_cast<int>(ColorMode::Shell));
    v.color_mode = static_cast<ColorMode>(mode);

    // The stage that made the model: what it flagged / changed, and its input (before/after).
    ImGui::Checkbox("Stage overlay", &v.stage_overlay);
    ImGui::SameLine();
    if (!state.stage_input_available)
        ImGui::BeginDisabled();
    ImGui::Checkbox("Show before", &v.show_before);
    if (!state.stage_input_available)
        ImGui::EndDisabled();
    if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
        ImGui::SetTooltip("Draw the surface as it was before the stage that made this model (its input);\n"
                          "the counts above stay those of the current model");
    const StageOverlayInfo& o = state.drawn_overlay;
    if (v.stage_overlay && !o.stage.empty())
    {
        ImGui::TextDisabled("%s overlay on %s: %zu sets drawn", o.stage.c_str(),
                            state.drawn_before ? "its input (before)" : "its output (after)", o.sets_drawn);
        if (o.sets_skipped > 0)
        {
            std::string kinds;
            for (const auto& k : o.skipped_kinds)
                kinds += (kinds.empty() ? "" : ", ") + k;
            ImGui::TextWrapped("%s: %s", state.drawn_before ? "Shown on the output only (ids are the output's)"
                                                            : "Not drawn (vertex lists / parts)",
                               kinds.c_str());
        }
    }

    const struct
    {
        const char* label;
        ViewAxis axis;
    } views[] = {{"Iso", ViewAxis::Iso}, {"X", ViewAxis::X}, {"Y", ViewAxis::Y}, {"Z", ViewAxis::Z}};
    for (const auto& view : views)
    {
        if (ImGui::Button(view.label))
            actions.view = view.axis;
        ImGui::SameLine();
    }
    if (ImGui::Button("Fit (F)"))
        actions.fit = true;

    if (shaders_from_disk)
    {
        if (ImGui::Button("Reload shaders (F5)"))
            actions.reload_shaders = true;
        if (!panel.shader_message.empty())
            ImGui::TextWrapped("%s", panel.shader_message.c_str());
    }
}

void swatch_square(const glm::vec3& color)
{
    const float size = ImGui::GetTextLineHeight();
    const ImVec2 p = ImGui::GetCursorScreenPos();
    ImGui::GetWindowDrawList()->AddRectFilled(p, ImVec2(p.x + size, p.y + size),
                                              ImGui::GetColorU32(to_imgui(color)));
    ImGui::Dummy(ImVec2(size, size));
    ImGui::SameLine();
}

void swatch_line(const glm::vec3& color)
{
    const float size = ImGui::GetTextLineHeight();
    const ImVec2 p = ImGui::GetCursorScreenPos();
    ImGui::GetWindowDrawList()->AddLine(ImVec2(p.x, p.y + 0.5f * size), ImVec2(p.x + size, p.y + 0.5f * size),
                                        ImGui::GetColorU32(to_imgui(color)), 3.0f);
    ImGui::Dummy(ImVec2(size, size));
    ImGui::SameLine();
}

void draw_legend(const AppState& state)
{
    ImGui::TextUnformatted("Legend");
    if (is_group_mode(state.view.color_mode))
    {
        const std::size_t n = state.drawn_groups;
        const char* what = color_mode_name(state.view.color_mode); // part, zone, shell
        ImGui::Text("%zu %s%s, one colour each", n, what, n == 1 ? "" : "s");
        for (std::size_t i = 0; i < std::min<std::size_t>(n, 8); ++i)
        {
            swatch_square(group_color(static_cast<std::uint32_t>(i)));
            ImGui::Text("%s %zu", what, i);
        }
        if (n > 8)
            ImGui::TextDisabled("... %zu more", n - 8);
    }
    swatch_square(palette::front_face);
    ImGui::TextUnformatted("front face");
    swatch_square(palette::back_face);
    ImGui::TextUnformatted("back face (facet seen from behind)");
    swatch_square(palette::duplicate_facet);
    ImGui::TextUnformatted("duplicate facet");
    swatch_line(palette::boundary_edge);
    ImGui::TextUnformatted("boundary edge (hole)");
    swatch_line(palette::nonmanifold_edge);
    ImGui::TextUnformatted("non-manifold edge");
    swatch_line(palette::inconsistent_edge);
    ImGui::TextUnformatted("inconsistent orientation");
    swatch_line(palette::degenerate_facet);
    ImGui::TextUnformatted("degenerate facet (zero area)");
    swatch_square(palette::selection);
    ImGui::TextUnformatted("selection / highlighted item");
    swatch_line(palette::feature_edge);
    ImGui::TextUnformatted("feature edge");
    swatch_square(palette::corner);
    ImGui::TextUnformatted("feature corner (point)");
    swatch_line(palette::intersection_curve);
    ImGui::TextUnformatted("intersection curve");
    swatch_line(palette::stage_flagged);
    ImGui::TextUnformatted("flagged by the stage");
    swatch_line(palette::stage_changed);
    ImGui::TextUnformatted("changed by the stage");
}

void draw_help()
{
    ImGui::TextDisabled("Left drag: rotate   Right/middle drag: pan");
    ImGui::TextDisabled("Wheel: zoom   F: fit   I, X, Y, Z: views");
    ImGui::TextDisabled("Click: pick (shift adds)   B+drag: box");
    ImGui::TextDisabled("Ctrl+Z / Ctrl+Shift+Z: undo/redo   Del: delete");
}

} // namespace

PanelActions SidePanel::draw(AppState& state, bool shaders_from_disk)
{
    PanelActions actions;
    const ImGuiViewport* viewport = ImGui::GetMainViewport();
    ImGui::SetNextWindowPos(viewport->WorkPos);
    ImGui::SetNextWindowSize(ImVec2(width, viewport->WorkSize.y));
    const ImGuiWindowFlags flags = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                                   ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoSavedSettings |
                                   ImGuiWindowFlags_NoBringToFrontOnFocus;
    // One Begin, one End, whatever happens in between (STYLE.md §3.10).
    if (ImGui::Begin("surfmend " SURFMEND_VERSION, nullptr, flags))
    {
        draw_open(*this, state, actions);
        ImGui::Separator();
        const Model* model = state.session.model();
        const bool meshing = state.session.mesh_live() != nullptr;
        if ((meshing && !was_meshing) || (model != last_model && model && model->mesh))
            mesher_tab_wanted = true;
        was_meshing = meshing;
        last_model = model;
        if (ImGui::BeginTabBar("side_tabs"))
        {
            if (ImGui::BeginTabItem("Model"))
            {
                draw_model(state);
                ImGui::Separator();
                draw_display(*this, state, shaders_from_disk, actions);
                ImGui::Separator();
                draw_legend(state);
                ImGui::Separator();
                draw_help();
                ImGui::EndTabItem();
            }
            const ImGuiTabItemFlags mesher_flags = mesher_tab_wanted ? ImGuiTabItemFlags_SetSelected : 0;
            mesher_tab_wanted = false;
            if (ImGui::BeginTabItem("Mesher", nullptr, mesher_flags))
            {
                actions.export_mesh = mesher.draw(state).export_mesh;
                ImGui::EndTabItem();
            }
            ImGui::EndTabBar();
        }
    }
    ImGui::End();
    return actions;
}

} // namespace app
