#include "engine/repair/gaps.h"

#include <algorithm>
#include <deque>
#include <cstdio>
#include <cstdlib>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <unordered_map>
#include <unordered_set>

#include "detail/crossing.h"
#include "detail/surface_ops.h"
#include "engine/core/predicates.h"
#include "engine/core/edges.h"
#include "core/detail/cell_index.h"

namespace engine {

namespace {

using detail::edge_key;

// A gap: gap edge i runs v[i] -> v[i+1] (the direction a new facet would traverse it) and is
// an edge of facet[i].
struct Loop
{
    std::vector<std::uint32_t> v, facet;
    bool undirected = false; // found by undirected_cycles(): a hole fill must pass the checks
};

struct LoopSet
{
    std::vector<Loop> loops;
    std::vector<std::uint32_t> open_edges; // vertex pairs of edges in no closed loop
    std::vector<std::uint8_t> flip;        // internal orientation parity per facet
    std::vector<std::uint64_t> edge_keys;  // every edge of the surface, sorted (edge_key)
};

// A loop through the same vertex twice (a figure 8) becomes two loops there, recursively.
void split_simple(Loop loop, std::vector<Loop>& out)
{
    std::vector<Loop> work{std::move(loop)};
    while (!work.empty()) {
        Loop l = std::move(work.back());
        work.pop_back();
        const std::size_t m = l.v.size();
        std::size_t i0 = m, j0 = m;
        std::unordered_map<std::uint32_t, std::size_t> seen;
        for (std::size_t i = 0; i < m && i0 == m; ++i) {
            const auto [it, fresh] = seen.insert({l.v[i], i});
            if (!fresh) {
                i0 = it->second;
                j0 = i;
            }
        }
        if (i0 == m) {
            if (m >= 3)
                out.push_back(std::move(l));
            continue;
        }
        Loop a, b;
        for (std::size_t k = i0; k < j0; ++k) {
            a.v.push_back(l.v[k]);
            a.facet.push_back(l.facet[k]);
        }
        for (std::size_t k = j0; k < m + i0; ++k) {
            b.v.push_back(l.v[k % m]);
            b.facet.push_back(l.facet[k % m]);
        }
        work.push_back(std::move(a));
        work.push_back(std::move(b));
    }
}

// A gap edge: from -> to is the direction a new facet traverses it; facet is the facet it is an
// edge of.
struct Half
{
    std::uint32_t from, to, facet;
};

// The edges a directed walk leaves in open chains, taken as an undirected graph: every simple
// cycle in it becomes a loop, run the way most of its edges run. A facet whose internal parity
// disagrees with its neighbours' around a hole (parity is propagated breadth-first, so on a
// non-orientable patch, or on a piece the fan split cut off, one edge of the rim points the other
// way) stops the directed walk at that edge although the rim is closed (`trimesh/bunny.ply.stl`).
// The fill then follows the majority; `orient` settles the facets across the reversed edges.
// Cycles with more than a few edges against them are not taken (below). Edges on no cycle stay
// open chains.
constexpr std::size_t kMaxAgainst = 2; // edges of a cycle that may run against it

void undirected_cycles(const std::vector<Half>& half, const std::vector<std::size_t>& rest,
                       LoopSet& out)
{
    if (rest.empty())
        return;
    std::unordered_map<std::uint32_t, std::vector<std::size_t>> at; // vertex -> its edges (in rest)
    for (std::size_t i = 0; i < rest.size(); ++i) {
        at[half[rest[i]].from].push_back(i);
        at[half[rest[i]].to].push_back(i);
    }
    std::vector<char> state(rest.size(), 0); // 0 free, 1 on the path, 2 done (in a cycle or dead)
    std::vector<char> dead(rest.size(), 0);
    std::unordered_map<std::uint32_t, std::size_t> on_path; // vertex -> its index in path_v
    std::vector<std::uint32_t> path_v;
    std::vector<std::size_t> path_e;
    for (std::size_t s0 = 0; s0 < rest.size(); ++s0) {
        if (state[s0] != 0)
            continue;
        path_v.assign(1, half[rest[s0]].from);
        path_e.clear();
        on_path.clear();
        on_path[path_v[0]] = 0;
        while (!path_v.empty()) {
            const std::uint32_t cur = path_v.back();
            // The next edge: a free one at cur, one that leaves cur first (the majority direction
            // of a rim with one reversed edge).
            std::size_t pick = rest.size();
            for (const std::size_t i : at[cur]) {
                if (state[i] != 0)
                    continue;
                if (pick == rest.size() || (half[rest[i]].from == cur && half[rest[pick]].from != cur))
                    pick = i;
            }
            if (pick == rest.size()) { // dead end: step back, the edge behind is on no cycle
                if (path_e.empty())
                    break;
                state[path_e.back()] = 2;
                dead[path_e.back()] = 1;
                path_e.pop_back();
                on_path.erase(cur);
                path_v.pop_back();
                continue;
            }
            const Half& e = half[rest[pick]];
            const std::uint32_t next = e.from == cur ? e.to : e.from;
            state[pick] = 1;
            const auto hit = on_path.find(next);
            if (hit == on_path.end()) {
                on_path[next] = path_v.size();
                path_v.push_back(next);
                path_e.push_back(pick);
                continue;
            }
            // A cycle: path_v[j..] back to next.
            const std::size_t j = hit->second;
            std::vector<std::size_t> cyc(path_e.begin() + static_cast<std::ptrdiff_t>(j), path_e.end());
            cyc.push_back(pick);
            std::vector<std::uint32_t> cv(path_v.begin() + static_cast<std::ptrdiff_t>(j), path_v.end());
            std::size_t forward = 0;
            for (std::size_t k = 0; k < cyc.size(); ++k)
                forward += half[rest[cyc[k]]].from == cv[k] ? 1 : 0;
            for (std::size_t k = j + 1; k < path_v.size(); ++k)
                on_path.erase(path_v[k]);
            path_v.resize(j + 1);
            path_e.resize(j);
            for (const std::size_t i : cyc)
                state[i] = 2;
            const std::size_t against = std::min(forward, cyc.size() - forward);
            // Two edges between the same two vertices have no area to cover. A cycle with more
            // edges against it than a disagreeing piece of rim gives is no rim: open chains of
            // touching parts (motorBike) close into cycles a third of whose edges run the other
            // way, and covering those covered the gaps between parts (+1.9 area, 66 k facets).
            if (cyc.size() < 3 || against > kMaxAgainst) {
                for (const std::size_t i : cyc)
                    dead[i] = 1;
                continue;
            }
            Loop loop;
            loop.undirected = true;
            const bool reverse = 2 * forward < cyc.size();
            for (std::size_t k = 0; k < cyc.size(); ++k) {
                const std::size_t kk = reverse ? cyc.size() - 1 - k : k;
                loop.v.push_back(reverse ? cv[(kk + 1) % cv.size()] : cv[kk]);
                loop.facet.push_back(half[rest[cyc[kk]]].facet);
            }
            out.loops.push_back(std::move(loop));
        }
        for (const std::size_t i : path_e) // what is left on the path when the walk ends
            dead[i] = 1, state[i] = 2;
    }
    for (std::size_t i = 0; i < rest.size(); ++i)
        if (dead[i] || state[i] != 2) {
            out.open_edges.push_back(half[rest[i]].from);
            out.open_edges.push_back(half[rest[i]].to);
        }
}

LoopSet find_loops(const IndexedSoup& s, const EdgeTable& table)
{
    const auto& T = s.triangles;
    const detail::Adjacency adj = detail::pair_edges(s, table, false);
    LoopSet out;
    out.flip = detail::propagate_parity(s, adj);
    // The table's edges are sorted by (v0, v1), which is edge_key order: the fill's "is this an
    // edge already" look-ups use them instead of sorting the edges again.
    out.edge_keys.reserve(table.size());
    for (const auto& e : table.edges)
        out.edge_keys.push_back(edge_key(e.v0, e.v1));
    std::vector<Half> half;
    for (std::uint32_t f = 0; f < T.size(); ++f) {
        if (detail::has_repeated_vertex(T[f]))
            continue;
        for (std::uint32_t c = 0; c < 3; ++c)
            if (adj.across[3 * f + c] == invalid_id) {
                std::uint32_t x = T[f][c], y = T[f][(c + 1) % 3];
                if (out.flip[f])
                    std::swap(x, y);
                half.push_back({y, x, f}); // the gap runs against its facet
            }
    }
    std::sort(half.begin(), half.end(), [](const Half& a, const Half& b) {
        return a.from < b.from || (a.from == b.from && a.facet < b.facet);
    });
    std::vector<char> used(half.size(), 0);
    auto outgoing = [&](std::uint32_t v) -> std::size_t {
        auto it = std::lower_bound(half.begin(), half.end(), v,
                                   [](const Half& h, std::uint32_t x) { return h.from < x; });
        for (; it != half.end() && it->from == v; ++it)
            if (!used[static_cast<std::size_t>(it - half.begin())])
                return static_cast<std::size_t>(it - half.begin());
        return half.size();
    };
    std::vector<std::size_t> rest, walked; // half edges of chains the directed walk left open
    for (std::size_t h0 = 0; h0 < half.size(); ++h0) {
        if (used[h0])
            continue;
        Loop loop;
        std::size_t h = h0;
        bool closed = false;
        walked.clear();
        while (true) {
            used[h] = 1;
            walked.push_back(h);
            loop.v.push_back(half[h].from);
            loop.facet.push_back(half[h].facet);
            const std::uint32_t next_v = half[h].to;
            if (next_v == half[h0].from) {
                closed = true;
                break;
            }
            h = outgoing(next_v);
            if (h == half.size())
                break;
        }
        if (closed && loop.v.size() >= 3)
            split_simple(std::move(loop), out.loops);
        else {
            rest.insert(rest.end(), walked.begin(), walked.end());
        }
    }
    undirected_cycles(half, rest, out);
    return out;
}

double angle_between(const Vec3& a, const Vec3& b)
{
    const double la = glm::length(a), lb = glm::length(b);
    if (!(la > 0.0) || !(lb > 0.0))
        return 0.0;
    return std::acos(std::clamp(glm::dot(a, b) / (la * lb), -1.0, 1.0));
}

struct LoopShape
{
    double perimeter = 0.0, area = 0.0, mean_edge = 0.0, shortest = 0.0;
    double width() const { return perimeter > 0.0 ? 2.0 * area / perimeter : 0.0; }
};

LoopShape shape_of(const std::vector<Vec3>& P, const std::vector<std::uint32_t>& v)
{
    LoopShape sh;
    sh.shortest = std::numeric_limits<double>::max();
    Vec3 vec(0.0);
    const Vec3 o = P[v[0]];
    for (std::size_t i = 0; i < v.size(); ++i) {
        const Vec3& a = P[v[i]];
        const Vec3& b = P[v[(i + 1) % v.size()]];
        const double l = glm::length(b - a);
        sh.perimeter += l;
        sh.shortest = std::min(sh.shortest, l);
        vec += glm::cross(a - o, b - o);
    }
    sh.area = 0.5 * glm::length(vec);
    sh.mean_edge = sh.perimeter / static_cast<double>(v.size());
    return sh;
}

// The working surface of the stage: triangles that grow, and a vertex union-find for merges.
struct Work
{
    IndexedSoup s;
    detail::UnionFind uf{0};
    std::vector<std::uint8_t> flip; // internal orientation of each facet (new facets: 0)
    std::vector<std::uint64_t> sorted_edges;     // edges of the input surface, sorted
    std::unordered_set<std::uint64_t> new_edges; // edges made since
    bool edges_built = false;
    std::vector<std::uint64_t>* journal = nullptr; // edges first made since, for a rollback
    void add_edge(std::uint32_t a, std::uint32_t b)
    {
        if (edges_built && new_edges.insert(edge_key(a, b)).second && journal)
            journal->push_back(edge_key(a, b));
    }

    std::uint32_t rep(std::uint32_t v) { return uf.find(v); }
    Vec3 oriented_normal(std::uint32_t f) const
    {
        if (f >= s.triangles.size())
            return Vec3(0.0); // a bridge between two loops has no facet
        const Vec3 n = detail::unit_or_zero(detail::facet_cross(s.positions, s.triangles[f]));
        return f < flip.size() && flip[f] ? -n : n;
    }
    std::uint32_t add_facet(const Tri& t, std::uint32_t like)
    {
        s.triangles.push_back(t);
        s.part.push_back(s.part[like]);
        s.source_facet.push_back(s.source_facet[like]);
        flip.push_back(like < flip.size() ? flip[like] : 0);
        for (int c = 0; c < 3; ++c)
            add_edge(t[static_cast<std::size_t>(c)], t[static_cast<std::size_t>((c + 1) % 3)]);
        return static_cast<std::uint32_t>(s.triangles.size() - 1);
    }
    //! sorted_edges must hold the edges of s (LoopSet::edge_keys) before the first call.
    bool has_edge(std::uint32_t a, std::uint32_t b)
    {
        const auto k = edge_key(a, b);
        return std::binary_search(sorted_edges.begin(), sorted_edges.end(), k) || new_edges.count(k) != 0;
    }
};

// Fill triangles (loop-local indices, in loop order) by Liepa-style dynamic programming.
// adj_normal[i] = oriented normal of the facet on loop edge i (zero for a chord made by
// triangulate_split, which has no facet yet).
std::vector<std::array<std::uint32_t, 3>> triangulate_dp(Work& w, const Loop& loop,
                                                         const std::vector<Vec3>& adj_normal)
{
    const auto& P = w.s.positions;
    const std::size_t m = loop.v.size();
    const LoopShape sh = shape_of(P, loop.v);
    const double big = 1e3 * sh.perimeter * sh.perimeter + 1.0;
    auto weight = [&](std::size_t i, std::size_t k, std::size_t j) {
        const std::uint32_t a = loop.v[i], b = loop.v[k], c = loop.v[j];
        if (a == b || b == c || a == c)
            return big * 10.0;
        const Vec3 n = glm::cross(P[b] - P[a], P[c] - P[a]);
        const double area = 0.5 * glm::length(n);
        const double l2 = glm::dot(P[b] - P[a], P[b] - P[a]) + glm::dot(P[c] - P[b], P[c] - P[b]) +
                          glm::dot(P[a] - P[c], P[a] - P[c]);
        double cost = area + 0.1 * l2;
        if (!(area > 1e-12 * l2) || collinear_exact(P[a], P[b], P[c]))
            cost += big;
        else if (area < 1e-6 * l2)
            cost += 0.1 * big; // a sliver only if nothing else fits
        const Vec3 nu = detail::unit_or_zero(n);
        if (k == i + 1 && glm::dot(nu, adj_normal[i]) < -0.2)
            cost += big;
        if (j == k + 1 && glm::dot(nu, adj_normal[k]) < -0.2)
            cost += big;
        if (i == 0 && j == m - 1 && glm::dot(nu, adj_normal[m - 1]) < -0.2)
            cost += big;
        return cost;
    };
    auto diagonal_cost = [&](std::size_t i, std::size_t j) {
        if (j == i + 1 || (i == 0 && j == m - 1))
            return 0.0;
        if (loop.v[i] == loop.v[j] || w.has_edge(loop.v[i], loop.v[j]))
            return big; // an edge that exists already would become non-manifold
        return 0.0;
    };
    std::vector<double> W(m * m, 0.0);
    std::vector<std::uint32_t> K(m * m, 0);
    for (std::size_t len = 2; len < m; ++len)
        for (std::size_t i = 0; i + len < m; ++i) {
            const std::size_t j = i + len;
            double best = std::numeric_limits<double>::max();
            std::uint32_t bk = static_cast<std::uint32_t>(i + 1);
            for (std::size_t k = i + 1; k < j; ++k) {
                const double c = W[i * m + k] + W[k * m + j] + weight(i, k, j);
                if (c < best) {
                    best = c;
                    bk = static_cast<std::uint32_t>(k);
                }
            }
            W[i * m + j] = best + diagonal_cost(i, j);
            K[i * m + j] = bk;
        }
    std::vector<std::array<std::uint32_t, 3>> tris;
    std::vector<std::pair<std::size_t, std::size_t>> stack{{0, m - 1}};
    while (!stack.empty()) {
        const auto [i, j] = stack.back();
        stack.pop_back();
        if (j < i + 2)
            continue;
        const std::size_t k = K[i * m + j];
        tris.push_back({static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(k),
                        static_cast<std::uint32_t>(j)});
        stack.push_back({i, k});
        stack.push_back({k, j});
    }
    return tris;
}

// Ear clipping in the loop's best-fit (Newell) plane, for big loops.
std::vector<std::array<std::uint32_t, 3>> triangulate_ears(const Work& w, const Loop& loop)
{
    const auto& P = w.s.positions;
    const std::size_t m = loop.v.size();
    Vec3 n(0.0);
    for (std::size_t i = 0; i < m; ++i) {
        const Vec3& a = P[loop.v[i]];
        const Vec3& b = P[loop.v[(i + 1) % m]];
        n += glm::cross(a, b);
    }
    n = detail::unit_or_zero(n);
    Vec3 u = std::abs(n.x) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    u = detail::unit_or_zero(u - n * glm::dot(u, n));
    const Vec3 v2 = glm::cross(n, u);
    std::vector<double> x(m), y(m);
    for (std::size_t i = 0; i < m; ++i) {
        x[i] = glm::dot(P[loop.v[i]], u);
        y[i] = glm::dot(P[loop.v[i]], v2);
    }
    auto cross2 = [&](std::size_t a, std::size_t b, std::size_t c) {
        return (x[b] - x[a]) * (y[c] - y[a]) - (y[b] - y[a]) * (x[c] - x[a]);
    };
    std::vector<std::size_t> idx(m);
    for (std::size_t i = 0; i < m; ++i)
        idx[i] = i;
    std::vector<std::array<std::uint32_t, 3>> tris;
    while (idx.size() > 3) {
        const std::size_t k = idx.size();
        std::size_t best = k;
        double best_score = -std::numeric_limits<double>::max();
        for (std::size_t e = 0; e < k; ++e) {
            const std::size_t a = idx[(e + k - 1) % k], b = idx[e], c = idx[(e + 1) % k];
            const double cr = cross2(a, b, c);
            double score = cr;
            bool ear = cr > 0.0;
            for (std::size_t q = 0; q < k && ear; ++q) {
                const std::size_t p = idx[q];
                if (p == a || p == b || p == c)
                    continue;
                if (cross2(a, b, p) >= 0 && cross2(b, c, p) >= 0 && cross2(c, a, p) >= 0)
                    ear = false;
            }
            if (ear)
                score += 1e300;
            if (score > best_score) {
                best_score = score;
                best = e;
            }
            if (ear)
                break;
        }
        const std::size_t a = idx[(best + k - 1) % k], b = idx[best], c = idx[(best + 1) % k];
        tris.push_back({static_cast<std::uint32_t>(a), static_cast<std::uint32_t>(b),
                        static_cast<std::uint32_t>(c)});
        idx.erase(idx.begin() + static_cast<std::ptrdiff_t>(best));
    }
    tris.push_back({static_cast<std::uint32_t>(idx[0]), static_cast<std::uint32_t>(idx[1]),
                    static_cast<std::uint32_t>(idx[2])});
    return tris;
}

// Big loops: cut along the shortest chord that halves the loop (index distance between m/4 and
// 3m/4, not an edge already, not through a repeated node), recursively, until the pieces are
// small enough for the dynamic programme. O(m²) for the chord searches plus O(m · piece²) for
// the pieces, where the programme alone is O(m³): subdividing a model doubles its loops' nodes,
// and the fill's cost must grow like the facet count (4x), not 8x.
std::vector<std::array<std::uint32_t, 3>> triangulate_split(Work& w, const Loop& loop,
                                                            std::size_t max_piece)
{
    const auto& P = w.s.positions;
    std::vector<std::array<std::uint32_t, 3>> out;
    struct Piece
    {
        std::vector<std::uint32_t> idx; // indices into loop.v
        std::vector<Vec3> normal;       // per piece edge
    };
    std::vector<Piece> work(1);
    for (std::size_t i = 0; i < loop.v.size(); ++i) {
        work[0].idx.push_back(static_cast<std::uint32_t>(i));
        work[0].normal.push_back(w.oriented_normal(loop.facet[i]));
    }
    while (!work.empty()) {
        Piece pc = std::move(work.back());
        work.pop_back();
        const std::size_t m = pc.idx.size();
        std::size_t bi = m, bj = m;
        if (m > max_piece) {
            // Vector areas of sub-loops from prefix sums: piece i..j = S[j] - S[i] + p_j x p_i.
            // A chord outside the loop (a concave one) gives pieces facing against the loop or
            // covering more than it: refused.
            auto p = [&](std::size_t k) { return P[loop.v[pc.idx[k % m]]]; };
            std::vector<Vec3> S(m + 1, Vec3(0.0));
            for (std::size_t k = 0; k < m; ++k)
                S[k + 1] = S[k] + glm::cross(p(k), p(k + 1));
            const Vec3 whole = S[m];
            const double whole_len = glm::length(whole);
            double best = std::numeric_limits<double>::max();
            for (std::size_t i = 0; i < m; ++i)
                for (std::size_t d = m / 4; d <= 3 * m / 4; ++d) {
                    const std::size_t j = i + d;
                    if (j >= m)
                        break;
                    const std::uint32_t a = loop.v[pc.idx[i]], b = loop.v[pc.idx[j]];
                    const double l = glm::length(P[b] - P[a]);
                    if (a == b || !(l < best) || w.has_edge(a, b))
                        continue;
                    const Vec3 va = S[j] - S[i] + glm::cross(p(j), p(i));
                    const Vec3 vb = whole - va;
                    if (whole_len > 0.0 && (glm::dot(va, whole) <= 0.0 || glm::dot(vb, whole) <= 0.0 ||
                                            glm::length(va) + glm::length(vb) > 1.05 * whole_len))
                        continue;
                    best = l;
                    bi = i;
                    bj = j;
                }
        }
        if (bi == m) {
            // Small enough, or no chord: triangulate the piece as a loop of its own.
            Loop sub;
            for (const auto k : pc.idx) {
                sub.v.push_back(loop.v[k]);
                sub.facet.push_back(loop.facet[k]);
            }
            auto tris = m <= std::max<std::size_t>(max_piece, 3) ? triangulate_dp(w, sub, pc.normal)
                                                                  : triangulate_ears(w, sub);
            for (const auto& t : tris)
                out.push_back({pc.idx[t[0]], pc.idx[t[1]], pc.idx[t[2]]});
            continue;
        }
        Piece a, b; // a: bi .. bj (chord bj -> bi closes it), b: bj .. bi (chord bi -> bj)
        for (std::size_t k = bi; k <= bj; ++k) {
            a.idx.push_back(pc.idx[k]);
            a.normal.push_back(k == bj ? Vec3(0.0) : pc.normal[k]);
        }
        for (std::size_t k = bj; k <= bi + m; ++k) { // bj .. m-1, 0 .. bi (bi < bj)
            const std::size_t kk = k % m;
            b.idx.push_back(pc.idx[kk]);
            b.normal.push_back(kk == bi ? Vec3(0.0) : pc.normal[kk]);
        }
        work.push_back(std::move(a));
        work.push_back(std::move(b));
    }
    return out;
}

using detail::facets_cross; // detail/crossing.h

// Facets of the surface bucketed by a hashed uniform grid, for "which facets come near this
// box" during the fill check. Built once per stage, and only if a hole is filled.
class FacetHash
{
public:
    //! The first \p count facets of \p s, only those whose box meets one of \p regions (a fill
    //! lies in the convex hull of its loop, so the loops' boxes bound what it can cross).
    FacetHash(const IndexedSoup& s, std::size_t count, const std::vector<Box3>& regions)
    {
        const auto& P = s.positions;
        double edge = 0.0;
        for (std::size_t f = 0; f < count; ++f)
            edge += glm::length(P[s.triangles[f][1]] - P[s.triangles[f][0]]);
        cell_ = std::max(2.0 * edge / static_cast<double>(std::max<std::size_t>(1, count)), 1e-300);
        const bool all = regions.size() > 256; // testing every box would cost more than it saves
        for (std::size_t f = 0; f < count; ++f) {
            bool in = all;
            if (!in) {
                Box3 b;
                for (const auto v : s.triangles[f])
                    b.add(P[v]);
                for (const auto& r : regions)
                    if (b.min.x <= r.max.x && b.max.x >= r.min.x && b.min.y <= r.max.y && b.max.y >= r.min.y &&
                        b.min.z <= r.max.z && b.max.z >= r.min.z) {
                        in = true;
                        break;
                    }
            }
            if (in)
                insert(s, static_cast<std::uint32_t>(f));
        }
    }
    void insert(const IndexedSoup& s, std::uint32_t f)
    {
        Box3 b;
        for (const auto v : s.triangles[f])
            b.add(s.positions[v]);
        // A facet over too many cells goes to one "big" bucket that every query visits.
        if (!cells(b, 64, [&](std::uint64_t k) { cells_[k].push_back(f); }))
            cells_[big_key].push_back(f);
    }
    //! Facets whose cells meet the box (each once).
    std::vector<std::uint32_t> near(const Box3& b) const
    {
        std::vector<std::uint32_t> out;
        auto take = [&](std::uint64_t k) {
            const auto it = cells_.find(k);
            if (it != cells_.end())
                out.insert(out.end(), it->second.begin(), it->second.end());
        };
        take(big_key);
        if (!cells(b, 4096, take))
            for (const auto& [k, fs] : cells_) // a box over too many cells: every facet
                out.insert(out.end(), fs.begin(), fs.end());
        std::sort(out.begin(), out.end());
        out.erase(std::unique(out.begin(), out.end()), out.end());
        return out;
    }

private:
    static constexpr std::uint64_t big_key = 0xffffffffffffffffull;
    double cell_ = 1.0;
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells_;
    // Calls f for every cell of the box; false (and no call) if it spans more than `limit`.
    template <class F>
    bool cells(const Box3& b, long long limit, F f) const
    {
        const auto lo = [&](double x) { return ::engine::detail::cell_floor(x / cell_); };
        const long long x0 = lo(b.min.x), y0 = lo(b.min.y), z0 = lo(b.min.z);
        const long long x1 = lo(b.max.x), y1 = lo(b.max.y), z1 = lo(b.max.z);
        const long long nx = x1 - x0 + 1, ny = y1 - y0 + 1, nz = z1 - z0 + 1;
        if (nx <= 0 || ny <= 0 || nz <= 0 || nx > limit || ny > limit || nz > limit || nx * ny * nz > limit)
            return false;
        for (long long x = x0; x <= x1; ++x)
            for (long long y = y0; y <= y1; ++y)
                for (long long z = z0; z <= z1; ++z)
                    f(detail::cell_key(x, y, z));
        return true;
    }
};

// Liepa's refinement: split fill facets by their centroid where the centroid is farther from
// each corner than the local edge size, then flip patch edges towards Delaunay (Lawson's flips
// from a queue). The patch's edge map is built once and kept up to date through the splits and
// flips, so a round costs O(patch + flips) instead of a map rebuilt over the whole patch per
// pass (which made the fills of a 4x subdivided model cost 8x).
void refine_patch(Work& w, std::vector<std::uint32_t>& patch, std::vector<double>& sigma,
                  std::size_t max_facets)
{
    auto& P = w.s.positions;
    auto& T = w.s.triangles;
    auto sig = [&](std::uint32_t v) { return sigma[v]; };
    // Edge -> the (at most two) patch facets on it; n > 2 marks an edge no flip may touch.
    struct Slot {
        std::uint32_t f[2] = {invalid_id, invalid_id};
        std::uint32_t n = 0;
        bool queued = false;
    };
    std::unordered_map<std::uint64_t, Slot> at;
    at.reserve(2 * std::max(max_facets, patch.size()) + 16);
    auto attach = [&](std::uint32_t a, std::uint32_t b, std::uint32_t f) {
        Slot& s = at[edge_key(a, b)];
        if (s.n < 2)
            s.f[s.n] = f;
        ++s.n;
    };
    auto replace = [&](std::uint32_t a, std::uint32_t b, std::uint32_t from, std::uint32_t to) {
        const auto it = at.find(edge_key(a, b));
        if (it == at.end())
            return;
        for (auto& g : it->second.f)
            if (g == from) {
                g = to;
                return;
            }
    };
    for (const auto f : patch)
        for (int c = 0; c < 3; ++c)
            attach(T[f][static_cast<std::size_t>(c)], T[f][static_cast<std::size_t>((c + 1) % 3)], f);
    std::deque<std::uint64_t> queue;
    auto push = [&](std::uint32_t a, std::uint32_t b) {
        const auto it = at.find(edge_key(a, b));
        if (it != at.end() && it->second.n == 2 && !it->second.queued) {
            it->second.queued = true;
            queue.push_back(it->first);
        }
    };
    auto runs = [&](std::uint32_t f, std::uint32_t from, std::uint32_t to) {
        for (int c = 0; c < 3; ++c)
            if (T[f][static_cast<std::size_t>(c)] == from && T[f][static_cast<std::size_t>((c + 1) % 3)] == to)
                return true;
        return false;
    };
    // Flips the edge `key` if its two facets fail the angle test; true if it did.
    auto try_flip = [&](std::uint64_t key) {
        const auto it = at.find(key);
        if (it == at.end())
            return false;
        it->second.queued = false;
        if (it->second.n != 2)
            return false;
        const std::uint32_t f1 = it->second.f[0], f2 = it->second.f[1];
        const auto x = static_cast<std::uint32_t>(key >> 32), y = static_cast<std::uint32_t>(key & 0xffffffffu);
        auto third = [&](std::uint32_t f) {
            for (const auto v : T[f])
                if (v != x && v != y)
                    return v;
            return invalid_id;
        };
        const std::uint32_t p = third(f1), q = third(f2);
        if (p == invalid_id || q == invalid_id || p == q)
            return false;
        const double ap = angle_between(P[x] - P[p], P[y] - P[p]);
        const double aq = angle_between(P[x] - P[q], P[y] - P[q]);
        if (ap + aq <= std::numbers::pi + 1e-9)
            return false;
        if (w.has_edge(p, q))
            return false;
        // Orientation: f1 runs a -> b -> p for its edge (a, b) in {x, y}; f2 must run
        // b -> a (a consistent pair), or the flip is not made.
        const std::uint32_t a = runs(f1, x, y) ? x : y, b = a == x ? y : x;
        if (!runs(f1, a, b) || !runs(f2, b, a))
            return false;
        const Tri n1 = {p, a, q}, n2 = {q, b, p};
        const Vec3 old_n = detail::unit_or_zero(detail::facet_cross(P, T[f1]) + detail::facet_cross(P, T[f2]));
        if (glm::dot(detail::facet_cross(P, n1), old_n) <= 0.0 || glm::dot(detail::facet_cross(P, n2), old_n) <= 0.0)
            return false;
        T[f1] = n1;
        T[f2] = n2;
        w.add_edge(p, q);
        at.erase(it);
        replace(a, q, f2, f1);
        replace(b, p, f1, f2);
        Slot& s = at[edge_key(p, q)];
        s.f[0] = f1;
        s.f[1] = f2;
        s.n = 2;
        push(p, a);
        push(a, q);
        push(q, b);
        push(b, p);
        return true;
    };
    for (int round = 0; round < 12 && patch.size() < max_facets; ++round) {
        bool split = false;
        const std::size_t n0 = patch.size();
        for (std::size_t i = 0; i < n0 && patch.size() < max_facets; ++i) {
            const std::uint32_t f = patch[i];
            const Tri t = T[f];
            const Vec3 c = (P[t[0]] + P[t[1]] + P[t[2]]) / 3.0;
            const double sc = (sig(t[0]) + sig(t[1]) + sig(t[2])) / 3.0;
            bool ok = true;
            for (const auto v : t)
                if (!(std::sqrt(2.0) * glm::length(c - P[v]) > std::max(sc, sig(v))))
                    ok = false;
            if (!ok)
                continue;
            const auto nv = static_cast<std::uint32_t>(P.size());
            P.push_back(c);
            sigma.push_back(sc);
            w.uf.parent.push_back(nv);
            T[f] = {t[0], t[1], nv};
            const std::uint32_t g = w.add_facet({t[1], t[2], nv}, f);
            const std::uint32_t h = w.add_facet({t[2], t[0], nv}, f);
            patch.push_back(g);
            patch.push_back(h);
            replace(t[1], t[2], f, g);
            replace(t[2], t[0], f, h);
            attach(t[0], nv, f);
            attach(t[0], nv, h);
            attach(t[1], nv, f);
            attach(t[1], nv, g);
            attach(t[2], nv, g);
            attach(t[2], nv, h);
            split = true;
        }
        // Delaunay flips inside the patch: every edge once, then the edges around each flip.
        for (const auto f : patch)
            for (int c = 0; c < 3; ++c)
                push(T[f][static_cast<std::size_t>(c)], T[f][static_cast<std::size_t>((c + 1) % 3)]);
        std::size_t budget = 8 * patch.size() + 64; // the flips of a non-planar patch need not settle
        while (!queue.empty()) {
            const std::uint64_t key = queue.front();
            queue.pop_front();
            if (try_flip(key) && --budget == 0)
                break;
        }
        for (const auto key : queue) {
            const auto it = at.find(key);
            if (it != at.end())
                it->second.queued = false;
        }
        queue.clear();
        if (!split)
            break;
    }
}

} // namespace

GapResult fill_gaps(const IndexedSoup& surface, const GapOptions& options, Progress& progress,
                    const EdgeTable* input_edges)
{
    const auto t0 = std::chrono::steady_clock::now();
    detail::check_vertex_ids(surface, "fill_gaps");
    if (!(options.crack_ratio >= 0.0) || !(options.merge_relative >= 0.0) ||
        !(options.fold_angle_degrees >= 0.0))
        throw InvalidInput("fill_gaps: options must be non-negative");
    GapResult result;
    StageReport& report = result.report;
    report.stage = "gaps";
    const double r = bounding_box(surface.positions).diagonal();
    const double fold = options.fold_angle_degrees * std::numbers::pi / 180.0;

    // 1-5: loops, node merging, loops again.
    progress.begin_phase("gaps: loops", 0);
    IndexedSoup s = surface;
    s.materialize();
    // 0. A facet that shares no vertex with any other is a sheet on its own: it has no inside,
    // no fill but its own back face closes it (a zero-volume double layer, or a loop left open),
    // and it is not part of any solid. Removed when the rest of the surface holds more area
    // (admesh's block-/conveyor-remove-unconnected-bad: a stray triangle beside a closed solid);
    // a surface of lone facets only (a single facet, a soup) keeps them.
    std::size_t isolated_removed = 0;
    double isolated_area = 0.0;
    {
        std::vector<std::uint32_t> uses(s.positions.size(), 0);
        for (const auto& t : s.triangles)
            for (const auto v : t)
                ++uses[v];
        std::vector<char> lone(s.triangles.size(), 0);
        double rest_area = 0.0;
        for (std::size_t f = 0; f < s.triangles.size(); ++f) {
            const Tri& t = s.triangles[f];
            lone[f] = !detail::has_repeated_vertex(t) && uses[t[0]] == 1 && uses[t[1]] == 1 && uses[t[2]] == 1;
            const double a = detail::facet_area(s.positions, t);
            (lone[f] ? isolated_area : rest_area) += a;
            isolated_removed += lone[f] ? 1 : 0;
        }
        if (isolated_removed > 0 && rest_area > isolated_area) {
            std::size_t k = 0;
            for (std::size_t f = 0; f < s.triangles.size(); ++f)
                if (!lone[f]) {
                    s.triangles[k] = s.triangles[f];
                    s.part[k] = s.part[f];
                    s.source_facet[k] = s.source_facet[f];
                    ++k;
                }
            s.triangles.resize(k);
            s.part.resize(k);
            s.source_facet.resize(k);
        } else {
            isolated_removed = 0;
            isolated_area = 0.0;
        }
    }
    // The edge table of `s`, carried along as the surface changes (never built twice).
    EdgeTable table = isolated_removed == 0 && detail::usable_edges(input_edges, surface)
                          ? *input_edges
                          : build_edge_table(s.triangles, s.positions.size());
    std::size_t merged = 0, collapsed = 0;
    double merge_area_change = 0.0; // area after the node merges minus before
    std::vector<std::uint32_t> merge_ids, merge_offsets{0};
    std::vector<std::pair<std::uint32_t, std::uint32_t>> bridges; // node pairs joining two loops
    LoopSet first_loops;
    bool have_loops = false;
    if (options.merge_nodes) {
        first_loops = find_loops(s, table);
        const LoopSet& first = first_loops;
        detail::UnionFind uf(s.positions.size());
        // Every node of every loop, with its loop, position along it, groups and threshold.
        struct Node
        {
            std::uint32_t v, loop, index;
            int g0, g1;
            double thr, reach;
        };
        std::vector<Node> nodes;
        // The shortest edge of the facets around each loop node bounds how far a merge may move
        // it: farther, and a facet around it can fold (thingi10k/100072: two slit tips 4 apart,
        // each 0.34 from its neighbour, merged across a loop whose shortest edge is 4).
        std::vector<char> loop_node(s.positions.size(), 0);
        for (const auto& loop : first.loops)
            for (const auto v : loop.v)
                loop_node[v] = 1;
        std::vector<double> reach(s.positions.size(), std::numeric_limits<double>::max());
        for (const auto& t : s.triangles)
            for (int c = 0; c < 3; ++c) {
                const auto x = t[static_cast<std::size_t>(c)], y = t[static_cast<std::size_t>((c + 1) % 3)];
                if (!loop_node[x] && !loop_node[y])
                    continue;
                const double l = glm::length(s.positions[x] - s.positions[y]);
                if (l > 0.0) {
                    reach[x] = std::min(reach[x], l);
                    reach[y] = std::min(reach[y], l);
                }
            }
        for (std::uint32_t li = 0; li < first.loops.size(); ++li) {
            const auto& loop = first.loops[li];
            const std::size_t m = loop.v.size();
            const LoopShape sh = shape_of(s.positions, loop.v);
            const double thr = std::max(sh.shortest, options.merge_relative * r);
            std::vector<int> group(m, 0);
            int g = 0;
            auto dir = [&](std::size_t i) {
                return s.positions[loop.v[(i + 1) % m]] - s.positions[loop.v[i]];
            };
            for (std::size_t i = 1; i < m; ++i) {
                if (angle_between(dir(i - 1), dir(i)) > fold)
                    ++g;
                group[i] = g;
            }
            if (g > 0 && angle_between(dir(m - 1), dir(0)) <= fold)
                for (std::size_t i = 0; i < m; ++i)
                    if (group[i] == g)
                        group[i] = 0;
            for (std::size_t i = 0; i < m; ++i)
                nodes.push_back({loop.v[i], li, static_cast<std::uint32_t>(i), group[(i + m - 1) % m],
                                 group[i], thr, std::max(reach[loop.v[i]], options.merge_relative * r)});
        }
        // Each node is merged with its nearest admissible node only (no chains across a loop):
        // one of another loop, or of the same loop, not adjacent and of a different group.
        std::sort(nodes.begin(), nodes.end(), [&](const Node& a, const Node& b) {
            return s.positions[a.v].x < s.positions[b.v].x;
        });
        // Edges of the mesh touching a loop node (sorted keys), to refuse merges along an edge.
        std::vector<char> on_loop(s.positions.size(), 0);
        for (const auto& nd : nodes)
            on_loop[nd.v] = 1;
        std::vector<std::uint64_t> mesh_edges;
        for (const auto& t : s.triangles)
            for (int c = 0; c < 3; ++c) {
                const auto x = t[static_cast<std::size_t>(c)], y = t[static_cast<std::size_t>((c + 1) % 3)];
                if (on_loop[x] && on_loop[y])
                    mesh_edges.push_back(edge_key(x, y));
            }
        std::sort(mesh_edges.begin(), mesh_edges.end());
        struct Pair
        {
            std::uint32_t a, b, la, lb;
            double d;
            bool movable; // closer than the facets around either node: the merge cannot fold them
        };
        std::vector<Pair> pairs; // each node and its nearest admissible node
        for (std::size_t i = 0; i < nodes.size(); ++i) {
            const Node& a = nodes[i];
            const Vec3& pa = s.positions[a.v];
            double best = std::numeric_limits<double>::max();
            std::size_t best_j = nodes.size();
            auto consider = [&](std::size_t j) {
                const Node& b = nodes[j];
                if (b.v == a.v)
                    return;
                const double thr = std::min(a.thr, b.thr);
                const double d = glm::length(s.positions[b.v] - pa);
                if (!(d < thr) || d >= best)
                    return;
                if (a.loop == b.loop) {
                    const std::size_t m = first.loops[a.loop].v.size();
                    const std::size_t gap = (a.index + m - b.index) % m;
                    if (gap == 1 || gap == m - 1)
                        return;
                    if (a.g0 == b.g0 || a.g0 == b.g1 || a.g1 == b.g0 || a.g1 == b.g1)
                        return;
                }
                if (std::binary_search(mesh_edges.begin(), mesh_edges.end(), edge_key(a.v, b.v)))
                    return; // merging would collapse a facet edge
                best = d;
                best_j = j;
            };
            for (std::size_t j = i + 1, k = 0; j < nodes.size() && k < 64 &&
                                               s.positions[nodes[j].v].x - pa.x < a.thr; ++j, ++k)
                consider(j);
            for (std::size_t j = i, k = 0; j-- > 0 && k < 64 && pa.x - s.positions[nodes[j].v].x < a.thr; ++k)
                consider(j);
            if (best_j < nodes.size())
                pairs.push_back({a.v, nodes[best_j].v, a.loop, nodes[best_j].loop, best,
                                 best < std::min(a.reach, nodes[best_j].reach)});
        }
        // Two loops that would merge only with each other, across a gap that is a hole by the
        // stage's own rule (width >= crack_ratio * mean edge, as for one loop): a ring between
        // two rims, such as a lid beside its pot. Merging would drag one rim across the gap
        // (moving nodes by up to l_s and stretching the facets behind them); instead the pair is
        // joined into one loop by a bridge and filled like any hole, the surface left as it is.
        {
            std::unordered_map<std::uint64_t, std::size_t> pair_count; // loop pair -> merges
            std::vector<std::uint32_t> partners(first.loops.size(), 0), partner(first.loops.size(), invalid_id);
            for (const auto& p : pairs) {
                if (p.la == p.lb) {
                    partners[p.la] = 2; // merges within a loop: leave both to the merge
                    continue;
                }
                for (const auto& [x, y] : {std::pair{p.la, p.lb}, std::pair{p.lb, p.la}})
                    if (partner[x] != y) {
                        partner[x] = y;
                        ++partners[x];
                    }
            }
            std::vector<char> bridged(first.loops.size(), 0);
            for (const auto& p : pairs) {
                if (p.la == p.lb || partners[p.la] != 1 || partners[p.lb] != 1 || bridged[p.la])
                    continue;
                const auto& A = first.loops[p.la];
                const auto& B = first.loops[p.lb];
                if (first.flip[A.facet[0]] != first.flip[B.facet[0]])
                    continue;
                const auto vec = [&](const Loop& l) {
                    Vec3 v(0.0);
                    for (std::size_t i = 0; i < l.v.size(); ++i)
                        v += glm::cross(s.positions[l.v[i]], s.positions[l.v[(i + 1) % l.v.size()]]);
                    return 0.5 * v;
                };
                const Vec3 va = vec(A), vb = vec(B);
                if (!(glm::dot(va, vb) < 0.0))
                    continue; // not the two rims of a ring
                // Rims that touch (copies of one split vertex on both) are not apart: a fill
                // between them could join the copies by a zero-length edge.
                bool touch = false;
                for (const auto x : A.v)
                    for (const auto y : B.v)
                        touch = touch || s.positions[x] == s.positions[y];
                if (touch)
                    continue;
                // The closest pair between the two loops carries the bridge.
                const Pair* best = &p;
                for (const auto& q : pairs)
                    if (((q.la == p.la && q.lb == p.lb) || (q.la == p.lb && q.lb == p.la)) && q.d < best->d)
                        best = &q;
                const double perimeter = shape_of(s.positions, A.v).perimeter +
                                         shape_of(s.positions, B.v).perimeter + 2.0 * best->d;
                const double mean_edge = perimeter / static_cast<double>(A.v.size() + B.v.size() + 2);
                const double width = 2.0 * glm::length(va + vb) / perimeter;
                // A narrow ring (a crack by the rule) is closed by merging, unless a merge across
                // it would move a node farther than the facets around it reach: then merging
                // drags a rim across the ring (trimesh/teapot.stl: ring 0.98, rim facets 0.6).
                bool foldable = false;
                for (const auto& q : pairs)
                    if ((q.la == p.la && q.lb == p.lb) || (q.la == p.lb && q.lb == p.la))
                        foldable = foldable || !q.movable;
                if (!(width >= options.crack_ratio * mean_edge) && !foldable)
                    continue;
                bridged[p.la] = bridged[p.lb] = 1;
                bridges.push_back({best->a, best->b});
            }
            for (const auto& p : pairs)
                if (p.movable && !bridged[p.la] && !bridged[p.lb])
                    uf.unite(p.a, p.b);
        }
        std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> clusters;
        for (std::uint32_t v = 0; v < s.positions.size(); ++v)
            if (uf.find(v) != v)
                clusters[uf.find(v)].push_back(v);
        for (auto& [root, members] : clusters) {
            merge_ids.push_back(root);
            merge_ids.insert(merge_ids.end(), members.begin(), members.end());
            merge_offsets.push_back(static_cast<std::uint32_t>(merge_ids.size()));
            merged += members.size();
        }
        have_loops = merged == 0; // nothing merged: the loops found are still the loops
        if (merged > 0) {
            std::vector<char> keep(s.facet_count(), 1);
            std::vector<std::uint32_t> renamed; // facets with a merged corner
            for (std::size_t f = 0; f < s.facet_count(); ++f) {
                const Tri before = s.triangles[f];
                for (auto& v : s.triangles[f])
                    v = uf.find(v);
                if (s.triangles[f] != before) {
                    renamed.push_back(static_cast<std::uint32_t>(f));
                    // A merge moves the corner: the area it adds or takes is not a fill's.
                    merge_area_change += detail::facet_area(s.positions, s.triangles[f]) -
                                         detail::facet_area(s.positions, before);
                }
                if (detail::has_repeated_vertex(s.triangles[f])) {
                    keep[f] = 0;
                    ++collapsed;
                }
            }
            std::vector<std::uint32_t> kept_id;
            table = update_edge_table(table, s.triangles, renamed);
            s = detail::keep_facets(s, keep, &kept_id);
            table = remap_edge_table(table, kept_id);
        }
    }
    progress.throw_if_stopped();

    // 6. Classify and close.
    LoopSet loops = have_loops ? std::move(first_loops) : find_loops(s, table);
    std::size_t loops_bridged = 0;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> bridge_edges;
    if (!bridges.empty()) {
        // Each bridged pair of rims becomes one loop: A from a, the bridge a -> b, B from b, the
        // bridge back (the bridges have no facet: invalid_id).
        std::unordered_map<std::uint32_t, std::uint32_t> loop_of; // vertex -> loop (first found)
        for (std::uint32_t li = 0; li < loops.loops.size(); ++li)
            for (const auto v : loops.loops[li].v)
                loop_of.insert({v, li});
        std::vector<char> gone(loops.loops.size(), 0);
        std::vector<Loop> joined;
        for (const auto& [a, b] : bridges) {
            const auto ia = loop_of.find(a), ib = loop_of.find(b);
            if (ia == loop_of.end() || ib == loop_of.end() || ia->second == ib->second || gone[ia->second] ||
                gone[ib->second])
                continue;
            Loop k;
            for (const auto& [li, start] : {std::pair{ia->second, a}, std::pair{ib->second, b}}) {
                const Loop& l = loops.loops[li];
                const std::size_t m = l.v.size();
                const std::size_t i0 = static_cast<std::size_t>(std::find(l.v.begin(), l.v.end(), start) - l.v.begin());
                for (std::size_t i = 0; i < m; ++i) {
                    k.v.push_back(l.v[(i0 + i) % m]);
                    k.facet.push_back(l.facet[(i0 + i) % m]);
                }
                k.v.push_back(start);
                k.facet.push_back(invalid_id);
            }
            gone[ia->second] = gone[ib->second] = 1;
            joined.push_back(std::move(k));
            bridge_edges.push_back({a, b});
            ++loops_bridged;
        }
        std::vector<Loop> kept;
        for (std::size_t li = 0; li < loops.loops.size(); ++li)
            if (!gone[li])
                kept.push_back(std::move(loops.loops[li]));
        for (auto& k : joined)
            kept.push_back(std::move(k));
        loops.loops = std::move(kept);
    }
    Work w;
    w.s = std::move(s);
    w.uf = detail::UnionFind(w.s.positions.size());
    w.flip = loops.flip;
    w.sorted_edges = loops.edge_keys;
    w.edges_built = true;
    for (const auto& [a, b] : bridge_edges)
        w.add_edge(a, b); // a fill edge to be: no other diagonal of the fill may take it
    const std::size_t facets_before = w.s.facet_count();
    std::vector<std::uint32_t> hole_v, hole_o{0}, crack_v, crack_o{0};
    std::vector<std::uint32_t> fill_ids, fill_o{0}, crack_ids, crack_ids_o{0};
    std::size_t cracks_closed = 0, cracks_filled = 0, holes = 0, cracks = 0;
    double hole_fill_area = 0.0;
    progress.begin_phase("gaps: fill", loops.loops.size());

    // Fills are checked before they are kept: a facet folded back onto the facet across a loop
    // edge (a sticking pair, > 160°), or one crossing the surface around it, fails the check. A
    // failed fill is tried again unrefined. A loop whose fill folds along every one of its edges
    // is the rim of a sheet (its only cover is its own back face): left open and reported. Any
    // other loop is filled with the refined fill and the failing facets are flagged (the
    // intersection stage, or the user, takes them up): a hole is not left for a local crossing.
    std::unique_ptr<FacetHash> hash; // the surface's facets, built at the first fill
    std::vector<double> sigma;        // target edge size per vertex (only the fill's are read)
    std::vector<std::uint32_t> refused_v, refused_o{0};
    std::size_t refused_fold = 0, refused_cross = 0, kept_defective = 0;
    std::vector<std::uint32_t> defect_ids; // fill facets kept although they fold or cross
    const double cos_fold = std::cos(160.0 * std::numbers::pi / 180.0);
    // may_refuse: false for what is left of a crack after zipping (a narrow sliver region whose
    // fill folds against its neighbours as a rule; leaving it open is never better).
    auto fill_loop = [&](const Loop& loop, std::vector<std::uint32_t>& out_ids, bool may_refuse) -> bool {
        const std::size_t m = loop.v.size();
        if (!hash)
        {
            std::vector<Box3> regions;
            for (const auto& l : loops.loops) {
                Box3 b;
                for (const auto v : l.v)
                    b.add(w.s.positions[v]);
                const Vec3 margin(1e-9 * r + 1e-3 * b.diagonal());
                b.min -= margin;
                b.max += margin;
                regions.push_back(b);
            }
            hash = std::make_unique<FacetHash>(w.s, w.s.facet_count(), regions);
        }
        std::vector<Vec3> normals(m);
        std::unordered_map<std::uint64_t, std::uint32_t> loop_edge; // node pair -> loop edge
        for (std::size_t i = 0; i < m; ++i) {
            normals[i] = w.oriented_normal(loop.facet[i]);
            loop_edge[edge_key(loop.v[i], loop.v[(i + 1) % m])] = static_cast<std::uint32_t>(i);
        }
        const auto tris = m <= options.max_dp_nodes ? triangulate_dp(w, loop, normals)
                                                    : triangulate_split(w, loop, options.max_dp_nodes);
        const std::size_t n_tri = w.s.triangles.size(), n_pos = w.s.positions.size();
        std::vector<std::uint64_t> journal;
        w.journal = &journal;
        auto rollback = [&] {
            for (const auto k : journal)
                w.new_edges.erase(k); // the refused fill's edges do not exist
            journal.clear();
            w.s.triangles.resize(n_tri);
            w.s.part.resize(n_tri);
            w.s.source_facet.resize(n_tri);
            w.flip.resize(n_tri);
            w.s.positions.resize(n_pos);
            w.uf.parent.resize(n_pos);
        };
        // Attempt 0: refined; 1: unrefined; 2 (only if neither was clean and the loop is not a
        // sheet's rim): refined again, kept, its folds and crossings flagged.
        int why = 0;       // of the last attempt: 1 fold, 2 crossing
        bool sheet = false; // the fill folds onto the surface along the whole loop
        const int first = options.refine && m > 3 ? 0 : 1;
        // The refined fill of attempt 0, kept aside when it fails, so attempt 2 restores it
        // instead of refining again.
        struct Saved
        {
            std::vector<Tri> tri;
            std::vector<std::uint32_t> part, source;
            std::vector<std::uint8_t> flip;
            std::vector<Vec3> pos;
            std::vector<std::uint64_t> edges;
            std::vector<std::uint32_t> patch, bad;
            int why = 0;
        } saved;
        for (int attempt = first; attempt < 3; ++attempt) {
            const bool refine = attempt != 1 && options.refine && m > 3;
            if (attempt == 2 && !saved.tri.empty()) {
                w.s.triangles.insert(w.s.triangles.end(), saved.tri.begin(), saved.tri.end());
                w.s.part.insert(w.s.part.end(), saved.part.begin(), saved.part.end());
                w.s.source_facet.insert(w.s.source_facet.end(), saved.source.begin(), saved.source.end());
                w.flip.insert(w.flip.end(), saved.flip.begin(), saved.flip.end());
                w.s.positions.insert(w.s.positions.end(), saved.pos.begin(), saved.pos.end());
                for (std::size_t k = 0; k < saved.pos.size(); ++k)
                    w.uf.parent.push_back(static_cast<std::uint32_t>(n_pos + k));
                for (const auto k : saved.edges)
                    w.new_edges.insert(k);
                for (const auto f : saved.patch)
                    hash->insert(w.s, f);
                out_ids.insert(out_ids.end(), saved.patch.begin(), saved.patch.end());
                ++kept_defective;
                defect_ids.insert(defect_ids.end(), saved.bad.begin(), saved.bad.end());
                w.journal = nullptr;
                return true;
            }
            std::vector<std::uint32_t> patch;
            for (const auto& t : tris) {
                const Tri tri = {loop.v[t[0]], loop.v[t[1]], loop.v[t[2]]};
                // New facets follow the internal orientation of the facets around the loop.
                std::uint32_t like = loop.facet[t[0]];
                for (std::size_t c = 1; like == invalid_id && c < 3; ++c)
                    like = loop.facet[t[c]];
                for (std::size_t i = 0; like == invalid_id && i < m; ++i)
                    like = loop.facet[i];
                Tri stored = tri;
                if (w.flip[like])
                    std::swap(stored[1], stored[2]);
                patch.push_back(w.add_facet(stored, like));
            }
            const auto& P = w.s.positions;
            if (refine) {
                sigma.resize(P.size(), 0.0); // also drops the values of a rolled-back attempt
                for (std::size_t i = 0; i < m; ++i) {
                    const double l0 = glm::length(P[loop.v[(i + 1) % m]] - P[loop.v[i]]);
                    const double l1 = glm::length(P[loop.v[i]] - P[loop.v[(i + m - 1) % m]]);
                    sigma[loop.v[i]] = 0.5 * (l0 + l1);
                }
                refine_patch(w, patch, sigma, 64 * m + 64);
            }
            why = 0;
            std::size_t folded_edges = 0;
            std::vector<std::uint32_t> bad;
            for (const auto f : patch) {
                const Tri& t = w.s.triangles[f];
                const Vec3 n = w.oriented_normal(f);
                bool bad_f = false;
                for (int c = 0; c < 3; ++c) {
                    const auto it = loop_edge.find(edge_key(t[static_cast<std::size_t>(c)], t[static_cast<std::size_t>((c + 1) % 3)]));
                    if (it != loop_edge.end() && glm::dot(n, normals[it->second]) < cos_fold) {
                        ++folded_edges;
                        bad_f = true;
                        why = 1;
                    }
                }
                Box3 b;
                for (const auto v : t)
                    b.add(P[v]);
                auto apart = [&](const Tri& u) { // boxes apart: no exact test needed
                    Box3 c;
                    for (const auto v : u)
                        c.add(P[v]);
                    return c.min.x > b.max.x || c.max.x < b.min.x || c.min.y > b.max.y || c.max.y < b.min.y ||
                           c.min.z > b.max.z || c.max.z < b.min.z;
                };
                for (const auto g : hash->near(b))
                    if (g < n_tri && !apart(w.s.triangles[g]) && facets_cross(P, t, w.s.triangles[g])) {
                        bad_f = true;
                        why = why ? why : 2;
                        break;
                    }
                if (bad_f)
                    bad.push_back(f);
            }
            if (attempt == 1)
                sheet = may_refuse && folded_edges >= m; // every loop edge: the sheet's back face
            if (!why || attempt == 2) {
                for (const auto f : patch)
                    hash->insert(w.s, f);
                out_ids.insert(out_ids.end(), patch.begin(), patch.end());
                if (why) {
                    ++kept_defective;
                    defect_ids.insert(defect_ids.end(), bad.begin(), bad.end());
                }
                w.journal = nullptr;
                return true;
            }
            if (attempt == 0) {
                saved.tri.assign(w.s.triangles.begin() + static_cast<std::ptrdiff_t>(n_tri), w.s.triangles.end());
                saved.part.assign(w.s.part.begin() + static_cast<std::ptrdiff_t>(n_tri), w.s.part.end());
                saved.source.assign(w.s.source_facet.begin() + static_cast<std::ptrdiff_t>(n_tri), w.s.source_facet.end());
                saved.flip.assign(w.flip.begin() + static_cast<std::ptrdiff_t>(n_tri), w.flip.end());
                saved.pos.assign(w.s.positions.begin() + static_cast<std::ptrdiff_t>(n_pos), w.s.positions.end());
                saved.edges = journal;
                saved.patch = patch;
                saved.bad = bad;
            }
            rollback();
            if (attempt == 1 && sheet)
                break; // a sheet's back face: nothing to keep
            if (attempt == 1 && loop.undirected)
                break; // a rim with edges both ways whose cover folds or crosses: left open
        }
        w.journal = nullptr;
        (sheet ? refused_fold : refused_cross)++;
        refused_v.insert(refused_v.end(), loop.v.begin(), loop.v.end());
        refused_o.push_back(static_cast<std::uint32_t>(refused_v.size()));
        return false;
    };

    for (const auto& loop0 : loops.loops) {
        progress.advance(1);
        const LoopShape sh = shape_of(w.s.positions, loop0.v);
        // Two rims joined by a bridge were kept apart because merging would fold the facets
        // behind them: a hole whatever its width (zipping is merging by other means).
        const bool bridged =
            std::find(loop0.facet.begin(), loop0.facet.end(), invalid_id) != loop0.facet.end();
        const bool crack = !bridged && sh.width() < options.crack_ratio * sh.mean_edge;
        auto& vv = crack ? crack_v : hole_v;
        vv.insert(vv.end(), loop0.v.begin(), loop0.v.end());
        (crack ? crack_o : hole_o).push_back(static_cast<std::uint32_t>(vv.size()));
        (crack ? cracks : holes)++;
        if (!crack) {
            if (options.fill_holes) {
                const std::size_t first_new = fill_ids.size();
                fill_loop(loop0, fill_ids, true);
                for (std::size_t k = first_new; k < fill_ids.size(); ++k)
                    hole_fill_area += detail::facet_area(w.s.positions, w.s.triangles[fill_ids[k]]);
                fill_o.push_back(static_cast<std::uint32_t>(fill_ids.size()));
            }
            continue;
        }
        if (!options.close_cracks)
            continue;
        // Zip the crack.
        const double tol = std::max(2.0 * sh.width(), std::max(sh.shortest * 1e-3, options.merge_relative * r));
        std::vector<std::uint32_t> L = loop0.v;
        std::unordered_map<std::uint64_t, std::uint32_t> owner;
        for (std::size_t i = 0; i < L.size(); ++i)
            if (loop0.facet[i] != invalid_id)
                owner[edge_key(L[i], L[(i + 1) % L.size()])] = loop0.facet[i];
        std::vector<std::uint32_t> touched;
        auto& P = w.s.positions;
        auto& T = w.s.triangles;
        // Divide facet f along its edge {x, y} (current reps) at vertex a. Returns false if
        // that would fold or degenerate a facet.
        auto split_edge = [&](std::uint32_t x, std::uint32_t y, std::uint32_t a) -> bool {
            auto it = owner.find(edge_key(x, y));
            if (it == owner.end())
                return false;
            const std::uint32_t f = it->second;
            int c = -1;
            for (int k = 0; k < 3; ++k) {
                const auto p = w.rep(T[f][static_cast<std::size_t>(k)]);
                const auto q = w.rep(T[f][static_cast<std::size_t>((k + 1) % 3)]);
                if ((p == x && q == y) || (p == y && q == x))
                    c = k;
            }
            if (c < 0)
                return false;
            const Tri old = T[f];
            const auto c0 = static_cast<std::size_t>(c), c1 = static_cast<std::size_t>((c + 1) % 3),
                       c2 = static_cast<std::size_t>((c + 2) % 3);
            if (w.rep(old[c2]) == a)
                return false;
            Tri t1 = old, t2 = old;
            t1[c1] = a;
            t2[c0] = a;
            const Vec3 n = detail::facet_cross(P, old);
            const Vec3 n1 = detail::facet_cross(P, t1), n2 = detail::facet_cross(P, t2);
            if (glm::dot(n1, n) <= 0.0 || glm::dot(n2, n) <= 0.0)
                return false;
            T[f] = t1;
            const std::uint32_t g = w.add_facet(t2, f);
            touched.push_back(f);
            touched.push_back(g);
            owner.erase(it);
            const std::uint32_t first = w.rep(old[c0]);
            const std::uint32_t second = w.rep(old[c1]);
            owner[edge_key(first, a)] = f;
            owner[edge_key(a, second)] = g;
            return true;
        };
        bool ok = true;
        for (std::size_t guard = 0; L.size() > 2 && guard < 4 * loop0.v.size() + 8; ++guard) {
            const std::size_t m = L.size();
            if (m == 3) {
                // A T-junction: the corner with the largest angle lies on the opposite edge.
                std::size_t best = 0;
                double best_angle = -1.0;
                for (std::size_t i = 0; i < 3; ++i) {
                    const double a = angle_between(P[L[(i + 2) % 3]] - P[L[i]], P[L[(i + 1) % 3]] - P[L[i]]);
                    if (a > best_angle) {
                        best_angle = a;
                        best = i;
                    }
                }
                const std::uint32_t v = L[best], x = L[(best + 1) % 3], y = L[(best + 2) % 3];
                const Vec3 d = P[y] - P[x];
                const double u = glm::dot(P[v] - P[x], d) / std::max(1e-300, glm::dot(d, d));
                const double h = glm::length(P[v] - (P[x] + d * u));
                if (u > 0.0 && u < 1.0 && h <= tol && split_edge(y, x, v)) {
                    owner.erase(edge_key(v, x));
                    owner.erase(edge_key(y, v));
                    L.clear();
                } else
                    ok = false;
                break;
            }
            // The sharpest tip.
            std::size_t ti = 0;
            double sharpest = 10.0;
            for (std::size_t i = 0; i < m; ++i) {
                const Vec3& pt = P[L[i]];
                const double a = angle_between(P[L[(i + m - 1) % m]] - pt, P[L[(i + 1) % m]] - pt);
                if (a < sharpest) {
                    sharpest = a;
                    ti = i;
                }
            }
            const std::size_t ai = (ti + m - 1) % m, bi = (ti + 1) % m;
            const std::uint32_t a = L[ai], t = L[ti], b = L[bi];
            const double dab = glm::length(P[a] - P[b]);
            const double da = glm::length(P[a] - P[t]), db = glm::length(P[b] - P[t]);
            auto on_segment = [&](std::uint32_t q, std::uint32_t s0, std::uint32_t s1, double& h) {
                const Vec3 d = P[s1] - P[s0];
                const double u = glm::dot(P[q] - P[s0], d) / std::max(1e-300, glm::dot(d, d));
                h = glm::length(P[q] - (P[s0] + d * std::clamp(u, 0.0, 1.0)));
                return u > 0.0 && u < 1.0;
            };
            double h = 0.0;
            if (a != b && dab <= tol && !w.has_edge(a, b)) {
                // Merge b into a: both gap edges at t become one edge.
                const std::size_t nbi = (bi + 1) % m;
                const std::uint32_t nb = L[nbi];
                const auto it = owner.find(edge_key(b, nb));
                if (it == owner.end()) {
                    ok = false;
                    break;
                }
                const std::uint32_t fb = it->second;
                owner.erase(it);
                owner.erase(edge_key(a, t));
                owner.erase(edge_key(t, b));
                w.uf.unite(a, b);
                const std::uint32_t ra = w.rep(a);
                const std::size_t pai = (ai + m - 1) % m;
                const std::uint32_t pa = L[pai];
                if (ra != a) {
                    const auto ip = owner.find(edge_key(pa, a));
                    if (ip != owner.end()) {
                        const auto fp = ip->second;
                        owner.erase(ip);
                        owner[edge_key(pa, ra)] = fp;
                    }
                }
                owner[edge_key(ra, nb)] = fb;
                touched.push_back(fb);
                std::vector<std::uint32_t> next;
                for (std::size_t i = 0; i < m; ++i)
                    if (i != ti && i != bi)
                        next.push_back(i == ai ? ra : L[i]);
                L.swap(next);
                if (ra == nb || ra == pa) {
                    ok = false;
                    break;
                }
            } else if (da <= db && on_segment(a, t, b, h) && h <= tol && split_edge(t, b, a)) {
                owner.erase(edge_key(a, t));
                owner.erase(edge_key(t, a));
                L.erase(L.begin() + static_cast<std::ptrdiff_t>(ti));
            } else if (db < da && on_segment(b, a, t, h) && h <= tol && split_edge(a, t, b)) {
                owner.erase(edge_key(t, b));
                owner.erase(edge_key(b, t));
                L.erase(L.begin() + static_cast<std::ptrdiff_t>(ti));
            } else {
                ok = false;
                break;
            }
        }
        if (!ok && L.size() > 2) {
            // Fill what is left as a hole (the zip could not go on within tolerance).
            Loop rest;
            for (std::size_t i = 0; i < L.size(); ++i) {
                rest.v.push_back(L[i]);
                const auto it = owner.find(edge_key(L[i], L[(i + 1) % L.size()]));
                rest.facet.push_back(it == owner.end() ? loop0.facet[0] : it->second);
            }
            if (fill_loop(rest, touched, false))
                ++cracks_filled;
        } else
            ++cracks_closed;
        if (hash)
            for (const auto f : touched)
                hash->insert(w.s, f); // divided or added by the zip: seen by later fill checks
        crack_ids.insert(crack_ids.end(), touched.begin(), touched.end());
        crack_ids_o.push_back(static_cast<std::uint32_t>(crack_ids.size()));
        progress.throw_if_stopped();
    }

    // Apply crack merges; drop facets they collapsed.
    std::vector<char> keep(w.s.facet_count(), 1);
    std::size_t zip_collapsed = 0;
    // Facets changed since `table` was made: the divided ones of the zips, the appended ones,
    // and those with a corner merged now.
    std::vector<std::uint32_t> changed_facets = crack_ids;
    for (std::size_t f = 0; f < w.s.facet_count(); ++f) {
        const Tri before = w.s.triangles[f];
        for (auto& v : w.s.triangles[f])
            v = w.uf.find(v);
        if (f >= facets_before || w.s.triangles[f] != before)
            changed_facets.push_back(static_cast<std::uint32_t>(f));
        if (detail::has_repeated_vertex(w.s.triangles[f])) {
            keep[f] = 0;
            ++zip_collapsed;
        }
    }
    const std::size_t added = w.s.facet_count() - facets_before;
    std::vector<std::uint32_t> new_id;
    table = update_edge_table(table, w.s.triangles, changed_facets);
    IndexedSoup out = detail::keep_facets(w.s, keep, &new_id);
    table = remap_edge_table(table, new_id);
    for (auto* ids : {&fill_ids, &crack_ids})
        for (auto& id : *ids)
            id = new_id[id] == invalid_id ? id : new_id[id];
    // (Facets collapsed by a zip merge are rare; their ids are dropped from the groups below.)
    auto regroup = [&](std::vector<std::uint32_t>& ids, std::vector<std::uint32_t>& off,
                       const std::vector<std::uint32_t>& raw_ids) {
        (void)raw_ids;
        std::vector<std::uint32_t> out_ids, out_off{0};
        for (std::size_t g = 0; g + 1 < off.size(); ++g) {
            for (std::uint32_t k = off[g]; k < off[g + 1]; ++k)
                if (ids[k] < out.facet_count())
                    out_ids.push_back(ids[k]);
            out_off.push_back(static_cast<std::uint32_t>(out_ids.size()));
        }
        ids.swap(out_ids);
        off.swap(out_off);
    };
    regroup(fill_ids, fill_o, fill_ids);
    regroup(crack_ids, crack_ids_o, crack_ids);

    const LoopSet after = find_loops(out, table);
    std::size_t left = after.open_edges.size() / 2;
    std::vector<std::uint32_t> left_edges = after.open_edges;
    for (const auto& l : after.loops) {
        left += l.v.size();
        for (std::size_t i = 0; i < l.v.size(); ++i) {
            left_edges.push_back(l.v[i]);
            left_edges.push_back(l.v[(i + 1) % l.v.size()]);
        }
    }
    auto grouped = [&](std::vector<ElementSet>& sets, const char* kind, ElementType type,
                       const char* desc, std::vector<std::uint32_t>& ids,
                       std::vector<std::uint32_t>& off) {
        if (off.size() < 2)
            return;
        auto& es = detail::element_set(sets, kind, type, desc);
        es.ids = ids;
        es.offsets = off;
    };
    grouped(report.flagged, "hole", ElementType::Vertex, "gap loops classified as holes", hole_v, hole_o);
    grouped(report.flagged, "crack", ElementType::Vertex, "gap loops classified as cracks", crack_v, crack_o);
    if (!loops.open_edges.empty())
        detail::element_set(report.flagged, "open_chain", ElementType::Edge,
                            "one-facet edges that do not close into a loop")
            .ids = loops.open_edges;
    if (!left_edges.empty())
        detail::element_set(report.flagged, "boundary_edge_left", ElementType::Edge,
                            "one-facet edges still open after the stage")
            .ids = left_edges;
    if (!defect_ids.empty()) {
        std::vector<std::uint32_t> ids;
        for (const auto f : defect_ids)
            if (new_id[f] != invalid_id)
                ids.push_back(new_id[f]);
        detail::element_set(report.flagged, "fill_fold_or_crossing", ElementType::Facet,
                            "fill facets kept although they fold onto a neighbour or cross the surface "
                            "(no fill of that hole was free of both; the hole was not a sheet's rim)")
            .ids = ids;
    }
    grouped(report.flagged, "hole_left_open", ElementType::Vertex,
            "gap loops not filled: every fill folded onto a neighbour or crossed the surface", refused_v,
            refused_o);
    grouped(report.changed, "merged_node", ElementType::Vertex,
            "kept vertex, then the gap nodes merged into it (paper step 4)", merge_ids, merge_offsets);
    grouped(report.changed, "hole_fill", ElementType::Facet, "new facets covering each hole", fill_ids, fill_o);
    grouped(report.changed, "crack_split", ElementType::Facet,
            "facets divided (or added) to close each crack", crack_ids, crack_ids_o);
    report.set_count("gaps", static_cast<double>(loops.loops.size()));
    report.set_count("holes", static_cast<double>(holes));
    report.set_count("hole_fill_area", hole_fill_area);
    report.set_count("cracks", static_cast<double>(cracks));
    report.set_count("cracks_closed", static_cast<double>(cracks_closed));
    report.set_count("cracks_filled", static_cast<double>(cracks_filled));
    report.set_count("nodes_merged", static_cast<double>(merged));
    report.set_count("loop_pairs_bridged", static_cast<double>(loops_bridged));
    report.set_count("merge_area_change", merge_area_change);
    report.set_count("fills_refused_fold", static_cast<double>(refused_fold));
    report.set_count("fills_kept_folding_or_crossing", static_cast<double>(kept_defective));
    report.set_count("fills_refused_crossing", static_cast<double>(refused_cross));
    report.set_count("facets_collapsed_by_merge", static_cast<double>(collapsed + zip_collapsed));
    report.set_count("boundary_edges_left", static_cast<double>(left));
    report.set_count("isolated_facets_removed", static_cast<double>(isolated_removed));
    report.set_count("isolated_area_removed", isolated_area);
    detail::report_totals(report, surface, out, collapsed + zip_collapsed + isolated_removed, added);
    result.edges = std::move(table);
    result.surface = std::move(out);
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result;
}

} // namespace engine
