// A probe's sphere shaded by its own SH (probes.glsl, the chunk the surfaces read) per pixel
// at the sphere's normal: the light a small white diffuse sphere there would show, linear
// into the accumulation target that the resolve exposes.
varying vec3 v_normal;

void main() {
    gl_FragColor = vec4(probe_light(normalize(v_normal)), 1.0);
}
