#include "viewer/history.h"

#include <algorithm>
#include <set>

namespace app {

History::History(std::size_t byte_budget, std::size_t checkpoint_interval)
    : budget_(byte_budget), interval_(std::max<std::size_t>(checkpoint_interval, 1))
{
}

void History::reset(ModelPtr loaded)
{
    entries_.clear();
    current_ = 0;
    evicted_ = 0;
    entries_.push_back({"load", std::nullopt, std::move(loaded)});
}

void History::clear()
{
    entries_.clear();
    current_ = 0;
}

void History::push_edit(Edit edit, ModelPtr result)
{
    std::string label = edit.label();
    push({std::move(label), std::move(edit), std::move(result)});
}

void History::push_checkpoint(std::string label, ModelPtr result)
{
    push({std::move(label), std::nullopt, std::move(result)});
}

void History::push(Entry entry)
{
    if (!entries_.empty())
        entries_.erase(entries_.begin() + static_cast<std::ptrdiff_t>(current_ + 1), entries_.end());
    entries_.push_back(std::move(entry));
    current_ = entries_.size() - 1;
    thin();
    enforce_budget();
}

bool History::keeps_for_good(std::size_t index) const
{
    const Entry& e = entries_[index];
    if (!e.edit)
        return true; // load or stage: a checkpoint
    // Every interval-th edit since the previous non-edit entry.
    std::size_t run = 0;
    for (std::size_t i = index; i > 0 && entries_[i].edit; --i)
        ++run;
    return run % interval_ == 0;
}

void History::thin()
{
    // Only the current entry and the newest entry (the end of the redo tail) keep their Model
    // besides the checkpoints; undo into the middle replays.
    for (std::size_t i = 0; i < entries_.size(); ++i)
        if (i != current_ && i + 1 != entries_.size() && entries_[i].snapshot && !keeps_for_good(i))
            entries_[i].snapshot.reset();
}

void History::enforce_budget()
{
    while (bytes() > budget_)
    {
        // The oldest snapshot that is not the current one goes, with the entries before the
        // next snapshot (nothing could rebuild them any more).
        std::size_t first = entries_.size();
        for (std::size_t i = 0; i < entries_.size(); ++i)
            if (entries_[i].snapshot && i != current_)
            {
                first = i;
                break;
            }
        if (first == entries_.size() || first > current_)
            return; // only the current entry (and its redo tail) left: nothing more to give
        std::size_t next = first + 1;
        while (next < entries_.size() && !entries_[next].snapshot)
            ++next;
        if (next > current_)
            return; // would drop the current entry
        entries_.erase(entries_.begin(), entries_.begin() + static_cast<std::ptrdiff_t>(next));
        current_ -= next;
        evicted_ += next;
    }
}

History::Plan History::plan(std::size_t index) const
{
    Plan p;
    p.target = index;
    p.label = entries_[index].label;
    std::size_t base = index;
    while (!entries_[base].snapshot && base > 0)
        --base;
    p.base = entries_[base].snapshot;
    for (std::size_t i = base + 1; i <= index; ++i)
        p.edits.push_back(*entries_[i].edit); // entries without a snapshot are always edits
    return p;
}

ModelPtr History::rebuild(const Plan& plan, engine::Progress& progress)
{
    if (plan.edits.empty())
        return plan.base;
    // The edits' changes composed into one, so the replay is re-diagnosed once from the
    // checkpoint's diagnosis.
    engine::IndexedSoup surface = plan.base->surface;
    engine::SurfaceChange change;
    for (Edit edit : plan.edits)
    {
        progress.throw_if_stopped();
        const std::size_t facets = surface.facet_count();
        const engine::SurfaceChange step = apply_edit(surface, edit);
        change = engine::compose_changes(change, step, plan.base->surface.facet_count(), facets);
    }
    return derive_edited_model(*plan.base, std::move(surface), change, plan.label, progress);
}

void History::move_to(std::size_t index, ModelPtr model)
{
    current_ = index;
    entries_[index].snapshot = std::move(model);
    thin();
    enforce_budget();
}

std::size_t History::bytes() const
{
    std::set<const Model*> seen;
    std::size_t total = 0;
    for (const auto& e : entries_)
        if (e.snapshot && seen.insert(e.snapshot.get()).second)
            total += e.snapshot->byte_size();
    return total;
}

std::size_t History::snapshot_count() const
{
    return static_cast<std::size_t>(
        std::count_if(entries_.begin(), entries_.end(), [](const Entry& e) { return e.snapshot != nullptr; }));
}

} // namespace app
