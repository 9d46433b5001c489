// Light probes (docs/FORMAT.md, KILN_light_probes): the object's blended L2 SH of E/pi, nine
// RGB coefficients in kiln's basis order, evaluated for a unit normal in world space. The
// coefficients are deringed at bake time, so the clamp only guards rounding.
uniform vec3 u_sh[9];

vec3 sh_eval(vec3 c[9], vec3 n) {
    return c[0] * 0.2820948
        + (c[1] * n.y + c[2] * n.z + c[3] * n.x) * 0.4886025
        + (c[4] * (n.x * n.y) + c[5] * (n.y * n.z) + c[7] * (n.x * n.z)) * 1.0925484
        + c[6] * (0.3153916 * (3.0 * n.z * n.z - 1.0))
        + c[8] * (0.5462742 * (n.x * n.x - n.y * n.y));
}

vec3 probe_light(vec3 n) {
    return max(sh_eval(u_sh, n), vec3(0.0));
}
