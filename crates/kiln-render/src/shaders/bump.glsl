// Cycles' bump shadowing term (Conty Estevez, Lecocq and Stein, "A Microfacet-Based Shadowing
// Function to Solve the Bump Terminator Problem", Ray Tracing Gems, 2019, ch. 12), which
// Cycles multiplies onto a diffuse surface's light wherever a normal map or bump changes its
// normal: for the unit direction l to the light, the mapped normal n and the surface's normal
// n0 (Cycles' geometric normal; here the interpolated one, which the lightmap was baked at),
//   g = n0.l / (n.l n0.n),   S = 1 if g >= 1, 0 if g < 0, else -g^3 + g^2 + g
// (the light the bump's own slope would shadow, smoothed so that S = 1 and S' = 0 at g = 1).
// Only programs of files that follow Blender's conventions have it (BUMP_SHADOWING;
// docs/DESIGN.md, Surfaces); a zero denominator gives g = 0 as Cycles' safe_divide does.
float bump_shadowing(vec3 n, vec3 n0, vec3 l) {
    float below = dot(n, l) * dot(n0, n);
    float g = below > 0.0 ? dot(n0, l) / below : 0.0;
    if (g >= 1.0) return 1.0;
    g = max(g, 0.0);
    return g * (1.0 + g - g * g);
}

// The term over light even over the hemisphere (a direction page's soft rest), for a mapped
// normal tilted from n0 by acos(c): the cosine-weighted mean of the term over the hemisphere,
// integrated numerically and fitted by 1 - 0.3 sqrt(1 - c), floored at its minimum 0.87
// (within 0.01 of the integral up to 50 degrees of tilt, 0.05 at 75;
// kiln_scene::directional::bump_shadowing_even is the twin and its test the integral).
float bump_shadowing_even(float c) {
    return max(1.0 - 0.3 * sqrt(max(1.0 - c, 0.0)), 0.87);
}
