#include <chrono>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <sys/resource.h>

#include "engine/core/error.h"
#include "engine/core/progress.h"
#include "engine/io/read.h"
#include "engine/io/write.h"
#include "fixtures.h"
#include "io_test_util.h"

using namespace io_test;
using engine::read_model;
using engine::TriangleSoup;
using engine::Vec3;

namespace {

class AlwaysStop final : public engine::Progress
{
public:
    void begin_phase(std::string_view, std::uint64_t) override {}
    void advance(std::uint64_t) override {}
    bool stop_requested() const noexcept override { return true; }
};

engine::Tri tri(const TriangleSoup& s, std::size_t f)
{
    return {s.corner(f, 0), s.corner(f, 1), s.corner(f, 2)};
}

bool is_finite(const Vec3& p)
{
    return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

Vec3 corner(const TriangleSoup& s, std::size_t f, int c)
{
    return s.points[s.corner(f, c)];
}

const char* tetra_ascii = "solid tetra\n"
                          " facet normal 0 0 -1\n  outer loop\n   vertex 0 0 0\n   vertex 0 1 0\n   vertex 1 0 0\n"
                          "  endloop\n endfacet\n"
                          " facet normal 0 -1 0\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 0\n   vertex 0 0 1\n"
                          "  endloop\n endfacet\n"
                          "endsolid tetra\n";

} // namespace

// ------------------------------------------------------------------------------------ binary STL

TEST_CASE("read_model: binary STL keeps the raw soup with implicit indices", "[io]")
{
    const std::string path = temp_file("two.stl", binary_stl({unit_facet(0), unit_facet(5)}));
    const TriangleSoup s = read_model(path);
    CHECK(s.format == "stl-binary");
    REQUIRE(s.facet_count() == 2);
    CHECK(s.points.size() == 6);
    CHECK(s.triangles.empty());
    CHECK(s.part.empty());
    CHECK(s.source_facet.empty());
    CHECK(s.part_names == std::vector<std::string>{"two"});
    CHECK(s.source_facets == 2);
    CHECK(s.warnings.empty());
    CHECK(corner(s, 1, 1) == Vec3(6, 0, 0));
    CHECK(s.normal_flips == 0);
    CHECK(s.normals_zero == 0);
}

TEST_CASE("read_model: binary STL whose header starts with solid is binary", "[io]")
{
    const std::string path = temp_file("solidhead.stl", binary_stl({unit_facet(0), unit_facet(2)}, -1, "solid part"));
    const TriangleSoup s = read_model(path);
    CHECK(s.format == "stl-binary");
    CHECK(s.facet_count() == 2);
    CHECK(s.warnings.empty());

    // Corpus: CAD exports whose 80-byte header starts with "solid".
    const TriangleSoup pocket = read_model(fixtures::corpus("trimesh/octagonal_pocket.stl"));
    CHECK(pocket.format == "stl-binary");
    CHECK(pocket.facet_count() == 3262);
    const TriangleSoup wrong = read_model(fixtures::corpus("stl-models/broken/wrongHeader.bin.stl"));
    CHECK(wrong.format == "stl-binary");
    CHECK(wrong.facet_count() == 12);
}

TEST_CASE("read_model: binary STL with a solid header and a lying count is still binary", "[io]")
{
    // Text STL never holds NUL bytes; without that rule this would parse as an empty ASCII solid.
    const std::string path =
        temp_file("solidlie.stl", binary_stl({unit_facet(0), unit_facet(1), unit_facet(2)}, 7, "solid x"));
    const TriangleSoup s = read_model(path);
    CHECK(s.format == "stl-binary");
    CHECK(s.facet_count() == 3);
    CHECK(has_warning(s.warnings, "claims 7 facets"));
}

TEST_CASE("read_model: binary STL count lying in both directions loads with a warning", "[io]")
{
    SECTION("header claims more facets than the file holds")
    {
        const std::string path = temp_file("more.stl", binary_stl({unit_facet(0), unit_facet(1)}, 10));
        const TriangleSoup s = read_model(path);
        CHECK(s.facet_count() == 2);
        CHECK(has_warning(s.warnings, "claims 10 facets"));
    }
    SECTION("header claims fewer facets than the file holds")
    {
        const std::string path = temp_file("fewer.stl", binary_stl({unit_facet(0), unit_facet(1), unit_facet(2)}, 1));
        const TriangleSoup s = read_model(path);
        CHECK(s.facet_count() == 3);
        CHECK(has_warning(s.warnings, "claims 1 facets"));
    }
    SECTION("corpus: incorrectFaceCounter.bin.stl claims 66 facets and holds 4")
    {
        const TriangleSoup s = read_model(fixtures::corpus("stl-models/broken/incorrectFaceCounter.bin.stl"));
        CHECK(s.facet_count() == 4);
        CHECK(has_warning(s.warnings, "claims 66 facets"));
    }
    SECTION("trailing bytes after a correct count")
    {
        const std::string path = temp_file("pad.stl", binary_stl({unit_facet(0)}) + std::string(7, 'x'));
        const TriangleSoup s = read_model(path);
        CHECK(s.facet_count() == 1);
        CHECK(has_warning(s.warnings, "7 bytes after the last"));
    }
}

TEST_CASE("read_model: truncated binary STL is an IoError", "[io]")
{
    const std::string bytes = binary_stl({unit_facet(0)}, 10).substr(0, 84 + 30);
    const std::string path = temp_file("trunc.stl", bytes);
    require_io_error([&] { read_model(path); }, path, "truncated");
    const std::string tiny = temp_file("tiny.stl", std::string("\x01\x02\x03", 3));
    require_io_error([&] { read_model(tiny); }, tiny, "shorter than a binary STL header");
}

TEST_CASE("read_model: binary STL with zero facets is an IoError", "[io]")
{
    const std::string path = temp_file("zero.stl", binary_stl({}, 0));
    require_io_error([&] { read_model(path); }, path, "no facets");
}

TEST_CASE("read_model: a header claiming 4e9 facets is refused without allocating", "[io]")
{
    const std::string path = temp_file("huge.stl", binary_stl({unit_facet(0), unit_facet(1)}, 4000000000ll));
    require_io_error([&] { read_model(path); }, path, "claims 4000000000 facets");
}

TEST_CASE("read_model: binary garbage", "[io]")
{
    std::string garbage(5000, '\0');
    std::uint32_t x = 12345;
    for (auto& c : garbage)
    {
        x = x * 1664525u + 1013904223u;
        c = static_cast<char>(x >> 24);
    }
    SECTION("an absurd count (what random bytes nearly always give) is an IoError")
    {
        garbage[80] = garbage[81] = garbage[82] = garbage[83] = '\x7f';
        const std::string path = temp_file("garbage.stl", garbage);
        require_io_error([&] { read_model(path); }, path, "claims");
    }
    SECTION("a plausible count loads what decodes, with warnings")
    {
        garbage[80] = 5;
        garbage[81] = garbage[82] = garbage[83] = 0;
        const std::string path = temp_file("garbage2.stl", garbage);
        const TriangleSoup s = read_model(path);
        CHECK(s.source_facets == (5000 - 84) / 50);
        CHECK(has_warning(s.warnings, "claims 5 facets"));
        for (const Vec3& p : s.points)
            CHECK((std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z)));
    }
}

TEST_CASE("read_model: NaN/Inf coordinates drop their facets with a warning", "[io]")
{
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    Facet a = unit_facet(0), c = unit_facet(2);
    a[4] = nan;
    c[11] = -inf;
    SECTION("binary")
    {
        const std::string path = temp_file("nan.stl", binary_stl({a, unit_facet(1), c, unit_facet(3)}));
        const TriangleSoup s = read_model(path);
        REQUIRE(s.facet_count() == 2);
        CHECK(s.source_of(0) == 1);
        CHECK(s.source_of(1) == 3);
        CHECK(corner(s, 1, 0) == Vec3(3, 0, 0));
        CHECK(has_warning(s.warnings, "NaN/Inf coordinates dropped: 2"));
    }
    SECTION("binary, none left")
    {
        const std::string path = temp_file("allnan.stl", binary_stl({a, c}));
        require_io_error([&] { read_model(path); }, path, "no facets");
    }
    SECTION("ASCII")
    {
        const std::string path = temp_file("nan_ascii.stl",
                                           "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 nan 0\nvertex 1 0 0\n"
                                           "vertex 0 1 0\nendloop\nendfacet\nfacet normal 0 0 1\nouter loop\n"
                                           "vertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid s\n");
        const TriangleSoup s = read_model(path);
        REQUIRE(s.facet_count() == 1);
        CHECK(s.source_of(0) == 1);
        CHECK(corner(s, 0, 1) == Vec3(1, 0, 0));
        CHECK(has_warning(s.warnings, "NaN/Inf"));
    }
    SECTION("OBJ")
    {
        const std::string path = temp_file("nan.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv inf 0 0\nf 1 2 3\nf 1 2 4\n");
        const TriangleSoup s = read_model(path);
        CHECK(s.facet_count() == 1);
        CHECK(s.points.size() == 4);
        CHECK(has_warning(s.warnings, "NaN/Inf"));
    }
}

TEST_CASE("read_model: STL normal flips and zero normals are counted", "[io]")
{
    Facet flipped = unit_facet(1);
    flipped[2] = -1;
    Facet zero = unit_facet(2);
    zero[2] = 0;
    Facet degenerate_flipped = {0, 0, -1, 0, 0, 0, 0, 0, 0, 1, 1, 1}; // zero area: not a flip
    const std::string path = temp_file("normals.stl", binary_stl({unit_facet(0), flipped, zero, degenerate_flipped}));
    const TriangleSoup s = read_model(path);
    CHECK(s.normal_flips == 1);
    CHECK(s.normals_zero == 1);

    const std::string ascii = temp_file("normals_ascii.stl",
                                        "solid s\nfacet normal 0 0 -1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                                        "vertex 0 1 0\nendloop\nendfacet\nfacet normal 0 0 0\nouter loop\n"
                                        "vertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid s\n");
    const TriangleSoup t = read_model(ascii);
    CHECK(t.normal_flips == 1);
    CHECK(t.normals_zero == 1);
}

// ------------------------------------------------------------------------------------- ASCII STL

TEST_CASE("read_model: ASCII STL with several solids gives several parts", "[io]")
{
    const std::string text = std::string(tetra_ascii) + "solid second part\n facet normal 0 0 1\n  outer loop\n"
                                                        "   vertex 5 0 0\n   vertex 6 0 0\n   vertex 5 1 0\n"
                                                        "  endloop\n endfacet\nendsolid second part\n";
    const std::string path = temp_file("parts.stl", text);
    const TriangleSoup s = read_model(path);
    CHECK(s.format == "stl-ascii");
    REQUIRE(s.facet_count() == 3);
    CHECK(s.part_names == std::vector<std::string>{"tetra", "second part"});
    CHECK(s.part_of(0) == 0);
    CHECK(s.part_of(1) == 0);
    CHECK(s.part_of(2) == 1);
    CHECK(s.triangles.empty()); // 3 points per facet in order: still implicit
    CHECK(s.warnings.empty());

    const TriangleSoup multi = read_model(fixtures::corpus("trimesh/multibody.stl"));
    CHECK(multi.part_names == std::vector<std::string>{"bodyB", "bodyA"});
    const TriangleSoup mixed = read_model(fixtures::corpus("trimesh/two_objects_mixed_case_names.stl"));
    CHECK(mixed.part_names == std::vector<std::string>{"CubeExportedFromCAD", "TranslatedCubeExportedFromCAD"});
    CHECK(mixed.facet_count() == 24);
}

TEST_CASE("read_model: ASCII STL keywords are case-insensitive", "[io]")
{
    const std::string path =
        temp_file("upper.stl", "SOLID Up\r\n  FACET NORMAL 0 0 1\r\n    OUTER LOOP\r\n      VERTEX 0 0 0\r\n"
                               "      Vertex 1 0 0\r\n      vertex 0 1 0\r\n    ENDLOOP\r\n  EndFacet\r\nENDSOLID Up\r\n");
    const TriangleSoup s = read_model(path);
    CHECK(s.facet_count() == 1);
    CHECK(s.part_names == std::vector<std::string>{"Up"});
    CHECK(s.warnings.empty());
}

TEST_CASE("read_model: ASCII STL tolerates missing/NaN normals and a name mismatch, with warnings", "[io]")
{
    const TriangleSoup missing = read_model(fixtures::corpus("stl-models/broken/missingNormal.ascii.stl"));
    CHECK(missing.facet_count() == 4);
    CHECK(has_warning(missing.warnings, "without a complete normal"));
    const TriangleSoup nan = read_model(fixtures::corpus("stl-models/broken/notANumberNormal.ascii.stl"));
    CHECK(nan.facet_count() == 4);
    CHECK(nan.normal_flips == 0);
    const TriangleSoup mismatch = read_model(fixtures::corpus("stl-models/broken/solidNameMismatch.ascii.stl"));
    CHECK(mismatch.facet_count() == 4);
    CHECK(has_warning(mismatch.warnings, "endsolid name differs"));
}

TEST_CASE("read_model: ASCII STL loop with 4 vertices is fan-triangulated with a warning", "[io]")
{
    const TriangleSoup s = read_model(fixtures::corpus("stl-models/broken/quad.ascii.stl"));
    // meshstats regroups the 13 vertex records in threes (4 facets); we keep the quad's corners
    // together: 2 triangles from facet 0 plus 3 triangles.
    REQUIRE(s.facet_count() == 5);
    CHECK(s.points.size() == 13);
    CHECK(s.polygons_triangulated == 1);
    CHECK(s.source_facets == 4);
    CHECK(s.source_of(0) == 0);
    CHECK(s.source_of(1) == 0);
    CHECK(s.source_of(2) == 1);
    CHECK(s.corner(1, 0) == 0);
    CHECK(s.corner(1, 1) == 2);
    CHECK(s.corner(1, 2) == 3);
    CHECK(has_warning(s.warnings, "more than 3 vertices fan-triangulated"));
}

TEST_CASE("read_model: ASCII STL loop with fewer than 3 vertices is dropped with a warning", "[io]")
{
    const TriangleSoup s = read_model(fixtures::corpus("stl-models/broken/twoVertices.ascii.stl"));
    CHECK(s.facet_count() == 3);
    CHECK(s.source_of(0) == 1);
    CHECK(has_warning(s.warnings, "fewer than 3 vertices dropped"));
}

TEST_CASE("read_model: ASCII STL without endsolid at EOF loads with a warning", "[io]")
{
    const TriangleSoup s = read_model(fixtures::corpus("stl-models/broken/missingEndsolid.ascii.stl"));
    CHECK(s.facet_count() == 4);
    CHECK(has_warning(s.warnings, "missing 'endsolid'"));
}

TEST_CASE("read_model: unterminated ASCII solid", "[io]")
{
    SECTION("cut inside a facet: the complete facets load, with warnings")
    {
        const std::string full = tetra_ascii;
        const std::string text = full.substr(0, full.rfind("vertex 0 0 1") + 10); // ends "vertex 0 0"
        const std::string path = temp_file("cut.stl", text);
        const TriangleSoup s = read_model(path);
        CHECK(s.facet_count() == 1);
        CHECK(has_warning(s.warnings, "missing 'endsolid'"));
        CHECK(has_warning(s.warnings, "malformed vertex"));
    }
    SECTION("cut before any complete facet: IoError")
    {
        const std::string path = temp_file("cut0.stl", "solid s\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0");
        require_io_error([&] { read_model(path); }, path, "no facets");
    }
    SECTION("only a solid line")
    {
        const std::string path = temp_file("onlysolid.stl", "solid nothing\n");
        require_io_error([&] { read_model(path); }, path, "no facets");
    }
}

// -------------------------------------------------------------------------------- file problems

TEST_CASE("read_model: file-level problems are IoErrors naming the file", "[io]")
{
    const std::string dir = fixtures::temp_dir();
    SECTION("missing file")
    {
        const std::string path = dir + "/does_not_exist.stl";
        require_io_error([&] { read_model(path); }, path, "no such file");
    }
    SECTION("a directory")
    {
        const std::string path = dir + "/folder.stl";
        std::filesystem::create_directory(path);
        require_io_error([&] { read_model(path); }, path, "directory");
    }
    SECTION("an empty file")
    {
        const std::string path = temp_file("empty.obj", "");
        require_io_error([&] { read_model(path); }, path, "empty file");
        require_io_error([&] { read_model(fixtures::corpus("stl-models/broken/empty.stl")); }, "empty.stl", "empty");
    }
    SECTION("an unknown extension")
    {
        const std::string path = temp_file("model.xyz", "1 2 3\n");
        require_io_error([&] { read_model(path); }, path, "unknown file extension '.xyz'");
    }
    SECTION("from memory")
    {
        require_io_error([] { engine::read_model_from_memory("", "mem.stl"); }, "mem.stl", "empty");
        require_io_error([] { engine::read_model_from_memory("abc", "mem.foo"); }, "mem.foo", "unknown");
    }
}

// ------------------------------------------------------------------------------------------ gzip

TEST_CASE("read_model: gzip-compressed files", "[io]")
{
    const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n";
    SECTION("a .obj.gz reads like the .obj")
    {
        const std::string path = temp_file("m.obj.gz", gzip(obj));
        const TriangleSoup s = read_model(path);
        CHECK(s.format == "obj");
        CHECK(s.facet_count() == 2);
        CHECK(s.points.size() == 4);
    }
    SECTION("a binary .stl.gz, several gzip members")
    {
        const std::string bytes = binary_stl({unit_facet(0), unit_facet(1)});
        const std::string path = temp_file("m.stl.gz", gzip(bytes.substr(0, 100)) + gzip(bytes.substr(100)));
        const TriangleSoup s = read_model(path);
        CHECK(s.format == "stl-binary");
        CHECK(s.facet_count() == 2);
    }
    SECTION("a .gz that is not gzip")
    {
        const std::string path = temp_file("plain.obj.gz", obj);
        require_io_error([&] { read_model(path); }, path, "not gzip");
    }
    SECTION("a truncated .gz")
    {
        std::string big;
        for (int i = 0; i < 2000; ++i)
            big += "v " + std::to_string(i) + " 0.5 0.25\n";
        const std::string z = gzip(big + "f 1 2 3\n");
        const std::string path = temp_file("cut.obj.gz", z.substr(0, z.size() / 2));
        require_io_error([&] { read_model(path); }, path, "truncated gzip");
    }
    SECTION("a corrupt .gz")
    {
        std::string z = gzip(obj);
        for (std::size_t i = 12; i < z.size() - 8; ++i)
            z[i] = static_cast<char>(z[i] ^ 0x5a);
        const std::string path = temp_file("bad.obj.gz", z);
        require_io_error([&] { read_model(path); }, path, "gzip");
    }
    SECTION("decompressed size beyond the limit from max_elements")
    {
        const std::string path = temp_file("bomb.obj.gz", gzip(std::string(200000, ' ') + obj));
        engine::ReadOptions o;
        o.max_elements = 100; // cap = 25600 bytes
        require_io_error([&] { read_model(path, o); }, path, "decompressed data exceeds");
    }
}

// ------------------------------------------------------------------------------------------- OBJ

TEST_CASE("read_model: OBJ index forms, negative indices, groups and continuations", "[io]")
{
    const std::string text = "# test\n"
                             "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
                             "vt 0 0\nvn 0 0 1\n"
                             "o first\n"
                             "f 1 2 3\n"
                             "f 1/1 3/1 4/1\n"
                             "g side\n"
                             "f 1/1/1 2/1/1 \\\n 3/1/1 4/1/1\n" // a quad over two lines
                             "o second\n"
                             "v 0 0 1\n"
                             "f -5//1 -4//1 -1//1\n"
                             "o first\n"
                             "f 2 3 4\n"
                             "f 1 2 6\n"; // 6 is defined below (forward reference)
    const std::string path = temp_file("forms.obj", text + "v 0 0 2\n");
    const TriangleSoup s = read_model(path);
    CHECK(s.format == "obj");
    CHECK(s.points.size() == 6);
    REQUIRE(s.facet_count() == 7);
    CHECK(s.source_facets == 6);
    CHECK(s.polygons_triangulated == 1);
    CHECK(s.part_names == std::vector<std::string>{"first", "first/side", "second"});
    CHECK(tri(s, 0) == engine::Tri{0, 1, 2});
    CHECK(tri(s, 1) == engine::Tri{0, 2, 3});
    CHECK(tri(s, 2) == engine::Tri{0, 1, 2});
    CHECK(tri(s, 3) == engine::Tri{0, 2, 3});
    CHECK(s.source_of(3) == 2);
    CHECK(tri(s, 4) == engine::Tri{0, 1, 4});
    CHECK(s.part_of(4) == 2);
    CHECK(s.part_of(5) == 0);
    CHECK(tri(s, 6) == engine::Tri{0, 1, 5});
    CHECK(s.warnings.empty());

    const TriangleSoup joined = read_model(fixtures::corpus("trimesh/joined_tetrahedra.obj"));
    CHECK(joined.facet_count() == 8);
    CHECK(joined.points.size() == 5);
}

TEST_CASE("read_model: OBJ with an out-of-range index drops that face with a warning", "[io]")
{
    const std::string path = temp_file("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\nf 0 1 2\nf -7 1 2\n");
    const TriangleSoup s = read_model(path);
    CHECK(s.facet_count() == 1);
    CHECK(s.source_facets == 4);
    CHECK(has_warning(s.warnings, "out-of-range or invalid vertex index dropped: 3"));

    const std::string none = temp_file("range0.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n");
    require_io_error([&] { read_model(none); }, none, "no facets (polygons with an out-of-range");
}

TEST_CASE("read_model: max_elements bounds every reader", "[io]")
{
    engine::ReadOptions o;
    o.max_elements = 3;
    const std::string obj = temp_file("many.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n");
    require_io_error([&] { read_model(obj, o); }, obj, "max_elements");
    const std::string off = temp_file("many.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 1 2\n");
    require_io_error([&] { read_model(off, o); }, off, "max_elements");
    const std::string stl = temp_file("many.stl", binary_stl({unit_facet(0), unit_facet(1), unit_facet(2), unit_facet(3)}));
    require_io_error([&] { read_model(stl, o); }, stl, "max_elements");
}

// ------------------------------------------------------------------------------------------- OFF

TEST_CASE("read_model: OFF with COFF/NOFF headers, comments and colours", "[io]")
{
    SECTION("COFF, colours after vertices and faces, a polygon")
    {
        const std::string path = temp_file("c.off", "COFF\n# comment\n5 2 0\n"
                                                    "0 0 0 255 0 0 255\n1 0 0 0 255 0 255\n1 1 0 1 1 1 1\n"
                                                    "0 1 0 1 1 1 1 # trailing comment\n0 0 1 1 1 1 1\n"
                                                    "4 0 1 2 3 0.5 0.5 0.5\n3 0 1 4\n");
        const TriangleSoup s = read_model(path);
        CHECK(s.format == "off");
        CHECK(s.points.size() == 5);
        CHECK(s.facet_count() == 3);
        CHECK(s.polygons_triangulated == 1);
        CHECK(tri(s, 2) == engine::Tri{0, 1, 4});
        CHECK(s.warnings.empty());
    }
    SECTION("NOFF with counts on the header line and a face over two lines")
    {
        const std::string path = temp_file("n.off", "NOFF 3 1 0\n0 0 0 0 0 1\n1 0 0 0 0 1\n0 1 0 0 0 1\n3 0\n 1 2\n");
        const TriangleSoup s = read_model(path);
        CHECK(s.facet_count() == 1);
        CHECK(tri(s, 0) == engine::Tri{0, 1, 2});
    }
    SECTION("fewer vertices than declared is an IoError")
    {
        const std::string path = temp_file("short.off", "OFF\n4 1 0\n0 0 0\n1 0 0\n");
        require_io_error([&] { read_model(path); }, path, "declares 4 vertices");
    }
    SECTION("fewer faces than declared loads with a warning")
    {
        const std::string path = temp_file("shortf.off", "OFF\n3 5 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
        const TriangleSoup s = read_model(path);
        CHECK(s.facet_count() == 1);
        CHECK(has_warning(s.warnings, "declares 5 faces"));
    }
    SECTION("an out-of-range index drops the face")
    {
        const std::string path = temp_file("range.off", "OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 3\n");
        const TriangleSoup s = read_model(path);
        CHECK(s.facet_count() == 1);
        CHECK(has_warning(s.warnings, "out-of-range"));
    }
    SECTION("not an OFF file")
    {
        const std::string path = temp_file("no.off", "hello\n");
        require_io_error([&] { read_model(path); }, path, "not an OFF file");
    }
}

// ------------------------------------------------------------------------------------------- PLY

namespace {

std::string ply_header(const std::string& format, const std::string& elements)
{
    return "ply\nformat " + format + " 1.0\ncomment test\n" + elements + "end_header\n";
}

template <class T>
std::string be_bytes(T v)
{
    std::string s = raw_bytes(v);
    return std::string(s.rbegin(), s.rend());
}

} // namespace

TEST_CASE("read_model: PLY ascii with extra properties and polygons", "[io]")
{
    const std::string path = temp_file(
        "a.ply", ply_header("ascii", "element vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
                                     "property uchar red\nproperty list uchar float extra\n"
                                     "element face 2\nproperty uchar flags\nproperty list uchar int vertex_indices\n"
                                     "element edge 1\nproperty int vertex1\nproperty int vertex2\n") +
                     "0 0 0 255 2 0.5 0.5\n1 0 0 255 0\n1 1 0 255 1 7\n0 1 0 255 0\n"
                     "9 4 0 1 2 3\n9 3 0 1 3\n0 1\n");
    const TriangleSoup s = read_model(path);
    CHECK(s.format == "ply-ascii");
    CHECK(s.points.size() == 4);
    REQUIRE(s.facet_count() == 3);
    CHECK(s.polygons_triangulated == 1);
    CHECK(s.points[2] == Vec3(1, 1, 0));
    CHECK(tri(s, 2) == engine::Tri{0, 1, 3});
    CHECK(s.warnings.empty());

    const TriangleSoup suzanne = read_model(fixtures::corpus("trimesh/suzanne.ply"));
    CHECK(suzanne.facet_count() == 968);
    CHECK(suzanne.polygons_triangulated == 468);
}

TEST_CASE("read_model: PLY binary little and big endian with any types", "[io]")
{
    const std::string elements = "element vertex 4\nproperty double x\nproperty short tag\nproperty double y\n"
                                 "property double z\nelement material 1\nproperty float shine\n"
                                 "element face 2\nproperty list ushort uint vertex_index\nproperty float q\n";
    auto body = [](bool big) {
        auto d = [&](double v) { return big ? be_bytes(v) : raw_bytes(v); };
        auto s16 = [&](std::int16_t v) { return big ? be_bytes(v) : raw_bytes(v); };
        auto u16 = [&](std::uint16_t v) { return big ? be_bytes(v) : raw_bytes(v); };
        auto u32 = [&](std::uint32_t v) { return big ? be_bytes(v) : raw_bytes(v); };
        auto f32 = [&](float v) { return big ? be_bytes(v) : raw_bytes(v); };
        std::string b;
        const double pts[4][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0.1}, {0, 1, 0}};
        for (const auto& p : pts)
            b += d(p[0]) + s16(-1) + d(p[1]) + d(p[2]);
        b += f32(0.5f);
        b += u16(4) + u32(0) + u32(1) + u32(2) + u32(3) + f32(1.0f);
        b += u16(3) + u32(2) + u32(3) + u32(0) + f32(1.0f);
        return b;
    };
    for (const bool big : {false, true})
    {
        const std::string fmt = big ? "binary_big_endian" : "binary_little_endian";
        const std::string path = temp_file("b.ply", ply_header(fmt, elements) + body(big));
        const TriangleSoup s = read_model(path);
        INFO(fmt);
        CHECK(s.format == "ply-" + fmt);
        REQUIRE(s.points.size() == 4);
        CHECK(s.points[2] == Vec3(1, 1, 0.1));
        REQUIRE(s.facet_count() == 3);
        CHECK(tri(s, 2) == engine::Tri{2, 3, 0});
        CHECK(s.source_of(2) == 1);
        CHECK(s.warnings.empty());
    }
    const TriangleSoup planar = read_model(fixtures::corpus("pymeshfix/planar_mesh.ply"));
    CHECK(planar.facet_count() == 2553);
    CHECK(planar.points.size() == 1403);
}

TEST_CASE("read_model: PLY binary vertex element with a list property", "[io]")
{
    std::string b;
    const float pts[3][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0.5f}};
    for (int i = 0; i < 3; ++i)
    {
        b += std::string(1, static_cast<char>(i)); // list length i
        for (int k = 0; k < i; ++k)
            b += raw_bytes(7.0f);
        for (float c : pts[i])
            b += raw_bytes(c);
    }
    b += std::string(1, '\3') + raw_bytes(std::int32_t{0}) + raw_bytes(std::int32_t{1}) + raw_bytes(std::int32_t{2});
    const std::string path = temp_file(
        "vlist.ply", ply_header("binary_little_endian", "element vertex 3\nproperty list uchar float extra\n"
                                                        "property float x\nproperty float y\nproperty float z\n"
                                                        "element face 1\nproperty list uchar int vertex_indices\n") +
                         b);
    const TriangleSoup s = read_model(path);
    REQUIRE(s.points.size() == 3);
    CHECK(s.points[2] == Vec3(0, 1, 0.5));
    CHECK(s.facet_count() == 1);
    CHECK(s.warnings.empty());
}

TEST_CASE("read_model: PLY tristrips", "[io]")
{
    const std::string path = temp_file(
        "strip.ply", ply_header("ascii", "element vertex 5\nproperty float x\nproperty float y\nproperty float z\n"
                                         "element tristrips 1\nproperty list int int vertex_indices\n") +
                         "0 0 0\n1 0 0\n0 1 0\n1 1 0\n2 1 0\n8 0 1 2 3 -1 1 3 4\n");
    const TriangleSoup s = read_model(path);
    CHECK(s.format == "ply-ascii-tristrips");
    REQUIRE(s.facet_count() == 3);
    CHECK(tri(s, 0) == engine::Tri{0, 1, 2});
    CHECK(tri(s, 1) == engine::Tri{2, 1, 3});
    CHECK(tri(s, 2) == engine::Tri{1, 3, 4});
}

TEST_CASE("read_model: PLY header that lies about its counts", "[io]")
{
    const std::string vertex3 = "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n";
    SECTION("more vertices than the data holds (binary): IoError")
    {
        std::string b;
        for (int i = 0; i < 3 * 3; ++i)
            b += raw_bytes(static_cast<float>(i));
        const std::string path = temp_file(
            "lie_v.ply", ply_header("binary_little_endian",
                                    "element vertex 1000000\nproperty float x\nproperty float y\nproperty float z\n"
                                    "element face 1\nproperty list uchar int vertex_indices\n") + b);
        require_io_error([&] { read_model(path); }, path, "declares 1000000 vertices");
    }
    SECTION("more vertices than the data holds (ascii): IoError")
    {
        const std::string path = temp_file(
            "lie_va.ply", ply_header("ascii", "element vertex 9\nproperty float x\nproperty float y\nproperty float z\n"
                                              "element face 1\nproperty list uchar int vertex_indices\n") +
                              "0 0 0\n1 0 0\n0 1 0\n");
        require_io_error([&] { read_model(path); }, path, "declares 9 vertices");
    }
    SECTION("more faces than the data holds: loads with a warning")
    {
        std::string b;
        const float pts[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
        for (float x : pts)
            b += raw_bytes(x);
        b += std::string(1, '\3') + raw_bytes(std::int32_t{0}) + raw_bytes(std::int32_t{1}) + raw_bytes(std::int32_t{2});
        b += std::string(1, '\3') + raw_bytes(std::int32_t{0}); // cut inside the second face
        const std::string path = temp_file(
            "lie_f.ply",
            ply_header("binary_little_endian", vertex3 + "element face 50\nproperty list uchar int vertex_indices\n") + b);
        const TriangleSoup s = read_model(path);
        CHECK(s.facet_count() == 1);
        CHECK(has_warning(s.warnings, "declares 50 face records"));
    }
    SECTION("fewer records than the data holds: loads with a warning")
    {
        const std::string path = temp_file(
            "lie_less.ply", ply_header("ascii", vertex3 + "element face 1\nproperty list uchar int vertex_indices\n") +
                                "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 2 1 0\n");
        const TriangleSoup s = read_model(path);
        CHECK(s.facet_count() == 1);
        CHECK(has_warning(s.warnings, "data after the last PLY element"));
    }
    SECTION("a count beyond max_elements is refused before reading")
    {
        const std::string path = temp_file(
            "lie_huge.ply", ply_header("binary_little_endian", "element vertex 4000000000\nproperty float x\n"
                                                               "property float y\nproperty float z\n"));
        require_io_error([&] { read_model(path); }, path, "claims 4000000000 vertex records");
    }
    SECTION("an out-of-range index drops the face")
    {
        const std::string path = temp_file(
            "range.ply", ply_header("ascii", vertex3 + "element face 2\nproperty list uchar int vertex_indices\n") +
                             "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n3 0 1 3\n");
        const TriangleSoup s = read_model(path);
        CHECK(s.facet_count() == 1);
        CHECK(has_warning(s.warnings, "out-of-range"));
    }
    SECTION("no end_header")
    {
        const std::string path = temp_file("noend.ply", "ply\nformat ascii 1.0\n" + vertex3);
        require_io_error([&] { read_model(path); }, path, "end_header");
    }
}

// ------------------------------------------------------------------------------------------- DXF

namespace {
std::string dxf_face(const std::string& layer, const std::vector<std::pair<int, double>>& groups)
{
    std::string s = "  0\n3DFACE\n  8\n" + layer + "\n";
    for (const auto& [code, v] : groups)
        s += std::to_string(code) + "\n" + std::to_string(v) + "\n";
    return s;
}
std::vector<std::pair<int, double>> corners4(double x, bool quad)
{
    return {{10, x}, {20, 0}, {30, 0}, {11, x + 1}, {21, 0}, {31, 0},
            {12, x + 1}, {22, 1}, {32, 0}, {13, quad ? x : x + 1}, {23, 1}, {33, 0}};
}
} // namespace

TEST_CASE("read_model: DXF 3DFACE triangles, quads and layers", "[io]")
{
    const std::string text = "  0\nSECTION\n  2\nENTITIES\n" + dxf_face("walls", corners4(0, false)) +
                             dxf_face("roof", corners4(5, true)) + dxf_face("walls", corners4(9, true)) +
                             "  0\nLINE\n  8\nwalls\n 10\n0\n 20\n0\n 30\n0\n  0\nENDSEC\n  0\nEOF\n";
    const std::string path = temp_file("house.dxf", text);
    const TriangleSoup s = read_model(path);
    CHECK(s.format == "dxf");
    CHECK(s.source_facets == 3);
    REQUIRE(s.facet_count() == 5);
    CHECK(s.points.size() == 3 + 4 + 4);
    CHECK(s.polygons_triangulated == 2);
    CHECK(s.part_names == std::vector<std::string>{"walls", "roof"});
    CHECK(s.part_of(0) == 0);
    CHECK(s.part_of(1) == 1);
    CHECK(s.part_of(2) == 1);
    CHECK(s.part_of(3) == 0);
    CHECK(tri(s, 2) == engine::Tri{3, 5, 6});
    CHECK(s.source_of(4) == 2);
    CHECK(corner(s, 1, 2) == Vec3(6, 1, 0));
    CHECK(s.warnings.empty());
}

TEST_CASE("read_model: DXF with missing groups", "[io]")
{
    auto missing = corners4(0, false);
    missing.erase(missing.begin() + 2); // no 30
    SECTION("a face with a missing group is skipped with a warning")
    {
        const std::string path =
            temp_file("miss.dxf", dxf_face("0", missing) + dxf_face("0", corners4(3, false)) + "  0\nEOF\n");
        const TriangleSoup s = read_model(path);
        CHECK(s.facet_count() == 1);
        CHECK(s.source_of(0) == 1);
        CHECK(has_warning(s.warnings, "missing coordinate groups skipped"));
    }
    SECTION("no usable face left: IoError")
    {
        const std::string path = temp_file("miss0.dxf", dxf_face("0", missing) + "  0\nEOF\n");
        require_io_error([&] { read_model(path); }, path, "missing coordinate groups");
    }
    SECTION("no 3DFACE at all: IoError")
    {
        const std::string path = temp_file("none.dxf", "  0\nSECTION\n  2\nENTITIES\n  0\nPOLYLINE\n  0\nENDSEC\n  0\nEOF\n");
        require_io_error([&] { read_model(path); }, path, "no 3DFACE");
    }
    SECTION("a group code that is not a number: IoError")
    {
        const std::string path = temp_file("text.dxf", "hello world\nthis is not dxf\n");
        require_io_error([&] { read_model(path); }, path, "group code expected");
    }
    SECTION("a file cut after a group code loads what was complete, with warnings")
    {
        const std::string path = temp_file("cut.dxf", dxf_face("0", corners4(0, false)) + "  0\n");
        const TriangleSoup s = read_model(path);
        CHECK(s.facet_count() == 1);
        CHECK(has_warning(s.warnings, "truncated"));
    }
}

// ------------------------------------------------------------------------------------------- 3MF

namespace {
const char* model_xml =
    R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- a comment with <tags> -->
<model unit="millimeter" xmlns="http://schemas.microsoft.com/3dmanufacturing/core/2015/02" xmlns:p="urn:p">
 <resources>
  <object id="1" name="tri" type="model">
   <mesh>
    <vertices>
     <vertex x="0" y="0" z="0"/><vertex x="1" y="0" z="0" /><vertex x='0' y='1' z='0'></vertex>
    </vertices>
    <triangles><triangle v1="0" v2="1" v3="2"/></triangles>
   </mesh>
  </object>
  <object id="2" name="group &amp; co">
   <components>
    <component objectid="1" transform="1 0 0 0 1 0 0 0 1 10 0 0"/>
    <component objectid="1" transform="0 1 0 -1 0 0 0 0 1 0 0 0"/>
   </components>
  </object>
 </resources>
 <build>
  <item objectid="1" partnumber="plain"/>
  <item objectid="2" transform="1 0 0 0 1 0 0 0 1 0 0 5"/>
 </build>
</model>)";
} // namespace

TEST_CASE("read_model: 3MF objects, components and build transforms", "[io]")
{
    for (const bool deflate : {true, false})
    {
        const std::string path = temp_file("m.3mf", zip({{"[Content_Types].xml", "<Types/>", deflate},
                                                          {"3D/3dmodel.model", model_xml, deflate}}));
        const TriangleSoup s = read_model(path);
        CHECK(s.format == "3mf");
        REQUIRE(s.facet_count() == 3);
        CHECK(s.points.size() == 9);
        CHECK(s.part_names == std::vector<std::string>{"plain", "group & co"});
        CHECK(s.part_of(0) == 0);
        CHECK(s.part_of(2) == 1);
        CHECK(s.source_of(2) == 0); // every instance points back to the one triangle in the file
        CHECK(corner(s, 1, 1) == Vec3(11, 0, 5));
        // Row-vector convention: (1,0,0) * [[0 1 0][-1 0 0][0 0 1]] = (0,1,0).
        CHECK(corner(s, 2, 1) == Vec3(0, 1, 5));
        CHECK(s.warnings.empty());
    }
}

TEST_CASE("read_model: corpus 3MF files match meshstats", "[io]")
{
    const TriangleSoup f = read_model(fixtures::corpus("trimesh/featuretype.3MF"));
    CHECK(f.facet_count() == 2208);
    CHECK(f.points.size() == 1092);
    const TriangleSoup p = read_model(fixtures::corpus("trimesh/pyramids.3mf"));
    CHECK(p.facet_count() == 3276);
    CHECK(p.points.size() == 1665);
    CHECK(p.part_count() == 9);
}

TEST_CASE("read_model: broken 3MF archives are IoErrors", "[io]")
{
    const std::string good = zip({{"3D/3dmodel.model", model_xml, true}});
    SECTION("truncated")
    {
        const std::string path = temp_file("cut.3mf", good.substr(0, good.size() / 2));
        require_io_error([&] { read_model(path); }, path, "end-of-central-directory");
    }
    SECTION("corrupt entry data")
    {
        std::string bad = good;
        for (std::size_t i = 50; i < 60; ++i) // inside the deflate data (header 30 + name 16)
            bad[i] = static_cast<char>(bad[i] ^ 0x55);
        const std::string path = temp_file("crc.3mf", bad);
        require_io_error([&] { read_model(path); }, path, "3dmodel.model");
    }
    SECTION("no model part")
    {
        const std::string path = temp_file("empty.3mf", zip({{"readme.txt", "hi", false}}));
        require_io_error([&] { read_model(path); }, path, "no 3D model part");
    }
    SECTION("malformed XML")
    {
        const std::string path =
            temp_file("xml.3mf", zip({{"3D/3dmodel.model", "<model><object id=\"1\"><vertex x=\"1></model>", false}}));
        require_io_error([&] { read_model(path); }, path, "malformed XML");
    }
    SECTION("not a zip at all")
    {
        const std::string path = temp_file("text.3mf", std::string(100, 'a'));
        require_io_error([&] { read_model(path); }, path, "not a 3MF");
    }
}

// ------------------------------------------------------------------------------- progress, memory

TEST_CASE("read_model: a stop request throws Cancelled", "[io]")
{
    AlwaysStop stop;
    const std::string stl = temp_file("c.stl", binary_stl({unit_facet(0)}));
    CHECK_THROWS_AS(read_model(stl, {}, stop), engine::Cancelled);
    const std::string ascii = temp_file("c_ascii.stl", tetra_ascii);
    CHECK_THROWS_AS(read_model(ascii, {}, stop), engine::Cancelled);
    const std::string obj = temp_file("c.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    CHECK_THROWS_AS(read_model(obj, {}, stop), engine::Cancelled);
    CHECK_THROWS_AS(engine::read_model_from_memory(binary_stl({unit_facet(0)}), "m.stl", {}, stop), engine::Cancelled);
}

TEST_CASE("read_model: progress advances while reading", "[io]")
{
    std::vector<Facet> facets;
    for (int i = 0; i < 70000; ++i)
        facets.push_back(unit_facet(static_cast<float>(i)));
    const std::string path = temp_file("progress.stl", binary_stl(facets));
    engine::AtomicProgress progress;
    const TriangleSoup s = read_model(path, {}, progress);
    CHECK(s.facet_count() == 70000);
    CHECK(progress.phase_name() == "read");
    CHECK(progress.done() > 0);
}

TEST_CASE("read_model_from_memory reads like read_model", "[io]")
{
    const std::string bytes = binary_stl({unit_facet(0), unit_facet(1)}, 5);
    const TriangleSoup a = engine::read_model_from_memory(bytes, "x.stl");
    const TriangleSoup b = read_model(temp_file("x.stl", bytes));
    CHECK(a.points == b.points);
    CHECK(a.warnings == b.warnings);
    const TriangleSoup c = engine::read_model_from_memory(tetra_ascii, "t.stl");
    CHECK(c.facet_count() == 2);
    const TriangleSoup d = engine::read_model_from_memory(gzip(tetra_ascii), "t.stl.gz");
    CHECK(d.facet_count() == 2);
    engine::ReadOptions forced;
    forced.format = engine::FileFormat::Obj;
    CHECK(engine::read_model_from_memory("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "noext", forced).facet_count() == 1);
}

TEST_CASE("format_from_extension", "[io]")
{
    using engine::FileFormat;
    CHECK(engine::format_from_extension("a/b.STL") == FileFormat::Stl);
    CHECK(engine::format_from_extension("b.obj.gz") == FileFormat::Obj);
    CHECK(engine::format_from_extension("b.Off") == FileFormat::Off);
    CHECK(engine::format_from_extension("b.ply") == FileFormat::Ply);
    CHECK(engine::format_from_extension("b.dxf") == FileFormat::Dxf);
    CHECK(engine::format_from_extension("b.3MF") == FileFormat::ThreeMf);
    CHECK(engine::format_from_extension("b.gz") == FileFormat::Auto);
    CHECK(engine::format_from_extension("dir.stl/file") == FileFormat::Auto);
}

// ------------------------------------------------------------------------------------- corpus

TEST_CASE("read_model: every corpus file matches MANIFEST.json", "[io][corpus]")
{
    std::ifstream in(fixtures::corpus("MANIFEST.json"));
    REQUIRE(in);
    const nlohmann::json manifest = nlohmann::json::parse(in);
    REQUIRE(manifest.size() == 211);
    std::size_t checked = 0;
    for (const auto& entry : manifest)
    {
        const std::string file = entry.at("file");
        const auto& stats = entry.at("stats");
        const std::string path = fixtures::corpus(file);
        INFO(file);
        const bool broken = file.rfind("stl-models/broken/", 0) == 0;
        TriangleSoup s;
        try
        {
            s = read_model(path);
        }
        catch (const engine::IoError& e)
        {
            // Only the deliberately broken files may be refused (empty.stl is 0 bytes).
            CHECK(broken);
            CHECK(std::string(e.what()).find(file) != std::string::npos);
            continue;
        }
        CHECK(s.part_count() >= 1);
        bool indices_ok = true;
        for (std::size_t f = 0; f < s.facet_count(); ++f)
            for (int c = 0; c < 3; ++c)
                indices_ok = indices_ok && s.corner(f, c) < s.points.size();
        CHECK(indices_ok);
        // stl-models/broken/* are not compared: there meshstats regroups the vertex records in
        // threes whatever the facet loops say (fourVertices, quad: 4 facets; we fan the 4-vertex
        // loop, 5 facets; twoVertices: we drop the 2-vertex loop instead of mixing it into the
        // next facets), and it has no normal statistics once one normal is missing.
        if (broken)
            continue;
        // No exceptions needed: on every other file meshstats and we read the same soup.
        CHECK(s.facet_count() == stats.at("facets").get<std::size_t>());
        CHECK(s.points.size() == stats.at("verts_file").get<std::size_t>());
        CHECK(s.format == stats.at("format").get<std::string>());
        CHECK(s.polygons_triangulated == stats.at("polygons_triangulated").get<std::uint64_t>());
        if (stats.contains("normal_flips") && !stats.at("normal_flips").is_null())
        {
            CHECK(s.normal_flips == stats.at("normal_flips").get<std::uint64_t>());
            CHECK(s.normals_zero == stats.at("normals_zero").get<std::uint64_t>());
        }
        ++checked;
    }
    CHECK(checked == 211 - 14);
}

// ------------------------------------------------------------------------------------ fuzzing

TEST_CASE("read_model_from_memory: mutated inputs load or throw IoError, never crash", "[io]")
{
    const std::string ply_bin =
        ply_header("binary_little_endian", "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                                           "element face 1\nproperty list uchar int vertex_indices\n") +
        raw_bytes(0.0f) + raw_bytes(0.0f) + raw_bytes(0.0f) + raw_bytes(1.0f) + raw_bytes(0.0f) + raw_bytes(0.0f) +
        raw_bytes(0.0f) + raw_bytes(1.0f) + raw_bytes(0.0f) + std::string(1, '\3') + raw_bytes(std::int32_t{0}) +
        raw_bytes(std::int32_t{1}) + raw_bytes(std::int32_t{2});
    const std::vector<std::pair<std::string, std::string>> seeds = {
        {"f.stl", binary_stl({unit_facet(0), unit_facet(1), unit_facet(2)})},
        {"f.stl", tetra_ascii},
        {"f.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\ng a\nf 1/1 2/2 3/3 4\nf -1 -2 -3\n"},
        {"f.off", "COFF\n4 2 0\n0 0 0 1 1 1 1\n1 0 0\n0 1 0\n1 1 0\n4 0 1 3 2\n3 0 1 2 1 1 1\n"},
        {"f.ply", ply_header("ascii", "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                                      "element face 1\nproperty list uchar int vertex_indices\n") +
                      "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"},
        {"f.ply", ply_bin},
        {"f.dxf", dxf_face("a", corners4(0, true)) + dxf_face("b", corners4(2, false)) + "  0\nEOF\n"},
        {"f.3mf", zip({{"3D/3dmodel.model", model_xml, true}})},
        {"f.3mf", zip({{"3D/3dmodel.model", model_xml, false}})},
        {"f.obj.gz", gzip("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")},
    };
    const char* seed_env = std::getenv("SURFMEND_FUZZ_SEED");
    std::uint32_t rng = seed_env ? static_cast<std::uint32_t>(std::strtoul(seed_env, nullptr, 10)) : 987654321u;
    auto next = [&rng](std::uint32_t n) {
        rng = rng * 1664525u + 1013904223u;
        return n == 0 ? 0u : (rng >> 8) % n;
    };
    // SURFMEND_FUZZ_ITERATIONS=100000 SURFMEND_FUZZ_SEED=7 for a longer hunt (under the sanitizers).
    const char* env = std::getenv("SURFMEND_FUZZ_ITERATIONS");
    const int iterations = env ? std::atoi(env) : 400;
    std::size_t loaded = 0, refused = 0;
    for (const auto& [name, seed] : seeds)
    {
        for (int i = 0; i < iterations; ++i)
        {
            std::string b = seed;
            const int edits = 1 + static_cast<int>(next(4));
            for (int e = 0; e < edits && !b.empty(); ++e)
            {
                const auto at = next(static_cast<std::uint32_t>(b.size()));
                switch (next(5))
                {
                case 0:
                    b[at] = static_cast<char>(next(256));
                    break;
                case 1:
                    b.resize(at);
                    break;
                case 2:
                    b.insert(at, std::string(1 + next(8), static_cast<char>(next(256))));
                    break;
                case 3:
                    b.erase(at, 1 + next(8));
                    break;
                default:
                    b[at] = "0123456789 -+.e\n/#"[next(19)];
                    break;
                }
            }
            try
            {
                const TriangleSoup s = engine::read_model_from_memory(b, name);
                bool ok = s.facet_count() > 0 && !s.part_names.empty();
                for (std::size_t f = 0; f < s.facet_count(); ++f)
                    for (int c = 0; c < 3; ++c)
                        ok = ok && s.corner(f, c) < s.points.size() && is_finite(s.points[s.corner(f, c)]) &&
                             s.part_of(f) < s.part_count();
                INFO(name << " mutation " << i);
                REQUIRE(ok);
                ++loaded;
            }
            catch (const engine::IoError& e)
            {
                REQUIRE(std::string(e.what()).rfind(name + ": ", 0) == 0);
                ++refused;
            }
        }
    }
    CHECK(loaded > 0);
    CHECK(refused > 0);
}

// ---------------------------------------------------------------------------------- benchmark

TEST_CASE("read_model: binary STL throughput (2 M facets)", "[.bench]")
{
    const std::size_t n = 2'000'000;
    const std::string path = fixtures::temp_dir() + "/big.stl";
    {
        // Streamed, so the generator does not inflate the reader's peak memory.
        std::ofstream out(path, std::ios::binary);
        std::string head(80, ' ');
        out.write(head.data(), 80);
        const std::string count = le32(static_cast<std::uint32_t>(n));
        out.write(count.data(), 4);
        std::string rec(50, '\0');
        for (std::size_t i = 0; i < n; ++i)
        {
            Facet f = unit_facet(static_cast<float>(i % 1000));
            f[4] = static_cast<float>(i / 1000);
            std::memcpy(rec.data(), f.data(), 48);
            out.write(rec.data(), 50);
        }
    }
    rusage before{};
    getrusage(RUSAGE_SELF, &before);
    const auto t0 = std::chrono::steady_clock::now();
    const TriangleSoup s = read_model(path);
    const auto t1 = std::chrono::steady_clock::now();
    rusage after{};
    getrusage(RUSAGE_SELF, &after);
    REQUIRE(s.facet_count() == n);
    auto cpu = [](const rusage& r) {
        return double(r.ru_utime.tv_sec + r.ru_stime.tv_sec) + 1e-6 * double(r.ru_utime.tv_usec + r.ru_stime.tv_usec);
    };
    const double seconds = std::chrono::duration<double>(t1 - t0).count();
    const double cpu_seconds = cpu(after) - cpu(before);
    WARN("binary STL: " << n << " facets in " << seconds << " s wall (" << n / seconds / 1e6 << " M facets/s), "
                        << cpu_seconds << " s CPU (" << n / cpu_seconds / 1e6
                        << " M facets/s); peak RSS grew by " << (after.ru_maxrss - before.ru_maxrss) * 1024.0 / n
                        << " bytes/facet");
    // CPU time, not wall time: the machine is shared, and the target is per core.
    CHECK(n / cpu_seconds > 5e6);
}
