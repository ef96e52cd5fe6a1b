#pragma once
//! \file mesh_cache.h
//! \brief GPU copy of the document: buffers built from app::to_draw_data() and the document
//! revision they came from. sync() once a frame, after the panels (which may commit) and
//! before drawing.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <glm/vec3.hpp>

#include "viewer/document.h"
#include "viewer/draw_data.h"
#include "viewer/job.h"
#include "viewer/overlays.h"
#include "viewer/selection.h"
#include "viewer/view_options.h"
#include "viewer/render/gl.h"

namespace app::render {

//! Upload work done by MeshCache::pump() in one frame.
struct UploadStep
{
    std::size_t bytes = 0;      //!< bytes given to GL (buffer storage allocated + data copied)
    std::size_t facets = 0;     //!< surface facets whose chunks were (re)uploaded
    bool finished = false;      //!< the pending upload completed in this call
};

class MeshCache
{
public:
    //! Facets per surface chunk: the surface lives in buffers of this many facets each (a few
    //! MB), so no single glBufferData has to allocate (and llvmpipe zero-fill) hundreds of MB
    //! in one frame (issue 6 §1), and a grown surface re-uploads only the chunks that changed.
    static constexpr std::size_t chunk_facets = std::size_t{1} << 15;
    //! Indices per chunk of the line element buffer (even: whole pairs).
    static constexpr std::size_t line_chunk_indices = std::size_t{1} << 20;

    //! Starts uploading the buffers if \p document changed since the last sync, or the stage overlay /
    //! before-after switches of \p view did. With view.show_before and \p before (the input of
    //! the stage that made the document's model, Session::stage_input()) that input is drawn,
    //! on the document's origin, with the part of the stage overlay whose ids fit it. Returns
    //! true if it started a new upload. The upload itself is done by pump(), a part per frame;
    //! until it ends the cache draws what it drew before.
    bool sync(const Document& document, const ViewOptions& view = {}, const ModelPtr& before = nullptr);

    //! Does upload work until \p budget_ms have passed or \p budget_bytes were given to GL (at
    //! least one step: a surface chunk, a line chunk, the vertex positions or the stand-in).
    UploadStep pump(double budget_ms, std::size_t budget_bytes);
    //! True while an upload is under way (sync() or show() started it, pump() has not ended it).
    bool pending() const { return pending_ != nullptr || prepare_job_ != nullptr; }
    //! True while a worker builds the arrays to upload (an overlay copy, a stage's input).
    bool preparing() const { return prepare_job_ != nullptr; }
    //! True while the pending upload is an update's (begin_delta(): only what an edit changed).
    bool pending_is_delta() const { return pending_ != nullptr && pending_delta_; }
    //! Bytes of the pending upload done and in all (0 / 0 when none is pending).
    std::size_t pending_done_bytes() const { return pending_ ? pending_done_bytes_ : 0; }
    std::size_t pending_total_bytes() const { return pending_ ? pending_total_bytes_ : 0; }

    //! In a group colour mode (part / zone / shell), computes the group of every facet of the
    //! drawn model and uploads its colours when the mode or the drawn surface changed.
    void sync_groups(ColorMode mode);
    //! True if group colours of \p mode are uploaded.
    bool has_groups(ColorMode mode) const { return groups_mode_ == mode && is_group_mode(mode); }
    //! True while a worker computes group colours (a large surface).
    bool groups_pending() const { return groups_job_ != nullptr; }
    std::size_t group_count() const { return group_count_; }
    //! True while the stage's input is drawn instead of the document's model (picks are off).
    bool showing_before() const { return showing_before_; }
    //! What the stage overlay of the drawn surface shows.
    const StageOverlayInfo& overlay() const { return overlay_; }

    //! Shows \p data instead of a document (the mesher's live preview); the next sync() of a
    //! document re-uploads. \p tag is what revision() returns until then. The facets before
    //! \p unchanged_facets (and the vertices before \p unchanged_vertices, the line indices
    //! before \p unchanged_lines) are those of the arrays shown before: their chunks are kept
    //! and only the rest is uploaded (a growing mesh uploads what it appended).
    void show(std::shared_ptr<const DrawData> data, std::uint64_t tag, std::size_t unchanged_facets = 0,
              std::size_t unchanged_vertices = 0, std::size_t unchanged_lines = 0);

    //! True if the drawn surface has colour-map values (a mesher result).
    bool has_color_maps() const { return has_maps_; }
    //! DrawData::deviation_scale of the drawn arrays.
    float max_deviation() const { return max_deviation_; }

    //! Re-uploads the facet flags (selection bit) and the highlighted edges/vertices when
    //! \p selection changed since the last call; ignores a selection of another revision.
    void sync_selection(const Selection& selection, std::uint64_t document_revision);
    std::uint64_t revision() const { return revision_; }
    //! Changes with every finished upload (surface, selection, group colours): a picture of the cache
    //! drawn at one generation is the picture of it until the next (render::SceneKey).
    std::uint64_t generation() const { return generation_; }
    //! How many leading facets are the same now as at \p generation (an upload by show() that
    //! kept them, nothing else since): a picture of those facets drawn then is still right.
    std::size_t unchanged_facets_since(std::uint64_t generation) const;

    bool empty() const { return corner_count_ == 0; }
    std::size_t facet_count() const { return corner_count_ / 3; }
    std::size_t edge_count(EdgeKind kind) const { return line_counts_[static_cast<std::size_t>(kind)] / 2; }
    //! Box of the drawn vertices, in the cache's coordinates (relative to origin()).
    const glm::vec3& bbox_min() const { return bbox_min_; }
    const glm::vec3& bbox_max() const { return bbox_max_; }
    const glm::dvec3& origin() const { return origin_; }

    //! Draws the facets with the bound program (attributes 0 position, 1 normal, 2 flags), or
    //! with \p coarse and has_lod() the coarse stand-in (same attributes, gathered from the
    //! facets it stands for). \p first_facet_uniform (if >= 0) is set to each chunk's first
    //! facet id before its draw call (gl_PrimitiveID restarts at 0 in every call).
    void draw_surface(bool coarse = false, GLint first_facet_uniform = -1) const;
    //! Draws facets [first, first + count) only (clamped to the surface).
    void draw_surface_range(std::size_t first, std::size_t count, GLint first_facet_uniform = -1) const;
    //! Draws the Wire edges owned by facets [first, first + count) (DrawData::wire_facet_offsets).
    void draw_wire_range(std::size_t first, std::size_t count) const;
    //! True if the Wire edges can be drawn by facet range (draw_wire_range()).
    bool has_wire_ranges() const { return wire_facet_offsets_.size() == facet_count() + 1; }
    //! True if the drawn arrays came with a coarse stand-in (DrawData::lod).
    bool has_lod() const { return lod_corner_count_ > 0; }
    std::size_t lod_facet_count() const { return lod_corner_count_ / 3; }
    //! Draws one edge set as GL_LINES with the bound program (attribute 0 position).
    void draw_edges(EdgeKind kind) const;
    //! The highlighted edges (GL_LINES) and vertices (GL_POINTS) of the selection.
    void draw_highlight_edges() const;
    void draw_highlight_points() const;
    //! The corners of the feature graph (GL_POINTS), DrawData::corner_points.
    void draw_corner_points() const;
    std::size_t corner_point_count() const { return corner_points_; }
    std::size_t highlight_edge_count() const { return highlight_edges_ / 2; }
    std::size_t selected_facet_count() const { return selected_facets_; }
    std::size_t chunk_count() const { return chunks_.size(); }
    //! Totals since the cache was made: bytes given to GL and surface facets uploaded.
    std::size_t uploaded_bytes() const { return uploaded_bytes_; }
    //! Uploads that took only an update's changes (DrawDelta), since the cache was made.
    std::size_t delta_uploads() const { return delta_uploads_; }
    std::size_t uploaded_facets() const { return uploaded_facets_; }

private:
    struct SurfaceChunk
    {
        VertexArray vao;
        Buffer positions, normals, flags, deviation, min_angle, group_color;
        bool maps = false;        //!< deviation / min_angle arrays are attached
        std::size_t corners = 0;  //!< corners uploaded (the last chunk may be partly filled)
    };
    struct LineChunk
    {
        VertexArray vao;
        Buffer indices;
        std::size_t count = 0;
    };

    struct Prepared
    {
        std::shared_ptr<const DrawData> data;
        StageOverlayInfo overlay;
    };
    //! Surfaces of at least this many facets get their overlay / stage-input arrays built on a worker.
    static constexpr std::size_t async_prepare_min_facets = 200'000;
    //! Starts the upload of the worker's arrays once they are ready; false while it still works.
    bool take_prepared();
    void begin(std::shared_ptr<const DrawData> data, std::size_t keep_facets, std::size_t keep_vertices,
               std::size_t keep_lines);
    //! Starts an upload of only what \p data's delta names, if its base is what the buffers hold.
    bool begin_delta(const std::shared_ptr<const DrawData>& data);
    void finish_upload();
    std::size_t upload_chunk(std::size_t chunk);
    std::size_t upload_line_chunk(std::size_t chunk);
    std::size_t upload_vertices();
    void make_shared_objects();
    void upload_lod(const DrawData& data);
    //! Draws [first, first + count) of the element indices of the line chunks with \p mode.
    void draw_indices(GLenum mode, std::size_t first, std::size_t count) const;
    //! Per-corner values of the coarse surface: those of the first corner of each facet's source.
    template <class T>
    std::vector<T> gather_lod(const std::vector<T>& corner_values) const;

    std::uint64_t revision_ = ~std::uint64_t{0};
    std::uint64_t generation_ = 0;
    //! (generation, facets kept) of each finished show() since the last full upload.
    std::vector<std::pair<std::uint64_t, std::size_t>> kept_since_;
    std::uint64_t history_start_ = 0; //!< generations before this have no record: nothing kept
    bool showing_before_ = false, overlay_on_ = false;
    ModelPtr shown_; //!< the model drawn (null for a preview)
    StageOverlayInfo overlay_;
    ColorMode groups_mode_ = ColorMode::Shaded; //!< mode of the uploaded group colours, Shaded = none
    std::size_t group_count_ = 0;
    std::vector<SurfaceChunk> chunks_;
    std::vector<LineChunk> line_chunks_;
    bool has_maps_ = false;
    std::size_t corner_first_ = 0, corner_points_ = 0;
    float max_deviation_ = 0.0f;
    Buffer vertex_positions_;
    std::size_t vertex_capacity_ = 0; //!< vertices the buffer's storage holds
    std::size_t corner_count_ = 0;
    std::size_t line_index_count_ = 0;
    std::array<std::size_t, edge_kind_count> line_first_{}, line_counts_{};
    glm::vec3 bbox_min_{1.0f}, bbox_max_{-1.0f};
    glm::dvec3 origin_{0.0};
    //! The drawn arrays, for their corner flags (without the selection bit).
    std::shared_ptr<const DrawData> flags_source_;
    std::vector<std::uint32_t> drawn_selected_; //!< facets uploaded with the selection bit (sorted)
    std::vector<std::uint32_t> wire_facet_offsets_;
    VertexArray highlight_vao_;
    Buffer highlight_indices_;
    std::size_t highlight_edges_ = 0, highlight_points_ = 0; //!< index counts
    std::size_t selected_facets_ = 0;
    std::size_t vertex_count_ = 0;
    std::uint64_t selection_change_ = ~std::uint64_t{0};
    //! The pending upload: its arrays, what of them is already in the buffers, where it is.
    std::shared_ptr<const DrawData> pending_;
    std::vector<std::uint32_t> pending_line_indices_; //!< lines + corner points, when there are points
    std::size_t pending_vertices_from_ = 0; //!< vertices before this are in the buffer already
    bool pending_vertices_done_ = false;
    std::size_t pending_chunk_ = 0, pending_chunk_end_ = 0;
    std::size_t pending_line_chunk_ = 0, pending_line_chunk_end_ = 0;
    std::size_t pending_keep_facets_ = 0;
    std::size_t pending_done_bytes_ = 0, pending_total_bytes_ = 0;
    bool pending_lod_done_ = false;
    //! An update's upload (begin_delta()): the surface chunks to upload, in order, and where it
    //! is; the moved vertices below pending_vertices_from_.
    std::vector<std::size_t> pending_chunk_list_;
    std::size_t pending_list_pos_ = 0;
    std::vector<std::uint32_t> pending_vertex_list_;
    //! The arrays of the last finished upload (identity only), and whether anything else went to
    //! the buffers since (an interrupted upload, group colours do not count).
    std::weak_ptr<const DrawData> drawn_;
    bool drawn_uncertain_ = true;
    std::size_t delta_uploads_ = 0;
    std::unique_ptr<Job<Prepared>> prepare_job_;
    struct GroupColors
    {
        std::vector<glm::vec3> colors; //!< per corner
        std::size_t count = 0;
    };
    std::unique_ptr<Job<GroupColors>> groups_job_;
    ColorMode groups_job_mode_ = ColorMode::Shaded;
    ModelPtr groups_job_model_;
    std::vector<std::unique_ptr<Job<GroupColors>>> retired_groups_;
    //! Jobs whose result was overtaken by a newer sync(): dropped once they end (no join wait).
    std::vector<std::unique_ptr<Job<Prepared>>> retired_jobs_;
    bool pending_delta_ = false;
    std::size_t uploaded_bytes_ = 0, uploaded_facets_ = 0;
    //! The coarse stand-in: its own VAO; lod_source_ = DrawData::lod->source_facet.
    VertexArray lod_vao_;
    Buffer lod_positions_, lod_normals_, lod_flags_, lod_deviation_, lod_min_angle_, lod_group_color_;
    std::vector<std::uint32_t> lod_source_;
    std::size_t lod_corner_count_ = 0;
};

} // namespace app::render
