#include "engine/core/predicates.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>

namespace engine {

namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
K::Point_3 pt(const Vec3& p) { return {p.x, p.y, p.z}; }
} // namespace

bool collinear_exact(const Vec3& a, const Vec3& b, const Vec3& c)
{
    return CGAL::collinear(pt(a), pt(b), pt(c));
}

int orient3d_exact(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d)
{
    // CGAL::orientation is positive when d lies on the positive side of (a, b, c).
    switch (CGAL::orientation(pt(a), pt(b), pt(c), pt(d))) {
    case CGAL::POSITIVE: return 1;
    case CGAL::NEGATIVE: return -1;
    default: return 0;
    }
}

} // namespace engine
