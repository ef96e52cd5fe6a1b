#version 330 core
// Shaded surface. One vertex per facet corner (flat shading): the normal is the facet's.

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in uint a_flags;
layout(location = 3) in float a_deviation; // mesher results only (0 otherwise)
layout(location = 4) in float a_min_angle; // degrees
layout(location = 5) in vec3 a_group_color; // colour by part / zone / shell (0 otherwise)

uniform mat4 u_mvp;
uniform mat4 u_view; // rigid (rotation + translation), so its 3x3 part transforms normals

out vec3 v_position_view;
out vec3 v_normal_view;
flat out uint v_flags;
out float v_deviation;
flat out float v_min_angle;
flat out vec3 v_group_color;

void main()
{
    v_position_view = (u_view * vec4(a_position, 1.0)).xyz;
    v_normal_view = mat3(u_view) * a_normal;
    v_flags = a_flags;
    v_deviation = a_deviation;
    v_min_angle = a_min_angle;
    v_group_color = a_group_color;
    gl_Position = u_mvp * vec4(a_position, 1.0);
}
