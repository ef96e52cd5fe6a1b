#pragma once
//! \file session.h
//! \brief The document with its history, its selection and the one background job that changes
//! it (an edit, an undo/redo replay, a stage run or an export). GL-free, so the whole edit /
//! undo / stage logic is tested headlessly; the viewer and the script runner only call it.
//!
//! Operations on models up to `sync_limit` facets run at once on the calling thread (they take
//! milliseconds); larger ones run on a Job and land in poll(). While a job runs, every other
//! operation is refused ("busy").
#include <cstddef>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "engine/io/write.h"
#include "viewer/document.h"
#include "viewer/edits.h"
#include "viewer/history.h"
#include "viewer/job.h"
#include "viewer/mesher.h"
#include "viewer/selection.h"

namespace app {

struct WorkResult
{
    ModelPtr model;           //!< null for an export
    std::optional<Edit> edit; //!< the edit as applied (MoveVertex gets its `before`)
    std::string message;      //!< status line ("exported x.stl")
    //! The draw arrays of model, built by the job (so a large model's never block a frame).
    std::shared_ptr<const DrawData> draw;
};

//! Fills result.draw from result.model (call at the end of a job's work).
void add_draw_data(WorkResult& result);
//! Fills result.draw for result.model, made by \p change from \p before whose arrays are
//! \p before_draw: updated in place of those (update_draw_data()) when it applies, else whole.
void add_edited_draw_data(WorkResult& result, const Model& before, const std::shared_ptr<const DrawData>& before_draw,
                          const engine::SurfaceChange& change);

//! Fills result.draw for result.model, an undo (\p forward false) or redo of \p edits away from
//! \p before whose arrays are \p before_draw: updated from those (the edits replayed from the
//! earlier of the two surfaces give the facet match) when it applies, else built whole.
void add_restored_draw_data(WorkResult& result, const Model& before, const std::shared_ptr<const DrawData>& before_draw,
                            const std::vector<Edit>& edits, bool forward);

class Session
{
public:
    explicit Session(std::size_t history_budget = History::default_budget);
    ~Session();
    Session(const Session&) = delete;
    Session& operator=(const Session&) = delete;

    const Document& document() const { return document_; }
    const History& history() const { return history_; }
    Selection& selection() { return selection_; }
    const Selection& selection() const { return selection_; }
    const Model* model() const { return document_.model(); }

    //! A freshly loaded model: the history restarts from it, the selection is cleared.
    void loaded(ModelPtr model, std::shared_ptr<const DrawData> draw = nullptr);
    void close();

    //! Every operation returns "" when it was done or started, else a one-line reason.
    std::string edit(Edit edit);
    std::string undo();
    std::string redo();
    //! Shows history entry \p index (replaying edits when it has no snapshot).
    std::string go_to(std::size_t index);
    //! Runs one of stage_names() on the current surface; "" runs the whole pipeline.
    std::string run_stage(const std::string& name);
    //! Goes back to the input of the last stage run (an undo to before it).
    std::string step_back();
    //! Redoes the next stage run if it is next in the redo tail, else runs the next stage.
    std::string step_forward();
    //! Meshes the current surface with the engine's advancing-front mesher, always on a Job (any
    //! size): the result (a checkpoint "mesh") carries its MeshInfo (quality, deviation per
    //! vertex to this surface). While it runs, mesh_live() has the growing mesh.
    std::string mesh(const MesherSettings& settings);
    //! Detects the features of the current surface (a checkpoint "features": same surface,
    //! Model::features set, its report in stage_reports). mesh() then uses them.
    std::string detect_features(double feature_angle_degrees,
                                double wide_crease_width = MesherSettings{}.wide_crease_width);
    //! Applies a hand edit of the features (engine::edit_features) as a checkpoint, so undo
    //! goes back to the features before it. Needs detect_features() first.
    std::string edit_features(const engine::FeatureEdit& edit, std::string label);

    //! The running mesh's shared state, or null when no mesh runs.
    const std::shared_ptr<MeshLive>& mesh_live() const { return mesh_live_; }
    //! Lets a mesh held at MesherSettings::pause_at go on.
    void resume();

    //! Writes the current surface; refuses the input file unless \p force.
    std::string export_model(const std::string& path, engine::WriteFormat format, bool force);
    //! Writes the current model's reports (stage reports, then the diagnosis) as JSON.
    std::string export_report(const std::string& path) const;
    //! True if \p path is the file the model was loaded from.
    bool is_input_file(const std::string& path) const;

    bool busy() const { return job_ != nullptr; }
    const Job<WorkResult>* job() const { return job_.get(); }
    const std::string& job_label() const { return job_label_; }
    void cancel();
    //! Collects a finished job. Returns its failure message, or "" (nothing finished, or ok).
    std::string poll();
    //! Blocks until the running job (if any) ends, then polls (tests, scripts).
    std::string wait();

    //! The stage list: repair_stage_names() and "diagnose".
    static std::vector<std::string> stage_names();
    //! \brief The input of the step that made the current model when that step is a stage run (a
    //! checkpoint: a stage, "run all", features, mesh): the history entry before the current one,
    //! or the model the last stage run started from. Null for a load or an edit, or when the entry
    //! before has no snapshot (a thinned edit entry; not replayed here).
    ModelPtr stage_input() const;
    //! Index in stage_names() of the stage that made the current model, or -1.
    int current_stage() const;
    //! Facets up to which operations run on the calling thread.
    std::size_t sync_limit = 200'000;
    //! Edits update the document's draw arrays from the previous ones (update_draw_data()); off:
    //! they are built whole (--whole-arrays).
    bool update_draw_arrays = true;
    //! The last status line (what was done last).
    std::string status;
    //! The note of the last edit done (Edit::note, e.g. which filler filled a hole), else "".
    std::string last_note;

private:
    struct Pending
    {
        enum class Kind
        {
            Edit,
            Stage,
            Restore,
            Export,
        };
        Kind kind = Kind::Edit;
        std::string label;
        std::size_t index = 0; //!< Restore: the history entry
    };
    using Work = std::function<WorkResult(engine::Progress&)>;
    std::string start(Work work, Pending pending, bool always_job = false);
    void finish(WorkResult result, const Pending& pending);

    Document document_;
    History history_;
    Selection selection_;
    std::unique_ptr<Job<WorkResult>> job_;
    Pending pending_;
    std::string job_label_;
    std::shared_ptr<MeshLive> mesh_live_;
    //! The last stage run's input and output (stage_input() when the history entry before the
    //! output has no snapshot of its own).
    ModelPtr last_stage_input_, last_stage_output_;
};

} // namespace app
