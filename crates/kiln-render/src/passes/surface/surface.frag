// Base pass fragment shader: texture load, alpha test (MASK), the chosen view, fog.
uniform sampler2D u_baseColorTexture;
#if EMISSIVE_TEXTURE
uniform sampler2D u_emissiveTexture;
#endif
uniform vec4 u_baseColorFactor;
uniform vec3 u_emissive;
uniform float u_alphaCutoff;
uniform float u_exposure;
uniform vec2 u_depthRange;
uniform vec3 u_ambient;
uniform vec4 u_flatColor;
// 1 for scenes without lights (a headlight shows their shape), 0 once any light exists.
uniform float u_headlight;

// v_worldPosition: declared by shaders/prebaked.glsl.
varying vec3 v_normal;
varying vec2 v_baseUV;
varying vec4 v_color;
varying float v_viewDepth;
// Eye minus surface point; interpolates exactly (it is linear in the position).
varying vec3 v_toEye;
#if MAX_LIGHTS > 0 && !LIGHTS_PER_PIXEL
varying vec3 v_irradiance;
varying vec3 v_specular;
#endif
// The programs that evaluate the specular lobe per pixel: per-pixel lights and the headlight
// (per-vertex lights bring theirs in v_specular; prebaked light has none).
// Baked light with a direction page has a lobe of its own too (its punctual lights').
#define PIXEL_SPECULAR ((PREBAKED == 0 && ((MAX_LIGHTS > 0 && LIGHTS_PER_PIXEL) || (MAX_LIGHTS == 0 && !LIGHT_PASS))) || DIRECTIONAL_LIGHTMAP)
#if PIXEL_SPECULAR || defined(ENVIRONMENT)
uniform float u_roughness;
#endif
// glTF's metal and roughness (docs/DESIGN.md, Surfaces): F0 = mix(0.04, base, metallic), the
// diffuse albedo base * (1 - metallic); the texture's B multiplies metallic, G roughness.
uniform float u_metallic;
#if METAL_ROUGHNESS_TEXTURE
uniform sampler2D u_metallicRoughnessTexture;
#endif
// glTF's occlusion (R, with strength) darkens only the ambient term: kiln's lightmaps and
// world maps hold direct and indirect light summed, so no baked light is multiplied.
#if OCCLUSION_TEXTURE == 1
uniform sampler2D u_occlusionTexture;
#endif
#if OCCLUSION_TEXTURE > 0
uniform float u_occlusionStrength;
#endif
#if NORMAL_MAP
uniform sampler2D u_normalTexture;
uniform float u_normalScale;
varying vec4 v_tangent;

// glTF's normal map: the texel as a unit vector in the tangent frame (T, B, N), its xy scaled
// by normalTexture.scale, with T made perpendicular to the interpolated normal first.
vec3 mapped_normal(vec3 n) {
    vec3 t = normalize(v_tangent.xyz - n * dot(n, v_tangent.xyz));
    vec3 b = cross(n, t) * v_tangent.w;
    vec3 m = texture2D(u_normalTexture, v_baseUV).xyz * 2.0 - 1.0;
    m.xy *= u_normalScale;
    return normalize(t * m.x + b * m.y + n * m.z);
}
#endif

void main() {
#if BASE_TEXTURE
    vec4 texel = texture2D(u_baseColorTexture, v_baseUV);
    vec4 albedo = u_baseColorFactor * v_color * vec4(srgb_to_linear(texel.rgb), texel.a);
#else
    // No texture: no fetch and no sRGB decode, which is most of a light pass's cost.
    vec4 albedo = u_baseColorFactor * v_color;
#endif
#if ALPHA_MASK
    // The talk's alpha test.
    if (albedo.a < u_alphaCutoff) discard;
    albedo.a = 1.0;
#endif
#if !ALPHA_BLEND && !ALPHA_MASK
    albedo.a = 1.0;
#endif
    vec3 n = normalize(v_normal);
    // The interpolated normal, before the normal map: what the lightmap's texels were baked at.
    vec3 surface_normal = n;
#if NORMAL_MAP
    n = mapped_normal(n);
#endif
    // Double-sided surfaces shade their back with the reversed normal (glTF 2.0, 3.9.5).
    if (!gl_FrontFacing) {
        n = -n;
        surface_normal = -surface_normal;
    }

#if VIEW == VIEW_LIGHTMAP
#if PREBAKED > 0
    vec3 prebaked = prebaked_light() * u_exposure;
#else
    vec3 prebaked = vec3(0.0);
#endif
#if OUTPUT_LINEAR
    // Into the accumulation target, exposed, for the resolve's float output and meter.
    gl_FragColor = vec4(prebaked, 1.0);
#else
    gl_FragColor = vec4(linear_to_srgb(prebaked), 1.0);
#endif
#elif VIEW == VIEW_FLAT
    // Coverage and depth only, in one colour (shadow masks, depth pre-passes).
    gl_FragColor = u_flatColor;
#elif VIEW == VIEW_NORMALS
    gl_FragColor = vec4(n * 0.5 + 0.5, 1.0);
#elif VIEW == VIEW_DEPTH
    float t = (v_viewDepth - u_depthRange.x) / max(u_depthRange.y - u_depthRange.x, 1e-6);
    gl_FragColor = vec4(vec3(clamp(t, 0.0, 1.0)), 1.0);
#elif VIEW == VIEW_ALBEDO
    gl_FragColor = vec4(linear_to_srgb(albedo.rgb), albedo.a);
#else
    // Outgoing radiance: the diffuse albedo * E / pi (design guide, light units) plus F0 times
    // the specular lobes, which only the light model and the headlight have (baked light is
    // diffuse only for now).
    float metallic = u_metallic;
#if METAL_ROUGHNESS_TEXTURE
    vec4 metal_rough = texture2D(u_metallicRoughnessTexture, v_baseUV);
    metallic *= metal_rough.b;
#endif
    vec3 diffuse = albedo.rgb * (1.0 - metallic);
    vec3 f0 = mix(vec3(0.04), albedo.rgb, metallic);
#if PIXEL_SPECULAR || defined(ENVIRONMENT)
    float roughness = u_roughness;
#if METAL_ROUGHNESS_TEXTURE
    roughness *= metal_rough.g;
#endif
#endif
#if PIXEL_SPECULAR
    float exponent = specular_exponent(roughness);
#endif
    vec3 view = normalize(v_toEye);
    vec3 specular = vec3(0.0);
#if PREBAKED > 0
    // Prebaked E/pi at the shading normal (shaders/prebaked.glsl).
    vec3 light_over_pi = prebaked_light_at(n, surface_normal);
#elif MAX_LIGHTS > 0 && LIGHTS_PER_PIXEL
    vec3 light_over_pi = light_model(v_worldPosition, n, surface_normal, view, exponent, specular) / 3.14159265;
#elif MAX_LIGHTS > 0
    vec3 light_over_pi = v_irradiance / 3.14159265;
    specular = v_specular;
#elif LIGHT_PASS
    vec3 light_over_pi = vec3(0.0);
#else
    // Headlight for scenes without lights: E / pi = n.v from the eye, whose lobe peaks where
    // the surface faces the eye.
    float headlight = max(0.0, dot(n, view)) * u_headlight;
    vec3 light_over_pi = vec3(headlight);
    specular = vec3(headlight * 3.14159265 * blinn_phong(n, view, view, exponent));
#endif
#if DIRECTIONAL_LIGHTMAP
    // The baked punctual lights have a direction: their lobe, as the light model's.
    specular = prebaked_lobes(n, view, exponent);
#endif
    specular *= f0;
#ifdef ENVIRONMENT
    // A reflection probe's environment specular (shaders/environment.glsl) at the shading
    // normal, darkened by the occlusion texture (indirect light) and by nothing that darkens
    // direct light. It replaces the even-surround term below, which stands in for it.
    float environment_occlusion = 1.0;
#if OCCLUSION_TEXTURE == 1
    environment_occlusion = 1.0 + u_occlusionStrength * (texture2D(u_occlusionTexture, v_baseUV).r - 1.0);
#elif OCCLUSION_TEXTURE == 2
    environment_occlusion = 1.0 + u_occlusionStrength * (metal_rough.r - 1.0);
#endif
    vec3 environment = environment_specular(v_worldPosition, n, view, f0, roughness) * environment_occlusion;
    specular += environment;
#elif PREBAKED > 0
    // Baked light without direction: a metal reflects it as a rough metal reflects an even
    // surround, F0 times E/pi (the split sum's rough limit), so baked metals are not black
    // and dielectrics' baked frames do not change. With a direction page, the punctual share
    // has its lobe above and only the soft rest is the even surround.
#if DIRECTIONAL_LIGHTMAP
    specular += metallic * f0 * (light_over_pi - prebaked_punctual_all);
#else
    specular += metallic * f0 * light_over_pi;
#endif
#endif
#if LIGHT_PASS
    // One light's share, added onto the base pass: no ambient or emission, fog scales it.
    vec3 radiance = diffuse * light_over_pi + specular;
#ifdef DIFFUSE_LIGHT
    radiance = light_over_pi;
#endif
#ifdef REFLECTIONS_VIEW
    // --view reflections: light passes add none of it.
    radiance = vec3(0.0);
#endif
#if FOG_MODE > 0
    radiance *= fog_factor(length(v_toEye));
#endif
#else
    vec3 emissive = u_emissive;
#if EMISSIVE_TEXTURE
    emissive *= srgb_to_linear(texture2D(u_emissiveTexture, v_baseUV).rgb);
#endif
#if OCCLUSION_TEXTURE == 1
    float occlusion = texture2D(u_occlusionTexture, v_baseUV).r;
#elif OCCLUSION_TEXTURE == 2
    float occlusion = metal_rough.r;
#endif
#if OCCLUSION_TEXTURE > 0
    vec3 ambient = u_ambient * (1.0 + u_occlusionStrength * (occlusion - 1.0));
#else
    vec3 ambient = u_ambient;
#endif
    vec3 radiance = diffuse * (light_over_pi + ambient) + specular + emissive;
#if UNLIT
    // KHR_materials_unlit: the base colour is the outgoing radiance, whatever lights it.
    radiance = albedo.rgb;
#endif
#ifdef DIFFUSE_LIGHT
    // --view diffuse-light (Blender's Diffuse Light pass): the E/pi the diffuse albedo
    // multiplies, from the same sources as above, without the albedo, specular or emission.
    // An unlit surface reflects no light.
#if UNLIT
    radiance = vec3(0.0);
#else
    radiance = light_over_pi + ambient;
#endif
#endif
#ifdef REFLECTIONS_VIEW
    // --view reflections: the environment specular alone (none without a probe, or unlit).
#if defined(ENVIRONMENT) && !UNLIT
    radiance = environment;
#else
    radiance = vec3(0.0);
#endif
#endif
#if FOG_MODE > 0
    radiance = apply_fog(radiance, length(v_toEye));
#endif
#endif
#if OUTPUT_LINEAR
    // Into the accumulation target, exposed already (pre-exposure): an RGBA8 target then
    // holds the range that reaches the screen, not raw photometric values that would clip.
    // The resolve tone maps and encodes.
    gl_FragColor = vec4(radiance * u_exposure * albedo.a, albedo.a);
#else
    gl_FragColor = vec4(linear_to_srgb(tone_map(radiance * u_exposure)), albedo.a);
#endif
#endif
}
