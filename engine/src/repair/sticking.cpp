#include "engine/repair/sticking.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <unordered_set>

#include "detail/mutable_surface.h"
#include "engine/core/edges.h"
#include "engine/repair/diagnose.h"

namespace engine {

namespace {

struct FlagEdge
{
    std::uint32_t f, g; // f uses the edge at corner c
    int c;
};

// Flagged edges: exactly two facets, consistently oriented, normals further apart than the limit.
std::vector<FlagEdge> find_flags(const IndexedSoup& s, double cos_limit)
{
    const EdgeTable table = build_edge_table(s.triangles, s.positions.size());
    std::vector<FlagEdge> out;
    for (std::size_t e = 0; e < table.size(); ++e) {
        if (table.use_count(e) != 2)
            continue;
        const auto u0 = table.uses[table.offsets[e]], u1 = table.uses[table.offsets[e] + 1];
        if (traverses_forward(s.triangles, u0) == traverses_forward(s.triangles, u1))
            continue;
        const auto f = EdgeTable::facet(u0), g = EdgeTable::facet(u1);
        const Vec3 nf = detail::unit_or_zero(detail::facet_cross(s.positions, s.triangles[f]));
        const Vec3 ng = detail::unit_or_zero(detail::facet_cross(s.positions, s.triangles[g]));
        if (glm::length(nf) == 0.0 || glm::length(ng) == 0.0)
            continue;
        if (glm::dot(nf, ng) < cos_limit)
            out.push_back({f, g, EdgeTable::corner(u0)});
    }
    return out;
}

} // namespace

StickingResult revise_sticking(const IndexedSoup& surface, const StickingOptions& options,
                               Progress& progress)
{
    const auto t0 = std::chrono::steady_clock::now();
    detail::check_vertex_ids(surface, "revise_sticking");
    if (!(options.angle_degrees > 90.0 && options.angle_degrees < 180.0))
        throw InvalidInput("revise_sticking: angle must be in (90, 180) degrees");
    StickingResult result;
    StageReport& report = result.report;
    report.stage = "sticking";
    const double cos_limit = std::cos(options.angle_degrees * std::numbers::pi / 180.0);
    const double cos_a = std::cos(1.5 * std::numbers::pi / 180.0);
    progress.begin_phase("sticking: detect", surface.facet_count());

    auto flags = find_flags(surface, cos_limit);
    report.set_count("flagged_edges_before", static_cast<double>(flags.size()));
    detail::MutableSurface m(surface);
    auto& P = m.s.positions;
    auto& T = m.s.triangles;
    auto flagged_pair = [&](std::uint32_t f, std::uint32_t g) {
        return glm::dot(m.normal(f), m.normal(g)) < cos_limit;
    };
    // Flagged edges among the edges of the given facets.
    auto local_flags = [&](const std::vector<std::uint32_t>& fs) {
        int n = 0;
        for (const auto f : fs)
            for (int c = 0; c < 3; ++c) {
                const auto a = T[f][static_cast<std::size_t>(c)], b = T[f][static_cast<std::size_t>((c + 1) % 3)];
                const auto nb = m.facets_on_edge(a, b, f);
                if (nb.size() == 1 && flagged_pair(f, nb[0]))
                    ++n;
            }
        return n;
    };
    auto ring = [&](const std::vector<std::uint32_t>& fs) {
        std::vector<std::uint32_t> out;
        for (const auto f : fs)
            for (const auto v : T[f])
                for (const auto g : m.facets_of(v))
                    out.push_back(g);
        std::sort(out.begin(), out.end());
        out.erase(std::unique(out.begin(), out.end()), out.end());
        return out;
    };
    auto bad = [&](const Tri& t) {
        return detail::has_repeated_vertex(t) || is_high_aspect(P[t[0]], P[t[1]], P[t[2]], cos_a);
    };

    // Classification (on the input).
    std::size_t kind_a = 0, kind_b = 0, kind_c = 0, kind_d = 0;
    std::vector<std::uint32_t> overlapping;
    std::unordered_set<std::uint32_t> pair_seen;
    {
        std::vector<int> nflag(T.size(), 0);
        for (const auto& e : flags) {
            ++nflag[e.f];
            ++nflag[e.g];
        }
        for (const auto& e : flags) {
            auto sorted = [&](std::uint32_t f) {
                Tri t = T[f];
                std::sort(t.begin(), t.end());
                return t;
            };
            if (sorted(e.f) == sorted(e.g)) {
                // Flagged on all three edges: count the pair once.
                if (pair_seen.insert(std::min(e.f, e.g)).second) {
                    ++kind_b;
                    overlapping.push_back(std::min(e.f, e.g));
                    overlapping.push_back(std::max(e.f, e.g));
                }
            } else if (nflag[e.f] == 3 || nflag[e.g] == 3)
                (nflag[e.f] == 3 && nflag[e.g] == 3 ? kind_a : kind_c)++;
            else
                ++kind_d;
        }
    }

    std::vector<std::uint32_t> moved, swapped_pairs;
    int iterations = 0;
    for (; iterations < options.max_iterations && !flags.empty(); ++iterations) {
        bool changed = false;
        for (const auto& e : flags) {
            if (!m.alive[e.f] || !m.alive[e.g] || !flagged_pair(e.f, e.g))
                continue;
            {
                // Kind (b) is left to remove_overlaps: no swap or move separates such a pair.
                Tri a = T[e.f], b = T[e.g];
                std::sort(a.begin(), a.end());
                std::sort(b.begin(), b.end());
                if (a == b)
                    continue;
            }
            // The edge is still f's corner e.c edge if f was not changed; look it up again.
            int c = -1;
            for (int k = 0; k < 3; ++k) {
                const auto x = T[e.f][static_cast<std::size_t>(k)], y = T[e.f][static_cast<std::size_t>((k + 1) % 3)];
                const auto nb = m.facets_on_edge(x, y, e.f);
                if (nb.size() == 1 && nb[0] == e.g)
                    c = k;
            }
            // (a) a node in the wrong place: try moving each corner of the facet with three
            // flagged neighbours onto the plane of its other neighbours.
            for (const auto f : {e.f, e.g}) {
                if (local_flags({f}) < 3)
                    continue;
                for (const auto v : T[f]) {
                    std::vector<std::uint32_t> around = m.facets_of(v), nbrs;
                    for (const auto g : around)
                        for (const auto x : T[g])
                            if (x != v)
                                nbrs.push_back(x);
                    std::sort(nbrs.begin(), nbrs.end());
                    nbrs.erase(std::unique(nbrs.begin(), nbrs.end()), nbrs.end());
                    if (nbrs.size() < 3)
                        continue;
                    Vec3 cen(0.0);
                    for (const auto x : nbrs)
                        cen += P[x];
                    cen /= static_cast<double>(nbrs.size());
                    Vec3 n(0.0); // Newell normal of the neighbour ring, order-free: sum of fan normals
                    for (const auto g : around) {
                        if (g == f)
                            continue;
                        n += detail::facet_cross(P, T[g]);
                    }
                    n = detail::unit_or_zero(n);
                    if (glm::length(n) == 0.0)
                        continue;
                    const Vec3 old = P[v];
                    const auto region = ring({f});
                    const int before = local_flags(region);
                    P[v] = old - n * glm::dot(old - cen, n);
                    bool ok = local_flags(region) < before;
                    for (const auto g : around)
                        ok = ok && !bad(T[g]);
                    if (ok) {
                        moved.push_back(v);
                        changed = true;
                        break;
                    }
                    P[v] = old;
                }
            }
            if (!flagged_pair(e.f, e.g) || c < 0)
                continue;
            // (c), (d): swap the shared edge if that lowers the flags around it.
            const auto region = ring({e.f, e.g});
            const int before = local_flags(region);
            const Tri of = T[e.f], og = T[e.g];
            const Vec3 ref = detail::unit_or_zero(m.normal(e.f) + m.normal(e.g));
            const bool ok = m.swap_diagonal(e.f, c, e.g, ref, -2.0, [&](const Tri& n1, const Tri& n2) {
                return !bad(n1) && !bad(n2);
            });
            if (!ok)
                continue;
            if (local_flags(ring({e.f, e.g})) < before) {
                swapped_pairs.push_back(e.f);
                swapped_pairs.push_back(e.g);
                changed = true;
            } else {
                m.set(e.f, of);
                m.set(e.g, og);
            }
        }
        progress.throw_if_stopped();
        if (!changed)
            break; // nothing changed: `flags` still describe m.s
        flags = find_flags(m.s, cos_limit);
    }
    std::vector<std::uint32_t> new_id;
    IndexedSoup out = m.compact(new_id);
    // No facet dies in this stage, so output ids are m.s ids and `flags` is current.
    const auto left = flags;
    std::vector<std::uint32_t> left_edges;
    for (const auto& e : left) {
        left_edges.push_back(out.triangles[e.f][static_cast<std::size_t>(e.c)]);
        left_edges.push_back(out.triangles[e.f][static_cast<std::size_t>((e.c + 1) % 3)]);
    }
    detail::remap_ids(swapped_pairs, new_id);
    detail::remap_ids(overlapping, new_id);
    std::sort(moved.begin(), moved.end());
    moved.erase(std::unique(moved.begin(), moved.end()), moved.end());
    if (!left_edges.empty())
        detail::element_set(report.flagged, "sticking_edge", ElementType::Edge,
                            "edges whose two facets still face each other (> angle)")
            .ids = left_edges;
    if (!overlapping.empty())
        detail::element_set(report.flagged, "overlapping_pair", ElementType::Facet,
                            "completely overlapping pairs (Fig. 7), left to remove_overlaps")
            .ids = overlapping;
    if (!moved.empty())
        detail::element_set(report.changed, "moved_node", ElementType::Vertex,
                            "nodes moved onto the plane of their neighbours (Fig. 6)")
            .ids = moved;
    if (!swapped_pairs.empty())
        detail::element_set(report.changed, "swapped_edge", ElementType::Facet,
                            "facet pairs whose shared edge was swapped (Figs. 8, 9)")
            .ids = swapped_pairs;
    report.set_count("flagged_edges_after", static_cast<double>(left.size()));
    report.set_count("kind_wrong_node", static_cast<double>(kind_a));
    report.set_count("kind_overlapping", static_cast<double>(kind_b));
    report.set_count("kind_outside_protruding", static_cast<double>(kind_c));
    report.set_count("kind_inside_protruding", static_cast<double>(kind_d));
    report.set_count("nodes_moved", static_cast<double>(moved.size()));
    report.set_count("edges_swapped", static_cast<double>(swapped_pairs.size() / 2));
    report.set_count("iterations", iterations);
    detail::report_totals(report, surface, out, 0, 0);
    result.surface = std::move(out);
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

} // namespace engine
