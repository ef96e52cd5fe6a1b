#pragma once
// Internal: the smallest angle of a triangle (the mesher's fronts and improvement, the untangle
// pass).
#include <algorithm>
#include <cmath>
#include <utility>

#include "engine/core/soup.h"

namespace engine::detail {

//! Smallest angle of a triangle, in radians (0 for one with a zero-length edge).
inline double min_angle(const Vec3& a, const Vec3& b, const Vec3& c)
{
    const double la = glm::length(b - c), lb = glm::length(c - a), lc = glm::length(a - b);
    if (!(la > 0) || !(lb > 0) || !(lc > 0))
        return 0.0;
    // Smallest angle is opposite the shortest edge.
    double s0 = la, s1 = lb, s2 = lc;
    if (s1 < s0)
        std::swap(s0, s1);
    if (s2 < s0)
        std::swap(s0, s2);
    const double cosv = (s1 * s1 + s2 * s2 - s0 * s0) / (2.0 * s1 * s2);
    return std::acos(std::clamp(cosv, -1.0, 1.0));
}

} // namespace engine::detail
