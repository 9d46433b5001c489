//! The lightmap pages and world maps as RGBM PNG images, and the `KILN_lightmaps` object
//! that names them.

use super::format::{rgbm_range_of, BakeOutput, EXTENSION, FORMAT_VERSION};
use super::writer::Writer;
use crate::error::BakeError;
use kiln_scene::LayerKind;
use serde_json::{json, Value};

/// Encodes a page, map or cube face as an RGBA8 RGBM PNG ([`kiln_scene::rgbm::encode`]).
pub fn rgbm_png(texels: &[[f32; 3]], width: u32, height: u32, range: f32) -> Result<Vec<u8>, BakeError> {
    use rayon::prelude::*;
    // In parallel: the encoder searches the multiplier, about a microsecond a texel.
    let rgba: Vec<u8> = texels.par_iter().map(|&t| kiln_scene::rgbm::encode(t, range)).collect::<Vec<_>>().concat();
    rgba8_png(&rgba, width, height)
}

/// The direction pages ([`kiln_scene::directional`]) of `vectors` against the baked layer
/// `baked`, as RGBA8 PNGs (linear data).
fn direction_pngs(vectors: &[Vec<[f32; 3]>], baked: &[Vec<[f32; 3]>], sizes: &[(u32, u32)]) -> Result<Vec<Vec<u8>>, BakeError> {
    let mut out = Vec::new();
    for ((v, e0), &(width, height)) in vectors.iter().zip(baked).zip(sizes) {
        let rgba: Vec<u8> =
            v.iter().zip(e0).flat_map(|(v, e)| kiln_scene::directional::encode(glam::Vec3::from(*v), glam::Vec3::from(*e))).collect();
        out.push(rgba8_png(&rgba, width, height)?);
    }
    Ok(out)
}

/// The soft direction pages of the soft light's gradient deviations `deviations`
/// ([`kiln_scene::directional::encode_soft`]), as RGBA8 PNGs (linear data).
fn soft_direction_pngs(deviations: &[Vec<[f32; 3]>], sizes: &[(u32, u32)]) -> Result<Vec<Vec<u8>>, BakeError> {
    let encode = |d: &[f32; 3]| kiln_scene::directional::encode_soft(glam::Vec3::from(*d));
    deviations
        .iter()
        .zip(sizes)
        .map(|(d, &(width, height))| rgba8_png(&d.iter().flat_map(encode).collect::<Vec<u8>>(), width, height))
        .collect()
}

/// RGBA8 texels as a PNG.
fn rgba8_png(rgba: &[u8], width: u32, height: u32) -> Result<Vec<u8>, BakeError> {
    png(rgba, width, height, image::ExtendedColorType::Rgba8)
}

/// 8-bit texels of `color` as a PNG.
pub(super) fn png(texels: &[u8], width: u32, height: u32, color: image::ExtendedColorType) -> Result<Vec<u8>, BakeError> {
    use image::ImageEncoder;
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png).write_image(texels, width, height, color).map_err(BakeError::Png)?;
    Ok(png)
}

/// Appends every layer's pages, then every world map, then the direction pages, as images; returns the root
/// `KILN_lightmaps` object that names them. Each layer and map has its own RGBM range
/// ([`rgbm_range_of`]); `encoding.range` is the largest of them.
pub(super) fn lightmap_extension(w: &mut Writer, out: &BakeOutput) -> Result<Value, BakeError> {
    let mut file_range = f32::MIN_POSITIVE;
    let mut layers = Vec::new();
    for (kind, pages) in &out.layers {
        let range = rgbm_range_of(pages.iter().flatten());
        file_range = file_range.max(range);
        let mut images = Vec::new();
        for (p, (texels, &(width, height))) in pages.iter().zip(&out.page_sizes).enumerate() {
            let png = rgbm_png(texels, width, height, range)?;
            let name = match kind {
                LayerKind::Baked => format!("{EXTENSION} baked page {p}"),
                LayerKind::Light { light } => format!("{EXTENSION} light {light} page {p}"),
            };
            images.push(w.push_png(png, &name));
        }
        layers.push(match kind {
            LayerKind::Baked => json!({"kind": "baked", "images": images, "range": range as f64}),
            LayerKind::Light { light } => json!({"kind": "light", "light": light, "images": images, "range": range as f64}),
        });
    }
    let mut world_maps = Vec::new();
    for (i, m) in out.world_maps.iter().enumerate() {
        let range = rgbm_range_of(&m.texels);
        file_range = file_range.max(range);
        let png = rgbm_png(&m.texels, m.width, m.height, range)?;
        let image = w.push_png(png, &format!("{EXTENSION} world map {i}"));
        world_maps.push(json!({
            "light": m.light,
            "image": image,
            "projection": m.projection.to_cols_array().iter().map(|&f| f as f64).collect::<Vec<_>>(),
            "height": m.height_above_floor as f64,
            "width": m.width,
            "heightTexels": m.height,
            "range": range as f64,
        }));
    }
    let directional = match (&out.direction, out.layers.iter().find(|(k, _)| *k == LayerKind::Baked)) {
        (Some(vectors), Some((_, baked))) => {
            let pngs = direction_pngs(vectors, baked, &out.page_sizes)?;
            let images: Vec<usize> =
                pngs.into_iter().enumerate().map(|(p, png)| w.push_png(png, &format!("{EXTENSION} direction page {p}"))).collect();
            let mut d = json!({"images": images});
            if let Some(deviations) = &out.soft_direction {
                let pngs = soft_direction_pngs(deviations, &out.page_sizes)?;
                let soft: Vec<usize> =
                    pngs.into_iter().enumerate().map(|(p, png)| w.push_png(png, &format!("{EXTENSION} soft direction page {p}"))).collect();
                d["soft"] = json!(soft);
            }
            Some(d)
        }
        _ => None,
    };
    let pages: Vec<Value> = out.page_sizes.iter().map(|&(w, h)| json!({"width": w, "height": h})).collect();
    if layers.is_empty() && world_maps.is_empty() {
        file_range = 1.0;
    }
    let mut ext = json!({
        "version": FORMAT_VERSION,
        "encoding": {"type": "RGBM", "range": file_range as f64},
        "pages": pages,
        "layers": layers,
        "worldMaps": world_maps,
        "lightModes": out.light_modes.iter().map(|m| match m {
            kiln_scene::LightMode::Baked => "baked",
            kiln_scene::LightMode::Mixed => "mixed",
            kiln_scene::LightMode::Dynamic => "dynamic",
        }).collect::<Vec<_>>(),
    });
    if let Some(d) = directional {
        ext["directional"] = d;
    }
    if let Some(sky) = out.sky.filter(|s| !s.is_black()) {
        let rgb = |c: glam::Vec3| c.to_array().map(|x| x as f64);
        ext["sky"] = json!({"horizon": rgb(sky.horizon), "zenith": rgb(sky.zenith)});
    }
    Ok(ext)
}

#[cfg(test)]
mod tests {
    use super::rgbm_range_of;
    use crate::rng::Rng;
    use kiln_scene::rgbm::{decode, encode};

    /// docs/FORMAT.md's bound: a texel whose largest channel is 1% of the range has the
    /// multiplier m = ceil(0.01 * 255) = 3, so its channels step by 3 * range / 255^2 and
    /// decode within half a step, 1.5 * range / 65025: 0.2307% of that largest channel.
    const HALF_STEP_AT_ONE_PERCENT: f32 = 1.5 / 65025.0;
    const RELATIVE_BOUND_AT_ONE_PERCENT: f32 = HALF_STEP_AT_ONE_PERCENT / 0.01;

    #[test]
    fn texels_at_one_percent_of_a_sunlit_page_decode_within_the_stated_bound() {
        // One texel in full sun (a 6,830 lux sun gives E/pi of about 2,174 at normal
        // incidence), the rest at 1% of it (to within 1% of that) with random hues.
        let bright = 6830.0 / std::f32::consts::PI;
        let mut texels = vec![[bright * 0.9, bright, bright * 0.8]];
        let mut rng = Rng::new(7, 0, 0);
        for _ in 0..20_000 {
            let top = 0.01 * bright * (0.99 + 0.02 * rng.next_f32());
            let mut t = [rng.next_f32() * top, rng.next_f32() * top, rng.next_f32() * top];
            t[(rng.next_f32() * 3.0) as usize % 3] = top;
            texels.push(t);
        }
        let range = rgbm_range_of(&texels);
        assert_eq!(range, bright, "the range fits the brightest texel, with no cap");
        assert_eq!(decode(encode(texels[0], range), range)[1], bright, "the brightest texel does not clip");
        // Relative to exactly 1% of the range, whatever the texel's own value.
        let mut worst = 0.0f32;
        for t in &texels[1..] {
            let d = decode(encode(*t, range), range);
            for c in 0..3 {
                assert!((d[c] - t[c]).abs() <= HALF_STEP_AT_ONE_PERCENT * range * 1.0001, "{t:?} decoded {d:?}");
            }
            let c = (0..3).max_by(|&a, &b| t[a].total_cmp(&t[b])).unwrap();
            worst = worst.max((d[c] - t[c]).abs() / (0.01 * range));
        }
        assert!(worst <= RELATIVE_BOUND_AT_ONE_PERCENT * 1.0001, "worst relative error {worst}");
        assert!((0.0023..0.00231).contains(&RELATIVE_BOUND_AT_ONE_PERCENT));
        // The bound is tight: some texel comes within 10% of it.
        assert!(worst > 0.9 * RELATIVE_BOUND_AT_ONE_PERCENT, "worst relative error {worst}");
    }

    #[test]
    fn black_and_non_finite_layers_get_a_usable_range() {
        assert_eq!(rgbm_range_of(&[[0.0; 3]]), 1.0);
        assert_eq!(rgbm_range_of(&[[f32::INFINITY, f32::NAN, 3.0]]), 3.0);
        assert_eq!(rgbm_range_of(&[[1e-9, 0.0, 0.0]]), 1.0);
    }
}
