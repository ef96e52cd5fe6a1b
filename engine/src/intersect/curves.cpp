// The intersection curves of the union as polylines (shared by the arrangement and the CGAL path).
#include "intersect/arrangement.h"

#include <algorithm>
#include <set>

namespace engine::intersect {

ElementSet intersection_curves(const std::map<std::uint32_t, std::vector<std::uint32_t>>& adjacency)
{
    ElementSet curves{"intersection_curve", ElementType::Vertex,
                      "intersection curves between parts (polylines of output vertices)", {}, {0}};
    std::set<std::pair<std::uint32_t, std::uint32_t>> used;
    const auto key = [](std::uint32_t a, std::uint32_t b) { return std::pair{std::min(a, b), std::max(a, b)}; };
    const auto walk = [&](std::uint32_t start, std::uint32_t next) {
        curves.ids.push_back(start);
        std::uint32_t prev = start, cur = next;
        used.insert(key(prev, cur));
        while (true)
        {
            curves.ids.push_back(cur);
            const auto& adj = adjacency.at(cur);
            if (adj.size() != 2 || cur == start)
                break;
            const std::uint32_t nxt = adj[0] == prev ? adj[1] : adj[0];
            if (!used.insert(key(cur, nxt)).second)
                break;
            prev = cur;
            cur = nxt;
        }
        curves.offsets.push_back(static_cast<std::uint32_t>(curves.ids.size()));
    };
    for (int loops = 0; loops < 2; ++loops)
        for (const auto& [v, adj] : adjacency)
        {
            if (loops == 0 && adj.size() == 2)
                continue; // first the open chains, from their ends
            for (const auto n : adj)
                if (!used.count(key(v, n)))
                    walk(v, n);
        }
    return curves;
}

} // namespace engine::intersect
