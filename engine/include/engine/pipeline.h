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

} // namespace engine
