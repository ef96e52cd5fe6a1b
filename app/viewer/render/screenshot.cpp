#include "viewer/render/screenshot.h"

#include <cstddef>
#include <vector>

#include <stb_image_write.h> // the implementation is in libstb.so: no *_IMPLEMENTATION here

#include "viewer/render/gl.h"

namespace app::render {

std::string write_back_buffer_png(const std::string& path, int width, int height)
{
    if (width <= 0 || height <= 0)
        return "cannot write " + path + ": the window has no pixels";
    std::vector<unsigned char> pixels(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_BACK);
    glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
    // The back buffer's alpha is whatever blending left there; a screenshot should be opaque.
    for (std::size_t i = 3; i < pixels.size(); i += 4)
        pixels[i] = 255;
    stbi_flip_vertically_on_write(1); // GL rows go bottom-up
    if (stbi_write_png(path.c_str(), width, height, 4, pixels.data(), width * 4) == 0)
        return "cannot write " + path;
    return {};
}

} // namespace app::render
