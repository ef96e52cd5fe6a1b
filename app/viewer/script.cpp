#include "viewer/script.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "engine/pipeline.h"
#include "viewer/mesher.h"
#include "viewer/view_options.h"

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

std::vector<std::string> words(std::string_view text)
{
    std::istringstream in{std::string(text)};
    std::vector<std::string> out;
    std::string w;
    while (in >> w)
        out.push_back(w);
    return out;
}

bool parse_id(const std::string& w, std::uint32_t& id)
{
    if (w.empty() || w.find_first_not_of("0123456789") != std::string::npos || w.size() > 10)
        return false;
    const unsigned long long v = std::stoull(w);
    if (v >= 0xffffffffull)
        return false;
    id = static_cast<std::uint32_t>(v);
    return true;
}

bool parse_number(const std::string& w, double& value)
{
    try
    {
        std::size_t used = 0;
        value = std::stod(w, &used);
        return used == w.size();
    }
    catch (const std::exception&)
    {
        return false;
    }
}

template <class Fail>
bool parse_edit_line(std::string_view word, std::string_view argument, Command& command, const Fail& fail)
{
    using Op = Command::Op;
    const std::vector<std::string> args = words(argument);
    const std::string name(word);
    auto ids = [&](std::size_t first, std::size_t count, const char* usage) {
        if (args.size() < first + count || (count > 0 && args.size() != first + count))
            throw fail("usage: " + std::string(usage));
        for (std::size_t i = first; i < args.size(); ++i)
        {
            std::uint32_t id = 0;
            if (!parse_id(args[i], id))
                throw fail("'" + args[i] + "' is not an id (usage: " + usage + ")");
            command.ids.push_back(id);
        }
    };
    auto numbers = [&](std::size_t first, std::size_t count, const char* usage) {
        if (args.size() < first + count)
            throw fail("usage: " + std::string(usage));
        for (std::size_t i = first; i < first + count; ++i)
        {
            double value = 0.0;
            if (!parse_number(args[i], value))
                throw fail("'" + args[i] + "' is not a number (usage: " + usage + ")");
            command.numbers.push_back(value);
        }
    };
    auto no_argument = [&]() {
        if (!args.empty())
            throw fail("'" + name + "' takes no argument");
    };
    auto optional_add = [&](std::size_t at, const char* usage) {
        if (args.size() == at + 1 && args[at] == "add")
            command.on = true;
        else if (args.size() != at)
            throw fail("usage: " + std::string(usage));
    };
    if (name == "select")
    {
        const char* usage = "select facets ID... | select add ID... | select none | select zone | select angle DEG";
        if (args.empty())
            throw fail(std::string("usage: ") + usage);
        if (args[0] == "facets" || args[0] == "add")
        {
            command.op = Op::SelectFacets;
            command.on = args[0] == "add";
            if (args.size() < 2)
                throw fail(std::string("usage: ") + usage);
            ids(1, 0, usage);
        }
        else if (args[0] == "none" && args.size() == 1)
            command.op = Op::SelectNone;
        else if (args[0] == "zone" && args.size() == 1)
            command.op = Op::SelectZone;
        else if (args[0] == "angle" && args.size() == 2)
        {
            command.op = Op::SelectAngle;
            numbers(1, 1, usage);
        }
        else
            throw fail(std::string("usage: ") + usage);
    }
    else if (name == "pick")
    {
        command.op = Op::Pick;
        numbers(0, 2, "pick X Y [add]");
        optional_add(2, "pick X Y [add]");
    }
    else if (name == "box")
    {
        command.op = Op::Box;
        numbers(0, 4, "box X0 Y0 X1 Y1 [add]");
        optional_add(4, "box X0 Y0 X1 Y1 [add]");
    }
    else if (name == "delete" || name == "flip" || name == "undo" || name == "redo" || name == "run-all" ||
             name == "step-back" || name == "step-forward")
    {
        no_argument();
        command.op = name == "delete" ? Op::Delete
                     : name == "flip" ? Op::Flip
                     : name == "undo" ? Op::Undo
                     : name == "redo" ? Op::Redo
                     : name == "run-all" ? Op::RunAll
                     : name == "step-back" ? Op::StepBack
                                           : Op::StepForward;
    }
    else if (name == "merge" || name == "collapse" || name == "swap" || name == "split-edge")
    {
        command.op = name == "merge" ? Op::Merge
                     : name == "collapse" ? Op::Collapse
                     : name == "swap" ? Op::Swap
                                      : Op::SplitEdge;
        const std::string usage = name + " V1 V2";
        ids(0, 2, usage.c_str());
    }
    else if (name == "split-facet" || name == "fill-hole" || name == "expect-facets")
    {
        command.op = name == "split-facet" ? Op::SplitFacet : name == "fill-hole" ? Op::FillHole : Op::ExpectFacets;
        const std::string usage = name + (name == "split-facet" ? " F" : name == "fill-hole" ? " LOOP" : " N");
        ids(0, 1, usage.c_str());
    }
    else if (name == "recent")
    {
        command.op = Op::Recent;
        ids(0, 1, "recent N");
        if (command.ids[0] == 0)
            throw fail("recent N counts from 1 (the newest)");
    }
    else if (name == "show")
    {
        command.op = Op::Show;
        if (args.size() != 2)
            throw fail("usage: show KIND ITEM");
        command.text = args[0];
        std::uint32_t id = 0;
        if (!parse_id(args[1], id))
            throw fail("'" + args[1] + "' is not an item index (usage: show KIND ITEM)");
        command.ids.push_back(id);
    }
    else if (name == "move")
    {
        command.op = Op::Move;
        if (args.size() != 4)
            throw fail("usage: move V X Y Z");
        std::uint32_t id = 0;
        if (!parse_id(args[0], id))
            throw fail("'" + args[0] + "' is not an id (usage: move V X Y Z)");
        command.ids.push_back(id);
        numbers(1, 3, "move V X Y Z");
    }
    else if (name == "run")
    {
        command.op = Op::Run;
        if (args.size() != 1)
            throw fail("usage: run STAGE");
        std::vector<std::string> stages = engine::repair_stage_names();
        stages.push_back("diagnose");
        if (std::find(stages.begin(), stages.end(), args[0]) == stages.end())
        {
            std::string known;
            for (const auto& s : stages)
                {
                if (!known.empty())
                    known += ", ";
                known += s;
            }
            throw fail("unknown stage '" + args[0] + "' (" + known + ")");
        }
        command.text = args[0];
    }
    else if (name == "mesh")
    {
        // mesh SIZE [angle DEG] [curvature TOL] [gradation G] [wide-crease W] [pause-at PHASE]
        const char* usage = "mesh SIZE [angle DEG] [curvature TOL] [gradation G] [wide-crease W] [pause-at PHASE]";
        command.op = Op::Mesh;
        if (args.empty())
            throw fail(std::string("usage: ") + usage);
        numbers(0, 1, usage);
        const MesherSettings defaults;
        command.numbers.insert(command.numbers.end(),
                               {defaults.feature_angle, defaults.chord_tolerance, defaults.gradation,
                                defaults.wide_crease_width});
        for (std::size_t i = 1; i < args.size(); i += 2)
        {
            if (i + 1 >= args.size())
                throw fail("'" + args[i] + "' needs a value (usage: " + usage + ")");
            if (args[i] == "pause-at")
            {
                static const char* const phases[] = {"curves", "fronts", "improvement", "quality", "deviation"};
                if (std::find(std::begin(phases), std::end(phases), args[i + 1]) == std::end(phases))
                    throw fail("unknown mesher phase '" + args[i + 1] +
                               "' (curves, fronts, improvement, quality, deviation)");
                command.text = args[i + 1];
                continue;
            }
            const std::size_t slot = args[i] == "angle"         ? 1
                                     : args[i] == "curvature"   ? 2
                                     : args[i] == "gradation"   ? 3
                                     : args[i] == "wide-crease" ? 4
                                                                : 0;
            if (slot == 0)
                throw fail("unknown mesh option '" + args[i] + "' (usage: " + usage + ")");
            double value = 0.0;
            if (!parse_number(args[i + 1], value))
                throw fail("'" + args[i + 1] + "' is not a number (usage: " + usage + ")");
            command.numbers[slot] = value;
        }
    }
    else if (name == "cancel" || name == "resume" || name == "expect-closed")
    {
        no_argument();
        command.op = name == "cancel" ? Op::Cancel : name == "resume" ? Op::Resume : Op::ExpectClosed;
    }
    else if (name == "detect-features")
    {
        command.op = Op::DetectFeatures;
        if (args.empty())
            command.numbers.push_back(MesherSettings{}.feature_angle);
        else if (args.size() == 1)
            numbers(0, 1, "detect-features [DEG]");
        else
            throw fail("usage: detect-features [DEG]");
    }
    else if (name == "feature-add" || name == "feature-remove")
    {
        command.op = name == "feature-add" ? Op::FeatureAdd : Op::FeatureRemove;
        const std::string usage = name + " V1 V2 [V1 V2...]";
        if (args.empty() || args.size() % 2 != 0)
            throw fail("usage: " + usage);
        ids(0, 0, usage.c_str());
    }
    else if (name == "curve-remove")
    {
        command.op = Op::CurveRemove;
        if (args.empty())
            throw fail("usage: curve-remove C...");
        ids(0, 0, "curve-remove C...");
    }
    else if (name == "color")
    {
        if (args.size() != 1 || !parse_color_mode(args[0]))
            throw fail("usage: color shaded|deviation|quality|part|zone|shell");
        command.op = Op::Color;
        command.text = args[0];
    }
    else if (name == "show-before")
    {
        if (args.size() != 1 || (args[0] != "on" && args[0] != "off"))
            throw fail("usage: show-before on|off");
        command.op = Op::ShowBefore;
        command.on = args[0] == "on";
    }
    else if (name == "features" || name == "lod")
    {
        if (args.size() != 1 || (args[0] != "on" && args[0] != "off"))
            throw fail("usage: " + name + " on|off");
        command.op = name == "lod" ? Op::Lod : Op::Features;
        command.on = args[0] == "on";
    }
    else if (name == "export" || name == "export-report")
    {
        if (argument.empty())
            throw fail("usage: " + name + " PATH");
        command.op = name == "export" ? Op::Export : Op::ExportReport;
        command.text = std::string(argument);
    }
    else
    {
        return false;
    }
    return true;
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
    if (word == "open" || word == "screenshot" || word == "drop")
    {
        need_argument(word == "open" ? "open PATH" : word == "drop" ? "drop PATH" : "screenshot PATH");
        command.op = word == "open" ? Command::Op::Open : word == "drop" ? Command::Op::Drop : Command::Op::Screenshot;
        command.text = std::string(argument);
    }
    else if (word == "click")
    {
        need_argument("click ITEM (e.g. File, File/Open..., browser/Open, browser/entry/NAME)");
        command.op = Command::Op::Click;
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
    else if (word == "orbit" || word == "wait")
    {
        const std::string usage = word == "orbit" ? "orbit FRAMES [DEG]" : "wait FRAMES";
        const std::vector<std::string> args = words(argument);
        std::uint32_t frames = 0;
        double degrees = 3.0;
        if (args.empty() || args.size() > (word == "orbit" ? 2u : 1u) || !parse_id(args[0], frames) || frames == 0 ||
            frames > 1'000'000 || (args.size() == 2 && !parse_number(args[1], degrees)))
            throw fail("usage: " + usage);
        command.op = word == "orbit" ? Command::Op::Orbit : Command::Op::Wait;
        command.frames = static_cast<int>(frames);
        if (word == "orbit")
            command.numbers.push_back(degrees);
    }
    else if (word == "quit")
    {
        if (!argument.empty())
            throw fail("quit takes no argument");
        command.op = Command::Op::Quit;
    }
    else if (!parse_edit_line(word, argument, command, fail))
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
