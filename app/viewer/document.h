#pragma once
//! \file document.h
//! \brief What the viewer shows: the loaded model (immutable, shared) and a revision counter
//! the render cache compares against. GL-free.
//!
//! A Model is never modified after it is built (on the worker thread): a later edit or repair
//! stage produces a new Model and commits it, which bumps the revision. Undo/redo will keep
//! older Models as checkpoints (STYLE.md §2.5).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "engine/core/progress.h"
#include "engine/core/report.h"
#include "engine/core/soup.h"
#include "engine/features/detect_features.h"
#include "engine/repair/diagnose.h"
#include "viewer/draw_data.h"
#include "viewer/mesher.h"

namespace app {

struct Model
{
    std::string path;
    std::string format;                //!< TriangleSoup::format, e.g. "stl-binary"
    std::uint64_t source_facets = 0;   //!< facets/polygons in the file
    std::vector<std::string> warnings; //!< the reader's
    engine::IndexedSoup surface;       //!< after weld_vertices
    engine::StageReport weld_report;
    engine::Diagnosis diagnosis;       //!< of surface
    double load_seconds = 0.0;
    //! What made this model: "load", an edit's label, "stage weld"...
    std::string step = "load";
    //! Reports of the stage run that made this model ("read" and one per stage); empty otherwise.
    std::vector<engine::StageReport> stage_reports;
    double step_seconds = 0.0; //!< wall time of that step (stage run or edit, diagnosis included)
    //! The holes of surface (app::boundary_loops), in fill order; `fill-hole N` indexes these.
    std::vector<std::vector<std::uint32_t>> boundary_loops;
    //! Set on the model a mesher run made (quality, deviation); edits made after drop it.
    std::shared_ptr<const MeshInfo> mesh;
    //! The detected (and maybe hand-edited) features of surface, once the features step ran;
    //! the mesher then uses them. Dropped by edits of the surface (derive_model()).
    std::shared_ptr<const engine::Features> features;
    //! Why the mesher must not run on surface (engine::mesh_refusal(): the union's work bound
    //! passed a scrambled soup through), or empty. Set by a stage run that ran the union, kept
    //! by the steps after it (edits, features, diagnosis) until a stage run repeats the union.
    std::string mesh_refusal;
    //! True when the diagnosis was updated from the previous model's (derive_edited_model()).
    bool rediagnosed = false;

    //! The file name without its folder.
    std::string file_name() const;
    //! Approximate heap bytes (for the history's memory budget).
    std::size_t byte_size() const;
};

using ModelPtr = std::shared_ptr<const Model>;

//! \brief A model like \p base (path, format, warnings) holding \p surface, diagnosed and with
//! its boundary loops. GL-free and pure: runs on a worker for large surfaces.
//! \throw engine::Cancelled on a stop request.
std::shared_ptr<Model> derive_model(const Model& base, engine::IndexedSoup surface, std::string step,
                                     engine::Progress& progress);

//! \brief The model \p change made of \p base: like derive_model(), but the diagnosis is
//! engine::rediagnose() of base's (equal to a full one, in a fraction of the time on a large
//! surface) and the holes come from it. Falls back to the full diagnosis when the change
//! touches more than half the facets (then the full one is no slower) or base's diagnosis is
//! not of base's surface. \throw engine::Cancelled.
std::shared_ptr<Model> derive_edited_model(const Model& base, engine::IndexedSoup surface,
                                           const engine::SurfaceChange& change, std::string step,
                                           engine::Progress& progress);

class Document
{
public:
    const Model* model() const { return model_.get(); }
    const ModelPtr& share_model() const { return model_; }
    //! The draw arrays of model(), when the job that made it built them (off the UI thread);
    //! null = the render cache builds them.
    const std::shared_ptr<const DrawData>& draw_data() const { return draw_; }
    //! Changes every time the content changes (0 = never set).
    std::uint64_t revision() const { return revision_; }

    void set_model(ModelPtr model, std::shared_ptr<const DrawData> draw = nullptr);
    void clear();

private:
    ModelPtr model_;
    std::shared_ptr<const DrawData> draw_;
    std::uint64_t revision_ = 0;
};

} // namespace app
