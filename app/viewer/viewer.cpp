#include "viewer/viewer.h"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <utility>

#include "viewer/render/gl.h" // epoxy before GLFW
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>

#include "backends/imgui_impl_glfw.h"
#include "backends/imgui_impl_opengl3.h"
#include "imgui.h"

#include "engine/core/error.h"
#include "viewer/capture_report.h"
#include "viewer/load.h"
#include "viewer/render/mesh_cache.h"
#include "viewer/render/renderer.h"
#include "viewer/render/screenshot.h"
#include "viewer/render/shaders.h"

namespace app {

namespace {

constexpr int default_settle_frames = 3;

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
        cache_.reset();
        renderer_.reset();
    });

    try
    {
        renderer_ = std::make_unique<render::Renderer>();
    }
    catch (const render::ShaderError& e)
    {
        std::fprintf(stderr, "surfmend: shader error: %s\n", e.what());
        return 1;
    }
    cache_ = std::make_unique<render::MeshCache>();

    if (!batch_ && !options_.model.empty())
        start_load(options_.model);
    return loop();
}

int Viewer::loop()
{
    while (!exit_code_)
    {
        if (state_.load_job)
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
        if (exit_code_)
            break;

        int fb_width = 0, fb_height = 0, win_width = 0, win_height = 0;
        glfwGetFramebufferSize(window_, &fb_width, &fb_height);
        glfwGetWindowSize(window_, &win_width, &win_height);
        if (fb_width <= 0 || fb_height <= 0 || win_width <= 0 || win_height <= 0)
            continue; // minimized

        ImGui_ImplOpenGL3_NewFrame();
        ImGui_ImplGlfw_NewFrame();
        ImGui::NewFrame();
        view_x_ = std::min(panel_.width, static_cast<float>(win_width) - 1.0f);
        state_.camera.set_viewport(static_cast<float>(win_width) - view_x_, static_cast<float>(win_height));
        handle_input();
        apply(panel_.draw(state_, !render::shader_dir().empty()));
        const std::optional<std::string> capture_path = step_batch();
        ImGui::Render();

        if (cache_->sync(state_.document) && fit_pending_)
        {
            state_.camera.fit(cache_->bbox_min(), cache_->bbox_max());
            fit_pending_ = false;
        }
        const float scale = static_cast<float>(fb_width) / static_cast<float>(win_width);
        view_x_pixels_ = static_cast<int>(view_x_ * scale + 0.5f);
        glViewport(0, 0, fb_width, fb_height);
        glDisable(GL_SCISSOR_TEST);
        glClearColor(palette::background.r, palette::background.g, palette::background.b, 1.0f);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
        glViewport(view_x_pixels_, 0, fb_width - view_x_pixels_, fb_height);
        renderer_->draw(*cache_, state_.camera, state_.view);
        ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
        if (capture_path && !capture(*capture_path, fb_width, fb_height))
            finish(1);
        glfwSwapBuffers(window_);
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
    state_.load_job = std::make_unique<Job<ModelPtr>>(
        [path](engine::Progress& progress) { return load_model(path, progress); });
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
    const std::unique_ptr<Job<ModelPtr>> job = std::move(state_.load_job);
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
        state_.document.set_model(job->take());
        fit_pending_ = true;
        update_title();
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
    if (!io.WantCaptureMouse && ImGui::IsMousePosValid())
    {
        const glm::vec2 pos(io.MousePos.x - view_x_, io.MousePos.y);
        const glm::vec2 delta(io.MouseDelta.x, io.MouseDelta.y);
        if (delta != glm::vec2(0.0f))
        {
            if (ImGui::IsMouseDown(ImGuiMouseButton_Left))
                camera.rotate(pos - delta, pos);
            else if (ImGui::IsMouseDown(ImGuiMouseButton_Right) || ImGui::IsMouseDown(ImGuiMouseButton_Middle))
                camera.pan(delta);
        }
        if (io.MouseWheel != 0.0f)
            camera.zoom(io.MouseWheel);
    }
    if (!io.WantCaptureKeyboard)
    {
        // ImGui 1.86 indexes keys by the GLFW key codes.
        PanelActions keys;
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
    if (!batch_ || exit_code_ || state_.load_job)
        return std::nullopt; // a load in progress: wait for it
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
    info.model = state_.document.model();
    info.view = state_.view;
    const ViewOptions& v = state_.view;
    const bool shown[edge_kind_count] = {v.wireframe, v.boundary_edges, v.nonmanifold_edges,
                                         v.inconsistent_edges, v.degenerate_facets};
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
    const Model* model = state_.document.model();
    const std::string title = model ? "surfmend - " + model->file_name() : std::string("surfmend");
    glfwSetWindowTitle(window_, title.c_str());
}

void Viewer::on_drop(GLFWwindow* window, int count, const char** paths)
{
    auto* viewer = static_cast<Viewer*>(glfwGetWindowUserPointer(window));
    if (viewer && count > 0)
        viewer->dropped_path_ = std::string(paths[0]);
}

} // namespace app
