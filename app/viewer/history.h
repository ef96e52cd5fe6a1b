#pragma once
//! \file history.h
//! \brief Undo/redo of the document: checkpoint snapshots plus replayable edits, bounded by a
//! byte budget (STYLE.md §2.5). GL-free.
//!
//! Entry 0 is the load; every later entry is an edit or a stage run, with the Model it produced.
//! Stage runs and loads always keep their Model (a checkpoint). An edit keeps its Model while
//! it is the current entry or the newest of the redo tail, and every `checkpoint_interval`-th
//! edit keeps it for good; the other edit entries only keep the Edit, and are rebuilt by
//! replaying the edits since the previous checkpoint (plan() + rebuild(), on a worker when the
//! model is large). When the snapshots exceed the budget the oldest checkpoints go, and with
//! them the entries that can no longer be rebuilt (the front of the history).
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "engine/core/progress.h"
#include "viewer/document.h"
#include "viewer/edits.h"

namespace app {

class History
{
public:
    struct Entry
    {
        std::string label;
        std::optional<Edit> edit; //!< set for an edit, empty for a load or a stage run
        ModelPtr snapshot;        //!< null when the entry must be rebuilt by replay
    };

    //! What rebuilding one entry takes: a checkpoint and the edits after it, in order.
    struct Plan
    {
        std::size_t target = 0;
        ModelPtr base;
        std::vector<Edit> edits;
        std::string label; //!< of the target entry
    };

    static constexpr std::size_t default_budget = std::size_t{768} << 20; // 768 MiB

    explicit History(std::size_t byte_budget = default_budget, std::size_t checkpoint_interval = 8);

    //! A fresh load: the history holds only it.
    void reset(ModelPtr loaded);
    void clear();
    //! Records an edit applied to the current entry's model, with its result; drops the redo tail.
    void push_edit(Edit edit, ModelPtr result);
    //! Records a stage run (a checkpoint); drops the redo tail.
    void push_checkpoint(std::string label, ModelPtr result);

    bool empty() const { return entries_.empty(); }
    std::size_t size() const { return entries_.size(); }
    std::size_t current() const { return current_; }
    const Entry& entry(std::size_t i) const { return entries_[i]; }
    bool can_undo() const { return !entries_.empty() && current_ > 0; }
    bool can_redo() const { return current_ + 1 < entries_.size(); }

    //! \brief How to get entry \p index: plan.base alone when it has a snapshot, else the nearest
    //! earlier checkpoint plus the edits up to \p index. \pre index < size().
    Plan plan(std::size_t index) const;
    //! \brief Replays a plan (pure; worker-safe). \throw EditError, engine::Cancelled.
    static ModelPtr rebuild(const Plan& plan, engine::Progress& progress);
    //! Makes \p index the current entry, showing \p model (the result of rebuild(plan(index))).
    void move_to(std::size_t index, ModelPtr model);

    //! Bytes held by the snapshots (each Model counted once).
    std::size_t bytes() const;
    std::size_t byte_budget() const { return budget_; }
    std::size_t snapshot_count() const;
    //! Entries dropped from the front so far (to keep within the budget).
    std::size_t evicted() const { return evicted_; }

private:
    void push(Entry entry);
    void thin();
    void enforce_budget();
    bool keeps_for_good(std::size_t index) const;

    std::vector<Entry> entries_;
    std::size_t current_ = 0;
    std::size_t budget_;
    std::size_t interval_;
    std::size_t evicted_ = 0;
};

} // namespace app
