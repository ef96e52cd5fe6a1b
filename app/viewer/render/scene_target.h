#pragma once
//! \file scene_target.h
//! \brief The 3D view drawn once into an offscreen target and copied to the window every frame
//! until something in it changes (issue 6 §1, §6). On a software rasteriser a frame of a large
//! model costs hundreds of milliseconds; a frame that only moves the mouse over a panel, or
//! moves a progress bar while the mesher runs, then costs the copy and the ImGui draw.
#include <cstdint>

#include <glm/mat4x4.hpp>

#include "viewer/render/gl.h"
#include "viewer/view_options.h"

namespace app::render {

class MeshCache;

//! Everything the picture of the 3D view depends on.
struct SceneKey
{
    const MeshCache* cache = nullptr;
    std::uint64_t generation = 0; //!< MeshCache::generation()
    glm::mat4 view{0.0f}, projection{0.0f};
    ViewOptions options;
    bool coarse = false;
    int width = 0, height = 0;

    bool operator==(const SceneKey&) const = default;
};

class SceneTarget
{
public:
    //! True if the target holds the picture of \p key.
    bool holds(const SceneKey& key) const { return valid_ && key == key_; }
    bool valid() const { return valid_; }
    //! Copies the default framebuffer's pixels [x, x + key.width) × [0, key.height), where the
    //! scene of \p key was just drawn, into the target (made or resized to that size).
    //! (Drawing into the window and copying is three times faster on llvmpipe than drawing
    //! into an offscreen framebuffer.)
    void save(const SceneKey& key, int x);
    //! Copies the picture back into the default framebuffer at the same place.
    void restore(int x) const;
    //! Forgets the picture (the next frame draws).
    void invalidate() { valid_ = false; }

private:
    Framebuffer framebuffer_;
    Renderbuffer color_;
    int width_ = 0, height_ = 0;
    SceneKey key_;
    bool valid_ = false;
};

} // namespace app::render
