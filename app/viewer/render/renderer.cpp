#include "viewer/render/renderer.h"

#include <algorithm>

#include <glm/gtc/type_ptr.hpp>

#include "viewer/render/shaders.h"

namespace app::render {

namespace {
// In NDC depth units (range 2). The camera's near/far planes hug the model (camera.cpp), so
// this is a small fraction of the model's depth.
constexpr float line_depth_bias = 2e-4f;
} // namespace

Renderer::Renderer() : programs_(build())
{
    // Wide lines are optional in a core profile (and an error in a forward-compatible one).
    GLint flags = 0;
    glGetIntegerv(GL_CONTEXT_FLAGS, &flags);
    GLfloat range[2] = {1.0f, 1.0f};
    glGetFloatv(GL_ALIASED_LINE_WIDTH_RANGE, range);
    if ((flags & GL_CONTEXT_FLAG_FORWARD_COMPATIBLE_BIT) == 0)
    {
        highlight_width_ = std::clamp(2.0f, 1.0f, std::max(range[1], 1.0f));
        max_line_width_ = std::max(range[1], 1.0f);
    }
}

Renderer::Programs Renderer::build()
{
    Programs p;
    p.mesh = build_program("mesh.vert.glsl", "mesh.frag.glsl");
    p.lines = build_program("lines.vert.glsl", "lines.frag.glsl");
    const GLuint mesh = p.mesh.id();
    p.mesh_mvp = glGetUniformLocation(mesh, "u_mvp");
    p.mesh_view = glGetUniformLocation(mesh, "u_view");
    p.mesh_front = glGetUniformLocation(mesh, "u_front_color");
    p.mesh_back = glGetUniformLocation(mesh, "u_back_color");
    p.mesh_degenerate = glGetUniformLocation(mesh, "u_degenerate_color");
    p.mesh_duplicate = glGetUniformLocation(mesh, "u_duplicate_color");
    p.mesh_selected = glGetUniformLocation(mesh, "u_selected_color");
    p.mesh_color_mode = glGetUniformLocation(mesh, "u_color_mode");
    p.mesh_stage_flagged = glGetUniformLocation(mesh, "u_stage_flagged_color");
    p.mesh_stage_changed = glGetUniformLocation(mesh, "u_stage_changed_color");
    p.mesh_deviation_max = glGetUniformLocation(mesh, "u_deviation_max");
    p.lines_mvp = glGetUniformLocation(p.lines.id(), "u_mvp");
    p.lines_color = glGetUniformLocation(p.lines.id(), "u_color");
    p.lines_depth_bias = glGetUniformLocation(p.lines.id(), "u_depth_bias");
    return p;
}

std::string Renderer::reload()
{
    try
    {
        programs_ = build();
        return {};
    }
    catch (const ShaderError& e)
    {
        return e.what();
    }
}

void Renderer::draw(const MeshCache& cache, const Camera& camera, const ViewOptions& options, bool coarse) const
{
    draw_facets(cache, camera, options, coarse, 0, cache.facet_count(), true, true);
}

void Renderer::draw_part(const MeshCache& cache, const Camera& camera, const ViewOptions& options, std::size_t first,
                         std::size_t count, bool last) const
{
    draw_facets(cache, camera, options, false, first, count, false, last);
}

void Renderer::draw_facets(const MeshCache& cache, const Camera& camera, const ViewOptions& options, bool coarse,
                           std::size_t first, std::size_t count, bool whole, bool last) const
{
    coarse = coarse && cache.has_lod();
    if (cache.empty())
        return;
    const glm::mat4 view = camera.view();
    const glm::mat4 mvp = camera.projection() * view;

    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LEQUAL);
    glDepthMask(GL_TRUE);
    glDisable(GL_CULL_FACE); // two-sided: back faces are drawn in their own colour
    glDisable(GL_BLEND);
    glDisable(GL_POLYGON_OFFSET_FILL); // the edges carry the depth bias (lines.vert.glsl)

    glUseProgram(programs_.mesh.id());
    glUniformMatrix4fv(programs_.mesh_mvp, 1, GL_FALSE, glm::value_ptr(mvp));
    glUniformMatrix4fv(programs_.mesh_view, 1, GL_FALSE, glm::value_ptr(view));
    glUniform3fv(programs_.mesh_front, 1, glm::value_ptr(palette::front_face));
    glUniform3fv(programs_.mesh_back, 1, glm::value_ptr(palette::back_face));
    glUniform3fv(programs_.mesh_degenerate, 1, glm::value_ptr(palette::degenerate_facet));
    glUniform3fv(programs_.mesh_duplicate, 1, glm::value_ptr(palette::duplicate_facet));
    glUniform3fv(programs_.mesh_selected, 1, glm::value_ptr(palette::selection));
    glUniform3fv(programs_.mesh_stage_flagged, 1, glm::value_ptr(palette::stage_flagged));
    glUniform3fv(programs_.mesh_stage_changed, 1, glm::value_ptr(palette::stage_changed));
    ColorMode mode = options.color_mode;
    if (is_group_mode(mode) ? !cache.has_groups(mode) : !cache.has_color_maps())
        mode = ColorMode::Shaded;
    glUniform1i(programs_.mesh_color_mode, static_cast<GLint>(mode));
    glUniform1f(programs_.mesh_deviation_max,
                options.deviation_max > 0.0f ? options.deviation_max : cache.max_deviation());
    if (whole)
        cache.draw_surface(coarse);
    else
        cache.draw_surface_range(first, count);

    glUseProgram(programs_.lines.id());
    glUniformMatrix4fv(programs_.lines_mvp, 1, GL_FALSE, glm::value_ptr(mvp));
    glUniform1f(programs_.lines_depth_bias, line_depth_bias);
    glEnable(GL_BLEND);
    glBlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    glDepthMask(GL_FALSE);
    if (options.wireframe && !coarse)
    {
        glLineWidth(1.0f);
        const glm::vec4 color(palette::wire, palette::wire_alpha);
        glUniform4fv(programs_.lines_color, 1, glm::value_ptr(color));
        if (whole)
            cache.draw_edges(EdgeKind::Wire);
        else
            cache.draw_wire_range(first, count);
    }
    if (!last)
    {
        glDepthMask(GL_TRUE);
        glDepthFunc(GL_LESS);
        glDisable(GL_BLEND);
        glDisable(GL_DEPTH_TEST);
        glUseProgram(0);
        return;
    }
    glLineWidth(highlight_width_);
    if (options.inconsistent_edges)
        draw_edge_set(cache, EdgeKind::Inconsistent, palette::inconsistent_edge, options.hidden_edges);
    if (options.boundary_edges)
        draw_edge_set(cache, EdgeKind::Boundary, palette::boundary_edge, options.hidden_edges);
    if (options.nonmanifold_edges)
        draw_edge_set(cache, EdgeKind::NonManifold, palette::nonmanifold_edge, options.hidden_edges);
    if (options.degenerate_facets)
        draw_edge_set(cache, EdgeKind::Degenerate, palette::degenerate_facet, options.hidden_edges);
    if (options.intersection_curves)
        draw_edge_set(cache, EdgeKind::Intersection, palette::intersection_curve, options.hidden_edges);
    if (options.stage_overlay)
    {
        draw_edge_set(cache, EdgeKind::StageFlagged, palette::stage_flagged, options.hidden_edges);
        draw_edge_set(cache, EdgeKind::StageChanged, palette::stage_changed, options.hidden_edges);
    }
    if (options.feature_edges)
    {
        draw_edge_set(cache, EdgeKind::Feature, palette::feature_edge, false);
        glDepthFunc(GL_LEQUAL);
        const glm::vec4 corner(palette::corner, 1.0f);
        glUniform4fv(programs_.lines_color, 1, glm::value_ptr(corner));
        glPointSize(6.0f);
        cache.draw_corner_points();
        glPointSize(1.0f);
    }

    // The selection's edges and vertices on top of everything (always visible).
    glDepthFunc(GL_ALWAYS);
    const glm::vec4 selected(palette::selection, 1.0f);
    glUniform4fv(programs_.lines_color, 1, glm::value_ptr(selected));
    glLineWidth(std::max(highlight_width_, std::min(3.0f, max_line_width_)));
    cache.draw_highlight_edges();
    glPointSize(7.0f);
    cache.draw_highlight_points();
    glPointSize(1.0f);

    glLineWidth(1.0f);
    glDepthMask(GL_TRUE);
    glDepthFunc(GL_LESS);
    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
    glUseProgram(0);
}

void Renderer::draw_edge_set(const MeshCache& cache, EdgeKind kind, const glm::vec3& color,
                             bool hidden_too) const
{
    if (cache.edge_count(kind) == 0)
        return;
    if (hidden_too)
    {
        // The part behind the surface, dimmed.
        glDepthFunc(GL_GREATER);
        const glm::vec4 dim(color, palette::hidden_alpha);
        glUniform4fv(programs_.lines_color, 1, glm::value_ptr(dim));
        cache.draw_edges(kind);
    }
    glDepthFunc(GL_LEQUAL);
    const glm::vec4 full(color, 1.0f);
    glUniform4fv(programs_.lines_color, 1, glm::value_ptr(full));
    cache.draw_edges(kind);
}

} // namespace app::render
