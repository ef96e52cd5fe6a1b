#include "viewer/document.h"

#include <chrono>
#include <filesystem>

#include "viewer/edits.h"

namespace app {

std::string Model::file_name() const
{
    return std::filesystem::path(path).filename().string();
}

namespace {

std::size_t report_bytes(const engine::StageReport& report)
{
    std::size_t bytes = sizeof report;
    for (const auto* sets : {&report.flagged, &report.changed})
        for (const auto& set : *sets)
            bytes += sizeof set + 4 * (set.ids.capacity() + set.offsets.capacity());
    return bytes;
}

} // namespace

std::size_t Model::byte_size() const
{
    std::size_t bytes = sizeof *this;
    bytes += sizeof(engine::Vec3) * surface.positions.capacity();
    bytes += sizeof(engine::Tri) * surface.triangles.capacity();
    bytes += 4 * (surface.part.capacity() + surface.source_facet.capacity());
    bytes += 4 * diagnosis.shell_of_facet.capacity() + report_bytes(diagnosis.report);
    bytes += report_bytes(weld_report);
    for (const auto& r : stage_reports)
        bytes += report_bytes(r);
    if (mesh)
        bytes += sizeof(MeshInfo) + 4 * (mesh->vertex_deviation.capacity() + mesh->facet_min_angle.capacity()) +
                 8 * mesh->feature_edges.capacity() + report_bytes(mesh->report) + report_bytes(mesh->quality.report);
    if (features)
        bytes += sizeof(engine::Features) + features->edges.edges.capacity() * sizeof(features->edges.edges[0]) +
                 features->feature.capacity() * 8 + report_bytes(features->report);
    for (const auto& loop : boundary_loops)
        bytes += 4 * loop.capacity() + sizeof loop;
    return bytes;
}

namespace {

std::shared_ptr<Model> model_like(const Model& base)
{
    auto model = std::make_shared<Model>();
    model->path = base.path;
    model->format = base.format;
    model->source_facets = base.source_facets;
    model->warnings = base.warnings;
    model->weld_report = base.weld_report;
    model->load_seconds = base.load_seconds;
    model->mesh_refusal = base.mesh_refusal;
    return model;
}

} // namespace

std::shared_ptr<Model> derive_model(const Model& base, engine::IndexedSoup surface, std::string step,
                                    engine::Progress& progress)
{
    const auto start = std::chrono::steady_clock::now();
    auto model = model_like(base);
    model->surface = std::move(surface);
    model->diagnosis = engine::diagnose(model->surface, {}, progress);
    model->boundary_loops = boundary_loops(model->surface, model->diagnosis);
    model->step = std::move(step);
    model->step_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return model;
}

std::shared_ptr<Model> derive_edited_model(const Model& base, engine::IndexedSoup surface,
                                           const engine::SurfaceChange& change, std::string step,
                                           engine::Progress& progress)
{
    const std::size_t old_facets = base.surface.facet_count();
    const std::size_t kept = change.kept_count(old_facets);
    // Facets the incremental form works on: removed, changed and appended ones.
    const std::size_t touched = (old_facets - std::min(kept, old_facets)) + change.changed_facets.size() +
                                (surface.facet_count() - std::min(kept, surface.facet_count()));
    const bool applies = base.diagnosis.facets == old_facets &&
                         base.diagnosis.shell_of_facet.size() == old_facets &&
                         (change.new_facet_id.empty() || change.new_facet_id.size() == old_facets) &&
                         kept <= surface.facet_count() && 2 * touched <= std::max(old_facets, surface.facet_count());
    if (!applies)
        return derive_model(base, std::move(surface), std::move(step), progress);
    const auto start = std::chrono::steady_clock::now();
    auto model = model_like(base);
    model->surface = std::move(surface);
    model->diagnosis = engine::rediagnose(base.surface, base.diagnosis, model->surface, change, {}, progress);
    model->boundary_loops = boundary_loops(model->surface, model->diagnosis);
    model->rediagnosed = true;
    model->step = std::move(step);
    model->step_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return model;
}

void Document::set_model(ModelPtr model, std::shared_ptr<const DrawData> draw)
{
    model_ = std::move(model);
    draw_ = std::move(draw);
    ++revision_;
}

void Document::clear()
{
    model_.reset();
    draw_.reset();
    ++revision_;
}

} // namespace app
