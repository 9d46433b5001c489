// Shadow volume vertices: w = 1 vertices stay where they are, w = 0 vertices go away from the
// light (Doom 3's trick: the CPU only chooses indices): to infinity (u_reach = 0), or to the
// caster's own extent u_reach, past which its shadow rays have left every receiver
// (FrameCtx::caster_extent), so it covers fewer pixels: for a point or spot light that
// distance from the light, for a directional light that distance from each vertex along the
// light's direction. Each extruded vertex stays on the ray from the light through its caster
// vertex and beyond it, so the sides stay planar and the volume closed. With a far plane at
// infinity nothing is clipped. u_light is the light in world space: position with w = 1, or
// the direction towards a directional light with w = 0.
attribute vec4 a_position;

uniform mat4 u_model;
uniform mat4 u_viewProjection;
uniform vec4 u_light;
uniform float u_reach;

invariant gl_Position;

void main() {
    vec4 world = u_model * vec4(a_position.xyz, 1.0);
    if (a_position.w > 0.5) {
        gl_Position = u_viewProjection * world;
    } else if (u_reach > 0.0 && u_light.w > 0.5) {
        vec3 d = world.xyz - u_light.xyz;
        float len = max(length(d), 1e-6);
        gl_Position = u_viewProjection * vec4(u_light.xyz + d * max(u_reach / len, 1.001), 1.0);
    } else if (u_reach > 0.0) {
        gl_Position = u_viewProjection * vec4(world.xyz - normalize(u_light.xyz) * u_reach, 1.0);
    } else {
        gl_Position = u_viewProjection * vec4(world.xyz * u_light.w - u_light.xyz, 0.0);
    }
}
