// intersect_probe MODEL [double]
// Diagnosis aid (not a test): runs the repair as `surfmend-cli repair MODEL -o X.stl` does up to
// "orient", then the intersections stage on its own (float32 rounding unless "double"), and
// prints what is left: the unresolved facets with their corners (float or not, input or new),
// the partners they cross, and the separate step's counts.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <set>

#include "engine/io/read.h"
#include "engine/pipeline.h"
#include "engine/repair/intersections.h"
#include "engine/repair/separate.h"
#include "intersect/arrangement.h"

int main(int argc, char** argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: intersect_probe MODEL [double]\n");
        return 2;
    }
    const bool to_float = !(argc > 2 && std::strcmp(argv[2], "double") == 0);
    const engine::TriangleSoup raw = engine::read_model(argv[1]);
    engine::RepairOptions ro;
    ro.until = std::getenv("PROBE_UNTIL") ? std::getenv("PROBE_UNTIL") : "orient";
    if (std::getenv("PROBE_NO_STICKING"))
        ro.sticking.max_iterations = 0;
    engine::RepairRun run = engine::run_repair(raw, ro);
    const engine::IndexedSoup& in = run.surface;
    std::set<std::uint32_t> float_in;
    engine::IntersectionOptions io;
    io.round_to_float = to_float;
    io.round_inputs_to_float = to_float;
    if (std::getenv("PROBE_NO_REUNION"))
        io.rounding_reunions = 0;
    engine::IntersectionResult r = engine::remove_intersections(in, io);
    {
        double a = 0.0;
        for (const auto& t : r.surface.triangles)
            a += 0.5 * glm::length(glm::cross(r.surface.positions[t[1]] - r.surface.positions[t[0]],
                                              r.surface.positions[t[2]] - r.surface.positions[t[0]]));
        std::printf("union area %.9g\n", a);
    }
    std::printf("stage counts:");
    for (const auto& [k, v] : r.report.counts)
        if (v != 0 && k.rfind("seconds", 0) != 0)
            std::printf(" %s=%g", k.c_str(), v);
    std::printf("\n");
    for (const auto& w : r.report.warnings)
        std::printf("  W %s\n", w.c_str());
    const auto& P = r.surface.positions;
    const auto& T = r.surface.triangles;
    auto is_float = [&](const engine::Vec3& p) {
        return engine::intersect::float_value(p.x) == p.x && engine::intersect::float_value(p.y) == p.y &&
               engine::intersect::float_value(p.z) == p.z;
    };
    std::map<std::array<double, 3>, int> input_pos;
    for (const auto& p : in.positions)
        input_pos[{p.x, p.y, p.z}] = 1;
    const auto pairs = engine::intersect::self_intersections(P, T);
    std::printf("exact pairs on the returned coordinates: %zu\n", pairs.size());
    std::size_t shown = 0;
    for (const auto& [f, g] : pairs) {
        if (shown++ >= 12)
            break;
        std::printf("pair %u %u (parts %u %u, input facets %u %u)\n", f, g, r.surface.part[f], r.surface.part[g],
                    r.input_facet[f], r.input_facet[g]);
        for (const auto h : {f, g}) {
            std::printf("  facet %u:", h);
            for (const auto v : T[h]) {
                const auto& p = P[v];
                std::printf(" v%u(%.9g %.9g %.9g %s%s)", v, p.x, p.y, p.z, is_float(p) ? "f" : "d",
                            input_pos.count({p.x, p.y, p.z}) ? ",in" : ",new");
            }
            double lmin = 1e300;
            for (int c = 0; c < 3; ++c)
                lmin = std::min(lmin, glm::length(P[T[h][c]] - P[T[h][(c + 1) % 3]]));
            std::printf(" shortest edge %.3g\n", lmin);
        }
    }
    for (int again = 0; again < 3 && getenv("PROBE_AGAIN") && !pairs.empty(); ++again) {
        engine::IntersectionResult r2 = engine::remove_intersections(r.surface, io);
        std::printf("again %d:", again);
        for (const auto& [k, v] : r2.report.counts)
            if (v != 0 && k.rfind("seconds", 0) != 0)
                std::printf(" %s=%g", k.c_str(), v);
        const auto p2 = engine::intersect::self_intersections(r2.surface.positions, r2.surface.triangles);
        std::printf("\n  pairs after: %zu\n", p2.size());
        r.surface = std::move(r2.surface);
        if (p2.empty())
            break;
    }
    {
        std::map<std::uint32_t, double> area;
        for (std::size_t f = 0; f < r.surface.triangles.size(); ++f) {
            const auto& t = r.surface.triangles[f];
            const auto& Q = r.surface.positions;
            area[r.surface.part_of(f) * 0 + r.input_facet[f]] += 0.5 * glm::length(glm::cross(Q[t[1]] - Q[t[0]], Q[t[2]] - Q[t[0]]));
        }
        if (const char* dump = std::getenv("PROBE_AREA")) {
            FILE* fp = std::fopen(dump, "w");
            for (const auto& [k, a] : area)
                std::fprintf(fp, "%u %.17g\n", k, a);
            std::fclose(fp);
        }
    }
    engine::SeparateOptions so;
    so.to_float = to_float;
    engine::SeparateResult sep = engine::separate_touching(r.surface, so);
    std::printf("separate:");
    for (const auto& [k, v] : sep.report.counts)
        if (v != 0)
            std::printf(" %s=%g", k.c_str(), v);
    std::printf("\n");
    for (const auto& w : sep.report.warnings)
        std::printf("  W %s\n", w.c_str());
    const auto sp = engine::intersect::self_intersections(sep.surface.positions, sep.surface.triangles);
    std::printf("exact pairs after separate (own indices): %zu\n", sp.size());
    return 0;
}
