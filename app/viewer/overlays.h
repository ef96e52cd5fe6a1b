#pragma once
//! \file overlays.h
//! \brief GL-free colourings and overlays on top of the draw arrays: colour by part / zone /
//! shell (one hash-palette colour per group id) and the stage overlay (what the stage that made
//! a model flagged and changed), drawn on the stage's output or, for the before/after toggle,
//! on its input where the ids mean the same there.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/vec3.hpp>

#include "engine/core/report.h"
#include "engine/core/soup.h"
#include "viewer/draw_data.h"
#include "viewer/view_options.h"

namespace app {

struct Model;

//! Group id per facet, numbered 0, 1, ... in the order of each group's first facet (so the
//! ids, and with them the colours, are the same every time for the same surface).
struct FacetGroups
{
    std::vector<std::uint32_t> facet_group;
    std::size_t count = 0;
};

//! \brief Groups of \p surface for \p mode: Part = IndexedSoup::part_of (renumbered in order of
//! first use), Zone = connected across edges used by exactly two facets that traverse them in
//! opposite directions, Shell = connected across any shared edge. Other modes: empty.
FacetGroups facet_groups(const engine::IndexedSoup& surface, ColorMode mode);

//! The zones of a surface for the diagnostics list (issue 6 §4: "zones with area").
struct ZoneList
{
    //! Kind "zone", facet ids, one item per zone, largest area first.
    engine::ElementSet set;
    std::vector<double> area; //!< of each item
};

//! \brief The zones of \p surface (facet_groups(surface, ColorMode::Zone)), as a facet set
//! ordered by decreasing area (ties: the zone of the lower first facet first).
ZoneList zone_list(const engine::IndexedSoup& surface);

//! A distinct, stable colour per group id: hue by the golden angle from a hash of the id,
//! saturation and value from two more bits of it, never close to the background.
glm::vec3 group_color(std::uint32_t id);

//! Which side of a stage run the overlay is drawn on.
enum class OverlaySide
{
    After,  //!< the stage's output: report ids refer to it (report.h)
    Before, //!< the stage's input: only the sets whose ids mean the same there
};

//! What add_stage_overlay() drew.
struct StageOverlayInfo
{
    std::string stage;          //!< the report drawn ("" = none)
    std::size_t sets_drawn = 0; //!< flagged + changed sets drawn
    std::size_t sets_skipped = 0; //!< sets left out: their ids do not refer to this side
    std::size_t flagged_edges = 0, changed_edges = 0;   //!< line pairs
    std::size_t flagged_facets = 0, changed_facets = 0; //!< tinted facets
    std::vector<std::string> skipped_kinds; //!< "changed hole_fill"...
};

//! The report of the repair stage that made \p model: the one named by its step ("stage gaps"),
//! for "run all" the last repair stage's; null for a load, an edit, diagnose, features, a mesh
//! (their sets are drawn in their own colours already).
const engine::StageReport* stage_report_of(const Model& model);

//! \brief True if the ids of \p set denote the same elements on \p before as on \p after (the
//! stage's output): vertex and edge ids exist in both at the same position, facet ids exist in
//! both with the same corners.
bool ids_match(const engine::ElementSet& set, const engine::IndexedSoup& before, const engine::IndexedSoup& after);

//! \brief Adds the stage overlay of \p report to \p data, the draw arrays of \p surface:
//! flagged sets as EdgeKind::StageFlagged + facet_stage_flagged, changed sets as StageChanged +
//! facet_stage_changed. Edge sets become lines, vertex sets with items (loops, clusters) the
//! polyline through each item (closed for 3+ vertices), facet sets tints plus their sides.
//! Vertex sets without items and part sets are not drawn (counted as skipped).
//! With side == Before, \p surface is the stage's input and \p after its output: sets whose
//! ids fail ids_match() are skipped. \pre data was built from \p surface.
StageOverlayInfo add_stage_overlay(DrawData& data, const engine::IndexedSoup& surface,
                                   const engine::StageReport& report, OverlaySide side,
                                   const engine::IndexedSoup* after = nullptr);

} // namespace app
