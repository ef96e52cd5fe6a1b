#pragma once
//! \file selection.h
//! \brief What the user picked: facet ids (plus one vertex or edge) of one document revision,
//! and the GL-free helpers behind picking: growing a selection, nearest corner/edge of a
//! picked facet, the bounds of a diagnostics item. The ID-buffer read is in render/picker.*.
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "engine/core/report.h"
#include "engine/core/soup.h"

namespace app {

struct Selection
{
    std::vector<std::uint32_t> facets; //!< sorted, unique
    std::optional<std::uint32_t> vertex;
    std::optional<std::pair<std::uint32_t, std::uint32_t>> edge;
    //! Highlighted report elements (a clicked diagnostics item): edges as vertex pairs, vertices.
    std::vector<std::uint32_t> edge_pairs;
    std::vector<std::uint32_t> vertices;
    std::uint64_t revision = 0; //!< the document revision the ids refer to
    std::uint64_t change = 0;   //!< bumped on every change (the render cache compares it)

    bool empty() const { return facets.empty() && edge_pairs.empty() && vertices.empty() && !vertex && !edge; }
    void clear();
    //! Replaces (add = false) or extends the facet set.
    void set_facets(std::vector<std::uint32_t> ids, bool add);
};

//! Facets reachable from \p seeds across manifold edges (edges with exactly two facets).
std::vector<std::uint32_t> grow_by_zone(const engine::IndexedSoup& surface,
                                        const std::vector<std::uint32_t>& seeds);
//! Same, but only across edges where the facet normals differ by at most \p max_degrees.
std::vector<std::uint32_t> grow_by_angle(const engine::IndexedSoup& surface,
                                         const std::vector<std::uint32_t>& seeds, double max_degrees);

//! The corner of \p facet nearest to \p point (model coordinates).
std::uint32_t nearest_corner(const engine::IndexedSoup& surface, std::uint32_t facet, const engine::Vec3& point);
//! The side of \p facet nearest to \p point, as (v0, v1) in the facet's direction.
std::pair<std::uint32_t, std::uint32_t> nearest_edge(const engine::IndexedSoup& surface, std::uint32_t facet,
                                                     const engine::Vec3& point);

//! \brief Shows item \p item of \p set: replaces \p selection by it (facets selected, edges and
//! vertices highlighted) and returns its bounds for the camera (empty if out of range).
engine::Box3 highlight_item(const engine::IndexedSoup& surface, const engine::ElementSet& set, std::size_t item,
                            Selection& selection);
//! A boundary loop as an edge set with one item (for highlight_item()).
engine::ElementSet loop_as_set(const std::vector<std::uint32_t>& loop);
//! The flagged or changed set of that kind in \p reports (the first found), or nullptr.
const engine::ElementSet* find_set(const std::vector<const engine::StageReport*>& reports, const std::string& kind);

//! Bounding box of item \p item of \p set (facet, edge or vertex ids); empty if out of range.
engine::Box3 item_bounds(const engine::IndexedSoup& surface, const engine::ElementSet& set, std::size_t item);
//! The ids of item \p item (one id, one pair, or the offsets range).
std::vector<std::uint32_t> item_ids(const engine::ElementSet& set, std::size_t item);

} // namespace app
