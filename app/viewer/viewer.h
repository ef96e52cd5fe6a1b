#pragma once
//! \file viewer.h
//! \brief The window, the frame loop and the batch runner (screenshots and scripts).
//!
//! Frame order (STYLE.md §2.4): events → finished jobs → ImGui panels (may change the document)
//! → batch step → cache.sync(document) → 3D view → ImGui → (screenshot) → swap.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <glm/mat4x4.hpp>

#include "viewer/app_state.h"
#include "viewer/options.h"
#include "viewer/panels/file_browser.h"
#include "viewer/panels/side_panel.h"
#include "viewer/panels/tools_panel.h"
#include "viewer/script.h"

struct GLFWwindow;

namespace app {

namespace render {
class MeshCache;
class Picker;
class Renderer;
class SceneTarget;
} // namespace render

//! The commands the options ask for: open MODEL, the script, the final screenshot, or a
//! frame count alone. Empty for an interactive session. \throw ScriptError.
std::vector<Command> batch_commands(const Options& options);

class Viewer
{
public:
    //! \p commands non-empty (or options.batch()) = unattended run; see batch_commands().
    Viewer(Options options, std::vector<Command> commands);
    ~Viewer();
    Viewer(const Viewer&) = delete;
    Viewer& operator=(const Viewer&) = delete;

    //! Opens the window and runs until closed, the batch ends or an error ends it.
    //! Returns the exit code: 0 ok, 1 runtime failure (GL, writing a file), 2 bad input
    //! (unreadable model in batch mode, no display).
    int run();

private:
    int loop();
    void start_load(const std::string& path);
    void cancel_load();
    void poll_load_job();
    void handle_input();
    void apply(const PanelActions& actions);
    void apply(const ToolActions& actions);
    void draw_menu();
    void handle_file_choice(const FileChoice& choice);
    //! Runs one batch command that edits, selects or exports; false = stop the batch (exit set).
    bool run_edit_command(const Command& command);
    //! Reports a failed operation: stderr + exit 2 in batch mode, the panel otherwise.
    void report_failure(const std::string& where, const std::string& message);
    void do_pick(int fb_width, int fb_height);
    void remember_recent(const std::string& path);
    //! File -> Recent files, entry \p index (0 = newest): what the menu and `recent N` do.
    std::string open_recent(std::size_t index);
    //! Advances the batch; returns the PNG path to write at the end of this frame, if any.
    std::optional<std::string> step_batch();
    void finish(int code);
    bool capture(const std::string& path, int fb_width, int fb_height);
    void update_title();
    //! Rebuilds the live preview from the running mesh's snapshot when it changed.
    void sync_preview();
    //! Called when a mesh job ends: prints the frame times measured while it ran.
    void mesh_ended();
    static void on_drop(GLFWwindow* window, int count, const char** paths);

    Options options_;
    std::vector<Command> commands_;
    bool batch_ = false;
    std::size_t next_command_ = 0;
    int settle_frames_ = 0;
    std::optional<std::string> pending_capture_;
    std::optional<int> exit_code_;

    //! A pick waiting for the next render (view coordinates, window units, origin top-left).
    struct PickRequest
    {
        float x0 = 0, y0 = 0, x1 = 0, y1 = 0;
        bool box = false;
        bool add = false;
    };

    AppState state_;
    SidePanel panel_;
    ToolsPanel tools_;
    FileBrowser browser_;
    std::optional<PickRequest> pick_request_;
    std::string click_where_; //!< the script line of the `click` under way (for its failure)
    bool view_press_ = false; //!< the left button went down over the 3D view
    bool box_drag_ = false;   //!< that press is a box selection
    std::unique_ptr<render::Picker> picker_;
    GLFWwindow* window_ = nullptr;
    std::unique_ptr<render::MeshCache> cache_;
    std::unique_ptr<render::MeshCache> preview_cache_; //!< the running mesh's growing surface
    std::uint64_t preview_revision_ = 0; //!< snapshot revision in preview_cache_ (0 = none)
    //! The preview's arrays are built off the UI thread; the frame only uploads them.
    struct PreviewArrays
    {
        std::shared_ptr<const DrawData> data;
        std::uint64_t revision = 0;
        std::size_t triangles = 0;
        //! What it has in common with preview_arrays_ (preview_kept()).
        std::size_t kept_facets = 0, kept_vertices = 0, kept_lines = 0;
    };
    std::unique_ptr<Job<PreviewArrays>> preview_job_;
    //! The arrays last given to preview_cache_ (the next preview is compared with them).
    std::shared_ptr<const DrawData> preview_arrays_;
    //! Facets of the preview drawn per frame on top of the kept picture (adapted to the time a
    //! part takes, within [min_part_facets, max_part_facets]).
    std::size_t part_budget_ = 8192;
    //! The same for a large document drawn in parts (viewer.cpp doc_parts_min_facets).
    std::size_t doc_part_budget_ = 16384;
    std::size_t part_facets_ = 0;   //!< facets drawn as a part in this frame (frame log)
    bool scene_parts_ = false;      //!< the picture of the 3D view in scene_ was drawn in parts
    std::size_t upload_bytes_ = 0;  //!< bytes given to GL by the caches' pump() this frame
    std::size_t upload_facets_ = 0; //!< surface facets uploaded this frame
    std::size_t current_upload_frames_ = 0, current_upload_bytes_ = 0; //!< the document upload under way
    bool meshing_ = false;      //!< a mesh job was running at the last frame
    bool await_pause_ = false;  //!< batch: a `mesh ... pause-at` waits until the worker is held
    std::unique_ptr<render::Renderer> renderer_;
    bool fit_pending_ = false;
    std::optional<std::string> dropped_path_;
    int redraw_frames_ = 2; //!< frames to draw without waiting for events (ImGui settles in 2)
    float view_x_ = 0.0f;   //!< left edge of the 3D view, window coordinates
    float view_w_ = 1.0f;   //!< width of the 3D view, window coordinates
    int view_x_pixels_ = 0; //!< the same in framebuffer pixels
    int view_w_pixels_ = 1;
    double max_frame_ms_ = 0.0; //!< slowest frame (events to swap) since the last screenshot
    FrameStats idle_frames_;    //!< frames with no job running (no screenshot), for comparison
    //! `orbit`: frames left to turn, degrees per frame, and the frame times of the last orbit.
    int orbit_left_ = 0;
    float orbit_degrees_ = 0.0f;
    FrameStats orbit_frames_;
    std::size_t orbit_drawn_facets_ = 0; //!< facets drawn in the last orbit frame
    //! --frame-log: one CSV line per frame (phases in ms); null when not asked for.
    std::FILE* frame_log_ = nullptr;
    std::size_t frame_index_ = 0;
    std::size_t drawn_facets_ = 0; //!< facets drawn in the last frame
    glm::mat4 last_view_{0.0f};    //!< the camera's view matrix of the last frame
    std::chrono::steady_clock::time_point moved_at_{}; //!< when the camera last moved
    std::unique_ptr<render::SceneTarget> scene_; //!< the last picture of the 3D view
    //! A large document's next picture while it is drawn in parts (then swapped with scene_).
    std::unique_ptr<render::SceneTarget> back_scene_;
    const render::MeshCache* seen_cache_ = nullptr; //!< cache and generation drawn from last frame
    std::uint64_t seen_generation_ = 0;
    bool deferred_ = false; //!< the last frame showed the old picture after an upload
};

} // namespace app
