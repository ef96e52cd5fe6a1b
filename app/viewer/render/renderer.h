#pragma once
//! \file renderer.h
//! \brief Draws the 3D view: shaded surface, wireframe, flagged edges. Owns the GL programs.
#include <cstddef>
#include <string>

#include "viewer/camera.h"
#include "viewer/render/gl.h"
#include "viewer/render/mesh_cache.h"
#include "viewer/view_options.h"

namespace app::render {

class Renderer
{
public:
    //! Builds the programs. \throw ShaderError. Needs a current GL 3.3 core context.
    Renderer();

    //! Rebuilds the programs from the current sources (SURFMEND_SHADER_DIR). On failure the old
    //! programs stay and the error is returned; empty on success.
    std::string reload();

    //! Draws into the current viewport (the caller sets glViewport and clears).
    //! With \p coarse (the camera is moving) a cache with a coarse stand-in draws that instead of
    //! the surface, and no wireframe.
    void draw(const MeshCache& cache, const Camera& camera, const ViewOptions& options, bool coarse = false) const;
    //! Draws only facets [first, first + count) with their wire (MeshCache::draw_wire_range()),
    //! on top of what the framebuffer holds (colour and depth of the facets before \p first):
    //! drawing a surface a part per frame gives the picture draw() gives. With \p last (the
    //! part ends the surface) the other edge sets, corners and the selection are drawn too.
    //! \pre cache.has_wire_ranges() when options.wireframe.
    void draw_part(const MeshCache& cache, const Camera& camera, const ViewOptions& options, std::size_t first,
                   std::size_t count, bool last) const;

private:
    struct Programs
    {
        Program mesh, lines;
        GLint mesh_mvp = -1, mesh_view = -1, mesh_front = -1, mesh_back = -1;
        GLint mesh_degenerate = -1, mesh_duplicate = -1, mesh_selected = -1;
        GLint mesh_color_mode = -1, mesh_deviation_max = -1;
        GLint mesh_stage_flagged = -1, mesh_stage_changed = -1;
        GLint lines_mvp = -1, lines_color = -1, lines_depth_bias = -1;
    };
    static Programs build();
    //! draw() and draw_part(): \p count = all facets from 0 for draw().
    void draw_facets(const MeshCache& cache, const Camera& camera, const ViewOptions& options, bool coarse,
                     std::size_t first, std::size_t count, bool whole, bool last) const;
    void draw_edge_set(const MeshCache& cache, EdgeKind kind, const glm::vec3& color,
                       bool hidden_too) const;

    Programs programs_;
    float highlight_width_ = 1.0f; //!< line width for flagged edges, within the driver's range
    float max_line_width_ = 1.0f;
};

} // namespace app::render
