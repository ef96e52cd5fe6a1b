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
    // The CSR part is in ascending facet order with repeats adjacent, so it is deduplicated by
    // its last entry and searched by bisection; only the later additions are searched linearly.
    // The same order as a linear search of everything (a fan pole of thousands of facets made
    // that quadratic: manifold/Generic_Twin_right spent 30 s in sticking).
    std::vector<std::uint32_t> out;
    auto has_v = [&](std::uint32_t f) {
        const auto& t = s.triangles[f];
        return alive[f] && (t[0] == v || t[1] == v || t[2] == v);
    };
    if (v + 1 < offsets_.size())
        for (std::uint32_t k = offsets_[v]; k < offsets_[v + 1]; ++k) {
            const auto f = facets_[k];
            if (has_v(f) && (out.empty() || out.back() != f))
                out.push_back(f);
        }
    const auto it = extra_.find(v);
    if (it != extra_.end()) {
        const std::size_t csr = out.size();
        for (const auto f : it->second)
            if (has_v(f) && !std::binary_search(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(csr), f) &&
                std::find(out.begin() + static_cast<std::ptrdiff_t>(csr), out.end(), f) == out.end())
                out.push_back(f);
    }
    return out;
}

std::size_t MutableSurface::incidence_count(std::uint32_t v) const
{
    std::size_t n = v + 1 < offsets_.size() ? offsets_[v + 1] - offsets_[v] : 0;
    const auto it = extra_.find(v);
    return n + (it != extra_.end() ? it->second.size() : 0);
}

std::vector<std::uint32_t> MutableSurface::facets_on_edge(std::uint32_t a, std::uint32_t b,
                                                          std::uint32_t except) const
{
    std::vector<std::uint32_t> out;
    if (incidence_count(b) < incidence_count(a)) {
        // Search the smaller star; the result is put in the order a's star would give.
        for (const auto f : facets_of(b)) {
            const auto& t = s.triangles[f];
            if (f != except && (t[0] == a || t[1] == a || t[2] == a))
                out.push_back(f);
        }
        if (out.size() > 1) {
            const auto csr_begin = facets_.begin() + (a + 1 < offsets_.size() ? offsets_[a] : 0);
            const auto csr_end = facets_.begin() + (a + 1 < offsets_.size() ? offsets_[a + 1] : 0);
            const auto it = extra_.find(a);
            auto key = [&](std::uint32_t f) -> std::pair<int, std::size_t> {
                if (std::binary_search(csr_begin, csr_end, f))
                    return {0, f};
                const auto& e = it->second; // f is a's facet: in the CSR part or added later
                return {1, static_cast<std::size_t>(std::find(e.begin(), e.end(), f) - e.begin())};
            };
            std::sort(out.begin(), out.end(), [&](std::uint32_t x, std::uint32_t y) { return key(x) < key(y); });
        }
        return out;
    }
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
