// Shadow volume vertices: w = 1 vertices stay where they are, w <= 0 vertices go away from the
// light (Doom 3's trick: the CPU only chooses indices): to infinity (u_reach = 0 and the box
// off), or no farther than u_reach, past which the caster's shadow rays have all left the
// receivers (FrameCtx::caster_extent): for a point or spot light that distance from the
// light, for a directional light that distance from each vertex along the light's direction.
// With u_boxOn each vertex goes only as far as the rays near its own leave the box
// u_boxMin..u_boxMax that holds every receiver and the eye: the rays within asin(spread /
// distance) of its own, where spread = -w * u_stretch is the longest edge of the triangles
// the vertex is on (in world space: u_stretch is the most the model matrix lengthens a
// vector), so the cone holds the rays through every side quad and cap triangle at the
// vertex; or for a directional light the rays from within spread of it. The chords between
// extruded vertices at angle a apart come no nearer the light than cos(a) times the nearer
// end, so the end moves out by u_margin / cos(a) (cones up to 64 degrees wide; wider ones
// keep u_reach). Each extruded vertex stays on the ray from the light through its caster
// vertex and beyond it, so the sides stay planar and the volume closed. With a far plane at
// infinity nothing is clipped. u_light is the light in world space: position with w = 1, or
// the direction towards a directional light with w = 0.
attribute vec4 a_position;

uniform mat4 u_model;
uniform mat4 u_viewProjection;
uniform vec4 u_light;
uniform float u_reach;
uniform float u_boxOn;
uniform vec3 u_boxMin;
uniform vec3 u_boxMax;
uniform float u_stretch;
uniform float u_margin;

invariant gl_Position;

const float FAR = 1e30;

// Where the last ray within angle asin(sin_a) of u, from `from`, leaves the box, with the
// faces `grow` farther out: the largest of minima is at most the smallest of maxima.
float box_exit(vec3 from, vec3 u, float sin_a, float grow) {
    vec3 c = abs(u);
    vec3 h = mix(from - u_boxMin, u_boxMax - from, step(0.0, u)) + grow;
    float cos_a = sqrt(max(1.0 - sin_a * sin_a, 0.0));
    vec3 cta = c * cos_a - sqrt(max(1.0 - c * c, 0.0)) * sin_a;
    float t = FAR;
    if (cta.x > 1e-3) t = min(t, h.x / cta.x);
    if (cta.y > 1e-3) t = min(t, h.y / cta.y);
    if (cta.z > 1e-3) t = min(t, h.z / cta.z);
    return t;
}

void main() {
    vec4 world = u_model * vec4(a_position.xyz, 1.0);
    float reach = u_reach > 0.0 ? u_reach : FAR;
    if (a_position.w > 0.5) {
        gl_Position = u_viewProjection * world;
    } else if (u_light.w > 0.5 && (u_reach > 0.0 || u_boxOn > 0.5)) {
        vec3 d = world.xyz - u_light.xyz;
        float len = max(length(d), 1e-6);
        float sin_a = -a_position.w * u_stretch / len;
        if (u_boxOn > 0.5 && sin_a < 0.9) {
            float cos_a = sqrt(1.0 - sin_a * sin_a);
            reach = min(reach, box_exit(u_light.xyz, d / len, sin_a, 0.0) * (u_margin / cos_a));
        }
        gl_Position = u_viewProjection * vec4(u_light.xyz + d * max(reach / len, 1.001), 1.0);
    } else if (u_reach > 0.0 || u_boxOn > 0.5) {
        vec3 away = -normalize(u_light.xyz);
        if (u_boxOn > 0.5) {
            reach = min(reach, box_exit(world.xyz, away, 0.0, -a_position.w * u_stretch) * u_margin);
        }
        gl_Position = u_viewProjection * vec4(world.xyz + away * reach, 1.0);
    } else {
        gl_Position = u_viewProjection * vec4(world.xyz * u_light.w - u_light.xyz, 0.0);
    }
}
