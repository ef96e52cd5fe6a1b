#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>

#include "engine/core/error.h"
#include "viewer/job.h"

namespace {

template <class T>
void wait_ready(const app::Job<T>& job)
{
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!job.is_ready() && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    REQUIRE(job.is_ready());
}

} // namespace

TEST_CASE("Job: the result comes back through take(), progress is visible", "[app][job]")
{
    app::Job<int> job([](engine::Progress& p) {
        p.begin_phase("counting", 10);
        p.advance(10);
        return 42;
    });
    wait_ready(job);
    CHECK(job.progress().phase_name() == "counting");
    CHECK(job.progress().fraction() == Approx(1.0f));
    CHECK(job.take() == 42);
}

TEST_CASE("Job: the work's exception is rethrown by take()", "[app][job]")
{
    app::Job<int> job([](engine::Progress&) -> int { throw engine::IoError("x.stl: truncated"); });
    wait_ready(job);
    CHECK_THROWS_AS(job.take(), engine::IoError);
}

TEST_CASE("Job: request_stop() ends the work with Cancelled", "[app][job]")
{
    std::atomic<bool> started{false};
    app::Job<int> job([&](engine::Progress& p) {
        started = true;
        while (true)
        {
            p.throw_if_stopped();
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
        return 0;
    });
    while (!started)
        std::this_thread::yield();
    CHECK_FALSE(job.is_ready());
    job.request_stop();
    wait_ready(job);
    CHECK_THROWS_AS(job.take(), engine::Cancelled);
}

TEST_CASE("Job: destroying a running job stops and joins it", "[app][job]")
{
    std::atomic<bool> finished{false};
    {
        app::Job<int> job([&](engine::Progress& p) {
            while (!p.stop_requested())
                std::this_thread::sleep_for(std::chrono::milliseconds(1));
            finished = true;
            return 1;
        });
    }
    CHECK(finished);
}
