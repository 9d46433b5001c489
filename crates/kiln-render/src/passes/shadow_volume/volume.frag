// Volumes write only stencil; the shadow-volumes view draws them translucent in u_color.
uniform vec4 u_color;

void main() {
    gl_FragColor = u_color;
}
