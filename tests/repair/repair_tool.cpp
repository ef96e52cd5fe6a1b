// Developer tool of the repair branch (not a test): runs the repair pipeline on a binary or ASCII
// STL with the engine's reader, writes the result as binary STL and optionally the report JSON.
// With --bench N it prints the best-of-N wall time of every stage instead (one thread).
//   repair_tool IN.stl OUT.stl [--until STAGE] [--report R.json] [--subdivide K] [--bench N]
#include <chrono>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>

#include <nlohmann/json.hpp>

#include "engine/core/report_json.h"
#include "engine/io/read.h"
#include "engine/io/write.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"
#include "fixtures.h"

using namespace engine;

namespace {

// Each facet into four by its edge midpoints (bit-identical on both sides of an edge).
TriangleSoup subdivide(const TriangleSoup& in)
{
    TriangleSoup out;
    out.part_names = in.part_names;
    out.format = in.format;
    for (std::size_t f = 0; f < in.facet_count(); ++f) {
        const Vec3 a = in.points[in.corner(f, 0)], b = in.points[in.corner(f, 1)],
                   c = in.points[in.corner(f, 2)];
        const Vec3 ab = (a + b) * 0.5, bc = (b + c) * 0.5, ca = (c + a) * 0.5;
        for (const auto& p : {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca})
            out.points.push_back(p);
    }
    out.source_facets = out.points.size() / 3;
    return out;
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 3) {
        std::fprintf(stderr, "usage: repair_tool IN.stl OUT.stl [--until S] [--report R] [--subdivide K] [--bench N]\n");
        return 2;
    }
    const std::string in = argv[1], out = argv[2];
    std::string until, report_path;
    int subdivisions = 0, bench = 0;
    bool no_refine = false;
    for (int i = 3; i < argc; i += 2) {
        const std::string k = argv[i];
        if (k == "--no-refine") {
            no_refine = true;
            --i;
            continue;
        }
        if (i + 1 >= argc)
            break;
        const std::string v = argv[i + 1];
        if (k == "--until")
            until = v;
        else if (k == "--report")
            report_path = v;
        else if (k == "--subdivide")
            subdivisions = std::stoi(v);
        else if (k == "--bench")
            bench = std::stoi(v);
    }
    try {
        TriangleSoup raw = read_model(in);
        for (int i = 0; i < subdivisions; ++i)
            raw = subdivide(raw);
        RepairOptions ro;
        ro.until = until;
        ro.gaps.refine = !no_refine;
        if (bench > 0) {
            std::map<std::string, double> best;
            std::vector<std::string> order;
            double best_total = 1e300;
            for (int r = 0; r < bench; ++r) {
                const RepairRun run = run_repair(raw, ro);
                double total = 0.0;
                for (std::size_t i = 1; i < run.reports.size(); ++i) {
                    const auto& rep = run.reports[i];
                    if (r == 0)
                        order.push_back(rep.stage);
                    best[rep.stage] = r == 0 ? rep.seconds : std::min(best[rep.stage], rep.seconds);
                    if (rep.stage != "weld")
                        total += rep.seconds;
                }
                best_total = std::min(best_total, total);
            }
            std::printf("facets %zu\n", raw.facet_count());
            for (const auto& s : order)
                std::printf("  %-9s %8.3f s\n", s.c_str(), best[s]);
            std::printf("  stages 1-5 (aspect..orient) best total %.3f s\n", best_total);
            return 0;
        }
        const RepairRun run = run_repair(raw, ro);
        WriteOptions wo;
        wo.format = raw.format == "stl-ascii" ? WriteFormat::StlAscii : WriteFormat::StlBinary;
        wo.protected_paths = {in};
        write_model(run.surface, out, wo);
        const Diagnosis d = diagnose(run.surface);
        std::printf("%s: facets %zu -> %zu, boundary %zu, nonmanifold %zu, inconsistent %zu, degenerate %zu\n",
                    in.c_str(), raw.facet_count(), d.facets, d.boundary_edges, d.nonmanifold_edges,
                    d.inconsistent_edges, d.degenerate_facets);
        // Area figures: the input with exact duplicates counted once, and the hole fills.
        double dup_area = 0.0, fill_area = 0.0;
        for (const auto& r : run.reports) {
            if (r.stage == "overlap")
                dup_area = r.count("area_before") - r.count("area_after");
            if (r.stage == "gaps")
                fill_area = r.count("hole_fill_area");
        }
        std::printf("areas: in %.10g  removed_by_overlap %.10g  hole_fill %.10g  out %.10g\n",
                    run.reports.size() > 1 ? diagnose(weld_vertices(raw).surface).area : 0.0,
                    dup_area, fill_area, d.area);
        if (!report_path.empty()) {
            nlohmann::json j;
            j["input"] = in;
            for (const auto& r : run.reports)
                j["stages"].push_back(to_json(r, 200));
            j["result"] = to_json(d.report, 200);
            std::ofstream(report_path) << j.dump(1) << "\n";
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "repair_tool: %s\n", e.what());
        return 1;
    }
    return 0;
}
