// Session 13: the last pass of the intersections stage. A sliver (a facet whose height over its
// longest edge is below a fraction of the diagonal) has a corner that TetGen's small-feature
// test (-T, 1e-8 of the bounding box) sees on that edge. Where the facet across that edge lies
// in the same plane, flipping the edge removes the near-contact without moving any point.
#include "intersect/arrangement.h"
#include "intersect/stars.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <set>

namespace engine::intersect {

namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using P2 = K::Point_2;
using P3 = K::Point_3;

// Height over the longest edge (2 area / longest edge), and the corner opposite that edge.
double height_of(const std::vector<Vec3>& V, const Tri& t, int* longest = nullptr)
{
    double l = -1;
    int k = 0;
    for (int i = 0; i < 3; ++i) {
        const double li = glm::length(V[t[static_cast<std::size_t>((i + 1) % 3)]] - V[t[static_cast<std::size_t>(i)]]);
        if (li > l) {
            l = li;
            k = i;
        }
    }
    if (longest)
        *longest = k;
    const double a = glm::length(glm::cross(V[t[1]] - V[t[0]], V[t[2]] - V[t[0]]));
    return l > 0 ? a / l : 0.0;
}

} // namespace

SliverFlipOutcome flip_slivers(const std::vector<Vec3>& V, std::vector<Tri>& T, const std::vector<std::uint32_t>& part,
                               const std::set<std::uint64_t>& curve, const std::vector<char>& frozen0,
                               double min_height, double plane_tol, int max_passes, Progress& progress)
{
    SliverFlipOutcome out;
    for (const auto& t : T)
        if (height_of(V, t) < min_height)
            ++out.slivers_before;
    out.slivers_after = out.slivers_before;
    if (out.slivers_before == 0)
        return out;
    const std::vector<Tri> T0 = T;
    std::vector<char> frozen = frozen0;
    frozen.resize(T.size(), 0);
    // Up to three attempts: a flip whose new facets cross another facet (exact check at the
    // end) freezes the facets involved and the pass runs again from the input.
    for (int attempt = 0; attempt < 3; ++attempt) {
        T = T0;
        VertexStars stars(V.size(), T);
        std::vector<char> changed(T.size(), 0);
        std::vector<std::uint32_t> flipped; // pairs
        std::size_t crease = 0, on_curve = 0, other = 0;
        auto try_flip = [&](std::uint32_t f) {
            int i = 0;
            const double h_f = height_of(V, T[f], &i);
            const std::uint32_t a = T[f][static_cast<std::size_t>(i)], b = T[f][static_cast<std::size_t>((i + 1) % 3)],
                                c = T[f][static_cast<std::size_t>((i + 2) % 3)];
            if (curve.count(edge_key(a, b))) {
                ++on_curve;
                return false;
            }
            const auto ab = stars.with_edge(T, a, b);
            const std::uint32_t g = ab.size() != 2 ? invalid_id : ab[0] != f ? ab[0] : ab[1];
            if (g == invalid_id || g == f || frozen[g] || part[f] != part[g]) {
                ++other;
                return false;
            }
            const std::uint32_t d = apex_across(T[g], a, b);
            // The new edge must not exist (no third facet on it).
            if (d == invalid_id || d == c || !stars.with_edge(T, c, d).empty()) {
                ++other;
                return false;
            }
            // Same plane: exactly, or the two surfaces (abc + bad against adc + dbc) at most
            // plane_tol apart, which is the distance of the lines ab and cd (6 vol / |ab x cd|).
            const P3 pa(V[a].x, V[a].y, V[a].z), pb(V[b].x, V[b].y, V[b].z), pc(V[c].x, V[c].y, V[c].z),
                pd(V[d].x, V[d].y, V[d].z);
            if (CGAL::orientation(pa, pb, pc, pd) != CGAL::COPLANAR) {
                const Vec3 n = glm::cross(V[b] - V[a], V[d] - V[c]);
                const double ln = glm::length(n);
                if (!(ln > 0) || std::abs(glm::dot(V[c] - V[a], n)) / ln > plane_tol) {
                    ++crease;
                    return false;
                }
            }
            // No fold, no degenerate facet: in the projection along the dominant axis of the
            // larger facet's normal (dropping a coordinate is exact), g and both new facets turn
            // strictly the same way, f the same way or not at all (c on ab).
            const Vec3 ng = glm::cross(V[a] - V[b], V[d] - V[b]);
            const Vec3 an = glm::abs(ng);
            const int axis = an.x >= an.y && an.x >= an.z ? 0 : (an.y >= an.z ? 1 : 2);
            auto p2 = [&](std::uint32_t v) {
                const Vec3& p = V[v];
                return axis == 0 ? P2(p.y, p.z) : axis == 1 ? P2(p.z, p.x) : P2(p.x, p.y);
            };
            const P2 qa = p2(a), qb = p2(b), qc = p2(c), qd = p2(d);
            const auto s = CGAL::orientation(qb, qa, qd);
            if (s == CGAL::COLLINEAR) {
                ++other;
                return false;
            }
            const auto sf = CGAL::orientation(qa, qb, qc);
            if ((sf != s && sf != CGAL::COLLINEAR) || CGAL::orientation(qa, qd, qc) != s ||
                CGAL::orientation(qd, qb, qc) != s) {
                ++other;
                return false;
            }
            const Tri nf{a, d, c}, ng2{d, b, c};
            const double before = std::min(h_f, height_of(V, T[g]));
            if (!(std::min(height_of(V, nf), height_of(V, ng2)) > before)) {
                ++other;
                return false;
            }
            stars.flip(T, f, g, a, b, c, d);
            changed[f] = changed[g] = 1;
            flipped.push_back(f);
            flipped.push_back(g);
            return true;
        };
        std::size_t flips = 0;
        for (int pass = 0; pass < max_passes; ++pass) {
            progress.throw_if_stopped();
            crease = on_curve = other = 0;
            std::size_t now = 0;
            for (std::uint32_t f = 0; f < T.size(); ++f)
                if (!frozen[f] && height_of(V, T[f]) < min_height && try_flip(f))
                    ++now;
            flips += now;
            ++out.passes;
            if (now == 0)
                break;
        }
        out.refused_crease = crease;
        out.refused_curve = on_curve;
        out.refused_other = other;
        if (flips == 0) {
            T = T0;
            out.flips = 0;
            break;
        }
        // Exact check of every changed facet against all others, on the coordinates as they are.
        std::vector<std::uint32_t> bad;
        for (std::uint32_t f = 0; f < T.size(); ++f)
            if (changed[f] && degenerate(V, T[f]))
                bad.push_back(f);
        for (const auto& [f, g] : self_intersections(V, T, &changed)) {
            bad.push_back(f);
            bad.push_back(g);
        }
        if (bad.empty()) {
            out.flips = flips;
            out.flipped = std::move(flipped);
            break;
        }
        // Freeze the pairs that took part in the bad facets, and start again.
        ++out.retries;
        std::set<std::uint32_t> b(bad.begin(), bad.end());
        for (std::size_t k = 0; k + 1 < flipped.size(); k += 2)
            if (b.count(flipped[k]) || b.count(flipped[k + 1]))
                frozen[flipped[k]] = frozen[flipped[k + 1]] = 1;
        for (const auto f : bad)
            frozen[f] = 1;
        T = T0;
        out.flips = 0;
        out.reverted = attempt == 2;
    }
    out.slivers_after = 0;
    for (const auto& t : T)
        if (height_of(V, t) < min_height)
            ++out.slivers_after;
    return out;
}

} // namespace engine::intersect
