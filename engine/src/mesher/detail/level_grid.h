#pragma once
// Internal: a multi-level hashed grid of boxes, for the advancing front's test of a new
// triangle against the triangles of the patches meshed before (Mesher::crosses_other).
//
// One level of cells 2 h wide (sessions 9–21) held thousands of small triangles per cell where
// the size field goes far below h (the engraved text of a printer bed: gCreate-gmax2 at
// diagonal/40 spent 54 % of its run scanning them, 362 M box rejections for 296 k queries).
// Here a box goes to the finest level whose cells are at least as wide as the box (level l has
// cells cell0 / 2^l), in every cell of that level it overlaps (at most 8), and also in the cells
// it overlaps at the coarser resolutions l − 3, l − 6, … and 0 (at most 8 each; 64 at level 0
// for a box wider than cell0; wider ones are kept apart and handed to every query). A level-0
// cell records which levels hold boxes there. A query looks, in each level-0 cell its box
// overlaps, at the levels present there, at the finest of their resolutions where at most 64
// cells lie under the query box (level 0 itself: one cell). A medium query next to a patch of
// tiny triangles in the same level-0 cell so sees only the cells 8 or 64 times coarser than
// those triangles that it overlaps, not all of them.
//
// Complete: every stored box that overlaps the query box is handed to f (perhaps more than
// once, and some that do not overlap). Cell indices of resolution r are those of level 0
// times 2^r exactly (cell sizes differ by powers of two), so clipping in index space loses
// nothing.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/detail/cell_index.h"
#include "mesher/detail/flat_map.h"
#include "engine/core/soup.h"

namespace engine::detail {

class LevelGrid
{
public:
    static constexpr int kLevels = 11;
    static constexpr int kStep = 3; // resolutions of level l: l, l − 3, …, 0
    static constexpr int kResolutions = (kLevels - 1 + kStep - 1) / kStep + 1;

    //! Empties the grid; cells of level 0 are \p cell0 wide (a finite value > 0; else the grid
    //! stays disabled and insert / query do nothing).
    void reset(double cell0)
    {
        *this = LevelGrid();
        if (!(cell0 > 0.0) || !std::isfinite(cell0))
            return;
        for (int l = 0; l < kLevels; ++l)
            cell_[l] = std::ldexp(cell0, -l);
    }
    bool enabled() const { return cell_[0] > 0.0; }
    bool empty() const { return ids_.empty(); }
    std::size_t size() const { return ids_.size(); }
    std::size_t wide_count() const { return wide_.size(); }

    //! Stores \p id with the box [lo, hi].
    void insert(std::uint32_t id, const Vec3& lo, const Vec3& hi)
    {
        if (!enabled())
            return;
        ids_.push_back(id);
        bool finite = true;
        for (int k = 0; k < 3; ++k)
            finite = finite && std::isfinite(lo[k]) && std::isfinite(hi[k]);
        std::int64_t c0[3], c1[3];
        range(0, lo, hi, c0, c1);
        if (!finite || !(count(c0, c1) <= 64.0))
        {
            wide_.push_back(id);
            return;
        }
        const double e = std::max({hi.x - lo.x, hi.y - lo.y, hi.z - lo.z});
        int l = 0;
        while (l + 1 < kLevels && cell_[l + 1] >= e)
            ++l;
        for_cells(c0, c1, [&](std::uint64_t key)
        {
            occ_[key] |= 1u << l;
            return false;
        });
        for (int j = 0; j < kResolutions; ++j)
        {
            const int r = std::max(l - kStep * j, 0);
            std::int64_t f0[3], f1[3];
            range(r, lo, hi, f0, f1);
            for_cells(f0, f1, [&](std::uint64_t key)
            {
                push(lists_[l][j][key], id);
                return false;
            });
            if (r == 0)
                break;
        }
    }

    //! Calls f(id) for every stored box that may overlap [lo, hi] until f returns true;
    //! returns whether it did.
    template <class F>
    bool query(const Vec3& lo, const Vec3& hi, F&& f) const
    {
        if (!enabled() || ids_.empty())
            return false;
        for (const std::uint32_t id : wide_)
            if (f(id))
                return true;
        std::int64_t c0[3], c1[3];
        range(0, lo, hi, c0, c1);
        if (!(count(c0, c1) <= 4096.0))
        {
            // A huge query box (a last-resort ear across a large loop): every box.
            for (const std::uint32_t id : ids_)
                if (f(id))
                    return true;
            return false;
        }
        std::int64_t q0[3], q1[3];
        std::int64_t res_lo[kLevels][3], res_hi[kLevels][3];
        bool range_done[kLevels] = {};
        for (std::int64_t z = c0[2]; z <= c1[2]; ++z)
            for (std::int64_t y = c0[1]; y <= c1[1]; ++y)
                for (std::int64_t x = c0[0]; x <= c1[0]; ++x)
                {
                    const std::uint64_t key0 = cell_key(x, y, z);
                    const std::uint32_t* mask = occ_.find(key0);
                    if (!mask)
                        continue;
                    const std::int64_t k0[3] = {x, y, z};
                    for (int l = 0; l < kLevels; ++l)
                    {
                        if (!(*mask >> l & 1u))
                            continue;
                        for (int j = 0; j < kResolutions; ++j)
                        {
                            const int r = std::max(l - kStep * j, 0);
                            if (r > 0)
                            {
                                if (!range_done[r])
                                {
                                    range(r, lo, hi, res_lo[r], res_hi[r]);
                                    range_done[r] = true;
                                }
                                // The cells of resolution r under the query box, within this
                                // level-0 cell (index k0 · 2^r … (k0 + 1) · 2^r − 1).
                                const std::int64_t s = std::int64_t{1} << r;
                                bool none = false;
                                for (int k = 0; k < 3; ++k)
                                {
                                    q0[k] = std::max(res_lo[r][k], k0[k] * s);
                                    q1[k] = std::min(res_hi[r][k], k0[k] * s + s - 1);
                                    none = none || q1[k] < q0[k];
                                }
                                // (No cell only where cell_floor clamped absurd coordinates:
                                // then a coarser resolution.)
                                if (none || !(count(q0, q1) <= 64.0))
                                    continue;
                            }
                            else
                                for (int k = 0; k < 3; ++k)
                                    q0[k] = q1[k] = k0[k];
                            if (for_cells(q0, q1, [&](std::uint64_t key) { return scan(lists_[l][j], key, f); }))
                                return true;
                            break;
                        }
                    }
                }
        return false;
    }

private:
    struct Entry
    {
        std::uint32_t id, next; // next: entry index + 1, 0 = end
    };

    void range(int l, const Vec3& lo, const Vec3& hi, std::int64_t (&a)[3], std::int64_t (&b)[3]) const
    {
        for (int k = 0; k < 3; ++k)
        {
            a[k] = cell_floor(lo[k] / cell_[l]);
            b[k] = std::max(a[k], cell_floor(hi[k] / cell_[l]));
        }
    }
    static double count(const std::int64_t (&a)[3], const std::int64_t (&b)[3])
    {
        return static_cast<double>(b[0] - a[0] + 1) * static_cast<double>(b[1] - a[1] + 1) *
               static_cast<double>(b[2] - a[2] + 1);
    }
    template <class G>
    static bool for_cells(const std::int64_t (&a)[3], const std::int64_t (&b)[3], G&& g)
    {
        for (std::int64_t z = a[2]; z <= b[2]; ++z)
            for (std::int64_t y = a[1]; y <= b[1]; ++y)
                for (std::int64_t x = a[0]; x <= b[0]; ++x)
                    if (g(cell_key(x, y, z)))
                        return true;
        return false;
    }
    void push(std::uint32_t& head, std::uint32_t id)
    {
        ent_.push_back({id, head});
        head = static_cast<std::uint32_t>(ent_.size());
    }
    template <class F>
    bool scan(const FlatEdgeMap& map, std::uint64_t key, F& f) const
    {
        const std::uint32_t* head = map.find(key);
        for (std::uint32_t e = head ? *head : 0; e != 0; e = ent_[e - 1].next)
            if (f(ent_[e - 1].id))
                return true;
        return false;
    }

    double cell_[kLevels] = {};
    // lists_[l][j]: cell of resolution max(l − kStep·j, 0) -> last entry + 1 of the level-l
    // boxes there (0: none).
    FlatEdgeMap lists_[kLevels][kResolutions];
    FlatEdgeMap occ_; // level-0 cell -> bit mask of the levels with boxes there
    std::vector<Entry> ent_;
    std::vector<std::uint32_t> wide_; // boxes over more than 64 level-0 cells (or not finite)
    std::vector<std::uint32_t> ids_;  // every stored id, once
};

} // namespace engine::detail
