#pragma once
//! \file draw_data.h
//! \brief GL-free conversion of an engine surface (+ its diagnosis) into the plain arrays the
//! renderer uploads. Tested headlessly (tests/app); the render::MeshCache only copies these to
//! the GPU.
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace app {

//! Edge sets drawn as GL_LINES, in draw order.
enum class EdgeKind : std::uint8_t
{
    Wire,         //!< every distinct edge (wireframe overlay)
    Boundary,     //!< report kind "boundary_edge"
    NonManifold,  //!< report kind "nonmanifold_edge"
    Inconsistent, //!< report kind "inconsistent_edge"
    //! The sides of each "degenerate_facet": such a facet has no area to shade, so the tint
    //! alone would not show it; its sides (zero-length ones left out) are drawn instead.
    Degenerate,
    //! Feature edges: of a mesher result (MeshInfo::feature_edges) or of the detected / edited
    //! features of the surface (Model::features); add_model_draw_data().
    Feature,
    //! Curves where intersecting parts were cut ("intersection_curve" of the intersections
    //! stage report of the model).
    Intersection,
    //! What the stage that made the model flagged / changed, as edges (edge sets, vertex loops
    //! and clusters, sides of flagged facets); add_stage_overlay() (stage_overlay.h).
    StageFlagged,
    StageChanged,
};
inline constexpr std::size_t edge_kind_count = 9;

//! Per-corner bits telling the surface shader to tint a facet.
enum FacetFlag : std::uint32_t
{
    facet_degenerate = 1u, //!< report kind "degenerate_facet"
    facet_duplicate = 2u,  //!< report kind "duplicate_facet"
    facet_selected = 4u,   //!< in the selection (set by the render cache, not by to_draw_data)
    facet_stage_flagged = 8u,  //!< flagged by the stage that made the model (add_stage_overlay)
    facet_stage_changed = 16u, //!< changed (e.g. added) by that stage
};

//! A coarse stand-in of a large surface, drawn instead of it while the camera moves (issue 6
//! §1: models of a million facets and more stay interactive on a software rasteriser). Made by
//! vertex clustering (Rossignac-Borrel): the vertices of each cell of a regular grid become one
//! (their mean), facets whose corners fall in fewer than three cells vanish, repeated ones are
//! kept once. Orientation is kept, so back faces still show.
struct LodSurface
{
    std::vector<glm::vec3> corner_positions; //!< relative to the DrawData's origin, flat like it
    std::vector<glm::vec3> corner_normals;
    //! Per coarse facet: the full surface's facet it stands for (the lowest id of those that
    //! cluster onto it), whose flags and colours it is drawn with.
    std::vector<std::uint32_t> source_facet;
    std::size_t cells = 0; //!< grid cells along the longest side of the box
    //! Facets of the full surface touched (changed, appended, removed) by edits since the
    //! stand-in was clustered: it is kept through small edits (update_draw_data()) and made
    //! again when this passes lod_stale_fraction of the surface.
    std::size_t stale_facets = 0;

    std::size_t facet_count() const { return source_facet.size(); }
};

//! Surfaces with more facets than this get a LodSurface (add_lod()).
inline constexpr std::size_t lod_min_facets = 400'000;
//! Facets the coarse stand-in aims at (~50 ms a frame on llvmpipe, this 2-core VM).
inline constexpr std::size_t lod_target_facets = 100'000;

struct DrawData;

//! What an in-place update (update_draw_data(), draw_update.h) changed in the arrays it was made
//! from, so the GPU copy of those arrays re-uploads only that (render::MeshCache).
struct DrawDelta
{
    //! The arrays this one was made from (identity only; never locked for their content).
    std::weak_ptr<const DrawData> base;
    //! Facet ranges [first, last), sorted and disjoint, whose corner arrays (positions,
    //! normals, flags) differ from base's at the same index; facets past base's count are in them.
    std::vector<std::pair<std::size_t, std::size_t>> facets;
    //! Vertices below base's vertex count whose position changed (sorted, unique); those past it
    //! are new.
    std::vector<std::uint32_t> vertices;
    //! line_indices (and corner_points after them) equal base's up to this index.
    std::size_t first_line = 0;
    //! Facets the update rebuilt (changed, appended, moved-vertex facets) and removed.
    std::size_t touched_facets = 0;
    //! The coarse stand-in's geometry is base's (the same corners; its flags may differ).
    bool lod_kept = false;
};

struct DrawData
{
    //! Subtracted (in double) from every position before the conversion to float, so that CAD
    //! coordinates far from the origin keep their precision. The centre of the bounding box.
    glm::dvec3 origin{0.0};

    //! Shaded surface, flat: corner c of facet f is element 3f+c of the three arrays.
    std::vector<glm::vec3> corner_positions;
    std::vector<glm::vec3> corner_normals; //!< unit facet normal; zero for a degenerate facet
    std::vector<std::uint32_t> corner_flags; //!< FacetFlag bits of the corner's facet

    //! Line vertices: the surface's (welded) vertices, relative to origin.
    std::vector<glm::vec3> vertex_positions;
    //! Vertex pairs into vertex_positions; the edges of kind k are the pairs in
    //! line_indices[line_offsets[k] .. line_offsets[k+1]) (offsets count indices, not pairs).
    std::vector<std::uint32_t> line_indices;
    std::array<std::size_t, edge_kind_count + 1> line_offsets{};
    //! The Wire pairs are in the order of the facet that owns them (the highest facet using
    //! the edge, then its corner): the wire of facets [a, b) is line_indices[wire_facet_offsets[a]
    //! .. wire_facet_offsets[b]), facet_count() + 1 entries. So the facets can be drawn a part
    //! at a time, each edge after all the facets that share it (the mesher's preview is drawn a
    //! part per frame, render::Renderer::draw_part()); a surface grown by appended facets keeps
    //! the wire of its inner edges (up to the first edge a new facet shares) as a prefix.
    std::vector<std::uint32_t> wire_facet_offsets;

    //! Colour-map values per corner, filled only for a mesher result (add_mesh_draw_data()):
    //! distance of the corner's vertex to the input surface, and the facet's min angle (deg).
    std::vector<float> corner_deviation;
    std::vector<float> corner_min_angle;
    //! Vertices drawn as points: the corners of the feature graph.
    std::vector<std::uint32_t> corner_points;
    //! Top of the deviation colour scale: the largest deviation, at least 1e-6 × the diagonal
    //! (a flat result shows all blue rather than rounding noise).
    float deviation_scale = 0.0f;

    //! Bounding box of the vertices the facets use, relative to origin (min > max when empty).
    glm::vec3 bbox_min{1.0f};
    glm::vec3 bbox_max{-1.0f};

    //! Report ids that were out of range for the surface and were skipped (should stay 0).
    std::size_t skipped_ids = 0;

    //! Coarse surface drawn while the camera moves; null for a surface up to lod_min_facets.
    std::shared_ptr<const LodSurface> lod;

    //! Wall time the job took to make these arrays (add_draw_data(), add_edited_draw_data()).
    double build_seconds = 0.0;
    double build_cpu_seconds = 0.0; //!< the CPU time of that (the cores are shared)
    double build_system_seconds = 0.0; //!< the kernel's part of it (page faults, mmap)
    std::size_t build_page_faults = 0; //!< page faults the making thread took meanwhile

    //! Set by update_draw_data(): what differs from the arrays it started from. Null for arrays
    //! built whole (and to be reset by anyone who changes a copy).
    std::shared_ptr<const DrawDelta> delta;

    std::size_t facet_count() const { return corner_positions.size() / 3; }
    std::size_t edge_count(EdgeKind kind) const;
    //! First index of kind's edges in line_indices.
    std::size_t first_index(EdgeKind kind) const { return line_offsets[static_cast<std::size_t>(kind)]; }
    bool empty() const { return corner_positions.empty(); }
};

//! Report kind behind an edge set ("boundary_edge"..., "degenerate_facet"), nullptr for Wire;
//! "stage_flagged" / "stage_changed" for the stage overlay (not report kinds).
const char* report_kind(EdgeKind kind);

//! The origin to_draw_data() gives \p surface (the centre of the box of its used vertices).
glm::dvec3 draw_origin(const engine::IndexedSoup& surface);

//! Moves \p data to another origin (positions and box stay where they are in model space), so
//! arrays built separately (the mesher's preview) line up with the document's.
void rebase(DrawData& data, const glm::dvec3& origin);

//! \brief Builds the draw arrays of \p surface. With \p diagnosis (the StageReport of
//! engine::diagnose on the same surface), its flagged edge sets become line sets and its
//! degenerate/duplicate facets are flagged. Ids out of range are skipped and counted.
//! With \p origin the arrays are relative to it instead of the box centre (the mesher's
//! preview: on the document's origin, and the same floats for the same vertex every time).
//! \pre every triangle of \p surface refers to an existing vertex.
DrawData to_draw_data(const engine::IndexedSoup& surface,
                      const engine::StageReport* diagnosis = nullptr, const glm::dvec3* origin = nullptr);

//! The three corners of facet \p t as to_draw_data() makes them (positions relative to
//! \p origin, the facet's unit normal in double, zero when degenerate).
void facet_corners(const std::vector<engine::Vec3>& positions, const engine::Tri& t, const glm::dvec3& origin,
                   glm::vec3* corner_positions, glm::vec3* corner_normals);

//! The part of to_draw_data() that comes from the diagnosis, on arrays whose Wire set is done
//! (line_offsets[1]): drops the line sets after Wire and appends the boundary, non-manifold,
//! inconsistent and degenerate-side sets, empty Feature..StageChanged sets, and ORs the
//! degenerate / duplicate flags into corner_flags (counting ids out of range in skipped_ids).
void add_diagnosis_draw_data(DrawData& data, const engine::IndexedSoup& surface, const engine::StageReport* diagnosis);

//! How much of one DrawData another starts with: facets (corner positions, normals and flags
//! equal), vertices (positions equal) and line indices (both only Wire edges). All 0 if the
//! origins differ or either has other line sets.
struct PreviewKept
{
    std::size_t facets = 0, vertices = 0, lines = 0;
};
PreviewKept preview_kept(const DrawData& previous, const DrawData& next);

//! \brief Clusters the vertices of \p surface on a grid (cells chosen so that about
//! \p target_facets facets remain, 4..2048 cells along the longest side) and returns the coarse surface,
//! positions relative to \p origin. Empty for an empty surface. O(V log V + F log F); about
//! 1 s for 2 M facets on this VM, so it runs on a worker (add_lod()).
LodSurface cluster_lod(const engine::IndexedSoup& surface, const glm::dvec3& origin, std::size_t target_facets);

//! Sets data.lod = cluster_lod(surface, data.origin, lod_target_facets) when \p surface has more than
//! lod_min_facets facets (\p data was made from it).
void add_lod(DrawData& data, const engine::IndexedSoup& surface);

} // namespace app
