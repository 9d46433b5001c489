// Large objects (kiln_probes::light_objects): the probes sampled at two points on the
// object's long axis, u_sh at u_probeA and u_sh2 at u_probeB; a vertex blends them by where
// it lies along the segment (kiln_probes::ObjectLight::at). A small object has both ends at
// its centre and u_sh2 = u_sh: t is 0 and the light is u_sh's alone.
uniform vec3 u_sh2[9];
uniform vec3 u_probeA;
uniform vec3 u_probeB;

vec3 probe_light_at(vec3 n, vec3 p) {
    vec3 d = u_probeB - u_probeA;
    float t = clamp(dot(p - u_probeA, d) / max(dot(d, d), 1e-12), 0.0, 1.0);
    return max(mix(sh_eval(u_sh, n), sh_eval(u_sh2, n), t), vec3(0.0));
}
