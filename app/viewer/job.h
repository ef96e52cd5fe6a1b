#pragma once
//! \file job.h
//! \brief A background job: one engine computation on a std::jthread, with an AtomicProgress
//! the UI polls and a future that hands back the result or rethrows the job's exception.
//! The work function must not touch GL, GLFW or ImGui (STYLE.md §3.9).
#include <chrono>
#include <functional>
#include <future>
#include <thread>

#if defined(__linux__)
#include <sys/resource.h>
#include <unistd.h>
#endif
#include <utility>

#include "engine/core/progress.h"

namespace app {

//! Makes the calling thread yield to the UI thread: on Linux a thread has its own nice value,
//! so a worker at +5 leaves the UI thread the core it needs for a frame when the mesher and
//! other programs share two cores (issue 6 §6). Does nothing elsewhere or when refused.
inline void lower_thread_priority()
{
#if defined(__linux__)
    setpriority(PRIO_PROCESS, static_cast<id_t>(gettid()), 5);
#endif
}

template <class T>
class Job
{
public:
    using Work = std::function<T(engine::Progress&)>;

    explicit Job(Work work)
        : task_(std::move(work)), future_(task_.get_future()), thread_([this] {
              lower_thread_priority();
              task_(progress_);
          })
    {
    }
    //! Asks the work to stop and waits for it (the engine stops at its next check).
    ~Job() { progress_.request_stop(); }

    Job(const Job&) = delete;
    Job& operator=(const Job&) = delete;

    const engine::AtomicProgress& progress() const { return progress_; }
    void request_stop() { progress_.request_stop(); }
    bool stop_requested() const { return progress_.stop_requested(); }
    bool is_ready() const
    {
        return future_.wait_for(std::chrono::seconds(0)) == std::future_status::ready;
    }
    //! The result; rethrows what the work threw (engine::Cancelled included). Call once, when ready.
    T take() { return future_.get(); }

private:
    // Declaration order matters: the thread is joined (destroyed) first, while the progress and
    // the task it uses still exist.
    engine::AtomicProgress progress_;
    std::packaged_task<T(engine::Progress&)> task_;
    std::future<T> future_;
    std::jthread thread_;
};

} // namespace app
