#pragma once
//! \file read.h
//! \brief Readers for STL (binary/ASCII, several solids), OBJ, OFF, PLY (ASCII/binary), DXF 3DFACE,
//! 3MF and Gmsh MSH (ASCII 2.x / 4.1), each optionally gzip-compressed (.gz). They keep the raw
//! soup exactly as the file holds it: no welding, no dropping of degenerate or duplicate facets.
//! Polygons are fan-triangulated (source_facet keeps the polygon index).
#include <cstdint>
#include <string>
#include <string_view>

#include "engine/core/progress.h"
#include "engine/core/soup.h"

namespace engine {

enum class FileFormat
{
    Auto, //!< from the extension (".gz" stripped first), then from the content for STL
    Stl,  //!< binary or ASCII, told apart by size (84 + 50 n) and content, never by the header text
    Obj,
    Off,
    Ply,
    Dxf,
    ThreeMf,
    Msh, //!< Gmsh MSH 2.x / 4.1 ASCII: surface elements (triangles, quadrangles); parts by physical group
};

struct ReadOptions
{
    FileFormat format = FileFormat::Auto;
    //! Refuse files that claim more facets or vertices than this (no unbounded allocation).
    std::uint64_t max_elements = 200'000'000;
};

//! \brief Reads a model file into a raw soup.
//! Recoverable problems (an unterminated ASCII solid, a facet with 4 vertices, a binary facet
//! count that disagrees with the file size, NaN/Inf coordinates whose facets are dropped...) are
//! worked around and listed in TriangleSoup::warnings. An out-of-range or invalid vertex index
//! (OBJ/OFF/PLY/3MF) drops that whole polygon with a warning; only a file left with no facet at
//! all is an IoError.
//! \throw IoError with a one-line message naming the file and what is wrong: missing file,
//!        directory, empty file, no facets, truncated/garbage content, unknown format, absurd
//!        counts. \throw Cancelled on a stop request.
TriangleSoup read_model(const std::string& path, const ReadOptions& options = {},
                        Progress& progress = no_progress());

//! Same, from bytes already in memory (already decompressed); \p name is used for messages and,
//! with FileFormat::Auto, for the extension.
TriangleSoup read_model_from_memory(std::string_view bytes, const std::string& name,
                                    const ReadOptions& options = {},
                                    Progress& progress = no_progress());

//! The format the extension of \p path names (".gz" stripped), or Auto when unknown.
FileFormat format_from_extension(const std::string& path);

} // namespace engine
