#include "engine/core/report.h"

#include <algorithm>

namespace engine {

const char* to_string(ElementType type)
{
    switch (type) {
    case ElementType::Vertex: return "vertex";
    case ElementType::Edge: return "edge";
    case ElementType::Facet: return "facet";
    case ElementType::Part: return "part";
    }
    return "unknown";
}

std::size_t ElementSet::item_count() const
{
    if (!offsets.empty())
        return offsets.size() - 1;
    return type == ElementType::Edge ? ids.size() / 2 : ids.size();
}

void StageReport::set_count(const std::string& name, double value)
{
    for (auto& [key, v] : counts)
        if (key == name) {
            v = value;
            return;
        }
    counts.emplace_back(name, value);
}

double StageReport::count(const std::string& name, double fallback) const
{
    for (const auto& [key, v] : counts)
        if (key == name)
            return v;
    return fallback;
}

namespace {
const ElementSet* find_kind(const std::vector<ElementSet>& sets, const std::string& kind)
{
    const auto it = std::find_if(sets.begin(), sets.end(), [&](const ElementSet& s) { return s.kind == kind; });
    return it == sets.end() ? nullptr : &*it;
}
} // namespace

const ElementSet* StageReport::find_flagged(const std::string& kind) const { return find_kind(flagged, kind); }
const ElementSet* StageReport::find_changed(const std::string& kind) const { return find_kind(changed, kind); }

} // namespace engine
