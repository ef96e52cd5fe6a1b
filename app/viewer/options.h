#pragma once
//! \file options.h
//! \brief Command line of the viewer. Parsed in options.cpp, the only TU that includes CLI11.
#include <optional>
#include <string>

namespace app {

struct Options
{
    std::string model;      //!< MODEL, loaded at start (empty = none)
    std::string screenshot; //!< --screenshot PNG: draw, write the PNG, exit
    std::string script;     //!< --script FILE: run the commands of script.h, exit
    int width = 1280;
    int height = 800;
    //! --frames N: frames drawn once loaded before each screenshot (default 3); without
    //! --screenshot/--script, the window closes after N frames. 0 = the default.
    int frames = 0;
    //! --frame-log FILE: one CSV line per frame with the time of each part of the frame (ms).
    std::string frame_log;
    //! Draw the mesher's preview whole every time it changes, and a large model whole at rest,
    //! instead of a part per frame (to compare the two pictures in tests).
    bool whole_preview = false;
    //! After an edit, build the draw arrays whole and upload them whole instead of updating
    //! what the edit changed (update_draw_data(); to compare the two in tests and figures).
    bool whole_arrays = false;

    //! True when the viewer runs unattended (errors go to stderr and end it with exit 2).
    bool batch() const { return !screenshot.empty() || !script.empty() || frames > 0; }
};

//! \brief Parses argv into \p options. Returns an exit code when the program should stop now
//! (0 after --help, 2 after a usage error, already reported on stderr), nullopt to go on.
std::optional<int> parse_options(int argc, char** argv, Options& options);

} // namespace app
