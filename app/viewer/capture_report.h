#pragma once
//! \file capture_report.h
//! \brief The JSON sidecar written next to each screenshot (PNG.json): what was drawn where, so
//! tests can check pixels without guessing the layout. GL-free.
#include <array>
#include <cstddef>
#include <string>

#include "viewer/document.h"
#include "viewer/draw_data.h"
#include "viewer/frame_stats.h"
#include "viewer/overlays.h"
#include "viewer/view_options.h"

namespace app {

struct MeshFrameStats;
struct UploadStats;
struct DocPartStats;

struct CaptureInfo
{
    std::string image;
    int width = 0, height = 0; //!< image size in pixels
    int view_x = 0;            //!< the 3D view is the columns [view_x, view_x + view_width)
    int view_width = -1;       //!< -1 = up to the right edge
    std::size_t selected_facets = 0; //!< drawn highlighted
    std::size_t highlighted_edges = 0;
    double max_frame_ms = 0.0; //!< slowest frame since the previous screenshot
    const Model* model = nullptr;
    const DrawData* draw = nullptr; //!< the document's arrays (how they were made)
    ViewOptions view;
    //! The running mesh (null if none), the preview's triangles and the frame times.
    const MeshLive* mesh_live = nullptr;
    std::size_t preview_triangles = 0;
    std::size_t corner_points = 0; //!< feature corners drawn
    FrameStats mesh_frames; //!< of the running mesh, or the last one
    const MeshFrameStats* mesh_stats = nullptr; //!< preview upload / part-drawing counters
    const UploadStats* upload = nullptr;       //!< the document's GPU upload
    const DocPartStats* doc_parts = nullptr;   //!< a large document drawn in parts
    std::size_t cache_chunks = 0;              //!< surface chunks of the document's buffers
    bool scene_parts = false; //!< the 3D view's picture was drawn a part per frame (Viewer)
    FrameStats idle_frames; //!< frames with no job, for comparison (screenshot frames left out)
    FrameStats orbit_frames; //!< of the last `orbit` command (camera turning every frame)
    std::size_t orbit_drawn_facets = 0; //!< facets drawn in its last frame (the coarse stand-in's)
    std::size_t drawn_facets = 0; //!< facets drawn in the last frame (fewer than the model's with a LOD)
    //! The top of the deviation scale the view used (0 without a mesher result).
    float deviation_max = 0.0f;
    //! Edges drawn per EdgeKind (0 for a hidden set).
    std::array<std::size_t, edge_kind_count> drawn_edges{};
    //! The stage's input was drawn (show-before) instead of the model.
    bool showing_before = false;
    //! The stage overlay of the drawn surface.
    StageOverlayInfo overlay;
    //! Parts / zones / shells coloured (0 unless a group colour mode is drawn).
    std::size_t group_count = 0;
    //! File -> Open / Export: whether the browser window shows, its folder and name field.
    bool browser_visible = false;
    std::string browser_dir, browser_name;
};

//! The sidecar as JSON text.
std::string capture_report_json(const CaptureInfo& info);

//! \brief Writes capture_report_json() to \p path. Returns an empty string, or a one-line error.
std::string write_capture_report(const std::string& path, const CaptureInfo& info);

} // namespace app
