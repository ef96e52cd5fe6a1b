#include "viewer/script.h"

#include <filesystem>
#include <fstream>
#include <iterator>

namespace app {

namespace {

std::string_view trim(std::string_view s)
{
    const auto first = s.find_first_not_of(" \t\r");
    if (first == std::string_view::npos)
        return {};
    const auto last = s.find_last_not_of(" \t\r");
    return s.substr(first, last - first + 1);
}

Command parse_line(std::string_view line, const std::string& where)
{
    const auto space = line.find_first_of(" \t");
    const std::string_view word = line.substr(0, space);
    // The argument is the rest of the line, so paths may contain spaces.
    const std::string_view argument = space == std::string_view::npos ? std::string_view{}
                                                                      : trim(line.substr(space));
    auto fail = [&](const std::string& what) { return ScriptError(where + ": " + what); };
    auto need_argument = [&](const char* usage) {
        if (argument.empty())
            throw fail(std::string("'") + std::string(word) + "' needs an argument: " + usage);
    };

    Command command;
    command.where = where;
    if (word == "open" || word == "screenshot")
    {
        need_argument(word == "open" ? "open PATH" : "screenshot PATH");
        command.op = word == "open" ? Command::Op::Open : Command::Op::Screenshot;
        command.text = std::string(argument);
    }
    else if (word == "view")
    {
        need_argument("view iso|x|y|z");
        const auto axis = parse_view_axis(argument);
        if (!axis)
            throw fail("unknown view '" + std::string(argument) + "' (iso, x, y or z)");
        command.op = Command::Op::View;
        command.view = *axis;
    }
    else if (word == "wireframe")
    {
        need_argument("wireframe on|off");
        if (argument != "on" && argument != "off")
            throw fail("wireframe takes on or off, not '" + std::string(argument) + "'");
        command.op = Command::Op::Wireframe;
        command.on = argument == "on";
    }
    else if (word == "quit")
    {
        if (!argument.empty())
            throw fail("quit takes no argument");
        command.op = Command::Op::Quit;
    }
    else
    {
        throw fail("unknown command '" + std::string(word) + "'");
    }
    return command;
}

} // namespace

std::vector<Command> parse_script(std::string_view text, const std::string& name)
{
    std::vector<Command> commands;
    int line_number = 0;
    while (!text.empty())
    {
        const auto end = text.find('\n');
        const std::string_view line = trim(text.substr(0, end));
        text = end == std::string_view::npos ? std::string_view{} : text.substr(end + 1);
        ++line_number;
        if (line.empty() || line.front() == '#')
            continue;
        commands.push_back(parse_line(line, name + ":" + std::to_string(line_number)));
    }
    return commands;
}

std::vector<Command> read_script(const std::string& path)
{
    std::error_code error;
    if (!std::filesystem::is_regular_file(path, error))
        throw ScriptError(path + ": cannot read the script (no such file)");
    std::ifstream in(path, std::ios::binary);
    const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
    if (!in.is_open() || in.bad())
        throw ScriptError(path + ": cannot read the script");
    return parse_script(text, path);
}

} // namespace app
