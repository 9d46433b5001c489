// Prebaked light: what a surface program reads of the bake (lightmap layers, world-space
// maps, light probes), in one place. prebaked_light() is the E/pi the texels hold (the
// lightmap view shows it); prebaked_light_at(n, n0) is E/pi at shading normal n of a surface
// whose interpolated normal is n0: the lit view's baked light, turned to a normal-mapped
// normal (the baked layer by its direction page, a light's layer by its light) where the
// program turns lightmaps (DIRECTIONAL_LIGHTMAP).

// The pixel's world position (surface.frag reads it too; declared here, before its first use).
varying vec3 v_worldPosition;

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
uniform sampler2D u_layers[EXTRA_LAYERS];
#endif

#endif

#if PREBAKED > 0 && DIRECTIONAL_LIGHTMAP
// Normal maps under lightmaps (a file with direction pages). What the turn found, for the lit
// view's specular lobe: the punctual lights' direction and their E/pi at n.
vec3 prebaked_dominant = vec3(0.0, 0.0, 1.0);
vec3 prebaked_punctual = vec3(0.0);
// Each extra layer at n, and every punctual light's E/pi at n (the main texture's share and
// the layers, as the diffuse light has them: with BUMP_SHADOWING, times its term), set by
// prebaked_light_at.
vec3 prebaked_turned[4];
vec3 prebaked_punctual_all = vec3(0.0);
// The light of each light's layer: [0] the main texture's (when it is one), then each extra
// layer's; the light model's position (w = 1) or direction towards the light (w = 0).
uniform vec4 u_layerLights[EXTRA_LAYERS + 1];

// One light's layer at n: its direct light, with its shadows, turned by Lambert's cosine
// (exact: the layer is that light's E/pi at n0).
vec3 turned_layer(vec3 e, vec4 light, vec3 n, vec3 n0) {
    vec3 l = normalize(light.xyz - v_worldPosition * light.w);
    return e * (max(dot(n, l), 0.0) / max(dot(n0, l), 0.05));
}

#ifdef BUMP_SHADOWING
// The bump shadowing term (bump.glsl) of the punctual light the main texture turned (set by
// prebaked_main_at): the diffuse light has it, the specular lobes do not.
float prebaked_shadowing = 1.0;

// The bump shadowing term of one light's layer (by its light's direction at the pixel).
float layer_shadowing(vec4 light, vec3 n, vec3 n0) {
    return bump_shadowing(n, n0, normalize(light.xyz - v_worldPosition * light.w));
}
#endif

#if DIRECTION_PAGE
// The baked layer's direction page (docs/FORMAT.md, kiln_scene::directional): rgb the unit
// direction d of the baked punctual lights' irradiance vector (* 0.5 + 0.5), a = m / (1 + m)
// with m its length over the luminance of the texel's baked E/pi (E0). Then
//   p0 = min(m max(n0.d, 0), 1)                        (the punctual share of E0)
//   E(n) = E0 ((1 - p0) (1 + n.n0) / 2 + m max(n.d, 0))
// exact at n0, Lambert's cosine for the punctual part, the rest turned by soft_turn: by the
// soft direction page where the program reads one, else as even over the hemisphere (a
// tilted normal sees (1 + cos) / 2 of it).
uniform sampler2D u_lightDirection;

#ifdef SOFT_DIRECTION_PAGE
// The soft direction page (docs/FORMAT.md, kiln_scene::directional): the deviation G' of
// the soft rest's L1 gradient from the even hemisphere's, rgb its direction (* 0.5 + 0.5),
// a = |G'| / (1 + |G'|). A tilted normal sees
//   t(n) = max((1 + n.n0) / 2 + (n - n0).G', 0)
// of the soft rest (light from below a wall turns towards the floor, not as if even).
uniform sampler2D u_softDirection;

float soft_turn(vec3 n, vec3 n0) {
    vec4 t = texture2D(u_softDirection, v_lightmapUV);
    vec3 s = t.rgb * 2.0 - 1.0;
    s *= inversesqrt(max(dot(s, s), 1e-4));
    float a = min(t.a, 254.0 / 255.0);
    return max((1.0 + dot(n, n0)) * 0.5 + dot(n - n0, s) * (a / (1.0 - a)), 0.0);
}
#else
// Without the page (or its unit) the soft rest is taken as even over the hemisphere.
float soft_turn(vec3 n, vec3 n0) {
    return (1.0 + dot(n, n0)) * 0.5;
}
#endif

vec3 directional(vec3 e0, vec3 n, vec3 n0) {
    vec4 t = texture2D(u_lightDirection, v_lightmapUV);
    vec3 d = t.rgb * 2.0 - 1.0;
    d *= inversesqrt(max(dot(d, d), 1e-4));
    float a = min(t.a, 254.0 / 255.0);
    float m = a / (1.0 - a);
    float p0 = min(m * max(dot(n0, d), 0.0), 1.0);
    prebaked_dominant = d;
    prebaked_punctual = e0 * (m * max(dot(n, d), 0.0));
#ifdef BUMP_SHADOWING
    prebaked_shadowing = bump_shadowing(n, n0, d);
    float turn = soft_turn(n, n0) * bump_shadowing_even(dot(n, n0));
    return e0 * (1.0 - p0) * turn + prebaked_punctual * prebaked_shadowing;
#else
    return e0 * (1.0 - p0) * soft_turn(n, n0) + prebaked_punctual;
#endif
}
#endif

// The main texture at n: the baked layer by its direction page, or one light's layer.
vec3 prebaked_main_at(vec3 n, vec3 n0) {
#if DIRECTION_PAGE
    return directional(rgbm(u_lightmap), n, n0);
#else
    vec4 light = u_layerLights[0];
    prebaked_dominant = normalize(light.xyz - v_worldPosition * light.w);
    prebaked_punctual = turned_layer(rgbm(u_lightmap), light, n, n0);
#ifdef BUMP_SHADOWING
    prebaked_shadowing = bump_shadowing(n, n0, prebaked_dominant);
    return prebaked_punctual * prebaked_shadowing;
#else
    return prebaked_punctual;
#endif
#endif
}
#endif

#if PREBAKED > 0 && PREBAKED < 3
// The mixed lights' layers summed, each turned to n by its light where the program turns
// lightmaps to normal maps.
#if DIRECTIONAL_LIGHTMAP && defined(BUMP_SHADOWING)
#define LAYER_AT(k) ((prebaked_turned[k] = turned_layer(rgbm(u_layers[k]), u_layerLights[k + 1], n, n0)) * layer_shadowing(u_layerLights[k + 1], n, n0))
#elif DIRECTIONAL_LIGHTMAP
#define LAYER_AT(k) (prebaked_turned[k] = turned_layer(rgbm(u_layers[k]), u_layerLights[k + 1], n, n0))
#else
#define LAYER_AT(k) rgbm(u_layers[k])
#endif
vec3 prebaked_layers(vec3 n, vec3 n0) {
    vec3 e = vec3(0.0);
#if EXTRA_LAYERS > 0
    // A loop index is a constant-index-expression: GLSL ES 1.00 indexes sampler arrays by it.
    for (int k = 0; k < EXTRA_LAYERS; k++) {
        e += LAYER_AT(k);
    }
#endif
    return e;
}

#if !DIRECTIONAL_LIGHTMAP
// What the texels hold, every layer summed, at the surface's own normal (programs that turn
// lightmaps read prebaked_light_at instead).
vec3 prebaked_light() {
    return rgbm(u_lightmap) + prebaked_layers(vec3(0.0), vec3(0.0));
}
#endif
#endif

#if PREBAKED > 0
vec3 prebaked_light_at(vec3 n, vec3 n0) {
#if PREBAKED == 3
    return prebaked_light();
#else
#if DIRECTIONAL_LIGHTMAP
    vec3 own = prebaked_main_at(n, n0);
    vec3 layers = prebaked_layers(n, n0);
#ifdef BUMP_SHADOWING
    prebaked_punctual_all = prebaked_punctual * prebaked_shadowing + layers;
#else
    prebaked_punctual_all = prebaked_punctual + layers;
#endif
    vec3 e = own + layers;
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

#if PREBAKED > 0 && DIRECTIONAL_LIGHTMAP
// After prebaked_light_at: the punctual lights' Blinn-Phong lobes (specular.glsl) times their
// E at n, as the light model's, for F0 to multiply.
vec3 prebaked_lobes(vec3 n, vec3 view, float exponent) {
    vec3 s = prebaked_punctual * blinn_phong(n, prebaked_dominant, view, exponent);
    for (int k = 0; k < EXTRA_LAYERS; k++) {
        vec4 light = u_layerLights[k + 1];
        s += prebaked_turned[k] * blinn_phong(n, normalize(light.xyz - v_worldPosition * light.w), view, exponent);
    }
    return s * 3.14159265;
}
#endif
