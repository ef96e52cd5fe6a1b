#include "engine/core/incidence.h"

namespace engine {

VertexIncidence build_vertex_incidence(const std::vector<Tri>& triangles, std::size_t vertex_count)
{
    VertexIncidence inc;
    inc.offsets.assign(vertex_count + 1, 0);
    for (const Tri& t : triangles)
        for (const std::uint32_t v : t)
            if (v < vertex_count)
                ++inc.offsets[v + 1];
    for (std::size_t v = 0; v < vertex_count; ++v)
        inc.offsets[v + 1] += inc.offsets[v];
    inc.corners.resize(inc.offsets.back());
    std::vector<std::uint32_t> fill(inc.offsets.begin(), inc.offsets.end() - 1);
    const std::uint32_t nf = static_cast<std::uint32_t>(triangles.size());
    for (std::uint32_t f = 0; f < nf; ++f)
        for (std::uint32_t c = 0; c < 3; ++c)
        {
            const std::uint32_t v = triangles[f][c];
            if (v < vertex_count)
                inc.corners[fill[v]++] = f * 3 + c;
        }
    return inc;
}

} // namespace engine
