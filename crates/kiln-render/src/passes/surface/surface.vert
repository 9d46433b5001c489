// Base pass vertex shader: the talk's texture-mapping shader plus what later views need.
attribute vec3 a_position;
attribute vec3 a_normal;
attribute vec2 a_uv0;
attribute vec2 a_uv1;
attribute vec4 a_color;

uniform mat4 u_model;
uniform mat3 u_normalMatrix;
uniform mat4 u_viewProjection;
uniform vec3 u_eye;
uniform vec3 u_viewAxis;
#if BASE_UV_TRANSFORM
uniform mat3 u_baseUVTransform;
#endif

varying vec3 v_worldPosition;
varying vec3 v_normal;
varying vec2 v_baseUV;
varying vec4 v_color;
varying float v_viewDepth;
varying vec3 v_toEye;
#if PREBAKED == 1
// Lightmap UV: TEXCOORD_1 through the instance's scale-offset into its page.
uniform vec4 u_lightmapScaleOffset;
varying vec2 v_lightmapUV;
#elif PREBAKED == 2
// The talk's world-space lightmap: world position flattened to the map.
uniform mat4 u_worldMapProjection;
varying vec2 v_lightmapUV;
#elif PREBAKED == 3
// Light probes: the object's SH (probes.glsl) per vertex. Irradiance SH is smooth (a
// quadratic in the normal), and the nine vectors fit the vertex stage's 128 at the GLES2
// minimum where the fragment stage's 16 would not.
varying vec3 v_probeLight;
#endif
#if PREBAKED_DIRECTION
// The direction-aware variant: the OpenGL light model's direction factor per vertex, from
// the (skinned) normal; u_directionLight is the light's position (w = 1) or the direction
// towards it (w = 0).
uniform vec4 u_directionLight;
varying float v_directionFactor;
#endif
#if MAX_LIGHTS > 0 && !LIGHTS_PER_PIXEL
// The talk's per-vertex lighting: irradiance interpolated across the triangle, and, as the
// fixed-function light model does, the specular lobe at the vertices (with the roughness
// factor; the fragment shader multiplies it by F0).
uniform float u_roughness;
varying vec3 v_irradiance;
varying vec3 v_specular;
#endif
#if NORMAL_MAP
// Tangent-space normal mapping: the tangent in world space, and in w the bitangent's sign
// (glTF: bitangent = cross(normal, tangent.xyz) * w), flipped by a mirroring transform.
attribute vec4 a_tangent;
varying vec4 v_tangent;
#endif

// Every pass computes positions with the same expression, so the light passes' depth EQUAL
// test and the shadow volumes' caps meet the base pass's depth exactly.
invariant gl_Position;

void main() {
    vec3 position = a_position;
    vec3 normal = a_normal;
#ifdef MORPH_TARGETS
    morph(position, normal);
#endif
#if SKIN_INFLUENCES > 0
    skin(position, normal);
#endif
    vec4 world = u_model * vec4(position, 1.0);
    v_worldPosition = world.xyz;
    v_normal = u_normalMatrix * normal;
    // BASE_UV picks the TEXCOORD set the base colour texture reads.
#if BASE_UV_TRANSFORM
    v_baseUV = (u_baseUVTransform * vec3(BASE_UV, 1.0)).xy;
#else
    v_baseUV = BASE_UV;
#endif
    v_color = a_color;
    v_viewDepth = dot(world.xyz - u_eye, u_viewAxis);
    v_toEye = u_eye - world.xyz;
#if NORMAL_MAP
    // Tangents turn with the surface (the model matrix, not the normal matrix). A mirroring
    // model matrix (negative determinant) turns cross(normal, tangent) the other way.
    float mirror = sign(dot(cross(u_model[0].xyz, u_model[1].xyz), u_model[2].xyz));
    vec3 tangent = a_tangent.xyz;
#ifdef MORPH_TARGETS
    morph_tangent(tangent);
#endif
#if SKIN_INFLUENCES > 0
    skin_tangent(tangent);
#endif
    v_tangent = vec4((u_model * vec4(tangent, 0.0)).xyz, a_tangent.w * mirror);
#endif
#if PREBAKED_DIRECTION
    v_directionFactor = max(0.0, dot(normalize(v_normal), normalize(u_directionLight.xyz - world.xyz * u_directionLight.w)));
#endif
#if PREBAKED == 1
    v_lightmapUV = a_uv1 * u_lightmapScaleOffset.xy + u_lightmapScaleOffset.zw;
#elif PREBAKED == 2
    v_lightmapUV = (u_worldMapProjection * world).xy;
#elif PREBAKED == 3
    v_probeLight = probe_light_at(normalize(v_normal), world.xyz);
#endif
#if MAX_LIGHTS > 0 && !LIGHTS_PER_PIXEL
    vec3 lobe;
    // Per-vertex light has no normal map: the shading normal is the surface's own.
    vec3 unit_normal = normalize(v_normal);
    v_irradiance = light_model(world.xyz, unit_normal, unit_normal, normalize(v_toEye), specular_exponent(u_roughness), lobe);
    v_specular = lobe;
#endif
    gl_Position = u_viewProjection * world;
}
