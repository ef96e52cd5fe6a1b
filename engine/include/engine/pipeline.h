#pragma once
//! \file pipeline.h
//! \brief The repair pipeline as the CLI and the viewer run it: stages in order, each yielding
//! its output surface and its StageReport. Later stages are appended here as they land.
#include <string>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"
#include "engine/repair/aspect.h"
#include "engine/repair/diagnose.h"
#include "engine/repair/gaps.h"
#include "engine/repair/orient.h"
#include "engine/repair/overlap.h"
#include "engine/repair/separate.h"
#include "engine/repair/sticking.h"
#include "engine/repair/intersections.h"
#include "engine/repair/weld.h"

namespace engine {

//! The stages `repair --until` accepts, in pipeline order (only the ones this build implements):
//! weld, aspect, sticking, overlap, gaps, orient.
const std::vector<std::string>& repair_stage_names();

struct RepairOptions
{
    WeldOptions weld;
    AspectOptions aspect;     //!< §4.1.1
    StickingOptions sticking; //!< §4.1.2
    OverlapOptions overlap;   //!< §4.2.1
    GapOptions gaps;          //!< §4.2.2
    OrientOptions orient;     //!< §4.2.3
    IntersectionOptions intersections;
    //! Solids touching along an edge moved a hair apart, as the last step of "intersections"
    //! (its report gets the counts); to_float follows intersections.round_inputs_to_float.
    SeparateOptions separate;
    //! Last stage to run (one of repair_stage_names()); empty = all.
    std::string until;
};

struct RepairRun
{
    IndexedSoup surface;              //!< output of the last stage run
    std::vector<StageReport> reports; //!< "read" first, then one per stage run
};

//! What the reader found, as a report: counts (source_facets, triangles, points, parts,
//! polygons_triangulated, normal_flips, normals_zero) and the reader's warnings.
StageReport read_report(const TriangleSoup& raw);

//! \brief Runs the repair stages on \p raw up to options.until.
//! \throw InvalidInput for an unknown stage name; whatever the stages throw (Cancelled...).
RepairRun run_repair(const TriangleSoup& raw, const RepairOptions& options = {},
                     Progress& progress = no_progress());

//! \brief Why a repaired surface must not go on to the mesher, or "" if it may: the union's work
//! bound passed a scrambled soup through unchanged (a report with count pair_bound_exceeded;
//! IntersectionOptions::max_pairs_per_facet). Its facets cross hundreds of others each and the
//! fronts would run over each other for minutes. The text is the union's warning followed by
//! "; not meshed". The CLI's `mesh` and the viewer's mesher both ask this. Pure.
std::string mesh_refusal(const std::vector<StageReport>& reports);

//! How an output file stores a surface, for diagnose_written().
struct WrittenForm
{
    //! The file holds float32 coordinates (STL): each is rounded to the nearest float first.
    bool float32 = false;
    //! Count the self-intersecting facet pairs (exact, a box tree over every facet).
    bool self_intersections = true;
};

//! \brief The diagnosis of \p surface as its file holds it and as a checker that joins vertices
//! by their exact coordinates reads it (../shared/tools/meshstats.py): coordinates rounded as
//! \p form says, vertices with bit-equal coordinates (-0 = +0) joined, then diagnose() on that,
//! plus the self-intersecting pairs (Diagnosis::self_intersecting_pairs, flagged as
//! "self_intersecting_pair": items of two facet ids). Facet ids are those of \p surface; a
//! vertex id in an edge set is the lowest-numbered vertex of \p surface at that position. So an
//! edge two vertices of one position make non-manifold, or a facet degenerate only in float32,
//! counts here although diagnose(\p surface) does not see it. Pure.
//! Cost: a hash of the vertices, diagnose(), and (with self_intersections) the exact pair test.
//! \throw InvalidInput as diagnose(). \throw Cancelled.
Diagnosis diagnose_written(const IndexedSoup& surface, const WrittenForm& form = {},
                           Progress& progress = no_progress());

} // namespace engine
