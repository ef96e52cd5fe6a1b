#version 330 core
// Writes facet id + 1 (0 = background) into an RGBA8 target, 8 bits a channel, low byte in red.
// glDrawArrays(GL_TRIANGLES) numbers the triangles of each call from 0; the surface is drawn a
// chunk per call (render::MeshCache), so the facet id is the chunk's first facet + gl_PrimitiveID.

uniform uint u_first_facet;

out vec4 frag_color;

void main()
{
    uint id = u_first_facet + uint(gl_PrimitiveID) + 1u;
    frag_color = vec4(float(id & 255u), float((id >> 8) & 255u), float((id >> 16) & 255u),
                      float((id >> 24) & 255u)) / 255.0;
}
