//! Linear light encoded as texels the GPU filters as linear light: the lightmaps' and the
//! reflection probes' one rule.

use kiln_gl::Capabilities;

/// Linear light at `range` as texels the GPU filters as linear light (see `rgbm_texture`).
pub(crate) enum FilteredTexels {
    /// RGBA16F of value / range, alpha 1 (OES_texture_half_float_linear).
    Halves(Vec<u16>),
    /// RGBA8 in the cubed RGBM form.
    Bytes(Vec<u8>),
}

/// `texels` encoded for this GPU as `rgbm_texture` says; the shaders decode both forms
/// alike, `rgb * a³ * range`.
pub(crate) fn filtered_texels(caps: &Capabilities, texels: &[glam::Vec3], range: f32) -> FilteredTexels {
    if caps.half_float_linear_textures() {
        let one = half::f16::ONE.to_bits();
        return FilteredTexels::Halves(
            texels
                .iter()
                .flat_map(|v| {
                    let c = (*v / range).clamp(glam::Vec3::ZERO, glam::Vec3::ONE).to_array().map(|x| half::f16::from_f32(x).to_bits());
                    [c[0], c[1], c[2], one]
                })
                .collect(),
        );
    }
    FilteredTexels::Bytes(texels.iter().flat_map(|v| kiln_scene::rgbm::encode_cubed(v.to_array(), range)).collect())
}
