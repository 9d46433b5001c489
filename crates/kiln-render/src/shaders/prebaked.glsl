// Prebaked light: what a surface program reads of the bake (lightmap layers, world-space
// maps, light probes), in one place. prebaked_light() is the E/pi the texels hold (the
// lightmap view shows it); prebaked_light_at(n, n0) is E/pi at shading normal n of a surface
// whose interpolated normal is n0: the lit view's baked light, turned to a normal-mapped
// normal by the lightmap's direction page where the program reads one.
#if PREBAKED == 3
// Light probes: E/pi from the object's SH, evaluated per vertex (surface.vert).
varying vec3 v_probeLight;

vec3 prebaked_light() {
    return v_probeLight;
}
#elif PREBAKED > 0
// Light maps as kiln uploads them (gpu_scene::rgbm_texture): RGBM in the cubed form, or half
// floats with alpha 1; E/pi = rgb * a^3 * range either way, range first so that mediump
// keeps dim texels.
uniform sampler2D u_lightmap;
uniform float u_lightmapRange;
varying vec2 v_lightmapUV;

#if PREBAKED_DIRECTION
varying float v_directionFactor;
#endif

vec3 rgbm(sampler2D map) {
    vec4 t = texture2D(map, v_lightmapUV);
    return t.rgb * (t.a * u_lightmapRange * t.a * t.a);
}

// Mixed lights' layers added in the base pass (each light's pass then subtracts its layer
// only inside its dynamic shadows).
#if EXTRA_LAYERS > 0
uniform sampler2D u_layer1;
#endif
#if EXTRA_LAYERS > 1
uniform sampler2D u_layer2;
#endif
#if EXTRA_LAYERS > 2
uniform sampler2D u_layer3;
#endif
#if EXTRA_LAYERS > 3
uniform sampler2D u_layer4;
#endif

// The mixed lights' layers summed (their direct light has no direction page).
vec3 prebaked_layers() {
    vec3 e = vec3(0.0);
#if EXTRA_LAYERS > 0
    e += rgbm(u_layer1);
#endif
#if EXTRA_LAYERS > 1
    e += rgbm(u_layer2);
#endif
#if EXTRA_LAYERS > 2
    e += rgbm(u_layer3);
#endif
#if EXTRA_LAYERS > 3
    e += rgbm(u_layer4);
#endif
    return e;
}

vec3 prebaked_light() {
    return rgbm(u_lightmap) + prebaked_layers();
}
#endif

#if PREBAKED > 0 && DIRECTIONAL_LIGHTMAP
// The baked layer's direction page (docs/FORMAT.md, kiln_scene::directional): rgb the unit
// direction d of the baked punctual lights' irradiance vector (* 0.5 + 0.5), a = m / (1 + m)
// with m its length over the luminance of the texel's baked E/pi (E0). Then
//   p0 = min(m max(n0.d, 0), 1)                        (the punctual share of E0)
//   E(n) = E0 ((1 - p0) (1 + n.n0) / 2 + m max(n.d, 0))
// exact at n0, Lambert's cosine for the punctual part, the rest taken as even over the
// hemisphere (a tilted normal sees (1 + cos) / 2 of it).
uniform sampler2D u_lightDirection;
// What directional() found, for the lit view's specular lobe: the punctual lights' direction
// and their E/pi at n.
vec3 prebaked_dominant = vec3(0.0, 0.0, 1.0);
vec3 prebaked_punctual = vec3(0.0);

vec3 directional(vec3 e0, vec3 n, vec3 n0) {
    vec4 t = texture2D(u_lightDirection, v_lightmapUV);
    vec3 d = t.rgb * 2.0 - 1.0;
    d *= inversesqrt(max(dot(d, d), 1e-4));
    float a = min(t.a, 254.0 / 255.0);
    float m = a / (1.0 - a);
    float p0 = min(m * max(dot(n0, d), 0.0), 1.0);
    prebaked_dominant = d;
    prebaked_punctual = e0 * (m * max(dot(n, d), 0.0));
    return e0 * (1.0 - p0) * (1.0 + dot(n, n0)) * 0.5 + prebaked_punctual;
}
#endif

#if PREBAKED > 0
vec3 prebaked_light_at(vec3 n, vec3 n0) {
#if PREBAKED == 3
    return prebaked_light();
#else
#if DIRECTIONAL_LIGHTMAP
    vec3 e = directional(rgbm(u_lightmap), n, n0) + prebaked_layers();
#else
    vec3 e = prebaked_light();
#endif
#if PREBAKED_DIRECTION
    // The talk's direction-aware world map: one light's factor, per vertex.
    e *= v_directionFactor;
#endif
    return e;
#endif
}
#endif
