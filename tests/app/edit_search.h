// Test helper shared by the edit and draw-update tests of app_tests.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>

#include "viewer/edits.h"

namespace test_support {

//! The first edge (v0, v1) of a facet, in facet order, for which \p make gives an edit that
//! applies on \p s; none if no edge does (e.g. no edge of two facets to swap).
inline std::optional<app::Edit> first_applicable(const engine::IndexedSoup& s,
                                                 app::Edit (*make)(std::uint32_t, std::uint32_t))
{
    for (std::size_t f = 0; f < s.facet_count(); ++f)
        for (std::size_t c = 0; c < 3; ++c)
        {
            app::Edit e = make(s.triangles[f][c], s.triangles[f][(c + 1) % 3]);
            engine::IndexedSoup copy = s;
            try
            {
                app::apply_edit(copy, e);
                return e;
            }
            catch (const app::EditError&)
            {
            }
        }
    return std::nullopt;
}

} // namespace test_support
