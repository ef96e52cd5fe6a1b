#include "viewer/render/mesh_cache.h"

#include <algorithm>
#include <cstdint>
#include <tuple>
#include <vector>

namespace app::render {

namespace {

template <class T>
void upload_array(GLenum target, const Buffer& buffer, const std::vector<T>& data)
{
    glBindBuffer(target, buffer.id());
    glBufferData(target, static_cast<GLsizeiptr>(data.size() * sizeof(T)),
                 data.empty() ? nullptr : data.data(), GL_STATIC_DRAW);
}

void float3_attribute(GLuint location, const Buffer& buffer)
{
    glBindBuffer(GL_ARRAY_BUFFER, buffer.id());
    glEnableVertexAttribArray(location);
    glVertexAttribPointer(location, 3, GL_FLOAT, GL_FALSE, sizeof(glm::vec3), nullptr);
}

//! The surface layout shared by the full surface and its coarse stand-in: 0 positions,
//! 1 normals, 2 flags (integer). Leaves \p vao bound.
void surface_attributes(const VertexArray& vao, const Buffer& positions, const Buffer& normals, const Buffer& flags)
{
    glBindVertexArray(vao.id());
    float3_attribute(0, positions);
    float3_attribute(1, normals);
    glBindBuffer(GL_ARRAY_BUFFER, flags.id());
    glEnableVertexAttribArray(2);
    glVertexAttribIPointer(2, 1, GL_UNSIGNED_INT, sizeof(std::uint32_t), nullptr);
}

//! A colour-map attribute of the bound VAO: \p values uploaded into \p buffer, or (null) the
//! constant 0 for a surface without maps.
void map_attribute(GLuint location, const Buffer& buffer, const std::vector<float>* values)
{
    if (values)
    {
        upload_array(GL_ARRAY_BUFFER, buffer, *values);
        glEnableVertexAttribArray(location);
        glVertexAttribPointer(location, 1, GL_FLOAT, GL_FALSE, sizeof(float), nullptr);
    }
    else
    {
        glDisableVertexAttribArray(location);
        glVertexAttrib1f(location, 0.0f);
    }
}

} // namespace

bool MeshCache::sync(const Document& document, const ViewOptions& view, const ModelPtr& before)
{
    const Model* model = document.model();
    const engine::StageReport* report = model ? stage_report_of(*model) : nullptr;
    const bool use_before = view.show_before && model && before;
    const bool with_overlay = view.stage_overlay && report;
    if (document.revision() == revision_ && use_before == showing_before_ && with_overlay == overlay_on_)
        return false;
    revision_ = document.revision();
    showing_before_ = use_before;
    overlay_on_ = with_overlay;
    overlay_ = {};
    shown_ = use_before ? before : document.share_model();
    // Vertex ids of the highlight must stay within the vertex buffer: to_draw_data() uploads all.
    if (!use_before && !with_overlay && document.draw_data())
    {
        upload(*document.draw_data());
        return true;
    }
    DrawData data;
    if (!use_before && document.draw_data())
        data = *document.draw_data();
    else if (shown_)
    {
        data = to_draw_data(shown_->surface, &shown_->diagnosis.report);
        add_model_draw_data(data, *shown_);
    }
    if (use_before) // same place on screen as the stage's output
        rebase(data, document.draw_data() ? document.draw_data()->origin : draw_origin(model->surface));
    if (with_overlay)
        overlay_ = add_stage_overlay(data, shown_->surface, *report, use_before ? OverlaySide::Before : OverlaySide::After,
                                     &model->surface);
    upload(data);
    return true;
}

void MeshCache::show(const DrawData& data, std::uint64_t tag)
{
    revision_ = tag;
    showing_before_ = overlay_on_ = false;
    overlay_ = {};
    shown_ = nullptr;
    upload(data);
}

void MeshCache::sync_groups(ColorMode mode)
{
    if (!surface_vao_ || !is_group_mode(mode) || mode == groups_mode_ || !shown_ ||
        shown_->surface.facet_count() * 3 != corner_count_)
        return;
    const FacetGroups groups = facet_groups(shown_->surface, mode);
    std::vector<glm::vec3> colors(corner_count_);
    for (std::size_t f = 0; f < groups.facet_group.size(); ++f)
        colors[3 * f] = colors[3 * f + 1] = colors[3 * f + 2] = group_color(groups.facet_group[f]);
    upload_array(GL_ARRAY_BUFFER, corner_group_color_, colors);
    glBindVertexArray(surface_vao_.id());
    float3_attribute(5, corner_group_color_);
    if (has_lod())
    {
        upload_array(GL_ARRAY_BUFFER, lod_group_color_, gather_lod(colors));
        glBindVertexArray(lod_vao_.id());
        float3_attribute(5, lod_group_color_);
    }
    glBindVertexArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    groups_mode_ = mode;
    group_count_ = groups.count;
    ++generation_;
}

void MeshCache::upload(const DrawData& data)
{
    ++generation_;
    static_assert(sizeof(glm::vec3) == 3 * sizeof(float), "tightly packed vertex arrays");
    if (!surface_vao_)
    {
        surface_vao_ = VertexArray::create();
        corner_positions_ = Buffer::create();
        corner_normals_ = Buffer::create();
        corner_flags_ = Buffer::create();
        corner_deviation_ = Buffer::create();
        corner_min_angle_ = Buffer::create();
        corner_group_color_ = Buffer::create();
        lines_vao_ = VertexArray::create();
        vertex_positions_ = Buffer::create();
        line_indices_ = Buffer::create();

        surface_attributes(surface_vao_, corner_positions_, corner_normals_, corner_flags_);

        glBindVertexArray(lines_vao_.id());
        float3_attribute(0, vertex_positions_);
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, line_indices_.id()); // recorded in the VAO

        highlight_vao_ = VertexArray::create();
        highlight_indices_ = Buffer::create();
        glBindVertexArray(highlight_vao_.id());
        float3_attribute(0, vertex_positions_);
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, highlight_indices_.id());
        glBindVertexArray(0);
    }

    // glBufferData on the same names re-specifies the storage; the VAOs keep pointing at them.
    upload_array(GL_ARRAY_BUFFER, corner_positions_, data.corner_positions);
    upload_array(GL_ARRAY_BUFFER, corner_normals_, data.corner_normals);
    upload_array(GL_ARRAY_BUFFER, corner_flags_, data.corner_flags);
    // Colour-map values: arrays for a mesher result, a constant 0 for anything else.
    has_maps_ = data.corner_deviation.size() == data.corner_positions.size() &&
                data.corner_min_angle.size() == data.corner_positions.size() && !data.corner_positions.empty();
    max_deviation_ = 0.0f;
    glBindVertexArray(surface_vao_.id());
    map_attribute(3, corner_deviation_, has_maps_ ? &data.corner_deviation : nullptr);
    map_attribute(4, corner_min_angle_, has_maps_ ? &data.corner_min_angle : nullptr);
    // Group colours: computed on demand by sync_groups() for the new surface.
    glDisableVertexAttribArray(5);
    glVertexAttrib3f(5, 0.0f, 0.0f, 0.0f);
    groups_mode_ = ColorMode::Shaded;
    group_count_ = 0;
    glBindVertexArray(0);
    if (has_maps_)
        max_deviation_ = data.deviation_scale;
    upload_array(GL_ARRAY_BUFFER, vertex_positions_, data.vertex_positions);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    glBindVertexArray(lines_vao_.id());
    // The corner points ride at the end of the line index buffer (one element buffer per VAO).
    if (data.corner_points.empty())
        upload_array(GL_ELEMENT_ARRAY_BUFFER, line_indices_, data.line_indices);
    else
    {
        std::vector<std::uint32_t> indices = data.line_indices;
        indices.insert(indices.end(), data.corner_points.begin(), data.corner_points.end());
        upload_array(GL_ELEMENT_ARRAY_BUFFER, line_indices_, indices);
    }
    glBindVertexArray(0);
    corner_first_ = data.line_indices.size();
    corner_points_ = data.corner_points.size();

    corner_count_ = data.corner_positions.size();
    base_flags_ = data.corner_flags;
    vertex_count_ = data.vertex_positions.size();
    selection_change_ = ~std::uint64_t{0}; // the next sync_selection() re-uploads
    highlight_edges_ = highlight_points_ = selected_facets_ = 0;
    for (std::size_t k = 0; k < edge_kind_count; ++k)
    {
        line_first_[k] = data.line_offsets[k];
        line_counts_[k] = data.line_offsets[k + 1] - data.line_offsets[k];
    }
    bbox_min_ = data.bbox_min;
    bbox_max_ = data.bbox_max;
    origin_ = data.origin;
    upload_lod(data);
}

template <class T>
std::vector<T> MeshCache::gather_lod(const std::vector<T>& corner_values) const
{
    std::vector<T> out(lod_corner_count_);
    for (std::size_t f = 0; f < lod_source_.size(); ++f)
    {
        const std::size_t corner = 3 * std::size_t{lod_source_[f]};
        const T value = corner < corner_values.size() ? corner_values[corner] : T{};
        out[3 * f] = out[3 * f + 1] = out[3 * f + 2] = value;
    }
    return out;
}

void MeshCache::upload_lod(const DrawData& data)
{
    const LodSurface* lod = data.lod.get();
    if (!lod || lod->corner_positions.size() != 3 * lod->source_facet.size())
    {
        lod_corner_count_ = 0;
        lod_source_.clear();
        return;
    }
    if (!lod_vao_)
    {
        lod_vao_ = VertexArray::create();
        lod_positions_ = Buffer::create();
        lod_normals_ = Buffer::create();
        lod_flags_ = Buffer::create();
        lod_deviation_ = Buffer::create();
        lod_min_angle_ = Buffer::create();
        lod_group_color_ = Buffer::create();
        surface_attributes(lod_vao_, lod_positions_, lod_normals_, lod_flags_);
        glBindVertexArray(0);
    }
    lod_source_ = lod->source_facet;
    lod_corner_count_ = lod->corner_positions.size();
    upload_array(GL_ARRAY_BUFFER, lod_positions_, lod->corner_positions);
    upload_array(GL_ARRAY_BUFFER, lod_normals_, lod->corner_normals);
    upload_array(GL_ARRAY_BUFFER, lod_flags_, gather_lod(data.corner_flags));
    glBindVertexArray(lod_vao_.id());
    const std::vector<float> deviation = has_maps_ ? gather_lod(data.corner_deviation) : std::vector<float>{};
    const std::vector<float> min_angle = has_maps_ ? gather_lod(data.corner_min_angle) : std::vector<float>{};
    map_attribute(3, lod_deviation_, has_maps_ ? &deviation : nullptr);
    map_attribute(4, lod_min_angle_, has_maps_ ? &min_angle : nullptr);
    glDisableVertexAttribArray(5);
    glVertexAttrib3f(5, 0.0f, 0.0f, 0.0f);
    glBindVertexArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
}

void MeshCache::sync_selection(const Selection& selection, std::uint64_t document_revision)
{
    if (!surface_vao_ || selection.change == selection_change_)
        return;
    selection_change_ = selection.change;
    ++generation_;
    // The selection's ids are the document's: not drawn on the stage's input.
    const bool current = selection.revision == document_revision && document_revision == revision_ && !showing_before_;
    std::vector<std::uint32_t> flags = base_flags_;
    selected_facets_ = 0;
    std::vector<std::uint32_t> indices;
    if (current)
    {
        const std::size_t facets = flags.size() / 3;
        for (const auto f : selection.facets)
            if (f < facets)
            {
                ++selected_facets_;
                for (std::size_t c = 0; c < 3; ++c)
                    flags[3 * std::size_t{f} + c] |= facet_selected;
            }
        indices = selection.edge_pairs;
        if (selection.edge)
        {
            indices.push_back(selection.edge->first);
            indices.push_back(selection.edge->second);
        }
        indices.resize(indices.size() & ~std::size_t{1});
        for (std::size_t i = 0; i < indices.size(); i += 2)
            if (indices[i] >= vertex_count_ || indices[i + 1] >= vertex_count_)
                indices[i] = indices[i + 1] = 0; // out of range: drawn as nothing (zero length)
    }
    highlight_edges_ = indices.size();
    if (current)
    {
        for (const auto v : selection.vertices)
            if (v < vertex_count_)
                indices.push_back(v);
        if (selection.vertex && *selection.vertex < vertex_count_)
            indices.push_back(*selection.vertex);
    }
    highlight_points_ = indices.size() - highlight_edges_;
    upload_array(GL_ARRAY_BUFFER, corner_flags_, flags);
    if (has_lod())
        upload_array(GL_ARRAY_BUFFER, lod_flags_, gather_lod(flags));
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    glBindVertexArray(highlight_vao_.id());
    upload_array(GL_ELEMENT_ARRAY_BUFFER, highlight_indices_, indices);
    glBindVertexArray(0);
}

void MeshCache::draw_highlight_edges() const
{
    if (highlight_edges_ == 0)
        return;
    glBindVertexArray(highlight_vao_.id());
    glDrawElements(GL_LINES, static_cast<GLsizei>(highlight_edges_), GL_UNSIGNED_INT, nullptr);
    glBindVertexArray(0);
}

void MeshCache::draw_highlight_points() const
{
    if (highlight_points_ == 0)
        return;
    glBindVertexArray(highlight_vao_.id());
    const auto offset = static_cast<std::uintptr_t>(highlight_edges_ * sizeof(std::uint32_t));
    glDrawElements(GL_POINTS, static_cast<GLsizei>(highlight_points_), GL_UNSIGNED_INT,
                   reinterpret_cast<const void*>(offset));
    glBindVertexArray(0);
}

void MeshCache::draw_surface(bool coarse) const
{
    if (corner_count_ == 0)
        return;
    const bool lod = coarse && has_lod();
    glBindVertexArray(lod ? lod_vao_.id() : surface_vao_.id());
    glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(lod ? lod_corner_count_ : corner_count_));
    glBindVertexArray(0);
}

void MeshCache::draw_edges(EdgeKind kind) const
{
    const auto k = static_cast<std::size_t>(kind);
    if (line_counts_[k] == 0)
        return;
    glBindVertexArray(lines_vao_.id());
    const auto offset = static_cast<std::uintptr_t>(line_first_[k] * sizeof(std::uint32_t));
    glDrawElements(GL_LINES, static_cast<GLsizei>(line_counts_[k]), GL_UNSIGNED_INT,
                   reinterpret_cast<const void*>(offset));
    glBindVertexArray(0);
}

} // namespace app::render

namespace app::render {

void MeshCache::draw_corner_points() const
{
    if (corner_points_ == 0)
        return;
    glBindVertexArray(lines_vao_.id());
    glDrawElements(GL_POINTS, static_cast<GLsizei>(corner_points_), GL_UNSIGNED_INT,
                   reinterpret_cast<const void*>(corner_first_ * sizeof(std::uint32_t)));
    glBindVertexArray(0);
}

} // namespace app::render
