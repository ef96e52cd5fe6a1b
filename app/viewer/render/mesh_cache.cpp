#include "viewer/render/mesh_cache.h"

#include <algorithm>
#include <chrono>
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
        if (prepare_job_)
            retired_jobs_.push_back(std::move(prepare_job_));
        if (!begin_delta(document.draw_data()))
            begin(document.draw_data(), 0, 0, 0);
        return true;
    }
    // The arrays with the overlay (a copy of the document's) or of the stage's input: built here
    // for a small surface, on a worker for a large one (a copy of 2 M facets' arrays, or their
    // build, would block a frame for seconds); pump() uploads them once they are ready.
    auto prepare = [document_draw = document.draw_data(), shown = shown_, model = document.share_model(), use_before,
                    with_overlay](engine::Progress&) {
        Prepared out;
        auto data = std::make_shared<DrawData>();
        if (!use_before && document_draw)
        {
            *data = *document_draw;
            data->delta.reset(); // the overlay changes the copy
        }
        else if (shown)
        {
            *data = to_draw_data(shown->surface, &shown->diagnosis.report);
            add_model_draw_data(*data, *shown);
        }
        if (use_before) // same place on screen as the stage's output
            rebase(*data, document_draw ? document_draw->origin : draw_origin(model->surface));
        if (with_overlay)
            if (const engine::StageReport* stage = stage_report_of(*model))
                out.overlay = add_stage_overlay(*data, shown->surface, *stage,
                                                use_before ? OverlaySide::Before : OverlaySide::After, &model->surface);
        out.data = std::move(data);
        return out;
    };
    if (prepare_job_)
        retired_jobs_.push_back(std::move(prepare_job_)); // its result is not wanted any more
    const std::size_t facets = shown_ ? shown_->surface.facet_count() : 0;
    if (facets < async_prepare_min_facets)
    {
        Prepared ready = prepare(engine::no_progress());
        overlay_ = ready.overlay;
        begin(std::move(ready.data), 0, 0, 0);
        return true;
    }
    prepare_job_ = std::make_unique<Job<Prepared>>(std::move(prepare));
    if (const DrawData* d = document.draw_data().get())
    {
        // Known at once, near enough, so the camera can be fitted while the worker builds.
        bbox_min_ = d->bbox_min;
        bbox_max_ = d->bbox_max;
        origin_ = d->origin;
    }
    return true;
}

bool MeshCache::take_prepared()
{
    retired_jobs_.erase(std::remove_if(retired_jobs_.begin(), retired_jobs_.end(),
                                       [](const std::unique_ptr<Job<Prepared>>& job) { return job->is_ready(); }),
                        retired_jobs_.end());
    if (!prepare_job_)
        return true;
    if (!prepare_job_->is_ready())
        return false;
    Prepared ready;
    try
    {
        ready = prepare_job_->take();
    }
    catch (const std::exception&)
    {
        ready.data = std::make_shared<DrawData>(); // nothing to draw rather than a crash
    }
    prepare_job_.reset();
    overlay_ = ready.overlay;
    begin(std::move(ready.data), 0, 0, 0);
    return true;
}

void MeshCache::show(std::shared_ptr<const DrawData> data, std::uint64_t tag, std::size_t unchanged_facets,
                     std::size_t unchanged_vertices, std::size_t unchanged_lines)
{
    if (prepare_job_)
        retired_jobs_.push_back(std::move(prepare_job_));
    revision_ = tag;
    showing_before_ = overlay_on_ = false;
    overlay_ = {};
    shown_ = nullptr;
    begin(std::move(data), unchanged_facets, unchanged_vertices, unchanged_lines);
}

std::size_t MeshCache::unchanged_facets_since(std::uint64_t generation) const
{
    if (generation < history_start_ || generation > generation_)
        return 0;
    std::size_t kept = facet_count();
    for (const auto& [g, facets] : kept_since_)
        if (g > generation)
            kept = std::min(kept, facets);
    return kept;
}

bool MeshCache::begin_delta(const std::shared_ptr<const DrawData>& data)
{
    // Only onto the arrays whose upload finished last, as they were given (no overlay copy).
    const DrawDelta* delta = data->delta.get();
    if (!delta || pending_ || has_maps_ || !data->corner_points.empty() || corner_points_ > 0 ||
        delta->base.owner_before(drawn_) || drawn_.owner_before(delta->base) || drawn_uncertain_)
        return false;
    const std::size_t facets = data->facet_count();
    const std::size_t first_dirty = delta->facets.empty() ? facets : delta->facets.front().first;
    std::vector<std::uint32_t> keep_selected = std::move(drawn_selected_);
    begin(data, first_dirty, vertex_count_, delta->first_line);
    // The kept chunks still hold the old selection bits: sync_selection() clears them.
    drawn_selected_ = std::move(keep_selected);
    pending_chunk_list_.clear();
    for (const auto& [first, last] : delta->facets)
        for (std::size_t c = first / chunk_facets; c <= (last - 1) / chunk_facets; ++c)
            if (pending_chunk_list_.empty() || pending_chunk_list_.back() < c)
                pending_chunk_list_.push_back(c);
    // Facets removed at the end: the new last chunk holds fewer corners than before.
    const std::size_t old_facets = chunks_.empty() ? 0 : (chunks_.size() - 1) * chunk_facets + chunks_.back().corners / 3;
    if (facets > 0 && facets < old_facets)
    {
        const std::size_t last = (facets - 1) / chunk_facets;
        if (pending_chunk_list_.empty() || pending_chunk_list_.back() < last)
            pending_chunk_list_.push_back(last);
    }
    pending_chunk_ = std::min(first_dirty / chunk_facets, pending_chunk_list_.empty() ? first_dirty / chunk_facets
                                                                                       : pending_chunk_list_.front());
    pending_list_pos_ = 0;
    pending_vertex_list_ = delta->vertices;
    // What is left to give GL: the listed chunks, the moved and new vertices, the lines, the stand-in.
    constexpr std::size_t corner_bytes = 2 * sizeof(glm::vec3) + sizeof(std::uint32_t);
    pending_total_bytes_ = (pending_vertex_list_.size() + data->vertex_positions.size() - pending_vertices_from_) *
                               sizeof(glm::vec3) +
                           (data->line_indices.size() - pending_line_chunk_ * line_chunk_indices) * sizeof(std::uint32_t);
    for (const auto c : pending_chunk_list_)
    {
        const std::size_t end = std::min(facets, (c + 1) * chunk_facets), from = std::max(c * chunk_facets, first_dirty);
        pending_total_bytes_ += (end > from ? end - from : 0) * 3 * corner_bytes;
    }
    if (data->lod)
        pending_total_bytes_ += data->lod->corner_positions.size() *
                                (delta->lod_kept ? sizeof(std::uint32_t) : corner_bytes);
    ++delta_uploads_;
    pending_delta_ = true;
    return true;
}

void MeshCache::make_shared_objects()
{
    if (vertex_positions_)
        return;
    vertex_positions_ = Buffer::create();
    highlight_vao_ = VertexArray::create();
    highlight_indices_ = Buffer::create();
    glBindVertexArray(highlight_vao_.id());
    float3_attribute(0, vertex_positions_);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, highlight_indices_.id());
    glBindVertexArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
}

void MeshCache::begin(std::shared_ptr<const DrawData> data, std::size_t keep_facets, std::size_t keep_vertices,
                      std::size_t keep_lines)
{
    static_assert(sizeof(glm::vec3) == 3 * sizeof(float), "tightly packed vertex arrays");
    make_shared_objects();
    const bool maps = data->corner_deviation.size() == data->corner_positions.size() &&
                      data->corner_min_angle.size() == data->corner_positions.size() && !data->corner_positions.empty();
    // What is in the buffers is the last arrays given, where their upload got to: a new upload
    // that interrupts one keeps only what both agree on.
    if (pending_)
    {
        keep_facets = std::min(keep_facets, pending_chunk_ * chunk_facets);
        keep_lines = std::min(keep_lines, pending_line_chunk_ * line_chunk_indices);
        if (!pending_vertices_done_)
            keep_vertices = std::min(keep_vertices, pending_vertices_from_);
    }
    if (maps != has_maps_)
        keep_facets = 0; // the chunks' attribute layout changes
    const std::size_t facets = data->facet_count();
    keep_facets = std::min({keep_facets, facets, corner_count_ / 3});
    keep_vertices = std::min({keep_vertices, data->vertex_positions.size(), vertex_count_});
    pending_line_indices_.clear();
    if (!data->corner_points.empty())
    {
        pending_line_indices_ = data->line_indices;
        pending_line_indices_.insert(pending_line_indices_.end(), data->corner_points.begin(), data->corner_points.end());
        keep_lines = 0;
    }
    const std::size_t lines = data->line_indices.size() + data->corner_points.size();
    keep_lines = std::min({keep_lines, data->line_indices.size(), line_index_count_});

    pending_ = std::move(data);
    pending_chunk_list_.clear();
    pending_list_pos_ = 0;
    pending_vertex_list_.clear();
    drawn_uncertain_ = true; // until finish_upload(): the buffers hold a mix
    pending_delta_ = false;
    const DrawData& d = *pending_;
    pending_keep_facets_ = keep_facets;
    pending_chunk_ = keep_facets / chunk_facets;
    pending_chunk_end_ = (facets + chunk_facets - 1) / chunk_facets;
    pending_line_chunk_ = keep_lines / line_chunk_indices;
    pending_line_chunk_end_ = (lines + line_chunk_indices - 1) / line_chunk_indices;
    pending_vertices_from_ = keep_vertices;
    pending_vertices_done_ = false;
    pending_lod_done_ = false;
    pending_done_bytes_ = 0;
    pending_total_bytes_ = (d.vertex_positions.size() - keep_vertices) * sizeof(glm::vec3) +
                           (facets - pending_chunk_ * chunk_facets) * 3 *
                               (2 * sizeof(glm::vec3) + sizeof(std::uint32_t) + (maps ? 2 * sizeof(float) : 0)) +
                           (lines - pending_line_chunk_ * line_chunk_indices) * sizeof(std::uint32_t);
    if (d.lod)
        pending_total_bytes_ += d.lod->corner_positions.size() * (2 * sizeof(glm::vec3) + sizeof(std::uint32_t));

    // Known at once (the camera is fitted to the box while the buffers fill).
    corner_count_ = d.corner_positions.size();
    has_maps_ = maps;
    max_deviation_ = maps ? d.deviation_scale : 0.0f;
    bbox_min_ = d.bbox_min;
    bbox_max_ = d.bbox_max;
    origin_ = d.origin;
    flags_source_ = pending_; // no copy of the flags: the arrays are immutable
    drawn_selected_.clear(); // the new chunks are uploaded without selection bits
    groups_mode_ = ColorMode::Shaded; // computed on demand by sync_groups() for the new surface
    group_count_ = 0;
    selection_change_ = ~std::uint64_t{0}; // the next sync_selection() re-uploads
    highlight_edges_ = highlight_points_ = selected_facets_ = 0;
    if (chunks_.size() < pending_chunk_end_)
        chunks_.resize(pending_chunk_end_);
    if (line_chunks_.size() < pending_line_chunk_end_)
        line_chunks_.resize(pending_line_chunk_end_);
}

std::size_t MeshCache::upload_vertices()
{
    const DrawData& d = *pending_;
    const std::size_t count = d.vertex_positions.size();
    std::size_t from = pending_vertices_from_;
    glBindBuffer(GL_ARRAY_BUFFER, vertex_positions_.id());
    if (count > vertex_capacity_ || from == 0)
    {
        // A growing preview gets room to grow into; anything else exactly its size.
        const std::size_t capacity = from > 0 ? std::max(count, 2 * vertex_capacity_) : count;
        glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(capacity * sizeof(glm::vec3)), nullptr, GL_STATIC_DRAW);
        vertex_capacity_ = capacity;
        from = 0;
    }
    std::size_t moved = 0;
    if (from > 0) // the moved vertices of an update (DrawDelta::vertices), in runs
        for (std::size_t i = 0; i < pending_vertex_list_.size();)
        {
            std::size_t j = i + 1;
            while (j < pending_vertex_list_.size() && pending_vertex_list_[j] == pending_vertex_list_[j - 1] + 1)
                ++j;
            const std::size_t v = pending_vertex_list_[i];
            if (v < from)
            {
                const std::size_t n = std::min(j - i, from - v);
                glBufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(v * sizeof(glm::vec3)),
                                static_cast<GLsizeiptr>(n * sizeof(glm::vec3)), d.vertex_positions.data() + v);
                moved += n;
            }
            i = j;
        }
    if (count > from)
        glBufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>(from * sizeof(glm::vec3)),
                        static_cast<GLsizeiptr>((count - from) * sizeof(glm::vec3)), d.vertex_positions.data() + from);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    pending_vertices_done_ = true;
    vertex_count_ = count;
    return (count - from + moved) * sizeof(glm::vec3);
}

std::size_t MeshCache::upload_chunk(std::size_t c)
{
    const DrawData& d = *pending_;
    constexpr std::size_t chunk_corners = 3 * chunk_facets;
    SurfaceChunk& chunk = chunks_[c];
    const std::size_t first = c * chunk_corners;
    const std::size_t end = std::min(d.corner_positions.size(), first + chunk_corners);
    // Corners of this chunk the buffers already hold (the kept prefix ends inside it).
    std::size_t from = first;
    if (chunk.vao && pending_keep_facets_ * 3 > first)
        from = std::min(pending_keep_facets_ * 3, end);
    std::size_t bytes = 0;
    auto sub = [&](const Buffer& buffer, const void* base, std::size_t size) {
        glBindBuffer(GL_ARRAY_BUFFER, buffer.id());
        glBufferSubData(GL_ARRAY_BUFFER, static_cast<GLintptr>((from - first) * size),
                        static_cast<GLsizeiptr>((end - from) * size), static_cast<const char*>(base) + from * size);
        bytes += (end - from) * size;
    };
    auto storage = [&](const Buffer& buffer, std::size_t size) {
        glBindBuffer(GL_ARRAY_BUFFER, buffer.id());
        glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(chunk_corners * size), nullptr, GL_STATIC_DRAW);
    };
    if (!chunk.vao)
    {
        chunk.vao = VertexArray::create();
        chunk.positions = Buffer::create();
        chunk.normals = Buffer::create();
        chunk.flags = Buffer::create();
        storage(chunk.positions, sizeof(glm::vec3));
        storage(chunk.normals, sizeof(glm::vec3));
        storage(chunk.flags, sizeof(std::uint32_t));
        surface_attributes(chunk.vao, chunk.positions, chunk.normals, chunk.flags);
        glBindVertexArray(0);
    }
    sub(chunk.positions, d.corner_positions.data(), sizeof(glm::vec3));
    sub(chunk.normals, d.corner_normals.data(), sizeof(glm::vec3));
    sub(chunk.flags, d.corner_flags.data(), sizeof(std::uint32_t));
    glBindVertexArray(chunk.vao.id());
    if (has_maps_)
    {
        if (!chunk.maps)
        {
            chunk.deviation = Buffer::create();
            chunk.min_angle = Buffer::create();
            storage(chunk.deviation, sizeof(float));
            storage(chunk.min_angle, sizeof(float));
            from = first; // new storage: all of it
            // Attribute 3 reads the deviation buffer (storage() left min_angle bound: every
            // vertex showed its min angle as a deviation, all red, until session 8).
            glBindBuffer(GL_ARRAY_BUFFER, chunk.deviation.id());
            glEnableVertexAttribArray(3);
            glVertexAttribPointer(3, 1, GL_FLOAT, GL_FALSE, sizeof(float), nullptr);
            glBindBuffer(GL_ARRAY_BUFFER, chunk.min_angle.id());
            glEnableVertexAttribArray(4);
            glVertexAttribPointer(4, 1, GL_FLOAT, GL_FALSE, sizeof(float), nullptr);
            chunk.maps = true;
        }
        sub(chunk.deviation, d.corner_deviation.data(), sizeof(float));
        sub(chunk.min_angle, d.corner_min_angle.data(), sizeof(float));
    }
    else
    {
        glDisableVertexAttribArray(3);
        glVertexAttrib1f(3, 0.0f);
        glDisableVertexAttribArray(4);
        glVertexAttrib1f(4, 0.0f);
        chunk.maps = false;
        chunk.deviation.reset();
        chunk.min_angle.reset();
    }
    glDisableVertexAttribArray(5); // group colours: sync_groups()
    glVertexAttrib3f(5, 0.0f, 0.0f, 0.0f);
    glBindVertexArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    chunk.corners = end - first;
    uploaded_facets_ += (end - from) / 3;
    return bytes;
}

std::size_t MeshCache::upload_line_chunk(std::size_t c)
{
    const DrawData& d = *pending_;
    const std::vector<std::uint32_t>& all = pending_line_indices_.empty() ? d.line_indices : pending_line_indices_;
    LineChunk& chunk = line_chunks_[c];
    const std::size_t first = c * line_chunk_indices;
    const std::size_t end = std::min(all.size(), first + line_chunk_indices);
    if (!chunk.vao)
    {
        chunk.vao = VertexArray::create();
        chunk.indices = Buffer::create();
        glBindVertexArray(chunk.vao.id());
        float3_attribute(0, vertex_positions_);
        glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, chunk.indices.id()); // recorded in the VAO
        glBufferData(GL_ELEMENT_ARRAY_BUFFER, static_cast<GLsizeiptr>(line_chunk_indices * sizeof(std::uint32_t)),
                     nullptr, GL_STATIC_DRAW);
    }
    else
        glBindVertexArray(chunk.vao.id());
    glBufferSubData(GL_ELEMENT_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>((end - first) * sizeof(std::uint32_t)),
                    all.data() + first);
    glBindVertexArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    chunk.count = end - first;
    return (end - first) * sizeof(std::uint32_t);
}

UploadStep MeshCache::pump(double budget_ms, std::size_t budget_bytes)
{
    UploadStep step;
    if (!take_prepared() || !pending_)
        return step;
    const auto start = std::chrono::steady_clock::now();
    auto spent = [&] {
        return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count() >= budget_ms ||
               step.bytes >= budget_bytes;
    };
    bool first = true;
    while (pending_ && (first || !spent()))
    {
        first = false;
        std::size_t bytes = 0;
        if (!pending_vertices_done_)
            bytes = upload_vertices();
        else if (pending_list_pos_ < pending_chunk_list_.size())
        {
            const std::size_t before = uploaded_facets_;
            bytes = upload_chunk(pending_chunk_list_[pending_list_pos_++]);
            step.facets += uploaded_facets_ - before;
        }
        else if (pending_chunk_list_.empty() && pending_chunk_ < pending_chunk_end_)
        {
            const std::size_t before = uploaded_facets_;
            bytes = upload_chunk(pending_chunk_++);
            step.facets += uploaded_facets_ - before;
        }
        else if (pending_line_chunk_ < pending_line_chunk_end_)
            bytes = upload_line_chunk(pending_line_chunk_++);
        else if (!pending_lod_done_)
        {
            const DrawData& d = *pending_;
            if (pending_delta_ && d.delta && d.delta->lod_kept && d.lod && lod_vao_ &&
                d.lod->corner_positions.size() == lod_corner_count_)
            {
                // An edit kept the stand-in's corners: only its flags (gathered again) go to GL.
                lod_source_ = d.lod->source_facet;
                upload_array(GL_ARRAY_BUFFER, lod_flags_, gather_lod(d.corner_flags));
                glBindBuffer(GL_ARRAY_BUFFER, 0);
                bytes = lod_corner_count_ * sizeof(std::uint32_t);
            }
            else
            {
                upload_lod(d);
                bytes = lod_corner_count_ * (2 * sizeof(glm::vec3) + sizeof(std::uint32_t));
            }
            pending_lod_done_ = true;
        }
        else
        {
            finish_upload();
            step.finished = true;
        }
        step.bytes += bytes;
        pending_done_bytes_ += bytes;
    }
    uploaded_bytes_ += step.bytes;
    return step;
}

void MeshCache::finish_upload()
{
    const DrawData& d = *pending_;
    chunks_.resize(pending_chunk_end_);
    line_chunks_.resize(pending_line_chunk_end_);
    line_index_count_ = d.line_indices.size();
    corner_first_ = d.line_indices.size();
    corner_points_ = d.corner_points.size();
    for (std::size_t k = 0; k < edge_kind_count; ++k)
    {
        line_first_[k] = d.line_offsets[k];
        line_counts_[k] = d.line_offsets[k + 1] - d.line_offsets[k];
    }
    wire_facet_offsets_ = d.wire_facet_offsets;
    drawn_ = pending_;
    drawn_uncertain_ = false;
    pending_chunk_list_.clear();
    pending_vertex_list_.clear();
    ++generation_;
    if (pending_keep_facets_ > 0)
        kept_since_.emplace_back(generation_, pending_keep_facets_);
    else
    {
        kept_since_.clear();
        history_start_ = generation_;
    }
    pending_.reset();
    pending_line_indices_.clear();
    pending_line_indices_.shrink_to_fit();
}

void MeshCache::sync_groups(ColorMode mode)
{
    if (pending() || chunks_.empty() || !is_group_mode(mode) || mode == groups_mode_ || !shown_ ||
        shown_->surface.facet_count() * 3 != corner_count_)
        return;
    // The groups need an edge table of the surface: on a worker for a large one.
    auto compute = [model = shown_, mode](engine::Progress&) {
        GroupColors out;
        const FacetGroups groups = facet_groups(model->surface, mode);
        out.colors.resize(3 * groups.facet_group.size());
        for (std::size_t f = 0; f < groups.facet_group.size(); ++f)
            out.colors[3 * f] = out.colors[3 * f + 1] = out.colors[3 * f + 2] = group_color(groups.facet_group[f]);
        out.count = groups.count;
        return out;
    };
    GroupColors ready;
    if (shown_->surface.facet_count() < async_prepare_min_facets)
        ready = compute(engine::no_progress());
    else
    {
        if (groups_job_ && (groups_job_mode_ != mode || groups_job_model_ != shown_))
            retired_groups_.push_back(std::move(groups_job_));
        retired_groups_.erase(std::remove_if(retired_groups_.begin(), retired_groups_.end(),
                                             [](const std::unique_ptr<Job<GroupColors>>& job) { return job->is_ready(); }),
                              retired_groups_.end());
        if (!groups_job_)
        {
            groups_job_ = std::make_unique<Job<GroupColors>>(std::move(compute));
            groups_job_mode_ = mode;
            groups_job_model_ = shown_;
        }
        if (!groups_job_->is_ready())
            return;
        try
        {
            ready = groups_job_->take();
        }
        catch (const std::exception&)
        {
        }
        groups_job_.reset();
        if (ready.colors.size() != corner_count_)
            return;
    }
    const std::vector<glm::vec3>& colors = ready.colors;
    for (std::size_t c = 0; c < chunks_.size(); ++c)
    {
        SurfaceChunk& chunk = chunks_[c];
        if (!chunk.group_color)
        {
            chunk.group_color = Buffer::create();
            glBindBuffer(GL_ARRAY_BUFFER, chunk.group_color.id());
            glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(3 * chunk_facets * sizeof(glm::vec3)), nullptr,
                         GL_STATIC_DRAW);
        }
        glBindBuffer(GL_ARRAY_BUFFER, chunk.group_color.id());
        glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(chunk.corners * sizeof(glm::vec3)),
                        colors.data() + c * 3 * chunk_facets);
        glBindVertexArray(chunk.vao.id());
        float3_attribute(5, chunk.group_color);
    }
    if (has_lod())
    {
        upload_array(GL_ARRAY_BUFFER, lod_group_color_, gather_lod(colors));
        glBindVertexArray(lod_vao_.id());
        float3_attribute(5, lod_group_color_);
    }
    glBindVertexArray(0);
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    groups_mode_ = mode;
    group_count_ = ready.count;
    ++generation_;
    kept_since_.clear();
    history_start_ = generation_;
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
    if (pending() || chunks_.empty() || selection.change == selection_change_)
        return;
    selection_change_ = selection.change;
    // The selection's ids are the document's: not drawn on the stage's input.
    const bool current = selection.revision == document_revision && document_revision == revision_ && !showing_before_;
    const std::size_t facets = facet_count();
    std::vector<std::uint32_t> selected;
    std::vector<std::uint32_t> indices;
    if (current)
    {
        for (const auto f : selection.facets)
            if (f < facets)
                selected.push_back(f);
        std::sort(selected.begin(), selected.end());
        selected.erase(std::unique(selected.begin(), selected.end()), selected.end());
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
    selected_facets_ = selected.size();
    const bool had_highlight = highlight_edges_ + highlight_points_ > 0;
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
    // Only the chunks with selected facets, now or before, go to GL again (no copy of the whole
    // flag array: a large model with nothing selected costs nothing here).
    std::vector<std::size_t> touched;
    for (const auto f : drawn_selected_)
        touched.push_back(f / chunk_facets);
    for (const auto f : selected)
        touched.push_back(f / chunk_facets);
    std::sort(touched.begin(), touched.end());
    touched.erase(std::unique(touched.begin(), touched.end()), touched.end());
    constexpr std::size_t chunk_corners = 3 * chunk_facets;
    const std::vector<std::uint32_t>& base_flags_ = flags_source_->corner_flags;
    std::vector<std::uint32_t> slice;
    for (const auto c : touched)
    {
        if (c >= chunks_.size())
            continue;
        const std::size_t first = c * chunk_corners, n = chunks_[c].corners;
        slice.assign(base_flags_.begin() + static_cast<std::ptrdiff_t>(first),
                     base_flags_.begin() + static_cast<std::ptrdiff_t>(first + n));
        const auto lo = std::lower_bound(selected.begin(), selected.end(), static_cast<std::uint32_t>(c * chunk_facets));
        for (auto it = lo; it != selected.end() && *it < (c + 1) * chunk_facets; ++it)
            for (std::size_t k = 0; k < 3; ++k)
                slice[3 * (*it - c * chunk_facets) + k] |= facet_selected;
        glBindBuffer(GL_ARRAY_BUFFER, chunks_[c].flags.id());
        glBufferSubData(GL_ARRAY_BUFFER, 0, static_cast<GLsizeiptr>(n * sizeof(std::uint32_t)), slice.data());
        uploaded_bytes_ += n * sizeof(std::uint32_t);
    }
    if (!touched.empty() && has_lod())
    {
        std::vector<std::uint32_t> lod_flags(lod_corner_count_);
        for (std::size_t f = 0; f < lod_source_.size(); ++f)
        {
            const std::uint32_t source = lod_source_[f];
            std::uint32_t flag = 3 * std::size_t{source} < base_flags_.size() ? base_flags_[3 * std::size_t{source}] : 0u;
            if (std::binary_search(selected.begin(), selected.end(), source))
                flag |= facet_selected;
            lod_flags[3 * f] = lod_flags[3 * f + 1] = lod_flags[3 * f + 2] = flag;
        }
        upload_array(GL_ARRAY_BUFFER, lod_flags_, lod_flags);
    }
    glBindBuffer(GL_ARRAY_BUFFER, 0);
    drawn_selected_ = std::move(selected);
    glBindVertexArray(highlight_vao_.id());
    upload_array(GL_ELEMENT_ARRAY_BUFFER, highlight_indices_, indices);
    glBindVertexArray(0);
    if (!touched.empty() || had_highlight || !indices.empty())
    {
        ++generation_;
        kept_since_.clear();
        history_start_ = generation_;
    }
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

void MeshCache::draw_surface(bool coarse, GLint first_facet_uniform) const
{
    if (corner_count_ == 0)
        return;
    if (coarse && has_lod() && !pending_)
    {
        glBindVertexArray(lod_vao_.id());
        glDrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(lod_corner_count_));
        glBindVertexArray(0);
        return;
    }
    draw_surface_range(0, facet_count(), first_facet_uniform);
}

void MeshCache::draw_surface_range(std::size_t first, std::size_t count, GLint first_facet_uniform) const
{
    // While an upload is under way: the chunks of the new arrays uploaded so far.
    const std::size_t chunks = pending_ ? pending_chunk_ : chunks_.size();
    const std::size_t end_facet = first + std::min(count, facet_count() - std::min(first, facet_count()));
    for (std::size_t c = first / chunk_facets; c < chunks && c * chunk_facets < end_facet; ++c)
    {
        const SurfaceChunk& chunk = chunks_[c];
        const std::size_t base = c * chunk_facets;
        const std::size_t a = std::max(first, base), b = std::min(end_facet, base + chunk.corners / 3);
        if (a >= b)
            continue;
        if (first_facet_uniform >= 0)
            glUniform1ui(first_facet_uniform, static_cast<GLuint>(base));
        glBindVertexArray(chunk.vao.id());
        glDrawArrays(GL_TRIANGLES, static_cast<GLint>(3 * (a - base)), static_cast<GLsizei>(3 * (b - a)));
    }
    glBindVertexArray(0);
}

void MeshCache::draw_indices(GLenum mode, std::size_t first, std::size_t count) const
{
    if (pending_ || count == 0)
        return; // the line chunks may hold another surface's indices until the upload ends
    const std::size_t end = first + count;
    for (std::size_t c = first / line_chunk_indices; c < line_chunks_.size() && c * line_chunk_indices < end; ++c)
    {
        const std::size_t base = c * line_chunk_indices;
        const std::size_t a = std::max(first, base), b = std::min(end, base + line_chunks_[c].count);
        if (a >= b)
            continue;
        glBindVertexArray(line_chunks_[c].vao.id());
        glDrawElements(mode, static_cast<GLsizei>(b - a), GL_UNSIGNED_INT,
                       reinterpret_cast<const void*>(static_cast<std::uintptr_t>((a - base) * sizeof(std::uint32_t))));
    }
    glBindVertexArray(0);
}

void MeshCache::draw_edges(EdgeKind kind) const
{
    const auto k = static_cast<std::size_t>(kind);
    draw_indices(GL_LINES, line_first_[k], line_counts_[k]);
}

void MeshCache::draw_wire_range(std::size_t first, std::size_t count) const
{
    if (!has_wire_ranges() || first >= facet_count())
        return;
    const std::size_t last = std::min(facet_count(), first + count);
    const std::size_t wire = static_cast<std::size_t>(EdgeKind::Wire);
    draw_indices(GL_LINES, line_first_[wire] + wire_facet_offsets_[first],
                 wire_facet_offsets_[last] - wire_facet_offsets_[first]);
}

} // namespace app::render

namespace app::render {

void MeshCache::draw_corner_points() const
{
    draw_indices(GL_POINTS, corner_first_, corner_points_);
}

} // namespace app::render
