#include "viewer/session.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <thread>
#include <sys/resource.h>
#include <time.h>

#include <nlohmann/json.hpp>

#include "engine/core/error.h"
#include "engine/core/report_json.h"
#include "engine/analysis/clearance.h"
#include "engine/analysis/deviation.h"
#include "engine/pipeline.h"
#include "viewer/draw_update.h"

namespace app {

namespace {

//! Wall and CPU time (user + system, the kernel's page faults included) and minor page faults of
//! the calling thread since construction: the worker's own cost, whatever else shares the cores.
struct ThreadClock
{
    struct Sample
    {
        double cpu = 0.0, system = 0.0;
        long faults = 0;
    };
    static Sample now()
    {
        Sample out;
#if defined(__linux__)
        timespec t{};
        clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
        out.cpu = static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
        rusage r{};
        getrusage(RUSAGE_THREAD, &r);
        out.system = static_cast<double>(r.ru_stime.tv_sec) + 1e-6 * static_cast<double>(r.ru_stime.tv_usec);
        out.faults = r.ru_minflt + r.ru_majflt;
#endif
        return out;
    }
    std::chrono::steady_clock::time_point wall = std::chrono::steady_clock::now();
    Sample start = now();

    void stamp(DrawData& data) const
    {
        const Sample end = now();
        data.build_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall).count();
        data.build_cpu_seconds = end.cpu - start.cpu;
        data.build_system_seconds = end.system - start.system;
        data.build_page_faults = static_cast<std::size_t>(std::max(0L, end.faults - start.faults));
    }
};

const char* const diagnose_stage = "diagnose";

engine::TriangleSoup to_raw(const Model& model)
{
    // The current surface as a "raw" soup for run_repair: its vertices are the points.
    engine::TriangleSoup raw;
    raw.points = model.surface.positions;
    raw.triangles = model.surface.triangles;
    raw.part = model.surface.part;
    raw.source_facet = model.surface.source_facet;
    raw.part_names = model.surface.part_names;
    if (raw.part_names.empty())
        raw.part_names.push_back("");
    raw.format = model.format;
    raw.source_facets = model.source_facets;
    return raw;
}

} // namespace

void add_draw_data(WorkResult& result)
{
    if (!result.model)
        return;
    const ThreadClock clock;
    std::shared_ptr<DrawData> data = make_recycled_draw_data(); // its buffers serve a later edit
    *data = to_draw_data(result.model->surface, &result.model->diagnosis.report);
    add_model_draw_data(*data, *result.model);
    add_lod(*data, result.model->surface); // a large model's coarse stand-in, on the worker too
    clock.stamp(*data);
    result.draw = std::move(data);
}

void add_edited_draw_data(WorkResult& result, const Model& before, const std::shared_ptr<const DrawData>& before_draw,
                          const engine::SurfaceChange& change)
{
    if (result.model)
    {
        const ThreadClock clock;
        if (std::shared_ptr<DrawData> data = update_draw_data(before_draw, before, *result.model, change))
        {
            clock.stamp(*data);
            result.draw = std::move(data);
            return;
        }
    }
    add_draw_data(result);
}

void add_restored_draw_data(WorkResult& result, const Model& before, const std::shared_ptr<const DrawData>& before_draw,
                            const std::vector<Edit>& edits, bool forward)
{
    if (result.model && before_draw)
    {
        const ThreadClock clock;
        // The edits between the two entries replayed from the earlier one's surface, each
        // change's facet match composed; an undo inverts it.
        const Model& earlier = forward ? before : *result.model;
        const Model& later = forward ? *result.model : before;
        engine::IndexedSoup surface = earlier.surface;
        std::optional<FacetMatch> match;
        for (Edit edit : edits)
        {
            const std::size_t facets = surface.facet_count(), vertices = surface.vertex_count();
            const engine::SurfaceChange change = apply_edit(surface, edit);
            FacetMatch step = match_of_change(change, facets, surface.facet_count(), vertices, surface.vertex_count());
            match = match ? compose_matches(*match, step) : std::move(step);
        }
        // Replays are deterministic; should they ever not give the later surface, build whole.
        if (match && surface.triangles == later.surface.triangles && surface.positions == later.surface.positions)
            if (std::shared_ptr<DrawData> data =
                    update_draw_data(before_draw, before, *result.model, forward ? *match : invert_match(*match)))
            {
                clock.stamp(*data);
                result.draw = std::move(data);
                return;
            }
    }
    add_draw_data(result);
}

Session::Session(std::size_t history_budget) : history_(history_budget) {}

Session::~Session()
{
    job_.reset(); // stop and join before the document goes
}

void Session::loaded(ModelPtr model, std::shared_ptr<const DrawData> draw)
{
    release_spare_draw_buffers(); // the buffers of the last model's arrays
    job_.reset();
    mesh_live_.reset();
    history_.reset(model);
    last_stage_input_.reset();
    last_stage_output_.reset();
    document_.set_model(std::move(model), std::move(draw));
    selection_.clear();
    selection_.revision = document_.revision();
    status.clear();
}

void Session::close()
{
    job_.reset();
    mesh_live_.reset();
    history_.clear();
    last_stage_input_.reset();
    last_stage_output_.reset();
    document_.clear();
    selection_.clear();
}

std::vector<std::string> Session::stage_names()
{
    std::vector<std::string> names = engine::repair_stage_names();
    names.push_back(diagnose_stage);
    return names;
}

ModelPtr Session::stage_input() const
{
    const ModelPtr& current = document_.share_model();
    if (!current || history_.empty())
        return nullptr;
    const std::size_t i = history_.current();
    if (i == 0 || history_.entry(i).edit || history_.entry(i).snapshot != current)
        return nullptr;
    if (const ModelPtr& before = history_.entry(i - 1).snapshot)
        return before;
    if (current == last_stage_output_)
        return last_stage_input_;
    return nullptr;
}

int Session::current_stage() const
{
    const Model* m = model();
    if (!m)
        return -1;
    const auto names = stage_names();
    if (m->step == "run all")
        return static_cast<int>(names.size()) - 1;
    for (std::size_t i = 0; i < names.size(); ++i)
        if (m->step == "stage " + names[i])
            return static_cast<int>(i);
    return -1;
}

std::string Session::start(Work work, Pending pending, bool always_job)
{
    if (busy())
        return "busy: " + job_label_ + " is running";
    if (!model())
        return "no model loaded";
    if (!always_job && model()->surface.facet_count() <= sync_limit)
    {
        try
        {
            finish(work(engine::no_progress()), pending);
            return {};
        }
        catch (const std::exception& e)
        {
            return e.what();
        }
    }
    pending_ = std::move(pending);
    job_label_ = pending_.label;
    job_ = std::make_unique<Job<WorkResult>>(std::move(work));
    return {};
}

void Session::finish(WorkResult result, const Pending& pending)
{
    std::string note;
    switch (pending.kind)
    {
    case Pending::Kind::Edit:
        note = result.edit->note;
        history_.push_edit(std::move(*result.edit), result.model);
        break;
    case Pending::Kind::Stage:
        history_.push_checkpoint(pending.label, result.model);
        last_stage_input_ = document_.share_model();
        last_stage_output_ = result.model;
        break;
    case Pending::Kind::Restore:
        history_.move_to(pending.index, result.model);
        break;
    case Pending::Kind::Export:
        status = result.message;
        return;
    }
    document_.set_model(std::move(result.model), std::move(result.draw));
    selection_.clear();
    selection_.revision = document_.revision();
    status = note.empty() ? pending.label : pending.label + ": " + note;
    last_note = std::move(note);
}

std::string Session::poll()
{
    if (!job_ || !job_->is_ready())
        return {};
    const std::unique_ptr<Job<WorkResult>> job = std::move(job_);
    mesh_live_.reset();
    try
    {
        finish(job->take(), pending_);
        return {};
    }
    catch (const engine::Cancelled&)
    {
        status = job_label_ + " cancelled";
        return {};
    }
    catch (const std::exception& e)
    {
        return e.what();
    }
}

std::string Session::wait()
{
    while (job_ && !job_->is_ready())
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
    return poll();
}

void Session::cancel()
{
    if (job_)
        job_->request_stop();
}

void Session::resume()
{
    if (mesh_live_)
        mesh_live_->resume();
}

std::string Session::detect_features(double feature_angle_degrees, double wide_crease_width)
{
    if (!(feature_angle_degrees > 0.0 && feature_angle_degrees < 180.0))
        return "features: the angle must be in (0, 180) degrees";
    if (!(wide_crease_width >= 0.0 && std::isfinite(wide_crease_width)))
        return "features: the wide-crease width must be 0 or more";
    Pending pending{Pending::Kind::Stage, "stage features", 0};
    return start(
        [base = document_.share_model(), feature_angle_degrees, wide_crease_width](engine::Progress& progress) {
            MesherSettings settings;
            settings.feature_angle = feature_angle_degrees;
            settings.wide_crease_width = wide_crease_width;
            const engine::MeshOptions options = to_mesh_options(settings);
            auto features = std::make_shared<engine::Features>(
                engine::detect_features(base->surface, options.features, progress));
            auto model = std::make_shared<Model>(*base);
            model->mesh.reset();
            model->step = "stage features";
            model->step_seconds = features->report.seconds;
            model->stage_reports = {features->report};
            model->features = std::move(features);
            WorkResult result;
            result.model = std::move(model);
            add_draw_data(result);
            return result;
        },
        std::move(pending));
}

std::string Session::edit_features(const engine::FeatureEdit& edit, std::string label)
{
    if (!model())
        return "no model loaded";
    if (!model()->features)
        return label + ": detect the features first";
    Pending pending{Pending::Kind::Stage, std::move(label), 0};
    return start(
        [base = document_.share_model(), edit, label = pending.label](engine::Progress&) {
            const auto begin = std::chrono::steady_clock::now();
            auto features = std::make_shared<engine::Features>(
                engine::edit_features(base->surface, *base->features, edit));
            auto model = std::make_shared<Model>(*base);
            model->mesh.reset();
            model->step = label;
            model->stage_reports = {features->report};
            model->features = std::move(features);
            model->step_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
            WorkResult result;
            result.model = std::move(model);
            add_draw_data(result);
            return result;
        },
        std::move(pending));
}

std::string Session::mesh(const MesherSettings& settings)
{
    if (busy())
        return "busy: " + job_label_ + " is running";
    if (!model())
        return "no model loaded";
    if (model()->surface.facet_count() == 0)
        return "mesh: the surface has no facet";
    if (!model()->mesh_refusal.empty())
        return "mesh: " + model()->mesh_refusal +
               " (the viewer keeps the union's default bound; `surfmend-cli mesh --max-pairs-per-facet K`"
               " raises it)";
    if (!(settings.size >= 0.0) || !(settings.feature_angle > 0.0 && settings.feature_angle < 180.0) ||
        !(settings.chord_tolerance >= 0.0) || !(settings.gradation > 0.0) ||
        !(settings.wide_crease_width >= 0.0 && std::isfinite(settings.wide_crease_width)))
        return "mesh: size >= 0, 0 < angle < 180, curvature >= 0, gradation > 0 and wide-crease >= 0 are needed";
    auto live = std::make_shared<MeshLive>();
    Pending pending{Pending::Kind::Stage, "mesh", 0};
    const std::string error = start(
        [base = document_.share_model(), settings, live](engine::Progress& progress) {
            const auto begin = std::chrono::steady_clock::now();
            lower_thread_priority(); // the UI keeps its frames while the mesher works
            MeshLive::Gate gate(progress, *live, settings.pause_at);
            engine::MeshOptions options = to_mesh_options(settings);
            options.snapshot = &live->snapshot;
            // Hand-edited (or at least detected) features are used as they are.
            engine::MeshResult meshed = base->features
                                            ? engine::mesh_surface(base->surface, *base->features, options, gate)
                                            : engine::mesh_surface(base->surface, options, gate);
            auto info = std::make_shared<MeshInfo>();
            info->settings = settings;
            info->input_diagonal = engine::bounding_box(base->surface.positions).diagonal();
            const std::vector<double> deviation = engine::vertex_deviation(meshed.surface, base->surface, gate);
            info->vertex_deviation.assign(deviation.begin(), deviation.end());
            for (const double d : deviation)
            {
                info->max_deviation = std::max(info->max_deviation, d);
                info->mean_deviation += d;
            }
            if (!deviation.empty())
                info->mean_deviation /= static_cast<double>(deviation.size());
            // Where the mesh nearly touches itself (TetGen merges such points and may refuse it):
            // counted for the panel, and its report lists the vertices and facets.
            engine::ClearanceResult clearance = engine::find_near_contacts(meshed.surface, {}, gate);
            info->near_contacts = clearance.contacts.size();
            info->clearance_tolerance = clearance.tolerance;
            info->facet_min_angle = facet_min_angles(meshed.surface);
            info->feature_edges = std::move(meshed.feature_edges);
            info->input_feature_edges = static_cast<std::size_t>(
                std::count_if(meshed.features.feature.begin(), meshed.features.feature.end(),
                              [](std::uint8_t bits) { return bits != 0; }));
            info->quality = std::move(meshed.quality);
            info->report = meshed.report;
            gate.begin_phase("diagnose", 0);
            std::shared_ptr<Model> model = derive_model(*base, std::move(meshed.surface), "mesh", gate);
            model->stage_reports = {std::move(meshed.features.report), std::move(meshed.report),
                                    std::move(clearance.report), model->diagnosis.report};
            info->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
            model->step_seconds = info->seconds;
            model->mesh = std::move(info);
            WorkResult result;
            result.model = std::move(model);
            add_draw_data(result);
            return result;
        },
        std::move(pending), true);
    if (error.empty())
        mesh_live_ = std::move(live);
    return error;
}

std::string Session::edit(Edit edit)
{
    if (!model())
        return "no model loaded";
    Pending pending{Pending::Kind::Edit, edit.label(), 0};
    return start(
        [base = document_.share_model(), base_draw = update_draw_arrays ? document_.draw_data() : nullptr,
         edit = std::move(edit)](engine::Progress& progress) mutable {
            engine::IndexedSoup surface = base->surface;
            const engine::SurfaceChange change = apply_edit(surface, edit);
            WorkResult result;
            result.model = derive_edited_model(*base, std::move(surface), change, edit.label(), progress);
            result.edit = std::move(edit);
            add_edited_draw_data(result, *base, base_draw, change);
            return result;
        },
        std::move(pending));
}

std::string Session::go_to(std::size_t index)
{
    if (busy())
        return "busy: " + job_label_ + " is running";
    if (index >= history_.size())
        return "no such history entry";
    History::Plan plan = history_.plan(index);
    Pending pending{Pending::Kind::Restore, "back to: " + plan.label, index};
    // Only edits between the two entries: the arrays are updated from the shown ones.
    const std::size_t current = history_.current();
    const std::size_t low = std::min(current, index), high = std::max(current, index);
    std::vector<Edit> between;
    for (std::size_t i = low + 1; i <= high && update_draw_arrays; ++i)
    {
        if (!history_.entry(i).edit)
        {
            between.clear();
            break;
        }
        between.push_back(*history_.entry(i).edit);
    }
    return start(
        [plan = std::move(plan), base = document_.share_model(),
         base_draw = between.empty() ? nullptr : document_.draw_data(), between = std::move(between),
         forward = index > current](engine::Progress& progress) {
            WorkResult result;
            result.model = History::rebuild(plan, progress);
            add_restored_draw_data(result, *base, base_draw, between, forward);
            return result;
        },
        std::move(pending));
}

std::string Session::undo()
{
    if (!history_.can_undo())
        return "nothing to undo";
    return go_to(history_.current() - 1);
}

std::string Session::redo()
{
    if (!history_.can_redo())
        return "nothing to redo";
    return go_to(history_.current() + 1);
}

std::string Session::run_stage(const std::string& name)
{
    const auto names = stage_names();
    if (!name.empty() && std::find(names.begin(), names.end(), name) == names.end())
    {
        std::string known;
        for (const auto& n : names)
            {
            if (!known.empty())
                known += ", ";
            known += n;
        }
        return "unknown stage '" + name + "' (" + known + ")";
    }
    const std::string label = name.empty() ? "run all" : "stage " + name;
    Pending pending{Pending::Kind::Stage, label, 0};
    return start(
        [base = document_.share_model(), name, label](engine::Progress& progress) {
            const auto begin = std::chrono::steady_clock::now();
            std::shared_ptr<Model> model;
            if (name == diagnose_stage)
            {
                model = derive_model(*base, base->surface, label, progress);
                model->stage_reports = {model->diagnosis.report};
            }
            else
            {
                engine::RepairOptions options;
                options.until = name;
                // Exports are float32 more often than not (STL): like `surfmend-cli repair` for an
                // STL output, the union rounds every point float32 cannot hold and checks the
                // rounded surface, so an exported STL is as clean as the report says (55581
                // after run-all: 5 crossing pairs in the STL otherwise).
                options.intersections.round_inputs_to_float = true;
                engine::RepairRun run = engine::run_repair(to_raw(*base), options, progress);
                model = derive_model(*base, std::move(run.surface), label, progress);
                if (std::any_of(run.reports.begin(), run.reports.end(),
                                [](const engine::StageReport& r) { return r.stage == "intersections"; }))
                    model->mesh_refusal = engine::mesh_refusal(run.reports);
                model->stage_reports = std::move(run.reports);
                if (name.empty())
                    model->stage_reports.push_back(model->diagnosis.report);
            }
            model->step_seconds =
                std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
            WorkResult result;
            result.model = std::move(model);
            add_draw_data(result);
            return result;
        },
        std::move(pending));
}

std::string Session::step_back()
{
    for (std::size_t i = history_.current(); i > 0; --i)
        if (!history_.entry(i).edit)
            return go_to(i - 1);
    return "no stage run to step back from";
}

std::string Session::step_forward()
{
    if (history_.can_redo() && !history_.entry(history_.current() + 1).edit)
        return redo();
    const auto names = stage_names();
    const int next = current_stage() + 1;
    if (next >= static_cast<int>(names.size()))
        return "the last stage has run";
    return run_stage(names[static_cast<std::size_t>(next)]);
}

bool Session::is_input_file(const std::string& path) const
{
    if (!model())
        return false;
    std::error_code error;
    return std::filesystem::equivalent(path, model()->path, error);
}

std::string Session::export_model(const std::string& path, engine::WriteFormat format, bool force)
{
    if (!model())
        return "no model loaded";
    if (is_input_file(path) && !force)
        return path + " is the input file: not overwritten without a confirmation";
    engine::WriteOptions options;
    options.format = format;
    options.protected_paths = {model()->path};
    options.force = force;
    Pending pending{Pending::Kind::Export, "export " + path, 0};
    return start(
        [base = document_.share_model(), path, options](engine::Progress&) {
            engine::write_model(base->surface, path, options);
            WorkResult result;
            result.message = "exported " + path + " (" + std::to_string(base->surface.facet_count()) + " facets)";
            return result;
        },
        std::move(pending));
}

std::string Session::export_report(const std::string& path) const
{
    const Model* m = model();
    if (!m)
        return "no model loaded";
    if (is_input_file(path))
        return path + " is the input file: not overwritten";
    nlohmann::json j;
    j["model"] = m->path;
    j["step"] = m->step;
    j["seconds"] = m->step_seconds;
    nlohmann::json reports = nlohmann::json::array();
    for (const auto& r : m->stage_reports)
        if (r.stage != "diagnose")
            reports.push_back(engine::to_json(r));
    reports.push_back(engine::to_json(m->diagnosis.report));
    j["reports"] = std::move(reports);
    std::ofstream out(path, std::ios::binary);
    out << j.dump(2) << "\n";
    out.close();
    if (!out)
        return "cannot write " + path;
    return {};
}

} // namespace app
