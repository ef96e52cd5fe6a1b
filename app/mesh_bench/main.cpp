// surfmend-mesh-bench MODEL.stl H [-o OUT.stl] [--uniform] [--feature-angle DEG] [--repeat N]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>

#include "engine/mesher/advancing_front.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/weld.h"

namespace {

bool read_binary_stl(const std::string& path, engine::TriangleSoup& soup)
{
    std::ifstream in(path, std::ios::binary);
    if (!in)
        return false;
    char header[80];
    std::uint32_t n = 0;
    if (!in.read(header, 80) || !in.read(reinterpret_cast<char*>(&n), 4))
        return false;
    soup.points.reserve(3 * static_cast<std::size_t>(n));
    char rec[50];
    for (std::uint32_t i = 0; i < n && in.read(rec, 50); ++i)
        for (int c = 0; c < 3; ++c)
        {
            float xyz[3];
            std::memcpy(xyz, rec + 12 + 12 * c, 12);
            soup.points.push_back({xyz[0], xyz[1], xyz[2]});
        }
    soup.part_names = {"part"};
    return soup.points.size() == 3 * static_cast<std::size_t>(n) && n > 0;
}

void write_binary_stl(const std::string& path, const engine::IndexedSoup& s)
{
    std::ofstream out(path, std::ios::binary);
    char header[80] = "surfmend-mesh-bench";
    out.write(header, 80);
    const std::uint32_t n = static_cast<std::uint32_t>(s.facet_count());
    out.write(reinterpret_cast<const char*>(&n), 4);
    for (const auto& t : s.triangles)
    {
        const engine::Vec3 &a = s.positions[t[0]], &b = s.positions[t[1]], &c = s.positions[t[2]];
        engine::Vec3 nn = glm::cross(b - a, c - a);
        const double l = glm::length(nn);
        if (l > 0)
            nn /= l;
        float rec[12] = {float(nn.x), float(nn.y), float(nn.z), float(a.x), float(a.y), float(a.z),
                         float(b.x),  float(b.y),  float(b.z),  float(c.x), float(c.y), float(c.z)};
        out.write(reinterpret_cast<const char*>(rec), 48);
        const std::uint16_t attr = 0;
        out.write(reinterpret_cast<const char*>(&attr), 2);
    }
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 3)
    {
        std::fprintf(stderr, "usage: %s MODEL.stl H [-o OUT.stl] [--uniform] [--feature-angle DEG] "
                             "[--repeat N]\n", argv[0]);
        return 2;
    }
    const std::string model = argv[1];
    const double h = std::atof(argv[2]);
    std::string out_path;
    bool uniform = false;
    int repeat = 1;
    engine::MeshOptions options;
    for (int i = 3; i < argc; ++i)
    {
        const std::string a = argv[i];
        if (a == "-o" && i + 1 < argc)
            out_path = argv[++i];
        else if (a == "--uniform")
            uniform = true;
        else if (a == "--feature-angle" && i + 1 < argc)
            options.features.feature_angle_degrees = std::atof(argv[++i]);
        else if (a == "--repeat" && i + 1 < argc)
            repeat = std::max(1, std::atoi(argv[++i]));
    }
    engine::TriangleSoup soup;
    if (!read_binary_stl(model, soup))
    {
        std::fprintf(stderr, "cannot read binary STL %s\n", model.c_str());
        return 1;
    }
    const engine::WeldResult welded = engine::weld_vertices(soup);
    options.size.h = h;
    if (uniform)
        options.size = engine::uniform_size(h);
    engine::MeshResult result;
    double best = 1e300;
    for (int r = 0; r < repeat; ++r)
    {
        options.quality = r + 1 == repeat;
        const auto t0 = std::chrono::steady_clock::now();
        result = engine::mesh_surface(welded.surface, options);
        const double sec =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() -
            result.report.count("seconds_quality");
        best = std::min(best, sec);
    }
    const auto& rep = result.report;
    const auto& q = result.quality;
    std::printf("model %s  h %g  %s sizing\n", model.c_str(), h, uniform ? "uniform" : "adaptive");
    std::printf("input facets %zu  patches %zu  curves %zu  corners %g\n",
                welded.surface.facet_count(), result.features.patch_count,
                result.features.curves.size(), result.features.report.count("corners"));
    std::printf("output triangles %zu  vertices %zu\n", result.surface.facet_count(),
                result.surface.vertex_count());
    std::printf("seconds: features %.4f  size %.4f  curves %.4f  fronts %.4f  improve %.4f  "
                "(best total %.4f)\n",
                rep.count("seconds_features"), rep.count("seconds_size_field"),
                rep.count("seconds_curves"), rep.count("seconds_fronts"),
                rep.count("seconds_improvement"), best);
    std::printf("triangles/s %.0f (front only %.0f)\n",
                static_cast<double>(result.surface.facet_count()) / best,
                static_cast<double>(result.surface.facet_count()) / rep.count("seconds_fronts"));
    const double nt = static_cast<double>(std::max<std::size_t>(q.triangles, 1));
    std::printf("min angle %.2f  >=30: %.4f  <15: %zu  radius ratio mean %.4f  edge/h mean %.3f "
                "in[0.7,1.4] %.4f\n",
                q.min_angle, 1.0 - static_cast<double>(q.min_angle_below_30) / nt,
                q.min_angle_below_15, q.radius_ratio_mean, q.edge_ratio_mean, q.edge_ratio_in_range);
    std::printf("hausdorff %.4g (%.4f %% of diag)  boundary %zu  nonmanifold %zu  inconsistent %zu\n",
                q.hausdorff, 100.0 * q.hausdorff_relative, q.boundary_edges, q.nonmanifold_edges,
                q.inconsistent_edges);
    std::printf("recoveries %g  fallback loops %g  fallback facets %zu  warnings %zu\n",
                rep.count("recoveries"), rep.count("fallback_loops"),
                rep.find_flagged("fallback_fill") ? rep.find_flagged("fallback_fill")->ids.size() : 0,
                rep.warnings.size());
    for (const auto& w : rep.warnings)
        std::printf("  warning: %s\n", w.c_str());
    if (!out_path.empty())
        write_binary_stl(out_path, result.surface);
    return 0;
}
