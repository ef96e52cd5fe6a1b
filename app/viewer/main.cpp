// surfmend: the viewer. See options.h for the command line, script.h for --script.
#include <cstdio>
#include <exception>

#include "viewer/options.h"
#include "viewer/script.h"
#include "viewer/viewer.h"

int main(int argc, char** argv)
{
    try
    {
        app::Options options;
        if (const auto code = app::parse_options(argc, argv, options))
            return *code;
        std::vector<app::Command> commands;
        try
        {
            // The whole script is checked before a window opens.
            commands = app::batch_commands(options);
        }
        catch (const app::ScriptError& e)
        {
            std::fprintf(stderr, "surfmend: %s\n", e.what());
            return 2;
        }
        app::Viewer viewer(std::move(options), std::move(commands));
        return viewer.run();
    }
    catch (const std::exception& e)
    {
        std::fprintf(stderr, "surfmend: %s\n", e.what());
        return 1;
    }
}
