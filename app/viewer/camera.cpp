#include "viewer/camera.h"

#include <algorithm>
#include <cmath>

#include <glm/geometric.hpp>
#include <glm/gtc/matrix_transform.hpp>

namespace app {

namespace {

glm::quat look_rotation(const glm::vec3& eye_direction, const glm::vec3& up)
{
    // lookAt's rotation part: the world-to-camera rotation for an eye at +eye_direction.
    return glm::quat_cast(glm::lookAt(eye_direction, glm::vec3(0.0f), up));
}

glm::quat standard_orientation(ViewAxis axis)
{
    switch (axis)
    {
    case ViewAxis::X:
        return look_rotation({1, 0, 0}, {0, 0, 1});
    case ViewAxis::Y:
        return look_rotation({0, 1, 0}, {0, 0, 1});
    case ViewAxis::Z:
        return look_rotation({0, 0, 1}, {0, 1, 0});
    case ViewAxis::Iso:
        break;
    }
    return look_rotation(glm::normalize(glm::vec3(1, 1, 1)), {0, 0, 1});
}

} // namespace

std::optional<ViewAxis> parse_view_axis(std::string_view name)
{
    if (name == "iso")
        return ViewAxis::Iso;
    if (name == "x")
        return ViewAxis::X;
    if (name == "y")
        return ViewAxis::Y;
    if (name == "z")
        return ViewAxis::Z;
    return std::nullopt;
}

const char* to_string(ViewAxis axis)
{
    switch (axis)
    {
    case ViewAxis::Iso:
        return "iso";
    case ViewAxis::X:
        return "x";
    case ViewAxis::Y:
        return "y";
    case ViewAxis::Z:
        return "z";
    }
    return "?";
}

Camera::Camera() : orientation_(standard_orientation(ViewAxis::Iso)), fov_y_(glm::radians(35.0f)) {}

void Camera::set_viewport(float width, float height)
{
    width_ = std::max(width, 1.0f);
    height_ = std::max(height, 1.0f);
}

void Camera::fit(const glm::vec3& box_min, const glm::vec3& box_max)
{
    const bool empty = box_min.x > box_max.x || box_min.y > box_max.y || box_min.z > box_max.z;
    fit_min_ = empty ? glm::vec3(-1.0f) : box_min;
    fit_max_ = empty ? glm::vec3(1.0f) : box_max;
    target_ = 0.5f * (fit_min_ + fit_max_);
    radius_ = std::max(0.5f * glm::length(fit_max_ - fit_min_), 1e-6f);
    // The bounding sphere must fit the narrower of the two fields of view.
    const float aspect = width_ / height_;
    const float half_fov = std::min(0.5f * fov_y_, std::atan(std::tan(0.5f * fov_y_) * aspect));
    distance_ = 1.05f * radius_ / std::sin(half_fov);
}

void Camera::set_view(ViewAxis axis)
{
    orientation_ = standard_orientation(axis);
    fit(fit_min_, fit_max_);
}

glm::vec3 Camera::trackball_point(const glm::vec2& p) const
{
    // Shoemake's arcball blended with a hyperbolic sheet (Bell) outside the ball, so dragging
    // beyond the ball keeps rotating smoothly instead of snapping.
    const float scale = std::min(width_, height_);
    const glm::vec2 q((2.0f * p.x - width_) / scale, (height_ - 2.0f * p.y) / scale);
    const float d2 = glm::dot(q, q);
    const float z = d2 <= 0.5f ? std::sqrt(1.0f - d2) : 0.5f / std::sqrt(d2);
    return glm::normalize(glm::vec3(q, z));
}

void Camera::rotate(const glm::vec2& from, const glm::vec2& to)
{
    const glm::vec3 a = trackball_point(from);
    const glm::vec3 b = trackball_point(to);
    const glm::vec3 axis = glm::cross(a, b);
    const float len = glm::length(axis);
    if (len < 1e-7f)
        return;
    // The angle is doubled, as in the arcball: a drag across the view turns the model about 180°.
    const float angle = 2.0f * std::atan2(len, glm::dot(a, b));
    // The axis is in camera space, so the incremental rotation applies after the current one.
    orientation_ = glm::normalize(glm::angleAxis(angle, axis / len) * orientation_);
}

void Camera::spin(float degrees)
{
    orientation_ = glm::normalize(glm::angleAxis(glm::radians(degrees), glm::vec3(0.0f, 1.0f, 0.0f)) * orientation_);
}

void Camera::pan(const glm::vec2& delta)
{
    // World units per pixel at the target's depth.
    const float per_pixel = 2.0f * distance_ * std::tan(0.5f * fov_y_) / height_;
    const glm::vec3 camera_offset(-delta.x * per_pixel, delta.y * per_pixel, 0.0f);
    target_ += glm::conjugate(orientation_) * camera_offset;
}

void Camera::zoom(float steps)
{
    distance_ = std::clamp(distance_ * std::pow(0.88f, steps), radius_ * 1e-4f, radius_ * 1e3f);
}

glm::mat4 Camera::view() const
{
    return glm::translate(glm::mat4(1.0f), glm::vec3(0.0f, 0.0f, -distance_)) *
           glm::mat4_cast(orientation_) * glm::translate(glm::mat4(1.0f), -target_);
}

glm::mat4 Camera::projection() const
{
    // Near/far bracket the fitted sphere; the near plane stays positive when zoomed inside it.
    const float near_plane = std::max(distance_ - 2.0f * radius_, distance_ * 1e-3f);
    const float far_plane = distance_ + 2.0f * radius_;
    return glm::perspective(fov_y_, width_ / height_, near_plane, far_plane);
}

glm::vec3 Camera::eye() const
{
    return target_ + glm::conjugate(orientation_) * glm::vec3(0.0f, 0.0f, distance_);
}

} // namespace app
