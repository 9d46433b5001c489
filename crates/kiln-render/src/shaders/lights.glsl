// The OpenGL light model for up to MAX_LIGHTS lights in one pass (after specular.glsl), in
// kiln's units (design guide): irradiance E = I cos(theta) / d^2 inside the range window, or
// I cos(theta) / (kc + kl d + kq d^2) when OpenGL factors are given; directional E = I cos(theta).
//
// Four vec4 per light keep the budget predictable (the renderer checks it against the
// queried uniform limits):
//   [4i+0] = position xyz, w = 1 (point/spot) or direction towards the light, w = 0
//   [4i+1] = colour * intensity, range (<= 0: unlimited)
//   [4i+2] = spot axis (towards the light) xyz, cos(outer cone) (-2: not a spot)
//   [4i+3] = kc, kl, kq (all 0: inverse square), the spot's inner edge: cos(inner cone) for
//            glTF's cone; for Blender's, the end of its blend plus 4, and the cone is then
//            also times the cosine to the axis (front/lights.rs, `spot_edges`)
#if MAX_LIGHTS > 0
uniform int u_lightCount;
uniform vec4 u_lights[MAX_LIGHTS * 4];

float light_attenuation(vec4 att, float range, float d) {
    float k = att.x + att.y * d + att.z * d * d;
    if (k > 0.0) return 1.0 / k;
    float window = 1.0;
    if (range > 0.0) {
        float r = d / range;
        window = clamp(1.0 - r * r * r * r, 0.0, 1.0);
        window *= window;
    }
    return window / max(d * d, 1e-8);
}

// Irradiance at world point p with unit normal n, and in `lobe` the same sum with each light's
// share times its normalised Blinn-Phong lobe for the unit direction v to the eye (what F0
// multiplies: the specular radiance). n0 is the surface's normal before a normal map: under
// BUMP_SHADOWING (bump.glsl) the diffuse irradiance, not the lobe, is times the bump
// shadowing term, as Cycles' diffuse closure is.
vec3 light_model(vec3 p, vec3 n, vec3 n0, vec3 v, float exponent, out vec3 lobe) {
    vec3 e = vec3(0.0);
    lobe = vec3(0.0);
    for (int i = 0; i < MAX_LIGHTS; i++) {
        if (i >= u_lightCount) break;
        vec4 pos = u_lights[4 * i];
        vec4 col = u_lights[4 * i + 1];
        vec4 spot = u_lights[4 * i + 2];
        vec4 att = u_lights[4 * i + 3];
        vec3 l = pos.xyz - p * pos.w;
        float d = length(l);
        l /= max(d, 1e-8);
        float a = pos.w > 0.5 ? light_attenuation(att, col.w, d) : 1.0;
        float c = dot(l, spot.xyz);
        float blender = step(2.0, att.w);
        float inner = att.w - 4.0 * blender;
        float s = spot.w < -1.5 ? 1.0 : smoothstep(spot.w, max(inner, spot.w + 1e-4), c) * mix(1.0, c, blender);
        vec3 share = col.rgb * (max(0.0, dot(n, l)) * a * s);
#ifdef BUMP_SHADOWING
        e += share * bump_shadowing(n, n0, l);
#else
        e += share;
#endif
        lobe += share * blinn_phong(n, l, v, exponent);
    }
    return e;
}
#endif
