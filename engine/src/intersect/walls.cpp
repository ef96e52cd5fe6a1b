// Session 11: internal walls (thingi10k/42722). No CGAL here: the search is combinatorial (a
// linear system over GF(2)) and the acceptance test a generalized winding number in double.
#include "intersect/walls.h"

#include "intersect/arrangement.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <map>
#include <numeric>
#include <unordered_map>

namespace engine::intersect {

namespace {

// Van Oosterom & Strackee: the signed solid angle of triangle (a, b, c) seen from the origin.
double solid_angle(const Vec3& a, const Vec3& b, const Vec3& c)
{
    const double la = glm::length(a), lb = glm::length(b), lc = glm::length(c);
    const double num = glm::dot(a, glm::cross(b, c));
    const double den = la * lb * lc + glm::dot(a, b) * lc + glm::dot(b, c) * la + glm::dot(c, a) * lb;
    return 2.0 * std::atan2(num, den);
}

double facet_area(const std::vector<Vec3>& P, const Tri& t)
{
    return 0.5 * glm::length(glm::cross(P[t[1]] - P[t[0]], P[t[2]] - P[t[0]]));
}

// Rows of a GF(2) system as bit vectors of the unknowns plus one bit for the right-hand side.
struct Gf2System
{
    std::size_t n = 0, words = 0;
    std::vector<std::vector<std::uint64_t>> rows;

    explicit Gf2System(std::size_t unknowns) : n(unknowns), words((unknowns + 1 + 63) / 64) {}
    std::vector<std::uint64_t>& add_row()
    {
        rows.emplace_back(words, 0);
        return rows.back();
    }
    static void flip(std::vector<std::uint64_t>& r, std::size_t i) { r[i / 64] ^= std::uint64_t{1} << (i % 64); }
    static bool bit(const std::vector<std::uint64_t>& r, std::size_t i) { return (r[i / 64] >> (i % 64)) & 1u; }

    // Reduced row echelon form. Returns false if inconsistent; else a particular solution and a
    // basis of the null space (one vector per free unknown).
    bool solve(std::vector<char>& x, std::vector<std::vector<char>>& null_basis)
    {
        std::vector<std::size_t> pivot_col;
        std::size_t r = 0;
        for (std::size_t c = 0; c < n && r < rows.size(); ++c) {
            std::size_t p = r;
            while (p < rows.size() && !bit(rows[p], c))
                ++p;
            if (p == rows.size())
                continue;
            std::swap(rows[p], rows[r]);
            for (std::size_t i = 0; i < rows.size(); ++i)
                if (i != r && bit(rows[i], c))
                    for (std::size_t w = 0; w < words; ++w)
                        rows[i][w] ^= rows[r][w];
            pivot_col.push_back(c);
            ++r;
        }
        for (std::size_t i = r; i < rows.size(); ++i)
            if (bit(rows[i], n))
                return false;
        std::vector<char> is_pivot(n, 0);
        for (const auto c : pivot_col)
            is_pivot[c] = 1;
        x.assign(n, 0);
        for (std::size_t i = 0; i < r; ++i)
            x[pivot_col[i]] = bit(rows[i], n) ? 1 : 0;
        null_basis.clear();
        for (std::size_t c = 0; c < n; ++c) {
            if (is_pivot[c])
                continue;
            std::vector<char> v(n, 0);
            v[c] = 1;
            for (std::size_t i = 0; i < r; ++i)
                if (bit(rows[i], c))
                    v[pivot_col[i]] = 1;
            null_basis.push_back(std::move(v));
        }
        return true;
    }
};

} // namespace

WallSearch find_internal_walls(const std::vector<Vec3>& P, const std::vector<Tri>& tris,
                               const std::vector<char>& dead_in, const std::vector<std::uint64_t>& odd,
                               double diag)
{
    WallSearch out;
    if (odd.empty())
        return out;
    constexpr std::size_t kMaxRimEdges = 512, kMaxCandidates = 2048, kRings = 3;
    constexpr double kMaxWindingWork = 5e7; // wall facets x surface facets, per stage
    std::vector<char> dead = dead_in;
    dead.resize(tris.size(), 0);

    // Edge -> facets (live ones).
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> on_edge;
    on_edge.reserve(3 * tris.size());
    for (std::uint32_t f = 0; f < tris.size(); ++f) {
        if (dead[f])
            continue;
        const auto& t = tris[f];
        for (int c = 0; c < 3; ++c) {
            const auto a = t[static_cast<std::size_t>(c)], b = t[static_cast<std::size_t>((c + 1) % 3)];
            if (a != b)
                on_edge[edge_key(a, b)].push_back(f);
        }
    }
    const auto edges_of = [&](const Tri& t) {
        return std::array<std::uint64_t, 3>{edge_key(t[0], t[1]), edge_key(t[1], t[2]), edge_key(t[2], t[0])};
    };

    // Rims: connected components of the odd edges (by vertex).
    std::map<std::uint32_t, std::vector<std::uint32_t>> adj;
    for (const auto k : odd) {
        const auto a = static_cast<std::uint32_t>(k >> 32), b = static_cast<std::uint32_t>(k & 0xffffffffu);
        adj[a].push_back(b);
        adj[b].push_back(a);
    }
    std::map<std::uint32_t, char> seen;
    struct Wall
    {
        std::vector<std::uint32_t> facets, rim;
    };
    std::vector<Wall> found;
    for (const auto& [start, unused] : adj) {
        (void)unused;
        if (seen.count(start))
            continue;
        std::vector<std::uint32_t> comp{start};
        seen[start] = 1;
        for (std::size_t i = 0; i < comp.size(); ++i)
            for (const auto w : adj[comp[i]])
                if (seen.emplace(w, 1).second)
                    comp.push_back(w);
        // A boundary mod 2 has an even number of its edges at every vertex.
        std::vector<std::uint64_t> rim;
        bool even = true;
        for (const auto v : comp) {
            even = even && adj[v].size() % 2 == 0;
            for (const auto w : adj[v])
                if (v < w)
                    rim.push_back(edge_key(v, w));
        }
        ++out.rims;
        if (!even || rim.size() > kMaxRimEdges)
            continue;
        std::sort(rim.begin(), rim.end());

        // Candidates: the facets on the rim, then rings of edge neighbours, until some set of
        // them has exactly the rim as its boundary mod 2.
        std::vector<std::uint32_t> cand;
        std::unordered_map<std::uint32_t, std::size_t> index;
        const auto take = [&](std::uint32_t f) {
            if (!dead[f] && index.emplace(f, cand.size()).second)
                cand.push_back(f);
        };
        for (const auto k : rim)
            for (const auto f : on_edge[k])
                take(f);
        std::vector<char> best;
        for (std::size_t ring = 0; ring < kRings && cand.size() <= kMaxCandidates; ++ring) {
            if (ring > 0) {
                const std::size_t before = cand.size();
                for (std::size_t i = 0; i < before; ++i)
                    for (const auto k : edges_of(tris[cand[i]]))
                        for (const auto g : on_edge[k])
                            take(g);
                if (cand.size() == before || cand.size() > kMaxCandidates)
                    break;
            }
            // One equation per edge of a candidate: the candidates chosen on it must be odd in
            // number exactly on the rim.
            Gf2System sys(cand.size());
            std::unordered_map<std::uint64_t, std::size_t> row_of;
            for (std::size_t j = 0; j < cand.size(); ++j)
                for (const auto k : edges_of(tris[cand[j]])) {
                    if ((k >> 32) == (k & 0xffffffffu))
                        continue;
                    auto it = row_of.find(k);
                    if (it == row_of.end()) {
                        it = row_of.emplace(k, sys.rows.size()).first;
                        auto& row = sys.add_row();
                        if (std::binary_search(rim.begin(), rim.end(), k))
                            Gf2System::flip(row, cand.size());
                    }
                    Gf2System::flip(sys.rows[it->second], j);
                }
            std::vector<char> x;
            std::vector<std::vector<char>> basis;
            if (!sys.solve(x, basis))
                continue;
            // The least area among the solutions: exhaustive over a small null space, else
            // greedy (each basis vector taken while it lowers the area).
            std::vector<double> a(cand.size());
            for (std::size_t j = 0; j < cand.size(); ++j)
                a[j] = facet_area(P, tris[cand[j]]);
            const auto area_of = [&](const std::vector<char>& s) {
                double sum = 0.0;
                for (std::size_t j = 0; j < s.size(); ++j)
                    sum += s[j] ? a[j] : 0.0;
                return sum;
            };
            best = x;
            double best_area = area_of(best);
            if (basis.size() <= 12) {
                std::vector<char> cur = x;
                for (std::uint32_t g = 1; g < (1u << basis.size()); ++g) {
                    // Gray code: flip the basis vector of the lowest set bit of g.
                    const auto& v = basis[static_cast<std::size_t>(__builtin_ctz(g))];
                    for (std::size_t j = 0; j < cur.size(); ++j)
                        cur[j] ^= v[j];
                    const double ar = area_of(cur);
                    if (ar < best_area) {
                        best_area = ar;
                        best = cur;
                    }
                }
            } else {
                for (bool improved = true; improved;) {
                    improved = false;
                    for (const auto& v : basis) {
                        std::vector<char> cur = best;
                        for (std::size_t j = 0; j < cur.size(); ++j)
                            cur[j] ^= v[j];
                        const double ar = area_of(cur);
                        if (ar < best_area * (1.0 - 1e-12)) {
                            best_area = ar;
                            best = std::move(cur);
                            improved = true;
                        }
                    }
                }
            }
            break;
        }
        if (best.empty())
            continue;
        Wall w;
        for (std::size_t j = 0; j < cand.size(); ++j)
            if (best[j])
                w.facets.push_back(cand[j]);
        w.rim = std::move(comp);
        if (!w.facets.empty())
            found.push_back(std::move(w));
    }

    // Internal: with the walls gone, the surface around must be solid on both sides of every
    // wall facet (generalized winding number of all other live facets, at the centroid moved a
    // little off the facet each way). A missing face is not a wall: a cube without a facet has
    // the other five as its only "wall", with nothing on either side of them. All walls found
    // are taken out together (another rim left open would bend the winding number everywhere);
    // a wall that fails goes back and the others are tested again.
    std::vector<char> accepted(found.size(), 1);
    for (bool again = true; again;) {
        again = false;
        double work = 0.0;
        for (std::size_t i = 0; i < found.size(); ++i)
            for (const auto f : found[i].facets) {
                dead[f] = accepted[i];
                work += accepted[i] ? static_cast<double>(tris.size()) : 0.0;
            }
        if (work > kMaxWindingWork) {
            std::fill(accepted.begin(), accepted.end(), 0);
            out.refused += found.size();
            break;
        }
        for (std::size_t i = 0; i < found.size() && !again; ++i) {
            if (!accepted[i])
                continue;
            bool inside = true;
            for (const auto f : found[i].facets) {
                const Tri& t = tris[f];
                const Vec3 n2 = glm::cross(P[t[1]] - P[t[0]], P[t[2]] - P[t[0]]);
                const double l2 = glm::length(n2);
                if (l2 == 0.0)
                    continue; // zero area: no sides to test (the union drops it anyway)
                const double longest = std::max({glm::length(P[t[1]] - P[t[0]]), glm::length(P[t[2]] - P[t[1]]),
                                                 glm::length(P[t[0]] - P[t[2]])});
                const double delta = std::min(1e-4 * diag, 1e-3 * l2 / longest);
                const Vec3 c = (P[t[0]] + P[t[1]] + P[t[2]]) / 3.0;
                for (const double side : {1.0, -1.0}) {
                    const Vec3 q = c + (side * delta / l2) * n2;
                    double wn = 0.0;
                    for (std::uint32_t g = 0; g < tris.size(); ++g)
                        if (!dead[g])
                            wn += solid_angle(P[tris[g][0]] - q, P[tris[g][1]] - q, P[tris[g][2]] - q);
                    wn /= 4.0 * M_PI;
                    if (!std::isfinite(wn) || std::abs(wn - std::round(wn)) > 0.25 || std::lround(wn) < 1)
                        inside = false;
                }
                if (!inside)
                    break;
            }
            if (!inside) {
                accepted[i] = 0;
                ++out.refused;
                again = true;
            }
        }
    }
    for (std::size_t i = 0; i < found.size(); ++i) {
        if (!accepted[i])
            continue;
        for (const auto f : found[i].facets)
            out.area += facet_area(P, tris[f]);
        out.facets.insert(out.facets.end(), found[i].facets.begin(), found[i].facets.end());
        out.rim_vertices.insert(out.rim_vertices.end(), found[i].rim.begin(), found[i].rim.end());
        out.rim_offsets.push_back(static_cast<std::uint32_t>(out.rim_vertices.size()));
        ++out.walls;
    }
    if (!out.rim_offsets.empty())
        out.rim_offsets.insert(out.rim_offsets.begin(), 0u);
    std::sort(out.facets.begin(), out.facets.end());
    return out;
}

} // namespace engine::intersect
