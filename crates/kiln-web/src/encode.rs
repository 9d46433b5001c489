//! How the page's data is written: bytes as base64, images as PNG, kiln-gl's sampler and
//! render states as the GL enums the page passes to WebGL, programs as composed headers over
//! shader chunks stored once each.

use base64::Engine;
use kiln_gl::{MinFilter, RenderState, SamplerState, WrapMode};
use kiln_render::passes::ProgramRecipe;
use serde_json::{json, Value};
use std::collections::HashMap;

pub(crate) fn b64(bytes: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

pub(crate) fn f32s(v: impl IntoIterator<Item = f32>) -> String {
    b64(&v.into_iter().flat_map(f32::to_le_bytes).collect::<Vec<u8>>())
}

pub(crate) fn u32s(v: impl IntoIterator<Item = u32>) -> String {
    b64(&v.into_iter().flat_map(u32::to_le_bytes).collect::<Vec<u8>>())
}

pub(crate) fn png(width: u32, height: u32, rgba8: &[u8]) -> anyhow::Result<String> {
    let mut bytes = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new(&mut bytes);
    image::ImageEncoder::write_image(encoder, rgba8, width, height, image::ExtendedColorType::Rgba8)?;
    Ok(b64(&bytes))
}

/// The GL enums of a sampler, as the page passes them to `texParameteri`.
pub(crate) fn sampler_json(s: SamplerState, mipmaps: bool) -> Value {
    let wrap = |w| match w {
        WrapMode::Repeat => 0x2901,
        WrapMode::MirroredRepeat => 0x8370,
        WrapMode::ClampToEdge => 0x812F,
    };
    let min = match s.min {
        MinFilter::Nearest => 0x2600,
        MinFilter::Linear => 0x2601,
        MinFilter::Mipmap { linear: false, between_levels_linear: false } => 0x2700,
        MinFilter::Mipmap { linear: true, between_levels_linear: false } => 0x2701,
        MinFilter::Mipmap { linear: false, between_levels_linear: true } => 0x2702,
        MinFilter::Mipmap { linear: true, between_levels_linear: true } => 0x2703,
    };
    json!({"min": min, "mag": if s.mag_linear { 0x2601 } else { 0x2600 }, "wrapS": wrap(s.wrap_s), "wrapT": wrap(s.wrap_t), "mipmaps": mipmaps})
}

/// A render state as the page applies it: GL enums, `null` for what is off.
pub(crate) fn state_json(s: &RenderState) -> Value {
    let ops = |o: kiln_gl::StencilOps| json!([o.stencil_fail.gl(), o.depth_fail.gl(), o.pass.gl()]);
    json!({
        "depthFunc": s.depth.test.map(|c| c.gl()),
        "depthWrite": s.depth.write,
        "stencil": s.stencil.map(|st| json!({"func": st.compare.gl(), "ref": st.reference, "front": ops(st.front), "back": ops(st.back)})),
        "blend": s.blend.map(|b| json!({
            "equation": if b.reverse_subtract { 0x800B } else { 0x8006 },
            "factors": [b.color.0.gl(), b.color.1.gl(), b.alpha.0.gl(), b.alpha.1.gl()],
        })),
        "colorWrite": s.color_write,
        "cull": s.cull == kiln_gl::Cull::Back,
        "polygonOffset": s.polygon_offset.map(|(f, u)| [f, u]),
    })
}

/// A program as the page builds it: per stage, kiln_gl::compose_source's header (version,
/// precision, defines) and the names of its chunks, which the page appends as they are (each
/// stored ending a line, as compose_source ends them): the page composes nothing itself.
pub(crate) fn recipe_json(r: &ProgramRecipe) -> Value {
    let names = |chunks: &[kiln_render::shaders::Chunk]| chunks.iter().map(|c| c.name).collect::<Vec<_>>();
    let defines: Vec<(&str, &str)> = r.defines.iter().map(|(k, v)| (k.as_ref(), v.as_ref())).collect();
    let header = |stage, extensions: &[&str]| kiln_gl::compose_source_with_extensions(stage, extensions, &defines, &[]);
    let mut recipe = json!({
        "name": r.name,
        "defines": r.defines,
        "header": {
            "vertex": header(kiln_gl::ShaderStage::Vertex, &[]),
            "fragment": header(kiln_gl::ShaderStage::Fragment, &r.extensions),
        },
        "vertex": names(&r.vertex),
        "fragment": names(&r.fragment),
        "attributes": r.attributes,
    });
    // Only programs that require an extension name it (the page enables it before compiling),
    // so other pages' data stays as it was.
    if !r.extensions.is_empty() {
        recipe["extensions"] = json!(r.extensions);
    }
    recipe
}

/// Programs and the chunks they use, each stored once.
#[derive(Default)]
pub(crate) struct Programs {
    names: HashMap<String, usize>,
    pub recipes: Vec<Value>,
    pub chunks: serde_json::Map<String, Value>,
}

impl Programs {
    pub fn add(&mut self, r: &ProgramRecipe) -> usize {
        if let Some(&i) = self.names.get(&r.name) {
            return i;
        }
        for c in r.vertex.iter().chain(&r.fragment) {
            let line_ended = if c.source.ends_with('\n') { c.source.to_string() } else { format!("{}\n", c.source) };
            self.chunks.insert(c.name.into(), line_ended.into());
        }
        self.recipes.push(recipe_json(r));
        self.names.insert(r.name.clone(), self.recipes.len() - 1);
        self.recipes.len() - 1
    }
}
