#include "detail/mutable_surface.h"

#include <algorithm>

namespace engine::detail {

MutableSurface::MutableSurface(const IndexedSoup& in) : s(in), alive(in.facet_count(), 1)
{
    s.materialize();
    offsets_.assign(s.positions.size() + 1, 0);
    for (const auto& t : s.triangles)
        for (const auto v : t)
            ++offsets_[v + 1];
    for (std::size_t i = 1; i < offsets_.size(); ++i)
        offsets_[i] += offsets_[i - 1];
    facets_.resize(offsets_.back());
    std::vector<std::uint32_t> fill(offsets_.begin(), offsets_.end() - 1);
    for (std::uint32_t f = 0; f < s.triangles.size(); ++f)
        for (const auto v : s.triangles[f])
            facets_[fill[v]++] = f;
}

std::vector<std::uint32_t> MutableSurface::facets_of(std::uint32_t v) const
{
    std::vector<std::uint32_t> out;
    auto consider = [&](std::uint32_t f) {
        const auto& t = s.triangles[f];
        if (alive[f] && (t[0] == v || t[1] == v || t[2] == v) &&
            std::find(out.begin(), out.end(), f) == out.end())
            out.push_back(f);
    };
    if (v + 1 < offsets_.size())
        for (std::uint32_t k = offsets_[v]; k < offsets_[v + 1]; ++k)
            consider(facets_[k]);
    const auto it = extra_.find(v);
    if (it != extra_.end())
        for (const auto f : it->second)
            consider(f);
    return out;
}

std::vector<std::uint32_t> MutableSurface::facets_on_edge(std::uint32_t a, std::uint32_t b,
                                                          std::uint32_t except) const
{
    std::vector<std::uint32_t> out;
    for (const auto f : facets_of(a)) {
        const auto& t = s.triangles[f];
        if (f != except && (t[0] == b || t[1] == b || t[2] == b))
            out.push_back(f);
    }
    return out;
}

int MutableSurface::edge_corner(std::uint32_t f, std::uint32_t a, std::uint32_t b) const
{
    const auto& t = s.triangles[f];
    for (int c = 0; c < 3; ++c) {
        const auto x = t[static_cast<std::size_t>(c)], y = t[static_cast<std::size_t>((c + 1) % 3)];
        if ((x == a && y == b) || (x == b && y == a))
            return c;
    }
    return -1;
}

void MutableSurface::set(std::uint32_t f, const Tri& t)
{
    s.triangles[f] = t;
    for (const auto v : t)
        extra_[v].push_back(f);
}

IndexedSoup MutableSurface::compact(std::vector<std::uint32_t>& new_id) const
{
    return keep_facets(s, alive, &new_id);
}

} // namespace engine::detail
