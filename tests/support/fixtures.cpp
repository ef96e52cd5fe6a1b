#include "fixtures.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

#include "engine/io/read.h"

namespace fs = std::filesystem;

namespace fixtures {

std::string corpus(const std::string& relative)
{
    return std::string(SURFMEND_SHARED_DIR) + "/data/models/" + relative;
}

engine::IndexedSoup repaired_corpus(const std::string& relative)
{
    const std::string path = corpus(relative);
    if (!std::filesystem::exists(path))
        throw std::runtime_error("corpus model missing: " + path);
    return engine::run_repair(engine::read_model(path)).surface;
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

void append_part(engine::IndexedSoup& s, const engine::IndexedSoup& piece, std::uint32_t part,
                 const std::string& name)
{
    const auto base = static_cast<std::uint32_t>(s.positions.size());
    s.positions.insert(s.positions.end(), piece.positions.begin(), piece.positions.end());
    for (auto t : piece.triangles)
    {
        for (auto& v : t)
            v += base;
        s.triangles.push_back(t);
        s.part.push_back(part);
    }
    if (!name.empty())
        s.part_names.push_back(name);
}

engine::RepairOptions stl_repair_options()
{
    engine::RepairOptions o;
    o.intersections.round_to_float = true;
    o.intersections.round_inputs_to_float = true;
    return o;
}

engine::RepairRun repaired_as_stl(const engine::TriangleSoup& raw, const std::string& until)
{
    engine::RepairOptions o = stl_repair_options();
    o.until = until;
    return engine::run_repair(raw, o);
}

double stage_count(const engine::RepairRun& run, const std::string& stage, const std::string& key)
{
    for (const auto& r : run.reports)
        if (r.stage == stage)
            return r.count(key);
    return -1.0;
}

engine::IndexedSoup icosphere(int levels)
{
    engine::IndexedSoup s;
    const double t = (1.0 + std::sqrt(5.0)) / 2.0;
    s.positions = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                   {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    s.triangles = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                   {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                   {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
    for (int l = 0; l < levels; ++l) {
        std::map<std::pair<std::uint32_t, std::uint32_t>, std::uint32_t> mid;
        auto middle = [&](std::uint32_t a, std::uint32_t b) {
            const auto key = std::minmax(a, b);
            auto [it, fresh] = mid.try_emplace(key, static_cast<std::uint32_t>(s.positions.size()));
            if (fresh)
                s.positions.push_back((s.positions[a] + s.positions[b]) * 0.5);
            return it->second;
        };
        std::vector<engine::Tri> next;
        for (const auto& f : s.triangles) {
            const std::uint32_t ab = middle(f[0], f[1]), bc = middle(f[1], f[2]), ca = middle(f[2], f[0]);
            next.push_back({f[0], ab, ca});
            next.push_back({ab, f[1], bc});
            next.push_back({ca, bc, f[2]});
            next.push_back({ab, bc, ca});
        }
        s.triangles = std::move(next);
    }
    for (auto& p : s.positions)
        p = glm::normalize(p) * 20.0;
    return s;
}

engine::IndexedSoup scrambled(engine::IndexedSoup s)
{
    std::uint64_t x = 0x2545f4914f6cdd1dULL;
    for (std::size_t i = s.positions.size() - 1; i > 0; --i) {
        x = x * 6364136223846793005ULL + 1442695040888963407ULL;
        std::swap(s.positions[i], s.positions[static_cast<std::size_t>((x >> 33) % (i + 1))]);
    }
    return s;
}

} // namespace fixtures
