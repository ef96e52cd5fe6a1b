#include "engine/pipeline.h"

#include <algorithm>
#include <chrono>
#include <array>
#include <bit>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include "engine/core/report_json.h"
#include "engine/repair/diagnose.h"
#include "intersect/arrangement.h"

namespace engine {

const std::vector<std::string>& repair_stage_names()
{
    static const std::vector<std::string> names = {"weld",    "aspect", "sticking", "overlap",
                                                   "gaps",    "orient", "intersections"};
    return names;
}

StageReport read_report(const TriangleSoup& raw)
{
    StageReport r;
    r.stage = "read";
    r.set_count("source_facets", static_cast<double>(raw.source_facets));
    r.set_count("triangles", static_cast<double>(raw.facet_count()));
    r.set_count("points", static_cast<double>(raw.points.size()));
    r.set_count("parts", static_cast<double>(raw.part_count()));
    r.set_count("polygons_triangulated", static_cast<double>(raw.polygons_triangulated));
    r.set_count("normal_flips", static_cast<double>(raw.normal_flips));
    r.set_count("normals_zero", static_cast<double>(raw.normals_zero));
    r.warnings = raw.warnings;
    return r;
}

namespace {

// --- the intersection stage in a child process -------------------------------------------------
// CGAL's autorefinement can crash (a signal, not an exception) on inputs that no cheap check
// rules out (openfoam/buildings.obj.gz does it). A repair tool must never go down with its
// input, so the stage runs in a forked child that writes its result to a temporary file; if
// the child dies, the surface passes through unchanged and the report says so.

template <class T>
bool put(std::FILE* f, const std::vector<T>& v)
{
    const std::uint64_t n = v.size();
    return std::fwrite(&n, sizeof n, 1, f) == 1 && (n == 0 || std::fwrite(v.data(), sizeof(T), n, f) == n);
}

template <class T>
bool get(std::FILE* f, std::vector<T>& v)
{
    std::uint64_t n = 0;
    if (std::fread(&n, sizeof n, 1, f) != 1 || n > (std::uint64_t{1} << 34) / sizeof(T))
        return false;
    v.resize(n);
    return n == 0 || std::fread(v.data(), sizeof(T), n, f) == n;
}

bool write_result(const std::string& path, const IntersectionResult& r)
{
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f)
        return false;
    const std::string json = to_json(r.report).dump();
    const std::vector<char> report(json.begin(), json.end());
    const std::vector<std::uint8_t> fixed = {static_cast<std::uint8_t>(r.all_fixed ? 1 : 0)};
    bool ok = put(f, r.surface.positions) && put(f, r.surface.triangles) && put(f, r.surface.part) &&
              put(f, r.surface.source_facet) && put(f, r.input_facet) && put(f, fixed) && put(f, report);
    ok = std::fclose(f) == 0 && ok;
    return ok;
}

bool read_result(const std::string& path, IntersectionResult& r, const IndexedSoup& input)
{
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f)
        return false;
    std::vector<std::uint8_t> fixed;
    std::vector<char> report;
    const bool ok = get(f, r.surface.positions) && get(f, r.surface.triangles) && get(f, r.surface.part) &&
                    get(f, r.surface.source_facet) && get(f, r.input_facet) && get(f, fixed) && get(f, report) &&
                    fixed.size() == 1;
    std::fclose(f);
    if (!ok)
        return false;
    r.all_fixed = fixed[0] != 0;
    r.report = report_from_json(nlohmann::json::parse(std::string(report.begin(), report.end())));
    r.surface.part_names = input.part_names;
    return true;
}

IntersectionResult passed_through(const IndexedSoup& input, const std::string& why)
{
    IntersectionResult r;
    r.surface = input;
    r.all_fixed = false;
    r.report.stage = "intersections";
    r.report.set_count("failed", 1);
    r.report.set_count("output_facets", static_cast<double>(input.facet_count()));
    r.report.warnings.push_back("intersections: " + why + "; the surface is passed through unchanged");
    return r;
}

IntersectionResult remove_intersections_isolated(const IndexedSoup& input, const IntersectionOptions& options,
                                                 Progress& progress)
{
    char name[] = "/tmp/surfmend-intersections-XXXXXX";
    const int fd = ::mkstemp(name);
    if (fd < 0)
        return remove_intersections(input, options, progress); // no temp dir: run in process
    ::close(fd);
    const std::string path = name;
    progress.begin_phase("intersections", 0);
    std::fflush(nullptr);
    const pid_t pid = ::fork();
    if (pid < 0) {
        std::remove(path.c_str());
        return remove_intersections(input, options, progress);
    }
    if (pid == 0) {
        int code = 0;
        try {
            code = write_result(path, remove_intersections(input, options, no_progress())) ? 0 : 3;
        } catch (const InvalidInput& e) {
            std::FILE* f = std::fopen(path.c_str(), "wb");
            if (f) {
                std::fputs(e.what(), f);
                std::fclose(f);
            }
            code = 4;
        } catch (...) {
            code = 3;
        }
        ::_exit(code);
    }
    int status = 0;
    while (true) {
        const pid_t w = ::waitpid(pid, &status, WNOHANG);
        if (w == pid || (w < 0 && errno != EINTR))
            break;
        if (progress.stop_requested()) {
            ::kill(pid, SIGKILL);
            ::waitpid(pid, &status, 0);
            std::remove(path.c_str());
            throw Cancelled();
        }
        ::usleep(2000);
    }
    IntersectionResult result;
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && read_result(path, result, input)) {
        std::remove(path.c_str());
        // Never worse than the input: where the union leaves more open, non-manifold or flipped
        // edges than it was given (solids touching along an edge are non-manifold once united),
        // the split-vertex surface of Repair I is the better result.
        // Non-manifold edges where solids touch along an edge are geometry the union must keep
        // (the stage counts them as nonmanifold_edges_by_contact); only the others count here.
        const auto defects = [](const Diagnosis& d, std::size_t contact) {
            return d.boundary_edges + (d.nonmanifold_edges > contact ? d.nonmanifold_edges - contact : 0) +
                   d.inconsistent_edges + d.degenerate_facets;
        };
        const auto contact = static_cast<std::size_t>(result.report.count("nonmanifold_edges_by_contact"));
        const std::size_t before = defects(diagnose(input), 0), after = defects(diagnose(result.surface), contact);
        if (after > before)
            return passed_through(input, "the union has " + std::to_string(after) + " defective edges and facets where its input had " +
                                             std::to_string(before));
        return result;
    }
    std::string why;
    if (WIFEXITED(status) && WEXITSTATUS(status) == 4) {
        std::FILE* f = std::fopen(path.c_str(), "rb");
        char buf[512] = {};
        if (f) {
            const auto n = std::fread(buf, 1, sizeof buf - 1, f);
            buf[n] = 0;
            std::fclose(f);
        }
        std::remove(path.c_str());
        throw InvalidInput(buf);
    }
    if (WIFSIGNALED(status))
        why = "the union failed inside CGAL (signal " + std::to_string(WTERMSIG(status)) + ")";
    else
        why = "the union failed (exit status " + std::to_string(WEXITSTATUS(status)) + ")";
    std::remove(path.c_str());
    return passed_through(input, why);
}

} // namespace

RepairRun run_repair(const TriangleSoup& raw, const RepairOptions& options, Progress& progress)
{
    const auto& names = repair_stage_names();
    if (!options.until.empty() && std::find(names.begin(), names.end(), options.until) == names.end())
        throw InvalidInput("unknown stage '" + options.until + "'");
    RepairRun run;
    run.reports.push_back(read_report(raw));
    WeldResult weld = weld_vertices(raw, options.weld, progress);
    run.surface = std::move(weld.surface);
    run.reports.push_back(std::move(weld.report));
    const std::string last = options.until.empty() ? names.back() : options.until;
    // Each stage is pure: it takes the previous output and yields a new surface and its report.
    // The stages from sticking on also hand over the edge table of their output, which the next
    // stage takes instead of building it again (one build for the whole run, then updates).
    EdgeTable edges;
    auto step = [&](const std::string& name, auto&& stage) {
        if (std::find(names.begin(), names.end(), last) - names.begin() <
            std::find(names.begin(), names.end(), name) - names.begin())
            return;
        auto result = stage(run.surface);
        run.surface = std::move(result.surface);
        run.reports.push_back(std::move(result.report));
        if constexpr (requires { result.edges; })
            edges = std::move(result.edges);
        else
            edges = EdgeTable{};
    };
    const auto given = [&]() -> const EdgeTable* { return edges.offsets.empty() ? nullptr : &edges; };
    step("aspect", [&](const IndexedSoup& s) { return revise_high_aspect(s, options.aspect, progress); });
    step("sticking", [&](const IndexedSoup& s) { return revise_sticking(s, options.sticking, progress, given()); });
    step("overlap", [&](const IndexedSoup& s) { return remove_overlaps(s, options.overlap, progress, given()); });
    step("gaps", [&](const IndexedSoup& s) { return fill_gaps(s, options.gaps, progress, given()); });
    step("orient", [&](const IndexedSoup& s) { return orient_surface(s, options.orient, progress, given()); });
    step("intersections", [&](const IndexedSoup& s) {
        IntersectionResult r = remove_intersections_isolated(s, options.intersections, progress);
        // The union keeps edges where solids touch (four facets); STL cannot hold them apart
        // unless the two solids are moved apart (separate.h).
        SeparateOptions so = options.separate;
        so.to_float = so.to_float ||
                      (options.intersections.round_to_float && options.intersections.round_inputs_to_float);
        SeparateResult sep = separate_touching(r.surface, so, progress);
        if (sep.report.count("touching_edges_before") > 0) {
            for (const auto& [k, v] : sep.report.counts)
                r.report.set_count(k, v);
            r.report.set_count("seconds_separate", sep.report.seconds);
            r.report.warnings.insert(r.report.warnings.end(), sep.report.warnings.begin(),
                                     sep.report.warnings.end());
            for (auto& es : sep.report.changed)
                r.report.changed.push_back(std::move(es));
            r.surface = std::move(sep.surface);
        }
        return r;
    });
    return run;
}

Diagnosis diagnose_written(const IndexedSoup& surface, const WrittenForm& form, Progress& progress)
{
    const auto t0 = std::chrono::steady_clock::now();
    const auto& P = surface.positions;
    const auto& T = surface.triangles;
    for (const auto& t : T)
        for (const auto v : t)
            if (v >= P.size())
                throw InvalidInput("diagnose: a triangle refers to vertex " + std::to_string(v) + " of " +
                                   std::to_string(P.size()));
    progress.begin_phase("diagnose: vertices by position", 0);
    progress.throw_if_stopped();
    // The coordinates as the file holds them, as bits (+0.0 for -0.0: x + 0.0), for the join.
    const auto stored = [&](double x) { return (form.float32 ? intersect::float_value(x) : x) + 0.0; };
    std::vector<char> used(P.size(), 0);
    for (const auto& t : T)
        for (const auto v : t)
            used[v] = 1;
    struct Key
    {
        std::array<std::uint64_t, 3> bits;
        std::uint32_t vertex;
    };
    std::vector<Key> keys;
    keys.reserve(P.size());
    for (std::uint32_t v = 0; v < P.size(); ++v)
        if (used[v])
            keys.push_back({{std::bit_cast<std::uint64_t>(stored(P[v].x)), std::bit_cast<std::uint64_t>(stored(P[v].y)),
                             std::bit_cast<std::uint64_t>(stored(P[v].z))},
                            v});
    std::sort(keys.begin(), keys.end(), [](const Key& a, const Key& b) {
        return a.bits != b.bits ? a.bits < b.bits : a.vertex < b.vertex;
    });
    IndexedSoup welded;
    welded.part = surface.part;
    welded.source_facet = surface.source_facet;
    welded.part_names = surface.part_names;
    std::vector<std::uint32_t> joined(P.size(), invalid_id); // vertex -> welded vertex
    std::vector<std::uint32_t> representative;               // welded vertex -> lowest vertex
    for (std::size_t i = 0; i < keys.size(); ++i) {
        if (i == 0 || keys[i].bits != keys[i - 1].bits) {
            const Vec3& p = P[keys[i].vertex];
            welded.positions.push_back({stored(p.x), stored(p.y), stored(p.z)});
            representative.push_back(keys[i].vertex);
        }
        joined[keys[i].vertex] = static_cast<std::uint32_t>(welded.positions.size() - 1);
    }
    keys = {};
    welded.triangles.resize(T.size());
    for (std::size_t f = 0; f < T.size(); ++f)
        for (std::size_t c = 0; c < 3; ++c)
            welded.triangles[f][c] = joined[T[f][c]];

    Diagnosis d = diagnose(welded, {}, progress);
    // Vertex ids back to the surface's own (the lowest-numbered one at each position).
    for (auto& set : d.report.flagged)
        if (set.type == ElementType::Edge || set.type == ElementType::Vertex)
            for (auto& id : set.ids)
                id = representative[id];
    if (form.self_intersections) {
        progress.begin_phase("diagnose: self-intersections", 0);
        progress.throw_if_stopped();
        const auto t1 = std::chrono::steady_clock::now();
        const auto pairs = intersect::self_intersections(welded.positions, welded.triangles);
        d.report.set_count("seconds_self_intersections",
                           std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count());
        d.self_intersecting_pairs = pairs.size();
        d.self_intersections_tested = true;
        d.report.set_count("self_intersecting_pairs", static_cast<double>(pairs.size()));
        if (!pairs.empty()) {
            ElementSet set{"self_intersecting_pair", ElementType::Facet,
                           "pairs of facets that meet other than in a shared vertex or edge", {}, {0}};
            for (const auto& [f, g] : pairs) {
                set.ids.push_back(f);
                set.ids.push_back(g);
                set.offsets.push_back(static_cast<std::uint32_t>(set.ids.size()));
            }
            d.report.flagged.push_back(std::move(set));
        }
    }
    d.report.set_count("float32", form.float32 ? 1.0 : 0.0);
    d.report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return d;
}

} // namespace engine
