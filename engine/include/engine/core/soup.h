#pragma once
//! \file soup.h
//! \brief The data handed from the readers to node identification and on to the repair stages.
//!
//! TriangleSoup is exactly what the file holds (no silent repair); IndexedSoup is the surface
//! after node identification. Both may leave `part`, `source_facet` (and, for the raw soup,
//! `triangles`) empty to mean "all 0" / "identity": a 2 M-facet STL then costs 72 bytes a facet.
//! Use the accessors, never the vectors directly, unless you have called materialize().
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <glm/common.hpp>
#include <glm/geometric.hpp>
#include <glm/vec3.hpp>

namespace engine {

using Vec3 = glm::dvec3;
using Tri = std::array<std::uint32_t, 3>;
inline constexpr std::uint32_t invalid_id = 0xffffffffu;

//! A facet list as read from a file, before any node identification.
struct TriangleSoup
{
    //! Vertex records as the file holds them, converted to double (STL: 3 per facet, in order).
    std::vector<Vec3> points;
    //! Corner indices into points; empty = facet f uses points 3f, 3f+1, 3f+2 (STL).
    std::vector<Tri> triangles;
    //! Part per facet (STL solid, OBJ group/object, DXF layer...); empty = every facet in part 0.
    std::vector<std::uint32_t> part;
    //! Index of the file's facet/polygon each triangle came from (polygons are fan-triangulated);
    //! empty = identity.
    std::vector<std::uint32_t> source_facet;
    //! One name per part (the solid name, the layer...); at least one entry once read.
    std::vector<std::string> part_names;

    std::string format;                      //!< e.g. "stl-binary", "obj", "ply-binary_little_endian"
    std::uint64_t polygons_triangulated = 0; //!< input polygons with more than 3 corners
    std::uint64_t source_facets = 0;         //!< facets/polygons in the file
    std::uint64_t normal_flips = 0;          //!< STL: stored non-zero normals against the winding
    std::uint64_t normals_zero = 0;          //!< STL: stored normals that are all zero
    //! Recoverable problems the reader worked around, one line each (shown in every report).
    std::vector<std::string> warnings;

    std::size_t facet_count() const
    {
        return triangles.empty() ? points.size() / 3 : triangles.size();
    }
    std::uint32_t corner(std::size_t f, int c) const
    {
        return triangles.empty() ? static_cast<std::uint32_t>(3 * f + static_cast<std::size_t>(c))
                                 : triangles[f][static_cast<std::size_t>(c)];
    }
    std::uint32_t part_of(std::size_t f) const { return part.empty() ? 0u : part[f]; }
    std::uint32_t source_of(std::size_t f) const
    {
        return source_facet.empty() ? static_cast<std::uint32_t>(f) : source_facet[f];
    }
    std::size_t part_count() const { return part_names.empty() ? 1 : part_names.size(); }
};

//! A surface after node identification: shared vertices, triangles, part and provenance.
struct IndexedSoup
{
    std::vector<Vec3> positions;
    std::vector<Tri> triangles;
    std::vector<std::uint32_t> part;         //!< per triangle; empty = all part 0
    std::vector<std::uint32_t> source_facet; //!< per triangle -> input facet; empty = identity
    std::vector<std::string> part_names;

    std::size_t facet_count() const { return triangles.size(); }
    std::size_t vertex_count() const { return positions.size(); }
    std::uint32_t part_of(std::size_t f) const { return part.empty() ? 0u : part[f]; }
    std::uint32_t source_of(std::size_t f) const
    {
        return source_facet.empty() ? static_cast<std::uint32_t>(f) : source_facet[f];
    }
    std::size_t part_count() const { return part_names.empty() ? 1 : part_names.size(); }
    //! Fills `part` and `source_facet` explicitly (before a stage adds or removes facets).
    void materialize();
};

//! Axis-aligned bounding box of a point set; empty() when no finite point was added.
struct Box3
{
    Vec3 min{1e300, 1e300, 1e300};
    Vec3 max{-1e300, -1e300, -1e300};
    bool empty() const { return min.x > max.x; }
    void add(const Vec3& p);
    double diagonal() const;
};

Box3 bounding_box(const std::vector<Vec3>& points);

} // namespace engine
