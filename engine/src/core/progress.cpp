#include "engine/core/progress.h"

namespace engine {

namespace {
class NoProgress final : public Progress
{
public:
    void begin_phase(std::string_view, std::uint64_t) override {}
    void advance(std::uint64_t) override {}
    bool stop_requested() const noexcept override { return false; }
};
} // namespace

Progress& no_progress()
{
    // Stateless, so one shared instance is safe from every thread.
    static NoProgress instance;
    return instance;
}

void AtomicProgress::begin_phase(std::string_view name, std::uint64_t total_steps)
{
    {
        std::lock_guard lock(name_mutex_);
        name_.assign(name);
    }
    done_.store(0, std::memory_order_relaxed);
    total_.store(total_steps, std::memory_order_relaxed);
    phase_index_.fetch_add(1, std::memory_order_relaxed);
}

void AtomicProgress::advance(std::uint64_t steps)
{
    done_.fetch_add(steps, std::memory_order_relaxed);
}

float AtomicProgress::fraction() const noexcept
{
    const auto total = total_.load(std::memory_order_relaxed);
    if (total == 0)
        return -1.0f;
    const auto done = done_.load(std::memory_order_relaxed);
    return done >= total ? 1.0f : static_cast<float>(static_cast<double>(done) / static_cast<double>(total));
}

std::string AtomicProgress::phase_name() const
{
    std::lock_guard lock(name_mutex_);
    return name_;
}

} // namespace engine
