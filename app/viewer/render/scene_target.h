#pragma once
//! \file scene_target.h
//! \brief The 3D view drawn once into an offscreen target and copied to the window every frame
//! until something in it changes (issue 6 §1, §6). On a software rasteriser a frame of a large
//! model costs hundreds of milliseconds; a frame that only moves the mouse over a panel, or
//! moves a progress bar while the mesher runs, then costs the copy and the ImGui draw.
#include <cstddef>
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
    //! True if the target holds the whole picture of \p key.
    bool holds(const SceneKey& key) const { return valid_ && complete_ && key == key_; }
    bool valid() const { return valid_; }
    //! Copies the default framebuffer's pixels [x, x + key.width) × [0, key.height), where the
    //! scene of \p key was just drawn, into the target (made or resized to that size); with
    //! its depth when depth_ok(). \p facets: how many facets of the cache the picture has
    //! (all, unless \p complete is false: a picture drawn a part per frame, render::Renderer::draw_part()).
    //! (Drawing into the window and copying is three times faster on llvmpipe than drawing
    //! into an offscreen framebuffer.)
    //! Its depth is copied only with \p depth (a picture that parts may continue: facets > 0).
    void save(const SceneKey& key, int x, std::size_t facets = 0, bool complete = true, bool depth = false);
    //! Copies the picture back into the default framebuffer at the same place; with \p depth
    //! its depth too (to draw more facets on top of it).
    void restore(int x, bool depth = false) const;
    //! Binds the target as the draw framebuffer (made or resized to \p key's size, cleared when
    //! \p clear) to draw a part of \p key's scene into it directly, with its depth; then
    //! finish_part() and restore(). False if the target has no depth (draw whole then).
    bool begin_part(const SceneKey& key, bool clear);
    void finish_part(const SceneKey& key, std::size_t facets, bool complete);
    //! Forgets the picture (the next frame draws).
    void invalidate() { valid_ = false; }
    //! True if the target keeps depth (the window's depth format could be matched; checked
    //! with the first save()). Drawing a part per frame needs it.
    bool depth_ok() const { return depth_ok_; }
    //! The picture's key, facets and whether it is complete.
    const SceneKey& key() const { return key_; }
    std::size_t facets() const { return facets_; }
    bool complete() const { return complete_; }
    //! True if the picture is of the same cache, camera, options and size as \p key (any generation).
    bool same_view(const SceneKey& key) const;

private:
    void make(int width, int height);
    Framebuffer framebuffer_;
    Renderbuffer color_, depth_;
    GLenum depth_format_ = 0;
    bool depth_ok_ = false, depth_checked_ = false;
    int width_ = 0, height_ = 0;
    SceneKey key_;
    std::size_t facets_ = 0;
    bool valid_ = false, complete_ = false;
};

} // namespace app::render
