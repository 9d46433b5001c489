// Morph targets (glTF 3.7.2.2) in the vertex shader: the MORPH_TARGETS largest weights'
// displacements, added to the position, normal and tangent before skinning (glTF 3.7.3).
// The other weights were applied on the CPU into the base streams (see attributes.rs), and
// the sum is renormalised here. Attributes that MORPH_SUM does not read stay inactive, so
// only MORPH_TARGETS of each kind take a location (and normals and tangents only where read).
uniform vec4 u_morphWeights;
attribute vec3 a_morphPosition0, a_morphPosition1, a_morphPosition2, a_morphPosition3;
attribute vec3 a_morphNormal0, a_morphNormal1, a_morphNormal2, a_morphNormal3;
attribute vec3 a_morphTangent0, a_morphTangent1, a_morphTangent2, a_morphTangent3;

#if MORPH_TARGETS == 1
#define MORPH_SUM(d0, d1, d2, d3) (u_morphWeights.x * d0)
#elif MORPH_TARGETS == 2
#define MORPH_SUM(d0, d1, d2, d3) (u_morphWeights.x * d0 + u_morphWeights.y * d1)
#elif MORPH_TARGETS == 3
#define MORPH_SUM(d0, d1, d2, d3) (u_morphWeights.x * d0 + u_morphWeights.y * d1 + u_morphWeights.z * d2)
#else
#define MORPH_SUM(d0, d1, d2, d3) (u_morphWeights.x * d0 + u_morphWeights.y * d1 + u_morphWeights.z * d2 + u_morphWeights.w * d3)
#endif

void morph(inout vec3 position, inout vec3 normal) {
    position += MORPH_SUM(a_morphPosition0, a_morphPosition1, a_morphPosition2, a_morphPosition3);
#if MORPH_NORMALS
    normal += MORPH_SUM(a_morphNormal0, a_morphNormal1, a_morphNormal2, a_morphNormal3);
#endif
    normal = normalize(normal);
}

#if NORMAL_MAP
void morph_tangent(inout vec3 tangent) {
#if MORPH_TANGENTS
    tangent += MORPH_SUM(a_morphTangent0, a_morphTangent1, a_morphTangent2, a_morphTangent3);
#endif
    tangent = normalize(tangent);
}
#endif
