#include "engine/analysis/deviation.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/core/error.h"
#include "mesher/detail/bvh.h"

namespace engine {

namespace {

void check_indices(const IndexedSoup& s, const char* name)
{
    const std::size_t n = s.positions.size();
    for (const Tri& t : s.triangles)
        if (t[0] >= n || t[1] >= n || t[2] >= n)
            throw InvalidInput(std::string("vertex_deviation: a triangle of the ") + name +
                               " refers to a missing vertex");
}

} // namespace

std::vector<double> vertex_deviation(const IndexedSoup& mesh, const IndexedSoup& reference,
                                     Progress& progress)
{
    check_indices(mesh, "mesh");
    check_indices(reference, "reference");
    std::vector<double> out(mesh.positions.size(), 0.0);
    if (reference.triangles.empty() || mesh.triangles.empty())
        return out;
    const std::size_t samples = reference.positions.size() + reference.triangles.size();
    progress.begin_phase("deviation", out.size() + samples);
    constexpr std::size_t batch = 4096;
    std::size_t done = 0;
    auto step = [&] {
        if (++done % batch == 0)
        {
            progress.throw_if_stopped();
            progress.advance(batch);
        }
    };

    // (a) mesh vertices to the reference.
    detail::TriangleBvh to_reference;
    to_reference.build(reference.positions, reference.triangles);
    for (std::size_t v = 0; v < out.size(); ++v)
    {
        step();
        const detail::ClosestHit hit = to_reference.closest(mesh.positions[v]);
        if (hit.facet != invalid_id)
            out[v] = std::sqrt(hit.distance2);
    }

    // (b) reference samples to the mesh, charged to the corners of the mesh facet they land on.
    detail::TriangleBvh to_mesh;
    to_mesh.build(mesh.positions, mesh.triangles);
    auto charge = [&](const Vec3& p) {
        step();
        const detail::ClosestHit hit = to_mesh.closest(p);
        if (hit.facet == invalid_id)
            return;
        const double d = std::sqrt(hit.distance2);
        for (const std::uint32_t v : mesh.triangles[hit.facet])
            out[v] = std::max(out[v], d);
    };
    for (const Vec3& p : reference.positions)
        charge(p);
    for (const Tri& t : reference.triangles)
        charge((reference.positions[t[0]] + reference.positions[t[1]] + reference.positions[t[2]]) / 3.0);
    return out;
}

} // namespace engine
