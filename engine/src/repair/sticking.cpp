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

// A sticking swap may grow the pair's area by at most this factor (see the swap below).
constexpr double kMaxSwapAreaGrowth = 1.25;
// A node move (Fig. 6) may grow the area of the node's star by at most this factor.
constexpr double kMaxMoveAreaGrowth = 1.0;

struct FlagEdge
{
    std::uint32_t f, g; // f uses the edge at corner c
    int c;
};

// Flagged edges: exactly two facets, consistently oriented, normals further apart than the limit.
std::vector<FlagEdge> find_flags(const IndexedSoup& s, const EdgeTable& table, double cos_limit)
{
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

// Edge key of a flag, for ordering them as the edge table does (by vertex pair).
std::uint64_t flag_key(const IndexedSoup& s, const FlagEdge& e)
{
    const auto& t = s.triangles[e.f];
    return detail::edge_key(t[static_cast<std::size_t>(e.c)], t[static_cast<std::size_t>((e.c + 1) % 3)]);
}

} // namespace

StickingResult revise_sticking(const IndexedSoup& surface, const StickingOptions& options,
                               Progress& progress, const EdgeTable* input_edges)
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

    EdgeTable own_edges;
    const bool given = detail::usable_edges(input_edges, surface);
    if (!given)
        own_edges = build_edge_table(surface.triangles, surface.positions.size());
    const EdgeTable& table0 = given ? *input_edges : own_edges;
    auto flags = find_flags(surface, table0, cos_limit);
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
    std::vector<std::uint32_t> dirty; // facets whose corners or normal changed in this pass
    for (; iterations < options.max_iterations && !flags.empty(); ++iterations) {
        bool changed = false;
        dirty.clear();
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
                    // Fig. 6: the misplaced node is the one every facet around which carries a
                    // flag; it may lie in the plane of its neighbours, so besides the projection
                    // it is tried at the centroid of its neighbours (then projected).
                    bool all_flagged = true;
                    for (const auto g : around)
                        all_flagged = all_flagged && local_flags({g}) > 0;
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
                    const Vec3 candidates[2] = {old - n * glm::dot(old - cen, n), cen};
                    auto star_area = [&] {
                        double a = 0.0;
                        for (const auto g : around)
                            a += 0.5 * glm::length(detail::facet_cross(P, T[g]));
                        return a;
                    };
                    const double area_before = star_area();
                    bool ok = false;
                    for (int k = 0; k < (all_flagged ? 2 : 1) && !ok; ++k) {
                        if (candidates[k] == old)
                            continue;
                        P[v] = candidates[k];
                        ok = local_flags(region) < before;
                        for (const auto g : around)
                            ok = ok && !bad(T[g]);
                        // A misplaced node put back shrinks its star; one that grows it covers
                        // new ground (openscad-nonmanifold-crash: 2 moves added 1 % of the area).
                        ok = ok && star_area() <= kMaxMoveAreaGrowth * area_before;
                        if (!ok)
                            P[v] = old;
                    }
                    if (ok) {
                        moved.push_back(v);
                        for (const auto g : around)
                            dirty.push_back(g);
                        changed = true;
                        break;
                    }
                }
            }
            if (!flagged_pair(e.f, e.g) || c < 0)
                continue;
            // (c), (d): swap the shared edge if that lowers the flags around it.
            const auto region = ring({e.f, e.g});
            const int before = local_flags(region);
            const Tri of = T[e.f], og = T[e.g];
            const Vec3 ref = detail::unit_or_zero(m.normal(e.f) + m.normal(e.g));
            // The swap must keep the surface: a pair folded back far (the two facets of a thin
            // V) swapped flat covers a new region. manifold/Offset1: three swaps added 1.1 %
            // to the model's area.
            auto area = [&](const Tri& t) {
                return 0.5 * glm::length(glm::cross(P[t[1]] - P[t[0]], P[t[2]] - P[t[0]]));
            };
            const double area_before = area(of) + area(og);
            const bool ok = m.swap_diagonal(e.f, c, e.g, ref, -2.0, [&](const Tri& n1, const Tri& n2) {
                return !bad(n1) && !bad(n2) && area(n1) + area(n2) <= kMaxSwapAreaGrowth * area_before;
            });
            if (!ok)
                continue;
            if (local_flags(ring({e.f, e.g})) < before) {
                swapped_pairs.push_back(e.f);
                swapped_pairs.push_back(e.g);
                dirty.push_back(e.f);
                dirty.push_back(e.g);
                changed = true;
            } else {
                m.set(e.f, of);
                m.set(e.g, og);
            }
        }
        progress.throw_if_stopped();
        if (!changed)
            break; // nothing changed: `flags` still describe m.s
        // Only edges of changed facets can change their flag: the other flags stay, the edges
        // of the changed facets are tested again (no edge table rebuilt per pass).
        std::sort(dirty.begin(), dirty.end());
        dirty.erase(std::unique(dirty.begin(), dirty.end()), dirty.end());
        auto is_dirty = [&](std::uint32_t f) { return std::binary_search(dirty.begin(), dirty.end(), f); };
        std::vector<std::pair<std::uint64_t, FlagEdge>> next;
        for (const auto& e : flags)
            if (!is_dirty(e.f) && !is_dirty(e.g))
                next.push_back({flag_key(m.s, e), e});
        for (const auto f : dirty)
            for (int c = 0; c < 3; ++c) {
                const auto a = T[f][static_cast<std::size_t>(c)], b = T[f][static_cast<std::size_t>((c + 1) % 3)];
                if (a == b)
                    continue;
                const auto nb = m.facets_on_edge(a, b, f);
                if (nb.size() != 1 || (is_dirty(nb[0]) && nb[0] < f))
                    continue; // not a two-facet edge, or found from the other dirty facet
                const std::uint32_t g = nb[0];
                const int d = m.edge_corner(g, a, b);
                if (d < 0 || T[g][static_cast<std::size_t>(d)] != b)
                    continue; // inconsistent pair: not a sticking edge
                const Vec3 nf = m.normal(f), ng = m.normal(g);
                if (glm::length(nf) == 0.0 || glm::length(ng) == 0.0 || !(glm::dot(nf, ng) < cos_limit))
                    continue;
                const FlagEdge fe = f < g ? FlagEdge{f, g, c} : FlagEdge{g, f, d};
                next.push_back({detail::edge_key(a, b), fe});
            }
        std::sort(next.begin(), next.end(), [](const auto& x, const auto& y) {
            return x.first < y.first || (x.first == y.first && x.second.f < y.second.f);
        });
        flags.clear();
        for (const auto& [k, e] : next)
            flags.push_back(e);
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
    // Only the swapped facets changed: the table follows from the input's.
    if (swapped_pairs.empty())
        result.edges = given ? *input_edges : std::move(own_edges);
    else
        result.edges = update_edge_table(table0, out.triangles, swapped_pairs);
    result.surface = std::move(out);
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

} // namespace engine
