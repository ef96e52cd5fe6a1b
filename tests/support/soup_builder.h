#pragma once
// Hand-built test surfaces: a soup made facet by facet, vertices shared by exact coordinates.
#include <algorithm>
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <utility>

#include "engine/core/soup.h"

namespace fixtures {

//! Each triangle is turned so its normal points along the outward direction given.
struct SoupBuilder
{
    engine::IndexedSoup s;
    std::map<std::array<double, 3>, std::uint32_t> at;
    std::uint32_t v(const engine::Vec3& p)
    {
        auto [it, fresh] = at.try_emplace({p.x, p.y, p.z}, static_cast<std::uint32_t>(s.positions.size()));
        if (fresh)
            s.positions.push_back(p);
        return it->second;
    }
    void tri(const engine::Vec3& a, const engine::Vec3& b, const engine::Vec3& c, const engine::Vec3& out)
    {
        engine::Tri t{v(a), v(b), v(c)};
        if (glm::dot(glm::cross(b - a, c - a), out) < 0.0)
            std::swap(t[1], t[2]);
        s.triangles.push_back(t);
    }
    //! Quad a b c d (in order around it) as triangles a b c and a c d.
    void quad(const engine::Vec3& a, const engine::Vec3& b, const engine::Vec3& c, const engine::Vec3& d,
              const engine::Vec3& out)
    {
        tri(a, b, c, out);
        tri(a, c, d, out);
    }
    //! The faces of the box [lo, hi] except those named in skip ("-z", "+z", ...).
    void box(const engine::Vec3& lo, const engine::Vec3& hi, const std::string& skip)
    {
        for (int axis = 0; axis < 3; ++axis)
            for (int side = 0; side < 2; ++side) {
                const std::string name = std::string(side ? "+" : "-") + "xyz"[axis];
                if (skip.find(name) != std::string::npos)
                    continue;
                const int u = (axis + 1) % 3, w = (axis + 2) % 3;
                engine::Vec3 c[4];
                for (int k = 0; k < 4; ++k) {
                    c[k][axis] = side ? hi[axis] : lo[axis];
                    c[k][u] = (k == 1 || k == 2) ? hi[u] : lo[u];
                    c[k][w] = (k >= 2) ? hi[w] : lo[w];
                }
                engine::Vec3 out{0.0};
                out[axis] = side ? 1.0 : -1.0;
                quad(c[0], c[1], c[2], c[3], out);
            }
    }
};

//! Edges (by vertex ids) used by an odd number of facets.
inline std::size_t odd_edges(const engine::IndexedSoup& s)
{
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
    for (const auto& t : s.triangles)
        for (int k = 0; k < 3; ++k) {
            const auto a = t[static_cast<std::size_t>(k)], b = t[static_cast<std::size_t>((k + 1) % 3)];
            uses[{std::min(a, b), std::max(a, b)}] += 1;
        }
    std::size_t n = 0;
    for (const auto& [e, u] : uses)
        n += u % 2;
    return n;
}

} // namespace fixtures
