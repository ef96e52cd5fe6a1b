#include "viewer/mesher.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <thread>

#include <glm/geometric.hpp>

#ifdef __linux__
#include <sys/resource.h>
#include <unistd.h>
#endif

#include "viewer/document.h"

namespace app {

engine::MeshOptions to_mesh_options(const MesherSettings& settings)
{
    engine::MeshOptions options;
    options.features.feature_angle_degrees = settings.feature_angle;
    options.features.wide_crease_width_fraction = settings.wide_crease_width;
    // Keep the hysteresis below the start threshold when the user lowers it.
    options.features.continue_angle_degrees =
        std::min(options.features.continue_angle_degrees, 0.6 * settings.feature_angle);
    options.size.h = settings.size;
    options.size.chord_tolerance = settings.chord_tolerance;
    options.size.gradation = settings.gradation;
    return options;
}

std::string MeshLive::phase() const
{
    const std::lock_guard<std::mutex> lock(mutex_);
    return phase_;
}

void MeshLive::Gate::begin_phase(std::string_view name, std::uint64_t total_steps)
{
    {
        const std::lock_guard<std::mutex> lock(live_.mutex_);
        live_.phase_ = std::string(name);
    }
    inner_.begin_phase(name, total_steps);
    if (pause_at_.empty() || name != pause_at_)
        return;
    // Held until the UI resumes or cancels; a cancel then surfaces at the mesher's next check.
    live_.paused_.store(true);
    while (!live_.released_.load() && !inner_.stop_requested())
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    live_.paused_.store(false);
    inner_.throw_if_stopped(); // cancelled while held: stop here, the inputs are untouched
}

void lower_thread_priority()
{
#ifdef __linux__
    // On Linux the nice value is per thread (the tid is a valid "process" id for setpriority).
    const int current = getpriority(PRIO_PROCESS, static_cast<id_t>(gettid()));
    (void)setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), std::max(current, 10));
#endif
}

std::vector<float> facet_min_angles(const engine::IndexedSoup& surface)
{
    std::vector<float> out(surface.facet_count(), 0.0f);
    for (std::size_t f = 0; f < out.size(); ++f)
    {
        const engine::Tri& t = surface.triangles[f];
        const engine::Vec3 p[3] = {surface.positions[t[0]], surface.positions[t[1]], surface.positions[t[2]]};
        double smallest = 180.0;
        for (int c = 0; c < 3; ++c)
        {
            const engine::Vec3 a = p[(c + 1) % 3] - p[c], b = p[(c + 2) % 3] - p[c];
            const double la = glm::length(a), lb = glm::length(b);
            if (la <= 0.0 || lb <= 0.0)
            {
                smallest = 0.0;
                break;
            }
            const double cosine = std::clamp(glm::dot(a, b) / (la * lb), -1.0, 1.0);
            smallest = std::min(smallest, std::acos(cosine) * 180.0 / std::numbers::pi);
        }
        out[f] = static_cast<float>(smallest);
    }
    return out;
}

void add_model_draw_data(DrawData& data, const Model& model)
{
    const engine::IndexedSoup& s = model.surface;
    const std::size_t n = s.vertex_count();
    if (data.facet_count() != s.facet_count() || data.vertex_positions.size() != n)
        return;
    const MeshInfo* info = model.mesh.get();
    if (info && info->vertex_deviation.size() == n && info->facet_min_angle.size() == s.facet_count())
    {
        data.corner_deviation.resize(3 * s.facet_count());
        data.corner_min_angle.resize(3 * s.facet_count());
        for (std::size_t f = 0; f < s.facet_count(); ++f)
            for (std::size_t c = 0; c < 3; ++c)
            {
                data.corner_deviation[3 * f + c] = info->vertex_deviation[s.triangles[f][c]];
                data.corner_min_angle[3 * f + c] = info->facet_min_angle[f];
            }
        data.deviation_scale = static_cast<float>(std::max(info->max_deviation, 1e-6 * info->input_diagonal));
    }
    // Feature and Intersection are the last sets of line_indices, so appending keeps the others.
    auto add_edge = [&](std::uint32_t a, std::uint32_t b) {
        if (a < n && b < n)
        {
            data.line_indices.push_back(a);
            data.line_indices.push_back(b);
        }
    };
    data.line_indices.resize(data.line_offsets[static_cast<std::size_t>(EdgeKind::Feature)]);
    data.corner_points.clear();
    if (info)
    {
        for (const auto& [a, b] : info->feature_edges)
            add_edge(a, b);
    }
    else if (const engine::Features* features = model.features.get();
             features && features->feature.size() == features->edges.size())
    {
        for (std::size_t e = 0; e < features->edges.size(); ++e)
            if (features->is_feature(e))
                add_edge(features->edges.edges[e].v0, features->edges.edges[e].v1);
        for (std::size_t v = 0; v < std::min(features->corner.size(), n); ++v)
            if (features->corner[v])
                data.corner_points.push_back(static_cast<std::uint32_t>(v));
    }
    data.line_offsets[static_cast<std::size_t>(EdgeKind::Feature) + 1] = data.line_indices.size();
    for (const auto& report : model.stage_reports)
        if (const engine::ElementSet* curves = report.find_flagged("intersection_curve"))
        {
            // Polylines through offsets (one item per curve); without offsets one polyline.
            const std::size_t items = curves->offsets.empty() ? 1 : curves->offsets.size();
            for (std::size_t i = 0; i < items; ++i)
            {
                const std::size_t first = curves->offsets.empty() ? 0 : curves->offsets[i];
                const std::size_t last = curves->offsets.empty() || i + 1 == curves->offsets.size()
                                             ? curves->ids.size()
                                             : curves->offsets[i + 1];
                for (std::size_t k = first; k + 1 < last; ++k)
                    add_edge(curves->ids[k], curves->ids[k + 1]);
            }
        }
    for (std::size_t k = static_cast<std::size_t>(EdgeKind::Intersection); k < edge_kind_count; ++k)
        data.line_offsets[k + 1] = data.line_indices.size();
}

glm::vec3 color_ramp(float t)
{
    static constexpr glm::vec3 stops[5] = {
        {0.15f, 0.25f, 0.95f}, {0.10f, 0.80f, 0.95f}, {0.15f, 0.85f, 0.25f}, {0.95f, 0.90f, 0.10f}, {0.95f, 0.15f, 0.10f}};
    t = std::clamp(t, 0.0f, 1.0f) * 4.0f;
    const int i = std::min(static_cast<int>(t), 3);
    return glm::mix(stops[i], stops[i + 1], t - static_cast<float>(i));
}

} // namespace app
