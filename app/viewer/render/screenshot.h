#pragma once
//! \file screenshot.h
//! \brief Reads the back buffer of the current context (call after drawing, before the swap).
#include <string>

namespace app::render {

//! \brief Writes the \p width × \p height back buffer to \p path as PNG.
//! Returns an empty string on success, else a one-line error.
std::string write_back_buffer_png(const std::string& path, int width, int height);

} // namespace app::render
