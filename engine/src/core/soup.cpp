#include "engine/core/soup.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <glm/common.hpp>

namespace engine {

void IndexedSoup::materialize()
{
    if (part.empty())
        part.assign(triangles.size(), 0u);
    if (source_facet.empty()) {
        source_facet.resize(triangles.size());
        std::iota(source_facet.begin(), source_facet.end(), 0u);
    }
}

void Box3::add(const Vec3& p)
{
    min = glm::min(min, p);
    max = glm::max(max, p);
}

double Box3::diagonal() const
{
    if (empty())
        return 0.0;
    const Vec3 d = max - min;
    return std::sqrt(d.x * d.x + d.y * d.y + d.z * d.z);
}

Box3 bounding_box(const std::vector<Vec3>& points)
{
    Box3 box;
    for (const auto& p : points)
        box.add(p);
    return box;
}

} // namespace engine
