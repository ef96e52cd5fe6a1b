#include <catch2/catch.hpp>

#include "viewer/frame_stats.h"

TEST_CASE("FrameStats: mean, max and the nearest-rank p95", "[app][frames]")
{
    app::FrameStats stats;
    CHECK(stats.frames() == 0);
    CHECK(stats.mean_ms() == 0.0);
    CHECK(stats.p95_ms() == 0.0);
    // 1..100 ms in a shuffled order: p95 = 95, p50 = 50, max 100, mean 50.5.
    for (int i = 0; i < 100; ++i)
        stats.add(static_cast<double>((i * 37) % 100 + 1));
    CHECK(stats.frames() == 100);
    CHECK(stats.max_ms() == 100.0);
    CHECK(stats.mean_ms() == Approx(50.5));
    CHECK(stats.p95_ms() == 95.0);
    CHECK(stats.percentile_ms(50.0) == 50.0);
    CHECK(stats.percentile_ms(100.0) == 100.0);
    CHECK(stats.percentile_ms(0.0) == 1.0);
    CHECK(stats.count_over(50.0) == 50);
    stats.clear();
    CHECK(stats.frames() == 0);
    CHECK(stats.max_ms() == 0.0);
}

TEST_CASE("FrameStats: one slow frame in twenty is the p95", "[app][frames]")
{
    app::FrameStats stats;
    for (int i = 0; i < 19; ++i)
        stats.add(10.0);
    stats.add(400.0);
    CHECK(stats.p95_ms() == 10.0); // rank ceil(0.95 * 20) = 19
    CHECK(stats.max_ms() == 400.0);
    stats.add(400.0);
    CHECK(stats.p95_ms() == 400.0); // rank ceil(0.95 * 21) = 20
}
