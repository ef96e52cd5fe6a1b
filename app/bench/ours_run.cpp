// One run of our read + weld, done in a fresh child process so VmHWM is this run's own peak.
#include <chrono>

#include "bench.h"
#include "engine/io/read.h"
#include "engine/repair/weld.h"

namespace bench {

Figures run_ours(const std::string& path, bool tolerant)
{
    using clock = std::chrono::steady_clock;
    Figures figures;
    figures["hwm_base"] = static_cast<double>(vm_hwm_bytes());

    const double c0 = process_cpu_seconds();
    const auto t0 = clock::now();
    const engine::TriangleSoup soup = engine::read_model(path);
    const auto t1 = clock::now();
    const double c1 = process_cpu_seconds();
    figures["hwm_read"] = static_cast<double>(vm_hwm_bytes());

    engine::WeldOptions options;
    if (tolerant)
        options = engine::WeldOptions{.tolerance = 1e-7, .relative = true};
    const double c2 = process_cpu_seconds();
    const auto t2 = clock::now();
    const engine::WeldResult welded = engine::weld_vertices(soup, options);
    const auto t3 = clock::now();
    const double c3 = process_cpu_seconds();
    // Read while both the soup and the welded surface are alive: that is the pipeline's peak.
    figures["hwm_end"] = static_cast<double>(vm_hwm_bytes());

    figures["facets"] = static_cast<double>(soup.facet_count());
    figures["vertices"] = static_cast<double>(welded.surface.vertex_count());
    figures["welded_facets"] = static_cast<double>(welded.surface.facet_count());
    figures["epsilon"] = welded.epsilon;
    figures["read_s"] = std::chrono::duration<double>(t1 - t0).count();
    figures["weld_s"] = std::chrono::duration<double>(t3 - t2).count();
    figures["read_cpu_s"] = c1 - c0;
    figures["weld_cpu_s"] = c3 - c2;
    return figures;
}

} // namespace bench
