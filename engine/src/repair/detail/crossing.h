#pragma once
// The repair stages' exact facet crossing test (not public API), shared by `gaps` (its fill
// checks) and `fill_loop` (the viewer's one-loop fill). Positions come through an accessor
// `P(vertex id) -> Vec3` so a caller can test facets on vertices it has not appended yet.
#include <cstdint>
#include <vector>

#include "engine/core/predicates.h"
#include "engine/core/soup.h"

namespace engine::detail {

//! Does segment p-q meet triangle t? Exact orientation tests; touching counts; a segment in the
//! triangle's plane does not (coplanar overlaps are left alone, as the stage does).
template <class Pos>
bool segment_meets_triangle(const Pos& P, std::uint32_t p, std::uint32_t q, const Tri& t)
{
    const int o1 = orient3d_exact(P(t[0]), P(t[1]), P(t[2]), P(p));
    const int o2 = orient3d_exact(P(t[0]), P(t[1]), P(t[2]), P(q));
    if (o1 == o2 && o1 != 0)
        return false;
    if (o1 == 0 && o2 == 0)
        return false;
    const int s1 = orient3d_exact(P(p), P(q), P(t[0]), P(t[1]));
    const int s2 = orient3d_exact(P(p), P(q), P(t[1]), P(t[2]));
    const int s3 = orient3d_exact(P(p), P(q), P(t[2]), P(t[0]));
    const bool neg = s1 < 0 || s2 < 0 || s3 < 0, pos = s1 > 0 || s2 > 0 || s3 > 0;
    return !(neg && pos);
}

//! Do two facets cross each other, beyond what they share? Facets with a common edge only
//! conflict if they lie folded onto each other (coplanar, third corners on the same side); with
//! a common vertex, if an edge of one not at that vertex passes through the other; otherwise,
//! if an edge of either meets the other. The same facet twice crosses. (Coplanar overlaps
//! without a common edge are not seen.)
template <class Pos>
bool facets_cross(const Pos& P, const Tri& s, const Tri& t)
{
    auto in = [](std::uint32_t v, const Tri& u) { return v == u[0] || v == u[1] || v == u[2]; };
    int shared = 0;
    for (const auto x : s)
        shared += in(x, t) ? 1 : 0;
    if (shared >= 3)
        return true;
    if (shared == 2)
    {
        std::uint32_t e0 = invalid_id, e1 = invalid_id, ps = invalid_id, pt = invalid_id;
        for (const auto x : s)
            if (in(x, t))
                (e0 == invalid_id ? e0 : e1) = x;
            else
                ps = x;
        for (const auto y : t)
            if (y != e0 && y != e1)
                pt = y;
        if (orient3d_exact(P(e0), P(e1), P(ps), P(pt)) != 0)
            return false;
        // Coplanar: same side of the shared edge = folded onto each other.
        const Vec3 n = glm::cross(P(e1) - P(e0), P(ps) - P(e0));
        return glm::dot(glm::cross(P(e1) - P(e0), P(pt) - P(e0)), n) > 0.0;
    }
    for (std::size_t k = 0; k < 3; ++k)
    {
        const auto x = s[k], y = s[(k + 1) % 3];
        if (!(shared == 1 && (in(x, t) || in(y, t))) && segment_meets_triangle(P, x, y, t))
            return true;
        const auto u = t[k], v = t[(k + 1) % 3];
        if (!(shared == 1 && (in(u, s) || in(v, s))) && segment_meets_triangle(P, u, v, s))
            return true;
    }
    return false;
}

//! The accessor for positions held in a vector.
struct VectorPositions
{
    const std::vector<Vec3>& p;
    const Vec3& operator()(std::uint32_t i) const { return p[i]; }
};

//! facets_cross on positions held in a vector.
inline bool facets_cross(const std::vector<Vec3>& P, const Tri& s, const Tri& t)
{
    return facets_cross(VectorPositions{P}, s, t);
}

} // namespace engine::detail
