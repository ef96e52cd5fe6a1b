#include "viewer/render/scene_target.h"

namespace app::render {

namespace {

//! The depth format of the window's framebuffer, for a depth blit (formats must match); 0 if
//! there is no depth or it is not one we can make.
GLenum window_depth_format()
{
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    GLint depth = 0, stencil = 0;
    glGetFramebufferAttachmentParameteriv(GL_FRAMEBUFFER, GL_DEPTH, GL_FRAMEBUFFER_ATTACHMENT_DEPTH_SIZE, &depth);
    glGetFramebufferAttachmentParameteriv(GL_FRAMEBUFFER, GL_STENCIL, GL_FRAMEBUFFER_ATTACHMENT_STENCIL_SIZE, &stencil);
    while (glGetError() != GL_NO_ERROR)
    {
    }
    if (depth == 24 && stencil == 8)
        return GL_DEPTH24_STENCIL8;
    if (depth == 24 && stencil == 0)
        return GL_DEPTH_COMPONENT24;
    if (depth == 32 && stencil == 0)
        return GL_DEPTH_COMPONENT32F;
    return 0;
}

} // namespace

bool SceneTarget::same_view(const SceneKey& key) const
{
    if (!valid_)
        return false;
    SceneKey a = key_, b = key;
    a.generation = b.generation = 0;
    return a == b;
}

bool SceneTarget::begin_part(const SceneKey& key, bool clear)
{
    make(key.width, key.height);
    if (!depth_ok_)
        return false;
    glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_.id());
    glViewport(0, 0, width_, height_);
    glDisable(GL_SCISSOR_TEST);
    if (clear)
    {
        GLfloat color[4] = {0, 0, 0, 1};
        glGetFloatv(GL_COLOR_CLEAR_VALUE, color);
        glClearColor(color[0], color[1], color[2], color[3]);
        glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    }
    return true;
}

void SceneTarget::finish_part(const SceneKey& key, std::size_t facets, bool complete)
{
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    key_ = key;
    facets_ = facets;
    complete_ = complete;
    valid_ = true;
}

void SceneTarget::make(int width, int height)
{
    if (!depth_checked_)
    {
        depth_format_ = window_depth_format();
        depth_checked_ = true;
        depth_ok_ = depth_format_ != 0;
    }
    if (!framebuffer_ || width != width_ || height != height_)
    {
        SceneKey key;
        key.width = width;
        key.height = height;
        framebuffer_ = Framebuffer::create();
        color_ = Renderbuffer::create();
        glBindRenderbuffer(GL_RENDERBUFFER, color_.id());
        glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, key.width, key.height);
        glBindFramebuffer(GL_FRAMEBUFFER, framebuffer_.id());
        glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_.id());
        if (depth_ok_)
        {
            depth_ = Renderbuffer::create();
            glBindRenderbuffer(GL_RENDERBUFFER, depth_.id());
            glRenderbufferStorage(GL_RENDERBUFFER, depth_format_, key.width, key.height);
            glFramebufferRenderbuffer(GL_FRAMEBUFFER,
                                      depth_format_ == GL_DEPTH24_STENCIL8 ? GL_DEPTH_STENCIL_ATTACHMENT
                                                                           : GL_DEPTH_ATTACHMENT,
                                      GL_RENDERBUFFER, depth_.id());
            if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
                depth_ok_ = false;
        }
        glBindRenderbuffer(GL_RENDERBUFFER, 0);
        glBindFramebuffer(GL_FRAMEBUFFER, 0);
        width_ = key.width;
        height_ = key.height;
        valid_ = false;
    }
}

void SceneTarget::save(const SceneKey& key, int x, std::size_t facets, bool complete, bool depth)
{
    make(key.width, key.height);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, framebuffer_.id());
    glDisable(GL_SCISSOR_TEST);
    glBlitFramebuffer(x, 0, x + width_, height_, 0, 0, width_, height_, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    if (!depth)
        facets = 0; // no depth kept: parts cannot continue this picture
    else if (depth_ok_)
    {
        while (glGetError() != GL_NO_ERROR)
        {
        }
        glBlitFramebuffer(x, 0, x + width_, height_, 0, 0, width_, height_, GL_DEPTH_BUFFER_BIT, GL_NEAREST);
        if (glGetError() != GL_NO_ERROR)
            depth_ok_ = false; // formats did not match after all: no drawing in parts
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    key_ = key;
    facets_ = facets;
    complete_ = complete || !depth_ok_;
    valid_ = true;
}

void SceneTarget::restore(int x, bool depth) const
{
    if (!valid_)
        return;
    glBindFramebuffer(GL_READ_FRAMEBUFFER, framebuffer_.id());
    glBindFramebuffer(GL_DRAW_FRAMEBUFFER, 0);
    glDisable(GL_SCISSOR_TEST);
    GLbitfield mask = GL_COLOR_BUFFER_BIT;
    if (depth && depth_ok_)
        mask |= GL_DEPTH_BUFFER_BIT;
    glBlitFramebuffer(0, 0, width_, height_, x, 0, x + width_, height_, mask, GL_NEAREST);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

} // namespace app::render
