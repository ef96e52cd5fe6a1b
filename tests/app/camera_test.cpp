#include <catch2/catch.hpp>

#include <glm/geometric.hpp>
#include <glm/vec4.hpp>

#include "viewer/camera.h"

namespace {

glm::vec3 to_ndc(const app::Camera& camera, const glm::vec3& p)
{
    const glm::vec4 clip = camera.projection() * camera.view() * glm::vec4(p, 1.0f);
    return glm::vec3(clip) / clip.w;
}

void check_box_in_view(const app::Camera& camera, const glm::vec3& lo, const glm::vec3& hi)
{
    for (int i = 0; i < 8; ++i)
    {
        const glm::vec3 corner((i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z);
        const glm::vec3 ndc = to_ndc(camera, corner);
        CHECK(std::abs(ndc.x) <= 1.0f);
        CHECK(std::abs(ndc.y) <= 1.0f);
        CHECK(std::abs(ndc.z) <= 1.0f);
    }
}

} // namespace

TEST_CASE("Camera: fit keeps the whole box in view, for wide and tall views", "[app][camera]")
{
    const glm::vec3 lo(-3.0f, -1.0f, -0.5f), hi(5.0f, 2.0f, 0.5f);
    for (const auto& size : {glm::vec2(1200, 800), glm::vec2(300, 900)})
    {
        app::Camera camera;
        camera.set_viewport(size.x, size.y);
        for (const auto axis : {app::ViewAxis::Iso, app::ViewAxis::X, app::ViewAxis::Y, app::ViewAxis::Z})
        {
            camera.fit(lo, hi);
            camera.set_view(axis);
            check_box_in_view(camera, lo, hi);
            CHECK(glm::length(camera.target() - 0.5f * (lo + hi)) == Approx(0.0f).margin(1e-5));
        }
    }
}

TEST_CASE("Camera: axis views look from the positive side of the axis, Z up", "[app][camera]")
{
    app::Camera camera;
    camera.fit(glm::vec3(-1.0f), glm::vec3(1.0f));
    camera.set_view(app::ViewAxis::Z);
    const glm::vec3 eye = glm::normalize(camera.eye() - camera.target());
    CHECK(eye.z == Approx(1.0f));
    camera.set_view(app::ViewAxis::X);
    CHECK(glm::normalize(camera.eye() - camera.target()).x == Approx(1.0f));
    // Z projects upwards on the screen in a side view.
    const glm::vec3 up = to_ndc(camera, glm::vec3(0, 0, 0.5f)) - to_ndc(camera, glm::vec3(0.0f));
    CHECK(up.y > 0.0f);
    CHECK(std::abs(up.x) < 1e-5f);
    camera.set_view(app::ViewAxis::Iso);
    const glm::vec3 iso = glm::normalize(camera.eye() - camera.target());
    CHECK(iso.x == Approx(iso.y));
    CHECK(iso.y == Approx(iso.z));
}

TEST_CASE("Camera: a horizontal drag turns the model's front to the right", "[app][camera]")
{
    app::Camera camera;
    camera.set_viewport(800, 600);
    camera.fit(glm::vec3(-1.0f), glm::vec3(1.0f));
    camera.set_view(app::ViewAxis::Y); // the eye on +Y: +X is screen left
    const glm::vec3 point(0.0f, 1.0f, 0.0f); // the point facing the eye
    const float before = to_ndc(camera, point).x;
    camera.rotate({400, 300}, {480, 300});
    CHECK(to_ndc(camera, point).x > before + 0.05f);
    // The distance to the target does not change.
    CHECK(glm::length(camera.eye() - camera.target()) == Approx(camera.distance()));
}

TEST_CASE("Camera: pan moves the target with the mouse, zoom moves closer", "[app][camera]")
{
    app::Camera camera;
    camera.set_viewport(800, 600);
    camera.fit(glm::vec3(-1.0f), glm::vec3(1.0f));
    const float x0 = to_ndc(camera, glm::vec3(0.0f)).x;
    camera.pan({100, 0}); // drag right: the scene follows to the right
    CHECK(to_ndc(camera, glm::vec3(0.0f)).x == Approx(x0 + 2.0f * 100.0f / 800.0f).margin(1e-3));

    const float d = camera.distance();
    camera.zoom(1.0f);
    CHECK(camera.distance() < d);
    camera.zoom(-2.0f);
    CHECK(camera.distance() > d);
}

TEST_CASE("parse_view_axis: the script names", "[app][camera]")
{
    CHECK(app::parse_view_axis("iso") == app::ViewAxis::Iso);
    CHECK(app::parse_view_axis("z") == app::ViewAxis::Z);
    CHECK_FALSE(app::parse_view_axis("top"));
    CHECK(std::string(app::to_string(app::ViewAxis::Y)) == "y");
}

TEST_CASE("Camera: spin turns about the view's vertical axis, 360 degrees come back", "[app][camera]")
{
    app::Camera camera;
    camera.set_viewport(800, 600);
    camera.set_view(app::ViewAxis::Y); // eye on +y, z up
    camera.fit(glm::vec3(-1.0f), glm::vec3(1.0f));
    const glm::vec3 eye = camera.eye();
    const glm::vec3 up = glm::conjugate(camera.orientation()) * glm::vec3(0, 1, 0);
    camera.spin(90.0f);
    const glm::vec3 turned = camera.eye();
    // Still at the same distance and height (the up axis did not move); a quarter turn round it.
    CHECK(glm::length(turned - camera.target()) == Approx(camera.distance()));
    CHECK(glm::dot(turned - camera.target(), up) == Approx(glm::dot(eye - camera.target(), up)).margin(1e-4));
    CHECK(glm::dot(glm::normalize(turned - camera.target()), glm::normalize(eye - camera.target())) ==
          Approx(0.0f).margin(1e-4));
    for (int i = 0; i < 9; ++i)
        camera.spin(30.0f);
    CHECK(glm::length(camera.eye() - eye) == Approx(0.0f).margin(1e-4));
}
