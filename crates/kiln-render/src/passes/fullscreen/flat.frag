// One colour over the viewport (stencil-tested: the stencil-count view).
uniform vec4 u_color;

void main() {
    gl_FragColor = u_color;
}
