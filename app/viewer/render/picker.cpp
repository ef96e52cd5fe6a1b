#include "viewer/render/picker.h"

#include <algorithm>

#include <glm/gtc/type_ptr.hpp>

#include "viewer/render/shaders.h"

namespace app::render {

Picker::Picker() : program_(build_program("pick.vert.glsl", "pick.frag.glsl"))
{
    mvp_location_ = glGetUniformLocation(program_.id(), "u_mvp");
    first_facet_location_ = glGetUniformLocation(program_.id(), "u_first_facet");
}

void Picker::resize(int width, int height)
{
    if (framebuffer_ && width == width_ && height == height_)
        return;
    framebuffer_ = Framebuffer::create();
    color_ = Renderbuffer::create();
    depth_ = Renderbuffer::create();
    glBindRenderbuffer(GL_RENDERBUFFER, color_.id());
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, width, height);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_.id());
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
    glBindRenderbuffer(GL_RENDERBUFFER, 0);
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_.id());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_.id());
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_.id());
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    width_ = width;
    height_ = height;
}

PickResult Picker::pick(const MeshCache& cache, const glm::mat4& mvp, int width, int height, int x0, int y0,
                        int x1, int y1)
{
    PickResult result;
    if (cache.empty() || width <= 0 || height <= 0)
        return result;
    resize(width, height);
    x0 = std::clamp(x0, 0, width - 1);
    y0 = std::clamp(y0, 0, height - 1);
    x1 = std::clamp(std::max(x1, x0 + 1), 1, width);
    y1 = std::clamp(std::max(y1, y0 + 1), 1, height);

    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_.id());
    glViewport(0, 0, width, height);
    // Only the pixels read back are rasterised: a click costs the vertex work, not a frame.
    glEnable(GL_SCISSOR_TEST);
    glScissor(x0, y0, x1 - x0, y1 - y0);
    glDisable(GL_BLEND);
    glClearColor(0.0f, 0.0f, 0.0f, 0.0f);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glDisable(GL_CULL_FACE);
    glUseProgram(program_.id());
    glUniformMatrix4fv(mvp_location_, 1, GL_FALSE, glm::value_ptr(mvp));
    cache.draw_surface(false, first_facet_location_); // one call per chunk
    glUseProgram(0);

    const int w = x1 - x0, h = y1 - y0;
    std::vector<unsigned char> pixels(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glReadPixels(x0, y0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, pixels.data());
    glReadPixels(x0, y0, 1, 1, GL_DEPTH_COMPONENT, GL_FLOAT, &result.depth);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_SCISSOR_TEST);

    const std::size_t facets = cache.facet_count();
    for (std::size_t i = 0; i < pixels.size(); i += 4)
    {
        const std::uint32_t id = std::uint32_t{pixels[i]} | std::uint32_t{pixels[i + 1]} << 8 |
                                 std::uint32_t{pixels[i + 2]} << 16 | std::uint32_t{pixels[i + 3]} << 24;
        if (id == 0 || id - 1 >= facets)
            continue;
        result.facets.push_back(id - 1);
        if (i == 0)
            result.hit = true;
    }
    std::sort(result.facets.begin(), result.facets.end());
    result.facets.erase(std::unique(result.facets.begin(), result.facets.end()), result.facets.end());
    return result;
}

} // namespace app::render
