// Copy: a finished image onto the window (GLES2 has no framebuffer blit).
uniform sampler2D u_image;
uniform vec2 u_size;

void main() {
    gl_FragColor = texture2D(u_image, gl_FragCoord.xy / u_size);
}
