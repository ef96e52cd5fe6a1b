#include <catch2/catch.hpp>

#include <thread>

#include "engine/core/progress.h"

using namespace engine;

TEST_CASE("AtomicProgress: phases, fractions and a stop from another thread", "[core][progress]")
{
    AtomicProgress p;
    CHECK(p.fraction() == -1.0f);
    p.begin_phase("read", 4);
    p.advance(1);
    CHECK(p.fraction() == Approx(0.25));
    CHECK(p.phase_name() == "read");
    const auto index = p.phase_index();
    p.begin_phase("weld", 0);
    CHECK(p.phase_index() == index + 1);
    CHECK(p.done() == 0);
    CHECK_NOTHROW(p.throw_if_stopped());
    std::thread t([&] { p.request_stop(); });
    t.join();
    CHECK(p.stop_requested());
    CHECK_THROWS_AS(p.throw_if_stopped(), Cancelled);
    CHECK_FALSE(no_progress().stop_requested());
}
