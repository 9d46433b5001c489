// Environment specular: a reflection probe's cube map (kiln_scene::reflection; docs/DESIGN.md,
// Surfaces) read along the reflected view vector, box-projected, at the mip level prefiltered
// for the surface's roughness, times an environment BRDF. After prebaked.glsl (v_worldPosition).

uniform samplerCube u_environment;
// xyz: where the cube was captured; w: the RGBM range of its texels as uploaded.
uniform vec4 u_probePosition;
// The parallax box (xyz); u_probeBoxMin.w is 1 where the probe has one, else 0.
uniform vec4 u_probeBoxMin;
// xyz: the box's max corner; w: the file's last mip level (levels - 1: roughness 1).
uniform vec4 u_probeBoxMax;
// The file's levels the GPU left out (past its cube map size limit): subtracted from the LOD.
uniform float u_probeFirstLevel;

// kiln_scene::reflection::box_projected: from a surface point p inside the box, the direction
// from the probe to where the ray along r leaves the box; outside it (or without a box), r.
vec3 box_projected(vec3 p, vec3 r) {
    vec3 lo = u_probeBoxMin.xyz;
    vec3 hi = u_probeBoxMax.xyz;
    if (u_probeBoxMin.w < 0.5 || any(lessThan(p, lo)) || any(greaterThan(p, hi))) {
        return r;
    }
    // Per axis, the far plane along r; a zero component is nudged to 1e-6 of its sign (its
    // exit then lies far beyond the others', as the CPU's infinity does).
    vec3 positive = step(0.0, r);
    vec3 far = mix(lo, hi, positive);
    vec3 t3 = (far - p) / (r + (positive * 2.0 - 1.0) * 1e-6);
    float t = min(min(t3.x, t3.y), t3.z);
    return p + r * t - u_probePosition.xyz;
}

// The probe's radiance along d at the LOD kiln_scene::reflection::level_for_roughness gives:
// roughness times the last level, less the levels the GPU left out. With EXT_shader_texture_lod
// that LOD exactly. Without it (GLES2 and WebGL1 core) the LOD is a bias on textureCube, which
// the GPU adds to the LOD it derives from how fast d changes across the pixel (log2 of level-0
// texels per pixel), clamped to the chain. The approximation: where level 0 is magnified (a
// cube coarser than the screen's view of it, the usual case) that implicit LOD is negative, so
// a rough surface reads a sharper level than its roughness asks, by log2 of the magnification;
// where it is minified (grazing angles, small cubes) a blurrier one. A mirror (bias 0) reads
// level 0 wherever level 0 is magnified, as the LOD path does. With OES_standard_derivatives
// (ENVIRONMENT_DERIVED) the bias also subtracts an estimate of the derived LOD, so a mirror
// minified on screen (small in the frame, or seen at a distance) still reads level 0 instead of
// a level prefiltered for a rougher surface.
vec3 environment_radiance(vec3 d, float roughness) {
    float lod = clamp(roughness, 0.0, 1.0) * u_probeBoxMax.w - u_probeFirstLevel;
#ifdef ENVIRONMENT_LOD
    vec4 t = textureCubeLodEXT(u_environment, d, max(lod, 0.0));
#elif defined(ENVIRONMENT_DERIVED)
    // ES 2.0 3.7.7: the derived LOD is log2 of the largest screen rate of the face's texel
    // coordinates. d over its major component has the face coordinates (sc/|ma|, tc/|ma|) as
    // its other two components (the major one stays at +-1), each spanning the face's size
    // texels over 2; where a quad straddles two faces the estimate is large, as the GPU's is.
    vec3 a = abs(d);
    vec3 u = d / max(max(a.x, a.y), a.z);
    float size = exp2(u_probeBoxMax.w - u_probeFirstLevel);
    float rate = 0.5 * size * max(length(dFdx(u)), length(dFdy(u)));
    vec4 t = textureCube(u_environment, d, max(lod, 0.0) - log2(max(rate, 1e-6)));
#else
    vec4 t = textureCube(u_environment, d, max(lod, 0.0));
#endif
    // Decoded as the lightmaps are (gpu_scene::filtered_texels): rgb * a^3 * range.
    return t.rgb * (t.a * u_probePosition.w * t.a * t.a);
}

// The split-sum's environment BRDF, F0 * A + B, by Karis' analytic fit for mobile ("Physically
// Based Shading on Mobile", Unreal Engine blog, 2014, EnvBRDFApprox), for glTF's roughness.
vec3 env_brdf(vec3 f0, float roughness, float n_dot_v) {
    vec4 r = roughness * vec4(-1.0, -0.0275, -0.572, 0.022) + vec4(1.0, 0.0425, 1.04, -0.04);
    float a004 = min(r.x * r.x, exp2(-9.28 * n_dot_v)) * r.x + r.y;
    vec2 ab = vec2(-1.04, 1.04) * a004 + r.zw;
    return f0 * ab.x + ab.y;
}

// Outgoing radiance towards the eye from the environment, at the world point p with shading
// normal n (unit) and unit vector towards the eye v.
vec3 environment_specular(vec3 p, vec3 n, vec3 v, vec3 f0, float roughness) {
    vec3 r = reflect(-v, n);
    return environment_radiance(box_projected(p, r), roughness) * env_brdf(f0, roughness, max(dot(n, v), 0.0));
}
