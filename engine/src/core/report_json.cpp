#include "engine/core/report_json.h"

#include <cmath>

#include "engine/core/error.h"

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

namespace engine {

namespace {
ElementType type_from_string(const std::string& s)
{
    if (s == "vertex")
        return ElementType::Vertex;
    if (s == "edge")
        return ElementType::Edge;
    if (s == "facet")
        return ElementType::Facet;
    if (s == "part")
        return ElementType::Part;
    throw InvalidInput("report_from_json: unknown element type '" + s + "'");
}

std::vector<ElementSet> sets_from_json(const nlohmann::json& a)
{
    std::vector<ElementSet> out;
    for (const auto& s : a) {
        ElementSet set;
        set.kind = s.at("kind").get<std::string>();
        set.type = type_from_string(s.at("type").get<std::string>());
        set.description = s.value("description", "");
        set.ids = s.at("ids").get<std::vector<std::uint32_t>>();
        if (s.contains("offsets"))
            set.offsets = s.at("offsets").get<std::vector<std::uint32_t>>();
        out.push_back(std::move(set));
    }
    return out;
}
} // namespace

StageReport report_from_json(const nlohmann::json& j)
{
    try {
        StageReport r;
        r.stage = j.at("stage").get<std::string>();
        r.seconds = j.value("seconds", 0.0);
        for (const auto& [name, value] : j.at("counts").items())
            r.counts.emplace_back(name, value.get<double>());
        r.warnings = j.value("warnings", std::vector<std::string>{});
        r.flagged = sets_from_json(j.at("flagged"));
        r.changed = sets_from_json(j.at("changed"));
        return r;
    } catch (const nlohmann::json::exception& e) {
        throw InvalidInput(std::string("report_from_json: ") + e.what());
    }
}

} // namespace engine
