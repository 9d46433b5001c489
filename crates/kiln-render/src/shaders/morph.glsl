// Morph targets (glTF 3.7.2.2) in the vertex shader: the MORPH_TARGETS largest weights'
// displacements, added to the position, normal and tangent before skinning (glTF 3.7.3).
// The other weights were applied on the CPU into the base streams (see attributes.rs), and
// the sum is renormalised here. Unused weights are 0.
uniform vec4 u_morphWeights;
attribute vec3 a_morphPosition0;
#if MORPH_TARGETS > 1
attribute vec3 a_morphPosition1;
#endif
#if MORPH_TARGETS > 2
attribute vec3 a_morphPosition2;
#endif
#if MORPH_TARGETS > 3
attribute vec3 a_morphPosition3;
#endif
#if MORPH_NORMALS
attribute vec3 a_morphNormal0;
#if MORPH_TARGETS > 1
attribute vec3 a_morphNormal1;
#endif
#if MORPH_TARGETS > 2
attribute vec3 a_morphNormal2;
#endif
#if MORPH_TARGETS > 3
attribute vec3 a_morphNormal3;
#endif
#endif
#if MORPH_TANGENTS
attribute vec3 a_morphTangent0;
#if MORPH_TARGETS > 1
attribute vec3 a_morphTangent1;
#endif
#if MORPH_TARGETS > 2
attribute vec3 a_morphTangent2;
#endif
#if MORPH_TARGETS > 3
attribute vec3 a_morphTangent3;
#endif
#endif

void morph(inout vec3 position, inout vec3 normal) {
    position += u_morphWeights.x * a_morphPosition0;
#if MORPH_TARGETS > 1
    position += u_morphWeights.y * a_morphPosition1;
#endif
#if MORPH_TARGETS > 2
    position += u_morphWeights.z * a_morphPosition2;
#endif
#if MORPH_TARGETS > 3
    position += u_morphWeights.w * a_morphPosition3;
#endif
#if MORPH_NORMALS
    normal += u_morphWeights.x * a_morphNormal0;
#if MORPH_TARGETS > 1
    normal += u_morphWeights.y * a_morphNormal1;
#endif
#if MORPH_TARGETS > 2
    normal += u_morphWeights.z * a_morphNormal2;
#endif
#if MORPH_TARGETS > 3
    normal += u_morphWeights.w * a_morphNormal3;
#endif
#endif
    normal = normalize(normal);
}

#if NORMAL_MAP
void morph_tangent(inout vec3 tangent) {
#if MORPH_TANGENTS
    tangent += u_morphWeights.x * a_morphTangent0;
#if MORPH_TARGETS > 1
    tangent += u_morphWeights.y * a_morphTangent1;
#endif
#if MORPH_TARGETS > 2
    tangent += u_morphWeights.z * a_morphTangent2;
#endif
#if MORPH_TARGETS > 3
    tangent += u_morphWeights.w * a_morphTangent3;
#endif
#endif
    tangent = normalize(tangent);
}
#endif
