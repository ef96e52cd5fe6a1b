#pragma once
// Generated fixtures for the mesher tests (closed, outward-oriented indexed surfaces) and a
// private binary STL reader (the engine readers are merged later).
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>

#include "engine/core/soup.h"
#include "engine/io/read.h"
#include "engine/repair/weld.h"

namespace shapes {

using engine::IndexedSoup;
using engine::Vec3;

inline IndexedSoup cube(double size = 1.0)
{
    IndexedSoup s;
    for (int i = 0; i < 8; ++i)
        s.positions.push_back({size * (i & 1), size * ((i >> 1) & 1), size * ((i >> 2) & 1)});
    const int q[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& f : q)
    {
        s.triangles.push_back({std::uint32_t(f[0]), std::uint32_t(f[1]), std::uint32_t(f[2])});
        s.triangles.push_back({std::uint32_t(f[0]), std::uint32_t(f[2]), std::uint32_t(f[3])});
    }
    return s;
}

//! Cylinder along z, radius r, height hgt, n segments, capped with fans (long thin side facets,
//! as CAD exports them).
inline IndexedSoup cylinder(double r, double hgt, int n)
{
    IndexedSoup s;
    for (int k = 0; k < 2; ++k)
        for (int i = 0; i < n; ++i)
        {
            const double a = 2 * 3.14159265358979323846 * i / n;
            s.positions.push_back({r * std::cos(a), r * std::sin(a), k * hgt});
        }
    const std::uint32_t c0 = std::uint32_t(s.positions.size());
    s.positions.push_back({0, 0, 0});
    s.positions.push_back({0, 0, hgt});
    const std::uint32_t N = std::uint32_t(n);
    for (std::uint32_t i = 0; i < N; ++i)
    {
        const std::uint32_t j = (i + 1) % N;
        s.triangles.push_back({i, j, N + j});
        s.triangles.push_back({i, N + j, N + i});
        s.triangles.push_back({c0, j, i});
        s.triangles.push_back({c0 + 1, N + i, N + j});
    }
    return s;
}

//! Cone along z: base circle of radius r at z = 0 (n segments, capped with a fan), apex at
//! z = hgt; its side facets run from the base to the tip, as CAD exports a cone.
inline IndexedSoup cone(double r, double hgt, int n)
{
    IndexedSoup s;
    for (int i = 0; i < n; ++i)
    {
        const double a = 2 * 3.14159265358979323846 * i / n;
        s.positions.push_back({r * std::cos(a), r * std::sin(a), 0.0});
    }
    const std::uint32_t N = std::uint32_t(n), c = N, tip = N + 1;
    s.positions.push_back({0, 0, 0});
    s.positions.push_back({0, 0, hgt});
    for (std::uint32_t i = 0; i < N; ++i)
    {
        const std::uint32_t j = (i + 1) % N;
        s.triangles.push_back({i, j, tip});
        s.triangles.push_back({c, j, i});
    }
    return s;
}

//! Icosphere of radius r (subdivided k times).
inline IndexedSoup sphere(double r, int k)
{
    IndexedSoup s;
    const double t = (1 + std::sqrt(5.0)) / 2;
    const double v[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                             {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    for (const auto& p : v)
        s.positions.push_back(glm::normalize(Vec3(p[0], p[1], p[2])) * r);
    s.triangles = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                   {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                   {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
    for (int it = 0; it < k; ++it)
    {
        std::vector<engine::Tri> next;
        std::vector<std::pair<std::uint64_t, std::uint32_t>> mids;
        auto mid = [&](std::uint32_t a, std::uint32_t b)
        {
            const std::uint64_t key = (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
            for (const auto& [kk, id] : mids)
                if (kk == key)
                    return id;
            s.positions.push_back(glm::normalize(s.positions[a] + s.positions[b]) * r);
            mids.push_back({key, std::uint32_t(s.positions.size() - 1)});
            return std::uint32_t(s.positions.size() - 1);
        };
        for (const auto& tr : s.triangles)
        {
            const std::uint32_t ab = mid(tr[0], tr[1]), bc = mid(tr[1], tr[2]), ca = mid(tr[2], tr[0]);
            next.push_back({tr[0], ab, ca});
            next.push_back({tr[1], bc, ab});
            next.push_back({tr[2], ca, bc});
            next.push_back({ab, bc, ca});
        }
        s.triangles = next;
    }
    return s;
}

//! Square plate [-1,1]² × [0, thick] with a round hole of radius r (n segments), closed.
inline IndexedSoup plate_with_hole(double r, double thick, int n)
{
    IndexedSoup s;
    // Per layer: n hole points then n outer points on the square (radial projection).
    for (int k = 0; k < 2; ++k)
    {
        for (int i = 0; i < n; ++i)
        {
            const double a = 2 * 3.14159265358979323846 * i / n;
            s.positions.push_back({r * std::cos(a), r * std::sin(a), k * thick});
        }
        for (int i = 0; i < n; ++i)
        {
            const double a = 2 * 3.14159265358979323846 * i / n;
            const double c = std::cos(a), d = std::sin(a);
            const double m = std::max(std::abs(c), std::abs(d));
            s.positions.push_back({c / m, d / m, k * thick});
        }
    }
    const std::uint32_t N = std::uint32_t(n);
    auto H = [&](int k, std::uint32_t i) { return std::uint32_t(k) * 2 * N + (i % N); };
    auto O = [&](int k, std::uint32_t i) { return std::uint32_t(k) * 2 * N + N + (i % N); };
    for (std::uint32_t i = 0; i < N; ++i)
    {
        const std::uint32_t j = i + 1;
        // bottom (normal -z) and top (+z)
        s.triangles.push_back({H(0, i), O(0, j), O(0, i)});
        s.triangles.push_back({H(0, i), H(0, j), O(0, j)});
        s.triangles.push_back({H(1, i), O(1, i), O(1, j)});
        s.triangles.push_back({H(1, i), O(1, j), H(1, j)});
        // outer wall (outward) and hole wall (towards the axis)
        s.triangles.push_back({O(0, i), O(0, j), O(1, j)});
        s.triangles.push_back({O(0, i), O(1, j), O(1, i)});
        s.triangles.push_back({H(0, i), H(1, j), H(0, j)});
        s.triangles.push_back({H(0, i), H(1, i), H(1, j)});
    }
    return s;
}


//! A corpus model read and welded exactly (through the engine's reader).
inline IndexedSoup read_welded(const std::string& path)
{
    return engine::weld_vertices(engine::read_model(path)).surface;
}

} // namespace shapes
