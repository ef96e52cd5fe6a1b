#include "engine/repair/aspect.h"

#include <algorithm>
#include <iterator>
#include <chrono>
#include <cmath>
#include <numbers>

#include "detail/mutable_surface.h"
#include "engine/core/predicates.h"
#include "engine/repair/diagnose.h"

namespace engine {

AspectResult revise_high_aspect(const IndexedSoup& surface, const AspectOptions& options,
                                Progress& progress)
{
    const auto t0 = std::chrono::steady_clock::now();
    detail::check_vertex_ids(surface, "revise_high_aspect");
    if (!(options.alpha_degrees > 0.0 && options.alpha_degrees < 45.0))
        throw InvalidInput("revise_high_aspect: alpha must be in (0, 45) degrees");
    AspectResult result;
    StageReport& report = result.report;
    report.stage = "aspect";
    const double cos_a = std::cos(options.alpha_degrees * std::numbers::pi / 180.0);
    const auto& P0 = surface.positions;
    auto high = [&](const std::vector<Vec3>& P, const Tri& t) {
        return detail::has_repeated_vertex(t) || is_high_aspect(P[t[0]], P[t[1]], P[t[2]], cos_a);
    };

    progress.begin_phase("aspect: detect", surface.facet_count());
    std::vector<std::uint32_t> flagged;
    for (std::uint32_t f = 0; f < surface.facet_count(); ++f)
        if (high(P0, surface.triangles[f]))
            flagged.push_back(f);
    std::size_t found_iso = 0, found_con = 0, found_rep = 0, swapped = 0, collapsed = 0, removed = 0;
    if (flagged.empty()) {
        result.surface = surface;
        detail::report_totals(report, surface, surface, 0, 0);
        report.set_count("found_isolated", 0);
        report.set_count("found_connecting", 0);
        report.set_count("found_repeated_vertex", 0);
        report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        return result;
    }
    progress.throw_if_stopped();
    detail::MutableSurface m(surface);
    auto& P = m.s.positions;
    auto& T = m.s.triangles;
    std::vector<std::uint32_t> swap_pairs, collapse_vertices, pair_vertices;
    std::size_t collinear_pairs = 0;
    std::vector<char> counted(T.size(), 0);
    std::vector<std::uint32_t> todo = flagged;
    for (int pass = 0; pass < options.max_passes && !todo.empty(); ++pass) {
        std::vector<std::uint32_t> next;
        for (const auto f : todo) {
            if (!m.alive[f] || !high(P, T[f]))
                continue;
            const Tri t = T[f];
            if (detail::has_repeated_vertex(t)) {
                found_rep += counted[f] ? 0 : 1;
                counted[f] = 1;
                m.alive[f] = 0; // no area, no edge of its own: nothing to keep
                ++removed;
                continue;
            }
            double l[3];
            for (int c = 0; c < 3; ++c)
                l[c] = glm::length(P[t[static_cast<std::size_t>((c + 1) % 3)]] - P[t[static_cast<std::size_t>(c)]]);
            const int c1 = static_cast<int>(std::max_element(l, l + 3) - l);
            const int c3 = static_cast<int>(std::min_element(l, l + 3) - l);
            const bool isolated = l[c3] > options.connecting_ratio * l[c1];
            if (!counted[f]) {
                (isolated ? found_iso : found_con)++;
                counted[f] = 1;
            }
            bool done = false;
            if (isolated) {
                // Fig. 4: swap with the neighbour across the longest edge.
                const auto a = t[static_cast<std::size_t>(c1)], b = t[static_cast<std::size_t>((c1 + 1) % 3)];
                const auto nb = m.facets_on_edge(a, b, f);
                if (nb.size() == 1) {
                    const std::uint32_t g = nb[0];
                    const Vec3 ref = m.normal(g);
                    done = m.swap_diagonal(f, c1, g, ref, 0.0, [&](const Tri& n1, const Tri& n2) {
                        return !high(P, n1) && !high(P, n2);
                    });
                    if (done) {
                        ++swapped;
                        swap_pairs.push_back(f);
                        swap_pairs.push_back(g);
                    } else if (pass + 1 == options.max_passes || todo.size() == 1) {
                        // Two zero-area facets on one line across their longest edge: no swap can
                        // help. Both go (no area is lost); the zero-width crack they leave is
                        // closed by fill_gaps with T-junction splits.
                        const Tri tg = T[g];
                        if (collinear_exact(P[t[0]], P[t[1]], P[t[2]]) &&
                            collinear_exact(P[tg[0]], P[tg[1]], P[tg[2]])) {
                            m.alive[f] = m.alive[g] = 0;
                            removed += 2;
                            ++collinear_pairs;
                            for (const auto x : t)
                                pair_vertices.push_back(x);
                            for (const auto x : tg)
                                if (x != a && x != b)
                                    pair_vertices.push_back(x);
                            done = true;
                        }
                    }
                }
            } else {
                // Fig. 5: collapse the short edge u-v onto u; the facets on it go.
                const auto u = t[static_cast<std::size_t>(c3)], v = t[static_cast<std::size_t>((c3 + 1) % 3)];
                const auto on_edge = m.facets_on_edge(u, v, invalid_id);
                // Link condition: common neighbours of u and v are exactly the apices on u-v.
                std::vector<std::uint32_t> nu, nv, apex;
                for (const auto g : m.facets_of(u))
                    for (const auto x : T[g])
                        if (x != u)
                            nu.push_back(x);
                for (const auto g : m.facets_of(v))
                    for (const auto x : T[g])
                        if (x != v)
                            nv.push_back(x);
                for (const auto g : on_edge)
                    for (const auto x : T[g])
                        if (x != u && x != v)
                            apex.push_back(x);
                for (auto* vec : {&nu, &nv, &apex}) {
                    std::sort(vec->begin(), vec->end());
                    vec->erase(std::unique(vec->begin(), vec->end()), vec->end());
                }
                std::vector<std::uint32_t> common;
                std::set_intersection(nu.begin(), nu.end(), nv.begin(), nv.end(), std::back_inserter(common));
                common.erase(std::remove(common.begin(), common.end(), u), common.end());
                common.erase(std::remove(common.begin(), common.end(), v), common.end());
                bool ok = common == apex && on_edge.size() <= 2;
                std::vector<std::pair<std::uint32_t, Tri>> moved;
                if (ok)
                    for (const auto g : m.facets_of(v)) {
                        if (std::find(on_edge.begin(), on_edge.end(), g) != on_edge.end())
                            continue;
                        Tri nt = T[g];
                        for (auto& x : nt)
                            if (x == v)
                                x = u;
                        const Vec3 before = m.normal(g);
                        const Vec3 after = detail::unit_or_zero(detail::facet_cross(P, nt));
                        // No fold, and no new bad facet (one that was bad may stay bad).
                        if (glm::dot(before, after) <= 0.0 || (high(P, nt) && !high(P, T[g]))) {
                            ok = false;
                            break;
                        }
                        moved.push_back({g, nt});
                    }
                if (ok) {
                    for (const auto g : on_edge) {
                        m.alive[g] = 0;
                        ++removed;
                    }
                    for (const auto& [g, nt] : moved) {
                        m.set(g, nt);
                        next.push_back(g);
                    }
                    ++collapsed;
                    collapse_vertices.push_back(u);
                    done = true;
                }
            }
            if (!done)
                next.push_back(f);
        }
        progress.throw_if_stopped();
        todo.swap(next);
    }
    std::vector<std::uint32_t> new_id;
    IndexedSoup out = m.compact(new_id);
    std::vector<std::uint32_t> unrevised;
    for (const auto f : todo)
        if (m.alive[f] && high(P, T[f]))
            unrevised.push_back(new_id[f]);
    std::sort(unrevised.begin(), unrevised.end());
    unrevised.erase(std::unique(unrevised.begin(), unrevised.end()), unrevised.end());
    detail::remap_ids(swap_pairs, new_id);
    if (!swap_pairs.empty())
        detail::element_set(report.changed, "swapped_diagonal", ElementType::Facet,
                            "the two facets of each diagonal swap (Fig. 4)")
            .ids = swap_pairs;
    if (!collapse_vertices.empty())
        detail::element_set(report.changed, "collapsed_edge", ElementType::Vertex,
                            "the kept vertex of each collapsed short edge (Fig. 5)")
            .ids = collapse_vertices;
    if (!pair_vertices.empty())
        detail::element_set(report.changed, "removed_collinear_pair", ElementType::Vertex,
                            "the 4 vertices of each pair of zero-area facets on one line, removed")
            .ids = pair_vertices;
    report.set_count("collinear_pairs_removed", static_cast<double>(collinear_pairs));
    if (!unrevised.empty())
        detail::element_set(report.flagged, "unrevised_high_aspect", ElementType::Facet,
                            "high-aspect facets no fix could revise without a fold or worse facet")
            .ids = unrevised;
    report.set_count("found_isolated", static_cast<double>(found_iso));
    report.set_count("found_connecting", static_cast<double>(found_con));
    report.set_count("found_repeated_vertex", static_cast<double>(found_rep));
    report.set_count("swapped", static_cast<double>(swapped));
    report.set_count("collapsed", static_cast<double>(collapsed));
    report.set_count("unrevised", static_cast<double>(unrevised.size()));
    detail::report_totals(report, surface, out, removed, 0);
    result.surface = std::move(out);
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

} // namespace engine
