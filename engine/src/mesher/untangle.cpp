// A last local pass on a finished mesh: crossing pairs removed by moving interior vertices onto
// the background of their patch and by swapping interior edges, each change checked exactly.
#include "detail/untangle.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <unordered_map>
#include <unordered_set>

#include "intersect/arrangement.h"
#include "detail/angles.h"
#include "detail/bvh.h"
#include "core/detail/cell_index.h"

namespace engine::detail {

namespace {

std::uint64_t ekey(std::uint32_t a, std::uint32_t b)
{
    return a < b ? (static_cast<std::uint64_t>(a) << 32) | b : (static_cast<std::uint64_t>(b) << 32) | a;
}

Vec3 normal_of(const std::vector<Vec3>& V, const Tri& t)
{
    return glm::cross(V[t[1]] - V[t[0]], V[t[2]] - V[t[0]]);
}

// Triangles by the cells their boxes overlap (a triangle that moves is added to its new cells;
// stale entries are harmless: every candidate's box is tested again).
class Grid
{
public:
    Grid(const std::vector<Vec3>& V, const std::vector<Tri>& T) : V_(V), T_(T)
    {
        std::vector<double> len;
        len.reserve(T.size());
        Vec3 lo(1e300);
        for (const Tri& t : T)
        {
            double l = 0.0;
            for (int k = 0; k < 3; ++k)
            {
                l = std::max(l, glm::length(V[t[k]] - V[t[(k + 1) % 3]]));
                lo = glm::min(lo, V[t[k]]);
            }
            len.push_back(l);
        }
        lo_ = lo;
        if (!len.empty())
        {
            const std::size_t q = len.size() * 9 / 10; // most triangles in at most 2 cells per axis
            std::nth_element(len.begin(), len.begin() + static_cast<std::ptrdiff_t>(q), len.end());
            cell_ = len[q];
        }
        if (!(cell_ > 0.0) || !std::isfinite(cell_))
            cell_ = 1.0;
        for (std::uint32_t t = 0; t < T.size(); ++t)
            insert(t);
        stamp_.assign(T.size(), 0);
    }

    void insert(std::uint32_t t)
    {
        if (spans_many(t))
            big_.push_back(t);
        else
            for_cells(t, [&](std::uint64_t k) { cells_[k].push_back(t); });
    }

    //! Triangles (not t, proper) that cross t.
    void crossers(std::uint32_t t, std::vector<std::uint32_t>& out)
    {
        out.clear();
        if (intersect::degenerate(V_, T_[t]))
            return;
        ++now_;
        stamp_[t] = now_;
        Vec3 lo, hi;
        box(t, lo, hi);
        auto test = [&](std::uint32_t u) {
            ++work_;
            if (stamp_[u] == now_)
                return;
            stamp_[u] = now_;
            Vec3 ulo, uhi;
            box(u, ulo, uhi);
            if (ulo.x > hi.x || ulo.y > hi.y || ulo.z > hi.z || lo.x > uhi.x || lo.y > uhi.y || lo.z > uhi.z)
                return;
            if (!intersect::degenerate(V_, T_[u]) && intersect::triangles_cross(V_, T_[t], T_[u]))
                out.push_back(u);
        };
        for (const std::uint32_t u : big_)
            test(u);
        if (spans_many(t))
        {
            // a big one: every triangle
            for (const auto& [k, list] : cells_)
                for (const std::uint32_t u : list)
                    test(u);
            return;
        }
        for_cells(t, [&](std::uint64_t k) {
            const auto it = cells_.find(k);
            if (it == cells_.end())
                return;
            for (const std::uint32_t u : it->second)
                test(u);
        });
    }

    //! Triangles looked at so far (the pass's work budget).
    std::uint64_t work() const { return work_; }

private:
    bool spans_many(std::uint32_t t) const
    {
        Vec3 lo, hi;
        box(t, lo, hi);
        for (int k = 0; k < 3; ++k)
            if (std::floor((hi[k] - lo_[k]) / cell_) - std::floor((lo[k] - lo_[k]) / cell_) > 3.0)
                return true;
        return false;
    }
    void box(std::uint32_t t, Vec3& lo, Vec3& hi) const
    {
        lo = glm::min(glm::min(V_[T_[t][0]], V_[T_[t][1]]), V_[T_[t][2]]);
        hi = glm::max(glm::max(V_[T_[t][0]], V_[T_[t][1]]), V_[T_[t][2]]);
    }
    template <class F>
    void for_cells(std::uint32_t t, F&& f) const
    {
        Vec3 lo, hi;
        box(t, lo, hi);
        std::int64_t a[3], b[3];
        for (int k = 0; k < 3; ++k)
        {
            a[k] = ::engine::detail::cell_floor((lo[k] - lo_[k]) / cell_);
            b[k] = ::engine::detail::cell_floor((hi[k] - lo_[k]) / cell_);
        }
        for (std::int64_t i = a[0]; i <= b[0]; ++i)
            for (std::int64_t j = a[1]; j <= b[1]; ++j)
                for (std::int64_t k = a[2]; k <= b[2]; ++k)
                    f(::engine::detail::cell_key(i, j, k));
    }

    const std::vector<Vec3>& V_;
    const std::vector<Tri>& T_;
    Vec3 lo_{0.0};
    double cell_ = 1.0;
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> cells_;
    std::vector<std::uint32_t> big_; // triangles over more than 4 cells on an axis: met by every query
    std::vector<std::uint32_t> stamp_;
    std::uint32_t now_ = 0;
    std::uint64_t work_ = 0;
};

} // namespace

UntangleResult untangle(const UntangleInput& in, const std::vector<std::pair<std::uint32_t, std::uint32_t>>& pairs)
{
    UntangleResult res;
    res.pairs_before = pairs.size();
    if (pairs.empty())
        return res;
    std::vector<Vec3>& V = *in.positions;
    std::vector<Tri>& T = *in.triangles;
    const auto& patch = *in.patch_of_facet;
    const auto& kind = *in.vertex_kind;
    std::vector<std::vector<std::uint32_t>> star(V.size());
    for (std::uint32_t t = 0; t < T.size(); ++t)
        for (const auto v : T[t])
            star[v].push_back(t);
    std::unordered_set<std::uint64_t> fixed;
    for (const auto& [a, b] : *in.feature_edges)
        fixed.insert(ekey(a, b));
    Grid grid(V, T);
    std::map<std::uint32_t, TriangleBvh> bvh; // per patch, built when first needed
    std::unordered_map<std::uint32_t, std::vector<std::uint32_t>> patch_facets;
    auto tree = [&](std::uint32_t p) -> const TriangleBvh& {
        auto it = bvh.find(p);
        if (it == bvh.end())
        {
            if (patch_facets.empty())
                for (std::uint32_t f = 0; f < in.background_patch->size(); ++f)
                    patch_facets[(*in.background_patch)[f]].push_back(f);
            std::vector<std::uint32_t> facets = patch_facets[p];
            it = bvh.emplace(p, TriangleBvh{}).first;
            if (!facets.empty())
                it->second.build(in.background->positions, in.background->triangles, std::move(facets));
        }
        return it->second;
    };
    auto project = [&](std::uint32_t p, const Vec3& x) {
        const TriangleBvh& b = tree(p);
        if (b.empty())
            return x;
        const ClosestHit hit = b.closest(x);
        Vec3 q = hit.facet != invalid_id ? hit.point : x;
        if (in.round_to_float)
            q = Vec3(intersect::float_value(q.x), intersect::float_value(q.y), intersect::float_value(q.z));
        return q;
    };
    // The normal of the background facet of patch p nearest to x (zero if none).
    auto background_normal = [&](std::uint32_t p, const Vec3& x) {
        const TriangleBvh& b = tree(p);
        if (b.empty())
            return Vec3(0.0);
        const ClosestHit hit = b.closest(x);
        return hit.facet != invalid_id ? normal_of(in.background->positions, in.background->triangles[hit.facet])
                                       : Vec3(0.0);
    };
    std::vector<std::uint32_t> scratch;
    // Crossing pairs with at least one triangle in ts (each pair once).
    auto crossings = [&](const std::vector<std::uint32_t>& ts) {
        std::size_t n = 0;
        for (const std::uint32_t t : ts)
        {
            grid.crossers(t, scratch);
            for (const std::uint32_t u : scratch)
                n += std::find(ts.begin(), ts.end(), u) == ts.end() || t < u ? 1 : 0;
        }
        return n;
    };
    auto worst_angle = [&](const std::vector<std::uint32_t>& ts) {
        double m = 10.0;
        for (const std::uint32_t t : ts)
            m = std::min(m, min_angle(V[T[t][0]], V[T[t][1]], V[T[t][2]]));
        return m;
    };

    auto try_move = [&](std::uint32_t v) {
        if (kind[v] != 0 || star[v].empty())
            return false;
        const std::uint32_t p = patch[star[v][0]];
        for (const std::uint32_t t : star[v])
            if (patch[t] != p)
                return false;
        const std::vector<std::uint32_t> ts = star[v];
        const std::size_t before = crossings(ts);
        if (before == 0)
            return false;
        const double angle_before = worst_angle(ts);
        Vec3 ring(0.0);
        std::size_t nring = 0;
        for (const std::uint32_t t : ts)
            for (const auto w : T[t])
                if (w != v)
                {
                    ring += V[w];
                    ++nring;
                }
        ring /= static_cast<double>(nring);
        const Vec3 old = V[v];
        const Vec3 cands[3] = {project(p, ring), project(p, 0.5 * (old + ring)), project(p, old)};
        for (const Vec3& c : cands)
        {
            if (c == old)
                continue;
            V[v] = c;
            // each triangle of the star faces the way the background does there (a triangle
            // already turned over may come back)
            bool ok = true;
            for (std::size_t i = 0; i < ts.size() && ok; ++i)
            {
                const Tri& t = T[ts[i]];
                ok = glm::dot(normal_of(V, t), background_normal(p, (V[t[0]] + V[t[1]] + V[t[2]]) / 3.0)) > 0.0;
            }
            ok = ok && worst_angle(ts) >= std::min(angle_before, in.min_angle);
            if (ok)
            {
                for (const std::uint32_t t : ts)
                    grid.insert(t);
                if (crossings(ts) < before)
                {
                    ++res.moves;
                    return true;
                }
            }
            V[v] = old;
        }
        return false;
    };

    auto try_swap = [&](std::uint32_t t, int k) {
        const std::uint32_t x = T[t][k], y = T[t][(k + 1) % 3], z = T[t][(k + 2) % 3];
        if (fixed.count(ekey(x, y)))
            return false;
        std::uint32_t o = invalid_id;
        int shared = 0;
        for (const std::uint32_t u : star[x])
            if (u != t && std::find(T[u].begin(), T[u].end(), y) != T[u].end())
            {
                o = u;
                ++shared;
            }
        if (shared != 1 || patch[o] != patch[t])
            return false;
        // o = (y, x, w) in this orientation
        int ko = -1;
        for (int j = 0; j < 3; ++j)
            if (T[o][j] == y && T[o][(j + 1) % 3] == x)
                ko = j;
        if (ko < 0)
            return false;
        const std::uint32_t w = T[o][(ko + 2) % 3];
        if (w == z)
            return false;
        for (const std::uint32_t u : star[z])
            if (std::find(T[u].begin(), T[u].end(), w) != T[u].end())
                return false; // edge z-w exists already
        const Vec3 n0 = normal_of(V, T[t]), n1 = normal_of(V, T[o]);
        const double l0 = glm::length(n0), l1 = glm::length(n1);
        if (!(l0 > 0.0) || !(l1 > 0.0) || glm::dot(n0, n1) < std::cos(0.35) * l0 * l1)
            return false; // only where the two are nearly flat: a swap keeps the surface
        const std::vector<std::uint32_t> ts = {t, o};
        const std::size_t before = crossings(ts);
        if (before == 0)
            return false;
        const double angle_before = worst_angle(ts);
        const Tri old_t = T[t], old_o = T[o];
        T[t] = {x, w, z};
        T[o] = {w, y, z};
        const Vec3 n = n0 + n1;
        bool ok = glm::dot(normal_of(V, T[t]), n) > 0.0 && glm::dot(normal_of(V, T[o]), n) > 0.0 &&
                  worst_angle(ts) >= std::min(angle_before, in.min_angle);
        if (ok)
        {
            grid.insert(t);
            grid.insert(o);
            ok = crossings(ts) < before;
        }
        if (!ok)
        {
            T[t] = old_t;
            T[o] = old_o;
            return false;
        }
        auto drop = [&](std::uint32_t v, std::uint32_t f) { star[v].erase(std::find(star[v].begin(), star[v].end(), f)); };
        drop(x, o);
        drop(y, t);
        star[z].push_back(o);
        star[w].push_back(t);
        ++res.swaps;
        return true;
    };

    // A bound on the triangles looked at (a few seconds at most): the pass is an extra, and a
    // graded mesh with many triangles over several cells makes each look dearer.
    const std::uint64_t budget = 200'000'000ull;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> work = pairs;
    for (int sweep = 0; sweep < 4 && !work.empty() && grid.work() < budget; ++sweep)
    {
        bool changed = false;
        for (const auto& [a, b] : work)
        {
            if (grid.work() >= budget)
                break;
            if (!intersect::triangles_cross(V, T[a], T[b]))
                continue;
            bool done = false;
            for (const std::uint32_t t : {a, b})
                for (int k = 0; k < 3 && !done; ++k)
                    done = try_move(T[t][k]);
            for (const std::uint32_t t : {a, b})
                for (int k = 0; k < 3 && !done; ++k)
                    done = try_swap(t, k);
            changed = changed || done;
        }
        if (!changed)
            break;
        // the pairs left around the triangles worked on
        std::unordered_set<std::uint32_t> around;
        for (const auto& [a, b] : work)
            for (const std::uint32_t t : {a, b})
                for (const auto v : T[t])
                    for (const std::uint32_t u : star[v])
                        around.insert(u);
        std::vector<std::pair<std::uint32_t, std::uint32_t>> next;
        for (const std::uint32_t t : around)
        {
            grid.crossers(t, scratch);
            for (const std::uint32_t u : scratch)
                next.emplace_back(std::min(t, u), std::max(t, u));
        }
        std::sort(next.begin(), next.end());
        next.erase(std::unique(next.begin(), next.end()), next.end());
        work.swap(next);
    }
    return res;
}

} // namespace engine::detail
