#pragma once
//! \file edits.h
//! \brief Hand edits on an IndexedSoup: plain, deterministic commands. GL-free.
//!
//! An Edit is data (what to do, by element ids of the surface it applies to), so the history
//! can replay it on a checkpoint (STYLE.md §2.5). apply_edit() checks everything before it
//! changes anything: a refused edit leaves the surface as it was.
//!
//! Id conventions, so replay is deterministic: vertices are never removed (a merged or
//! collapsed vertex stays, unreferenced); new vertices and new facets are appended; removed
//! facets are compacted out in order. `part` and `source_facet` follow the facets (a new facet
//! inherits them from the facet it was split from).
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/core/soup.h"
#include "engine/repair/diagnose.h"

namespace app {

//! An edit that does not apply to the surface (a facet id out of range, an edge that does not
//! exist...). what() is one line naming the edit and the reason.
class EditError : public std::runtime_error
{
public:
    using std::runtime_error::runtime_error;
};

struct Edit
{
    enum class Kind
    {
        DeleteFacets, //!< facets
        FlipFacets,   //!< facets: reverse their orientation
        MergeVertices, //!< v1 replaced by v0 everywhere (v0 keeps its position); facets left with a
                       //!< repeated vertex are removed
        CollapseEdge, //!< edge v0-v1 must exist: v0 moves to the midpoint, v1 merges into it, the
                      //!< facets on the edge are removed
        SwapEdge,     //!< edge v0-v1 shared by exactly two consistently oriented facets: replaced by
                      //!< the edge between the two opposite corners
        SplitEdge,    //!< a new vertex at the midpoint of v0-v1; every facet on the edge is split in two
        SplitFacet,   //!< facets[0]: a new vertex at its centroid, the facet becomes three
        MoveVertex,   //!< v0 moves to position (before = its old position, for revert)
        FillHole,     //!< loop: vertex ids in fill order (see boundary_loops()); filled by the
                      //!< engine's gap filler (unrefined: n - 2 facets), ear clipping if it gives none
    };
    Kind kind = Kind::DeleteFacets;
    std::vector<std::uint32_t> facets;
    std::uint32_t v0 = engine::invalid_id;
    std::uint32_t v1 = engine::invalid_id;
    engine::Vec3 position{0.0};
    engine::Vec3 before{0.0};
    std::vector<std::uint32_t> loop;
    //! Set by apply_edit() when there is something to say (a fill: which filler made it).
    std::string note;

    //! "delete 3 facets", "merge vertices 4 5"... for the history list.
    std::string label() const;
    //! True for count-preserving edits that revert_edit() undoes directly (move, flip).
    bool can_revert() const { return kind == Kind::MoveVertex || kind == Kind::FlipFacets; }
};

Edit delete_facets(std::vector<std::uint32_t> facets);
Edit flip_facets(std::vector<std::uint32_t> facets);
Edit merge_vertices(std::uint32_t keep, std::uint32_t merged);
Edit collapse_edge(std::uint32_t v0, std::uint32_t v1);
Edit swap_edge(std::uint32_t v0, std::uint32_t v1);
Edit split_edge(std::uint32_t v0, std::uint32_t v1);
Edit split_facet(std::uint32_t facet);
Edit move_vertex(std::uint32_t vertex, const engine::Vec3& position);
Edit fill_hole(std::vector<std::uint32_t> loop);

//! \brief Applies \p edit to \p surface in place (materializes part/source_facet first).
//! For MoveVertex, edit.before is set to the old position. \throw EditError, surface unchanged.
//! \return What the edit did, for engine::rediagnose(): the facets kept (old -> new id; a
//! delete, merge or collapse removes facets and keeps the others in order; the map is empty
//! when none was removed), the kept facets whose corners changed (flip, swap, the facets of a
//! merged vertex, the split facets; appended facets are implied) and the moved vertices (move,
//! the kept vertex of a collapse).
engine::SurfaceChange apply_edit(engine::IndexedSoup& surface, Edit& edit);

//! \brief Undoes a count-preserving edit (can_revert()) applied last. \pre edit.can_revert().
void revert_edit(engine::IndexedSoup& surface, const Edit& edit);

//! \brief The holes of \p surface: closed chains of boundary edges (edges used by one facet),
//! each as its vertex ids in *fill order* (the reverse of the facets' direction, so facets
//! made along it are oriented like their neighbours). Deterministic order: by the smallest
//! boundary edge (v0 < v1 order of the edge table) each loop starts from. Open chains (at
//! non-manifold vertices that do not close) are left out.
std::vector<std::vector<std::uint32_t>> boundary_loops(const engine::IndexedSoup& surface);
//! The same loops from \p diagnosis = engine::diagnose(\p surface) (its boundary_edge set):
//! one pass over the facets, no edge table; nothing at all for a closed surface.
std::vector<std::vector<std::uint32_t>> boundary_loops(const engine::IndexedSoup& surface,
                                                       const engine::Diagnosis& diagnosis);

} // namespace app
