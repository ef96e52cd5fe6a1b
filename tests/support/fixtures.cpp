#include "fixtures.h"

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

namespace fs = std::filesystem;

namespace fixtures {

std::string corpus(const std::string& relative)
{
    return std::string(SURFMEND_SHARED_DIR) + "/data/models/" + relative;
}

std::string test_data(const std::string& relative)
{
    return std::string(SURFMEND_TEST_DATA_DIR) + "/" + relative;
}

namespace {
struct TempRoot
{
    fs::path path;
    TempRoot()
    {
        path = fs::temp_directory_path() / ("surfmend-test-" + std::to_string(::getpid()));
        fs::create_directories(path);
    }
    ~TempRoot()
    {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
};
} // namespace

std::string temp_dir()
{
    static TempRoot root;
    static std::atomic<int> counter{0};
    const fs::path dir = root.path / std::to_string(counter++);
    fs::create_directories(dir);
    return dir.string();
}

void write_file(const std::string& path, const std::string& bytes)
{
    std::ofstream out(path, std::ios::binary);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!out)
        throw std::runtime_error("cannot write " + path);
}

std::string read_file(const std::string& path)
{
    std::ifstream in(path, std::ios::binary);
    if (!in)
        throw std::runtime_error("cannot read " + path);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

engine::IndexedSoup cube_surface(engine::Vec3 o, double s)
{
    engine::IndexedSoup m;
    for (int i = 0; i < 8; ++i)
        m.positions.push_back(o + s * engine::Vec3(i & 1, (i >> 1) & 1, (i >> 2) & 1));
    // Outward (counter-clockwise seen from outside) triangles.
    m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                   {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
    m.part_names = {"cube"};
    return m;
}

engine::TriangleSoup to_soup(const engine::IndexedSoup& surface)
{
    engine::TriangleSoup soup;
    for (const auto& t : surface.triangles)
        for (int c = 0; c < 3; ++c)
            soup.points.push_back(surface.positions[t[static_cast<std::size_t>(c)]]);
    soup.part_names = surface.part_names.empty() ? std::vector<std::string>{"part"} : surface.part_names;
    if (!surface.part.empty())
        soup.part = surface.part;
    soup.format = "generated";
    soup.source_facets = surface.triangles.size();
    return soup;
}

engine::TriangleSoup cube_soup(engine::Vec3 offset, double size)
{
    return to_soup(cube_surface(offset, size));
}

} // namespace fixtures

namespace fixtures {

engine::TriangleSoup read_stl(const std::string& path)
{
    const std::string bytes = read_file(path);
    engine::TriangleSoup soup;
    soup.part_names = {"stl"};
    bool binary = false;
    std::uint32_t n = 0;
    if (bytes.size() >= 84) {
        std::memcpy(&n, bytes.data() + 80, 4);
        binary = bytes.size() == 84 + 50ull * n;
    }
    if (binary) {
        soup.format = "stl-binary";
        soup.points.reserve(3ull * n);
        for (std::uint32_t f = 0; f < n; ++f) {
            const char* rec = bytes.data() + 84 + 50ull * f + 12;
            for (int c = 0; c < 3; ++c) {
                float xyz[3];
                std::memcpy(xyz, rec + 12 * c, 12);
                soup.points.push_back({xyz[0], xyz[1], xyz[2]});
            }
        }
    } else {
        soup.format = "stl-ascii";
        std::istringstream in(bytes);
        std::string word;
        while (in >> word)
            if (word == "vertex") {
                double x, y, z;
                in >> x >> y >> z;
                soup.points.push_back({x, y, z});
            }
        soup.points.resize(soup.points.size() / 3 * 3);
    }
    soup.source_facets = soup.points.size() / 3;
    if (soup.points.empty())
        throw std::runtime_error(path + ": no facets");
    return soup;
}

void write_stl(const engine::IndexedSoup& s, const std::string& path, bool ascii)
{
    if (ascii) {
        std::string out = "solid surfmend\n";
        char buf[256];
        for (const auto& t : s.triangles) {
            const engine::Vec3 nn = glm::normalize(glm::cross(s.positions[t[1]] - s.positions[t[0]],
                                                              s.positions[t[2]] - s.positions[t[0]]));
            std::snprintf(buf, sizeof buf, "facet normal %.9g %.9g %.9g\nouter loop\n",
                          std::isfinite(nn.x) ? nn.x : 0.0, std::isfinite(nn.y) ? nn.y : 0.0,
                          std::isfinite(nn.z) ? nn.z : 0.0);
            out += buf;
            for (const auto v : t) {
                const auto& p = s.positions[v];
                std::snprintf(buf, sizeof buf, "vertex %.17g %.17g %.17g\n", p.x, p.y, p.z);
                out += buf;
            }
            out += "endloop\nendfacet\n";
        }
        out += "endsolid surfmend\n";
        write_file(path, out);
        return;
    }
    std::string out(84, '\0');
    const std::string header = "surfmend repair test output";
    std::memcpy(out.data(), header.data(), header.size());
    const auto n = static_cast<std::uint32_t>(s.triangles.size());
    std::memcpy(out.data() + 80, &n, 4);
    out.reserve(84 + 50ull * n);
    for (const auto& t : s.triangles) {
        const engine::Vec3 nn = glm::cross(s.positions[t[1]] - s.positions[t[0]],
                                           s.positions[t[2]] - s.positions[t[0]]);
        const double l = glm::length(nn);
        float rec[12];
        for (int k = 0; k < 3; ++k)
            rec[k] = l > 0 ? static_cast<float>(nn[k] / l) : 0.0f;
        for (int c = 0; c < 3; ++c)
            for (int k = 0; k < 3; ++k)
                rec[3 + 3 * c + k] = static_cast<float>(s.positions[t[static_cast<std::size_t>(c)]][k]);
        char buf[50] = {};
        std::memcpy(buf, rec, 48);
        out.append(buf, 50);
    }
    write_file(path, out);
}

} // namespace fixtures
