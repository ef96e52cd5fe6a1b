#version 330 core
// Two-sided lighting: back faces get their own colour so a wrongly oriented facet stands out.
// Flags (see app::FacetFlag): 1 = degenerate facet, 2 = duplicate facet, 4 = selected,
// 8 = flagged by the stage that made the model, 16 = changed by it (stage overlay).

in vec3 v_position_view;
in vec3 v_normal_view;
flat in uint v_flags;
in float v_deviation;
flat in float v_min_angle;
flat in vec3 v_group_color;

uniform vec3 u_front_color;
uniform vec3 u_back_color;
uniform vec3 u_degenerate_color;
uniform vec3 u_duplicate_color;
uniform vec3 u_selected_color;
uniform vec3 u_stage_flagged_color;
uniform vec3 u_stage_changed_color;
uniform int u_color_mode;     // 0 shaded, 1 deviation, 2 quality, 3-5 part/zone/shell (app::ColorMode)
uniform float u_deviation_max; // top of the deviation scale

// Same stops as app::color_ramp(): blue, cyan, green, yellow, red.
vec3 ramp(float t)
{
    vec3 stops[5] = vec3[5](vec3(0.15, 0.25, 0.95), vec3(0.10, 0.80, 0.95), vec3(0.15, 0.85, 0.25),
                            vec3(0.95, 0.90, 0.10), vec3(0.95, 0.15, 0.10));
    t = clamp(t, 0.0, 1.0) * 4.0;
    int i = min(int(t), 3);
    return mix(stops[i], stops[i + 1], t - float(i));
}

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
    if (u_color_mode == 1)
        base = ramp(v_deviation / max(u_deviation_max, 1e-30));
    else if (u_color_mode == 2)
        base = ramp(1.0 - v_min_angle / 60.0); // 60° (equilateral) blue .. 0° red
    else if (u_color_mode >= 3)
        base = v_group_color; // one colour per part / zone / shell
    if (u_color_mode != 0 && !gl_FrontFacing)
        base *= 0.45; // a wrong side still shows, darker
    if ((v_flags & 1u) != 0u)
        base = u_degenerate_color;
    else if ((v_flags & 2u) != 0u)
        base = mix(base, u_duplicate_color, 0.65);
    if ((v_flags & 8u) != 0u)
        base = mix(base, u_stage_flagged_color, 0.7);
    if ((v_flags & 16u) != 0u)
        base = mix(base, u_stage_changed_color, 0.7);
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
