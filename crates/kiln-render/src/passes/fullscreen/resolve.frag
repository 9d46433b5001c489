// Resolve: the accumulated linear light (premultiplied by coverage) to the output image,
// exposed and sRGB-encoded, over the background.
uniform sampler2D u_scene;
uniform vec2 u_size;
uniform float u_exposure;
uniform vec4 u_background;

void main() {
    vec4 c = texture2D(u_scene, gl_FragCoord.xy / u_size);
    if (c.a <= 0.0) {
        gl_FragColor = u_background;
    } else {
        vec3 rgb = linear_to_srgb(c.rgb / c.a * u_exposure);
        if (u_background.a <= 0.0) {
            gl_FragColor = vec4(rgb, c.a);
        } else {
            gl_FragColor = vec4(mix(u_background.rgb, rgb, c.a), mix(u_background.a, 1.0, c.a));
        }
    }
}
