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

// Vertices at one position joined, as a file that stores coordinates only holds them: the
// coordinates as stored (float32-rounded with \p float32; +0.0 for -0.0) compared as bits, one
// vertex per position in the order of their bits, unused vertices dropped. `joined`: vertex ->
// joined vertex (invalid_id if unused); `representative`: joined vertex -> its lowest vertex.
struct JoinedSurface
{
    IndexedSoup surface;
    std::vector<std::uint32_t> joined, representative;
};
JoinedSurface join_by_position(const IndexedSoup& s, bool float32)
{
    const auto& P = s.positions;
    const auto& T = s.triangles;
    const auto stored = [&](double x) { return (float32 ? intersect::float_value(x) : x) + 0.0; };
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
    JoinedSurface out;
    out.surface.part = s.part;
    out.surface.source_facet = s.source_facet;
    out.surface.part_names = s.part_names;
    out.joined.assign(P.size(), invalid_id);
    for (std::size_t i = 0; i < keys.size(); ++i) {
        if (i == 0 || keys[i].bits != keys[i - 1].bits) {
            const Vec3& p = P[keys[i].vertex];
            out.surface.positions.push_back({stored(p.x), stored(p.y), stored(p.z)});
            out.representative.push_back(keys[i].vertex);
        }
        out.joined[keys[i].vertex] = static_cast<std::uint32_t>(out.surface.positions.size() - 1);
    }
    out.surface.triangles.resize(T.size());
    for (std::size_t f = 0; f < T.size(); ++f)
        for (std::size_t c = 0; c < 3; ++c)
            out.surface.triangles[f][c] = out.joined[T[f][c]];
    return out;
}

// Vertex and facet ids of the element sets of \p report moved to a surface derived from the
// one they named: facet f becomes every facet g with facet_origin[g] == f (none if it went,
// several if it was split); vertex v becomes vertex_map[v] (dropped where invalid_id; an edge
// with a dropped end is dropped).
void renumber_sets(std::vector<ElementSet>& sets, const std::vector<std::uint32_t>& facet_origin,
                   const std::vector<std::uint32_t>& vertex_map)
{
    std::vector<std::vector<std::uint32_t>> pieces;
    for (std::uint32_t g = 0; g < facet_origin.size(); ++g)
        if (facet_origin[g] != invalid_id) {
            if (facet_origin[g] >= pieces.size())
                pieces.resize(facet_origin[g] + 1);
            pieces[facet_origin[g]].push_back(g);
        }
    const auto vertex = [&](std::uint32_t v) { return v < vertex_map.size() ? vertex_map[v] : invalid_id; };
    for (auto& set : sets) {
        if (set.type == ElementType::Part || !set.offsets.empty())
            continue; // part ids stay; grouped sets (offsets) are not renumbered piecewise
        std::vector<std::uint32_t> ids;
        if (set.type == ElementType::Facet) {
            for (const auto f : set.ids)
                if (f < pieces.size())
                    ids.insert(ids.end(), pieces[f].begin(), pieces[f].end());
        } else if (set.type == ElementType::Vertex) {
            for (const auto v : set.ids)
                if (vertex(v) != invalid_id)
                    ids.push_back(vertex(v));
        } else {
            for (std::size_t i = 0; i + 1 < set.ids.size(); i += 2)
                if (vertex(set.ids[i]) != invalid_id && vertex(set.ids[i + 1]) != invalid_id) {
                    ids.push_back(vertex(set.ids[i]));
                    ids.push_back(vertex(set.ids[i + 1]));
                }
        }
        set.ids = std::move(ids);
    }
}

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

std::string mesh_refusal(const std::vector<StageReport>& reports)
{
    for (const StageReport& r : reports)
        if (r.count("pair_bound_exceeded") > 0)
            return (r.warnings.empty() ? std::string("intersections: work bound exceeded") : r.warnings.front()) +
                   "; not meshed";
    return {};
}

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
    // Solids touching along an edge keep it with four facets: stage 5's edge table holds them
    // as two edges (paper §4.2.1), but STL and every checker that welds by coordinates cannot,
    // unless the solids are moved a hair apart (separate.h). That is the last step of whichever
    // stage ends the run: of the union, which keeps such edges too, or of orient when the run
    // stops there; the counts, warnings and changed sets go into that stage's report.
    SeparateOptions so = options.separate;
    so.to_float = so.to_float || (options.intersections.round_to_float && options.intersections.round_inputs_to_float);
    const auto separate_into = [&](IndexedSoup& surface, StageReport& report) {
        SeparateResult sep = separate_touching(surface, so, progress);
        if (sep.report.count("touching_edges_before") == 0)
            return;
        for (const auto& [k, v] : sep.report.counts)
            report.set_count(k, v);
        report.set_count("seconds_separate", sep.report.seconds);
        report.warnings.insert(report.warnings.end(), sep.report.warnings.begin(), sep.report.warnings.end());
        for (auto& es : sep.report.changed)
            report.changed.push_back(std::move(es));
        surface = std::move(sep.surface);
    };
    step("orient", [&](const IndexedSoup& s) {
        OrientResult r = orient_surface(s, options.orient, progress, given());
        // Only where every shell is closed: moving a copy "into its solid" needs an inside
        // (separate.h step 3), and on an open model the pass costs and gains little (motorBike:
        // 0.96 s, 946 -> 934 touching edges, past issue 3's 1 s for stages 1-5).
        if (last == "orient" && r.report.count("shells") > 0 &&
            r.report.count("closed_shells") == r.report.count("shells")) {
            const auto t_sep = std::chrono::steady_clock::now();
            // Before the union a surface may still be crossing: the separation is kept
            // only where the written surface (welded by coordinates, as a checker reads it) has
            // fewer non-manifold edges and nothing else worse (55581: removing its opposed
            // sheets there opened 5 more edges).
            // Each facet carries its id in orient's output through the separation (source_facet
            // goes with the facets it keeps, removes and splits), to renumber the sets below.
            IndexedSoup separated = r.surface;
            separated.source_facet.resize(separated.facet_count());
            for (std::uint32_t f = 0; f < separated.facet_count(); ++f)
                separated.source_facet[f] = f;
            StageReport sep_report;
            separate_into(separated, sep_report);
            if (sep_report.count("touching_edges_before") > 0) {
                StageReport with = r.report;
                for (const auto& [k, v] : sep_report.counts)
                    with.set_count(k, v);
                with.warnings.insert(with.warnings.end(), sep_report.warnings.begin(), sep_report.warnings.end());
                const WrittenForm form{so.to_float, false};
                const Diagnosis a = diagnose_written(r.surface, form, progress);
                const Diagnosis b = diagnose_written(separated, form, progress);
                if (b.nonmanifold_edges < a.nonmanifold_edges && b.boundary_edges <= a.boundary_edges &&
                    b.inconsistent_edges <= a.inconsistent_edges && b.degenerate_facets <= a.degenerate_facets) {
                    // The copies the separation split off and left in place (an open edge each
                    // by index: 52069 has 6) are joined again, so the surface the viewer shows
                    // is the one the file holds, its defects the ones a checker finds.
                    std::vector<std::uint32_t> origin = std::move(separated.source_facet);
                    separated.source_facet.resize(origin.size());
                    for (std::size_t g = 0; g < origin.size(); ++g)
                        separated.source_facet[g] = r.surface.source_of(origin[g]);
                    JoinedSurface join = join_by_position(separated, false);
                    const std::vector<std::uint32_t>& vertex_map = join.joined;
                    // orient's sets named its own output: through the facet origins and, for
                    // vertices, through the split (a copy keeps its original's id, the split
                    // ones are appended) and the join; the separation's name the separated one.
                    renumber_sets(with.flagged, origin, vertex_map);
                    renumber_sets(with.changed, origin, vertex_map);
                    std::vector<std::uint32_t> same(origin.size());
                    for (std::uint32_t g = 0; g < same.size(); ++g)
                        same[g] = g;
                    renumber_sets(sep_report.changed, same, vertex_map);
                    for (auto& es : sep_report.changed)
                        with.changed.push_back(std::move(es));
                    r.surface = std::move(join.surface);
                    r.report = std::move(with);
                    r.report.set_count("area_after", b.area); // opposed sheets may have gone
                    r.edges = EdgeTable{}; // stale once vertices split; nothing runs after this
                } else {
                    r.report.set_count("separation_refused", 1.0);
                    r.report.warnings.push_back(
                        "orient: solids touching along " +
                        std::to_string(static_cast<std::size_t>(with.count("touching_edges_before"))) +
                        " edges were not moved apart: that left the written surface " +
                        std::to_string(b.boundary_edges) + " open and " + std::to_string(b.nonmanifold_edges) +
                        " non-manifold edges (before: " + std::to_string(a.boundary_edges) + " and " +
                        std::to_string(a.nonmanifold_edges) + "); the union stage handles them");
                }
            }
            // Part of the stage now: its time counts in the stage's (issue 3's 1 s benchmark).
            r.report.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_sep).count();
        }
        return r;
    });
    step("intersections", [&](const IndexedSoup& s) {
        IntersectionResult r = remove_intersections_isolated(s, options.intersections, progress);
        // A union that failed or was refused by its work bound passed its input through: the
        // separation is for the union's touching solids, and the report says "unchanged".
        if (r.report.count("failed") == 0)
            separate_into(r.surface, r.report);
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
    // The surface as the file holds it, vertices joined by position.
    const JoinedSurface join = join_by_position(surface, form.float32);
    const IndexedSoup& welded = join.surface;
    const std::vector<std::uint32_t>& representative = join.representative;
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
