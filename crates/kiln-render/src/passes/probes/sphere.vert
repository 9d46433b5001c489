// The probes view: one small sphere per light probe, a unit sphere's vertex (its own normal)
// moved to the probe and scaled to the view's radius.
attribute vec3 a_position;
uniform mat4 u_viewProjection;
uniform vec3 u_center;
uniform float u_radius;
varying vec3 v_normal;

void main() {
    v_normal = a_position;
    gl_Position = u_viewProjection * vec4(u_center + u_radius * a_position, 1.0);
}
