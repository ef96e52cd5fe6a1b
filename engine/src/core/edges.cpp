#include "engine/core/edges.h"

#include <algorithm>

namespace engine {

namespace {

// LSD radix sort of (key, value) pairs on the low `bits` bits of the key, 16 bits a pass.
// Linear in the number of pairs; the edge table is built for every diagnosis, so it matters.
void radix_sort(std::vector<std::uint64_t>& keys, std::vector<std::uint32_t>& values, int bits)
{
    std::vector<std::uint64_t> keys_tmp(keys.size());
    std::vector<std::uint32_t> values_tmp(values.size());
    constexpr int digit_bits = 16;
    constexpr std::size_t buckets = std::size_t{1} << digit_bits;
    std::vector<std::size_t> count(buckets);
    for (int shift = 0; shift < bits; shift += digit_bits) {
        std::fill(count.begin(), count.end(), 0);
        for (const auto k : keys)
            ++count[(k >> shift) & (buckets - 1)];
        std::size_t sum = 0;
        for (auto& c : count) {
            const auto n = c;
            c = sum;
            sum += n;
        }
        for (std::size_t i = 0; i < keys.size(); ++i) {
            const auto slot = count[(keys[i] >> shift) & (buckets - 1)]++;
            keys_tmp[slot] = keys[i];
            values_tmp[slot] = values[i];
        }
        keys.swap(keys_tmp);
        values.swap(values_tmp);
    }
}

int bit_width(std::uint64_t v)
{
    int n = 0;
    while (v) {
        ++n;
        v >>= 1;
    }
    return n;
}

} // namespace

EdgeTable build_edge_table(const std::vector<Tri>& triangles, std::size_t vertex_count)
{
    EdgeTable table;
    std::vector<std::uint64_t> keys;
    std::vector<std::uint32_t> uses;
    keys.reserve(3 * triangles.size());
    uses.reserve(3 * triangles.size());
    const int vbits = std::max(1, bit_width(vertex_count));
    for (std::size_t f = 0; f < triangles.size(); ++f) {
        const auto& t = triangles[f];
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t a = t[static_cast<std::size_t>(c)];
            const std::uint32_t b = t[static_cast<std::size_t>((c + 1) % 3)];
            if (a == b)
                continue; // a zero-length edge of a degenerate facet is no edge
            const std::uint64_t lo = std::min(a, b), hi = std::max(a, b);
            keys.push_back((lo << vbits) | hi);
            uses.push_back(static_cast<std::uint32_t>(f * 4 + static_cast<std::size_t>(c)));
        }
    }
    radix_sort(keys, uses, 2 * vbits);

    table.offsets.reserve(keys.size() / 2 + 2);
    const std::uint64_t mask = (std::uint64_t{1} << vbits) - 1;
    for (std::size_t i = 0; i < keys.size(); ++i) {
        if (i == 0 || keys[i] != keys[i - 1]) {
            table.offsets.push_back(static_cast<std::uint32_t>(i));
            table.edges.push_back({static_cast<std::uint32_t>(keys[i] >> vbits),
                                   static_cast<std::uint32_t>(keys[i] & mask)});
        }
    }
    table.offsets.push_back(static_cast<std::uint32_t>(keys.size()));
    table.uses = std::move(uses);
    return table;
}

bool traverses_forward(const std::vector<Tri>& triangles, std::uint32_t use)
{
    const auto& t = triangles[EdgeTable::facet(use)];
    const int c = EdgeTable::corner(use);
    return t[static_cast<std::size_t>(c)] < t[static_cast<std::size_t>((c + 1) % 3)];
}

} // namespace engine
