#pragma once
//! \file write.h
//! \brief Writers for STL (binary/ASCII), OBJ, PLY (binary/ASCII), OFF, Gmsh MSH 4.1 and TetGen
//! .smesh. Every file is written to a temporary file beside the target and renamed over it, so
//! a failed write never leaves a half file; a path that is (or is the same file as) a protected
//! input is refused unless forced.
#include <string>
#include <vector>

#include "engine/core/soup.h"

namespace engine {

enum class WriteFormat
{
    Auto, //!< from the extension: .stl -> binary STL, .obj, .ply -> binary PLY, .off, .msh, .smesh
    StlBinary,
    StlAscii,
    Obj,
    PlyBinary,
    PlyAscii,
    Off,
    //! Gmsh MSH 4.1 ASCII: one discrete surface per part (surface tag and physical group
    //! part + 1, named after the part); no volume entity (README, "Export", has the .geo for `gmsh -3`).
    Msh,
    //! TetGen .smesh: nodes, facets with boundary marker part + 1 (`tetgen -pq1.4 OUT.smesh`
    //! carries them to its boundary faces).
    TetgenSmesh,
};

struct WriteOptions
{
    WriteFormat format = WriteFormat::Auto;
    //! Files that must never be overwritten (the input model); checked with filesystem::equivalent.
    std::vector<std::string> protected_paths;
    //! Overwrite a protected path anyway (the user said --force).
    bool force = false;
    //! Binary STL header text (at most 80 bytes; must not start with "solid").
    std::string header = "surfmend";
};

//! The format for \p path with WriteFormat::Auto, or throws InvalidInput for an unknown extension.
WriteFormat write_format_from_path(const std::string& path);

//! \brief Writes \p surface to \p path (temporary file + rename).
//! \throw IoError if the file cannot be written or the path is protected and not forced.
//! \throw InvalidInput for an unknown format or a surface with out-of-range vertex ids.
void write_model(const IndexedSoup& surface, const std::string& path, const WriteOptions& options = {});

} // namespace engine
