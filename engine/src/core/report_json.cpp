#include "engine/core/report_json.h"

#include <cmath>

namespace engine {

namespace {

nlohmann::json set_to_json(const ElementSet& set, long max_ids)
{
    nlohmann::json j;
    j["kind"] = set.kind;
    j["type"] = to_string(set.type);
    j["description"] = set.description;
    j["count"] = set.item_count();
    const bool cut = max_ids >= 0 && set.ids.size() > static_cast<std::size_t>(max_ids);
    const auto n = cut ? static_cast<std::size_t>(max_ids) : set.ids.size();
    j["ids"] = std::vector<std::uint32_t>(set.ids.begin(), set.ids.begin() + static_cast<std::ptrdiff_t>(n));
    if (!set.offsets.empty())
        j["offsets"] = set.offsets;
    if (cut)
        j["truncated"] = true;
    return j;
}

} // namespace

nlohmann::json to_json(const StageReport& report, long max_ids)
{
    nlohmann::json j;
    j["stage"] = report.stage;
    j["seconds"] = report.seconds;
    nlohmann::json counts = nlohmann::json::object();
    for (const auto& [name, value] : report.counts) {
        // Counts are mostly whole numbers: write them as integers, not 54.0.
        if (std::abs(value) < 9e15 && value == std::floor(value))
            counts[name] = static_cast<long long>(value);
        else
            counts[name] = value;
    }
    j["counts"] = counts;
    j["warnings"] = report.warnings;
    j["flagged"] = nlohmann::json::array();
    for (const auto& s : report.flagged)
        j["flagged"].push_back(set_to_json(s, max_ids));
    j["changed"] = nlohmann::json::array();
    for (const auto& s : report.changed)
        j["changed"].push_back(set_to_json(s, max_ids));
    return j;
}

} // namespace engine
