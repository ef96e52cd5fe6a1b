#version 330 core
// Edge overlays (wireframe, boundary, non-manifold, inconsistent): positions of welded vertices.

layout(location = 0) in vec3 a_position;

uniform mat4 u_mvp;
// Pulls the edges slightly towards the eye (in NDC depth) so that edges lying on the surface
// win the depth test. Offsetting the surface instead (glPolygonOffset) pushes steep facets
// back by their slope, and back faces behind them then bleed through along creases.
uniform float u_depth_bias;

void main()
{
    gl_Position = u_mvp * vec4(a_position, 1.0);
    gl_Position.z -= u_depth_bias * gl_Position.w;
}
