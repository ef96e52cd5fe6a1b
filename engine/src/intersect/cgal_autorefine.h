#pragma once
// The stage's previous method (CGAL 5.5 experimental autorefinement + patch classification),
// kept as the fallback of the exact arrangement. See docs/intersections.md.
#include "engine/repair/intersections.h"

namespace engine::intersect {

IntersectionResult remove_intersections_cgal(const IndexedSoup& input, const IntersectionOptions& options,
                                             Progress& progress);

} // namespace engine::intersect
