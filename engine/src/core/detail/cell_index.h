#pragma once
// Grid cell indices from coordinates, without undefined behaviour.
//
// floor(x / cell) converted to an integer overflows (undefined behaviour, UBSan) when the
// quotient is beyond the integer's range: coordinates of 1e34 over cells of 1e-30 in a fuzzed
// file (session 15), or NaN. These clamp the floored quotient first: to ±2^40 for 64-bit
// indices (far beyond any grid a stage builds, which the span check and the triangle cap
// bound; the 21-bit hash keys wrap below it anyway) and to the int range for int indices.
// For every quotient the conversion was defined for, the result is the same as before.
#include <climits>
#include <cmath>
#include <cstdint>

namespace engine::detail {

//! floor(q) as a 64-bit index, clamped to ±2^40; NaN gives 0.
inline std::int64_t cell_floor(double q)
{
    const double f = std::floor(q);
    return static_cast<std::int64_t>(f > 0x1p40 ? 0x1p40 : f < -0x1p40 ? -0x1p40 : f == f ? f : 0.0);
}

//! floor(q) as an int index, clamped to the int range; NaN gives 0.
inline int cell_floor_int(double q)
{
    const double f = std::floor(q);
    return static_cast<int>(f > static_cast<double>(INT_MAX)   ? static_cast<double>(INT_MAX)
                            : f < static_cast<double>(INT_MIN) ? static_cast<double>(INT_MIN)
                            : f == f                           ? f
                                                               : 0.0);
}

//! A 64-bit hash key of a grid cell: the low 21 bits of each index (indices that wrap share a
//! key; a grid built on it only gets extra candidates there).
inline std::uint64_t cell_key(std::int64_t x, std::int64_t y, std::int64_t z)
{
    return (static_cast<std::uint64_t>(x & 0x1fffff) << 42) | (static_cast<std::uint64_t>(y & 0x1fffff) << 21) |
           static_cast<std::uint64_t>(z & 0x1fffff);
}

} // namespace engine::detail
