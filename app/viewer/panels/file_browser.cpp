#include "viewer/panels/file_browser.h"

#include <filesystem>

#include "imgui.h"

#include "viewer/session.h"
#include "viewer/ui_driver.h"

namespace app {

namespace {

struct FormatItem
{
    const char* label;
    const char* extension;
    engine::WriteFormat format;
};

const FormatItem formats[] = {
    {"STL binary", ".stl", engine::WriteFormat::StlBinary}, {"STL ASCII", ".stl", engine::WriteFormat::StlAscii},
    {"OBJ", ".obj", engine::WriteFormat::Obj},              {"PLY binary", ".ply", engine::WriteFormat::PlyBinary},
    {"PLY ASCII", ".ply", engine::WriteFormat::PlyAscii},   {"OFF", ".off", engine::WriteFormat::Off},
    {"Gmsh MSH 4.1", ".msh", engine::WriteFormat::Msh},     {"TetGen smesh", ".smesh", engine::WriteFormat::TetgenSmesh},
};
constexpr int format_count = static_cast<int>(sizeof formats / sizeof formats[0]);

} // namespace

void FileBrowser::show(FileChoice::Mode open_mode, const std::string& start_dir)
{
    visible = true;
    mode = open_mode;
    std::error_code ec;
    dir = start_dir.empty() ? std::filesystem::current_path(ec).string() : start_dir;
    stale = true;
    confirm_path.clear();
}

std::optional<FileChoice> FileBrowser::draw(const Session& session)
{
    if (!visible)
        return std::nullopt;
    std::optional<FileChoice> choice;
    if (stale)
    {
        std::vector<std::string> extensions;
        if (mode == FileChoice::Mode::Open)
            extensions = model_extensions();
        else if (mode == FileChoice::Mode::ExportReport)
            extensions = {".json"};
        entries = list_directory(dir, extensions, error);
        stale = false;
    }
    const char* title = mode == FileChoice::Mode::Open     ? "Open model###browser"
                        : mode == FileChoice::Mode::Export ? "Export surface###browser"
                                                           : "Export report###browser";
    const ImGuiViewport* viewport = ImGui::GetMainViewport();
    ImGui::SetNextWindowPos(ImVec2(viewport->WorkPos.x + 0.5f * viewport->WorkSize.x,
                                   viewport->WorkPos.y + 0.5f * viewport->WorkSize.y),
                            ImGuiCond_Appearing, ImVec2(0.5f, 0.5f));
    ImGui::SetNextWindowSize(ImVec2(560.0f, 440.0f), ImGuiCond_Appearing);
    bool open = true;
    if (ImGui::Begin(title, &open, ImGuiWindowFlags_NoSavedSettings | ImGuiWindowFlags_NoCollapse))
    {
        ImGui::TextWrapped("%s", dir.c_str());
        const bool up = ImGui::Button("Up");
        ui_driver::note("browser/Up");
        if (up)
        {
            dir = std::filesystem::path(dir).parent_path().string();
            stale = true;
        }
        if (!error.empty())
            ImGui::TextColored(ImVec4(1.0f, 0.45f, 0.4f, 1.0f), "%s", error.c_str());
        const float footer = 3.2f * ImGui::GetFrameHeightWithSpacing();
        if (ImGui::BeginChild("entries", ImVec2(0.0f, -footer), true))
        {
            for (const auto& entry : entries)
            {
                const std::string label = (entry.directory ? "[dir] " : "      ") + entry.name;
                const bool clicked = ImGui::Selectable(label.c_str(), name.data() == entry.name && !entry.directory,
                                                       ImGuiSelectableFlags_AllowDoubleClick);
                ui_driver::note("browser/entry/" + entry.name);
                if (clicked)
                {
                    if (entry.directory)
                    {
                        dir = (std::filesystem::path(dir) / entry.name).string();
                        stale = true;
                    }
                    else
                    {
                        name.fill('\0');
                        entry.name.copy(name.data(), name.size() - 1);
                        if (mode == FileChoice::Mode::Open && ImGui::IsMouseDoubleClicked(0))
                            choice = FileChoice{mode, (std::filesystem::path(dir) / entry.name).string()};
                    }
                }
            }
        }
        ImGui::EndChild();
        ImGui::SetNextItemWidth(-120.0f);
        ImGui::InputText("name", name.data(), name.size());
        if (mode == FileChoice::Mode::Export)
        {
            ImGui::SetNextItemWidth(-120.0f);
            if (ImGui::BeginCombo("format", formats[format].label))
            {
                for (int i = 0; i < format_count; ++i)
                    if (ImGui::Selectable(formats[i].label, i == format))
                        format = i;
                ImGui::EndCombo();
            }
        }
        const std::string path = (std::filesystem::path(dir) / name.data()).string();
        if (!confirm_path.empty())
        {
            ImGui::TextColored(ImVec4(1.0f, 0.8f, 0.0f, 1.0f), "%s is the input file.", confirm_path.c_str());
            const bool overwrite = ImGui::Button("Overwrite it");
            ui_driver::note("browser/Overwrite it");
            if (overwrite)
            {
                choice = FileChoice{mode, confirm_path, formats[format].format, true};
                confirm_path.clear();
            }
            ImGui::SameLine();
            if (ImGui::Button("Keep it"))
                confirm_path.clear();
            ui_driver::note("browser/Keep it");
        }
        else
        {
            ImGui::BeginDisabled(name[0] == '\0');
            const bool pressed = ImGui::Button(mode == FileChoice::Mode::Open ? "Open" : "Save");
            ui_driver::note(mode == FileChoice::Mode::Open ? "browser/Open" : "browser/Save");
            if (pressed)
            {
                if (mode == FileChoice::Mode::Export && session.is_input_file(path))
                    confirm_path = path;
                else if (mode == FileChoice::Mode::Export)
                    choice = FileChoice{mode, path, formats[format].format};
                else
                    choice = FileChoice{mode, path};
            }
            ImGui::EndDisabled();
            ImGui::SameLine();
            if (ImGui::Button("Cancel"))
                open = false;
            ui_driver::note("browser/Cancel");
        }
    }
    ImGui::End();
    if (choice || !open)
        visible = false;
    return choice;
}

} // namespace app
