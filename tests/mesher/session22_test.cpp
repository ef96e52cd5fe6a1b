// Session 22: the multi-level grid of the other patches' triangles (mesher/detail/level_grid.h)
// that the advancing front's other-patch test queries.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <set>
#include <vector>

#include "mesher/detail/level_grid.h"

using engine::Vec3;
using engine::detail::LevelGrid;

namespace {

struct Box
{
    Vec3 lo, hi;
};

bool overlap(const Box& a, const Box& b)
{
    for (int k = 0; k < 3; ++k)
        if (a.hi[k] < b.lo[k] || a.lo[k] > b.hi[k])
            return false;
    return true;
}

// Boxes of sizes from 1e-4 to 3 cells of level 0 (log-uniform), around \p centre; every 100th
// 100 cells wide.
std::vector<Box> random_boxes(std::mt19937& rng, std::size_t n, const Vec3& centre, double spread)
{
    std::uniform_real_distribution<double> u(-1.0, 1.0), lg(-4.0, 0.5), side(0.0, 1.0);
    std::vector<Box> boxes;
    for (std::size_t i = 0; i < n; ++i)
    {
        const Vec3 c = centre + spread * Vec3(u(rng), u(rng), u(rng));
        const double e = i % 100 == 99 ? 100.0 : std::pow(10.0, lg(rng));
        // Flat boxes too (a triangle in a coordinate plane).
        const Vec3 d = e * Vec3(side(rng), side(rng), i % 3 == 0 ? 0.0 : side(rng));
        boxes.push_back({c - 0.5 * d, c + 0.5 * d});
    }
    return boxes;
}

} // namespace

TEST_CASE("level grid: every stored box that overlaps a query box is handed over", "[mesher][level_grid]")
{
    std::mt19937 rng(22);
    // Near the origin and far from it (1e5 cells away: indices past the 21-bit keys' wrap).
    for (const Vec3 centre : {Vec3(0.0), Vec3(1.0e5, -3.0e5, 7.0e4)})
    {
        CAPTURE(centre.x, centre.y, centre.z);
        const std::vector<Box> boxes = random_boxes(rng, 3000, centre, 20.0);
        LevelGrid grid;
        grid.reset(1.0);
        for (std::uint32_t i = 0; i < boxes.size(); ++i)
            grid.insert(i, boxes[i].lo, boxes[i].hi);
        REQUIRE(grid.size() == boxes.size());
        CHECK(grid.wide_count() > 0); // the largest boxes span more than 64 level-0 cells

        const std::vector<Box> queries = random_boxes(rng, 600, centre, 22.0);
        std::size_t expected_total = 0, missed = 0, handed_total = 0;
        for (const Box& q : queries)
        {
            std::set<std::uint32_t> handed;
            grid.query(q.lo, q.hi, [&](std::uint32_t id)
            {
                handed.insert(id);
                ++handed_total;
                return false;
            });
            for (std::uint32_t i = 0; i < boxes.size(); ++i)
                if (overlap(boxes[i], q))
                {
                    ++expected_total;
                    missed += handed.count(i) == 0;
                }
        }
        CHECK(expected_total > 1000);
        CHECK(missed == 0);
        // Not every box for every query: the grid prunes (3000 boxes × 600 queries otherwise).
        CHECK(handed_total < boxes.size() * queries.size() / 10);

        // f returning true stops the query and makes it return true.
        const Box& hit = boxes[7];
        std::size_t calls = 0;
        CHECK(grid.query(hit.lo, hit.hi, [&](std::uint32_t id)
        {
            ++calls;
            return id == 7;
        }));
        CHECK(calls >= 1);
    }
}

TEST_CASE("level grid: a small query next to many tiny boxes in one coarse cell sees few of them",
          "[mesher][level_grid]")
{
    // The printer bed case: one level-0 cell holds 20 000 triangles 0.002 wide (engraved text,
    // all in its left half) and a few 0.4 wide; a query 0.3 wide in the right half of that cell
    // must not scan the tiny ones (one level of 2 h cells handed all of them to every query).
    LevelGrid grid;
    grid.reset(1.0);
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::uint32_t id = 0;
    std::vector<Box> text;
    for (int i = 0; i < 20000; ++i)
    {
        const Vec3 c(0.05 + 0.4 * u(rng), 0.05 + 0.9 * u(rng), 0.5);
        text.push_back({c - Vec3(0.001, 0.001, 0.0), c + Vec3(0.001, 0.001, 0.0)});
        grid.insert(id++, text.back().lo, text.back().hi);
    }
    std::vector<Box> large;
    for (int i = 0; i < 6; ++i)
    {
        const Vec3 c(0.55 + 0.08 * i, 0.2 + 0.1 * i, 0.5);
        large.push_back({c - Vec3(0.2, 0.2, 0.0), c + Vec3(0.2, 0.2, 0.0)});
        grid.insert(id++, large.back().lo, large.back().hi);
    }
    const Box q{Vec3(0.65, 0.35, 0.45), Vec3(0.95, 0.65, 0.55)};
    std::set<std::uint32_t> handed;
    grid.query(q.lo, q.hi, [&](std::uint32_t i)
    {
        handed.insert(i);
        return false;
    });
    std::size_t tiny = 0, big = 0;
    for (const std::uint32_t i : handed)
        (i < 20000 ? tiny : big) += 1;
    for (std::size_t i = 0; i < large.size(); ++i)
        if (overlap(large[i], q))
            CHECK(handed.count(static_cast<std::uint32_t>(20000 + i)) == 1);
    CHECK(big >= 1);
    CHECK(tiny == 0);

    // A query over the text itself gets the tiny boxes it overlaps, and not all 20 000.
    const Box t{Vec3(0.2, 0.4, 0.49), Vec3(0.23, 0.43, 0.51)};
    std::size_t calls = 0;
    std::set<std::uint32_t> seen;
    grid.query(t.lo, t.hi, [&](std::uint32_t i)
    {
        ++calls;
        seen.insert(i);
        return false;
    });
    std::size_t expected = 0, missed = 0;
    for (std::uint32_t i = 0; i < text.size(); ++i)
        if (overlap(text[i], t))
            ++expected, missed += seen.count(i) == 0;
    CHECK(expected > 0);
    CHECK(missed == 0);
    CHECK(calls < 2000);
}

TEST_CASE("level grid: a disabled or empty grid hands over nothing", "[mesher][level_grid]")
{
    LevelGrid grid;
    grid.reset(0.0);
    CHECK_FALSE(grid.enabled());
    grid.insert(1, Vec3(0.0), Vec3(1.0));
    CHECK(grid.empty());
    grid.reset(std::nan(""));
    CHECK_FALSE(grid.enabled());
    grid.reset(1.0);
    CHECK(grid.enabled());
    CHECK(grid.empty());
    bool called = false;
    CHECK_FALSE(grid.query(Vec3(0.0), Vec3(1.0), [&](std::uint32_t) { return called = true; }));
    CHECK_FALSE(called);
    // A box with a NaN corner is kept apart and handed to every query.
    grid.insert(3, Vec3(0.0, std::nan(""), 0.0), Vec3(1.0));
    std::vector<std::uint32_t> got;
    grid.query(Vec3(50.0), Vec3(51.0), [&](std::uint32_t i)
    {
        got.push_back(i);
        return false;
    });
    CHECK(got == std::vector<std::uint32_t>{3});
}
