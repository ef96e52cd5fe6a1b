#include "engine/repair/aspect.h"

#include <algorithm>
#include <iterator>
#include <chrono>
#include <cmath>
#include <limits>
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
    std::size_t collinear_pairs = 0, refused_moving = 0;
    std::vector<double> moved_by(P.size(), 0.0); // how far collapses have moved the surface at a vertex
    std::vector<char> counted(T.size(), 0);
    std::vector<std::uint32_t> todo = flagged, next;
    std::size_t zero_area_swaps = 0, forced_collapses = 0;
    double diag_tol = 0.0;
    {
        Vec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
        for (const auto& p : P) {
            lo = glm::min(lo, p);
            hi = glm::max(hi, p);
        }
        diag_tol = options.max_displacement_diagonal * glm::length(hi - lo);
    }

    // Fig. 5: collapses the edge u-v onto u (v goes, the facets on u-v go) if the link condition
    // holds, no facet folds or becomes high-aspect and, when \p keep_surface, the surface stays
    // where it is (session 9): v lies at most max_displacement·|uv| from the facets that replace
    // its star, less what earlier collapses around it already moved, and the volume swept by
    // moving v to u is at most that height times the star's area. Returns whether it collapsed.
    auto collapse = [&](std::uint32_t u, std::uint32_t v, bool keep_surface) {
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
        if (common != apex || on_edge.size() > 2)
            return false;
        std::vector<std::pair<std::uint32_t, Tri>> moved;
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
            if (glm::dot(before, after) <= 0.0 || (high(P, nt) && !high(P, T[g])))
                return false;
            moved.push_back({g, nt});
        }
        const bool bounded = keep_surface && options.max_displacement >= 0.0;
        double budget = moved_by[u], dist = 0.0;
        if (bounded) {
            // The scale is the shortest edge at u or v: across a thin part that is the part's
            // thickness, not the needle's short edge (Generic_Twin_left: needles 200+ long on
            // a part about 1 thick).
            double scale = glm::length(P[u] - P[v]);
            for (const auto w : {u, v})
                for (const auto g : m.facets_of(w))
                    for (int c = 0; c < 3; ++c) {
                        const double len = glm::length(P[T[g][static_cast<std::size_t>((c + 1) % 3)]] -
                                                       P[T[g][static_cast<std::size_t>(c)]]);
                        if (len > 0.0)
                            scale = std::min(scale, len);
                    }
            // A move below the float32 step of the coordinates is not a move: the written STL
            // rounds by that much anyway, and an edge shorter than it collapses there
            // (manifold/Offset1.obj: a kept needle rounded into a duplicate facet).
            double big = 0.0;
            for (const auto w : {u, v})
                for (int c = 0; c < 3; ++c)
                    big = std::max(big, std::abs(P[w][c]));
            const auto fb = static_cast<float>(big);
            const double step = static_cast<double>(std::nextafter(fb, std::numeric_limits<float>::infinity()) - fb);
            const double tol = std::max({options.max_displacement * scale, options.float_steps * step, diag_tol});
            double dist2 = glm::dot(P[u] - P[v], P[u] - P[v]), swept = 0.0, star_area = 0.0;
            for (const auto& [g, nt] : moved)
                dist2 = std::min(dist2, detail::point_triangle_distance2(P[v], P[nt[0]], P[nt[1]], P[nt[2]]));
            dist = std::sqrt(dist2);
            for (const auto g : m.facets_of(v)) {
                const Tri& tg = T[g];
                star_area += 0.5 * glm::length(detail::facet_cross(P, tg));
                for (const auto x : tg)
                    budget = std::max(budget, moved_by[x]);
                if (std::find(on_edge.begin(), on_edge.end(), g) != on_edge.end())
                    continue;
                // Tetrahedron v, a, b, u: the volume the facet (v, a, b) sweeps.
                const int k = tg[0] == v ? 0 : tg[1] == v ? 1 : 2;
                const Vec3& a = P[tg[static_cast<std::size_t>((k + 1) % 3)]];
                const Vec3& b = P[tg[static_cast<std::size_t>((k + 2) % 3)]];
                swept += glm::dot(P[u] - P[v], glm::cross(a - P[v], b - P[v])) / 6.0;
            }
            if (budget + dist > tol || std::abs(swept) > tol * star_area) {
                ++refused_moving;
                return false;
            }
        }
        for (const auto g : on_edge) {
            m.alive[g] = 0;
            ++removed;
        }
        for (const auto& [g, nt] : moved) {
            m.set(g, nt);
            next.push_back(g);
            // What this collapse moved stays on the record of every vertex of the new star:
            // a chain of collapses may not walk the surface away.
            if (bounded)
                for (const auto x : nt)
                    moved_by[x] = std::max(moved_by[x], budget + dist);
        }
        ++collapsed;
        if (!keep_surface)
            ++forced_collapses;
        collapse_vertices.push_back(u);
        return true;
    };

    for (int pass = 0; pass < options.max_passes && !todo.empty(); ++pass) {
        next.clear();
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
                // Fig. 5: collapse the short edge onto its first end; the facets on it go. (Trying
                // the other end as well, session 9, changed manifold/Offset1.obj's output so that
                // its float32 rounding left a touching edge: not done.)
                const auto a = t[static_cast<std::size_t>(c3)], b = t[static_cast<std::size_t>((c3 + 1) % 3)];
                const bool zero_area = collinear_exact(P[t[0]], P[t[1]], P[t[2]]);
                done = collapse(a, b, true);
                if (!done && zero_area) {
                    // A facet of no area has no surface of its own: its middle corner lies on
                    // its longest edge. Swapping that edge with the neighbour across it splits
                    // the neighbour there and moves nothing.
                    const auto x = t[static_cast<std::size_t>(c1)], y = t[static_cast<std::size_t>((c1 + 1) % 3)];
                    const auto nb = m.facets_on_edge(x, y, f);
                    if (nb.size() == 1) {
                        const std::uint32_t g = nb[0];
                        done = m.swap_diagonal(f, c1, g, m.normal(g), 0.0, [&](const Tri& n1, const Tri& n2) {
                            return !collinear_exact(P[n1[0]], P[n1[1]], P[n1[2]]) &&
                                   !collinear_exact(P[n2[0]], P[n2[1]], P[n2[2]]);
                        });
                        if (done) {
                            ++swapped;
                            ++zero_area_swaps;
                            swap_pairs.push_back(f);
                            swap_pairs.push_back(g);
                            next.push_back(f);
                            next.push_back(g);
                        }
                    }
                }
                // The rule before session 9 for what is left of no area: it must go.
                if (!done && zero_area)
                    done = collapse(a, b, false);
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
    report.set_count("collapses_refused_moving", static_cast<double>(refused_moving));
    report.set_count("zero_area_swaps", static_cast<double>(zero_area_swaps));
    report.set_count("zero_area_forced_collapses", static_cast<double>(forced_collapses));
    report.set_count("unrevised", static_cast<double>(unrevised.size()));
    detail::report_totals(report, surface, out, removed, 0);
    result.surface = std::move(out);
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

} // namespace engine
