//! Normal maps as the bake sees them: the mapped normal at each of a texel's surface points,
//! so that the light a normal-mapped texel reflects into the first bounce is the light the
//! renderer shows there (at the mapped normals, with Cycles' bump shadowing term where the
//! material has it: `kiln_scene::directional::bump_shadowing`), not the light at the
//! interpolated normal the texel stores. Under a raking light the two differ most: a bumpy
//! wall lit at 15 degrees reflects about 0.8 of its texels' light with the term.

use super::surface::{at_barycentric, corner_uvs, sample};
use crate::raster::SurfaceSample;
use glam::{Mat3, Mat4, Vec3};
use kiln_scene::directional::{bump_shadowing, bump_shadowing_even};
use kiln_scene::{Primitive, Scene};

/// A surface point's mapped normal (world space, unit) and whether its material has the bump
/// shadowing term. A point without a normal map holds its own normal (and so reflects its
/// light unchanged).
pub(in crate::bake) type Bump = (Vec3, bool);

/// The mapped normal at sample `s` of the composed primitives `prims` placed by `world`, whose
/// world-space interpolated normal is `n`: glTF's tangent frame (the renderer's
/// `mapped_normal` in surface.frag), with the bitangent's sign flipped by a mirroring
/// transform as the renderer flips it. `None` where the point's material has no normal map or
/// its primitive no tangents or UVs for it.
pub(in crate::bake) fn mapped_normal(scene: &Scene, prims: &[Primitive], world: &Mat4, n: Vec3, s: &SurfaceSample) -> Option<Bump> {
    let prim = prims.get(s.primitive as usize)?;
    let material = scene.materials.get(prim.material?)?;
    let tex = material.normal_texture?;
    let tangents = prim.tangents.as_ref()?;
    let index = s.triangle as usize * 3;
    let corners: [u32; 3] = prim.indices.get(index..index + 3)?.try_into().ok()?;
    let corner_tangents = [0, 1, 2].map(|k| tangents.get(corners[k] as usize).copied());
    let [Some(a), Some(b), Some(c)] = corner_tangents else { return None };
    let uv = at_barycentric(corner_uvs(prim, corners, &tex)?, s.barycentric);
    let tangent = at_barycentric([a, b, c], s.barycentric);
    let model = Mat3::from_mat4(*world);
    let mirror = if model.determinant() < 0.0 { -1.0 } else { 1.0 };
    let t = model * tangent.truncate();
    let t = (t - n * n.dot(t)).normalize_or_zero();
    if t == Vec3::ZERO {
        return None;
    }
    let bitangent = n.cross(t) * (tangent.w.signum() * mirror);
    let texel = sample(scene, tex.texture, uv, |t| t);
    let m = Vec3::new(texel[0], texel[1], texel[2]) * 2.0 - Vec3::ONE;
    let (x, y) = (m.x * material.normal_scale, m.y * material.normal_scale);
    Some(((t * x + bitangent * y + n * m.z).normalize_or(n), material.bump_shadowing))
}

/// What of a punctual light's irradiance on the surface, `e` at normal `n` from direction `l`
/// (`cos` = n.l > 0), the mapped normal of `bump` receives: Lambert's cosine turned to it, times
/// the bump shadowing term where the material has it.
pub(in crate::bake) fn turned(e: Vec3, bump: Bump, n: Vec3, l: Vec3, cos: f32) -> Vec3 {
    let (mapped, shadowed) = bump;
    let shadowing = if shadowed { bump_shadowing(mapped, n, l) } else { 1.0 };
    e * (mapped.dot(l).max(0.0) / cos * shadowing)
}

/// The share of soft light (even over the hemisphere) a texel's mapped normals see, by its
/// points' weights: (1 + n_mapped.n) / 2 each, times the even light's bump shadowing where the
/// material has it, as the renderer turns the soft rest of a direction page.
pub(in crate::bake) fn soft_share(points: &[(Vec3, Vec3, f32)], bumps: &[Bump]) -> f32 {
    let share = |n: Vec3, (mapped, shadowed): Bump| {
        let c = mapped.dot(n);
        (1.0 + c) * 0.5 * if shadowed { bump_shadowing_even(c) } else { 1.0 }
    };
    points.iter().zip(bumps).map(|(&(_, n, w), &bump)| w * share(n, bump)).sum()
}
