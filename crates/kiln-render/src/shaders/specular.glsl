// The light model's specular half (docs/DESIGN.md, Surfaces): normalised Blinn-Phong from
// glTF's roughness r. alpha = r^2 (r clamped to at least 1/8, where the exponent reaches 8190
// and mediump still holds the lobe), exponent n = 2 / alpha^2 - 2 (the Blinn-Phong lobe that
// matches a Beckmann distribution of that alpha), normalised by (n + 8) / (8 pi) so the
// reflected energy stays F0 whatever the roughness.
float specular_exponent(float roughness) {
    float r = max(roughness, 0.125);
    float a = r * r;
    return 2.0 / (a * a) - 2.0;
}

// The normalised lobe (n.h)^exponent (exponent + 8) / (8 pi) for unit vectors towards the
// light (l) and the eye (v): what multiplies F0 times a light's irradiance.
float blinn_phong(vec3 n, vec3 l, vec3 v, float exponent) {
    vec3 h = l + v;
    float hh = dot(h, h);
    float nh = hh > 1e-12 ? max(dot(n, h) * inversesqrt(hh), 1e-4) : 1e-4;
    return pow(nh, exponent) * (exponent + 8.0) / (8.0 * 3.14159265);
}
