#version 330 core
// One flat colour per edge set; alpha < 1 for the dimmed pass over hidden edges.

uniform vec4 u_color;

out vec4 frag_color;

void main()
{
    frag_color = u_color;
}
