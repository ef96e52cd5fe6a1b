#pragma once
//! \file camera.h
//! \brief Orbit camera of the 3D view: trackball rotation, pan, zoom, fit and axis views.
//! GL-free (glm only), so the input mapping is testable headlessly.
#include <optional>
#include <string_view>

#include <glm/gtc/quaternion.hpp>
#include <glm/mat4x4.hpp>
#include <glm/vec2.hpp>
#include <glm/vec3.hpp>

namespace app {

//! Standard views. Z is up (the usual CAD/STL convention); the eye looks at the target from
//! the positive side of the named axis, Iso from (+1, +1, +1).
enum class ViewAxis
{
    Iso,
    X,
    Y,
    Z,
};

//! "iso", "x", "y", "z" (as in scripts) or nullopt.
std::optional<ViewAxis> parse_view_axis(std::string_view name);
const char* to_string(ViewAxis axis);

class Camera
{
public:
    Camera();

    //! Size of the 3D view in window coordinates (the unit of mouse positions).
    void set_viewport(float width, float height);
    //! Looks at the box centre from the current direction, with the whole box in view.
    void fit(const glm::vec3& box_min, const glm::vec3& box_max);
    //! Sets a standard direction, then fits the last fitted box.
    void set_view(ViewAxis axis);
    //! Trackball rotation for a mouse drag from \p from to \p to (view coordinates, y down).
    void rotate(const glm::vec2& from, const glm::vec2& to);
    //! Turns the model \p degrees about the view's vertical axis through the target (what a
    //! horizontal drag does near the centre of the view).
    void spin(float degrees);
    //! Moves the target so that the point under the mouse follows a drag of \p delta pixels.
    void pan(const glm::vec2& delta);
    //! Wheel steps: positive moves closer.
    void zoom(float steps);

    glm::mat4 view() const;
    glm::mat4 projection() const;
    glm::vec3 eye() const;
    const glm::vec3& target() const { return target_; }
    float distance() const { return distance_; }
    //! World-to-camera rotation.
    const glm::quat& orientation() const { return orientation_; }

private:
    glm::vec3 trackball_point(const glm::vec2& p) const;

    glm::quat orientation_;
    glm::vec3 target_{0.0f};
    float distance_ = 3.0f;
    glm::vec3 fit_min_{-1.0f}, fit_max_{1.0f}; //!< the last fitted box
    float radius_ = 1.0f; //!< of the last fitted box; sets the near/far planes and zoom limits
    float fov_y_;         //!< radians
    float width_ = 1.0f, height_ = 1.0f;
};

} // namespace app
