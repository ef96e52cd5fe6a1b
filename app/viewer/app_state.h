#pragma once
//! \file app_state.h
//! \brief Everything the panels may read or change. One instance, owned by the Viewer; no
//! globals and no function-local statics (STYLE.md §3.2, §3.8).
#include <cstddef>
#include <memory>
#include <string>

#include "viewer/camera.h"
#include "viewer/files.h"
#include "viewer/frame_stats.h"
#include "viewer/job.h"
#include "viewer/overlays.h"
#include "viewer/session.h"
#include "viewer/view_options.h"

namespace app {

//! What a left click in the 3D view does.
enum class PickMode
{
    Facet,  //!< select the facet (shift adds), with its nearest corner and side
    Box,    //!< drag a box: the visible facets inside (also: hold B and drag)
};

//! Frame times while a mesh runs (the UI must stay under 50 ms a frame, issue 6 §6).
struct MeshFrameStats
{
    FrameStats frames; //!< events to swap, screenshot frames left out
    std::size_t preview_uploads = 0;
    double max_upload_ms = 0.0; //!< slowest preview upload (inside a frame)
    //! Facets of all the previews shown, and of those the ones that went to GL (the rest were
    //! kept: a growing mesh uploads what it appended), with the bytes.
    std::size_t preview_facets = 0, preview_facets_uploaded = 0, preview_bytes = 0;
    //! Frames that drew a part of the preview on top of the kept picture, and the most facets
    //! one of them drew (Viewer: the per-frame draw budget).
    std::size_t part_frames = 0, max_part_facets = 0;
};

//! The GPU upload of the document's arrays, done a part per frame (render::MeshCache::pump()).
struct UploadStats
{
    std::size_t done_bytes = 0, total_bytes = 0; //!< of the upload under way (0 / 0 = none)
    std::size_t frames = 0;          //!< frames that did upload work for the document, in all
    std::size_t max_frame_bytes = 0; //!< the most bytes one frame gave to GL
    std::size_t last_frames = 0;     //!< frames the last finished upload took
    std::size_t last_bytes = 0;      //!< its bytes
    //! Finished uploads that took only what an edit changed (render::MeshCache::begin_delta()).
    std::size_t delta_uploads = 0;
    //! A worker builds the arrays to upload (overlay, stage input) / the group colours.
    bool preparing = false, groups_pending = false;
};

//! A large document drawn a part per frame into a second picture (Viewer, doc_parts_min_facets).
struct DocPartStats
{
    std::size_t part_frames = 0;     //!< frames that drew a part
    std::size_t max_part_facets = 0; //!< the most facets one part had
    std::size_t pictures = 0;        //!< pictures completed that way (each then shown whole)
};

struct AppState
{
    //! The document, its history (undo/redo), the selection and the edit/stage/export job.
    Session session;
    ViewOptions view;
    Camera camera;
    PickMode pick_mode = PickMode::Facet;
    double grow_angle_degrees = 20.0;
    RecentFiles recent;
    bool persist_recent = false; //!< false in script/screenshot runs
    //! The running load, if any (read + weld + diagnose on a worker thread).
    std::unique_ptr<Job<WorkResult>> load_job;
    std::string loading_path;
    std::string error;  //!< last failure, shown in the panel until the next load
    std::string status; //!< last notice ("loading cancelled"...)
    MesherSettings mesher;
    //! Triangles in the live preview of the running mesh (0 = none shown).
    std::size_t preview_triangles = 0;
    //! Of the running mesh, or of the last one once it ended.
    MeshFrameStats mesh_frames;
    UploadStats upload;
    DocPartStats doc_parts;
    //! What the 3D view drew last frame (set by the Viewer after the cache sync; the legend).
    std::size_t drawn_groups = 0;        //!< parts / zones / shells coloured, 0 = none
    StageOverlayInfo drawn_overlay;      //!< the stage overlay
    bool drawn_before = false;           //!< the stage's input was drawn
    bool stage_input_available = false;  //!< Session::stage_input() is set
};

} // namespace app
