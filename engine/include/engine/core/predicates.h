#pragma once
//! \file predicates.h
//! \brief Exact geometric predicates on double coordinates (CGAL filtered exact arithmetic).
#include "engine/core/soup.h"

namespace engine {

//! True if the three points are exactly collinear (a zero-area facet), including repeated points.
bool collinear_exact(const Vec3& a, const Vec3& b, const Vec3& c);

//! Sign of the orientation of d relative to the plane (a, b, c): +1, 0 or -1, exact.
int orient3d_exact(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d);

} // namespace engine
