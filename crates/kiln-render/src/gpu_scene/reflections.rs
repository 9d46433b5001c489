//! Reflection probes on the GPU: each probe's cube map (`kiln_scene::reflection`), decoded
//! from the file's plain RGBM and re-encoded as the lightmaps are (`texels::filtered_texels`):
//! half floats where they filter, else the cubed RGBM form.
//!
//! Why not the file's bytes: the GPU filters a cube's texels before the shader decodes them,
//! bilinearly within a face and between two mip levels, and RGBM bytes filtered then decoded
//! are not the decoded radiance filtered (the multiplier steps between neighbours draw
//! contour lines; docs of `kiln_scene::rgbm`). A prefiltered level's texels vary smoothly, so
//! the error would show as bands across a rough reflection. The CPU reference
//! (`ReflectionProbe::sample`) filters decoded radiance; so does the GPU, within 8-bit
//! precision on the cubed form.

use super::texels::{filtered_texels, FilteredTexels};
use glam::Vec3;
use kiln_gl::{Capabilities, CubeTexels, Gl, TextureCube};
use kiln_scene::reflection::ReflectionProbe;
use kiln_scene::Scene;

/// One reflection probe's cube map and what its shader reads with it.
pub struct GpuReflectionProbe {
    /// Its faces, from the file's level `first_level` down to 1x1.
    pub cube: TextureCube,
    /// The RGBM range the texels are encoded at.
    pub range: f32,
    /// The file's levels left out because their side is past the GPU's cube map limit (the
    /// sharpest ones; the shader subtracts it from the LOD it asks for).
    pub first_level: u32,
}

/// Every probe of the file on the GPU, in the file's order. A probe whose levels are not a
/// complete chain of square faces of its size is refused by name.
pub(super) fn upload(
    gl: &Gl,
    caps: &Capabilities,
    scene: &Scene,
    probes: &[ReflectionProbe],
    warnings: &mut Vec<String>,
) -> Result<Vec<GpuReflectionProbe>, String> {
    let max = caps.max_cube_map_texture_size.max(1);
    probes
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let bad = |why: String| format!("reflection probe {i}: {why}; bake the file again with this kiln");
            if !p.size.is_power_of_two() || p.levels.len() != p.size.trailing_zeros() as usize + 1 {
                return Err(bad(format!("a side of {} needs {} mip levels, it has {}", p.size, p.size.max(1).ilog2() + 1, p.levels.len())));
            }
            let first_level = (p.size.max(1).ilog2()).saturating_sub(max.ilog2());
            if first_level > 0 {
                warnings.push(format!(
                    "reflection probe {i} is {} texels a side, more than this GPU's cube map limit of {max}: its sharpest {first_level} \
                     level(s) are left out",
                    p.size
                ));
            }
            let mut encoded = Vec::new();
            for (k, faces) in p.levels.iter().enumerate().skip(first_level as usize) {
                let side = p.size >> k;
                let level: Result<Vec<FilteredTexels>, String> = faces
                    .iter()
                    .map(|&image| {
                        let img = scene
                            .images
                            .get(image)
                            .ok_or_else(|| bad(format!("level {k} names image {image}, which is not in the file")))?;
                        if img.width != side || img.height != side || img.rgba8.len() != (side * side * 4) as usize {
                            return Err(bad(format!("level {k} face {:?} is {}x{}, not {side}x{side}", img.name, img.width, img.height)));
                        }
                        let texels: Vec<Vec3> = img
                            .rgba8
                            .chunks_exact(4)
                            .map(|px| Vec3::from(kiln_scene::rgbm::decode([px[0], px[1], px[2], px[3]], p.range)))
                            .collect();
                        Ok(filtered_texels(caps, &texels, p.range))
                    })
                    .collect();
                encoded.push(level?);
            }
            let levels: Vec<[CubeTexels; 6]> = encoded
                .iter()
                .map(|faces| {
                    std::array::from_fn(|f| match &faces[f] {
                        FilteredTexels::Halves(h) => CubeTexels::Rgba16F(h),
                        FilteredTexels::Bytes(b) => CubeTexels::Rgba8(b),
                    })
                })
                .collect();
            let cube = TextureCube::new(gl, p.size >> first_level, &levels).map_err(|e| bad(e.to_string()))?;
            Ok(GpuReflectionProbe { cube, range: p.range, first_level })
        })
        .collect()
}
