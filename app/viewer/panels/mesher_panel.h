#pragma once
//! \file mesher_panel.h
//! \brief The Mesher tab of the left panel (issue 6 §6-7): size, feature angle, curvature and
//! gradation; Start / Cancel / Resume with the live progress (phase, triangles so far) and the
//! frame times; then the result: the mesher's quality numbers, min-angle and radius-ratio
//! histograms, the colour maps (deviation to the input, min angle) with their legend, export.
#include "viewer/app_state.h"

namespace app {

struct MesherActions
{
    bool export_mesh = false; //!< open the export browser for the current (meshed) surface
};

struct MesherPanel
{
    //! Draws inside the current window (the caller owns Begin/End).
    MesherActions draw(AppState& state);
    std::string message; //!< why the last Start was refused
};

} // namespace app
