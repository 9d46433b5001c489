// Light probes (docs/FORMAT.md, KILN_light_probes): the object's blended L2 SH of E/pi, nine
// RGB coefficients in kiln's basis order, evaluated for a unit normal in world space. The
// coefficients are deringed at bake time, so the clamp only guards rounding.
uniform vec3 u_sh[9];

vec3 probe_light(vec3 n) {
    vec3 e = u_sh[0] * 0.2820948
        + (u_sh[1] * n.y + u_sh[2] * n.z + u_sh[3] * n.x) * 0.4886025
        + (u_sh[4] * (n.x * n.y) + u_sh[5] * (n.y * n.z) + u_sh[7] * (n.x * n.z)) * 1.0925484
        + u_sh[6] * (0.3153916 * (3.0 * n.z * n.z - 1.0))
        + u_sh[8] * (0.5462742 * (n.x * n.x - n.y * n.y));
    return max(e, vec3(0.0));
}
