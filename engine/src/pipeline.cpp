#include "engine/pipeline.h"

#include <algorithm>

namespace engine {

const std::vector<std::string>& repair_stage_names()
{
    static const std::vector<std::string> names = {"weld", "aspect", "sticking", "overlap", "gaps", "orient"};
    return names;
}

StageReport read_report(const TriangleSoup& raw)
{
    StageReport r;
    r.stage = "read";
    r.set_count("source_facets", static_cast<double>(raw.source_facets));
    r.set_count("triangles", static_cast<double>(raw.facet_count()));
    r.set_count("points", static_cast<double>(raw.points.size()));
    r.set_count("parts", static_cast<double>(raw.part_count()));
    r.set_count("polygons_triangulated", static_cast<double>(raw.polygons_triangulated));
    r.set_count("normal_flips", static_cast<double>(raw.normal_flips));
    r.set_count("normals_zero", static_cast<double>(raw.normals_zero));
    r.warnings = raw.warnings;
    return r;
}

RepairRun run_repair(const TriangleSoup& raw, const RepairOptions& options, Progress& progress)
{
    const auto& names = repair_stage_names();
    if (!options.until.empty() && std::find(names.begin(), names.end(), options.until) == names.end())
        throw InvalidInput("unknown stage '" + options.until + "'");
    RepairRun run;
    run.reports.push_back(read_report(raw));
    WeldResult weld = weld_vertices(raw, options.weld, progress);
    run.surface = std::move(weld.surface);
    run.reports.push_back(std::move(weld.report));
    const std::string last = options.until.empty() ? names.back() : options.until;
    // Each stage is pure: it takes the previous output and yields a new surface and its report.
    auto step = [&](const std::string& name, auto&& stage) {
        if (std::find(names.begin(), names.end(), last) - names.begin() <
            std::find(names.begin(), names.end(), name) - names.begin())
            return;
        auto result = stage(run.surface);
        run.surface = std::move(result.surface);
        run.reports.push_back(std::move(result.report));
    };
    step("aspect", [&](const IndexedSoup& s) { return revise_high_aspect(s, options.aspect, progress); });
    step("sticking", [&](const IndexedSoup& s) { return revise_sticking(s, options.sticking, progress); });
    step("overlap", [&](const IndexedSoup& s) { return remove_overlaps(s, options.overlap, progress); });
    step("gaps", [&](const IndexedSoup& s) { return fill_gaps(s, options.gaps, progress); });
    step("orient", [&](const IndexedSoup& s) { return orient_surface(s, options.orient, progress); });
    return run;
}

} // namespace engine
