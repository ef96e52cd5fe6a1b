#pragma once
//! \file draw_update.h
//! \brief The draw arrays of an edited surface made from those of the surface before the edit
//! and the edit's engine::SurfaceChange, instead of from scratch (issue 6 §1, §5: on 2 M facets
//! the full build was most of an edit's time). GL-free; runs on the edit's worker.
#include <cstddef>
#include <memory>

#include "engine/repair/diagnose.h"
#include "viewer/document.h"
#include "viewer/draw_data.h"

namespace app {

//! Changes touching more than this share of the facets (removed + changed + appended) are built
//! whole: the update would copy nearly everything anyway.
inline constexpr double draw_update_max_fraction = 0.25;
//! A kept coarse stand-in is clustered again once edits have touched this share of the facets.
inline constexpr double lod_stale_fraction = 1.0 / 64.0;

//! \brief New, empty draw arrays whose big buffers go to a spare slot when the last reference
//! drops (instead of back to the kernel), for the next update_draw_data() to fill: on 2 M facets
//! the kernel zeroing ~300 MB of fresh huge pages was 85 % of an edit's draw-array CPU time in
//! the viewer (session 8). One set of buffers is kept at most (memory-bounded); thread-safe.
std::shared_ptr<DrawData> make_recycled_draw_data();
//! Frees the spare buffers (a new model is loaded; tests).
void release_spare_draw_buffers();
//! Bytes held in the spare slot.
std::size_t spare_draw_buffer_bytes();

//! \brief The arrays of \p after, made from \p base = the arrays of \p before (to_draw_data()
//! with before's diagnosis, add_model_draw_data(), maybe add_lod()), where \p change took
//! before's surface to after's. Equal field by field to
//! `to_draw_data(after.surface, &after.diagnosis.report, &base->origin)` +
//! `add_model_draw_data(..., after)`: the origin stays base's, so the picture does not move and
//! the unchanged facets keep their floats. Facets are copied from base (kept ones under their new
//! id); changed and appended facets and the facets of moved vertices are made again; the
//! wireframe is copied per facet except for the facets using an edge of a changed or removed
//! facet, whose owned edges are found again from the incidence of those edges' vertices. The line
//! sets of the diagnosis and the model are rebuilt (small). The stand-in (lod) is base's (its
//! source facets remapped when facets were removed) until the edits since it was made pass
//! lod_stale_fraction, then add_lod() again; it is not part of the equality.
//! The result's `delta` says what differs from base (for the GPU copy).
//! \return null when it does not apply (then build whole): base does not fit before (counts),
//! base has colour maps (a mesher result), or the change touches more than
//! draw_update_max_fraction of the facets.
//! \throw engine::InvalidInput if \p change does not fit the two surfaces.
std::shared_ptr<DrawData> update_draw_data(const std::shared_ptr<const DrawData>& base, const Model& before,
                                           const Model& after, const engine::SurfaceChange& change);

//! \brief Which facet of a surface "before" each facet of a surface "after" is, in any order
//! (an engine::SurfaceChange only appends and keeps the order, so it cannot say what an undo
//! does: an undone delete puts facets back between the others). Used for undo/redo, which move
//! the document between two models whose arrays differ by a few edits (issue 6 §5).
struct FacetMatch
{
    //! Per facet of after: its facet in before (same or changed corners), or engine::invalid_id
    //! for a facet made anew. Injective. Facets of before not listed are removed.
    std::vector<std::uint32_t> old_of_new;
    //! Facets of after (sorted, unique) that have an old facet but other corners.
    std::vector<std::uint32_t> changed;
    //! Vertices below both surfaces' vertex counts whose position may differ (sorted, unique).
    std::vector<std::uint32_t> moved_vertices;
    std::size_t facets_before = 0, facets_after = 0;
    std::size_t vertices_before = 0, vertices_after = 0;
};

//! The match of \p change, which took a surface of \p facets_before facets and \p vertices_before
//! vertices to one of \p facets_after / \p vertices_after. \throw engine::InvalidInput if it does not fit.
FacetMatch match_of_change(const engine::SurfaceChange& change, std::size_t facets_before, std::size_t facets_after,
                           std::size_t vertices_before, std::size_t vertices_after);
//! \p first (A to B) then \p second (B to C): A to C.
FacetMatch compose_matches(const FacetMatch& first, const FacetMatch& second);
//! B to A from A to B (undo).
FacetMatch invert_match(const FacetMatch& match);

//! update_draw_data() for any match of \p before's facets to \p after's (undo/redo): equal field
//! by field to the full build of \p after on base's origin. Null when it does not apply (as
//! above: base does not fit, colour maps, more than draw_update_max_fraction of the facets made
//! again or removed). \throw engine::InvalidInput if \p match does not fit the two surfaces.
std::shared_ptr<DrawData> update_draw_data(const std::shared_ptr<const DrawData>& base, const Model& before,
                                           const Model& after, const FacetMatch& match);

} // namespace app
