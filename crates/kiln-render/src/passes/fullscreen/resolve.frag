// Resolve: the accumulated light (exposed, premultiplied by coverage) to the output image.
// Without LINEAR_OUTPUT: tone mapped (the curve TONE_MAP) and sRGB-encoded over the background
// (the picture). With it, u_output picks:
// u_output 1: the exposure meter: log2 of the luminance before exposure in 16 bits (r high,
//             g low) over [-24, 24] EV; alpha 0 where nothing was drawn.
// u_output 2: linear colour before exposure as RGBE (shared exponent in alpha, biased by 128;
//             alpha 0 where nothing was drawn), for float output on GPUs that read back bytes.
// With SKY (the picture only): the sky instead of the background, exposed and tone mapped
// with the surfaces (the baked sky's radiance, horizon to zenith by the pixel's direction).
// One program per job, not one branching on uniforms: llvmpipe runs both sides of such
// branches for every pixel, and the picture's resolve is in every frame.
uniform sampler2D u_scene;
uniform vec2 u_size;
uniform float u_exposureEv;
#ifdef LINEAR_OUTPUT
uniform float u_output;
#endif
uniform vec4 u_background;
#ifdef SKY
// The world direction through the pixel at NDC (x, y) is u_forward + x u_right + y u_up.
uniform vec3 u_forward;
uniform vec3 u_right;
uniform vec3 u_up;
// The sky's radiance at the horizon (and below) and straight up, already exposed.
uniform vec3 u_skyHorizon;
uniform vec3 u_skyZenith;

vec3 sky() {
    vec2 ndc = gl_FragCoord.xy / u_size * 2.0 - 1.0;
    vec3 d = normalize(u_forward + ndc.x * u_right + ndc.y * u_up);
    return mix(u_skyHorizon, u_skyZenith, clamp(d.y, 0.0, 1.0));
}
#endif

#ifdef LINEAR_OUTPUT
// Both work on the exposed colour and take the exposure out in the log domain, so no value
// leaves mediump's range on the way.
vec4 meter(vec3 exposed) {
    float lum = dot(exposed, vec3(0.2126, 0.7152, 0.0722));
    float t = clamp((log2(max(lum, 1e-6)) - u_exposureEv + 24.0) / 48.0, 0.0, 1.0) * 65535.0;
    float hi = floor(t / 256.0);
    return vec4(hi / 255.0, (t - hi * 256.0) / 255.0, 0.0, 1.0);
}

vec4 rgbe(vec3 exposed) {
    float m = max(exposed.r, max(exposed.g, exposed.b));
    if (m < 1e-6) return vec4(0.0, 0.0, 0.0, 1.0 / 255.0);
    // The exponent that puts the largest channel of the unexposed colour in [0.5, 1).
    float e = clamp(floor(log2(m) - u_exposureEv) + 1.0, -126.0, 127.0);
    vec3 mantissa = exposed / exp2(e + u_exposureEv);
    return vec4(clamp(mantissa, 0.0, 1.0), (e + 128.0) / 255.0);
}
#endif

void main() {
    vec4 c = texture2D(u_scene, gl_FragCoord.xy / u_size);
#ifdef LINEAR_OUTPUT
    if (c.a <= 0.0) gl_FragColor = vec4(0.0);
    else if (u_output > 1.5) gl_FragColor = rgbe(c.rgb / c.a);
    else gl_FragColor = meter(c.rgb / c.a);
#elif defined(SKY)
    // Premultiplied: the surfaces over the sky, where they cover the pixel only in part too.
    gl_FragColor = vec4(linear_to_srgb(tone_map(c.rgb + sky() * (1.0 - c.a))), 1.0);
#else
    if (c.a <= 0.0) {
        gl_FragColor = u_background;
    } else {
        vec3 rgb = linear_to_srgb(tone_map(c.rgb / c.a));
        if (u_background.a <= 0.0) {
            gl_FragColor = vec4(rgb, c.a);
        } else {
            gl_FragColor = vec4(mix(u_background.rgb, rgb, c.a), mix(u_background.a, 1.0, c.a));
        }
    }
#endif
}
