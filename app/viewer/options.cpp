#include "viewer/options.h"

#include <CLI/CLI.hpp>

namespace app {

std::optional<int> parse_options(int argc, char** argv, Options& options)
{
    CLI::App cli{"surfmend: view a CAD export (STL, OBJ, OFF, PLY, DXF, 3MF) and its defects"};
    cli.add_option("MODEL", options.model, "model file to open");
    cli.add_option("--screenshot", options.screenshot,
                   "draw the model, write the window to this PNG (+ PNG.json) and exit");
    cli.add_option("--script", options.script,
                   "run the commands of this file (open, screenshot, view, wireframe, quit) and exit");
    cli.add_option("--width", options.width, "window width")->check(CLI::Range(64, 16384));
    cli.add_option("--height", options.height, "window height")->check(CLI::Range(64, 16384));
    cli.add_option("--frames", options.frames,
                   "frames drawn before each screenshot (default 3); alone: exit after N frames")
        ->check(CLI::Range(1, 1000000));
    cli.add_option("--frame-log", options.frame_log,
                   "write one CSV line per frame: the time of each part of the frame in ms");
    cli.add_flag("--whole-preview", options.whole_preview,
                 "draw the mesher's live preview (and a large model at rest) whole each time instead of a part per "
                 "frame");
    cli.add_flag("--whole-arrays", options.whole_arrays,
                 "after an edit, rebuild and upload the draw arrays whole instead of updating what changed");
    try
    {
        cli.parse(argc, argv);
    }
    catch (const CLI::ParseError& e)
    {
        return cli.exit(e) == 0 ? 0 : 2;
    }
    return std::nullopt;
}

} // namespace app
