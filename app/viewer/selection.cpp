#include "viewer/selection.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>

#include "engine/core/edges.h"

namespace app {

namespace {

engine::Vec3 unit_normal(const engine::IndexedSoup& s, std::uint32_t f)
{
    const auto& t = s.triangles[f];
    const engine::Vec3 n = glm::cross(s.positions[t[1]] - s.positions[t[0]], s.positions[t[2]] - s.positions[t[0]]);
    const double length = glm::length(n);
    return length > 0.0 ? n / length : engine::Vec3(0.0);
}

std::vector<std::uint32_t> flood(const engine::IndexedSoup& s, const std::vector<std::uint32_t>& seeds,
                                 double min_cos)
{
    const engine::EdgeTable table = engine::build_edge_table(s.triangles, s.vertex_count());
    // Facet -> its manifold edges' neighbour, via the table.
    std::vector<std::vector<std::uint32_t>> neighbours(s.facet_count());
    for (std::size_t e = 0; e < table.size(); ++e)
    {
        if (table.use_count(e) != 2)
            continue;
        const auto a = engine::EdgeTable::facet(table.uses[table.offsets[e]]);
        const auto b = engine::EdgeTable::facet(table.uses[table.offsets[e] + 1]);
        neighbours[a].push_back(b);
        neighbours[b].push_back(a);
    }
    std::vector<char> in(s.facet_count(), 0);
    std::vector<std::uint32_t> stack;
    for (const auto f : seeds)
        if (f < s.facet_count() && !in[f])
        {
            in[f] = 1;
            stack.push_back(f);
        }
    while (!stack.empty())
    {
        const auto f = stack.back();
        stack.pop_back();
        const engine::Vec3 nf = min_cos > -2.0 ? unit_normal(s, f) : engine::Vec3(0.0);
        for (const auto g : neighbours[f])
        {
            if (in[g])
                continue;
            if (min_cos > -2.0 && glm::dot(nf, unit_normal(s, g)) < min_cos)
                continue;
            in[g] = 1;
            stack.push_back(g);
        }
    }
    std::vector<std::uint32_t> out;
    for (std::size_t f = 0; f < in.size(); ++f)
        if (in[f])
            out.push_back(static_cast<std::uint32_t>(f));
    return out;
}

double distance_to_segment(const engine::Vec3& p, const engine::Vec3& a, const engine::Vec3& b)
{
    const engine::Vec3 ab = b - a;
    const double len2 = glm::dot(ab, ab);
    const double t = len2 > 0.0 ? std::clamp(glm::dot(p - a, ab) / len2, 0.0, 1.0) : 0.0;
    return glm::length(p - (a + t * ab));
}

} // namespace

void Selection::clear()
{
    facets.clear();
    vertex.reset();
    edge.reset();
    edge_pairs.clear();
    vertices.clear();
    ++change;
}

void Selection::set_facets(std::vector<std::uint32_t> ids, bool add)
{
    if (add)
        ids.insert(ids.end(), facets.begin(), facets.end());
    std::sort(ids.begin(), ids.end());
    ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
    facets = std::move(ids);
    ++change;
}

std::vector<std::uint32_t> grow_by_zone(const engine::IndexedSoup& surface, const std::vector<std::uint32_t>& seeds)
{
    return flood(surface, seeds, -3.0);
}

std::vector<std::uint32_t> grow_by_angle(const engine::IndexedSoup& surface, const std::vector<std::uint32_t>& seeds,
                                         double max_degrees)
{
    const double pi = 3.14159265358979323846;
    return flood(surface, seeds, std::cos(std::clamp(max_degrees, 0.0, 180.0) * pi / 180.0));
}

std::uint32_t nearest_corner(const engine::IndexedSoup& surface, std::uint32_t facet, const engine::Vec3& point)
{
    const auto& t = surface.triangles[facet];
    std::uint32_t best = t[0];
    double best_d = 1e300;
    for (const auto v : t)
    {
        const double d = glm::length(surface.positions[v] - point);
        if (d < best_d)
        {
            best_d = d;
            best = v;
        }
    }
    return best;
}

std::pair<std::uint32_t, std::uint32_t> nearest_edge(const engine::IndexedSoup& surface, std::uint32_t facet,
                                                     const engine::Vec3& point)
{
    const auto& t = surface.triangles[facet];
    std::pair<std::uint32_t, std::uint32_t> best{t[0], t[1]};
    double best_d = 1e300;
    for (std::size_t c = 0; c < 3; ++c)
    {
        const auto a = t[c], b = t[(c + 1) % 3];
        const double d = distance_to_segment(point, surface.positions[a], surface.positions[b]);
        if (d < best_d)
        {
            best_d = d;
            best = {a, b};
        }
    }
    return best;
}

engine::Box3 highlight_item(const engine::IndexedSoup& surface, const engine::ElementSet& set, std::size_t item,
                            Selection& selection)
{
    const std::vector<std::uint32_t> ids = item_ids(set, item);
    selection.clear();
    if (set.type == engine::ElementType::Facet)
        selection.set_facets(ids, false);
    else if (set.type == engine::ElementType::Edge)
        selection.edge_pairs = ids;
    else if (set.type == engine::ElementType::Vertex)
        selection.vertices = ids;
    return item_bounds(surface, set, item);
}

engine::ElementSet loop_as_set(const std::vector<std::uint32_t>& loop)
{
    engine::ElementSet set;
    set.kind = "hole";
    set.type = engine::ElementType::Edge;
    for (std::size_t k = 0; k < loop.size(); ++k)
    {
        set.ids.push_back(loop[k]);
        set.ids.push_back(loop[(k + 1) % loop.size()]);
    }
    set.offsets = {0, static_cast<std::uint32_t>(set.ids.size())};
    return set;
}

const engine::ElementSet* find_set(const std::vector<const engine::StageReport*>& reports, const std::string& kind)
{
    for (const auto* report : reports)
    {
        if (const auto* set = report->find_flagged(kind))
            return set;
        if (const auto* set = report->find_changed(kind))
            return set;
    }
    return nullptr;
}

std::vector<std::uint32_t> item_ids(const engine::ElementSet& set, std::size_t item)
{
    const std::size_t per = set.type == engine::ElementType::Edge ? 2 : 1;
    std::size_t first = item * per, last = first + per;
    if (!set.offsets.empty())
    {
        if (item + 1 >= set.offsets.size())
            return {};
        first = set.offsets[item];
        last = set.offsets[item + 1];
    }
    last = std::min(last, set.ids.size());
    if (first >= last)
        return {};
    return {set.ids.begin() + static_cast<std::ptrdiff_t>(first), set.ids.begin() + static_cast<std::ptrdiff_t>(last)};
}

engine::Box3 item_bounds(const engine::IndexedSoup& surface, const engine::ElementSet& set, std::size_t item)
{
    engine::Box3 box;
    for (const auto id : item_ids(set, item))
    {
        if (set.type == engine::ElementType::Facet)
        {
            if (id < surface.facet_count())
                for (const auto v : surface.triangles[id])
                    box.add(surface.positions[v]);
        }
        else if (set.type == engine::ElementType::Edge || set.type == engine::ElementType::Vertex)
        {
            if (id < surface.vertex_count())
                box.add(surface.positions[id]);
        }
    }
    return box;
}

} // namespace app
