#include "viewer/panels/tools_panel.h"

#include <algorithm>
#include <cstdio>

#include "imgui.h"

#include "viewer/selection.h"

namespace app {

namespace {

const ImVec4 error_color(1.0f, 0.45f, 0.40f, 1.0f);
constexpr std::size_t max_items_listed = 200;

void draw_job(AppState& state)
{
    const Session& session = state.session;
    if (!session.busy())
        return;
    const auto& progress = session.job()->progress();
    const float fraction = progress.fraction();
    std::string phase = progress.phase_name();
    if (phase.empty())
        phase = "working";
    ImGui::Text("%s", session.job_label().c_str());
    ImGui::ProgressBar(fraction < 0.0f ? 0.0f : fraction, ImVec2(-1.0f, 0.0f), phase.c_str());
    if (ImGui::Button("Cancel##job"))
        state.session.cancel();
    ImGui::Separator();
}

void draw_history(ToolsPanel& panel, AppState& state)
{
    Session& session = state.session;
    const History& history = session.history();
    ImGui::BeginDisabled(!history.can_undo() || session.busy());
    if (ImGui::Button("Undo (Ctrl+Z)"))
        panel.report(session.undo(), state);
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::BeginDisabled(!history.can_redo() || session.busy());
    if (ImGui::Button("Redo (Ctrl+Shift+Z)"))
        panel.report(session.redo(), state);
    ImGui::EndDisabled();
    if (ImGui::CollapsingHeader("History"))
    {
        ImGui::TextDisabled("%zu snapshots, %.1f MiB of %.0f MiB", history.snapshot_count(),
                            static_cast<double>(history.bytes()) / 1048576.0,
                            static_cast<double>(history.byte_budget()) / 1048576.0);
        if (ImGui::BeginChild("history", ImVec2(0.0f, 110.0f), true))
        {
            for (std::size_t i = 0; i < history.size(); ++i)
            {
                const auto& entry = history.entry(i);
                std::string label = std::to_string(i + history.evicted()) + "  " + entry.label;
                if (entry.snapshot)
                    label += "  [snapshot]";
                label += "##h" + std::to_string(i);
                if (ImGui::Selectable(label.c_str(), i == history.current()) && i != history.current() &&
                    !session.busy())
                    panel.report(session.go_to(i), state);
            }
        }
        ImGui::EndChild();
    }
}

void draw_selection(ToolsPanel& panel, AppState& state)
{
    Session& session = state.session;
    Selection& selection = session.selection();
    const Model* model = session.model();
    ImGui::TextUnformatted("Selection");
    int mode = state.pick_mode == PickMode::Facet ? 0 : 1;
    ImGui::RadioButton("Click (shift adds)", &mode, 0);
    ImGui::SameLine();
    ImGui::RadioButton("Box (or B+drag)", &mode, 1);
    state.pick_mode = mode == 0 ? PickMode::Facet : PickMode::Box;
    ImGui::Text("%zu facets", selection.facets.size());
    if (selection.vertex)
    {
        ImGui::SameLine();
        ImGui::Text("  vertex %u", *selection.vertex);
    }
    if (selection.edge)
    {
        ImGui::SameLine();
        ImGui::Text("  edge %u-%u", selection.edge->first, selection.edge->second);
    }
    ImGui::BeginDisabled(!model || selection.facets.empty() || session.busy());
    if (ImGui::Button("Grow: zone"))
        selection.set_facets(grow_by_zone(model->surface, selection.facets), false);
    ImGui::SameLine();
    if (ImGui::Button("Grow: angle"))
        selection.set_facets(grow_by_angle(model->surface, selection.facets, state.grow_angle_degrees), false);
    ImGui::EndDisabled();
    ImGui::SameLine();
    ImGui::SetNextItemWidth(-1.0f);
    ImGui::InputDouble("##angle", &state.grow_angle_degrees, 0.0, 0.0, "%.0f deg");
    if (ImGui::Button("Select none"))
        selection.clear();

    // Fill the edit fields from the last pick, once per change.
    if (selection.change != panel.filled_from_change && model)
    {
        panel.filled_from_change = selection.change;
        if (selection.edge)
        {
            panel.edge_v0 = static_cast<int>(selection.edge->first);
            panel.edge_v1 = static_cast<int>(selection.edge->second);
        }
        if (selection.vertex && *selection.vertex < model->surface.vertex_count())
        {
            panel.move_vertex = static_cast<int>(*selection.vertex);
            const auto& p = model->surface.positions[*selection.vertex];
            panel.move_to[0] = p.x;
            panel.move_to[1] = p.y;
            panel.move_to[2] = p.z;
        }
    }
}

void draw_edits(ToolsPanel& panel, AppState& state)
{
    Session& session = state.session;
    const Selection& selection = session.selection();
    ImGui::TextUnformatted("Edit");
    ImGui::BeginDisabled(!session.model() || session.busy());
    ImGui::BeginDisabled(selection.facets.empty());
    if (ImGui::Button("Delete facets"))
        panel.report(session.edit(delete_facets(selection.facets)), state);
    ImGui::SameLine();
    if (ImGui::Button("Flip"))
        panel.report(session.edit(flip_facets(selection.facets)), state);
    ImGui::SameLine();
    if (ImGui::Button("Split facet"))
        panel.report(session.edit(split_facet(selection.facets.front())), state);
    ImGui::EndDisabled();

    ImGui::SetNextItemWidth(80.0f);
    ImGui::InputInt("##v0", &panel.edge_v0, 0);
    ImGui::SameLine();
    ImGui::SetNextItemWidth(80.0f);
    ImGui::InputInt("vertices##v1", &panel.edge_v1, 0);
    const auto v0 = static_cast<std::uint32_t>(std::max(panel.edge_v0, 0));
    const auto v1 = static_cast<std::uint32_t>(std::max(panel.edge_v1, 0));
    if (ImGui::Button("Merge"))
        panel.report(session.edit(merge_vertices(v0, v1)), state);
    ImGui::SameLine();
    if (ImGui::Button("Collapse"))
        panel.report(session.edit(collapse_edge(v0, v1)), state);
    ImGui::SameLine();
    if (ImGui::Button("Swap"))
        panel.report(session.edit(swap_edge(v0, v1)), state);
    ImGui::SameLine();
    if (ImGui::Button("Split"))
        panel.report(session.edit(split_edge(v0, v1)), state);

    ImGui::SetNextItemWidth(60.0f);
    ImGui::InputInt("##mv", &panel.move_vertex, 0);
    ImGui::SameLine();
    ImGui::SetNextItemWidth(-50.0f);
    ImGui::InputScalarN("##to", ImGuiDataType_Double, panel.move_to, 3, nullptr, nullptr, "%.4g");
    ImGui::SameLine();
    if (ImGui::Button("Move"))
        panel.report(session.edit(move_vertex(static_cast<std::uint32_t>(std::max(panel.move_vertex, 0)),
                                              {panel.move_to[0], panel.move_to[1], panel.move_to[2]})),
                     state);
    ImGui::EndDisabled();
    if (!panel.message.empty())
    {
        ImGui::PushStyleColor(ImGuiCol_Text, error_color);
        ImGui::TextWrapped("%s", panel.message.c_str());
        ImGui::PopStyleColor();
    }
    else if (!session.status.empty())
    {
        ImGui::TextDisabled("%s", session.status.c_str());
    }
}

void draw_stages(ToolsPanel& panel, AppState& state)
{
    Session& session = state.session;
    if (!ImGui::CollapsingHeader("Stages", ImGuiTreeNodeFlags_DefaultOpen))
        return;
    const auto names = Session::stage_names();
    const int current = session.current_stage();
    ImGui::BeginDisabled(!session.model() || session.busy());
    for (std::size_t i = 0; i < names.size(); ++i)
    {
        const bool done = static_cast<int>(i) <= current;
        ImGui::PushID(static_cast<int>(i));
        if (ImGui::SmallButton("Run"))
            panel.report(session.run_stage(names[i]), state);
        ImGui::PopID();
        ImGui::SameLine();
        if (static_cast<int>(i) == current)
            ImGui::Text("> %s  (%.3f s)", names[i].c_str(), session.model()->step_seconds);
        else
            ImGui::TextColored(done ? ImVec4(0.6f, 0.9f, 0.6f, 1.0f) : ImVec4(0.7f, 0.7f, 0.7f, 1.0f), "  %s",
                               names[i].c_str());
    }
    if (ImGui::Button("Run all"))
        panel.report(session.run_stage(""), state);
    ImGui::SameLine();
    if (ImGui::Button("Step back"))
        panel.report(session.step_back(), state);
    ImGui::SameLine();
    if (ImGui::Button("Step forward"))
        panel.report(session.step_forward(), state);
    ImGui::EndDisabled();
}

void frame_and_highlight(const engine::IndexedSoup& surface, const engine::ElementSet& set, std::size_t item,
                         Selection& selection, ToolActions& actions)
{
    const engine::Box3 box = highlight_item(surface, set, item, selection);
    if (!box.empty())
        actions.frame = box;
}

void draw_element_set(const engine::IndexedSoup& surface, const engine::ElementSet& set, const char* group,
                      Selection& selection, ToolActions& actions)
{
    const std::size_t items = set.item_count();
    const std::string label = std::string(group) + " " + set.kind + ": " + std::to_string(items) + "##" + group +
                              set.kind;
    if (!ImGui::TreeNode(label.c_str()))
    {
        if (ImGui::IsItemHovered() && !set.description.empty())
            ImGui::SetTooltip("%s", set.description.c_str());
        return;
    }
    for (std::size_t i = 0; i < items && i < max_items_listed; ++i)
    {
        const std::vector<std::uint32_t> ids = item_ids(set, i);
        // Appended piece by piece: g++ 12 warns (-Wrestrict) on "literal" + std::string&&.
        std::string text = "#";
        text += std::to_string(i);
        text += ' ';
        text += engine::to_string(set.type);
        for (std::size_t k = 0; k < ids.size() && k < 4; ++k)
        {
            text += ' ';
            text += std::to_string(ids[k]);
        }
        if (ids.size() > 4)
        {
            text += " ... (";
            text += std::to_string(ids.size());
            text += ')';
        }
        text += "##";
        text += std::to_string(i);
        if (ImGui::Selectable(text.c_str()))
            frame_and_highlight(surface, set, i, selection, actions);
    }
    if (items > max_items_listed)
        ImGui::TextDisabled("... %zu more", items - max_items_listed);
    ImGui::TreePop();
}

void draw_report(const engine::IndexedSoup& surface, const engine::StageReport& report, Selection& selection,
                 ToolActions& actions)
{
    ImGui::Text("%s  (%.3f s)", report.stage.c_str(), report.seconds);
    ImGui::Indent();
    // What is left unresolved, first; then the stage's figures.
    for (const auto& warning : report.warnings)
        ImGui::TextColored(ImVec4(1.0f, 0.75f, 0.3f, 1.0f), "! %s", warning.c_str());
    if (!report.counts.empty())
    {
        const std::string label = "counts: " + std::to_string(report.counts.size()) + "##counts" + report.stage;
        if (ImGui::TreeNode(label.c_str()))
        {
            for (const auto& [name, value] : report.counts)
                ImGui::Text("%s  %.6g", name.c_str(), value);
            ImGui::TreePop();
        }
    }
    for (const auto& set : report.flagged)
        if (set.item_count() > 0)
            draw_element_set(surface, set, "flagged", selection, actions);
    for (const auto& set : report.changed)
        if (set.item_count() > 0)
            draw_element_set(surface, set, "changed", selection, actions);
    ImGui::Unindent();
}

void draw_diagnostics(ToolsPanel& panel, AppState& state, ToolActions& actions)
{
    Session& session = state.session;
    const Model* model = session.model();
    if (!model || !ImGui::CollapsingHeader("Diagnostics", ImGuiTreeNodeFlags_DefaultOpen))
        return;
    Selection& selection = session.selection();
    ImGui::TextDisabled("after: %s (%.3f s)", model->step.c_str(), model->step_seconds);
    if (ImGui::BeginChild("diagnostics", ImVec2(0.0f, 0.0f), true))
    {
        // Holes first: each can be framed and filled.
        const std::string holes = "holes: " + std::to_string(model->boundary_loops.size()) + "##holes";
        if (ImGui::TreeNodeEx(holes.c_str(), ImGuiTreeNodeFlags_DefaultOpen))
        {
            for (std::size_t i = 0; i < model->boundary_loops.size() && i < max_items_listed; ++i)
            {
                const auto& loop = model->boundary_loops[i];
                ImGui::PushID(static_cast<int>(i));
                ImGui::BeginDisabled(session.busy());
                if (ImGui::SmallButton("Fill"))
                    panel.report(session.edit(fill_hole(loop)), state);
                ImGui::EndDisabled();
                ImGui::SameLine();
                const std::string text = "loop " + std::to_string(i) + ": " + std::to_string(loop.size()) + " edges";
                if (ImGui::Selectable(text.c_str()) && !session.busy())
                {
                    frame_and_highlight(model->surface, loop_as_set(loop), 0, selection, actions);
                }
                ImGui::PopID();
            }
            ImGui::TreePop();
        }
        // Zones (connected, consistently oriented) with their areas; the edge table is built
        // when the node is opened (about a second for a million facets: closed at first then).
        const ModelPtr current = session.document().share_model();
        const std::string zones_label = panel.zones_of == current
                                            ? "zones: " + std::to_string(panel.zones.set.item_count()) + "##zones"
                                            : std::string("zones##zones");
        const bool small = model->surface.facet_count() <= session.sync_limit;
        if (ImGui::TreeNodeEx(zones_label.c_str(), small ? ImGuiTreeNodeFlags_DefaultOpen : 0))
        {
            if (panel.zones_of != current)
            {
                panel.zones = zone_list(model->surface);
                panel.zones_of = current;
            }
            const ZoneList& zones = panel.zones;
            for (std::size_t i = 0; i < zones.set.item_count() && i < max_items_listed; ++i)
            {
                const std::size_t facets = zones.set.offsets[i + 1] - zones.set.offsets[i];
                char text[96];
                std::snprintf(text, sizeof text, "zone %zu: %zu facets, area %.4g##zone%zu", i, facets,
                              zones.area[i], i);
                if (ImGui::Selectable(text) && !session.busy())
                    frame_and_highlight(model->surface, zones.set, i, selection, actions);
            }
            if (zones.set.item_count() > max_items_listed)
                ImGui::TextDisabled("... %zu more", zones.set.item_count() - max_items_listed);
            ImGui::TreePop();
        }
        for (const auto& report : model->stage_reports)
            if (report.stage != "diagnose")
                draw_report(model->surface, report, selection, actions);
        draw_report(model->surface, model->diagnosis.report, selection, actions);
    }
    ImGui::EndChild();
}

} // namespace

void ToolsPanel::report(const std::string& error, AppState& state)
{
    message = error;
    (void)state;
}

ToolActions ToolsPanel::draw(AppState& state)
{
    ToolActions actions;
    const ImGuiViewport* viewport = ImGui::GetMainViewport();
    ImGui::SetNextWindowPos(ImVec2(viewport->WorkPos.x + viewport->WorkSize.x - width, viewport->WorkPos.y));
    ImGui::SetNextWindowSize(ImVec2(width, viewport->WorkSize.y));
    const ImGuiWindowFlags flags = ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                                   ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_NoSavedSettings |
                                   ImGuiWindowFlags_NoBringToFrontOnFocus;
    // One Begin, one End (STYLE.md §3.10).
    if (ImGui::Begin("Tools", nullptr, flags))
    {
        draw_job(state);
        draw_history(*this, state);
        ImGui::Separator();
        draw_selection(*this, state);
        ImGui::Separator();
        draw_edits(*this, state);
        ImGui::Separator();
        draw_stages(*this, state);
        draw_diagnostics(*this, state, actions);
    }
    ImGui::End();
    return actions;
}

} // namespace app
