#pragma once
//! \file script.h
//! \brief The viewer's batch commands (`--script FILE`, and what --screenshot/--frames expand
//! to). GL-free: a script is parsed and checked completely before any window opens.
//!
//! Script syntax: one command per line; blank lines and lines starting with '#' are ignored.
//!   open PATH            load a model (read + weld + diagnose), wait until it is loaded
//!   screenshot PATH      draw a few frames, then write the window as PNG (+ PATH.json)
//!   view iso|x|y|z       standard view, fitted
//!   wireframe on|off     wireframe overlay
//!   quit                 exit 0 (the end of the script does the same)
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "viewer/camera.h"

namespace app {

struct Command
{
    enum class Op
    {
        Open,       //!< text = path
        Screenshot, //!< text = path
        View,       //!< view
        Wireframe,  //!< on
        Wait,       //!< frames (not a script word: what --frames means without --screenshot)
        Quit,
    };
    Op op = Op::Quit;
    std::string text;
    ViewAxis view = ViewAxis::Iso;
    bool on = false;
    int frames = 0;
    std::string where; //!< "file:line" for messages; empty for commands from the command line
};

//! A script that cannot be read or has a line that is not a command. what() is one line,
//! "FILE:LINE: unknown command 'x'" style.
class ScriptError : public std::runtime_error
{
public:
    using std::runtime_error::runtime_error;
};

//! \brief Parses script text; \p name is used in messages. \throw ScriptError on the first bad line.
std::vector<Command> parse_script(std::string_view text, const std::string& name);

//! \brief Reads and parses a script file. \throw ScriptError if unreadable or invalid.
std::vector<Command> read_script(const std::string& path);

} // namespace app
