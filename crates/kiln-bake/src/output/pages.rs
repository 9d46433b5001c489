//! The lightmap pages and world maps as RGBM PNG images, and the `KILN_lightmaps` object
//! that names them.

use super::writer::Writer;
use super::{BakeOutput, EXTENSION, FORMAT_VERSION};
use crate::error::BakeError;
use kiln_scene::LayerKind;
use serde_json::{json, Value};

/// Encodes a page or map as an RGBA8 RGBM PNG ([`kiln_scene::rgbm::encode`]).
fn rgbm_png(texels: &[[f32; 3]], width: u32, height: u32, range: f32) -> Result<Vec<u8>, BakeError> {
    use image::ImageEncoder;
    let rgba: Vec<u8> = texels.iter().flat_map(|&t| kiln_scene::rgbm::encode(t, range)).collect();
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgba, width, height, image::ExtendedColorType::Rgba8)
        .map_err(BakeError::Png)?;
    Ok(png)
}

/// Appends every layer's pages, then every world map, as images; returns the root
/// `KILN_lightmaps` object that names them.
pub(super) fn lightmap_extension(w: &mut Writer, out: &BakeOutput) -> Result<Value, BakeError> {
    let range = out.rgbm_range;
    let mut layers = Vec::new();
    for (kind, pages) in &out.layers {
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
            LayerKind::Baked => json!({"kind": "baked", "images": images}),
            LayerKind::Light { light } => json!({"kind": "light", "light": light, "images": images}),
        });
    }
    let mut world_maps = Vec::new();
    for (i, m) in out.world_maps.iter().enumerate() {
        let png = rgbm_png(&m.texels, m.width, m.height, range)?;
        let image = w.push_png(png, &format!("{EXTENSION} world map {i}"));
        world_maps.push(json!({
            "light": m.light,
            "image": image,
            "projection": m.projection.to_cols_array().iter().map(|&f| f as f64).collect::<Vec<_>>(),
            "height": m.height_above_floor as f64,
            "width": m.width,
            "heightTexels": m.height,
        }));
    }
    let pages: Vec<Value> = out.page_sizes.iter().map(|&(w, h)| json!({"width": w, "height": h})).collect();
    Ok(json!({
        "version": FORMAT_VERSION,
        "encoding": {"type": "RGBM", "range": range as f64},
        "pages": pages,
        "layers": layers,
        "worldMaps": world_maps,
        "lightModes": out.light_modes.iter().map(|m| match m {
            kiln_scene::LightMode::Baked => "baked",
            kiln_scene::LightMode::Mixed => "mixed",
            kiln_scene::LightMode::Dynamic => "dynamic",
        }).collect::<Vec<_>>(),
    }))
}
