#include <catch2/catch.hpp>

#include "fixtures.h"
#include "engine/features/detect_features.h"
#include "viewer/script.h"
#include "viewer/view_options.h"

using app::Command;

TEST_CASE("parse_script: the five commands, comments and blank lines", "[app][script]")
{
    const auto commands = app::parse_script("# a comment\n"
                                            "open  /tmp/my model.stl  \n"
                                            "\n"
                                            "view z\r\n"
                                            "wireframe on\n"
                                            "wireframe off\n"
                                            "screenshot out.png\n"
                                            "quit",
                                            "s.txt");
    REQUIRE(commands.size() == 6);
    CHECK(commands[0].op == Command::Op::Open);
    CHECK(commands[0].text == "/tmp/my model.stl"); // the rest of the line, trimmed
    CHECK(commands[0].where == "s.txt:2");
    CHECK(commands[1].op == Command::Op::View);
    CHECK(commands[1].view == app::ViewAxis::Z);
    CHECK(commands[2].op == Command::Op::Wireframe);
    CHECK(commands[2].on);
    CHECK_FALSE(commands[3].on);
    CHECK(commands[4].op == Command::Op::Screenshot);
    CHECK(commands[4].text == "out.png");
    CHECK(commands[5].op == Command::Op::Quit);
}

TEST_CASE("parse_script: a bad line is reported with its file and line", "[app][script]")
{
    CHECK_THROWS_WITH(app::parse_script("open a.stl\nfrobnicate 3\n", "s.txt"),
                      "s.txt:2: unknown command 'frobnicate'");
    CHECK_THROWS_WITH(app::parse_script("view top\n", "s.txt"),
                      Catch::Matchers::StartsWith("s.txt:1: unknown view 'top'"));
    CHECK_THROWS_WITH(app::parse_script("wireframe maybe\n", "s.txt"),
                      Catch::Matchers::StartsWith("s.txt:1: wireframe takes on or off"));
    CHECK_THROWS_WITH(app::parse_script("\n\nopen\n", "s.txt"),
                      Catch::Matchers::StartsWith("s.txt:3: 'open' needs an argument"));
    CHECK_THROWS_AS(app::parse_script("quit now\n", "s.txt"), app::ScriptError);
}

TEST_CASE("read_script: a missing file is a ScriptError", "[app][script]")
{
    CHECK_THROWS_AS(app::read_script(fixtures::temp_dir() + "/none.txt"), app::ScriptError);
    const std::string path = fixtures::temp_dir() + "/ok.txt";
    fixtures::write_file(path, "view iso\n");
    CHECK(app::read_script(path).size() == 1);
    CHECK(app::read_script(path)[0].where == path + ":1");
}

TEST_CASE("parse_script: the edit, selection, stage and export commands", "[app][script]")
{
    const auto c = app::parse_script("select facets 1 2 3\n"
                                     "select add 9\n"
                                     "select none\nselect zone\nselect angle 30\n"
                                     "pick 10 20 add\nbox 1 2 3 4\n"
                                     "delete\nflip\nmerge 1 2\ncollapse 3 4\nswap 5 6\nsplit-edge 7 8\n"
                                     "split-facet 9\nmove 1 0.5 -2 1e3\nfill-hole 0\nundo\nredo\n"
                                     "run weld\nrun diagnose\nrun-all\nstep-back\nstep-forward\n"
                                     "export /tmp/out file.stl\nexport-report r.json\nexpect-facets 12\n",
                                     "e.txt");
    REQUIRE(c.size() == 26);
    CHECK(c[0].op == Command::Op::SelectFacets);
    CHECK(c[0].ids == std::vector<std::uint32_t>{1, 2, 3});
    CHECK_FALSE(c[0].on);
    CHECK(c[1].on);
    CHECK(c[4].numbers == std::vector<double>{30.0});
    CHECK(c[5].op == Command::Op::Pick);
    CHECK(c[5].on);
    CHECK(c[6].numbers.size() == 4);
    CHECK(c[9].ids == std::vector<std::uint32_t>{1, 2});
    CHECK(c[14].op == Command::Op::Move);
    CHECK(c[14].numbers == std::vector<double>{0.5, -2.0, 1000.0});
    CHECK(c[15].op == Command::Op::FillHole);
    CHECK(c[18].text == "weld");
    CHECK(c[23].text == "/tmp/out file.stl");
    CHECK(c[25].ids == std::vector<std::uint32_t>{12});
}

TEST_CASE("parse_script: bad edit commands name the line", "[app][script]")
{
    CHECK_THROWS_WITH(app::parse_script("merge 1\n", "e.txt"), Catch::Matchers::StartsWith("e.txt:1: usage: merge V1 V2"));
    CHECK_THROWS_WITH(app::parse_script("split-facet x\n", "e.txt"), Catch::Matchers::Contains("'x' is not an id"));
    CHECK_THROWS_WITH(app::parse_script("move 1 2 3\n", "e.txt"), Catch::Matchers::Contains("usage: move V X Y Z"));
    CHECK_THROWS_WITH(app::parse_script("run frobnicate\n", "e.txt"),
                      Catch::Matchers::StartsWith("e.txt:1: unknown stage 'frobnicate'"));
    CHECK_THROWS_WITH(app::parse_script("\ndelete now\n", "e.txt"), Catch::Matchers::StartsWith("e.txt:2:"));
    CHECK_THROWS_AS(app::parse_script("select\n", "e.txt"), app::ScriptError);
    CHECK_THROWS_AS(app::parse_script("pick 1\n", "e.txt"), app::ScriptError);
}

TEST_CASE("parse_script: mesher commands, with defaults for the options left out", "[app][script][mesher]")
{
    const auto commands = app::parse_script("mesh 2.5 gradation 0.5 pause-at fronts\n"
                                            "mesh 0 wide-crease 0\n"
                                            "resume\ncancel\ncolor deviation\nfeatures off\nexpect-closed\n",
                                            "m.txt");
    REQUIRE(commands.size() == 7);
    CHECK(commands[0].op == Command::Op::Mesh);
    REQUIRE(commands[0].numbers.size() == 5);
    CHECK(commands[0].numbers[0] == 2.5);
    CHECK(commands[0].numbers[1] == 35.0); // MesherSettings' default feature angle
    CHECK(commands[0].numbers[3] == 0.5);
    CHECK(commands[0].numbers[4] == engine::FeatureOptions{}.wide_crease_width_fraction);
    CHECK(commands[0].text == "fronts");
    CHECK(commands[1].text.empty());
    REQUIRE(commands[1].numbers.size() == 5);
    CHECK(commands[1].numbers[4] == 0.0);
    CHECK(commands[2].op == Command::Op::Resume);
    CHECK(commands[3].op == Command::Op::Cancel);
    CHECK(commands[4].op == Command::Op::Color);
    CHECK(commands[4].text == "deviation");
    CHECK(commands[5].op == Command::Op::Features);
    CHECK_FALSE(commands[5].on);
    CHECK(commands[6].op == Command::Op::ExpectClosed);
    CHECK_THROWS_WITH(app::parse_script("mesh\n", "m.txt"), Catch::Matchers::StartsWith("m.txt:1: usage: mesh SIZE"));
    CHECK_THROWS_WITH(app::parse_script("mesh 2 angle\n", "m.txt"), Catch::Matchers::StartsWith("m.txt:1: 'angle' needs a value"));
    CHECK_THROWS_WITH(app::parse_script("mesh 2 speed 3\n", "m.txt"),
                      Catch::Matchers::StartsWith("m.txt:1: unknown mesh option 'speed'"));
    CHECK_THROWS_WITH(app::parse_script("color rainbow\n", "m.txt"), Catch::Matchers::StartsWith("m.txt:1: usage: color"));
    CHECK_THROWS_WITH(app::parse_script("cancel now\n", "m.txt"), "m.txt:1: 'cancel' takes no argument");
}

TEST_CASE("parse_script: colour by part / zone / shell and the before/after toggle", "[app][script]")
{
    const auto commands =
        app::parse_script("color part\ncolor zone\ncolor shell\nshow-before on\nshow-before off\n", "c.txt");
    REQUIRE(commands.size() == 5);
    CHECK(commands[0].op == Command::Op::Color);
    CHECK(app::parse_color_mode(commands[0].text) == app::ColorMode::Part);
    CHECK(app::parse_color_mode(commands[1].text) == app::ColorMode::Zone);
    CHECK(app::parse_color_mode(commands[2].text) == app::ColorMode::Shell);
    CHECK(app::color_mode_name(app::ColorMode::Shell) == std::string("shell"));
    CHECK(commands[3].op == Command::Op::ShowBefore);
    CHECK(commands[3].on);
    CHECK_FALSE(commands[4].on);
    CHECK_THROWS_WITH(app::parse_script("show-before\n", "c.txt"), "c.txt:1: usage: show-before on|off");
    CHECK_THROWS_WITH(app::parse_script("color parts\n", "c.txt"),
                      "c.txt:1: usage: color shaded|deviation|quality|part|zone|shell");
}

TEST_CASE("parse_script: orbit and wait", "[app][script]")
{
    const auto c = app::parse_script("orbit 40\norbit 10 -2.5\nwait 7\nlod off\n", "s.txt");
    REQUIRE(c.size() == 4);
    CHECK(c[3].op == Command::Op::Lod);
    CHECK_FALSE(c[3].on);
    CHECK_THROWS_WITH(app::parse_script("lod maybe\n", "s.txt"), "s.txt:1: usage: lod on|off");
    CHECK(c[0].op == Command::Op::Orbit);
    CHECK(c[0].frames == 40);
    REQUIRE(c[0].numbers.size() == 1);
    CHECK(c[0].numbers[0] == 3.0);
    CHECK(c[1].frames == 10);
    CHECK(c[1].numbers[0] == -2.5);
    CHECK(c[2].op == Command::Op::Wait);
    CHECK(c[2].frames == 7);
    CHECK_THROWS_WITH(app::parse_script("orbit\n", "s.txt"), "s.txt:1: usage: orbit FRAMES [DEG]");
    CHECK_THROWS_WITH(app::parse_script("orbit 0\n", "s.txt"), "s.txt:1: usage: orbit FRAMES [DEG]");
    CHECK_THROWS_WITH(app::parse_script("orbit 5 fast\n", "s.txt"), "s.txt:1: usage: orbit FRAMES [DEG]");
    CHECK_THROWS_WITH(app::parse_script("wait 3 4\n", "s.txt"), "s.txt:1: usage: wait FRAMES");
}

TEST_CASE("parse_script: drop and recent (session 8)", "[app][script]")
{
    const auto c = app::parse_script("drop /tmp/a b.stl\nrecent 2\n", "s.txt");
    REQUIRE(c.size() == 2);
    CHECK(c[0].op == Command::Op::Drop);
    CHECK(c[0].text == "/tmp/a b.stl"); // the rest of the line: paths may have spaces
    CHECK(c[1].op == Command::Op::Recent);
    REQUIRE(c[1].ids.size() == 1);
    CHECK(c[1].ids[0] == 2);
    CHECK_THROWS_WITH(app::parse_script("drop\n", "s.txt"), "s.txt:1: 'drop' needs an argument: drop PATH");
    CHECK_THROWS_WITH(app::parse_script("recent 0\n", "s.txt"), "s.txt:1: recent N counts from 1 (the newest)");
    CHECK_THROWS_WITH(app::parse_script("recent\n", "s.txt"), "s.txt:1: usage: recent N");
}

TEST_CASE("parse_script: click (session 9)", "[app][script]")
{
    const auto c = app::parse_script("click File/Open...\nclick browser/entry/my model.stl\n", "s.txt");
    REQUIRE(c.size() == 2);
    CHECK(c[0].op == Command::Op::Click);
    CHECK(c[0].text == "File/Open...");
    CHECK(c[0].where == "s.txt:1");
    CHECK(c[1].text == "browser/entry/my model.stl"); // the rest of the line, spaces included
    CHECK_THROWS_WITH(app::parse_script("click\n", "s.txt"),
                      Catch::StartsWith("s.txt:1: 'click' needs an argument: click ITEM"));
}
