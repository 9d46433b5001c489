// Shadow volume vertices: w = 1 vertices stay where they are, w = 0 vertices go to infinity
// away from the light (Doom 3's trick: the CPU only chooses indices). With a far plane at
// infinity nothing is clipped. u_light is the light in world space: position with w = 1, or
// the direction towards a directional light with w = 0.
attribute vec4 a_position;

uniform mat4 u_model;
uniform mat4 u_viewProjection;
uniform vec4 u_light;

invariant gl_Position;

void main() {
    vec4 world = u_model * vec4(a_position.xyz, 1.0);
    if (a_position.w > 0.5) {
        gl_Position = u_viewProjection * world;
    } else {
        gl_Position = u_viewProjection * vec4(world.xyz * u_light.w - u_light.xyz, 0.0);
    }
}
