#pragma once
// Internal: vertices by position. Repaired surfaces may keep distinct vertices at one point (a
// pinch the repair left by position: two fans of one point, split so that every edge has two
// facets), and the mesher keeps one node per fan there. A written file joins them again, and
// a checker (meshstats, TetGen) sees triangles that only touch at that point. The exact pair
// tests are run on these ids so that they judge the surface the same way.
#include <algorithm>
#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "engine/core/soup.h"
#include "intersect/arrangement.h"

namespace engine::detail {

//! Per vertex the smallest id at the same position (exact equality of the coordinates).
inline std::vector<std::uint32_t> canonical_ids(const std::vector<Vec3>& P)
{
    std::vector<std::uint32_t> order(P.size());
    for (std::uint32_t i = 0; i < order.size(); ++i)
        order[i] = i;
    auto less = [&P](std::uint32_t a, std::uint32_t b)
    {
        if (P[a].x != P[b].x)
            return P[a].x < P[b].x;
        if (P[a].y != P[b].y)
            return P[a].y < P[b].y;
        if (P[a].z != P[b].z)
            return P[a].z < P[b].z;
        return a < b;
    };
    std::sort(order.begin(), order.end(), less);
    std::vector<std::uint32_t> cid(P.size());
    for (std::size_t i = 0; i < order.size(); ++i)
        cid[order[i]] = (i > 0 && P[order[i]] == P[order[i - 1]]) ? cid[order[i - 1]] : order[i];
    return cid;
}

//! \p T with every corner replaced by its canonical id (same facet order).
inline std::vector<Tri> canonical_tris(const std::vector<Tri>& T, const std::vector<std::uint32_t>& cid)
{
    std::vector<Tri> out(T.size());
    for (std::size_t f = 0; f < T.size(); ++f)
        out[f] = {cid[T[f][0]], cid[T[f][1]], cid[T[f][2]]};
    return out;
}

//! True if some vertex shares its position with another (then canonical_tris() differs from T).
inline bool has_copies(const std::vector<std::uint32_t>& cid)
{
    for (std::uint32_t v = 0; v < cid.size(); ++v)
        if (cid[v] != v)
            return true;
    return false;
}

//! Crossing pairs (facet ids of \p T) as a written file shows them: vertices at one point are
//! one vertex (the fans of a pinch only touch there), and two facets on the same three points
//! (two bodies' faces that came to coincide) are a pair as well, which the pair test on shared
//! ids would skip. Without copies this is self_intersections(P, T).
//! \p cid: canonical_ids(P), where the caller has it already.
inline std::vector<std::pair<std::uint32_t, std::uint32_t>>
crossings_by_position(const std::vector<Vec3>& P, const std::vector<Tri>& T, const std::vector<std::uint32_t>& cid)
{
    if (!has_copies(cid))
        return intersect::self_intersections(P, T);
    const std::vector<Tri> joined = canonical_tris(T, cid);
    auto pairs = intersect::self_intersections(P, joined);
    // Facets on the same three points through different ids (two facets with the same ids are
    // left to the edge counts, as without copies); degenerate ones are out, as in the pair test.
    std::vector<std::pair<Tri, std::uint32_t>> keyed;
    for (std::uint32_t f = 0; f < joined.size(); ++f)
    {
        if (intersect::degenerate(P, joined[f]))
            continue;
        Tri k = joined[f];
        std::sort(k.begin(), k.end());
        keyed.emplace_back(k, f);
    }
    std::sort(keyed.begin(), keyed.end());
    auto sorted_ids = [&T](std::uint32_t f)
    {
        Tri k = T[f];
        std::sort(k.begin(), k.end());
        return k;
    };
    for (std::size_t i = 0; i < keyed.size();)
    {
        std::size_t j = i + 1;
        while (j < keyed.size() && keyed[j].first == keyed[i].first)
            ++j;
        for (std::size_t a = i; a < j; ++a)
            for (std::size_t b = a + 1; b < j; ++b)
                if (sorted_ids(keyed[a].second) != sorted_ids(keyed[b].second))
                    pairs.emplace_back(std::min(keyed[a].second, keyed[b].second),
                                       std::max(keyed[a].second, keyed[b].second));
        i = j;
    }
    std::sort(pairs.begin(), pairs.end());
    pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
    return pairs;
}

inline std::vector<std::pair<std::uint32_t, std::uint32_t>> crossings_by_position(const std::vector<Vec3>& P,
                                                                                const std::vector<Tri>& T)
{
    return crossings_by_position(P, T, canonical_ids(P));
}

} // namespace engine::detail
