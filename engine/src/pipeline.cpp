#include "engine/pipeline.h"

#include <algorithm>

namespace engine {

const std::vector<std::string>& repair_stage_names()
{
    static const std::vector<std::string> names = {"weld", "intersections"};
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
    if (options.until == "weld")
        return run;
    // Repair I (§4.1-4.2) lands between weld and intersections from its own branch.
    IntersectionResult inter = remove_intersections(run.surface, options.intersections, progress);
    run.surface = std::move(inter.surface);
    run.reports.push_back(std::move(inter.report));
    return run;
}

} // namespace engine
