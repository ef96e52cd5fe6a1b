// surfmend-cli: the headless front end. Exit status: 0 done (and clean), 1 done but the result
// still has defects (the report says which), 2 bad input or usage. Never a signal.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "engine/analysis/clearance.h"
#include "engine/core/report_json.h"
#include "engine/io/read.h"
#include "engine/io/write.h"
#include "engine/mesher/advancing_front.h"
#include "engine/pipeline.h"
#include "engine/repair/diagnose.h"

namespace {

constexpr int exit_ok = 0, exit_defects = 1, exit_bad_input = 2;

struct CommonOptions
{
    std::string model;
    double tolerance = 0.0;
    bool relative = false;
    std::string json_path;
    long max_ids = -1;
};

nlohmann::json diagnosis_json(const engine::Diagnosis& d)
{
    nlohmann::json j;
    j["facets"] = d.facets;
    j["vertices"] = d.vertices;
    j["parts"] = d.parts;
    j["edges"] = d.edges;
    j["boundary_edges"] = d.boundary_edges;
    j["nonmanifold_edges"] = d.nonmanifold_edges;
    j["inconsistent_edges"] = d.inconsistent_edges;
    j["shells"] = d.shells;
    j["degenerate_facets"] = d.degenerate_facets;
    j["duplicate_facets"] = d.duplicate_facets;
    j["high_aspect_facets"] = d.high_aspect_facets;
    j["slivers"] = d.slivers;
    if (d.self_intersections_tested)
        j["self_intersecting_pairs"] = d.self_intersecting_pairs;
    j["area"] = d.area;
    j["signed_volume"] = d.signed_volume;
    const bool has_box = !d.bbox.empty();
    j["bbox_min"] = has_box ? nlohmann::json{d.bbox.min.x, d.bbox.min.y, d.bbox.min.z} : nlohmann::json::array();
    j["bbox_max"] = has_box ? nlohmann::json{d.bbox.max.x, d.bbox.max.y, d.bbox.max.z} : nlohmann::json::array();
    j["clean"] = d.clean() && d.shells <= 1;
    return j;
}

// Writes JSON through a temporary file and a rename, like every export.
void write_json(const std::string& path, const nlohmann::json& j, const std::string& input)
{
    namespace fs = std::filesystem;
    std::error_code ec;
    if (fs::exists(path, ec) && fs::equivalent(path, input, ec))
        throw engine::IoError(path + ": refusing to overwrite the input model with a report");
    const std::string tmp = path + ".tmp";
    {
        std::ofstream out(tmp, std::ios::binary);
        out << j.dump(1) << '\n';
        if (!out)
            throw engine::IoError(path + ": cannot write the report");
    }
    if (std::rename(tmp.c_str(), path.c_str()) != 0) {
        std::remove(tmp.c_str());
        throw engine::IoError(path + ": cannot write the report");
    }
}

void print_summary(const std::string& model, const engine::TriangleSoup& raw, const engine::Diagnosis& d,
                   double eps)
{
    std::printf("%s: %s, %zu facets, %zu vertices, %zu part(s)\n", model.c_str(), raw.format.c_str(), d.facets,
                d.vertices, d.parts);
    if (!d.bbox.empty())
        std::printf("  bbox            [%g %g %g] .. [%g %g %g], diagonal %g\n", d.bbox.min.x, d.bbox.min.y,
                    d.bbox.min.z, d.bbox.max.x, d.bbox.max.y, d.bbox.max.z, d.bbox.diagonal());
    std::printf("  weld tolerance  %g%s\n", eps, eps == 0.0 ? " (bit-exact)" : "");
    std::printf("  shells          %zu\n", d.shells);
    std::printf("  boundary edges  %zu\n", d.boundary_edges);
    std::printf("  non-manifold    %zu edges\n", d.nonmanifold_edges);
    std::printf("  inconsistent    %zu edges\n", d.inconsistent_edges);
    std::printf("  degenerate      %zu facets\n", d.degenerate_facets);
    std::printf("  duplicate       %zu facets\n", d.duplicate_facets);
    std::printf("  high aspect     %zu facets (eq. 4, alpha 1.5 deg)\n", d.high_aspect_facets);
    std::printf("  slivers         %zu facets\n", d.slivers);
    std::printf("  area %.9g, signed volume %.9g\n", d.area, d.signed_volume);
    for (const auto& w : raw.warnings)
        std::printf("  warning: %s\n", w.c_str());
    const bool clean = d.topologically_clean();
    std::printf("  => %s\n", clean ? (d.shells > 1 ? "closed and manifold, several shells"
                                                   : "closed, manifold, consistently oriented")
                                   : "has defects");
}

void print_clearance(const engine::ClearanceResult& c, const engine::IndexedSoup& s)
{
    if (c.contacts.empty())
        return;
    const engine::Vec3& p = s.positions[c.contacts.front().vertex];
    std::printf("  warning: %zu vertices lie within %.3g (1e-8 of the diagonal, TetGen's tolerance) of a facet not "
                "their own, the nearest %.3g away: TetGen merges such points and may refuse this surface "
                "(first at %.9g %.9g %.9g)\n",
                c.contacts.size(), c.tolerance, c.report.count("near_contact_min_distance"),
                p.x, p.y, p.z);
}

int run_inspect(const CommonOptions& o)
{
    const engine::TriangleSoup raw = engine::read_model(o.model);
    engine::RepairOptions ro;
    ro.weld = {.tolerance = o.tolerance, .relative = o.relative};
    ro.until = "weld";
    engine::RepairRun run = engine::run_repair(raw, ro);
    const engine::Diagnosis d = engine::diagnose(run.surface);
    const double eps = run.reports.back().count("epsilon");
    print_summary(o.model, raw, d, eps);
    const engine::ClearanceResult clearance = engine::find_near_contacts(run.surface);
    print_clearance(clearance, run.surface);
    if (!o.json_path.empty()) {
        nlohmann::json j = diagnosis_json(d);
        j["file"] = o.model;
        j["format"] = raw.format;
        j["tolerance"] = eps;
        j["warnings"] = raw.warnings;
        j["stages"] = nlohmann::json::array();
        for (const auto& r : run.reports)
            j["stages"].push_back(engine::to_json(r, o.max_ids));
        j["stages"].push_back(engine::to_json(d.report, o.max_ids));
        j["near_contact_vertices"] = clearance.contacts.size();
        j["stages"].push_back(engine::to_json(clearance.report, o.max_ids));
        write_json(o.json_path, j, o.model);
    }
    return d.topologically_clean() ? exit_ok : exit_defects;
}

int run_repair_command(const CommonOptions& o, const std::string& out_path, const std::string& until,
                       const std::string& report_path, bool force, double max_pairs_per_facet)
{
    // The output format decides how the union's new points are stored: STL holds float32, so
    // they are rounded (and re-checked) in the stage; the other writers keep every double.
    const engine::WriteFormat format = engine::write_format_from_path(out_path); // throws before any work
    const engine::TriangleSoup raw = engine::read_model(o.model);
    engine::RepairOptions ro;
    ro.weld = {.tolerance = o.tolerance, .relative = o.relative};
    ro.until = until;
    const bool float_output = format == engine::WriteFormat::StlBinary || format == engine::WriteFormat::StlAscii;
    ro.intersections.round_to_float = float_output;
    ro.intersections.round_inputs_to_float = float_output;
    ro.intersections.max_pairs_per_facet = max_pairs_per_facet;
    engine::RepairRun run = engine::run_repair(raw, ro);
    // What the file will hold, as a checker reads it: float32 for binary STL (the ASCII writer
    // prints every double), vertices joined by position, and the self-intersecting pairs (exit 0
    // only if all of it is clean).
    const bool float32_file = format == engine::WriteFormat::StlBinary;
    const engine::Diagnosis d = engine::diagnose_written(run.surface, {.float32 = float32_file});
    engine::WriteOptions wo;
    wo.protected_paths = {o.model};
    wo.force = force;
    engine::write_model(run.surface, out_path, wo);
    std::printf("%s -> %s: %zu facets, %zu vertices; stages run:", o.model.c_str(), out_path.c_str(), d.facets,
                d.vertices);
    for (std::size_t i = 1; i < run.reports.size(); ++i)
        std::printf(" %s", run.reports[i].stage.c_str());
    std::printf("\n  left (by position%s): %zu boundary, %zu non-manifold, %zu inconsistent edges, %zu degenerate "
                "facets, %zu self-intersecting pairs\n",
                float32_file ? ", float32" : "", d.boundary_edges, d.nonmanifold_edges, d.inconsistent_edges,
                d.degenerate_facets, d.self_intersecting_pairs);
    // Vertices nearer a facet not their own than TetGen resolves, in the coordinates the file holds.
    const engine::ClearanceResult clearance = engine::find_near_contacts(run.surface, {.float32 = float32_file});
    print_clearance(clearance, run.surface);
    // A stage that gave up (the union's child died, or its work bound refused a scrambled
    // soup) passed the surface through: say why, not only what is left.
    for (const auto& r : run.reports)
        if (r.count("failed") > 0)
            for (const auto& w : r.warnings)
                std::printf("  warning: %s\n", w.c_str());
    if (!report_path.empty()) {
        nlohmann::json j;
        j["file"] = o.model;
        j["output"] = out_path;
        j["stages"] = nlohmann::json::array();
        for (const auto& r : run.reports)
            j["stages"].push_back(engine::to_json(r, o.max_ids));
        j["result"] = diagnosis_json(d);
        j["result"]["report"] = engine::to_json(d.report, o.max_ids);
        j["result"]["near_contact_vertices"] = clearance.contacts.size();
        j["result"]["clearance"] = engine::to_json(clearance.report, o.max_ids);
        write_json(report_path, j, o.model);
    }
    return d.clean() ? exit_ok : exit_defects;
}

struct MeshCommandOptions
{
    std::string out_path, report_path;
    double size = 0.0;
    double feature_angle = 35.0;
    double wide_crease_width = engine::FeatureOptions{}.wide_crease_width_fraction;
    double h_min = 0.0, h_max = 0.0, gradation = 0.3, narrow_h_min = 0.0;
    int crossing_retries = engine::MeshOptions{}.crossing_retries;
    double max_triangles = engine::MeshOptions{}.max_triangles;
    double max_pairs_per_facet = engine::IntersectionOptions{}.max_pairs_per_facet;
    bool uniform = false, no_repair = false, force = false, hausdorff = false;
    bool no_remesh_fallback = false;
};

int run_mesh_command(const CommonOptions& o, const MeshCommandOptions& m)
{
    const engine::WriteFormat format = engine::write_format_from_path(m.out_path); // unknown: fails before any work
    const engine::TriangleSoup raw = engine::read_model(o.model);
    engine::RepairOptions ro;
    ro.weld = {.tolerance = o.tolerance, .relative = o.relative};
    // The mesher samples the union's surface: keep its new points exact in double.
    ro.intersections.round_to_float = false;
    ro.intersections.max_pairs_per_facet = m.max_pairs_per_facet;
    if (m.no_repair)
        ro.until = engine::repair_stage_names().front();
    engine::RepairRun run = engine::run_repair(raw, ro);
    // A soup the union's work bound refused (scrambled facets, each crossing hundreds of
    // others) is no surface to mesh: the fronts would run over each other for minutes.
    if (const std::string refusal = engine::mesh_refusal(run.reports); !refusal.empty())
        throw engine::InvalidInput(refusal + " (--max-pairs-per-facet raises or, with 0, removes the bound)");
    const engine::Diagnosis before = engine::diagnose(run.surface);

    engine::MeshOptions mo;
    mo.size.h = m.size;
    mo.size.h_min = m.h_min;
    mo.size.h_max = m.h_max;
    mo.size.narrow_h_min = m.narrow_h_min;
    mo.size.gradation = m.gradation;
    mo.crossing_retries = m.crossing_retries;
    mo.max_triangles = m.max_triangles;
    mo.remesh_fallback = !m.no_remesh_fallback;
    // An STL holds float32: the crossing check and the retries must see the rounded mesh.
    // Formats that hold doubles keep the mesher's positions.
    mo.round_to_float = format == engine::WriteFormat::StlBinary || format == engine::WriteFormat::StlAscii;
    if (m.uniform) {
        mo.size.chord_tolerance = 0.0;
        mo.size.curve_curvature = false;
    }
    mo.features.feature_angle_degrees = m.feature_angle;
    mo.features.wide_crease_width_fraction = m.wide_crease_width;
    // The two-sided Hausdorff distance costs about as much as meshing: only when asked for.
    mo.hausdorff = m.hausdorff || !m.report_path.empty();
    const engine::MeshResult mesh = engine::mesh_surface(run.surface, mo);
    const engine::Diagnosis after = engine::diagnose(mesh.surface);

    engine::WriteOptions wo;
    wo.protected_paths = {o.model};
    wo.force = m.force;
    engine::write_model(mesh.surface, m.out_path, wo);

    const auto& q = mesh.quality;
    std::printf("%s -> %s: %zu triangles, %zu vertices in %.3f s\n", o.model.c_str(), m.out_path.c_str(),
                mesh.surface.facet_count(), mesh.surface.vertex_count(), mesh.report.seconds);
    std::printf("  min angle %.2f deg, %zu below 30, %zu below 15; radius ratio mean %.3f; "
                "edges in [0.7,1.4]h %.1f %%\n",
                q.min_angle, q.min_angle_below_30, q.min_angle_below_15, q.radius_ratio_mean,
                100.0 * q.edge_ratio_in_range);
    if (mo.hausdorff)
        std::printf("  Hausdorff %.3g %% of the diagonal\n", 100.0 * q.hausdorff_relative);
    if (mesh.report.count("crossing_rounds") > 1)
        std::printf("  meshed %.0f times: the first round left %.0f crossing and %.0f folded triangle pairs; kept "
                    "round %.0f (smaller sizes at %.0f spots)\n",
                    mesh.report.count("crossing_rounds"), mesh.report.count("crossing_pairs_first_round"),
                    mesh.report.count("folded_pairs_first_round"), mesh.report.count("crossing_round_kept") + 1,
                    mesh.report.count("refinement_spots"));
    std::printf("  output: %zu boundary, %zu non-manifold, %zu inconsistent edges, %zu degenerate facets, "
                "%zu intersecting triangle pairs\n",
                after.boundary_edges, after.nonmanifold_edges, after.inconsistent_edges, after.degenerate_facets,
                q.self_intersecting_pairs);
    for (const auto& w : mesh.report.warnings)
        std::printf("  warning: %s\n", w.c_str());
    const engine::ClearanceResult clearance =
        engine::find_near_contacts(mesh.surface, {.float32 = format == engine::WriteFormat::StlBinary});
    print_clearance(clearance, mesh.surface);
    if (!m.report_path.empty()) {
        nlohmann::json j;
        j["file"] = o.model;
        j["output"] = m.out_path;
        j["stages"] = nlohmann::json::array();
        for (const auto& r : run.reports)
            j["stages"].push_back(engine::to_json(r, o.max_ids));
        j["stages"].push_back(engine::to_json(mesh.features.report, o.max_ids));
        j["stages"].push_back(engine::to_json(mesh.size.report, o.max_ids));
        j["stages"].push_back(engine::to_json(mesh.report, o.max_ids));
        j["quality"] = engine::to_json(q.report, o.max_ids);
        j["input"] = diagnosis_json(before);
        j["result"] = diagnosis_json(after);
        j["result"]["near_contact_vertices"] = clearance.contacts.size();
        j["result"]["clearance"] = engine::to_json(clearance.report, o.max_ids);
        write_json(m.report_path, j, o.model);
    }
    // An open input gives an open mesh; anything else the mesh did not close is a defect.
    // The remesh fallback's warning says how the mesh was made, not that it is bad: its result
    // was checked clean (no crossings, closed where the input is), so it alone is no defect.
    const std::size_t notices = mesh.report.count("remesh_used") > 0 ? 1 : 0;
    const bool defects = after.nonmanifold_edges > 0 || after.inconsistent_edges > 0 ||
                         after.degenerate_facets > 0 ||
                         (after.boundary_edges > 0 && before.boundary_edges == 0) ||
                         mesh.report.warnings.size() > notices || q.self_intersecting_pairs > 0 ||
                         !clearance.contacts.empty(); // TetGen would merge points: not ready for it
    return defects ? exit_defects : exit_ok;
}

} // namespace

int main(int argc, char** argv)
{
    CLI::App app{"surfmend: repair broken CAD exports and mesh them (headless front end)"};
    app.require_subcommand(1);
    app.set_version_flag("--version", "surfmend 0.1.0");

    CommonOptions common;
    auto add_common = [&](CLI::App* sub) {
        sub->add_option("MODEL", common.model, "input model (STL, OBJ, OFF, PLY, DXF, 3MF; .gz too)")
            ->required();
        sub->add_option("--tolerance", common.tolerance, "node identification epsilon (0 = bit-exact)")
            ->check(CLI::NonNegativeNumber);
        sub->add_flag("--relative", common.relative, "the tolerance is a fraction of the bounding-box diagonal");
        sub->add_option("--max-ids", common.max_ids, "cut each id list in the JSON to this many ids");
    };

    auto* inspect = app.add_subcommand("inspect", "diagnose a model: counts of every defect kind");
    add_common(inspect);
    inspect->add_option("--json", common.json_path, "write the diagnosis as JSON");

    std::string out_path, until, report_path;
    bool force = false;
    auto* repair = app.add_subcommand("repair", "run the repair stages and write the result");
    add_common(repair);
    repair->add_option("-o,--output", out_path, "output model (.stl, .obj, .ply, .off, .msh, .smesh)")->required();
    std::string stage_list;
    for (const auto& s : engine::repair_stage_names())
        stage_list += (stage_list.empty() ? "" : ", ") + s;
    repair->add_option("--until", until, "last stage to run: " + stage_list);
    repair->add_option("--report", report_path, "write the repair report as JSON");
    repair->add_flag("--force", force, "allow the output to overwrite the input");
    double max_pairs_per_facet = engine::IntersectionOptions{}.max_pairs_per_facet;
    repair->add_option("--max-pairs-per-facet", max_pairs_per_facet,
                       "pass the surface through un-united when its facets meet in more pairs per facet than this "
                       "(a scrambled soup; 0 = no bound)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();

    MeshCommandOptions mesh_options;
    auto* mesh = app.add_subcommand("mesh", "repair, then mesh the surface with the advancing-front mesher");
    add_common(mesh);
    mesh->add_option("-o,--output", mesh_options.out_path, "output mesh (.stl, .obj, .ply, .off, .msh, .smesh)")->required();
    mesh->add_option("--size", mesh_options.size, "target edge length")->required()->check(CLI::PositiveNumber);
    mesh->add_option("--feature-angle", mesh_options.feature_angle, "ridge angle in degrees (default 35)")
        ->check(CLI::Range(0.0, 180.0));
    mesh->add_option("--wide-crease-width", mesh_options.wide_crease_width,
                     "a crease from 25 deg up to the ridge angle is a ridge where the faces on both sides stay flat "
                     "this far from it (fraction of the diagonal; default 0.025, 0 = off)")
        ->check(CLI::NonNegativeNumber);
    mesh->add_option("--h-min", mesh_options.h_min, "smallest edge length (default size/10)");
    mesh->add_option("--h-max", mesh_options.h_max, "largest edge length (default size)");
    mesh->add_option("--narrow-h-min", mesh_options.narrow_h_min,
                     "smallest edge length across a strip narrower than --h-min (default: --h-min)");
    mesh->add_option("--gradation", mesh_options.gradation, "size gradation (default 0.3)")
        ->check(CLI::NonNegativeNumber);
    mesh->add_flag("--uniform", mesh_options.uniform, "no curvature refinement");
    mesh->add_option("--crossing-retries", mesh_options.crossing_retries,
                     "mesh again with smaller sizes where triangles cross, at most N times (default 2)")
        ->check(CLI::Range(0, 8));
    mesh->add_option("--max-triangles", mesh_options.max_triangles,
                     "refuse sizes that ask for more triangles than this (default 2e7; 0 = no limit)")
        ->check(CLI::NonNegativeNumber);
    mesh->add_option("--max-pairs-per-facet", mesh_options.max_pairs_per_facet,
                     "repair: pass the surface through un-united when its facets meet in more pairs per facet than "
                     "this (a scrambled soup; 0 = no bound)")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    mesh->add_flag("--no-remesh-fallback", mesh_options.no_remesh_fallback,
                   "keep the advancing front's mesh even where triangles still cross (no local remeshing)");
    mesh->add_flag("--no-repair", mesh_options.no_repair, "mesh the surface as read and welded");
    mesh->add_option("--report", mesh_options.report_path, "write the report as JSON (with the Hausdorff distance)");
    mesh->add_flag("--hausdorff", mesh_options.hausdorff, "measure the Hausdorff distance to the input");
    mesh->add_flag("--force", mesh_options.force, "allow the output to overwrite the input");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int code = app.exit(e);
        return code == 0 ? exit_ok : exit_bad_input;
    }

    try {
        if (*inspect)
            return run_inspect(common);
        if (*repair)
            return run_repair_command(common, out_path, until, report_path, force, max_pairs_per_facet);
        if (*mesh)
            return run_mesh_command(common, mesh_options);
    } catch (const engine::Error& e) {
        // The readers name the file; the stages' refusals (a coordinate span, a size that asks
        // for too many triangles) get it here.
        const std::string what = e.what();
        if (common.model.empty() || what.find(common.model) != std::string::npos)
            std::fprintf(stderr, "surfmend-cli: %s\n", what.c_str());
        else
            std::fprintf(stderr, "surfmend-cli: %s: %s\n", common.model.c_str(), what.c_str());
        return exit_bad_input;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "surfmend-cli: %s: out of memory\n", common.model.c_str());
        return exit_bad_input;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "surfmend-cli: %s: %s\n", common.model.c_str(), e.what());
        return exit_bad_input;
    }
    return exit_bad_input;
}
