#pragma once
//! \file side_panel.h
//! \brief The left panel: open a file, load progress, model facts, diagnosis counts, display
//! switches and the colour legend. Changes to the view options are applied directly; anything
//! that needs the viewer (opening, cancelling, camera moves) is returned as an action.
#include <array>
#include <optional>
#include <string>

#include "viewer/app_state.h"
#include "viewer/camera.h"
#include "viewer/panels/mesher_panel.h"

namespace app {

struct PanelActions
{
    std::optional<std::string> open; //!< load this path
    bool cancel_load = false;
    std::optional<ViewAxis> view;
    bool fit = false;
    bool reload_shaders = false;
    bool export_mesh = false;
};

struct SidePanel
{
    //! Width in window coordinates; the 3D view takes the rest of the window.
    float width = 330.0f;
    std::array<char, 1024> path_input{};
    std::string shader_message; //!< result of the last shader reload
    MesherPanel mesher;
    //! The tab follows a mesher run: selected when a mesh starts or a mesh result shows.
    bool mesher_tab_wanted = false;
    const void* last_model = nullptr;
    bool was_meshing = false;

    //! Draws the panel at the left edge, full height. Call between NewFrame and Render.
    PanelActions draw(AppState& state, bool shaders_from_disk);
};

} // namespace app
