// Repair II: the union of intersecting parts by an exact mesh arrangement (intersect/), with
// CGAL's autorefinement as the fallback should the arrangement fail. No CGAL here, so this
// file compiles in a second.
#include "engine/repair/intersections.h"

#include "intersect/arrangement.h"
#include "intersect/cgal_autorefine.h"

#include <exception>
#include <string>

namespace engine {

IntersectionResult remove_intersections(const IndexedSoup& input, const IntersectionOptions& options,
                                        Progress& progress)
{
    for (const auto& t : input.triangles)
        for (const auto v : t)
            if (v >= input.positions.size())
                throw InvalidInput("remove_intersections: a triangle refers to vertex " + std::to_string(v) +
                                   " of " + std::to_string(input.positions.size()));
    if (options.use_cgal_autorefine)
        return intersect::remove_intersections_cgal(input, options, progress);
    std::string why;
    try {
        return intersect::arrangement_union(input, options, progress);
    } catch (const Cancelled&) {
        throw;
    } catch (const std::exception& e) {
        why = e.what();
    }
    IntersectionResult r = intersect::remove_intersections_cgal(input, options, progress);
    r.report.set_count("arrangement_failed", 1);
    r.report.warnings.push_back("intersections: the exact arrangement failed (" + why +
                                "); CGAL's autorefinement was used instead");
    return r;
}

} // namespace engine
