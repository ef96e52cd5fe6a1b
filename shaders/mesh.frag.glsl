#version 330 core
// Two-sided lighting: back faces get their own colour so a wrongly oriented facet stands out.
// Flags (see app::FacetFlag): 1 = degenerate facet, 2 = duplicate facet, 4 = selected.

in vec3 v_position_view;
in vec3 v_normal_view;
flat in uint v_flags;

uniform vec3 u_front_color;
uniform vec3 u_back_color;
uniform vec3 u_degenerate_color;
uniform vec3 u_duplicate_color;
uniform vec3 u_selected_color;

out vec4 frag_color;

void main()
{
    vec3 to_eye = normalize(-v_position_view);
    float len = length(v_normal_view);
    // A degenerate facet has no normal: light it as if it faced the viewer.
    vec3 n = len > 1e-12 ? v_normal_view / len : to_eye;
    vec3 base = u_front_color;
    if (!gl_FrontFacing)
    {
        n = -n;
        base = u_back_color;
    }
    if ((v_flags & 1u) != 0u)
        base = u_degenerate_color;
    else if ((v_flags & 2u) != 0u)
        base = mix(base, u_duplicate_color, 0.65);
    if ((v_flags & 4u) != 0u)
        base = mix(base, u_selected_color, 0.75);

    // Headlight slightly above and left of the eye, plus a weak fill from the eye itself.
    vec3 light = normalize(vec3(-0.35, 0.45, 1.0));
    float key = max(dot(n, light), 0.0);
    float fill = max(dot(n, to_eye), 0.0);
    vec3 h = normalize(light + to_eye);
    float specular = pow(max(dot(n, h), 0.0), 48.0) * 0.18;
    vec3 color = base * (0.18 + 0.62 * key + 0.20 * fill) + vec3(specular);
    frag_color = vec4(color, 1.0);
}
