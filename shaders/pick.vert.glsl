#version 330 core
// ID buffer: the same corner positions as mesh.vert.glsl, nothing else.

layout(location = 0) in vec3 a_position;

uniform mat4 u_mvp;

void main()
{
    gl_Position = u_mvp * vec4(a_position, 1.0);
}
