// surfmend-mesh-bench MODEL.stl H [-o OUT.stl] [--uniform] [--feature-angle DEG] [--repeat N]
//                     [--no-other-patch-check] (the cost of MeshOptions::check_other_patches)
//                     [--no-off-patch-check] (the cost of MeshOptions::check_off_patch)
//                     [--no-improvement-check] (the cost of MeshOptions::check_improvement)
//                     [--corner-chord-check] (MeshOptions::refuse_corner_chords on)
//                     [--no-remesh-fallback] (MeshOptions::remesh_fallback off)
//                    [--cancel-latency]
//                    [--remesh-only] (features, size field and remesh_surface alone: the fallback's cost)
//                    [--remesh-budget B] (RemeshOptions::work_budget)
// --cancel-latency: after the timed runs, runs the mesher on a worker thread 9 more times and
// requests a stop at 10 %, 20 %, ... 90 % of the best time; prints the phase it was in and the
// time from the request to the call's return.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "engine/io/read.h"
#include "engine/io/write.h"
#include "engine/mesher/advancing_front.h"
#include "engine/mesher/remesh.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/weld.h"

namespace {

using Clock = std::chrono::steady_clock;

// \p text as a finite number at least \p lo, or exits with status 2 naming \p what (a typo in a
// benchmark's argument must not silently give an unbounded or meaningless run).
double number_arg(const char* text, const char* what, double lo)
{
    char* end = nullptr;
    const double v = std::strtod(text, &end);
    if (end == text || *end != '\0' || !std::isfinite(v) || v < lo)
    {
        std::fprintf(stderr, "surfmend-mesh-bench: %s: '%s' is not a number >= %g\n", what, text, lo);
        std::exit(2);
    }
    return v;
}

double seconds_since(Clock::time_point t)
{
    return std::chrono::duration<double>(Clock::now() - t).count();
}

// Runs the mesher on a worker thread, requests a stop after \p delay seconds and returns the
// seconds from the request to the end of the call; \p phase gets the phase it was in.
double cancel_latency(const engine::IndexedSoup& surface, engine::MeshOptions options, double delay,
                      std::string& phase, bool& cancelled)
{
    options.quality = false;
    engine::AtomicProgress progress;
    cancelled = false;
    Clock::time_point caught{};
    std::thread worker(
        [&]
        {
            try
            {
                engine::mesh_surface(surface, options, progress);
            }
            catch (const engine::Cancelled&)
            {
                cancelled = true;
                caught = Clock::now();
            }
        });
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    phase = progress.phase_name();
    const auto t = Clock::now();
    progress.request_stop();
    worker.join();
    if (cancelled && std::getenv("SURFMEND_LATENCY_DEBUG"))
        std::printf("  (caught after %.2f ms)\n", 1e3 * std::chrono::duration<double>(caught - t).count());
    return seconds_since(t);
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 3)
    {
        std::fprintf(stderr, "usage: %s MODEL.stl H [-o OUT.stl] [--uniform] [--feature-angle DEG] "
                             "[--repeat N] [--no-other-patch-check] [--no-off-patch-check] [--no-improvement-check] [--corner-chord-check]\n"
                             "      [--no-remesh-fallback] [--cancel-latency] [--remesh-only] [--remesh-budget B]\n",
                     argv[0]);
        return 2;
    }
    const std::string model = argv[1];
    const double h = number_arg(argv[2], "H", 1e-300);
    std::string out_path;
    bool uniform = false;
    int repeat = 1;
    bool latency = false;
    bool remesh_only = false;
    engine::MeshOptions options;
    for (int i = 3; i < argc; ++i)
    {
        const std::string a = argv[i];
        if (a == "-o" && i + 1 < argc)
            out_path = argv[++i];
        else if (a == "--uniform")
            uniform = true;
        else if (a == "--feature-angle" && i + 1 < argc)
            options.features.feature_angle_degrees = number_arg(argv[++i], "--feature-angle", 0.0);
        else if (a == "--cancel-latency")
            latency = true;
        else if (a == "--no-other-patch-check")
            options.check_other_patches = false;
        else if (a == "--no-off-patch-check")
            options.check_off_patch = false;
        else if (a == "--no-improvement-check")
            options.check_improvement = false;
        else if (a == "--corner-chord-check")
            options.refuse_corner_chords = true;
        else if (a == "--no-remesh-fallback")
            options.remesh_fallback = false;
        else if (a == "--remesh-only")
            remesh_only = true;
        else if (a == "--remesh-budget" && i + 1 < argc)
            options.remesh.work_budget = number_arg(argv[++i], "--remesh-budget", 0.0);
        else if (a == "--repeat" && i + 1 < argc)
            repeat = static_cast<int>(number_arg(argv[++i], "--repeat", 1.0));
    }
    engine::TriangleSoup soup;
    try
    {
        soup = engine::read_model(model);
    }
    catch (const engine::Error& e)
    {
        std::fprintf(stderr, "%s\n", e.what());
        return 2;
    }
    const engine::WeldResult welded = engine::weld_vertices(soup);
    options.size.h = h;
    if (uniform)
        options.size = engine::uniform_size(h);
    if (remesh_only)
    {
        const auto t0 = Clock::now();
        const engine::Features f = engine::detect_features(welded.surface, options.features);
        const engine::SizeField size = engine::compute_size_field(welded.surface, f, options.size);
        const double t_setup = seconds_since(t0);
        engine::RemeshOptions ro = options.remesh;
        ro.round_to_float = options.round_to_float;
        const auto t1 = Clock::now();
        const engine::RemeshResult r = engine::remesh_surface(welded.surface, f, size, ro);
        const double t_remesh = seconds_since(t1);
        std::printf("model %s  h %g  remesh only\n", model.c_str(), h);
        std::printf("seconds: features+size %.4f  remesh %.4f\n", t_setup, t_remesh);
        std::printf("output triangles %zu\n", r.surface.facet_count());
        for (const char* k : {"expected_triangles", "work", "work_budget", "candidates", "exhaustive_queries", "splits",
                              "collapses", "flips", "moves", "refused_crossing", "triangle_slots", "work_budget_exhausted",
                              "triangle_cap_exhausted", "crossing_pairs", "min_angle_below_30"})
            std::printf("  %s %.6g\n", k, r.report.count(k));
        for (const auto& w : r.report.warnings)
            std::printf("  warning: %s\n", w.c_str());
        if (!out_path.empty() && r.surface.facet_count() > 0)
            engine::write_model(r.surface, out_path);
        return 0;
    }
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
                "crossing check %.4f  (best total %.4f)\n",
                rep.count("seconds_features"), rep.count("seconds_size_field"),
                rep.count("seconds_curves"), rep.count("seconds_fronts"),
                rep.count("seconds_improvement"), rep.count("seconds_crossing_check"), best);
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
        engine::write_model(result.surface, out_path);
    if (latency)
    {
        double worst = 0.0;
        for (int k = 1; k <= 9; ++k)
        {
            std::string phase;
            bool cancelled = false;
            const double l = cancel_latency(welded.surface, options, best * k / 10.0, phase, cancelled);
            worst = std::max(worst, l);
            std::printf("cancel at %3d %% (%-11s): returned after %.2f ms%s\n", 10 * k, phase.c_str(),
                        1e3 * l, cancelled ? "" : " (had finished)");
        }
        std::printf("cancel latency max %.2f ms\n", 1e3 * worst);
    }
    return 0;
}
