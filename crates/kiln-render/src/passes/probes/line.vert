// The probes view's tetrahedra: each edge of the probe mesh as a line in world space.
attribute vec3 a_position;
uniform mat4 u_viewProjection;

void main() {
    gl_Position = u_viewProjection * vec4(a_position, 1.0);
}
