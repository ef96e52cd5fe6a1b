#pragma once
//! \file picker.h
//! \brief ID-buffer picking: the facets are drawn into an offscreen RGBA8 framebuffer with
//! their id + 1 as colour (shaders/pick.*.glsl), and the pixels under the mouse (or a box) are
//! read back. Sees only what is visible, exactly as drawn.
#include <cstdint>
#include <vector>

#include <glm/mat4x4.hpp>

#include "viewer/render/gl.h"
#include "viewer/render/mesh_cache.h"

namespace app::render {

struct PickResult
{
    std::vector<std::uint32_t> facets; //!< distinct facet ids in the rectangle, sorted
    bool hit = false;                  //!< a facet under the first pixel
    float depth = 1.0f;                //!< window depth [0,1] of the first pixel
};

class Picker
{
public:
    //! \throw ShaderError. Needs a current GL context.
    Picker();

    //! \brief Draws \p cache's facets with \p mvp into a \p width × \p height target and reads
    //! the pixels [x0, x1) × [y0, y1) (GL pixel coordinates, origin bottom-left; clamped).
    //! Leaves the default framebuffer bound.
    PickResult pick(const MeshCache& cache, const glm::mat4& mvp, int width, int height, int x0, int y0,
                    int x1, int y1);

private:
    void resize(int width, int height);

    Program program_;
    GLint mvp_location_ = -1;
    GLint first_facet_location_ = -1; //!< u_first_facet: first facet id of the chunk drawn
    Framebuffer framebuffer_;
    Renderbuffer color_, depth_;
    int width_ = 0, height_ = 0;
};

} // namespace app::render
