#include <catch2/catch.hpp>

#include "fixtures.h"
#include "viewer/script.h"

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
