// Gmsh MSH: the 4.1 writer and the 2.x / 4.1 ASCII reader; TetGen's .smesh writer.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>

#include "engine/core/error.h"
#include "engine/io/read.h"
#include "engine/io/write.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/weld.h"
#include "fixtures.h"
#include "io_test_util.h"

using engine::IndexedSoup;
using engine::TriangleSoup;
using engine::Vec3;
using io_test::has_warning;
using io_test::require_io_error;
using io_test::temp_file;

namespace {

//! Two cubes in two named parts; coordinates no short decimal holds exactly.
IndexedSoup two_cubes()
{
    return io_test::two_cube_parts({0.1, 1.0 / 3.0, -2.0 / 7.0}, std::sqrt(2.0), {5.0, -5e-9, 123.456789012345678}, 0.7,
                                   {"inlet \"A\"", "wall"});
}

std::string slurp(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

//! The lines of the section \p name (between $name and $Endname).
std::vector<std::string> section(const std::string& text, const std::string& name)
{
    std::istringstream in(text);
    std::vector<std::string> lines;
    std::string line;
    bool inside = false;
    while (std::getline(in, line))
    {
        if (line == "$" + name)
            inside = true;
        else if (line == "$End" + name)
            return lines;
        else if (inside)
            lines.push_back(line);
    }
    FAIL("no section " << name);
    return lines;
}

} // namespace

TEST_CASE("write_model: Gmsh MSH 4.1 has one named surface per part and reads back exactly", "[io][msh]")
{
    const IndexedSoup surface = two_cubes();
    const std::string path = fixtures::temp_dir() + "/two.msh";
    CHECK(engine::write_format_from_path(path) == engine::WriteFormat::Msh);
    engine::write_model(surface, path);
    const std::string text = slurp(path);
    CHECK(text.rfind("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n", 0) == 0);
    // Physical groups: dimension 2, tag part + 1, the part's name (a quote becomes ').
    const auto names = section(text, "PhysicalNames");
    REQUIRE(names.size() == 3);
    CHECK(names[0] == "2");
    CHECK(names[1] == "2 1 \"inlet 'A'\"");
    CHECK(names[2] == "2 2 \"wall\"");
    // Entities: no points, curves or volumes; two surfaces with their physical tag and box.
    const auto entities = section(text, "Entities");
    REQUIRE(entities.size() == 3);
    CHECK(entities[0] == "0 0 2 0");
    {
        std::istringstream e(entities[2]);
        double tag = 0, box[6], nphys = 0, phys = 0, ncurves = -1;
        e >> tag;
        for (double& b : box)
            e >> b;
        e >> nphys >> phys >> ncurves;
        CHECK(tag == 2);
        CHECK(box[0] == 5.0);
        CHECK(box[3] == 5.0 + 0.7);
        CHECK(nphys == 1);
        CHECK(phys == 2);
        CHECK(ncurves == 0);
    }
    const auto elements = section(text, "Elements");
    REQUIRE_FALSE(elements.empty());
    CHECK(elements[0] == "2 24 1 24");

    // Our own reader: the same points bit for bit (tag order), the same triangles and parts.
    const TriangleSoup s = engine::read_model(path);
    CHECK(s.format == "msh-4.1");
    CHECK(s.warnings.empty());
    CHECK(s.points == surface.positions);
    REQUIRE(s.facet_count() == surface.facet_count());
    for (std::size_t f = 0; f < s.facet_count(); ++f)
    {
        for (int k = 0; k < 3; ++k)
            CHECK(s.corner(f, k) == surface.triangles[f][static_cast<std::size_t>(k)]);
        CHECK(s.part_of(f) == surface.part_of(f));
    }
    REQUIRE(s.part_names.size() == 2);
    CHECK(s.part_names[0] == "inlet 'A'");
    CHECK(s.part_names[1] == "wall");
}

TEST_CASE("write_model: MSH leaves out unused vertices and keeps the ids of the others", "[io][msh]")
{
    IndexedSoup surface = fixtures::cube_surface();
    surface.positions.insert(surface.positions.begin() + 3, Vec3(9.0, 9.0, 9.0)); // unused, id 3
    for (auto& t : surface.triangles)
        for (auto& v : t)
            if (v >= 3)
                ++v;
    const std::string path = fixtures::temp_dir() + "/unused.msh";
    engine::write_model(surface, path);
    const std::string text = slurp(path);
    const auto nodes = section(text, "Nodes");
    REQUIRE_FALSE(nodes.empty());
    CHECK(nodes[0] == "1 8 1 9"); // one block, 8 nodes, tags 1..9 with 4 missing
    CHECK(text.find("\n9 9 9\n") == std::string::npos);
    const TriangleSoup s = engine::read_model(path);
    REQUIRE(s.points.size() == 8);
    const IndexedSoup welded = engine::weld_vertices(s).surface;
    const engine::Diagnosis d = engine::diagnose(welded);
    CHECK(d.topologically_clean());
    CHECK(d.signed_volume == Approx(1.0));
}

TEST_CASE("read_model: MSH 2.2 with physical names, quadrangles, second-order triangles and "
          "volume elements",
          "[io][msh]")
{
    // Node tags out of order and sparse; elements: a point, a line, two triangles of part
    // "top", a quadrangle of physical 7 (no name), a 6-node triangle of elementary 3 only, a tet.
    const std::string text = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n"
                             "$Comments\nanything $Nodes\n$EndComments\n"
                             "$PhysicalNames\n2\n2 5 \"top\"\n3 9 \"solid\"\n$EndPhysicalNames\n"
                             "$Nodes\n6\n"
                             "40 0 0 0\n10 1 0 0\n20 1 1 0\n30 0 1 0\n50 0.5 0 0\n60 0 0 1\n"
                             "$EndNodes\n"
                             "$Elements\n7\n"
                             "1 15 2 0 1 40\n"
                             "2 1 2 0 1 40 10\n"
                             "3 2 2 5 1 40 10 20\n"
                             "4 2 2 5 1 40 20 30\n"
                             "5 3 2 7 2 40 10 20 30\n"
                             "6 9 2 0 3 40 10 30 50 20 60\n"
                             "7 4 2 9 1 40 10 30 60\n"
                             "$EndElements\n";
    const std::string path = temp_file("v22.msh", text);
    const TriangleSoup s = engine::read_model(path);
    CHECK(s.format == "msh-2");
    // Points in tag order: 10, 20, 30, 40, 50, 60.
    REQUIRE(s.points.size() == 6);
    CHECK(s.points[0] == Vec3(1, 0, 0));
    CHECK(s.points[3] == Vec3(0, 0, 0));
    REQUIRE(s.facet_count() == 5); // 2 triangles, a quadrangle as 2, the 6-node triangle's corners
    CHECK(s.source_facets == 4);
    CHECK(s.polygons_triangulated == 1);
    REQUIRE(s.part_names.size() == 3);
    CHECK(s.part_names[0] == "top");
    CHECK(s.part_names[1] == "physical 7");
    CHECK(s.part_names[2] == "surface 3");
    CHECK(s.part_of(0) == 0);
    CHECK(s.part_of(1) == 0);
    CHECK(s.part_of(2) == 1);
    CHECK(s.part_of(4) == 2);
    CHECK(s.corner(0, 0) == 3); // tag 40
    CHECK(s.corner(0, 1) == 0); // tag 10
    CHECK(s.corner(0, 2) == 1); // tag 20
    CHECK(s.corner(4, 2) == 2); // the 6-node triangle's third corner, tag 30
    CHECK(has_warning(s.warnings, "left out 1 point, 1 line and 1 volume elements"));
}

TEST_CASE("read_model: MSH 4.1 from Gmsh's layout, parametric nodes and physical groups", "[io][msh]")
{
    // A unit square as two triangles on surface 1 (physical 3 "lid") and one on surface 2 (no
    // physical group); surface 1's nodes are parametric (u v after x y z); a curve block of lines.
    const std::string text = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n"
                             "$PhysicalNames\n1\n2 3 \"lid\"\n$EndPhysicalNames\n"
                             "$Entities\n0 1 2 0\n"
                             "1 0 0 0 1 0 0 0 2 1 -2\n"
                             "1 0 0 0 1 1 0 1 3 0\n"
                             "2 1 0 0 2 1 0 0 0\n"
                             "$EndEntities\n"
                             "$Nodes\n2 5 1 5\n"
                             "2 1 1 4\n1\n2\n3\n4\n0 0 0 0 0\n1 0 0 1 0\n1 1 0 1 1\n0 1 0 0 1\n"
                             "2 2 0 1\n5\n2 0.5 0\n"
                             "$EndNodes\n"
                             "$Elements\n3 4 1 4\n"
                             "1 1 1 1\n1 1 2\n"
                             "2 1 2 2\n2 1 2 3\n3 1 3 4\n"
                             "2 2 2 1\n4 2 5 3\n"
                             "$EndElements\n";
    const std::string path = temp_file("v41.msh", text);
    const TriangleSoup s = engine::read_model(path);
    CHECK(s.format == "msh-4.1");
    REQUIRE(s.points.size() == 5);
    CHECK(s.points[4] == Vec3(2, 0.5, 0));
    REQUIRE(s.facet_count() == 3);
    REQUIRE(s.part_names.size() == 2);
    CHECK(s.part_names[0] == "lid");
    CHECK(s.part_names[1] == "surface 2");
    CHECK(s.part_of(2) == 1);
    CHECK(s.corner(2, 1) == 4);
    CHECK(has_warning(s.warnings, "1 line"));
}

TEST_CASE("read_model: bad MSH files are IoErrors naming the file and the problem", "[io][msh]")
{
    const std::string head22 = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n";
    const struct
    {
        const char* name;
        std::string text;
        const char* fragment;
    } cases[] = {
        {"nohead.msh", "$Nodes\n0\n$EndNodes\n", "does not start with $MeshFormat"},
        {"binary.msh", "$MeshFormat\n4.1 1 8\n\x01\x00\x00\x00\n$EndMeshFormat\n", "binary MSH is not supported"},
        {"v40.msh", "$MeshFormat\n4 0 8\n$EndMeshFormat\n", "version 4 is not supported"},
        {"truncated.msh", head22 + "$Nodes\n3\n1 0 0 0\n2 1 0 0\n", "truncated"},
        {"lying.msh", head22 + "$Nodes\n99999999999\n", "more than the limit"},
        {"twice.msh", head22 + "$Nodes\n2\n1 0 0 0\n1 1 0 0\n$EndNodes\n", "node tag 1 appears twice"},
        {"noelems.msh", head22 + "$Nodes\n1\n1 0 0 0\n$EndNodes\n", "no $Elements"},
        {"order.msh", head22 + "$Elements\n0\n$EndElements\n", "$Elements before $Nodes"},
        {"garbage.msh", head22 + "$Nodes\nthree\n$EndNodes\n", "a count expected"},
        {"zero.msh", head22 + "$Nodes\n1\n0 0 0 0\n$EndNodes\n", "tags start at 1"},
        {"stray.msh", head22 + "$Nodes\n1\n1 0 0 0\n$EndNodes\n$EndNodes\n", "$EndNodes without its section"},
        {"text.msh", head22 + "hello\n", "a section name ($...) expected"},
        {"lines.msh", head22 + "$Nodes\n2\n1 0 0 0\n2 1 0 0\n$EndNodes\n$Elements\n1\n1 1 2 0 1 1 2\n$EndElements\n",
         "no facets"},
        {"blocks.msh",
         "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\n1 1 1 1\n2 1 0 2\n1\n2\n0 0 0\n1 0 0\n$EndNodes\n",
         "more than the 1 nodes declared"},
    };
    for (const auto& c : cases)
    {
        INFO(c.name);
        const std::string path = temp_file(c.name, c.text);
        require_io_error([&] { engine::read_model(path); }, path, c.fragment);
    }
}

TEST_CASE("read_model: an MSH element naming a missing node is dropped with a warning", "[io][msh]")
{
    const std::string text = "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n3\n1 0 0 0\n2 1 0 0\n3 0 1 0\n$EndNodes\n"
                             "$Elements\n2\n1 2 2 0 1 1 2 3\n2 2 2 0 1 1 2 77\n$EndElements\n";
    const std::string path = temp_file("missing.msh", text);
    const TriangleSoup s = engine::read_model(path);
    CHECK(s.facet_count() == 1);
    CHECK_FALSE(s.warnings.empty());
}

namespace {
// The non-comment lines of a .smesh file.
std::vector<std::string> smesh_rows(const std::string& path)
{
    std::istringstream in(slurp(path));
    std::vector<std::string> rows;
    for (std::string line; std::getline(in, line);)
        if (!line.empty() && line[0] != '#')
            rows.push_back(line);
    return rows;
}
} // namespace

TEST_CASE("write_model: TetGen .smesh lists every used node and a part marker per facet", "[io][smesh]")
{
    const IndexedSoup surface = two_cubes();
    const std::string path = fixtures::temp_dir() + "/two.smesh";
    CHECK(engine::write_format_from_path(path) == engine::WriteFormat::TetgenSmesh);
    engine::write_model(surface, path);
    const std::vector<std::string> rows = smesh_rows(path);
    REQUIRE(rows.size() == 1 + 16 + 1 + 24 + 2);
    CHECK(rows[0] == "16 3 0 0");
    {
        std::istringstream r(rows[16]); // the last node: index and exact coordinates
        double i = 0, x = 0, y = 0, z = 0;
        r >> i >> x >> y >> z;
        CHECK(i == 15);
        CHECK(Vec3(x, y, z) == surface.positions[15]);
    }
    CHECK(rows[17] == "24 1");
    for (std::size_t f = 0; f < 24; ++f)
    {
        std::istringstream r(rows[18 + f]);
        unsigned k = 0, a = 0, b = 0, c = 0, marker = 0;
        r >> k >> a >> b >> c >> marker;
        CHECK(k == 3);
        CHECK(engine::Tri{a, b, c} == surface.triangles[f]);
        CHECK(marker == surface.part_of(f) + 1);
    }
    CHECK(rows[42] == "0"); // holes
    CHECK(rows[43] == "0"); // regions
}

TEST_CASE("write_model: TetGen .smesh leaves out the nodes no facet uses", "[io][smesh]")
{
    // TetGen -p inserts every listed node: an unused one would become a point inside the volume.
    IndexedSoup surface = two_cubes();
    const IndexedSoup reference = surface;
    // Put unused nodes before, between and after the used ones and renumber the facets.
    std::vector<Vec3> positions;
    std::vector<std::uint32_t> moved(surface.positions.size());
    positions.push_back(Vec3(100, 100, 100));
    for (std::size_t v = 0; v < surface.positions.size(); ++v)
    {
        if (v == 8)
            positions.push_back(Vec3(-50, 0, 0));
        moved[v] = std::uint32_t(positions.size());
        positions.push_back(surface.positions[v]);
    }
    positions.push_back(Vec3(0, -70, 0));
    surface.positions = positions;
    for (auto& t : surface.triangles)
        for (auto& v : t)
            v = moved[v];
    const std::string path = fixtures::temp_dir() + "/unused.smesh";
    engine::write_model(surface, path);
    const std::vector<std::string> rows = smesh_rows(path);
    REQUIRE(rows.size() == 1 + 16 + 1 + 24 + 2);
    CHECK(rows[0] == "16 3 0 0");
    std::vector<Vec3> nodes;
    for (std::size_t i = 0; i < 16; ++i)
    {
        std::istringstream r(rows[1 + i]);
        double k = -1, x = 0, y = 0, z = 0;
        r >> k >> x >> y >> z;
        CHECK(k == double(i));
        nodes.push_back(Vec3(x, y, z));
    }
    CHECK(nodes == reference.positions); // the used nodes, in their order, and only them
    for (std::size_t f = 0; f < 24; ++f)
    {
        std::istringstream r(rows[18 + f]);
        unsigned k = 0, a = 0, b = 0, c = 0, marker = 0;
        r >> k >> a >> b >> c >> marker;
        CHECK(engine::Tri{a, b, c} == reference.triangles[f]);
        CHECK(marker == reference.part_of(f) + 1);
    }
}
