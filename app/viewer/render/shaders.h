#pragma once
//! \file shaders.h
//! \brief Shader sources and programs. The sources of shaders/*.glsl are embedded at build
//! time; with the environment variable SURFMEND_SHADER_DIR set they are read from that folder
//! instead (development: edit, then press F5 in the viewer to reload).
#include <stdexcept>
#include <string>
#include <string_view>

#include "viewer/render/gl.h"

namespace app::render {

//! A shader that cannot be read, compiled or linked; what() holds the file name and GL's log.
class ShaderError : public std::runtime_error
{
public:
    using std::runtime_error::runtime_error;
};

//! The folder of SURFMEND_SHADER_DIR, or empty when the embedded sources are used.
std::string shader_dir();

//! \brief Source text of shader file \p name (e.g. "mesh.vert.glsl"). \throw ShaderError.
std::string shader_source(std::string_view name);

//! \brief Compiles and links a program from two shader files. \throw ShaderError.
Program build_program(std::string_view vertex_file, std::string_view fragment_file);

} // namespace app::render
