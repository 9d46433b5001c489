// Linear-blend skinning (the talk's skinning shaders), in the vertex shader.
// SKIN_INFLUENCES: 1 (rigid), 2 (the talk's optimised two-bone shader), 4, or 8 (two
// joint/weight sets). SKIN_TEXTBOOK: the talk's textbook loop over the influences with a
// branch per weight, kept for comparison. The palette holds PALETTE_JOINTS joints as three
// vec4 rows each (the top three rows of the mesh-space joint matrix), so 128 vertex uniform
// vectors hold about 26 joints beside the other uniforms; larger skins are drawn in batches.
#if SKIN_INFLUENCES > 0
attribute vec4 a_joints0;
attribute vec4 a_weights0;
#if SKIN_INFLUENCES > 4
attribute vec4 a_joints1;
attribute vec4 a_weights1;
#endif
uniform vec4 u_joints[3 * PALETTE_JOINTS];

// Normals go through the cofactor of the 3x3 part (det * inverse transpose): correct under
// non-uniform scale, and no matrix inverse in the shader.
vec3 cofactor_normal(vec4 r0, vec4 r1, vec4 r2, vec3 n) {
    vec3 c0 = vec3(r0.x, r1.x, r2.x);
    vec3 c1 = vec3(r0.y, r1.y, r2.y);
    vec3 c2 = vec3(r0.z, r1.z, r2.z);
    vec3 m = cross(c1, c2) * n.x + cross(c2, c0) * n.y + cross(c0, c1) * n.z;
    return dot(c0, cross(c1, c2)) < 0.0 ? -m : m;
}

#if SKIN_TEXTBOOK
// One influence of the textbook loop: the joint transforms the position, weighted, summed.
void influence(float j, float w, vec4 p, vec3 n, inout vec3 sp, inout vec3 sn) {
    if (w > 0.0) {
        int i = int(j) * 3;
        vec4 r0 = u_joints[i];
        vec4 r1 = u_joints[i + 1];
        vec4 r2 = u_joints[i + 2];
        sp += w * vec3(dot(r0, p), dot(r1, p), dot(r2, p));
        sn += w * cofactor_normal(r0, r1, r2, n);
    }
}

void skin(inout vec3 position, inout vec3 normal) {
    vec4 p = vec4(position, 1.0);
    vec3 sp = vec3(0.0);
    vec3 sn = vec3(0.0);
    for (int k = 0; k < 4; k++) {
        if (k >= SKIN_INFLUENCES) break;
        influence(a_joints0[k], a_weights0[k], p, normal, sp, sn);
    }
#if SKIN_INFLUENCES > 4
    for (int k = 0; k < 4; k++) {
        influence(a_joints1[k], a_weights1[k], p, normal, sp, sn);
    }
#endif
    position = sp;
    normal = sn;
}

#if NORMAL_MAP
// A normal map's tangent turns with each joint's 3x3 part, as positions do.
void influence_tangent(float j, float w, vec3 t, inout vec3 st) {
    if (w > 0.0) {
        int i = int(j) * 3;
        st += w * vec3(dot(u_joints[i].xyz, t), dot(u_joints[i + 1].xyz, t), dot(u_joints[i + 2].xyz, t));
    }
}

void skin_tangent(inout vec3 tangent) {
    vec3 st = vec3(0.0);
    for (int k = 0; k < 4; k++) {
        if (k >= SKIN_INFLUENCES) break;
        influence_tangent(a_joints0[k], a_weights0[k], tangent, st);
    }
    tangent = st;
}
#endif
#else
void blend(float j, float w, inout vec4 r0, inout vec4 r1, inout vec4 r2) {
    int i = int(j) * 3;
    r0 += w * u_joints[i];
    r1 += w * u_joints[i + 1];
    r2 += w * u_joints[i + 2];
}

// The weighted sum of the vertex's joint matrices (three rows).
void blended_rows(inout vec4 r0, inout vec4 r1, inout vec4 r2) {
    blend(a_joints0.x, a_weights0.x, r0, r1, r2);
#if SKIN_INFLUENCES >= 2
    blend(a_joints0.y, a_weights0.y, r0, r1, r2);
#endif
#if SKIN_INFLUENCES >= 4
    blend(a_joints0.z, a_weights0.z, r0, r1, r2);
    blend(a_joints0.w, a_weights0.w, r0, r1, r2);
#endif
#if SKIN_INFLUENCES >= 8
    blend(a_joints1.x, a_weights1.x, r0, r1, r2);
    blend(a_joints1.y, a_weights1.y, r0, r1, r2);
    blend(a_joints1.z, a_weights1.z, r0, r1, r2);
    blend(a_joints1.w, a_weights1.w, r0, r1, r2);
#endif
}

void skin(inout vec3 position, inout vec3 normal) {
    vec4 r0 = vec4(0.0);
    vec4 r1 = vec4(0.0);
    vec4 r2 = vec4(0.0);
    blended_rows(r0, r1, r2);
    vec4 p = vec4(position, 1.0);
    position = vec3(dot(r0, p), dot(r1, p), dot(r2, p));
    normal = cofactor_normal(r0, r1, r2, normal);
}

#if NORMAL_MAP
// A normal map's tangent turns with the blended matrix's 3x3 part, as positions do.
void skin_tangent(inout vec3 tangent) {
    vec4 r0 = vec4(0.0);
    vec4 r1 = vec4(0.0);
    vec4 r2 = vec4(0.0);
    blended_rows(r0, r1, r2);
    tangent = vec3(dot(r0.xyz, tangent), dot(r1.xyz, tangent), dot(r2.xyz, tangent));
}
#endif
#endif
#endif
