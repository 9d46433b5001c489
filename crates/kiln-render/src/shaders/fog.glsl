// The talk's fog, evaluated per fragment on the distance from the eye.
// FOG_MODE 1: linear between u_fogParams.x (start) and .y (end); 2: exp(-u_fogParams.z * d).
#if FOG_MODE > 0
uniform vec3 u_fogParams;
uniform vec3 u_fogColor;

// How much of the surface's own light survives at this distance (1 near, 0 deep in fog).
float fog_factor(float eye_distance) {
#if FOG_MODE == 1
    return clamp((u_fogParams.y - eye_distance) / max(u_fogParams.y - u_fogParams.x, 1e-6), 0.0, 1.0);
#else
    return exp(-u_fogParams.z * eye_distance);
#endif
}

vec3 apply_fog(vec3 linear_color, float eye_distance) {
    return mix(u_fogColor, linear_color, fog_factor(eye_distance));
}
#endif
