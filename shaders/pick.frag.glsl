#version 330 core
// Writes facet id + 1 (0 = background) into an RGBA8 target, 8 bits a channel, low byte in red.
// glDrawArrays(GL_TRIANGLES) numbers the triangles from 0, so gl_PrimitiveID is the facet id.

out vec4 frag_color;

void main()
{
    uint id = uint(gl_PrimitiveID) + 1u;
    frag_color = vec4(float(id & 255u), float((id >> 8) & 255u), float((id >> 16) & 255u),
                      float((id >> 24) & 255u)) / 255.0;
}
