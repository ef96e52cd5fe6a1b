#pragma once
//! \file view_options.h
//! \brief What the 3D view shows and in which colours. GL-free: the renderer, the legend and
//! the screenshot sidecar all read the same values.
#include <optional>
#include <string_view>

#include <glm/vec3.hpp>

namespace app {

//! How facets are coloured. The maps need a mesher result (Model::mesh); without one the
//! surface is shaded as usual.
enum class ColorMode
{
    Shaded,    //!< front/back colours
    Deviation, //!< distance of each vertex to the input surface, 0 .. deviation_max (color_ramp)
    Quality,   //!< min angle of each facet, 0° red .. 60° blue
    //! One colour per group id (group_color()); any surface, repair stages included.
    Part,  //!< the facet's part (STL solid, OBJ group)
    Zone,  //!< facets connected across manifold, consistently oriented edges (paper §4.2)
    Shell, //!< edge-connected components
};

//! True for the modes that colour by group id (Part, Zone, Shell).
inline bool is_group_mode(ColorMode mode)
{
    return mode == ColorMode::Part || mode == ColorMode::Zone || mode == ColorMode::Shell;
}

inline std::optional<ColorMode> parse_color_mode(std::string_view word)
{
    if (word == "shaded")
        return ColorMode::Shaded;
    if (word == "deviation")
        return ColorMode::Deviation;
    if (word == "quality")
        return ColorMode::Quality;
    if (word == "part")
        return ColorMode::Part;
    if (word == "zone")
        return ColorMode::Zone;
    if (word == "shell")
        return ColorMode::Shell;
    return std::nullopt;
}

inline const char* color_mode_name(ColorMode mode)
{
    switch (mode)
    {
    case ColorMode::Shaded:
        return "shaded";
    case ColorMode::Deviation:
        return "deviation";
    case ColorMode::Quality:
        return "quality";
    case ColorMode::Part:
        return "part";
    case ColorMode::Zone:
        return "zone";
    case ColorMode::Shell:
        return "shell";
    }
    return "shaded";
}

struct ViewOptions
{
    ColorMode color_mode = ColorMode::Shaded;
    //! Top of the deviation scale; <= 0 = the result's largest deviation.
    float deviation_max = 0.0f;
    bool feature_edges = true; //!< feature edges and corners (detected features, mesher result)
    bool intersection_curves = true; //!< of the intersections stage
    bool wireframe = false;
    bool boundary_edges = true;
    bool nonmanifold_edges = true;
    bool inconsistent_edges = true;
    bool degenerate_facets = true; //!< drawn as their sides (they have no area)
    //! Flagged edges behind the surface are drawn dimmed, so holes on the far side show too.
    bool hidden_edges = true;
    //! What the stage that made the model flagged (orange) and changed (green), on the surface
    //! its ids refer to (stage_overlay.h).
    bool stage_overlay = true;
    //! Draw the surface as it was before that stage (its input) instead of its output.
    bool show_before = false;
    //! While the camera moves, draw a large model's coarse stand-in (DrawData::lod) and no
    //! wireframe; the full surface comes back once it stops.
    bool coarse_while_moving = true;

    bool operator==(const ViewOptions&) const = default;
};

namespace palette {
inline constexpr glm::vec3 background{0.13f, 0.14f, 0.17f};
inline constexpr glm::vec3 front_face{0.66f, 0.72f, 0.82f}; //!< light grey-blue
inline constexpr glm::vec3 back_face{0.80f, 0.42f, 0.22f};  //!< orange-brown: wrong side out
inline constexpr glm::vec3 degenerate_facet{0.95f, 0.25f, 0.95f}; //!< magenta
inline constexpr glm::vec3 duplicate_facet{0.20f, 0.75f, 0.35f};
inline constexpr glm::vec3 wire{0.08f, 0.09f, 0.11f};
inline constexpr glm::vec3 boundary_edge{1.00f, 0.80f, 0.00f}; //!< yellow-orange
inline constexpr glm::vec3 nonmanifold_edge{1.00f, 0.10f, 0.10f}; //!< red
inline constexpr glm::vec3 inconsistent_edge{0.20f, 0.90f, 1.00f}; //!< cyan
inline constexpr glm::vec3 feature_edge{0.00f, 0.50f, 1.00f}; //!< azure blue
inline constexpr glm::vec3 corner{1.00f, 1.00f, 1.00f};        //!< white points
inline constexpr glm::vec3 intersection_curve{1.00f, 0.00f, 0.60f}; //!< magenta-pink
inline constexpr glm::vec3 stage_flagged{1.00f, 0.45f, 0.00f}; //!< orange: the stage flagged it
inline constexpr glm::vec3 stage_changed{0.45f, 1.00f, 0.10f}; //!< lime green: the stage changed it
inline constexpr glm::vec3 selection{0.35f, 0.30f, 1.00f}; //!< violet-blue: selected facets, highlighted items
inline constexpr float wire_alpha = 0.55f;
inline constexpr float hidden_alpha = 0.30f;
} // namespace palette

} // namespace app
