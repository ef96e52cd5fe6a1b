// rediagnose_bench MODEL [REPEAT]: the time of one edit's re-diagnosis in the viewer, before
// (what derive_model did: engine::diagnose + boundary_loops from an edge table) and after
// (derive_edited_model: engine::rediagnose from the edit's change + holes from the diagnosis),
// for each kind of edit on MODEL. Prints a table; no assertion (tests check equality).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <sys/resource.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "viewer/document.h"
#include "viewer/draw_data.h"
#include "viewer/draw_update.h"
#include "viewer/edits.h"
#include "viewer/load.h"
#include "viewer/mesher.h"

namespace {

double seconds_of(const std::function<void()>& f)
{
    const auto t0 = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

double median(std::vector<double> v)
{
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 2)
    {
        std::fprintf(stderr, "usage: rediagnose_bench MODEL [REPEAT]\n");
        return 2;
    }
#if defined(__GLIBC__)
    // The viewer's heap settings (app/viewer/main.cpp), so the figures are the viewer's; run with
    // GLIBC_TUNABLES=glibc.malloc.hugetlb=1 as the viewer restarts itself with.
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 512 << 20);
    mallopt(M_TOP_PAD, 32 << 20);
#endif
    const int repeat = argc > 2 ? std::max(1, std::atoi(argv[2])) : 3;
    double load_s = 0.0;
    app::ModelPtr model;
    load_s = seconds_of([&] { model = app::load_model(argv[1], engine::no_progress()); });
    const engine::IndexedSoup& s = model->surface;
    const auto n = static_cast<std::uint32_t>(s.facet_count());
    std::printf("%s: %u facets, %zu vertices, loaded in %.2f s (diagnose %.3f s)\n", argv[1], n,
                s.vertex_count(), load_s, model->diagnosis.report.seconds);
    std::vector<app::Edit> edits = {
        app::delete_facets({n / 3, n / 3 + 1, n / 2}),
        app::flip_facets({n / 4}),
        app::split_facet(n / 5),
        app::split_edge(s.triangles[n / 6][0], s.triangles[n / 6][1]),
        app::collapse_edge(s.triangles[n / 7][0], s.triangles[n / 7][1]),
        app::move_vertex(s.triangles[n / 8][0], s.positions[s.triangles[n / 8][0]] * 1.01),
    };
    if (!model->boundary_loops.empty())
        edits.push_back(app::fill_hole(model->boundary_loops.front()));
    const bool draw_only = argc > 3 && std::string(argv[3]) == "draw"; // the draw-array table only
    if (!draw_only)
    std::printf("%-28s %10s %10s %10s %10s %8s\n", "edit (median of runs)", "full ms", "diag ms", "incr ms",
                "rediag ms", "speedup");
    for (app::Edit edit : draw_only ? std::vector<app::Edit>{} : edits)
    {
        engine::IndexedSoup after = s;
        const engine::SurfaceChange change = app::apply_edit(after, edit);
        std::vector<double> full, incremental, diag, rediag;
        bool same = true, rediagnosed = true;
        for (int r = 0; r < repeat; ++r)
        {
            app::ModelPtr a, b;
            engine::IndexedSoup for_full = after, for_incremental = after; // copies not timed
            // Before: what derive_model() did for every edit until rediagnose (main b962309).
            full.push_back(seconds_of([&] {
                auto m = std::make_shared<app::Model>();
                m->surface = std::move(for_full);
                m->diagnosis = engine::diagnose(m->surface);
                m->boundary_loops = app::boundary_loops(m->surface);
                a = std::move(m);
            }));
            incremental.push_back(seconds_of([&] {
                b = app::derive_edited_model(*model, std::move(for_incremental), change, edit.label(),
                                             engine::no_progress());
            }));
            diag.push_back(a->diagnosis.report.seconds);
            rediag.push_back(b->diagnosis.report.seconds);
            same = same && a->diagnosis.report.counts == b->diagnosis.report.counts &&
                   a->diagnosis.shell_of_facet == b->diagnosis.shell_of_facet &&
                   a->boundary_loops == b->boundary_loops;
            rediagnosed = rediagnosed && b->rediagnosed;
        }
        std::printf("%-28s %10.2f %10.2f %10.2f %10.2f %7.1fx%s%s\n", edit.label().substr(0, 28).c_str(),
                    1e3 * median(full), 1e3 * median(diag), 1e3 * median(incremental), 1e3 * median(rediag),
                    median(full) / median(incremental), same ? "" : "  DIFFERENT", rediagnosed ? "" : "  (full)");
    }
    {
        // The rest of an edit's worker job (Session::edit), for scale: the copy of the surface,
        // apply_edit, and the draw arrays (to_draw_data + the coarse stand-in), all of the surface.
        app::Edit edit = app::flip_facets({n / 4});
        engine::IndexedSoup copy;
        engine::SurfaceChange change;
        const double copy_s = seconds_of([&] {
            copy = s;
            change = app::apply_edit(copy, edit);
        });
        const auto edited = app::derive_edited_model(*model, std::move(copy), change, edit.label(), engine::no_progress());
        const double draw_s = seconds_of([&] {
            app::DrawData data = app::to_draw_data(edited->surface, &edited->diagnosis.report);
            app::add_lod(data, edited->surface);
        });
        std::printf("rest of the edit's job (flip): copy + apply_edit %.2f ms, draw arrays + stand-in %.2f ms\n",
                    1e3 * copy_s, 1e3 * draw_s);
    }
    {
        // The edit's draw arrays: built whole (to_draw_data + add_model_draw_data + the stand-in,
        // what every edit did until session 7) against update_draw_data from the arrays before.
        auto base = std::make_shared<app::DrawData>(app::to_draw_data(s, &model->diagnosis.report));
        app::add_model_draw_data(*base, *model);
        app::add_lod(*base, s);
        const std::shared_ptr<const app::DrawData> base_arrays = base;
        std::printf("%-28s %10s %10s %8s %12s %12s\n", "draw arrays (median)", "whole ms", "update ms", "speedup",
                    "dirty facets", "first line");
        for (app::Edit edit : edits)
        {
            engine::IndexedSoup after = s;
            const engine::SurfaceChange change = app::apply_edit(after, edit);
            const auto edited = app::derive_edited_model(*model, std::move(after), change, edit.label(), engine::no_progress());
            std::vector<double> whole, update;
            std::shared_ptr<app::DrawData> updated;
            for (int r = 0; r < repeat; ++r)
            {
                whole.push_back(seconds_of([&] {
                    app::DrawData data = app::to_draw_data(edited->surface, &edited->diagnosis.report);
                    app::add_model_draw_data(data, *edited);
                    app::add_lod(data, edited->surface);
                }));
                rusage r0{}, r1{};
                getrusage(RUSAGE_THREAD, &r0);
                update.push_back(seconds_of([&] { updated = app::update_draw_data(base_arrays, *model, *edited, change); }));
                getrusage(RUSAGE_THREAD, &r1);
                auto secs = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
                if (std::getenv("BENCH_RUSAGE")) // session 8: where an update's CPU goes (user / kernel, page faults)
                    std::printf("  update %d: wall %.1f ms, user %.1f ms, system %.1f ms, %ld page faults\n", r,
                                1e3 * update.back(), 1e3 * (secs(r1.ru_utime) - secs(r0.ru_utime)),
                                1e3 * (secs(r1.ru_stime) - secs(r0.ru_stime)), r1.ru_minflt - r0.ru_minflt);
            }
            std::size_t dirty = 0;
            if (updated && updated->delta)
                for (const auto& [a, b] : updated->delta->facets)
                    dirty += b - a;
            std::printf("%-28s %10.2f %10.2f %7.1fx %12zu %12zu%s\n", edit.label().substr(0, 28).c_str(),
                        1e3 * median(whole), 1e3 * median(update), median(whole) / median(update), dirty,
                        updated && updated->delta ? updated->delta->first_line : 0, updated ? "" : "  (whole)");
        }
    }
    std::printf("full = diagnose + boundary_loops(edge table), as derive_model did before; incr = "
                "derive_edited_model (surface moved in, not copied); diag/rediag = the diagnosis alone "
                "(report.seconds)\n");
    return 0;
}
