#pragma once
//! \file tools_panel.h
//! \brief The right panel: job progress, selection tools, edits, undo/redo history, the stage
//! list and the diagnostics list. Session operations are called directly (they are cheap or
//! start a job); what needs the viewer (framing the camera) is returned as an action.
#include <optional>
#include <string>

#include "engine/core/soup.h"
#include "viewer/app_state.h"
#include "viewer/overlays.h"

namespace app {

struct ToolActions
{
    //! Frame the camera on this box (model coordinates).
    std::optional<engine::Box3> frame;
};

struct ToolsPanel
{
    float width = 320.0f;
    //! The vertex pair the edge edits act on (filled from the picked edge).
    int edge_v0 = 0, edge_v1 = 0;
    //! Move vertex: the vertex and its new position (filled from the picked vertex).
    int move_vertex = 0;
    double move_to[3] = {0.0, 0.0, 0.0};
    std::uint64_t filled_from_change = 0; //!< the selection change the fields were filled from
    std::string message; //!< result of the last operation
    //! The zone list of the diagnostics, computed when its node is first opened for a model.
    ModelPtr zones_of;
    ZoneList zones;

    //! Draws the panel at the right edge of the window, full height under the menu bar.
    ToolActions draw(AppState& state);
    //! Reports an operation's result ("" = ok) in the panel.
    void report(const std::string& error, AppState& state);
};

} // namespace app
