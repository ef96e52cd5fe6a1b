#pragma once
// Internal: the facets of a triangle list around each of its vertices, kept up to date by the
// collapses and edge flips of the union's clean-up passes (self_check.cpp's improve_cut_facets,
// slivers.cpp's flip_slivers).
#include <algorithm>
#include <cstdint>
#include <vector>

#include "engine/core/soup.h"

namespace engine::intersect {

struct VertexStars
{
    std::vector<std::vector<std::uint32_t>> of; //!< per vertex: the facets using it

    VertexStars(std::size_t vertices, const std::vector<Tri>& T) : of(vertices)
    {
        for (std::uint32_t f = 0; f < T.size(); ++f)
            for (const auto v : T[f])
                of[v].push_back(f);
    }

    void drop(std::uint32_t v, std::uint32_t f)
    {
        auto& s = of[v];
        s.erase(std::remove(s.begin(), s.end(), f), s.end());
    }

    //! The facets using both a and b, in the order of a's star.
    std::vector<std::uint32_t> with_edge(const std::vector<Tri>& T, std::uint32_t a, std::uint32_t b) const
    {
        std::vector<std::uint32_t> r;
        for (const auto f : of[a])
            if (T[f][0] == b || T[f][1] == b || T[f][2] == b)
                r.push_back(f);
        return r;
    }

    //! Flips the edge a-b of f = (a, b, c) and g = (b, a, d): f = (a, d, c), g = (d, b, c).
    void flip(std::vector<Tri>& T, std::uint32_t f, std::uint32_t g, std::uint32_t a, std::uint32_t b,
              std::uint32_t c, std::uint32_t d)
    {
        T[f] = Tri{a, d, c};
        T[g] = Tri{d, b, c};
        drop(b, f);
        drop(a, g);
        of[d].push_back(f);
        of[c].push_back(g);
    }
};

//! The corner d of g = (b, a, d) across its edge b -> a, or invalid_id if g has no such edge.
inline std::uint32_t apex_across(const Tri& g, std::uint32_t a, std::uint32_t b)
{
    std::uint32_t d = invalid_id;
    for (std::size_t j = 0; j < 3; ++j)
        if (g[j] == b && g[(j + 1) % 3] == a)
            d = g[(j + 2) % 3];
    return d;
}

} // namespace engine::intersect
