//! The page's textures: the scene's, resampled as a WebGL1 GPU at its minimums needs, and the
//! baked file's lightmap pages and world maps, re-encoded as kiln-render uploads them.

use crate::encode::{png, sampler_json};
use anyhow::Context;
use glam::Vec3;
use kiln_gl::Capabilities;
use kiln_render::front::PrebakedTexture;
use kiln_scene::{LayerKind, Scene};
use serde_json::{json, Value};
use std::collections::HashMap;

/// The GLES2 minimum of vertex uniform vectors, which WebGL1 guarantees too: the batches are
/// cut for its palette, as kiln-render cuts them on such a GPU.
pub(crate) const MIN_VERTEX_VECTORS: u32 = 128;
/// WebGL1 at its guaranteed minimum: no NPOT extension, so textures that repeat or mipmap are
/// resampled to powers of two here, as kiln-gl's upload plan does for such GPUs.
fn webgl1_minimums() -> Capabilities {
    Capabilities {
        version: "WebGL 1.0".into(),
        renderer: String::new(),
        vendor: String::new(),
        shading_language: "WebGL GLSL ES 1.0".into(),
        extensions: Default::default(),
        max_vertex_uniform_vectors: MIN_VERTEX_VECTORS,
        max_fragment_uniform_vectors: 16,
        max_vertex_attribs: 8,
        max_texture_image_units: 8,
        max_varying_vectors: 8,
        // The page checks the real limit; this only keeps upload_plan from shrinking.
        max_texture_size: 1 << 14,
        max_renderbuffer_size: 1 << 14,
        max_cube_map_texture_size: 1 << 14,
        max_viewport_dims: [1 << 14; 2],
        forced_minimums: true,
    }
}

/// A scene texture, resampled as a WebGL1 GPU without NPOT support needs.
fn texture_json(scene: &Scene, index: usize) -> anyhow::Result<Value> {
    let t = kiln_render::planned_texture(scene, index, &webgl1_minimums()).map_err(anyhow::Error::msg)?;
    Ok(
        json!({"png": png(t.width, t.height, &t.rgba8)?, "width": t.width, "height": t.height, "sampler": sampler_json(t.sampler, t.mipmaps)}),
    )
}

/// A prebaked texture of the file, re-encoded as kiln-render uploads every layer and world
/// map: in the cubed RGBM form, at one range.
fn prebaked_json(scene: &Scene, t: PrebakedTexture, range: f32) -> anyhow::Result<Value> {
    let b = scene.baked.as_ref().expect("checked");
    let (image, own) = match t {
        PrebakedTexture::Baked(page) => {
            let l = b.layers.iter().find(|l| l.kind == LayerKind::Baked).context("the baked file has no baked layer")?;
            (l.pages[page], l.range)
        }
        PrebakedTexture::Layer { light, page } => {
            let l = b.layers.iter().find(|l| l.kind == LayerKind::Light { light }).context("a light's layer is missing")?;
            (l.pages[page], l.range)
        }
        PrebakedTexture::WorldMap => {
            let m = b.world_maps.iter().find(|m| m.light.is_none()).context("the world map is missing")?;
            (m.image, m.range)
        }
        PrebakedTexture::LightWorldMap(light) => {
            let m = b.world_maps.iter().find(|m| m.light == Some(light)).context("a light's world map is missing")?;
            (m.image, m.range)
        }
        PrebakedTexture::Total(_) => unreachable!("Textures::prebaked encodes the summed pages"),
        PrebakedTexture::Direction(page) => return data_page(scene, *b.directional.get(page).context("a direction page is missing")?),
        PrebakedTexture::SoftDirection(page) => {
            return data_page(scene, *b.soft_directional.get(page).context("a soft direction page is missing")?)
        }
    };
    let img = &scene.images[image];
    // In the cubed form at the page's one range, as kiln-render uploads it.
    let bytes = kiln_scene::rgbm::recode_cubed(&img.rgba8, own, range);
    Ok(json!({"png": png(img.width, img.height, &bytes)?, "width": img.width, "height": img.height, "sampler": clamped()}))
}

/// A direction or soft direction page: data as the file holds it, as kiln-render uploads it
/// (no RGBM to recode).
fn data_page(scene: &Scene, image: usize) -> anyhow::Result<Value> {
    let img = &scene.images[image];
    Ok(json!({"png": png(img.width, img.height, &img.rgba8)?, "width": img.width, "height": img.height, "sampler": clamped()}))
}

/// The file's reflection probes for the page: each one's position, parallax box, the uniforms'
/// level count and RGBM range, and per level its six faces (GL's order) as PNGs in the cubed
/// RGBM form at the probe's range, as kiln-render uploads them where half floats do not filter.
pub(crate) fn reflection_probes_json(scene: &Scene, probes: &[kiln_scene::reflection::ReflectionProbe]) -> anyhow::Result<Vec<Value>> {
    probes
        .iter()
        .map(|p| {
            let levels = p
                .levels
                .iter()
                .map(|faces| {
                    faces
                        .iter()
                        .map(|&i| {
                            let img = scene.images.get(i).context("a reflection probe names an image the file lacks")?;
                            png(img.width, img.height, &kiln_scene::rgbm::recode_cubed(&img.rgba8, p.range, p.range))
                        })
                        .collect::<anyhow::Result<Vec<_>>>()
                })
                .collect::<anyhow::Result<Vec<_>>>()?;
            Ok(json!({
                "position": p.position.to_array(),
                "box": p.parallax.map(|b| [b.min.to_array(), b.max.to_array()]),
                "size": p.size,
                "range": p.range,
                "levels": levels,
            }))
        })
        .collect()
}

/// The sampler of prebaked textures: linear, no mipmaps, clamped.
fn clamped() -> Value {
    json!({"min": 0x2601, "mag": 0x2601, "wrapS": 0x812F, "wrapT": 0x812F, "mipmaps": false})
}

/// Texture slots: scene textures and prebaked ones, each encoded once.
pub(crate) struct Textures<'s> {
    scene: &'s Scene,
    /// The one RGBM range of the layers and world maps (`kiln_render::lightmap_range`).
    pub range: f32,
    /// The lightmap view's summed pages and their range, made when first asked for.
    totals: Option<(Vec<Vec<Vec3>>, f32)>,
    /// The textures, in slot order.
    pub list: Vec<Value>,
    scene_slot: HashMap<usize, usize>,
    prebaked_slot: HashMap<PrebakedTexture, usize>,
}

impl<'s> Textures<'s> {
    /// No textures yet, for a baked scene.
    pub fn new(scene: &'s Scene) -> Self {
        let baked = scene.baked.as_ref().expect("the page draws baked files only");
        let range = kiln_render::lightmap_range(baked);
        Self { scene, range, totals: None, list: Vec::new(), scene_slot: HashMap::new(), prebaked_slot: HashMap::new() }
    }

    fn totals(&mut self) -> anyhow::Result<&(Vec<Vec<Vec3>>, f32)> {
        if self.totals.is_none() {
            let b = self.scene.baked.as_ref().expect("checked");
            self.totals = Some(kiln_render::lightmap_totals(self.scene, b).map_err(anyhow::Error::msg)?);
        }
        Ok(self.totals.as_ref().expect("just made"))
    }

    /// The RGBM range the shaders decode texture `t` with.
    pub fn range_of(&mut self, t: PrebakedTexture) -> anyhow::Result<f32> {
        Ok(if let PrebakedTexture::Total(_) = t { self.totals()?.1 } else { self.range })
    }

    pub fn scene_texture(&mut self, i: usize) -> anyhow::Result<usize> {
        if let Some(&s) = self.scene_slot.get(&i) {
            return Ok(s);
        }
        self.list.push(texture_json(self.scene, i)?);
        self.scene_slot.insert(i, self.list.len() - 1);
        Ok(self.list.len() - 1)
    }

    pub fn prebaked(&mut self, t: PrebakedTexture) -> anyhow::Result<usize> {
        if let Some(&s) = self.prebaked_slot.get(&t) {
            return Ok(s);
        }
        let texture = match t {
            // The lightmap view's page: every layer summed, as kiln-render uploads it.
            PrebakedTexture::Total(page) => {
                let scene = self.scene;
                let b = scene.baked.as_ref().expect("checked");
                let (sums, range) = self.totals()?;
                let (w, h) = b.page_sizes[page];
                let bytes: Vec<u8> = sums[page].iter().flat_map(|v| kiln_scene::rgbm::encode_cubed(v.to_array(), *range)).collect();
                json!({"png": png(w, h, &bytes)?, "width": w, "height": h, "sampler": clamped()})
            }
            _ => prebaked_json(self.scene, t, self.range)?,
        };
        self.list.push(texture);
        self.prebaked_slot.insert(t, self.list.len() - 1);
        Ok(self.list.len() - 1)
    }
}
