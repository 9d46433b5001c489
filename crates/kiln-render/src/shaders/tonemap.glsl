// Tone curves, applied to exposed linear colour just before sRGB encoding. u_toneMap picks one
// in the surface programs (a uniform, not a #define: it doubles no program variants): 0 none
// (a clamp at 1), 1 Khronos PBR Neutral, 2 ACES (Narkowicz's 2015 fit of the ACES RRT+ODT).
#ifndef TONE_MAP
uniform float u_toneMap;
#endif

vec3 tone_map_neutral(vec3 c) {
    const float start_compression = 0.8 - 0.04;
    const float desaturation = 0.15;
    float x = min(c.r, min(c.g, c.b));
    float offset = x < 0.08 ? x - 6.25 * x * x : 0.04;
    c -= offset;
    float peak = max(c.r, max(c.g, c.b));
    if (peak < start_compression) return c;
    const float d = 1.0 - start_compression;
    float new_peak = 1.0 - d * d / (peak + d - start_compression);
    c *= new_peak / peak;
    float g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    return mix(c, vec3(new_peak), g);
}

vec3 tone_map_aces(vec3 x) {
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

vec3 tone_map(vec3 c) {
    c = max(c, vec3(0.0));
#ifdef TONE_MAP
    // A program that draws with one curve only (the resolve) defines TONE_MAP to it: no
    // branches on a uniform, which GPUs such as llvmpipe run both sides of.
#if TONE_MAP == 2
    return tone_map_aces(c);
#elif TONE_MAP == 1
    return tone_map_neutral(c);
#else
    return c;
#endif
#else
    if (u_toneMap > 1.5) return tone_map_aces(c);
    if (u_toneMap > 0.5) return tone_map_neutral(c);
    return c;
#endif
}
