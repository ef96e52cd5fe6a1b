#include "viewer/overlays.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <glm/geometric.hpp>

#include "engine/core/edges.h"
#include "engine/pipeline.h"
#include "viewer/document.h"

namespace app {

namespace {

//! Union-find over facets, smallest root first so a group's id follows its first facet.
struct Groups
{
    std::vector<std::uint32_t> parent;
    explicit Groups(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
    std::uint32_t find(std::uint32_t x)
    {
        while (parent[x] != x)
        {
            parent[x] = parent[parent[x]];
            x = parent[x];
        }
        return x;
    }
    void unite(std::uint32_t a, std::uint32_t b)
    {
        a = find(a);
        b = find(b);
        if (a != b)
            parent[std::max(a, b)] = std::min(a, b);
    }
};

//! Renumbers labels 0, 1, ... in order of first appearance.
FacetGroups renumber(const std::vector<std::uint32_t>& labels)
{
    FacetGroups out;
    out.facet_group.resize(labels.size());
    std::vector<std::uint32_t> ids;
    const std::uint32_t none = ~std::uint32_t{0};
    for (std::size_t f = 0; f < labels.size(); ++f)
    {
        const std::uint32_t l = labels[f];
        if (l >= ids.size())
            ids.resize(std::size_t{l} + 1, none);
        if (ids[l] == none)
            ids[l] = static_cast<std::uint32_t>(out.count++);
        out.facet_group[f] = ids[l];
    }
    return out;
}

std::uint32_t hash32(std::uint32_t x)
{
    x ^= x >> 16;
    x *= 0x7feb352dU;
    x ^= x >> 15;
    x *= 0x846ca68bU;
    x ^= x >> 16;
    return x;
}

glm::vec3 hsv(float h, float s, float v)
{
    h = h - std::floor(h);
    const float i = std::floor(h * 6.0f);
    const float f = h * 6.0f - i;
    const float p = v * (1.0f - s), q = v * (1.0f - s * f), t = v * (1.0f - s * (1.0f - f));
    switch (static_cast<int>(i) % 6)
    {
    case 0:
        return {v, t, p};
    case 1:
        return {q, v, p};
    case 2:
        return {p, v, t};
    case 3:
        return {p, q, v};
    case 4:
        return {t, p, v};
    default:
        return {v, p, q};
    }
}

} // namespace

FacetGroups facet_groups(const engine::IndexedSoup& surface, ColorMode mode)
{
    const std::size_t n = surface.facet_count();
    if (mode == ColorMode::Part)
    {
        std::vector<std::uint32_t> labels(n);
        for (std::size_t f = 0; f < n; ++f)
            labels[f] = surface.part_of(f);
        return renumber(labels);
    }
    if (mode != ColorMode::Zone && mode != ColorMode::Shell)
        return {};
    const engine::EdgeTable table = engine::build_edge_table(surface.triangles, surface.vertex_count());
    Groups groups(n);
    for (std::size_t e = 0; e < table.size(); ++e)
    {
        const std::uint32_t first = table.offsets[e], uses = table.use_count(e);
        if (mode == ColorMode::Zone)
        {
            if (uses != 2)
                continue;
            const std::uint32_t a = table.uses[first], b = table.uses[first + 1];
            if (engine::traverses_forward(surface.triangles, a) == engine::traverses_forward(surface.triangles, b))
                continue; // inconsistently oriented: a zone border
            groups.unite(engine::EdgeTable::facet(a), engine::EdgeTable::facet(b));
        }
        else
            for (std::uint32_t k = 1; k < uses; ++k)
                groups.unite(engine::EdgeTable::facet(table.uses[first]), engine::EdgeTable::facet(table.uses[first + k]));
    }
    std::vector<std::uint32_t> labels(n);
    for (std::size_t f = 0; f < n; ++f)
        labels[f] = groups.find(static_cast<std::uint32_t>(f));
    return renumber(labels);
}

ZoneList zone_list(const engine::IndexedSoup& surface)
{
    const FacetGroups groups = facet_groups(surface, ColorMode::Zone);
    ZoneList out;
    out.set.kind = "zone";
    out.set.type = engine::ElementType::Facet;
    out.set.description = "facets connected across edges of two consistently oriented facets";
    std::vector<double> area(groups.count, 0.0);
    std::vector<std::uint32_t> size(groups.count, 0);
    for (std::size_t f = 0; f < groups.facet_group.size(); ++f)
    {
        const engine::Tri& t = surface.triangles[f];
        const engine::Vec3& a = surface.positions[t[0]];
        const engine::Vec3 n = glm::cross(surface.positions[t[1]] - a, surface.positions[t[2]] - a);
        area[groups.facet_group[f]] += 0.5 * glm::length(n);
        ++size[groups.facet_group[f]];
    }
    // Group ids follow the first facets, so a stable sort by area keeps that order for ties.
    std::vector<std::uint32_t> order(groups.count);
    std::iota(order.begin(), order.end(), 0u);
    std::stable_sort(order.begin(), order.end(), [&](std::uint32_t x, std::uint32_t y) { return area[x] > area[y]; });
    std::vector<std::uint32_t> start(groups.count + 1, 0);
    for (std::size_t k = 0; k < order.size(); ++k)
        start[k + 1] = start[k] + size[order[k]];
    std::vector<std::uint32_t> rank(groups.count);
    for (std::size_t k = 0; k < order.size(); ++k)
        rank[order[k]] = static_cast<std::uint32_t>(k);
    out.set.ids.resize(groups.facet_group.size());
    std::vector<std::uint32_t> next(start.begin(), start.end() - 1);
    for (std::size_t f = 0; f < groups.facet_group.size(); ++f)
        out.set.ids[next[rank[groups.facet_group[f]]]++] = static_cast<std::uint32_t>(f);
    out.set.offsets = start;
    for (const auto g : order)
        out.area.push_back(area[g]);
    return out;
}

glm::vec3 group_color(std::uint32_t id)
{
    // Golden-angle hues keep neighbouring ids far apart; the hash varies s and v a little so
    // that ids one hue-turn apart still differ.
    const std::uint32_t h = hash32(id);
    // Starts at green: id 0 and 1 (green, then pink-red) are far from the front face's grey-blue,
    // the back face's orange-brown and the selection's violet-blue.
    const float hue = 0.33f + 0.618034f * static_cast<float>(id);
    const float s = 0.55f + 0.35f * static_cast<float>(h & 0xffu) / 255.0f;
    const float v = 0.70f + 0.30f * static_cast<float>((h >> 8) & 0xffu) / 255.0f;
    return hsv(hue, s, v);
}

const engine::StageReport* stage_report_of(const Model& model)
{
    // Repair stages only: the diagnosis is drawn in its own colours already, and the features
    // step and the mesher have their own drawings (feature edges, colour maps).
    const auto& stages = engine::repair_stage_names();
    auto is_repair = [&](const std::string& name) { return std::find(stages.begin(), stages.end(), name) != stages.end(); };
    const std::string prefix = "stage ";
    std::string name;
    if (model.step.rfind(prefix, 0) == 0)
        name = model.step.substr(prefix.size());
    else if (model.step != "run all")
        return nullptr;
    for (auto it = model.stage_reports.rbegin(); it != model.stage_reports.rend(); ++it)
        if (name.empty() ? is_repair(it->stage) : it->stage == name && is_repair(name))
            return &*it;
    return nullptr;
}

bool ids_match(const engine::ElementSet& set, const engine::IndexedSoup& before, const engine::IndexedSoup& after)
{
    auto same_vertex = [&](std::uint32_t v) {
        return v < before.vertex_count() && v < after.vertex_count() && before.positions[v] == after.positions[v];
    };
    switch (set.type)
    {
    case engine::ElementType::Vertex:
    case engine::ElementType::Edge:
        return std::all_of(set.ids.begin(), set.ids.end(), same_vertex);
    case engine::ElementType::Facet:
        return std::all_of(set.ids.begin(), set.ids.end(), [&](std::uint32_t f) {
            if (f >= before.facet_count() || f >= after.facet_count() || before.triangles[f] != after.triangles[f])
                return false;
            const engine::Tri& t = after.triangles[f];
            return same_vertex(t[0]) && same_vertex(t[1]) && same_vertex(t[2]);
        });
    case engine::ElementType::Part:
        return false;
    }
    return false;
}

StageOverlayInfo add_stage_overlay(DrawData& data, const engine::IndexedSoup& surface,
                                   const engine::StageReport& report, OverlaySide side,
                                   const engine::IndexedSoup* after)
{
    StageOverlayInfo info;
    info.stage = report.stage;
    const std::size_t n = surface.vertex_count();
    const std::size_t facets = surface.facet_count();
    if (data.facet_count() != facets || data.vertex_positions.size() != n)
        return info;
    for (auto& flags : data.corner_flags)
        flags &= ~(facet_stage_flagged | facet_stage_changed);
    data.line_indices.resize(data.line_offsets[static_cast<std::size_t>(EdgeKind::StageFlagged)]);

    auto add_edge = [&](std::uint32_t a, std::uint32_t b) {
        if (a < n && b < n && a != b)
        {
            data.line_indices.push_back(a);
            data.line_indices.push_back(b);
        }
    };
    auto add_sets = [&](const std::vector<engine::ElementSet>& sets, bool changed, std::size_t& edges,
                        std::size_t& tinted) {
        const std::size_t lines_before = data.line_indices.size();
        for (const auto& set : sets)
        {
            const bool drawable = set.type == engine::ElementType::Edge || set.type == engine::ElementType::Facet ||
                                  (set.type == engine::ElementType::Vertex && !set.offsets.empty());
            const bool fits = side == OverlaySide::After || (after && ids_match(set, surface, *after));
            if (!drawable || !fits || set.ids.empty())
            {
                if (!set.ids.empty())
                {
                    ++info.sets_skipped;
                    info.skipped_kinds.push_back(std::string(changed ? "changed " : "flagged ") + set.kind);
                }
                continue;
            }
            ++info.sets_drawn;
            if (set.type == engine::ElementType::Edge)
                for (std::size_t i = 0; i + 1 < set.ids.size(); i += 2)
                    add_edge(set.ids[i], set.ids[i + 1]);
            else if (set.type == engine::ElementType::Vertex)
                for (std::size_t i = 0; i + 1 < set.offsets.size(); ++i)
                {
                    // report.h: offsets has items + 1 entries.
                    const std::size_t last = std::min<std::size_t>(set.offsets[i + 1], set.ids.size());
                    const std::size_t first = std::min<std::size_t>(set.offsets[i], last);
                    for (std::size_t k = first; k + 1 < last; ++k)
                        add_edge(set.ids[k], set.ids[k + 1]);
                    if (last >= first + 3)
                        add_edge(set.ids[last - 1], set.ids[first]);
                }
            else
                for (const auto f : set.ids)
                {
                    if (f >= facets)
                        continue;
                    const std::uint32_t flag = changed ? facet_stage_changed : facet_stage_flagged;
                    if ((data.corner_flags[3 * std::size_t{f}] & flag) == 0)
                        ++tinted;
                    for (std::size_t c = 0; c < 3; ++c)
                        data.corner_flags[3 * std::size_t{f} + c] |= flag;
                    const engine::Tri& t = surface.triangles[f];
                    for (std::size_t c = 0; c < 3; ++c)
                        add_edge(t[c], t[(c + 1) % 3]);
                }
        }
        edges = (data.line_indices.size() - lines_before) / 2;
    };
    add_sets(report.flagged, false, info.flagged_edges, info.flagged_facets);
    data.line_offsets[static_cast<std::size_t>(EdgeKind::StageFlagged) + 1] = data.line_indices.size();
    add_sets(report.changed, true, info.changed_edges, info.changed_facets);
    data.line_offsets[static_cast<std::size_t>(EdgeKind::StageChanged) + 1] = data.line_indices.size();
    return info;
}

} // namespace app
