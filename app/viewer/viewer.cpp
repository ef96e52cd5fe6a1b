#include "viewer/viewer.h"

#include <algorithm>
#include <cstdio>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <utility>

#include "viewer/render/gl.h" // epoxy before GLFW
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "backends/imgui_impl_glfw.h"
#include "backends/imgui_impl_opengl3.h"
#include "imgui.h"

#include <glm/gtc/matrix_transform.hpp>

#include "engine/core/error.h"
#include "viewer/capture_report.h"
#include "viewer/load.h"
#include "viewer/render/mesh_cache.h"
#include "viewer/render/picker.h"
#include "viewer/render/renderer.h"
#include "viewer/render/scene_target.h"
#include "viewer/render/screenshot.h"
#include "viewer/render/shaders.h"
#include "viewer/ui_driver.h"

namespace app {

namespace {

constexpr int default_settle_frames = 3;
//! How long after the last camera move the coarse stand-in stays (ms).
constexpr int coarse_rest_ms = 250;
//! GPU upload per frame (render::MeshCache::pump()): llvmpipe allocates and zero-fills buffer
//! storage at 1.3-3.7 ms/MB on this VM (a surface chunk is 5.5 MB), so about 12 ms a frame.
constexpr double upload_budget_ms = 12.0;
constexpr std::size_t upload_budget_bytes = std::size_t{16} << 20;
//! The preview's upload per frame (it shares the frame with a part of its drawing).
constexpr double preview_upload_budget_ms = 8.0;
//! The preview drawn a part per frame: the time a part aims at, and the bounds of its size.
constexpr double part_target_ms = 12.0;
constexpr std::size_t min_part_facets = 2048;
constexpr std::size_t max_part_facets = 65536;
//! A document of at least this many facets is drawn a part per frame into a second picture
//! while the last whole one (at rest after a move: the coarse stand-in's) stays on screen, so no
//! frame draws it whole (issue 6 §1: a 2 M-facet draw is ~1 s on llvmpipe). The models that have
//! a stand-in.
constexpr std::size_t doc_parts_min_facets = lod_min_facets;

template <class F>
class ScopeExit
{
public:
    explicit ScopeExit(F f) : f_(std::move(f)) {}
    ~ScopeExit() { f_(); }
    ScopeExit(const ScopeExit&) = delete;
    ScopeExit& operator=(const ScopeExit&) = delete;

private:
    F f_;
};

void print_glfw_error(int code, const char* description)
{
    std::fprintf(stderr, "surfmend: GLFW error 0x%x: %s\n", static_cast<unsigned>(code), description);
}

} // namespace

std::vector<Command> batch_commands(const Options& options)
{
    std::vector<Command> commands;
    if (!options.batch())
        return commands;
    if (!options.model.empty())
    {
        Command open;
        open.op = Command::Op::Open;
        open.text = options.model;
        commands.push_back(std::move(open));
    }
    if (!options.script.empty())
    {
        std::vector<Command> script = read_script(options.script);
        commands.insert(commands.end(), std::make_move_iterator(script.begin()),
                        std::make_move_iterator(script.end()));
    }
    if (!options.screenshot.empty())
    {
        Command shot;
        shot.op = Command::Op::Screenshot;
        shot.text = options.screenshot;
        commands.push_back(std::move(shot));
    }
    else if (options.script.empty())
    {
        Command wait;
        wait.op = Command::Op::Wait;
        wait.frames = options.frames;
        commands.push_back(std::move(wait));
    }
    return commands;
}

Viewer::Viewer(Options options, std::vector<Command> commands)
    : options_(std::move(options)), commands_(std::move(commands))
{
    batch_ = options_.batch() || !commands_.empty();
}

Viewer::~Viewer() = default;

int Viewer::run()
{
    if (glfwInit() != GLFW_TRUE)
    {
        const char* description = nullptr;
        glfwGetError(&description);
        std::fprintf(stderr, "surfmend: cannot open a window: %s (headless: run under xvfb-run)\n",
                     description ? description : "glfwInit failed");
        return 2;
    }
    ScopeExit glfw_session([] { glfwTerminate(); });
    glfwSetErrorCallback(print_glfw_error);

    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
#ifdef __APPLE__
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
#endif
    window_ = glfwCreateWindow(options_.width, options_.height, "surfmend", nullptr, nullptr);
    if (!window_)
    {
        std::fprintf(stderr, "surfmend: cannot create an OpenGL 3.3 core window\n");
        return 1;
    }
    ScopeExit window_guard([this] {
        glfwDestroyWindow(window_);
        window_ = nullptr;
    });
    glfwMakeContextCurrent(window_);
    if (epoxy_gl_version() < 33)
    {
        std::fprintf(stderr, "surfmend: OpenGL 3.3 is needed, the context has %d.%d\n",
                     epoxy_gl_version() / 10, epoxy_gl_version() % 10);
        return 1;
    }
    // Unattended runs draw as fast as they can; interactive ones follow the display.
    glfwSwapInterval(batch_ ? 0 : 1);
    glfwSetWindowUserPointer(window_, this);
    glfwSetDropCallback(window_, on_drop);

    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;
    ImGui::StyleColorsDark();
    ImGui_ImplGlfw_InitForOpenGL(window_, true);
    ImGui_ImplOpenGL3_Init("#version 330 core");
    ScopeExit imgui_guard([] {
        ImGui_ImplOpenGL3_Shutdown();
        ImGui_ImplGlfw_Shutdown();
        ImGui::DestroyContext();
    });
    // Our GL objects go while the context still exists; the worker is joined first.
    ScopeExit gl_objects([this] {
        state_.load_job.reset();
        state_.session.close();
        preview_job_.reset();
        cache_.reset();
        preview_cache_.reset();
        picker_.reset();
        renderer_.reset();
        scene_.reset();
        back_scene_.reset();
    });

    try
    {
        renderer_ = std::make_unique<render::Renderer>();
        picker_ = std::make_unique<render::Picker>();
    }
    catch (const render::ShaderError& e)
    {
        std::fprintf(stderr, "surfmend: shader error: %s\n", e.what());
        return 1;
    }
    cache_ = std::make_unique<render::MeshCache>();
    preview_cache_ = std::make_unique<render::MeshCache>();
    scene_ = std::make_unique<render::SceneTarget>();
    back_scene_ = std::make_unique<render::SceneTarget>();
    state_.session.update_draw_arrays = !options_.whole_arrays;
    if (!options_.frame_log.empty())
    {
        frame_log_ = std::fopen(options_.frame_log.c_str(), "w");
        if (!frame_log_)
        {
            std::fprintf(stderr, "surfmend: cannot write the frame log %s\n", options_.frame_log.c_str());
            return 1;
        }
        std::fprintf(frame_log_, "frame,meshing,orbit,preview_upload,scene_drawn,total_ms,ui_ms,sync_ms,draw_ms,swap_ms,"
                                 "drawn_facets,preview_triangles,upload_bytes,upload_facets,upload_pending,part_facets\n");
    }
    ScopeExit frame_log_guard([this] {
        if (frame_log_)
            std::fclose(frame_log_);
        frame_log_ = nullptr;
    });

    // Recent files persist only in interactive sessions, or in any run that names the file
    // (SURFMEND_RECENT_FILE: tests, never the user's own list).
    state_.persist_recent = (!batch_ || recent_file_from_env()) && !recent_files_path().empty();
    if (state_.persist_recent)
        state_.recent.load(recent_files_path());
    if (!batch_ && !options_.model.empty())
        start_load(options_.model);
    return loop();
}

int Viewer::loop()
{
    while (!exit_code_)
    {
        if (state_.load_job || state_.session.busy())
        {
            // The bar moves without taking a core from the worker (batch runs included).
            glfwWaitEventsTimeout(0.05);
        }
        else if (batch_ || redraw_frames_ > 0)
        {
            glfwPollEvents();
            redraw_frames_ = std::max(redraw_frames_ - 1, 0);
        }
        else
        {
            glfwWaitEvents();
            redraw_frames_ = 1; // ImGui needs a second frame to settle hover/active states
        }
        if (glfwWindowShouldClose(window_))
        {
            finish(0);
            break;
        }
        if (dropped_path_)
        {
            start_load(*dropped_path_);
            dropped_path_.reset();
        }
        poll_load_job();
        {
            const std::string failure = state_.session.poll();
            if (!failure.empty())
                report_failure("", failure);
            if (!state_.session.last_note.empty())
            {
                if (batch_) // which filler filled a hole, for the script's log
                    std::fprintf(stderr, "surfmend: %s\n", state_.session.status.c_str());
                state_.session.last_note.clear();
            }
            if (state_.session.document().revision() != cache_->revision())
                redraw_frames_ = 2;
            if (meshing_ && !state_.session.mesh_live())
                mesh_ended();
            if (!meshing_ && state_.session.mesh_live())
            {
                meshing_ = true;
                state_.mesh_frames = {};
            }
        }
        if (exit_code_)
            break;

        using Clock = std::chrono::steady_clock;
        auto ms_since = [](Clock::time_point t) {
            return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
        };
        const auto frame_start = Clock::now();
        const bool meshing_frame = meshing_;
        const bool orbit_frame = orbit_left_ > 0;
        if (orbit_frame)
        {
            state_.camera.spin(orbit_degrees_);
            redraw_frames_ = 2;
        }
        const std::size_t uploads_before = state_.mesh_frames.preview_uploads;
        int fb_width = 0, fb_height = 0, win_width = 0, win_height = 0;
        glfwGetFramebufferSize(window_, &fb_width, &fb_height);
        glfwGetWindowSize(window_, &win_width, &win_height);
        if (fb_width <= 0 || fb_height <= 0 || win_width <= 0 || win_height <= 0)
            continue; // minimized

        ImGui_ImplOpenGL3_NewFrame();
        ImGui_ImplGlfw_NewFrame();
        ui_driver::begin_frame(); // a script's mouse, where the backend puts GLFW's
        ImGui::NewFrame();
        view_x_ = std::min(panel_.width, static_cast<float>(win_width) - 1.0f);
        view_w_ = std::max(static_cast<float>(win_width) - view_x_ - tools_.width, 1.0f);
        state_.camera.set_viewport(view_w_, static_cast<float>(win_height));
        draw_menu();
        handle_input();
        apply(panel_.draw(state_, !render::shader_dir().empty()));
        apply(tools_.draw(state_));
        if (const auto choice = browser_.draw(state_.session))
            handle_file_choice(*choice);
        ui_driver::end_frame();
        if (!ui_driver::failure().empty() && !exit_code_)
            report_failure(click_where_, ui_driver::failure());
        const std::optional<std::string> capture_path = step_batch();
        ImGui::Render();
        const double ui_ms = ms_since(frame_start);
        const auto sync_start = Clock::now();

        const ModelPtr before = state_.view.show_before ? state_.session.stage_input() : nullptr;
        if (cache_->sync(state_.session.document(), state_.view, before) && fit_pending_)
        {
            state_.camera.fit(cache_->bbox_min(), cache_->bbox_max());
            fit_pending_ = false;
        }
        upload_bytes_ = upload_facets_ = part_facets_ = 0;
        {
            // The document's arrays go to GL a part per frame (a large model's never block one).
            const render::UploadStep step = cache_->pump(upload_budget_ms, upload_budget_bytes);
            upload_bytes_ += step.bytes;
            upload_facets_ += step.facets;
            if (step.bytes > 0 || step.finished)
            {
                ++state_.upload.frames;
                ++current_upload_frames_;
                current_upload_bytes_ += step.bytes;
                state_.upload.max_frame_bytes = std::max(state_.upload.max_frame_bytes, step.bytes);
            }
            if (step.finished)
            {
                state_.upload.last_frames = std::exchange(current_upload_frames_, 0);
                state_.upload.last_bytes = std::exchange(current_upload_bytes_, 0);
                state_.upload.delta_uploads = cache_->delta_uploads();
            }
            state_.upload.done_bytes = cache_->pending_done_bytes();
            state_.upload.total_bytes = cache_->pending_total_bytes();
            if (cache_->pending())
                redraw_frames_ = 2;
        }
        cache_->sync_selection(state_.session.selection(), state_.session.document().revision());
        cache_->sync_groups(state_.view.color_mode);
        if (cache_->groups_pending())
            redraw_frames_ = 2; // polled each frame until the worker is done
        state_.upload.preparing = cache_->preparing();
        state_.upload.groups_pending = cache_->groups_pending();
        state_.drawn_groups = cache_->has_groups(state_.view.color_mode) ? cache_->group_count() : 0;
        state_.drawn_overlay = cache_->overlay();
        state_.drawn_before = cache_->showing_before();
        state_.stage_input_available = before != nullptr || state_.session.stage_input() != nullptr;
        const float scale = static_cast<float>(fb_width) / static_cast<float>(win_width);
        view_x_pixels_ = static_cast<int>(view_x_ * scale + 0.5f);
        view_w_pixels_ = std::max(static_cast<int>(view_w_ * scale + 0.5f), 1);
        if (pick_request_)
            do_pick(fb_width, fb_height);
        sync_preview();
        const bool show_preview = state_.session.mesh_live() && preview_revision_ != 0 && !preview_cache_->empty();
        const double sync_ms = ms_since(sync_start);
        const auto draw_start = Clock::now();
        const render::MeshCache& drawn = show_preview ? *preview_cache_ : *cache_;
        // The camera moved this frame (or did less than a moment ago): a large model's coarse
        // stand-in, until it rests.
        const glm::mat4 view_matrix = state_.camera.view();
        if (view_matrix != last_view_)
            moved_at_ = frame_start;
        last_view_ = view_matrix;
        // Unattended runs only while an `orbit` turns it, so screenshots never depend on timing.
        const bool moving =
            batch_ ? orbit_frame : frame_start - moved_at_ < std::chrono::milliseconds(coarse_rest_ms);
        const bool coarse = state_.view.coarse_while_moving && drawn.has_lod() && moving;
        if (coarse)
            redraw_frames_ = 2; // the full surface is drawn once the camera rests
        // The 3D view is drawn only when its picture changes; other frames copy the last one.
        // A frame that uploaded new arrays (a preview, a load) shows the old picture once more,
        // so the upload and the draw of a large surface fall on two frames.
        render::SceneKey key;
        key.cache = &drawn;
        key.generation = drawn.generation();
        key.view = view_matrix;
        key.projection = state_.camera.projection();
        key.options = state_.view;
        key.coarse = coarse;
        key.width = view_w_pixels_;
        key.height = fb_height;
        const bool uploaded = key.cache != seen_cache_ || key.generation != seen_generation_;
        seen_cache_ = key.cache;
        seen_generation_ = key.generation;
        // The running mesh's preview is drawn a part per frame on top of the kept picture (colour
        // and depth): the facets it kept since that picture first, then the rest, part_budget_
        // facets a frame. Screenshots draw it whole.
        const bool in_parts = show_preview && !options_.whole_preview && !capture_path && !coarse && scene_->depth_ok() && !drawn.pending() &&
                              (drawn.has_wire_ranges() || !state_.view.wireframe);
        // A frame that uploaded much leaves the next part to the next frame.
        const bool defer = uploaded && scene_->valid() && !capture_path && !deferred_ &&
                           (!in_parts || upload_bytes_ > (std::size_t{1} << 20));
        deferred_ = defer;
        // A preview whose upload is not finished: the last picture until it is.
        const bool wait_upload = show_preview && drawn.pending() && scene_->valid() && !capture_path;
        // A large document at rest: drawn in parts into back_scene_ (see doc_parts_min_facets).
        const bool doc_parts = !show_preview && !options_.whole_preview && !capture_path && !coarse && !moving &&
                               drawn.facet_count() >= doc_parts_min_facets && !drawn.pending() &&
                               (drawn.has_wire_ranges() || !state_.view.wireframe);
        // An edit's update of the arrays going to GL: the last picture until it is there.
        const bool wait_update = !show_preview && drawn.pending() && drawn.pending_is_delta() && scene_->valid() &&
                                 scene_->key().cache == &drawn && !capture_path;
        // Continue the picture under way if it is of this view and its facets are unchanged.
        std::size_t doc_from = 0;
        if (doc_parts && back_scene_->same_view(key) && !back_scene_->complete() &&
            back_scene_->facets() <= drawn.unchanged_facets_since(back_scene_->key().generation))
            doc_from = back_scene_->facets();
        bool scene_drawn = false;
        glViewport(0, 0, fb_width, fb_height);
        glDisable(GL_SCISSOR_TEST);
        glClearColor(palette::background.r, palette::background.g, palette::background.b, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        if (drawn.pending() && !show_preview && !wait_update)
        {
            // The document's arrays are still going to GL (the panel shows how far): nothing
            // to draw yet, and no picture kept.
            scene_->invalidate();
            redraw_frames_ = 2;
        }
        else if (defer || wait_upload || wait_update || scene_->holds(key))
        {
            scene_->restore(view_x_pixels_);
            if (defer || wait_upload || wait_update)
                redraw_frames_ = 2;
        }
        else if (doc_parts && back_scene_->begin_part(key, doc_from == 0))
        {
            const auto part_start = Clock::now();
            render::SceneTarget& back = *back_scene_;
            const std::size_t from = doc_from;
            const std::size_t total = drawn.facet_count();
            const std::size_t count = std::min(total - std::min(from, total), doc_part_budget_);
            const bool last = from + count >= total;
            renderer_->draw_part(drawn, state_.camera, state_.view, from, count, last);
            back.finish_part(key, from + count, last);
            glViewport(0, 0, fb_width, fb_height);
            if (last)
                std::swap(scene_, back_scene_); // the new picture is whole: it is the one shown
            // The last whole picture until the new one is done (or, if there is none, the new one).
            (scene_->valid() ? *scene_ : *back_scene_).restore(view_x_pixels_);
            drawn_facets_ = from + count;
            part_facets_ = count;
            scene_parts_ = true;
            scene_drawn = true;
            ++state_.doc_parts.part_frames;
            state_.doc_parts.max_part_facets = std::max(state_.doc_parts.max_part_facets, count);
            if (last)
                ++state_.doc_parts.pictures;
            else
                redraw_frames_ = 2;
            const double ms = std::max(ms_since(part_start), 0.1);
            if (count == doc_part_budget_)
            {
                const double factor = std::clamp(part_target_ms / ms, 0.5, 1.25);
                doc_part_budget_ = std::clamp(static_cast<std::size_t>(static_cast<double>(doc_part_budget_) * factor),
                                              min_part_facets, max_part_facets);
            }
        }
        else if (in_parts)
        {
            const auto part_start = Clock::now();
            std::size_t from = 0;
            if (scene_->same_view(key) && scene_->facets() <= drawn.unchanged_facets_since(scene_->key().generation))
                from = scene_->facets();
            const std::size_t total = drawn.facet_count();
            const std::size_t count = std::min(total - std::min(from, total), part_budget_);
            const bool last = from + count >= total;
            // Straight into the target (it keeps colour and depth), then copied to the window.
            scene_->begin_part(key, from == 0);
            renderer_->draw_part(drawn, state_.camera, state_.view, from, count, last);
            scene_parts_ = true;
            scene_->finish_part(key, from + count, last);
            glViewport(0, 0, fb_width, fb_height);
            scene_->restore(view_x_pixels_);
            drawn_facets_ = from + count;
            part_facets_ = count;
            scene_drawn = true;
            MeshFrameStats& stats = state_.mesh_frames;
            ++stats.part_frames;
            stats.max_part_facets = std::max(stats.max_part_facets, count);
            if (!last)
                redraw_frames_ = 2;
            // Aim a part at part_target_ms (the rest of a frame: the copy, ImGui, the swap).
            const double ms = std::max(ms_since(part_start), 0.1);
            if (count == part_budget_)
            {
                // Slow to grow, quick to shrink (the cores are shared: a part can cost twice as
                // much a moment later).
                const double factor = std::clamp(part_target_ms / ms, 0.5, 1.25);
                part_budget_ = std::clamp(static_cast<std::size_t>(static_cast<double>(part_budget_) * factor),
                                          min_part_facets, max_part_facets);
            }
        }
        else
        {
            glViewport(view_x_pixels_, 0, view_w_pixels_, fb_height);
            renderer_->draw(drawn, state_.camera, state_.view, coarse);
            scene_parts_ = false;
            // The preview's picture keeps its depth: the next parts may continue it.
            scene_->save(key, view_x_pixels_, show_preview && !coarse ? drawn.facet_count() : 0, true, show_preview);
            drawn_facets_ = coarse ? drawn.lod_facet_count() : drawn.facet_count();
            scene_drawn = true;
        }
        glViewport(0, 0, fb_width, fb_height);
        ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
        if (capture_path && !capture(*capture_path, fb_width, fb_height))
            finish(1);
        const double draw_ms = ms_since(draw_start);
        const auto swap_start = Clock::now();
        glfwSwapBuffers(window_);
        const double swap_ms = ms_since(swap_start); // llvmpipe rasterises here, at the flush
        const double frame_ms = ms_since(frame_start);
        max_frame_ms_ = std::max(max_frame_ms_, frame_ms);
        // Frames that write a screenshot (PNG encoding) are left out of the figures.
        if (!capture_path && !meshing_frame && !orbit_frame && !state_.session.busy() && !state_.load_job)
            idle_frames_.add(frame_ms);
        if (meshing_frame && !capture_path)
            state_.mesh_frames.frames.add(frame_ms);
        if (orbit_frame && !capture_path)
        {
            orbit_frames_.add(frame_ms);
            orbit_drawn_facets_ = drawn_facets_;
            if (--orbit_left_ == 0)
                std::fprintf(stderr,
                             "surfmend: orbit: %zu frames, mean %.1f ms, p95 %.1f ms, max %.1f ms (%zu facets "
                             "drawn of %zu)\n",
                             orbit_frames_.frames(), orbit_frames_.mean_ms(), orbit_frames_.p95_ms(),
                             orbit_frames_.max_ms(), drawn_facets_, cache_->facet_count());
        }
        if (frame_log_)
            std::fprintf(frame_log_, "%zu,%d,%d,%d,%d,%.2f,%.2f,%.2f,%.2f,%.2f,%zu,%zu,%zu,%zu,%d,%zu\n", frame_index_,
                         meshing_frame ? 1 : 0, orbit_frame ? 1 : 0,
                         state_.mesh_frames.preview_uploads != uploads_before ? 1 : 0, scene_drawn ? 1 : 0, frame_ms,
                         ui_ms, sync_ms, draw_ms, swap_ms, drawn_facets_, state_.preview_triangles, upload_bytes_,
                         upload_facets_, cache_->pending() || preview_cache_->pending() ? 1 : 0, part_facets_);
        ++frame_index_;
    }
    return *exit_code_;
}

void Viewer::finish(int code)
{
    if (!exit_code_)
        exit_code_ = code;
}

void Viewer::start_load(const std::string& path)
{
    state_.load_job.reset(); // a load already running is cancelled (and joined)
    state_.error.clear();
    state_.status.clear();
    state_.loading_path = path;
    state_.load_job = std::make_unique<Job<WorkResult>>([path](engine::Progress& progress) {
        WorkResult result;
        result.model = load_model(path, progress);
        add_draw_data(result); // on the worker: a large model's arrays never block a frame
        return result;
    });
    redraw_frames_ = 2;
}

void Viewer::cancel_load()
{
    if (state_.load_job)
        state_.load_job->request_stop();
}

void Viewer::poll_load_job()
{
    if (!state_.load_job || !state_.load_job->is_ready())
        return;
    const std::unique_ptr<Job<WorkResult>> job = std::move(state_.load_job);
    redraw_frames_ = 2;
    auto fail = [this](const std::string& message, int code) {
        if (batch_)
        {
            std::fprintf(stderr, "surfmend: %s\n", message.c_str());
            finish(code);
        }
        state_.error = message;
    };
    try
    {
        WorkResult loaded = job->take();
        state_.session.loaded(std::move(loaded.model), std::move(loaded.draw));
        fit_pending_ = true;
        update_title();
        remember_recent(state_.loading_path);
    }
    catch (const engine::Cancelled&)
    {
        state_.status = "loading " + state_.loading_path + " cancelled";
        if (batch_)
            fail(state_.status, 1);
    }
    catch (const engine::Error& e)
    {
        fail(e.what(), 2); // IoError: unreadable model, a one-line message naming the file
    }
    catch (const std::exception& e)
    {
        fail(state_.loading_path + ": " + e.what(), 1);
    }
}

void Viewer::handle_input()
{
    const ImGuiIO& io = ImGui::GetIO();
    Camera& camera = state_.camera;
    const bool in_view = ImGui::IsMousePosValid() && io.MousePos.x >= view_x_ && io.MousePos.x < view_x_ + view_w_;
    if (ImGui::IsMouseClicked(ImGuiMouseButton_Left))
    {
        view_press_ = !io.WantCaptureMouse && in_view;
        box_drag_ = view_press_ && (state_.pick_mode == PickMode::Box || ImGui::IsKeyDown(GLFW_KEY_B));
    }
    if (view_press_ && box_drag_ && ImGui::IsMouseDown(ImGuiMouseButton_Left))
    {
        // The box being dragged, drawn over everything.
        const ImVec2 a = io.MouseClickedPos[0];
        ImGui::GetForegroundDrawList()->AddRect(a, io.MousePos, IM_COL32(120, 110, 255, 255), 0.0f, 0, 1.5f);
    }
    if (view_press_ && ImGui::IsMouseReleased(ImGuiMouseButton_Left))
    {
        const ImVec2 a = io.MouseClickedPos[0];
        const ImVec2 b = io.MousePos;
        const bool moved = io.MouseDragMaxDistanceSqr[0] > 16.0f;
        if (box_drag_ || !moved)
        {
            PickRequest request;
            request.x0 = a.x - view_x_;
            request.y0 = a.y;
            request.x1 = b.x - view_x_;
            request.y1 = b.y;
            request.box = box_drag_ && moved;
            request.add = io.KeyShift;
            pick_request_ = request;
        }
        view_press_ = false;
        box_drag_ = false;
    }
    if (!io.WantCaptureMouse && ImGui::IsMousePosValid())
    {
        const glm::vec2 pos(io.MousePos.x - view_x_, io.MousePos.y);
        const glm::vec2 delta(io.MouseDelta.x, io.MouseDelta.y);
        if (delta != glm::vec2(0.0f))
        {
            if (ImGui::IsMouseDown(ImGuiMouseButton_Left) && view_press_ && !box_drag_)
                camera.rotate(pos - delta, pos);
            else if (ImGui::IsMouseDown(ImGuiMouseButton_Right) || ImGui::IsMouseDown(ImGuiMouseButton_Middle))
                camera.pan(delta);
        }
        if (io.MouseWheel != 0.0f && in_view)
            camera.zoom(io.MouseWheel);
    }
    if (!io.WantCaptureKeyboard)
    {
        // ImGui 1.86 indexes keys by the GLFW key codes.
        PanelActions keys;
        if (io.KeyCtrl)
        {
            if (ImGui::IsKeyPressed(GLFW_KEY_Z, false))
                tools_.report(io.KeyShift ? state_.session.redo() : state_.session.undo(), state_);
            if (ImGui::IsKeyPressed(GLFW_KEY_Y, false))
                tools_.report(state_.session.redo(), state_);
            return;
        }
        if (ImGui::IsKeyPressed(GLFW_KEY_DELETE, false) && !state_.session.selection().facets.empty())
            tools_.report(state_.session.edit(delete_facets(state_.session.selection().facets)), state_);
        keys.fit = ImGui::IsKeyPressed(GLFW_KEY_F, false);
        if (ImGui::IsKeyPressed(GLFW_KEY_I, false))
            keys.view = ViewAxis::Iso;
        if (ImGui::IsKeyPressed(GLFW_KEY_X, false))
            keys.view = ViewAxis::X;
        if (ImGui::IsKeyPressed(GLFW_KEY_Y, false))
            keys.view = ViewAxis::Y;
        if (ImGui::IsKeyPressed(GLFW_KEY_Z, false))
            keys.view = ViewAxis::Z;
        if (ImGui::IsKeyPressed(GLFW_KEY_W, false))
            state_.view.wireframe = !state_.view.wireframe;
        keys.reload_shaders = ImGui::IsKeyPressed(GLFW_KEY_F5, false) && !render::shader_dir().empty();
        apply(keys);
    }
}

void Viewer::apply(const PanelActions& actions)
{
    if (actions.open)
        start_load(*actions.open);
    if (actions.cancel_load)
        cancel_load();
    if (actions.view)
        state_.camera.set_view(*actions.view);
    if (actions.fit)
        state_.camera.fit(cache_->bbox_min(), cache_->bbox_max());
    if (actions.export_mesh && state_.session.model())
        browser_.show(FileChoice::Mode::Export,
                      std::filesystem::path(state_.session.model()->path).parent_path().string());
    if (actions.reload_shaders)
    {
        const std::string error = renderer_->reload();
        panel_.shader_message = error.empty() ? "shaders reloaded from " + render::shader_dir() : error;
        if (!error.empty())
            std::fprintf(stderr, "surfmend: shader error: %s\n", error.c_str());
    }
}

std::optional<std::string> Viewer::step_batch()
{
    // A mesh held at its pause phase lets the batch go on (screenshot, resume, cancel...).
    const bool held = state_.session.mesh_live() && state_.session.mesh_live()->paused();
    if (await_pause_)
    {
        if (state_.session.busy() && !held)
            return std::nullopt;
        await_pause_ = false; // held, or the job ended before reaching the phase
    }
    // While held, the preview of the snapshot is made current first (it is built on a worker).
    if (held && (preview_job_ || state_.session.mesh_live()->snapshot.revision() != preview_revision_ ||
                 preview_cache_->pending()))
        return std::nullopt;
    if (!batch_ || exit_code_ || orbit_left_ > 0 || ui_driver::busy() || state_.load_job || dropped_path_ || (state_.session.busy() && !held) ||
        pick_request_ || cache_->revision() != state_.session.document().revision() || cache_->pending() ||
        cache_->groups_pending() || (held && preview_cache_->pending()))
        return std::nullopt; // a load, a job, a pick or an upload in progress: wait for it
    if (settle_frames_ > 0)
    {
        if (--settle_frames_ == 0 && pending_capture_)
            return std::exchange(pending_capture_, std::nullopt);
        return std::nullopt;
    }
    const int frames = options_.frames > 0 ? options_.frames : default_settle_frames;
    while (next_command_ < commands_.size())
    {
        const Command& command = commands_[next_command_++];
        switch (command.op)
        {
        case Command::Op::Open:
            start_load(command.text);
            return std::nullopt;
        case Command::Op::Drop:
        {
            // Through the callback GLFW calls for a drop; the loop then loads it.
            const char* paths[] = {command.text.c_str()};
            on_drop(window_, 1, paths);
            return std::nullopt;
        }
        case Command::Op::Click:
            click_where_ = command.where;
            ui_driver::click(command.text);
            return std::nullopt;
        case Command::Op::Recent:
        {
            const std::string error = open_recent(command.ids[0] - 1);
            if (!error.empty())
            {
                report_failure(command.where, error);
                return std::nullopt;
            }
            return std::nullopt;
        }
        case Command::Op::Screenshot:
            pending_capture_ = command.text;
            settle_frames_ = frames;
            return std::nullopt;
        case Command::Op::View:
            state_.camera.set_view(command.view);
            break;
        case Command::Op::Wireframe:
            state_.view.wireframe = command.on;
            break;
        case Command::Op::Wait:
            settle_frames_ = std::max(command.frames, 1);
            return std::nullopt;
        case Command::Op::Quit:
            finish(0);
            return std::nullopt;
        case Command::Op::Orbit:
            orbit_left_ = command.frames;
            orbit_degrees_ = static_cast<float>(command.numbers[0]);
            orbit_frames_.clear();
            return std::nullopt;
        default:
            if (!run_edit_command(command))
                return std::nullopt;
            // Let the result show (and a job or a pick run) before the next command.
            return std::nullopt;
        }
    }
    finish(0);
    return std::nullopt;
}

bool Viewer::capture(const std::string& path, int fb_width, int fb_height)
{
    const std::string error = render::write_back_buffer_png(path, fb_width, fb_height);
    if (!error.empty())
    {
        std::fprintf(stderr, "surfmend: %s\n", error.c_str());
        return false;
    }
    CaptureInfo info;
    info.image = path;
    info.width = fb_width;
    info.height = fb_height;
    info.view_x = view_x_pixels_;
    info.view_width = view_w_pixels_;
    info.max_frame_ms = max_frame_ms_;
    max_frame_ms_ = 0.0;
    info.selected_facets = cache_->selected_facet_count();
    info.highlighted_edges = cache_->highlight_edge_count();
    info.model = state_.session.model();
    info.draw = state_.session.document().draw_data().get();
    info.view = state_.view;
    info.showing_before = cache_->showing_before();
    info.browser_visible = browser_.visible;
    info.browser_dir = browser_.dir;
    info.browser_name = browser_.name.data();
    info.overlay = cache_->overlay();
    info.group_count = cache_->has_groups(state_.view.color_mode) ? cache_->group_count() : 0;
    info.mesh_live = state_.session.mesh_live().get();
    info.corner_points = state_.view.feature_edges ? cache_->corner_point_count() : 0;
    info.preview_triangles = state_.session.mesh_live() ? state_.preview_triangles : 0;
    info.mesh_frames = state_.mesh_frames.frames;
    info.mesh_stats = &state_.mesh_frames;
    info.upload = &state_.upload;
    info.doc_parts = &state_.doc_parts;
    info.cache_chunks = cache_->chunk_count();
    // The picture written: restored from one drawn a part per frame, or drawn whole just now.
    info.scene_parts = scene_parts_;
    info.idle_frames = idle_frames_;
    info.orbit_frames = orbit_frames_;
    info.orbit_drawn_facets = orbit_drawn_facets_;
    info.drawn_facets = drawn_facets_;
    if (cache_->has_color_maps())
        info.deviation_max = state_.view.deviation_max > 0.0f ? state_.view.deviation_max : cache_->max_deviation();
    const ViewOptions& v = state_.view;
    const bool shown[edge_kind_count] = {v.wireframe,          v.boundary_edges,    v.nonmanifold_edges,
                                         v.inconsistent_edges, v.degenerate_facets, v.feature_edges,
                                         v.intersection_curves, v.stage_overlay,   v.stage_overlay};
    for (std::size_t k = 0; k < edge_kind_count; ++k)
        info.drawn_edges[k] = shown[k] ? cache_->edge_count(static_cast<EdgeKind>(k)) : 0;
    const std::string report_error = write_capture_report(path + ".json", info);
    if (!report_error.empty())
    {
        std::fprintf(stderr, "surfmend: %s\n", report_error.c_str());
        return false;
    }
    return true;
}

void Viewer::update_title()
{
    const Model* model = state_.session.model();
    const std::string title = model ? "surfmend - " + model->file_name() : std::string("surfmend");
    glfwSetWindowTitle(window_, title.c_str());
}

void Viewer::sync_preview()
{
    const std::shared_ptr<MeshLive>& live = state_.session.mesh_live();
    if (!live)
    {
        preview_job_.reset();
        preview_arrays_.reset();
        preview_revision_ = 0;
        state_.preview_triangles = 0;
        return;
    }
    MeshFrameStats& stats = state_.mesh_frames;
    auto pump = [&] {
        const render::UploadStep step = preview_cache_->pump(preview_upload_budget_ms, upload_budget_bytes);
        upload_bytes_ += step.bytes;
        upload_facets_ += step.facets;
        stats.preview_facets_uploaded += step.facets;
        stats.preview_bytes += step.bytes;
        if (preview_cache_->pending())
            redraw_frames_ = 2;
    };
    pump(); // what the last frame's budget left
    if (preview_job_ && preview_job_->is_ready())
    {
        const auto start = std::chrono::steady_clock::now();
        const std::unique_ptr<Job<PreviewArrays>> job = std::move(preview_job_);
        try
        {
            PreviewArrays arrays = job->take();
            preview_arrays_ = arrays.data;
            preview_cache_->show(arrays.data, arrays.revision, arrays.kept_facets, arrays.kept_vertices,
                                 arrays.kept_lines);
            preview_revision_ = arrays.revision;
            state_.preview_triangles = arrays.triangles;
            ++stats.preview_uploads;
            stats.preview_facets += arrays.triangles;
            pump();
            redraw_frames_ = 2;
        }
        catch (const std::exception& e)
        {
            std::fprintf(stderr, "surfmend: preview: %s\n", e.what());
        }
        stats.max_upload_ms = std::max(
            stats.max_upload_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    }
    const std::uint64_t published = live->snapshot.revision();
    if (preview_job_ || published == 0 || published == preview_revision_)
        return;
    // Copy and convert on a worker (a large preview takes longer than a frame); keep the shared
    // state alive with the job, whatever happens to the mesh run meanwhile.
    preview_job_ = std::make_unique<Job<PreviewArrays>>(
        [live, origin = cache_->origin(), previous = preview_arrays_](engine::Progress&) {
            PreviewArrays arrays;
            const engine::IndexedSoup soup = live->snapshot.take(&arrays.revision);
            // On the document's origin (the camera is fitted to its arrays).
            auto data = std::make_shared<DrawData>(to_draw_data(soup, nullptr, &origin));
            arrays.triangles = soup.facet_count();
            if (previous)
            {
                // What the previous preview already has: the growing mesh appends (a front
                // recovery or the smoothing changes facets inside, so compare).
                const PreviewKept kept = preview_kept(*previous, *data);
                arrays.kept_facets = kept.facets;
                arrays.kept_vertices = kept.vertices;
                arrays.kept_lines = kept.lines;
            }
            arrays.data = std::move(data);
            return arrays;
        });
}

void Viewer::mesh_ended()
{
    meshing_ = false;
    preview_job_.reset();
    preview_arrays_.reset();
    preview_revision_ = 0;
    state_.preview_triangles = 0;
    const MeshFrameStats& stats = state_.mesh_frames;
    const FrameStats& f = stats.frames;
    const Model* model = state_.session.model();
    std::fprintf(stderr,
                 "surfmend: %s: %zu frames while meshing, mean %.1f ms, p95 %.1f ms, max %.1f ms, %zu over 50 ms "
                 "(idle frames so far: %zu, mean %.1f ms, p95 %.1f ms, max %.1f ms); %zu preview uploads, slowest "
                 "%.1f ms%s\n",
                 state_.session.status.c_str(), f.frames(), f.mean_ms(), f.p95_ms(), f.max_ms(), f.count_over(50.0),
                 idle_frames_.frames(), idle_frames_.mean_ms(), idle_frames_.p95_ms(), idle_frames_.max_ms(),
                 stats.preview_uploads, stats.max_upload_ms,
                 model && model->mesh ? (", " + std::to_string(model->surface.facet_count()) + " triangles").c_str() : "");
}

void Viewer::on_drop(GLFWwindow* window, int count, const char** paths)
{
    auto* viewer = static_cast<Viewer*>(glfwGetWindowUserPointer(window));
    if (viewer && count > 0)
        viewer->dropped_path_ = std::string(paths[0]);
}

} // namespace app

namespace app {

void Viewer::apply(const ToolActions& actions)
{
    if (!actions.frame || cache_->empty())
        return;
    // A lone vertex or a tiny loop still gets some context around it.
    const float pad = 0.04f * glm::length(cache_->bbox_max() - cache_->bbox_min());
    const glm::vec3 lo = glm::vec3(actions.frame->min - cache_->origin()) - glm::vec3(pad);
    const glm::vec3 hi = glm::vec3(actions.frame->max - cache_->origin()) + glm::vec3(pad);
    state_.camera.fit(lo, hi);
}

void Viewer::draw_menu()
{
    if (!ImGui::BeginMainMenuBar())
        return;
    Session& session = state_.session;
    const Model* model = session.model();
    std::string dir;
    if (model)
        dir = std::filesystem::path(model->path).parent_path().string();
    const bool file_menu = ImGui::BeginMenu("File");
    if (!file_menu)
        ui_driver::note("File"); // (once open, ImGui's last item is the menu's window)
    if (file_menu)
    {
        const bool open = ImGui::MenuItem("Open...");
        ui_driver::note("File/Open...");
        if (open)
            browser_.show(FileChoice::Mode::Open, dir);
        const bool save = ImGui::MenuItem("Export...", nullptr, false, model != nullptr && !session.busy());
        ui_driver::note("File/Export...");
        if (save)
            browser_.show(FileChoice::Mode::Export, dir);
        if (ImGui::MenuItem("Export report...", nullptr, false, model != nullptr))
            browser_.show(FileChoice::Mode::ExportReport, dir);
        if (ImGui::BeginMenu("Recent files", !state_.recent.paths().empty()))
        {
            std::optional<std::size_t> chosen;
            for (std::size_t i = 0; i < state_.recent.paths().size(); ++i)
                if (ImGui::MenuItem(state_.recent.paths()[i].c_str()))
                    chosen = i;
            ImGui::EndMenu();
            if (chosen)
                open_recent(*chosen);
        }
        ImGui::Separator();
        if (ImGui::MenuItem("Quit"))
            glfwSetWindowShouldClose(window_, GLFW_TRUE);
        ImGui::EndMenu();
    }
    if (ImGui::BeginMenu("Edit"))
    {
        if (ImGui::MenuItem("Undo", "Ctrl+Z", false, session.history().can_undo() && !session.busy()))
            tools_.report(session.undo(), state_);
        if (ImGui::MenuItem("Redo", "Ctrl+Shift+Z", false, session.history().can_redo() && !session.busy()))
            tools_.report(session.redo(), state_);
        if (ImGui::MenuItem("Select none"))
            session.selection().clear();
        ImGui::EndMenu();
    }
    ImGui::EndMainMenuBar();
}

void Viewer::handle_file_choice(const FileChoice& choice)
{
    switch (choice.mode)
    {
    case FileChoice::Mode::Open:
        start_load(choice.path);
        break;
    case FileChoice::Mode::Export:
        tools_.report(state_.session.export_model(choice.path, choice.format, choice.force), state_);
        break;
    case FileChoice::Mode::ExportReport:
        tools_.report(state_.session.export_report(choice.path), state_);
        break;
    }
}

std::string Viewer::open_recent(std::size_t index)
{
    const auto& paths = state_.recent.paths();
    if (index >= paths.size())
        return "recent: no entry " + std::to_string(index + 1) + " (the list has " + std::to_string(paths.size()) + ")";
    const std::string path = paths[index]; // start_load() moves it to the front
    start_load(path);
    return {};
}

void Viewer::remember_recent(const std::string& path)
{
    state_.recent.add(path);
    if (state_.persist_recent)
    {
        const std::string error = state_.recent.save(recent_files_path());
        if (!error.empty())
            state_.status = error;
    }
}

void Viewer::report_failure(const std::string& where, const std::string& message)
{
    if (batch_)
    {
        std::fprintf(stderr, "surfmend: %s%s\n", where.empty() ? "" : (where + ": ").c_str(), message.c_str());
        finish(2);
        return;
    }
    tools_.message = message;
}

void Viewer::do_pick(int fb_width, int fb_height)
{
    const PickRequest request = *pick_request_;
    pick_request_.reset();
    (void)fb_width;
    if (cache_->showing_before())
    {
        report_failure("pick", "the stage's input is shown (show-before): picks select on the current model only");
        return;
    }
    const float scale = static_cast<float>(view_w_pixels_) / view_w_;
    auto to_gl = [&](float x, float y) {
        return glm::ivec2(static_cast<int>(std::floor(x * scale)),
                          fb_height - 1 - static_cast<int>(std::floor(y * scale)));
    };
    const glm::ivec2 a = to_gl(request.x0, request.y0);
    const glm::ivec2 b = to_gl(request.x1, request.y1);
    const glm::mat4 view = state_.camera.view();
    const glm::mat4 projection = state_.camera.projection();
    Selection& selection = state_.session.selection();
    const Model* model = state_.session.model();
    if (!model || cache_->revision() != state_.session.document().revision())
        return;
    if (request.box)
    {
        const glm::ivec2 lo = glm::min(a, b), hi = glm::max(a, b);
        const render::PickResult result =
            picker_->pick(*cache_, projection * view, view_w_pixels_, fb_height, lo.x, lo.y, hi.x + 1, hi.y + 1);
        if (!request.add)
            selection.clear();
        selection.set_facets(result.facets, request.add);
        return;
    }
    const render::PickResult result =
        picker_->pick(*cache_, projection * view, view_w_pixels_, fb_height, a.x, a.y, a.x + 1, a.y + 1);
    if (!result.hit)
    {
        if (!request.add)
            selection.clear();
        return;
    }
    const std::uint32_t facet = result.facets.front();
    const glm::vec3 relative =
        glm::unProject(glm::vec3(static_cast<float>(a.x) + 0.5f, static_cast<float>(a.y) + 0.5f, result.depth), view,
                       projection, glm::vec4(0.0f, 0.0f, static_cast<float>(view_w_pixels_), static_cast<float>(fb_height)));
    const engine::Vec3 point = engine::Vec3(relative) + cache_->origin();
    if (!request.add)
        selection.clear();
    selection.set_facets({facet}, request.add);
    selection.vertex = nearest_corner(model->surface, facet, point);
    selection.edge = nearest_edge(model->surface, facet, point);
}

bool Viewer::run_edit_command(const Command& c)
{
    using Op = Command::Op;
    Session& session = state_.session;
    Selection& selection = session.selection();
    const Model* model = session.model();
    if (!model)
    {
        report_failure(c.where, "no model loaded");
        return false;
    }
    std::string error;
    switch (c.op)
    {
    case Op::SelectFacets:
        for (const auto id : c.ids)
            if (id >= model->surface.facet_count())
                error = "facet " + std::to_string(id) + " does not exist (" +
                        std::to_string(model->surface.facet_count()) + " facets)";
        if (error.empty())
        {
            if (!c.on)
                selection.clear();
            selection.set_facets(c.ids, c.on);
        }
        break;
    case Op::SelectNone:
        selection.clear();
        break;
    case Op::SelectZone:
        selection.set_facets(grow_by_zone(model->surface, selection.facets), false);
        break;
    case Op::SelectAngle:
        selection.set_facets(grow_by_angle(model->surface, selection.facets, c.numbers[0]), false);
        break;
    case Op::Pick:
    case Op::Box:
    {
        PickRequest request;
        request.x0 = static_cast<float>(c.numbers[0]);
        request.y0 = static_cast<float>(c.numbers[1]);
        request.x1 = static_cast<float>(c.op == Op::Box ? c.numbers[2] : c.numbers[0]);
        request.y1 = static_cast<float>(c.op == Op::Box ? c.numbers[3] : c.numbers[1]);
        request.box = c.op == Op::Box;
        request.add = c.on;
        pick_request_ = request;
        break;
    }
    case Op::Delete:
    case Op::Flip:
        if (selection.facets.empty())
            error = std::string(c.op == Op::Delete ? "delete" : "flip") + ": no facet selected";
        else
            error = session.edit(c.op == Op::Delete ? delete_facets(selection.facets) : flip_facets(selection.facets));
        break;
    case Op::Merge:
        error = session.edit(merge_vertices(c.ids[0], c.ids[1]));
        break;
    case Op::Collapse:
        error = session.edit(collapse_edge(c.ids[0], c.ids[1]));
        break;
    case Op::Swap:
        error = session.edit(swap_edge(c.ids[0], c.ids[1]));
        break;
    case Op::SplitEdge:
        error = session.edit(split_edge(c.ids[0], c.ids[1]));
        break;
    case Op::SplitFacet:
        error = session.edit(split_facet(c.ids[0]));
        break;
    case Op::Move:
        error = session.edit(move_vertex(c.ids[0], {c.numbers[0], c.numbers[1], c.numbers[2]}));
        break;
    case Op::FillHole:
        if (c.ids[0] >= model->boundary_loops.size())
            error = "fill-hole: no hole " + std::to_string(c.ids[0]) + " (the surface has " +
                    std::to_string(model->boundary_loops.size()) + ")";
        else
            error = session.edit(fill_hole(model->boundary_loops[c.ids[0]]));
        break;
    case Op::Undo:
        error = session.undo();
        break;
    case Op::Redo:
        error = session.redo();
        break;
    case Op::Run:
        error = session.run_stage(c.text);
        break;
    case Op::RunAll:
        error = session.run_stage("");
        break;
    case Op::StepBack:
        error = session.step_back();
        break;
    case Op::StepForward:
        error = session.step_forward();
        break;
    case Op::Export:
        if (session.is_input_file(c.text))
            error = c.text + " is the input file: a script never overwrites it";
        else
            error = session.export_model(c.text, engine::WriteFormat::Auto, false);
        break;
    case Op::ExportReport:
        error = session.export_report(c.text);
        break;
    case Op::Show:
    {
        std::vector<const engine::StageReport*> reports;
        for (const auto& r : model->stage_reports)
            reports.push_back(&r);
        reports.push_back(&model->diagnosis.report);
        engine::ElementSet hole;
        ZoneList zones;
        const engine::ElementSet* set = nullptr;
        if (c.text == "hole" && c.ids[0] < model->boundary_loops.size())
        {
            hole = loop_as_set(model->boundary_loops[c.ids[0]]);
            set = &hole;
        }
        else if (c.text == "zone")
        {
            zones = zone_list(model->surface);
            set = &zones.set;
        }
        else if (c.text != "hole")
            set = find_set(reports, c.text);
        if (!set || c.ids[0] >= set->item_count())
        {
            error = "show: no item " + std::to_string(c.ids[0]) + " of '" + c.text + "'";
            break;
        }
        ToolActions actions;
        const engine::Box3 box = highlight_item(model->surface, *set, c.ids[0], selection);
        if (!box.empty())
            actions.frame = box;
        apply(actions);
        break;
    }
    case Op::Mesh:
    {
        MesherSettings settings;
        settings.size = c.numbers[0];
        settings.feature_angle = c.numbers[1];
        settings.chord_tolerance = c.numbers[2];
        settings.gradation = c.numbers[3];
        settings.wide_crease_width = c.numbers[4];
        settings.pause_at = c.text;
        state_.mesher = settings;
        state_.mesher.pause_at.clear();
        error = session.mesh(settings);
        await_pause_ = error.empty() && !settings.pause_at.empty();
        break;
    }
    case Op::Cancel:
        if (!session.busy())
            error = "cancel: nothing is running";
        else
            session.cancel();
        break;
    case Op::Resume:
        if (!session.mesh_live() || !session.mesh_live()->paused())
            error = "resume: no mesh is held";
        else
            session.resume();
        break;
    case Op::Color:
        state_.view.color_mode = parse_color_mode(c.text).value_or(ColorMode::Shaded);
        if ((state_.view.color_mode == ColorMode::Deviation || state_.view.color_mode == ColorMode::Quality) &&
            !model->mesh)
            error = "color " + c.text + ": the surface is no mesher result (run mesh first)";
        break;
    case Op::ShowBefore:
        state_.view.show_before = c.on;
        if (c.on && !session.stage_input())
            error = "show-before: the model was not made by a stage run (or its input is no longer kept)";
        break;
    case Op::Features:
        state_.view.feature_edges = c.on;
        break;
    case Op::Lod:
        state_.view.coarse_while_moving = c.on;
        break;
    case Op::DetectFeatures:
        error = session.detect_features(c.numbers[0]);
        break;
    case Op::FeatureAdd:
    case Op::FeatureRemove:
    case Op::CurveRemove:
    {
        engine::FeatureEdit edit;
        std::string label;
        if (c.op == Op::CurveRemove)
        {
            edit.remove_curves = c.ids;
            label = "remove " + std::to_string(c.ids.size()) + " feature curve(s)";
        }
        else
        {
            auto& pairs = c.op == Op::FeatureAdd ? edit.add_edges : edit.remove_edges;
            for (std::size_t i = 0; i + 1 < c.ids.size(); i += 2)
                pairs.emplace_back(c.ids[i], c.ids[i + 1]);
            label = std::string(c.op == Op::FeatureAdd ? "add " : "remove ") + std::to_string(pairs.size()) +
                    " feature edge(s)";
        }
        error = session.edit_features(edit, label);
        // A script that names an edge that is not there (or cannot be removed) is wrong.
        if (error.empty() && !session.busy() && session.model() && !session.model()->stage_reports.empty() &&
            !session.model()->stage_reports.front().warnings.empty())
            error = label + ": " + session.model()->stage_reports.front().warnings.front();
        break;
    }
    case Op::ExpectClosed:
    {
        const engine::Diagnosis& d = model->diagnosis;
        if (d.boundary_edges != 0 || d.nonmanifold_edges != 0 || d.inconsistent_edges != 0)
            error = "expected a closed surface: " + std::to_string(d.boundary_edges) + " boundary, " +
                    std::to_string(d.nonmanifold_edges) + " non-manifold, " + std::to_string(d.inconsistent_edges) +
                    " inconsistent edges";
        break;
    }
    case Op::ExpectFacets:
        if (model->surface.facet_count() != c.ids[0])
            error = "expected " + std::to_string(c.ids[0]) + " facets, the surface has " +
                    std::to_string(model->surface.facet_count());
        break;
    default:
        break;
    }
    if (!error.empty())
    {
        report_failure(c.where, error);
        return false;
    }
    return true;
}

} // namespace app
