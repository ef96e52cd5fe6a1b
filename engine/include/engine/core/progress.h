#pragma once
//! \file progress.h
//! \brief Progress reporting and cooperative cancellation for long stages (any thread).
#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <string_view>

#include "engine/core/error.h"

namespace engine {

//! What a stage calls while it works. Implementations must be callable from a worker thread.
class Progress
{
public:
    virtual ~Progress() = default;
    //! Starts a named phase of \p total_steps steps (0 = unknown length).
    virtual void begin_phase(std::string_view name, std::uint64_t total_steps) = 0;
    //! Advances the current phase.
    virtual void advance(std::uint64_t steps = 1) = 0;
    //! True once a stop was requested; the stage should return or throw Cancelled soon.
    virtual bool stop_requested() const noexcept = 0;
    //! Throws Cancelled if a stop was requested. Call only where giving up leaves inputs intact.
    void throw_if_stopped() const
    {
        if (stop_requested())
            throw Cancelled();
    }
};

//! A Progress that ignores everything and never stops.
Progress& no_progress();

//! Thread-safe Progress: a worker writes, any thread reads (the viewer's bar, the CLI).
class AtomicProgress final : public Progress
{
public:
    void begin_phase(std::string_view name, std::uint64_t total_steps) override;
    void advance(std::uint64_t steps = 1) override;
    bool stop_requested() const noexcept override { return stop_.load(std::memory_order_relaxed); }

    void request_stop() noexcept { stop_.store(true, std::memory_order_relaxed); }
    //! Fraction of the current phase done in [0,1], or -1 when its length is unknown.
    float fraction() const noexcept;
    std::uint64_t done() const noexcept { return done_.load(std::memory_order_relaxed); }
    std::string phase_name() const;
    //! Incremented at each begin_phase(), so a reader can tell phases apart.
    std::uint64_t phase_index() const noexcept { return phase_index_.load(std::memory_order_relaxed); }

private:
    std::atomic<bool> stop_{false};
    std::atomic<std::uint64_t> total_{0}, done_{0}, phase_index_{0};
    mutable std::mutex name_mutex_;
    std::string name_;
};

} // namespace engine
