//! A scene's meshes and textures on the GPU.
//!
//! Primitives are cut into batches when the GPU needs it: where OES_element_index_uint is
//! missing, no batch has more than 65,536 vertices (u16 indices); where a skin has more joints
//! than the uniform palette holds, no batch names more joints than fit, and its joint
//! attributes are re-indexed into its own palette. Textures follow the GLES2 NPOT rules (see
//! `kiln_gl::upload_plan`).

mod caster;
mod reflections;
mod texels;

pub use caster::{GpuCaster, CAP_OFFSET};
pub use reflections::GpuReflectionProbe;
use texels::{filtered_texels, FilteredTexels};

use crate::attributes;
use crate::front::BakedFacts;
use glam::Vec4;
use kiln_gl::{glow, upload_plan, Buffer, Capabilities, Gl, MinFilter, SamplerState, Texture2D, WrapMode};
use kiln_scene::{Aabb, Filter, Primitive, Scene, Wrap, MAX_INFLUENCES};
use std::collections::HashMap;

/// A scene's GPU resources: vertex and index batches, textures and lightmaps. (Shadow
/// casters are the renderer's, built by the front end on first use.)
pub struct GpuScene {
    /// Unique among the process's uploads: the renderer keeps its caster buffers per scene.
    pub id: u64,
    /// Per mesh, per primitive (same indices as the scene).
    pub meshes: Vec<Vec<GpuPrimitive>>,
    /// The scene's textures, resampled to powers of two where GLES2 needs it.
    pub textures: Vec<Texture2D>,
    /// 1x1 white, bound where a material has no texture so one shader serves both.
    pub white: Texture2D,
    /// The baked file's lightmaps, when it has them.
    pub lightmaps: Option<GpuLightmaps>,
    /// What the upload had to change (pages scaled to the GPU's texture limit), once each.
    pub warnings: Vec<String>,
}

/// Prebaked light on the GPU (docs/FORMAT.md).
pub struct GpuLightmaps {
    /// Every layer of a page summed (the lightmap view, the base pass of a frame that wants
    /// every layer), RGBM with `total_range`.
    pub total: Vec<Texture2D>,
    /// The RGBM range of `total`.
    pub total_range: f32,
    /// What the choice of each draw's light needs of the file (lightmapped nodes, which
    /// lights have layers and world maps).
    pub facts: BakedFacts,
    /// The combined world-space map and its projection; RGBM with `range`.
    pub world_map: Option<(Texture2D, glam::Mat4)>,
    /// The RGBM range of the layers and world maps.
    pub range: f32,
    /// The baked layer's pages (RGBM with `range`).
    pub baked_pages: Vec<Texture2D>,
    /// Per mixed light (numbered as `--light N`): its layer's pages.
    pub light_pages: HashMap<usize, Vec<Texture2D>>,
    /// Per light: its world-space map (same projection as the combined one).
    pub light_world_maps: HashMap<usize, Texture2D>,
    /// The baked layer's direction pages (RGBA8 as the file holds them), where it has them.
    pub directions: Vec<Texture2D>,
    /// Their soft direction pages (RGBA8 as the file holds them), where it has them.
    pub soft_directions: Vec<Texture2D>,
    /// The file's reflection probes' cube maps, in the file's order.
    pub reflections: Vec<GpuReflectionProbe>,
}

/// A texture of E/π texels at `range` that the GPU filters as linear light, halved (box
/// filter, in linear light) until it fits the GPU's texture limit (a page too large for it
/// would come out black). Where half floats filter (OES_texture_half_float_linear), RGBA16F
/// of E/π / `range` with alpha 1 (11 bits down to 6e-5 of the range, below which the file's
/// RGBM already errs by more than 4%); otherwise RGBA8 in the cubed RGBM form, whose bytes filter
/// without the plain form's contour lines in dim light ([`kiln_scene::rgbm::encode_cubed`]).
/// The shaders decode both alike: `rgb * a³ * range`.
fn rgbm_texture(
    gl: &Gl,
    caps: &Capabilities,
    what: &str,
    texels: Vec<glam::Vec3>,
    size: (u32, u32),
    range: f32,
    warnings: &mut Vec<String>,
) -> Result<Texture2D, String> {
    let (mut texels, (mut w, mut h)) = (texels, size);
    let max = caps.max_texture_size.max(1);
    while w > max || h > max {
        (texels, w, h) = halve(&texels, w, h);
    }
    if (w, h) != size {
        let (sw, sh) = size;
        warnings.push(format!("{what} is {sw}x{sh} texels, more than this GPU's texture limit of {max}: scaled to {w}x{h} (bake with --max-page {max} to keep every texel)"));
    }
    match filtered_texels(caps, &texels, range) {
        FilteredTexels::Halves(halves) => Texture2D::new_rgba16f(gl, w, h, &halves, SamplerState::CLAMPED_LINEAR),
        FilteredTexels::Bytes(bytes) => Texture2D::new_rgba8(gl, w, h, Some(&bytes), SamplerState::CLAMPED_LINEAR, false),
    }
    .map_err(|e| e.to_string())
}

/// Half the size in each dimension above 1, each texel the mean of the ones it covers.
fn halve(texels: &[glam::Vec3], w: u32, h: u32) -> (Vec<glam::Vec3>, u32, u32) {
    let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
    let (fx, fy) = (w / nw, h / nh);
    let mut out = Vec::with_capacity((nw * nh) as usize);
    for y in 0..nh {
        for x in 0..nw {
            let mut sum = glam::Vec3::ZERO;
            for dy in 0..fy {
                for dx in 0..fx {
                    sum += texels[((y * fy + dy) * w + x * fx + dx) as usize];
                }
            }
            out.push(sum / (fx * fy) as f32);
        }
    }
    (out, nw, nh)
}

fn decode_page(img: &kiln_scene::Image, range: f32) -> Vec<glam::Vec3> {
    img.rgba8.chunks_exact(4).map(|px| glam::Vec3::from(kiln_scene::rgbm::decode([px[0], px[1], px[2], px[3]], range))).collect()
}

/// The one RGBM range the layers and world maps are uploaded in (the largest of their own:
/// the shaders take one range, so those of another are re-encoded to it).
pub fn lightmap_range(b: &kiln_scene::BakedLighting) -> f32 {
    b.layers.iter().map(|l| l.range).chain(b.world_maps.iter().map(|m| m.range)).fold(b.rgbm_range, f32::max)
}

/// The lightmap view's pages: every layer of each page summed (linear E/pi per texel), and
/// the RGBM range they are encoded in (a power of two that holds the brightest).
pub fn lightmap_totals(scene: &Scene, b: &kiln_scene::BakedLighting) -> Result<(Vec<Vec<glam::Vec3>>, f32), String> {
    let mut total_range = 1.0f32;
    let mut sums = Vec::new();
    for (p, &(w, h)) in b.page_sizes.iter().enumerate() {
        let mut sum = vec![glam::Vec3::ZERO; (w * h) as usize];
        for layer in &b.layers {
            let img = &scene.images[layer.pages[p]];
            if img.width != w || img.height != h {
                return Err(format!("lightmap page {p} is {}x{}, not {w}x{h}", img.width, img.height));
            }
            for (s, v) in sum.iter_mut().zip(decode_page(img, layer.range)) {
                *s += v;
            }
        }
        let max = sum.iter().map(|v| v.max_element()).fold(0.0f32, f32::max);
        total_range = total_range.max(max.max(1.0).log2().ceil().exp2());
        sums.push(sum);
    }
    Ok((sums, total_range))
}

fn upload_lightmaps(gl: &Gl, caps: &Capabilities, scene: &Scene, warnings: &mut Vec<String>) -> Result<Option<GpuLightmaps>, String> {
    let Some(b) = &scene.baked else { return Ok(None) };
    let mut total = Vec::new();
    let (sums, total_range) = lightmap_totals(scene, b)?;
    for (p, sum) in sums.into_iter().enumerate() {
        let what = format!("lightmap page {p}");
        total.push(rgbm_texture(gl, caps, &what, sum, b.page_sizes[p], total_range, warnings)?);
    }
    // Layers and maps each have their own RGBM range (docs/FORMAT.md); the shaders take one,
    // so every page is re-encoded at the largest (in the cubed form, as the totals).
    let range = lightmap_range(b);
    let mut texture = |image: usize, own_range: f32| {
        let img = &scene.images[image];
        rgbm_texture(gl, caps, &img.name, decode_page(img, own_range), (img.width, img.height), range, warnings)
    };
    let world_map = match b.world_maps.iter().find(|m| m.light.is_none()) {
        Some(m) => Some((texture(m.image, m.range)?, m.projection)),
        None => None,
    };
    let mut baked_pages = Vec::new();
    let mut light_pages = HashMap::new();
    for layer in &b.layers {
        let pages = layer.pages.iter().map(|&i| texture(i, layer.range)).collect::<Result<Vec<_>, _>>()?;
        match layer.kind {
            kiln_scene::LayerKind::Baked => baked_pages = pages,
            kiln_scene::LayerKind::Light { light } => {
                light_pages.insert(light, pages);
            }
        }
    }
    let mut light_world_maps = HashMap::new();
    for m in &b.world_maps {
        if let Some(l) = m.light {
            light_world_maps.insert(l, texture(m.image, m.range)?);
        }
    }
    // Direction pages are data, uploaded as the file's bytes (they filter as linear values).
    // One past the GPU's texture limit is left out, so normal maps stay flat under baked light.
    let max = caps.max_texture_size.max(1);
    let directions = data_pages(gl, scene, &b.directional, max, warnings, "normal maps stay flat under baked light")?;
    let soft_directions = if directions.is_empty() {
        Vec::new()
    } else {
        data_pages(gl, scene, &b.soft_directional, max, warnings, "soft light turns as if even under normal maps")?
    };
    let mut facts = BakedFacts::of(b);
    facts.directional &= !directions.is_empty();
    facts.soft_directional &= facts.directional && !soft_directions.is_empty();
    let reflections = reflections::upload(gl, caps, scene, &b.reflection_probes, warnings)?;
    Ok(Some(GpuLightmaps {
        total,
        total_range,
        facts,
        world_map,
        range,
        baked_pages,
        light_pages,
        light_world_maps,
        directions,
        soft_directions,
        reflections,
    }))
}

/// Direction or soft direction pages (images `images`), uploaded as the file's bytes (data:
/// they filter as linear values). One past the GPU's texture limit `max` leaves them all out
/// (with a warning ending in `without`).
fn data_pages(
    gl: &Gl,
    scene: &Scene,
    images: &[usize],
    max: u32,
    warnings: &mut Vec<String>,
    without: &str,
) -> Result<Vec<Texture2D>, String> {
    let mut pages = Vec::new();
    for &i in images {
        let img = &scene.images[i];
        if img.width > max || img.height > max {
            warnings.push(format!("{} is larger than this GPU's texture limit of {max}: {without}", img.name));
            return Ok(Vec::new());
        }
        pages.push(
            Texture2D::new_rgba8(gl, img.width, img.height, Some(&img.rgba8), SamplerState::CLAMPED_LINEAR, false)
                .map_err(|e| e.to_string())?,
        );
    }
    Ok(pages)
}

/// One glTF primitive on the GPU, in as many batches as the GPU's limits need.
pub struct GpuPrimitive {
    /// Its batches.
    pub batches: Vec<Batch>,
    /// Its material, if any.
    pub material: Option<usize>,
    /// Bind-pose bounds in mesh space.
    pub bounds: Aabb,
    /// Influences per vertex the skinning shader needs (0, 1, 2, 4 or 8).
    pub skin_influences: u8,
    /// Its batches carry a TANGENT stream (normal maps).
    pub tangents: bool,
    /// Its morph targets (0: not morphed).
    pub morph_targets: usize,
    /// How many of them the GPU applies per draw, and which displacements it reads
    /// ([`attributes::morph_gpu_targets`]).
    pub morph: attributes::MorphLayout,
}

/// One morph target's displacements for one batch.
pub struct TargetBuffers {
    /// Position displacements (vec3).
    pub position: Buffer,
    /// Normal displacements, where the target has them and the layout reads them.
    pub normal: Option<Buffer>,
    /// Tangent displacements, likewise.
    pub tangent: Option<Buffer>,
}

/// A drawable part of a primitive: vertex streams, indices and, for skins, its palette.
pub struct Batch {
    /// (attribute location, buffer, components); attributes a primitive lacks are absent.
    pub attributes: Vec<(u32, Buffer, i32)>,
    /// The index buffer.
    pub indices: Buffer,
    /// `UNSIGNED_SHORT` or `UNSIGNED_INT`.
    pub index_type: u32,
    /// Indices to draw.
    pub index_count: i32,
    /// Skin joint indices this batch's joint attributes refer to, in palette order.
    pub palette: Vec<u16>,
    /// The primitive's vertices it holds, in batch order (kept for morphed primitives, whose
    /// base streams the CPU rebuilds).
    pub vertices: Vec<u32>,
    /// Per morph target, its displacements (empty when not morphed).
    pub targets: Vec<TargetBuffers>,
}

/// One batch before upload: which original vertices it holds, its triangles in local
/// vertex numbers, and (for skins) its palette.
#[derive(Debug, Default)]
pub struct BatchPlan {
    /// The primitive's vertices the batch holds, in batch order.
    pub vertices: Vec<u32>,
    /// Its triangles, as indices into `vertices`.
    pub indices: Vec<u32>,
    /// The skin joints its vertices use, in palette order (empty without `joints_of`).
    pub palette: Vec<u16>,
}

/// Cuts a triangle list into batches of at most `max_vertices` distinct vertices and, when
/// `joints_of` is given, at most `max_joints` distinct joints (`joints_of(v)` lists the
/// joints vertex v uses). Triangles keep their order; greedy, which keeps batches spatially
/// coherent for meshes whose triangles are.
pub fn plan_batches(
    indices: &[u32],
    vertex_count: usize,
    max_vertices: usize,
    joints_of: Option<&dyn Fn(u32) -> Vec<u16>>,
    max_joints: usize,
) -> Vec<BatchPlan> {
    let mut batches = Vec::new();
    let mut remap = vec![u32::MAX; vertex_count];
    let mut joint_slot: std::collections::HashMap<u16, u16> = Default::default();
    let mut cur = BatchPlan::default();
    for tri in indices.chunks_exact(3) {
        let new_vertices = {
            let mut n = 0;
            for (k, &v) in tri.iter().enumerate() {
                if remap[v as usize] == u32::MAX && !tri[..k].contains(&v) {
                    n += 1;
                }
            }
            n
        };
        let mut new_joints: Vec<u16> = Vec::new();
        if let Some(f) = joints_of {
            for &v in tri {
                for j in f(v) {
                    if !joint_slot.contains_key(&j) && !new_joints.contains(&j) {
                        new_joints.push(j);
                    }
                }
            }
        }
        if !cur.indices.is_empty()
            && (cur.vertices.len() + new_vertices > max_vertices || cur.palette.len() + new_joints.len() > max_joints)
        {
            for &v in &cur.vertices {
                remap[v as usize] = u32::MAX;
            }
            joint_slot.clear();
            batches.push(std::mem::take(&mut cur));
            all_joints_of_triangle(&mut new_joints, tri, joints_of);
        }
        for j in new_joints {
            joint_slot.insert(j, cur.palette.len() as u16);
            cur.palette.push(j);
        }
        for &v in tri {
            if remap[v as usize] == u32::MAX {
                remap[v as usize] = cur.vertices.len() as u32;
                cur.vertices.push(v);
            }
            cur.indices.push(remap[v as usize]);
        }
    }
    if !cur.indices.is_empty() {
        batches.push(cur);
    }
    batches
}

/// After a flush every joint of the triangle is new to the fresh batch.
fn all_joints_of_triangle(new_joints: &mut Vec<u16>, tri: &[u32], joints_of: Option<&dyn Fn(u32) -> Vec<u16>>) {
    new_joints.clear();
    if let Some(f) = joints_of {
        for &v in tri {
            for j in f(v) {
                if !new_joints.contains(&j) {
                    new_joints.push(j);
                }
            }
        }
    }
}

fn f32_bytes(v: &[f32]) -> &[u8] {
    // SAFETY: f32 has no padding or invalid bit patterns; alignment only decreases.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast(), std::mem::size_of_val(v)) }
}

/// A scene texture as a GPU with these limits takes it: its pixels (resampled to powers of two
/// where the GLES2 NPOT rules need it), its sampler and whether it mipmaps. What
/// [`GpuScene::upload`] uploads, and what other renderers of kiln's frame (`kiln web`'s page,
/// at WebGL1's minimums) upload for the same limits.
pub struct PlannedTexture<'s> {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// RGBA8, row 0 first.
    pub rgba8: std::borrow::Cow<'s, [u8]>,
    /// How it is sampled.
    pub sampler: SamplerState,
    /// Whether mipmaps are generated.
    pub mipmaps: bool,
}

/// Scene texture `index` planned for a GPU with `caps` (see [`PlannedTexture`]).
pub fn planned_texture<'s>(scene: &'s Scene, index: usize, caps: &Capabilities) -> Result<PlannedTexture<'s>, String> {
    let t = &scene.textures[index];
    let img = &scene.images[t.image];
    let plan = upload_plan(img.width, img.height, sampler_state(&t.sampler), caps);
    let (width, height, rgba8) = match plan.resize_to {
        None => (img.width, img.height, std::borrow::Cow::Borrowed(img.rgba8.as_slice())),
        Some((w, h)) => {
            let src = image::RgbaImage::from_raw(img.width, img.height, img.rgba8.clone())
                .ok_or_else(|| format!("{}: pixel data does not match its size", img.name))?;
            (w, h, std::borrow::Cow::Owned(image::imageops::resize(&src, w, h, image::imageops::FilterType::Triangle).into_raw()))
        }
    };
    Ok(PlannedTexture { width, height, rgba8, sampler: plan.sampler, mipmaps: plan.mipmaps })
}

/// A glTF sampler as kiln-gl states it.
pub fn sampler_state(s: &kiln_scene::Sampler) -> SamplerState {
    let wrap = |w| match w {
        Wrap::Repeat => WrapMode::Repeat,
        Wrap::MirroredRepeat => WrapMode::MirroredRepeat,
        Wrap::ClampToEdge => WrapMode::ClampToEdge,
    };
    let min = match s.mipmap {
        None => {
            if s.min == Filter::Linear {
                MinFilter::Linear
            } else {
                MinFilter::Nearest
            }
        }
        Some(between) => MinFilter::Mipmap { linear: s.min == Filter::Linear, between_levels_linear: between == Filter::Linear },
    };
    SamplerState { mag_linear: s.mag == Filter::Linear, min, wrap_s: wrap(s.wrap_s), wrap_t: wrap(s.wrap_t) }
}

/// Whether a primitive's batches carry its tangents: where it has them and eight influences
/// do not take the TANGENT slot (see `attributes`).
pub fn tangent_stream(p: &Primitive) -> bool {
    p.tangents.is_some() && p.influences.as_ref().map_or(0, |i| skin_shader_influences(i.max_used)) <= 4
}

/// The skinning shader for a primitive that uses up to `max_used` influences per vertex.
pub fn skin_shader_influences(max_used: usize) -> u8 {
    match max_used {
        0 => 0,
        1 => 1,
        2 => 2,
        3 | 4 => 4,
        _ => 8,
    }
}

impl GpuScene {
    /// `palette_joints` bounds the joints one batch may name (see `limits::palette_joints_for`).
    pub fn upload(gl: &Gl, caps: &Capabilities, scene: &Scene, palette_joints: u16) -> Result<Self, String> {
        let textures = (0..scene.textures.len())
            .map(|i| {
                let t = planned_texture(scene, i, caps)?;
                Texture2D::new_rgba8(gl, t.width, t.height, Some(&t.rgba8), t.sampler, t.mipmaps).map_err(|e| e.to_string())
            })
            .collect::<Result<Vec<_>, _>>()?;
        let white = Texture2D::new_rgba8(gl, 1, 1, Some(&[255; 4]), SamplerState::CLAMPED_LINEAR, false).map_err(|e| e.to_string())?;
        let meshes = scene
            .meshes
            .iter()
            .map(|m| m.primitives.iter().map(|p| upload_primitive(gl, caps, p, palette_joints)).collect::<Result<Vec<_>, _>>())
            .collect::<Result<Vec<_>, _>>()?;
        let mut warnings = Vec::new();
        let lightmaps = upload_lightmaps(gl, caps, scene, &mut warnings)?;
        static UPLOADS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);
        let id = UPLOADS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Ok(Self { id, meshes, textures, white, lightmaps, warnings })
    }
}

impl GpuScene {
    /// What the front end needs of the uploaded lightmaps (`None`: an unbaked scene).
    pub fn baked_facts(&self) -> Option<&BakedFacts> {
        self.lightmaps.as_ref().map(|l| &l.facts)
    }
}

/// One batch of a primitive as the GPU takes it, before upload: its vertex streams
/// (attribute location, floats, components per vertex), triangles in batch vertex numbers,
/// and for skins the joints its palette holds (joint attributes hold palette slots).
#[derive(Debug, Default)]
pub struct BatchData {
    /// (attribute location, data, components); attributes a primitive lacks are absent.
    pub streams: Vec<(u32, Vec<f32>, i32)>,
    /// Its triangles.
    pub indices: Vec<u32>,
    /// Skin joint indices, in palette order.
    pub palette: Vec<u16>,
    /// The primitive's vertices it holds, in batch order.
    pub vertices: Vec<u32>,
}

/// A primitive cut into batches of at most `max_vertices` vertices and `palette_joints`
/// joints, with their vertex streams: what [`GpuScene::upload`] puts on the GPU, and what
/// other renderers of kiln's frame (`kiln web`'s page) draw for the same limits.
pub fn primitive_batches(p: &Primitive, max_vertices: usize, palette_joints: u16) -> Vec<BatchData> {
    let n = p.positions.len();
    let skin_influences = p.influences.as_ref().map_or(0, |i| skin_shader_influences(i.max_used));
    let joints_of = p.influences.as_ref().map(|inf| move |v: u32| -> Vec<u16> { inf.vertex(v as usize).map(|(j, _)| j).collect() });
    let plans = if joints_of.is_none() && n <= max_vertices {
        // The common case needs no planning: the whole primitive is one batch.
        vec![BatchPlan { vertices: (0..n as u32).collect(), indices: p.indices.clone(), palette: Vec::new() }]
    } else {
        let f = joints_of.as_ref().map(|f| f as &dyn Fn(u32) -> Vec<u16>);
        plan_batches(&p.indices, n, max_vertices, f, palette_joints as usize)
    };
    let mut batches = Vec::new();
    for plan in plans {
        let verts = &plan.vertices;
        let gather = |src: &[f32], n: usize| -> Vec<f32> {
            verts.iter().flat_map(|&v| src[v as usize * n..v as usize * n + n].iter().copied()).collect()
        };
        let flat3 = |v: &[glam::Vec3]| v.iter().flat_map(|x| x.to_array()).collect::<Vec<f32>>();
        let flat2 = |v: &[glam::Vec2]| v.iter().flat_map(|x| x.to_array()).collect::<Vec<f32>>();
        let flat4 = |v: &[Vec4]| v.iter().flat_map(|x| x.to_array()).collect::<Vec<f32>>();
        let mut streams: Vec<(u32, Vec<f32>, i32)> =
            vec![(attributes::POSITION, gather(&flat3(&p.positions), 3), 3), (attributes::NORMAL, gather(&flat3(&p.normals), 3), 3)];
        if let Some(uv) = &p.uv0 {
            streams.push((attributes::UV0, gather(&flat2(uv), 2), 2));
        }
        // Eight influences take the UV1 slot (see `attributes`).
        if let (Some(uv), true) = (&p.uv1, skin_influences <= 4) {
            streams.push((attributes::UV1, gather(&flat2(uv), 2), 2));
        }
        if let Some(c) = &p.colors {
            streams.push((attributes::COLOR, gather(&flat4(c), 4), 4));
        }
        if let (Some(t), true) = (&p.tangents, tangent_stream(p)) {
            streams.push((attributes::TANGENT, gather(&flat4(t), 4), 4));
        }
        if let Some(inf) = &p.influences {
            // Joint attributes hold palette slots, not skin joint indices.
            let slot: std::collections::HashMap<u16, f32> = plan.palette.iter().enumerate().map(|(i, &j)| (j, i as f32)).collect();
            let sets = if skin_influences > 4 { 2 } else { 1 };
            for set in 0..sets {
                let (mut js, mut ws) = (Vec::with_capacity(verts.len() * 4), Vec::with_capacity(verts.len() * 4));
                for &v in verts {
                    for k in set * 4..set * 4 + 4 {
                        let i = v as usize * MAX_INFLUENCES + k;
                        let w = inf.weights[i];
                        ws.push(w);
                        js.push(if w > 0.0 { slot[&inf.joints[i]] } else { 0.0 });
                    }
                }
                let (jl, wl) =
                    if set == 0 { (attributes::JOINTS0, attributes::WEIGHTS0) } else { (attributes::JOINTS1, attributes::WEIGHTS1) };
                streams.push((jl, js, 4));
                streams.push((wl, ws, 4));
            }
        }
        batches.push(BatchData { streams, indices: plan.indices, palette: plan.palette, vertices: plan.vertices });
    }
    batches
}

/// The morph layout a primitive is drawn with on a GPU with `max_attributes` attributes:
/// normal displacements where a target has them, tangent ones where one has them and the
/// primitive's tangents are drawn.
pub fn morph_layout(p: &Primitive, max_attributes: u32) -> attributes::MorphLayout {
    let normals = p.targets.iter().any(|t| t.normals.is_some());
    let tangents = tangent_stream(p) && p.targets.iter().any(|t| t.tangents.is_some());
    attributes::morph_gpu_targets(p.targets.len(), normals, tangents, max_attributes)
}

/// Each target's displacements gathered for a batch's `vertices`.
fn target_buffers(gl: &Gl, p: &Primitive, layout: attributes::MorphLayout, vertices: &[u32]) -> Result<Vec<TargetBuffers>, String> {
    let upload = |v: &[glam::Vec3]| {
        let flat: Vec<f32> = vertices.iter().flat_map(|&i| v[i as usize].to_array()).collect();
        Buffer::new(gl, glow::ARRAY_BUFFER, f32_bytes(&flat), glow::STATIC_DRAW).map_err(|e| e.to_string())
    };
    p.targets
        .iter()
        .map(|t| {
            Ok(TargetBuffers {
                position: upload(&t.positions)?,
                normal: t.normals.as_deref().filter(|_| layout.normals).map(upload).transpose()?,
                tangent: t.tangents.as_deref().filter(|_| layout.tangents).map(upload).transpose()?,
            })
        })
        .collect()
}

fn upload_primitive(gl: &Gl, caps: &Capabilities, p: &Primitive, palette_joints: u16) -> Result<GpuPrimitive, String> {
    let max_vertices = if caps.element_index_uint() { usize::MAX } else { 1 << 16 };
    let skin_influences = p.influences.as_ref().map_or(0, |i| skin_shader_influences(i.max_used));
    let morph = morph_layout(p, caps.max_vertex_attribs);
    let mut batches = Vec::new();
    for batch in primitive_batches(p, max_vertices, palette_joints) {
        let vertex_count = batch.streams[0].1.len() / 3;
        let attributes = batch
            .streams
            .into_iter()
            .map(|(loc, data, n)| {
                Ok((loc, Buffer::new(gl, glow::ARRAY_BUFFER, f32_bytes(&data), glow::STATIC_DRAW).map_err(|e| e.to_string())?, n))
            })
            .collect::<Result<Vec<_>, String>>()?;
        let (index_bytes, index_type): (Vec<u8>, u32) = if vertex_count <= 1 << 16 {
            (batch.indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(), glow::UNSIGNED_SHORT)
        } else {
            (batch.indices.iter().flat_map(|i| i.to_le_bytes()).collect(), glow::UNSIGNED_INT)
        };
        let indices = Buffer::new(gl, glow::ELEMENT_ARRAY_BUFFER, &index_bytes, glow::STATIC_DRAW).map_err(|e| e.to_string())?;
        let (targets, vertices) = match p.targets.is_empty() {
            true => (Vec::new(), Vec::new()),
            false => (target_buffers(gl, p, morph, &batch.vertices)?, batch.vertices),
        };
        let index_count = batch.indices.len() as i32;
        batches.push(Batch { attributes, indices, index_type, index_count, palette: batch.palette, vertices, targets });
    }
    let tangents = tangent_stream(p);
    Ok(GpuPrimitive { batches, material: p.material, bounds: p.bounds, skin_influences, tangents, morph_targets: p.targets.len(), morph })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn u16_split_keeps_every_triangle_and_bounds_each_batch() {
        // A strip of 1000 triangles over 1002 vertices, split into batches of at most 100.
        let idx: Vec<u32> = (0..1000u32).flat_map(|i| [i, i + 1, i + 2]).collect();
        let batches = plan_batches(&idx, 1002, 100, None, usize::MAX);
        assert!(batches.len() >= 10);
        let mut rebuilt = Vec::new();
        for b in &batches {
            assert!(b.vertices.len() <= 100);
            rebuilt.extend(b.indices.iter().map(|&l| b.vertices[l as usize]));
        }
        assert_eq!(rebuilt, idx);
    }

    #[test]
    fn palette_split_bounds_the_joints_of_each_batch() {
        // 300 triangles; vertex v uses joints v % 43 and (v + 7) % 43: 43 joints in all.
        let idx: Vec<u32> = (0..300u32).flat_map(|i| [i, i + 1, i + 2]).collect();
        let joints = |v: u32| vec![(v % 43) as u16, ((v + 7) % 43) as u16];
        let batches = plan_batches(&idx, 302, usize::MAX, Some(&joints), 25);
        assert!(batches.len() >= 2);
        let mut rebuilt = Vec::new();
        for b in &batches {
            assert!(b.palette.len() <= 25, "{}", b.palette.len());
            for &l in &b.indices {
                let v = b.vertices[l as usize];
                for j in joints(v) {
                    assert!(b.palette.contains(&j), "batch lacks joint {j} of vertex {v}");
                }
                rebuilt.push(v);
            }
        }
        assert_eq!(rebuilt, idx);
    }
}
