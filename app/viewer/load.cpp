#include "viewer/load.h"

#include <chrono>

#include "engine/io/read.h"
#include "engine/repair/weld.h"
#include "viewer/edits.h"

namespace app {

ModelPtr load_model(const std::string& path, engine::Progress& progress)
{
    const auto start = std::chrono::steady_clock::now();
    auto model = std::make_shared<Model>();
    model->path = path;
    {
        // The raw soup can be large (72 bytes a facet): keep it only as long as the weld needs it.
        engine::TriangleSoup soup = engine::read_model(path, {}, progress);
        model->format = soup.format;
        model->source_facets = soup.source_facets;
        model->warnings = std::move(soup.warnings);
        engine::WeldResult weld = engine::weld_vertices(soup, {}, progress);
        model->surface = std::move(weld.surface);
        model->weld_report = std::move(weld.report);
    }
    model->diagnosis = engine::diagnose(model->surface, {}, progress);
    model->boundary_loops = boundary_loops(model->surface, model->diagnosis);
    model->load_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return model;
}

} // namespace app
