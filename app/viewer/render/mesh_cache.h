#pragma once
//! \file mesh_cache.h
//! \brief GPU copy of the document: buffers built from app::to_draw_data() and the document
//! revision they came from. sync() once a frame, after the panels (which may commit) and
//! before drawing.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/vec3.hpp>

#include "viewer/document.h"
#include "viewer/draw_data.h"
#include "viewer/overlays.h"
#include "viewer/selection.h"
#include "viewer/view_options.h"
#include "viewer/render/gl.h"

namespace app::render {

class MeshCache
{
public:
    //! Rebuilds the buffers if \p document changed since the last sync, or the stage overlay /
    //! before-after switches of \p view did. With view.show_before and \p before (the input of
    //! the stage that made the document's model, Session::stage_input()) that input is drawn,
    //! on the document's origin, with the part of the stage overlay whose ids fit it. Returns
    //! true if it rebuilt.
    bool sync(const Document& document, const ViewOptions& view = {}, const ModelPtr& before = nullptr);

    //! In a group colour mode (part / zone / shell), computes the group of every facet of the
    //! drawn model and uploads its colours when the mode or the drawn surface changed.
    void sync_groups(ColorMode mode);
    //! True if group colours of \p mode are uploaded.
    bool has_groups(ColorMode mode) const { return groups_mode_ == mode && is_group_mode(mode); }
    std::size_t group_count() const { return group_count_; }
    //! True while the stage's input is drawn instead of the document's model (picks are off).
    bool showing_before() const { return showing_before_; }
    //! What the stage overlay of the drawn surface shows.
    const StageOverlayInfo& overlay() const { return overlay_; }

    //! Re-uploads the facet flags (selection bit) and the highlighted edges/vertices when
    //! \p selection changed since the last call; ignores a selection of another revision.
    //! Shows \p data instead of a document (the mesher's live preview); the next sync() of a
    //! document re-uploads. \p tag is what revision() returns until then.
    void show(const DrawData& data, std::uint64_t tag);

    //! True if the drawn surface has colour-map values (a mesher result).
    bool has_color_maps() const { return has_maps_; }
    //! DrawData::deviation_scale of the drawn arrays.
    float max_deviation() const { return max_deviation_; }

    void sync_selection(const Selection& selection, std::uint64_t document_revision);
    std::uint64_t revision() const { return revision_; }
    //! Changes with every upload (surface, selection, group colours): a picture of the cache
    //! drawn at one generation is the picture of it until the next (render::SceneKey).
    std::uint64_t generation() const { return generation_; }

    bool empty() const { return corner_count_ == 0; }
    std::size_t facet_count() const { return corner_count_ / 3; }
    std::size_t edge_count(EdgeKind kind) const { return line_counts_[static_cast<std::size_t>(kind)] / 2; }
    //! Box of the drawn vertices, in the cache's coordinates (relative to origin()).
    const glm::vec3& bbox_min() const { return bbox_min_; }
    const glm::vec3& bbox_max() const { return bbox_max_; }
    const glm::dvec3& origin() const { return origin_; }

    //! Draws the facets with the bound program (attributes 0 position, 1 normal, 2 flags), or
    //! with \p coarse and has_lod() the coarse stand-in (same attributes, gathered from the
    //! facets it stands for).
    void draw_surface(bool coarse = false) const;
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

private:
    void upload(const DrawData& data);
    void upload_lod(const DrawData& data);
    //! Per-corner values of the coarse surface: those of the first corner of each facet's source.
    template <class T>
    std::vector<T> gather_lod(const std::vector<T>& corner_values) const;

    std::uint64_t revision_ = ~std::uint64_t{0};
    std::uint64_t generation_ = 0;
    bool showing_before_ = false, overlay_on_ = false;
    ModelPtr shown_; //!< the model drawn (null for a preview)
    StageOverlayInfo overlay_;
    Buffer corner_group_color_;
    ColorMode groups_mode_ = ColorMode::Shaded; //!< mode of the uploaded group colours, Shaded = none
    std::size_t group_count_ = 0;
    VertexArray surface_vao_;
    Buffer corner_positions_, corner_normals_, corner_flags_, corner_deviation_, corner_min_angle_;
    bool has_maps_ = false;
    std::size_t corner_first_ = 0, corner_points_ = 0;
    float max_deviation_ = 0.0f;
    VertexArray lines_vao_;
    Buffer vertex_positions_, line_indices_;
    std::size_t corner_count_ = 0;
    std::array<std::size_t, edge_kind_count> line_first_{}, line_counts_{};
    glm::vec3 bbox_min_{1.0f}, bbox_max_{-1.0f};
    glm::dvec3 origin_{0.0};
    std::vector<std::uint32_t> base_flags_; //!< corner flags without the selection bit
    VertexArray highlight_vao_;
    Buffer highlight_indices_;
    std::size_t highlight_edges_ = 0, highlight_points_ = 0; //!< index counts
    std::size_t selected_facets_ = 0;
    std::size_t vertex_count_ = 0;
    std::uint64_t selection_change_ = ~std::uint64_t{0};
    //! The coarse stand-in: its own VAO; lod_source_ = DrawData::lod->source_facet.
    VertexArray lod_vao_;
    Buffer lod_positions_, lod_normals_, lod_flags_, lod_deviation_, lod_min_angle_, lod_group_color_;
    std::vector<std::uint32_t> lod_source_;
    std::size_t lod_corner_count_ = 0;
};

} // namespace app::render
