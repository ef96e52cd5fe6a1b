#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>

#include <catch2/catch.hpp>

#include "engine/core/error.h"
#include "engine/io/read.h"
#include "engine/io/write.h"
#include "fixtures.h"
#include "io_test_util.h"

using engine::IndexedSoup;
using engine::TriangleSoup;
using engine::Vec3;
using engine::WriteFormat;
using engine::WriteOptions;
namespace fs = std::filesystem;

namespace {

//! Two cubes in two parts, with coordinates no short decimal represents exactly.
IndexedSoup awkward_surface()
{
    return io_test::two_cube_parts({0.1, 1.0 / 3.0, -2.0 / 7.0}, 1e-3 * std::sqrt(2.0),
                                   {1e7 + 0.3, -5e-9, 123.456789012345678}, 0.7, {"first cube", "second"});
}

std::string temp_path(const std::string& name)
{
    return fixtures::temp_dir() + "/" + name;
}

WriteOptions with_format(WriteFormat f)
{
    WriteOptions o;
    o.format = f;
    return o;
}

std::vector<std::string> directory_listing(const std::string& dir)
{
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir))
        names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

} // namespace

TEST_CASE("write_format_from_path", "[io]")
{
    CHECK(engine::write_format_from_path("a.stl") == WriteFormat::StlBinary);
    CHECK(engine::write_format_from_path("a.STL") == WriteFormat::StlBinary);
    CHECK(engine::write_format_from_path("a.obj") == WriteFormat::Obj);
    CHECK(engine::write_format_from_path("a.ply") == WriteFormat::PlyBinary);
    CHECK(engine::write_format_from_path("a.off") == WriteFormat::Off);
    CHECK(engine::write_format_from_path("a.MSH") == WriteFormat::Msh);
    CHECK_THROWS_AS(engine::write_format_from_path("a.txt"), engine::InvalidInput);
    CHECK_THROWS_AS(engine::write_format_from_path("a.stl.gz"), engine::InvalidInput);
}

TEST_CASE("write_model: indexed formats round trip exactly", "[io]")
{
    const IndexedSoup surface = awkward_surface();
    const struct
    {
        WriteFormat format;
        const char* name;
        const char* read_format;
    } cases[] = {{WriteFormat::Obj, "r.obj", "obj"},
                 {WriteFormat::PlyBinary, "r.ply", "ply-binary_little_endian"},
                 {WriteFormat::PlyAscii, "ra.ply", "ply-ascii"},
                 {WriteFormat::Off, "r.off", "off"}};
    for (const auto& c : cases)
    {
        INFO(c.name);
        const std::string path = temp_path(c.name);
        engine::write_model(surface, path, with_format(c.format));
        const TriangleSoup s = engine::read_model(path);
        CHECK(s.format == c.read_format);
        CHECK(s.points == surface.positions); // bit-exact doubles
        REQUIRE(s.facet_count() == surface.triangles.size());
        for (std::size_t f = 0; f < s.facet_count(); ++f)
            for (int k = 0; k < 3; ++k)
                CHECK(s.corner(f, k) == surface.triangles[f][static_cast<std::size_t>(k)]);
        CHECK(s.warnings.empty());
        if (c.format == WriteFormat::Obj)
        {
            CHECK(s.part_names == surface.part_names);
            for (std::size_t f = 0; f < s.facet_count(); ++f)
                CHECK(s.part_of(f) == surface.part_of(f));
        }
    }
}

TEST_CASE("write_model: ASCII STL round trips doubles and parts", "[io]")
{
    IndexedSoup surface = awkward_surface();
    // Interleave the parts: the writer groups them into one solid each, facet order kept within.
    std::swap(surface.triangles[1], surface.triangles[13]);
    std::swap(surface.part[1], surface.part[13]);
    const std::string path = temp_path("a.stl");
    engine::write_model(surface, path, with_format(WriteFormat::StlAscii));
    const std::string text = fixtures::read_file(path);
    CHECK(text.rfind("solid first cube\n", 0) == 0);
    CHECK(text.find("endsolid second\n") != std::string::npos);

    const TriangleSoup s = engine::read_model(path);
    CHECK(s.format == "stl-ascii");
    CHECK(s.part_names == surface.part_names);
    CHECK(s.warnings.empty());
    CHECK(s.normal_flips == 0);
    REQUIRE(s.facet_count() == surface.triangles.size());
    std::size_t f = 0;
    for (std::uint32_t part = 0; part < 2; ++part)
    {
        for (std::size_t g = 0; g < surface.triangles.size(); ++g)
        {
            if (surface.part_of(g) != part)
                continue;
            CHECK(s.part_of(f) == part);
            for (int k = 0; k < 3; ++k)
                CHECK(s.points[s.corner(f, k)] == surface.positions[surface.triangles[g][static_cast<std::size_t>(k)]]);
            ++f;
        }
    }
}

TEST_CASE("write_model: binary STL rounds to float32 with unit normals", "[io]")
{
    IndexedSoup surface = awkward_surface();
    surface.positions.push_back({5, 5, 5});
    surface.triangles.push_back({0, 0, 16}); // degenerate: normal 0
    surface.part.push_back(0);
    const std::string path = temp_path("b.stl");
    WriteOptions o;
    o.header = "made by a test";
    engine::write_model(surface, path, o);
    const std::string bytes = fixtures::read_file(path);
    REQUIRE(bytes.size() == 84 + 50 * surface.triangles.size());
    CHECK(bytes.rfind("made by a test", 0) == 0);

    const TriangleSoup s = engine::read_model(path);
    CHECK(s.format == "stl-binary");
    REQUIRE(s.facet_count() == surface.triangles.size());
    CHECK(s.normal_flips == 0);
    CHECK(s.normals_zero == 1);
    for (std::size_t f = 0; f < s.facet_count(); ++f)
    {
        for (int k = 0; k < 3; ++k)
        {
            const Vec3 p = surface.positions[surface.triangles[f][static_cast<std::size_t>(k)]];
            const Vec3 q = s.points[s.corner(f, k)];
            CHECK(q.x == double(static_cast<float>(p.x)));
            CHECK(q.y == double(static_cast<float>(p.y)));
            CHECK(q.z == double(static_cast<float>(p.z)));
        }
        float n[3];
        std::memcpy(n, bytes.data() + 84 + 50 * f, 12);
        const double len = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
        if (f + 1 < s.facet_count())
            CHECK(len == Approx(1.0).epsilon(1e-6));
        else
            CHECK(len == 0.0);
    }
}

TEST_CASE("write_model: binary STL header must not start with solid", "[io]")
{
    WriteOptions o;
    o.header = "  Solid lies";
    const std::string path = temp_path("h.stl");
    CHECK_THROWS_AS(engine::write_model(fixtures::cube_surface(), path, o), engine::InvalidInput);
    o.header = std::string(81, 'x');
    CHECK_THROWS_AS(engine::write_model(fixtures::cube_surface(), path, o), engine::InvalidInput);
    CHECK_FALSE(fs::exists(path));
}

TEST_CASE("write_model: out-of-range vertex ids are InvalidInput and write nothing", "[io]")
{
    IndexedSoup surface = fixtures::cube_surface();
    surface.triangles[3][1] = 8;
    const std::string dir = fixtures::temp_dir();
    const std::string path = dir + "/bad.obj";
    CHECK_THROWS_AS(engine::write_model(surface, path), engine::InvalidInput);
    CHECK(directory_listing(dir).empty());

    IndexedSoup parts = fixtures::cube_surface();
    parts.part = {0, 1};
    CHECK_THROWS_AS(engine::write_model(parts, path), engine::InvalidInput);
}

TEST_CASE("write_model: a protected path is refused unless forced", "[io]")
{
    const std::string dir = fixtures::temp_dir();
    const std::string input = dir + "/input.stl";
    const std::string original = io_test::binary_stl({io_test::unit_facet(0)});
    fixtures::write_file(input, original);
    const IndexedSoup surface = fixtures::cube_surface();

    WriteOptions o;
    o.protected_paths = {input};
    SECTION("same spelling")
    {
        io_test::require_io_error([&] { engine::write_model(surface, input, o); }, input, "protected");
    }
    SECTION("another spelling of the same file")
    {
        const std::string other = dir + "/./sub/../input.stl";
        fs::create_directory(dir + "/sub");
        io_test::require_io_error([&] { engine::write_model(surface, other, o); }, other, "protected");
    }
    SECTION("a symlink to it")
    {
        const std::string link = dir + "/link.stl";
        fs::create_symlink(input, link);
        io_test::require_io_error([&] { engine::write_model(surface, link, o); }, link, "protected");
    }
    SECTION("with force")
    {
        o.force = true;
        engine::write_model(surface, input, o);
        CHECK(engine::read_model(input).facet_count() == 12);
        return;
    }
    CHECK(fixtures::read_file(input) == original);
    CHECK(directory_listing(dir).size() <= 3); // no temporary left beside it
    for (const auto& name : directory_listing(dir))
        CHECK(name.find(".tmp-") == std::string::npos);
}

TEST_CASE("write_model: a protected path that does not exist yet is compared by normalized path", "[io]")
{
    const std::string dir = fixtures::temp_dir();
    WriteOptions o;
    o.protected_paths = {dir + "/future.obj"};
    io_test::require_io_error([&] { engine::write_model(fixtures::cube_surface(), dir + "/x/../future.obj", o); },
                              "future.obj", "protected");
    engine::write_model(fixtures::cube_surface(), dir + "/other.obj", o);
    CHECK(fs::exists(dir + "/other.obj"));
}

TEST_CASE("write_model: replaces the target atomically and leaves no temporary", "[io]")
{
    const std::string dir = fixtures::temp_dir();
    const std::string path = dir + "/out.off";
    fixtures::write_file(path, "old content");
    engine::write_model(fixtures::cube_surface(), path);
    CHECK(directory_listing(dir) == std::vector<std::string>{"out.off"});
    CHECK(engine::read_model(path).facet_count() == 12);
    CHECK((fs::status(path).permissions() & fs::perms::owner_read) != fs::perms::none);
}

TEST_CASE("write_model: an unwritable target is an IoError", "[io]")
{
    const std::string dir = fixtures::temp_dir();
    const std::string path = dir + "/missing_dir/out.stl";
    io_test::require_io_error([&] { engine::write_model(fixtures::cube_surface(), path); }, path, "temporary");
    const std::string folder = dir + "/folder.stl";
    fs::create_directory(folder);
    io_test::require_io_error([&] { engine::write_model(fixtures::cube_surface(), folder); }, folder, "directory");
    CHECK(directory_listing(dir) == std::vector<std::string>{"folder.stl"});
}
