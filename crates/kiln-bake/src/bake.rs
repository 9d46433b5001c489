//! The world export, end to end: lightmap layouts per mesh, instances packed into
//! power-of-two pages, texels rasterised to surface points, direct light from every punctual
//! light and from emissive triangles with ray-cast occlusion, diffuse bounces, layers, world
//! maps and dilation. Everything that draws random numbers keys them by texel and sample,
//! and results are gathered in texel order, so the bytes do not depend on the thread count.

use crate::light::{cosine_direction, AreaLights, AreaTriangle, BakeLight};
use crate::output::{BakeOutput, WorldMapData};
use crate::raster::{rasterize_texels, TexelSamples};
use crate::rng::Rng;
use crate::uv::{lightmap_layout, Layout};
use glam::{Mat3, Mat4, Vec2, Vec3, Vec4};
use kiln_rays::RayScene;
use kiln_scene::{AlphaMode, LayerKind, LightMode, LightmappedInstance, Primitive, Scene};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// What `kiln bake` is asked to do.
#[derive(Clone, Debug)]
pub struct BakeOptions {
    /// Lightmap texels per world unit (metre); `None` picks a density that gives the static
    /// surfaces about [`AUTO_TEXELS`] texels in all.
    pub texels_per_unit: Option<f32>,
    /// Largest lightmap page side (a power of two).
    pub max_page: u32,
    /// Empty texels around each chart, filled by dilation.
    pub padding: u32,
    /// Sub-samples per texel side when rasterising (2 gives 4 surface points per texel).
    pub supersample: u32,
    pub bounces: u32,
    /// Cosine-weighted rays per texel and bounce, shared among its surface points.
    pub indirect_samples: u32,
    /// Emitter samples per texel, shared among its surface points.
    pub area_samples: u32,
    pub seed: u64,
    /// Every light's mode, overriding its extras.
    pub light_mode: Option<LightMode>,
    /// Radius in texels of the filter that smooths each bounce's gathered light (0: none).
    /// Indirect light varies slowly, so averaging neighbours on the same surface trades a
    /// little blur of it for far less noise; direct light is never filtered.
    pub indirect_filter: u32,
    /// World-space maps: texels per unit (`None`: 64 texels along the longer side) and height
    /// above the floor, in scene units; `None` skips them.
    pub world_map: Option<(Option<f32>, f32)>,
}

/// Texels the automatic density aims for over all static surfaces.
pub const AUTO_TEXELS: f32 = 512.0 * 512.0;

impl Default for BakeOptions {
    fn default() -> Self {
        Self {
            texels_per_unit: None,
            max_page: 1024,
            padding: 2,
            supersample: 2,
            bounces: 2,
            indirect_samples: 64,
            area_samples: 32,
            seed: 1,
            light_mode: None,
            indirect_filter: 2,
            world_map: Some((None, 1.0)),
        }
    }
}

/// Where a bake reports progress; `cancelled` lets an interrupt stop it between texels.
pub trait Progress: Sync {
    fn stage(&self, name: &str, total: u64);
    fn advance(&self, n: u64);
    fn cancelled(&self) -> bool {
        false
    }
}

/// Progress that goes nowhere.
pub struct Silent;
impl Progress for Silent {
    fn stage(&self, _: &str, _: u64) {}
    fn advance(&self, _: u64) {}
}

#[derive(Clone, Debug, Default)]
pub struct BakeStats {
    pub texels: u64,
    pub surface_points: u64,
    pub rays: u64,
    pub pages: usize,
    pub seconds: f64,
}

pub struct Baked {
    pub output: BakeOutput,
    pub stats: BakeStats,
}

/// A mesh's lightmap layout: its primitives with TEXCOORD_1 in one shared rectangle.
struct MeshLayout {
    primitives: Vec<Primitive>,
    width: u32,
    height: u32,
    texels: TexelSamples,
}

/// A lightmapped instance placed in the atlas.
#[derive(Clone, Copy)]
struct Placed {
    node: usize,
    mesh: usize,
    world: Mat4,
    page: usize,
    x: u32,
    y: u32,
}

/// One texel to light: its atlas position and its surface points in world space.
struct TexelJob {
    page: usize,
    x: u32,
    y: u32,
    points: Vec<(Vec3, Vec3, f32)>,
    /// How far along the surface the texel's points see before geometry blocks them.
    clearance: f32,
}

/// Per page, linear RGB per texel.
type Pages = Vec<Vec<Vec3>>;

pub fn bake(scene: &Scene, o: &BakeOptions, progress: &dyn Progress) -> Result<Baked, String> {
    let started = std::time::Instant::now();
    let rays = AtomicU64::new(0);
    let cancelled = AtomicBool::new(false);
    let dynamic = scene.dynamic_nodes();
    let statics: Vec<_> = scene.mesh_instances().into_iter().filter(|i| !dynamic[i.node]).collect();
    if statics.is_empty() {
        return Err("the scene has no static geometry to bake (every mesh is skinned, animated or marked dynamic)".into());
    }
    let max_page = o.max_page.max(16).next_power_of_two();
    let tpu = match o.texels_per_unit {
        Some(t) => t,
        None => {
            // World-space area of every static triangle.
            let area: f32 = statics
                .iter()
                .flat_map(|i| scene.meshes[i.mesh].primitives.iter().map(move |p| (i, p)))
                .map(|(i, p)| {
                    p.indices
                        .chunks_exact(3)
                        .map(|t| {
                            let v = [0, 1, 2].map(|k| i.world.transform_point3(p.positions[t[k] as usize]));
                            0.5 * (v[1] - v[0]).cross(v[2] - v[0]).length()
                        })
                        .sum::<f32>()
                })
                .sum();
            (AUTO_TEXELS / area.max(1e-12)).sqrt()
        }
    };

    // Layouts per mesh, dense enough for its largest instance.
    progress.stage("lightmap UVs", statics.len() as u64);
    let mut meshes: BTreeMap<usize, f32> = BTreeMap::new();
    for inst in &statics {
        let m3 = Mat3::from_mat4(inst.world);
        let scale = m3.x_axis.length().max(m3.y_axis.length()).max(m3.z_axis.length());
        let e = meshes.entry(inst.mesh).or_insert(0.0);
        *e = e.max(scale);
    }
    let layouts: BTreeMap<usize, MeshLayout> = meshes
        .par_iter()
        .map(|(&mesh, &scale)| Ok((mesh, mesh_layout(&scene.meshes[mesh].primitives, tpu * scale, o, max_page)?)))
        .collect::<Result<_, String>>()?;
    progress.advance(statics.len() as u64);

    // Instances into pages.
    let rects: Vec<kiln_atlas::PackRequest> =
        statics.iter().map(|i| kiln_atlas::PackRequest { width: layouts[&i.mesh].width, height: layouts[&i.mesh].height }).collect();
    let packed =
        kiln_atlas::pack(&rects, 0, max_page).map_err(|e| format!("lightmap atlas: {e} (lower --texels-per-unit or raise --max-page)"))?;
    let placed: Vec<Placed> = statics
        .iter()
        .zip(&packed.placements)
        .map(|(i, p)| Placed { node: i.node, mesh: i.mesh, world: i.world, page: p.page, x: p.x, y: p.y })
        .collect();
    let page_sizes = packed.page_sizes.clone();

    // The scene rays see: static geometry with the layout primitives (same triangles).
    let mut ray_scene = scene.clone();
    for (n, node) in ray_scene.nodes.iter_mut().enumerate() {
        if dynamic[n] {
            node.mesh = None;
        }
    }
    for (&mesh, l) in &layouts {
        ray_scene.meshes[mesh].primitives = l.primitives.clone();
    }
    let mut rs = RayScene::new(&ray_scene);
    rs.cull_single_sided_back_faces = false;
    let placement_of: BTreeMap<usize, Placed> = placed.iter().map(|p| (p.node, *p)).collect();
    let albedo: Vec<Vec3> = scene.materials.iter().map(|m| material_albedo(scene, m)).collect();
    let eps = 1e-4 * ray_scene.bounds().radius().max(1e-3);

    // Texels to light, in a fixed order: instance, then row, then column.
    let mut jobs: Vec<TexelJob> = Vec::new();
    for p in &placed {
        let l = &layouts[&p.mesh];
        let normal_matrix = Mat3::from_mat4(p.world).inverse().transpose();
        for ty in 0..l.height {
            for tx in 0..l.width {
                let samples = &l.texels.texels[(ty * l.width + tx) as usize];
                if samples.is_empty() {
                    continue;
                }
                let points = samples
                    .iter()
                    .map(|s| (p.world.transform_point3(s.position), (normal_matrix * s.normal).normalize_or_zero(), s.weight))
                    .collect();
                jobs.push(TexelJob { page: p.page, x: p.x + tx, y: p.y + ty, points, clearance: f32::INFINITY });
            }
        }
    }
    // Points inside geometry (a floor texel under a wall) move out before anything is lit.
    let texel_size = 1.0 / tpu;
    jobs.par_iter_mut().for_each(|job| {
        // Count locally: one shared atomic per ray would serialise the threads.
        let mut n = 0;
        let clearance_reach = texel_size * (o.indirect_filter as f32 + 1.5) * 2.0;
        for pt in &mut job.points {
            let (q, c) = push_out_of_geometry(&rs, pt.0, pt.1, texel_size, clearance_reach, eps, &mut n);
            pt.0 = q;
            job.clearance = job.clearance.min(c);
        }
        rays.fetch_add(n, Ordering::Relaxed);
    });

    let lights: Vec<BakeLight> = BakeLight::all(scene, o.light_mode).into_iter().filter(|l| l.mode != LightMode::Dynamic).collect();
    let (area, emitter_of) = area_lights(&ray_scene);
    let total_points: u64 = jobs.iter().map(|j| j.points.len() as u64).sum();

    // Direct light: fully baked lights and emitters into one layer, each mixed light its own.
    progress.stage("direct light", jobs.len() as u64);
    let direct: Vec<(Vec3, Vec<Vec3>)> = jobs
        .par_iter()
        .enumerate()
        .map(|(ji, job)| {
            if cancelled.load(Ordering::Relaxed) || progress.cancelled() {
                cancelled.store(true, Ordering::Relaxed);
                return (Vec3::ZERO, Vec::new());
            }
            let mut baked = Vec3::ZERO;
            let mut mixed = vec![Vec3::ZERO; lights.len()];
            let mut rng = Rng::new(o.seed, 1, ji as u64);
            let mut count = 0u64;
            for &(p, n, w) in &job.points {
                let origin = p + n * eps;
                for (li, light) in lights.iter().enumerate() {
                    let (dir, dist) = light.towards(p);
                    let cos = n.dot(dir);
                    if cos <= 0.0 {
                        continue;
                    }
                    let e = light.unoccluded(p, cos);
                    if e == Vec3::ZERO {
                        continue;
                    }
                    count += 1;
                    let t_max = if dist.is_finite() { dist - 2.0 * eps } else { f32::MAX };
                    if !rs.occluded(origin, dir, t_max) {
                        match light.mode {
                            LightMode::Mixed => mixed[li] += e * w,
                            _ => baked += e * w,
                        }
                    }
                }
                if !area.is_empty() {
                    let per_point = o.area_samples.div_ceil(job.points.len() as u32).max(1);
                    baked += area_irradiance(&rs, &area, &emitter_of, origin, n, per_point, eps, &mut rng, &mut count) * w;
                }
            }
            rays.fetch_add(count, Ordering::Relaxed);
            progress.advance(1);
            (baked, mixed)
        })
        .collect();
    if cancelled.load(Ordering::Relaxed) {
        return Err("interrupted".into());
    }
    let inv_pi = 1.0 / std::f32::consts::PI;
    let mut baked_layer = blank(&page_sizes);
    let mut light_layers: Vec<Pages> = lights.iter().map(|_| blank(&page_sizes)).collect();
    let mut covered = vec_pages(&page_sizes, false);
    let mut bounce_source = blank(&page_sizes);
    for (job, (b, m)) in jobs.iter().zip(&direct) {
        let i = (job.y * page_sizes[job.page].0 + job.x) as usize;
        baked_layer[job.page][i] = *b * inv_pi;
        let mut all = *b;
        for (li, e) in m.iter().enumerate() {
            light_layers[li][job.page][i] = *e * inv_pi;
            all += *e;
        }
        bounce_source[job.page][i] = all * inv_pi;
        covered[job.page][i] = true;
    }

    // Diffuse bounces: each gathers the previous bounce's light off the surfaces it sees.
    let lookup = Lookup { rs: &rs, placement_of: &placement_of, layouts: &layouts, page_sizes: &page_sizes, albedo: &albedo };
    for bounce in 1..=o.bounces {
        dilate(&mut bounce_source, &covered, &page_sizes, o.padding + 1);
        progress.stage(&format!("bounce {bounce}"), jobs.len() as u64);
        let gathered: Vec<Vec3> = jobs
            .par_iter()
            .enumerate()
            .map(|(ji, job)| {
                if cancelled.load(Ordering::Relaxed) || progress.cancelled() {
                    cancelled.store(true, Ordering::Relaxed);
                    return Vec3::ZERO;
                }
                let mut rng = Rng::new(o.seed, 100 + bounce as u64, ji as u64);
                let m = o.indirect_samples.div_ceil(job.points.len() as u32).max(1);
                let mut sum = Vec3::ZERO;
                for &(p, n, w) in &job.points {
                    let origin = p + n * eps;
                    let mut acc = Vec3::ZERO;
                    rays.fetch_add(m as u64, Ordering::Relaxed);
                    // A (0,2)-sequence, randomly shifted per point: stratified for any count
                    // (a square grid would leave cells out and bias the estimate).
                    let shift = rng.next_f32();
                    for s in 0..m {
                        let u1 = (s as f32 + rng.next_f32()) / m as f32;
                        let u2 = (radical_inverse(s) + shift).fract();
                        let dir = cosine_direction(n, u1, u2);
                        if let Some(hit) = rs.intersect(origin, dir, 0.0, f32::MAX) {
                            acc += lookup.reflected(&hit, dir, &bounce_source);
                        }
                    }
                    sum += acc / m as f32 * w;
                }
                progress.advance(1);
                sum
            })
            .collect();
        if cancelled.load(Ordering::Relaxed) {
            return Err("interrupted".into());
        }
        let gathered = filter_indirect(&jobs, &gathered, &page_sizes, o.indirect_filter, texel_size);
        let mut next = blank(&page_sizes);
        for (job, g) in jobs.iter().zip(&gathered) {
            let i = (job.y * page_sizes[job.page].0 + job.x) as usize;
            next[job.page][i] = *g;
            baked_layer[job.page][i] += *g;
        }
        bounce_source = next;
    }

    // Padding: every empty texel near a chart takes its neighbours' light.
    dilate(&mut baked_layer, &covered, &page_sizes, o.padding + 1);
    for layer in &mut light_layers {
        dilate(layer, &covered, &page_sizes, o.padding + 1);
    }

    let world_maps = match o.world_map {
        Some((tpu, height)) => {
            progress.stage("world-space maps", 1);
            let maps = world_maps(&rs, &ray_scene, &lights, tpu, height, eps, &rays);
            progress.advance(1);
            maps
        }
        None => Vec::new(),
    };

    let mut layers = vec![(LayerKind::Baked, to_arrays(baked_layer))];
    for (light, layer) in lights.iter().zip(light_layers) {
        if light.mode == LightMode::Mixed {
            layers.push((LayerKind::Light { light: light.number }, to_arrays(layer)));
        }
    }
    let max_value = layers
        .iter()
        .flat_map(|(_, pages)| pages.iter().flatten())
        .chain(world_maps.iter().flat_map(|m| m.texels.iter()))
        .flat_map(|t| t.iter().copied())
        .fold(0.0f32, f32::max);
    // The RGBM range: the brightest texel, rounded up to a power of two (at least 1).
    let rgbm_range = max_value.max(1.0).log2().ceil().exp2().min(1024.0);
    let instances = placed
        .iter()
        .map(|p| {
            let l = &layouts[&p.mesh];
            let (pw, ph) = page_sizes[p.page];
            LightmappedInstance {
                node: p.node,
                page: p.page,
                scale_offset: Vec4::new(
                    l.width as f32 / pw as f32,
                    l.height as f32 / ph as f32,
                    p.x as f32 / pw as f32,
                    p.y as f32 / ph as f32,
                ),
            }
        })
        .collect();
    let primitives =
        layouts.iter().flat_map(|(&mesh, l)| l.primitives.iter().enumerate().map(move |(pi, p)| ((mesh, pi), p.clone()))).collect();
    let stats = BakeStats {
        texels: jobs.len() as u64,
        surface_points: total_points,
        rays: rays.load(Ordering::Relaxed),
        pages: page_sizes.len(),
        seconds: started.elapsed().as_secs_f64(),
    };
    let light_modes = BakeLight::all(scene, o.light_mode).iter().map(|l| l.mode).collect();
    Ok(Baked { output: BakeOutput { rgbm_range, page_sizes, layers, instances, primitives, world_maps, light_modes }, stats })
}

/// Lays out every primitive of a mesh and packs them into one rectangle, so that one
/// scale-offset per instance addresses all of them.
fn mesh_layout(primitives: &[Primitive], texels_per_unit: f32, o: &BakeOptions, max_page: u32) -> Result<MeshLayout, String> {
    let mut density = texels_per_unit;
    for _ in 0..12 {
        let layouts: Vec<Layout> = primitives.iter().map(|p| lightmap_layout(p, density, o.padding, max_page)).collect();
        let rects: Vec<kiln_atlas::PackRequest> =
            layouts.iter().map(|l| kiln_atlas::PackRequest { width: l.width, height: l.height }).collect();
        let packed = match kiln_atlas::pack(&rects, 0, max_page) {
            Ok(p) if p.page_sizes.len() == 1 => p,
            _ => {
                density *= 0.7;
                continue;
            }
        };
        let (w, h) = packed.page_sizes[0];
        let mut composed = Vec::with_capacity(layouts.len());
        for (l, at) in layouts.iter().zip(&packed.placements) {
            let mut p = l.primitive.clone();
            if let Some(uv) = &mut p.uv1 {
                for t in uv.iter_mut() {
                    *t = (*t * Vec2::new(l.width as f32, l.height as f32) + Vec2::new(at.x as f32, at.y as f32))
                        / Vec2::new(w as f32, h as f32);
                }
            }
            composed.push(p);
        }
        // One raster of the whole rectangle: each primitive covers its own charts.
        let mut texels = TexelSamples { width: w, height: h, texels: vec![Vec::new(); (w * h) as usize] };
        for p in &composed {
            let t = rasterize_texels(&Layout { primitive: p.clone(), width: w, height: h, generated: true }, o.supersample.max(1));
            for (dst, src) in texels.texels.iter_mut().zip(t.texels) {
                dst.extend(src);
            }
        }
        // Texels touched by two primitives: renormalise the weights.
        for t in &mut texels.texels {
            let sum: f32 = t.iter().map(|s| s.weight).sum();
            if sum > 0.0 && (sum - 1.0).abs() > 1e-6 {
                t.iter_mut().for_each(|s| s.weight /= sum);
            }
        }
        return Ok(MeshLayout { primitives: composed, width: w, height: h, texels });
    }
    Err(format!("a mesh does not fit a {max_page}x{max_page} lightmap page even at low density"))
}

/// Albedo for bounces: base colour times the base texture's average (decoded from sRGB).
fn material_albedo(scene: &Scene, m: &kiln_scene::Material) -> Vec3 {
    let base = m.base_color.truncate();
    let Some(t) = m.base_color_texture else { return base };
    let img = &scene.images[scene.textures[t.texture].image];
    let n = (img.width * img.height) as usize;
    if n == 0 {
        return base;
    }
    let decode = |c: u8| {
        let c = c as f32 / 255.0;
        if c <= 0.04045 {
            c / 12.92
        } else {
            ((c + 0.055) / 1.055).powf(2.4)
        }
    };
    let mut sum = Vec3::ZERO;
    for px in img.rgba8.chunks_exact(4) {
        sum += Vec3::new(decode(px[0]), decode(px[1]), decode(px[2]));
    }
    base * sum / n as f32
}

/// Emissive triangles of the static scene.
/// Emissive triangles of the static scene, and for each ray-scene triangle its emitter
/// index (triangles are numbered in the same order as [`RayScene::new`] numbers them).
fn area_lights(ray_scene: &Scene) -> (AreaLights, Vec<Option<u32>>) {
    let mut tris = Vec::new();
    let mut of_triangle = Vec::new();
    for inst in ray_scene.mesh_instances() {
        for p in &ray_scene.meshes[inst.mesh].primitives {
            let m = ray_scene.material_of(p);
            let emits = m.emissive.max_element() > 0.0 && m.alpha_mode != AlphaMode::Blend;
            let flip = inst.world.determinant() < 0.0;
            for t in p.indices.chunks_exact(3) {
                let v = [0, 1, 2].map(|k| inst.world.transform_point3(p.positions[t[k] as usize]));
                let c = (v[1] - v[0]).cross(v[2] - v[0]);
                let area = 0.5 * c.length();
                if !emits || area <= 0.0 {
                    of_triangle.push(None);
                    continue;
                }
                of_triangle.push(Some(tris.len() as u32));
                let normal = c.normalize() * if flip { -1.0 } else { 1.0 };
                tris.push(AreaTriangle { v, normal, double_sided: m.double_sided, area, radiance: m.emissive });
            }
        }
    }
    (AreaLights::new(tris), of_triangle)
}

/// Irradiance from emitters at `origin` (already offset). Each sample draws one point on an
/// emitter and one cosine-weighted direction and weights both with the power heuristic:
/// light sampling is sharp for small emitters (the CornellBox ceiling), direction sampling
/// for large or near ones, where a light sample's 1/r^2 would make the estimate heavy-tailed.
#[allow(clippy::too_many_arguments)]
fn area_irradiance(
    rs: &RayScene,
    area: &AreaLights,
    emitter_of: &[Option<u32>],
    origin: Vec3,
    n: Vec3,
    samples: u32,
    eps: f32,
    rng: &mut Rng,
    rays: &mut u64,
) -> Vec3 {
    let inv_pi = 1.0 / std::f32::consts::PI;
    let mut e = Vec3::ZERO;
    for _ in 0..samples {
        // Light sample.
        let (ti, q, pdf_a) = area.sample(rng.next_f32(), rng.next_f32(), rng.next_f32());
        let t = &area.triangles[ti];
        let w = q - origin;
        let d2 = w.length_squared();
        if d2 > eps * eps {
            let d = d2.sqrt();
            let dir = w / d;
            let cos_p = n.dot(dir);
            let mut cos_q = -t.normal.dot(dir);
            if t.double_sided {
                cos_q = cos_q.abs();
            }
            if cos_p > 0.0 && cos_q > 0.0 {
                *rays += 1;
                if !rs.occluded(origin, dir, d - 2.0 * eps) {
                    let pdf_light = pdf_a * d2 / cos_q;
                    let pdf_cos = cos_p * inv_pi;
                    let mis = pdf_light * pdf_light / (pdf_light * pdf_light + pdf_cos * pdf_cos);
                    e += t.radiance * (cos_p / pdf_light * mis);
                }
            }
        }
        // Direction sample.
        let dir = cosine_direction(n, rng.next_f32(), rng.next_f32());
        *rays += 1;
        if let Some(hit) = rs.intersect(origin, dir, 0.0, f32::MAX) {
            if let Some(ei) = emitter_of[hit.triangle as usize] {
                let t = &area.triangles[ei as usize];
                let mut cos_q = -t.normal.dot(dir);
                if t.double_sided {
                    cos_q = cos_q.abs();
                }
                if cos_q > 0.0 {
                    let cos_p = n.dot(dir);
                    let pdf_light = area.pdf_area(ei as usize) * hit.t * hit.t / cos_q;
                    let pdf_cos = cos_p * inv_pi;
                    let mis = pdf_cos * pdf_cos / (pdf_light * pdf_light + pdf_cos * pdf_cos);
                    // E += L cos / pdf_cos = L * pi for cosine sampling.
                    e += t.radiance * (std::f32::consts::PI * mis);
                }
            }
        }
    }
    e / samples as f32
}

/// A surface point that lies inside geometry (its tangent-plane neighbourhood meets a back
/// face within a texel) moves just past that face, to the side it can see from: this keeps
/// light from leaking under walls one texel thick.
///
/// The same rays, cast up to `clearance_reach`, also give the point's clearance: how far it
/// can look along its surface before geometry stands in the way. The indirect filter never
/// averages across more than that, so it does not smear light under walls either.
fn push_out_of_geometry(rs: &RayScene, p: Vec3, n: Vec3, reach: f32, clearance_reach: f32, eps: f32, rays: &mut u64) -> (Vec3, f32) {
    let (t, b) = n.any_orthonormal_pair();
    let origin = p + n * eps;
    let mut best: Option<(f32, Vec3)> = None;
    let mut clearance = clearance_reach;
    for dir in [t, -t, b, -b] {
        *rays += 1;
        if let Some(hit) = rs.intersect(origin, dir, 0.0, clearance_reach.max(reach)) {
            clearance = clearance.min(hit.t);
            // A back face seen from the point within a texel: the point is behind it.
            if hit.t <= reach && hit.geometric_normal.dot(dir) > 0.0 && best.is_none_or(|(d, _)| hit.t < d) {
                best = Some((hit.t, hit.position + dir * (2.0 * eps)));
            }
        }
    }
    (best.map_or(p, |(_, q)| q), clearance)
}

/// Looks up the previous bounce's light where a ray hit, times the surface's albedo.
struct Lookup<'a> {
    rs: &'a RayScene,
    placement_of: &'a BTreeMap<usize, Placed>,
    layouts: &'a BTreeMap<usize, MeshLayout>,
    page_sizes: &'a [(u32, u32)],
    albedo: &'a [Vec3],
}

impl Lookup<'_> {
    fn reflected(&self, hit: &kiln_rays::Hit, dir: Vec3, source: &Pages) -> Vec3 {
        let tri = self.rs.triangle(hit.triangle);
        // The back of a surface is not what its lightmap describes.
        if tri.front_normal.dot(dir) > 0.0 && !tri.double_sided {
            return Vec3::ZERO;
        }
        let Some(place) = self.placement_of.get(&tri.node) else { return Vec3::ZERO };
        let layout = &self.layouts[&place.mesh];
        let prim = &layout.primitives[tri.primitive];
        let Some(uv1) = &prim.uv1 else { return Vec3::ZERO };
        let idx = &prim.indices[tri.index * 3..tri.index * 3 + 3];
        let b = hit.barycentric;
        let uv = uv1[idx[0] as usize] * b.x + uv1[idx[1] as usize] * b.y + uv1[idx[2] as usize] * b.z;
        let (pw, ph) = self.page_sizes[place.page];
        // Layout texels to page texels (continuous coordinates, texel centres at +0.5).
        let x = place.x as f32 + uv.x * layout.width as f32;
        let y = place.y as f32 + uv.y * layout.height as f32;
        let value = bilinear(&source[place.page], pw, ph, x, y);
        let albedo = tri.material.map_or(Vec3::ONE, |m| self.albedo[m]);
        albedo * value
    }
}

/// Averages each texel's gathered light with its neighbours within `radius` texels that lie
/// on the same surface: close in space (two texel sizes per texel of offset) and facing the
/// same way. Chart borders, creases and other objects stay out of the average.
fn filter_indirect(jobs: &[TexelJob], values: &[Vec3], sizes: &[(u32, u32)], radius: u32, texel: f32) -> Vec<Vec3> {
    if radius == 0 {
        return values.to_vec();
    }
    let mut at: Vec<Vec<u32>> = sizes.iter().map(|&(w, h)| vec![u32::MAX; (w * h) as usize]).collect();
    for (i, j) in jobs.iter().enumerate() {
        at[j.page][(j.y * sizes[j.page].0 + j.x) as usize] = i as u32;
    }
    let centre = |j: &TexelJob| {
        let (mut p, mut n) = (Vec3::ZERO, Vec3::ZERO);
        for &(q, m, w) in &j.points {
            p += q * w;
            n += m * w;
        }
        (p, n.normalize_or_zero())
    };
    let centres: Vec<(Vec3, Vec3)> = jobs.par_iter().map(centre).collect();
    let r = radius as i32;
    jobs.par_iter()
        .enumerate()
        .map(|(i, j)| {
            let (w, h) = sizes[j.page];
            let (p, n) = centres[i];
            let (mut sum, mut count) = (Vec3::ZERO, 0.0f32);
            for dy in -r..=r {
                for dx in -r..=r {
                    let (x, y) = (j.x as i32 + dx, j.y as i32 + dy);
                    if x < 0 || y < 0 || x >= w as i32 || y >= h as i32 {
                        continue;
                    }
                    let k = at[j.page][(y as u32 * w + x as u32) as usize];
                    if k == u32::MAX {
                        continue;
                    }
                    let (q, m) = centres[k as usize];
                    let reach = texel * 2.0 * (dx.abs().max(dy.abs()) as f32 + 0.5);
                    let d = (q - p).length();
                    // Within both texels' clearance: nothing stands between them.
                    if m.dot(n) > 0.95 && d <= reach && d < j.clearance.min(jobs[k as usize].clearance) {
                        sum += values[k as usize];
                        count += 1.0;
                    }
                }
            }
            if count > 0.0 {
                sum / count
            } else {
                values[i]
            }
        })
        .collect()
}

/// Van der Corput: the bits of `i` mirrored about the binary point.
fn radical_inverse(i: u32) -> f32 {
    i.reverse_bits() as f32 * (1.0 / 4_294_967_296.0)
}

fn bilinear(page: &[Vec3], w: u32, h: u32, x: f32, y: f32) -> Vec3 {
    let fx = (x - 0.5).clamp(0.0, w as f32 - 1.0);
    let fy = (y - 0.5).clamp(0.0, h as f32 - 1.0);
    let (x0, y0) = (fx.floor() as u32, fy.floor() as u32);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
    let at = |x: u32, y: u32| page[(y * w + x) as usize];
    (at(x0, y0) * (1.0 - tx) + at(x1, y0) * tx) * (1.0 - ty) + (at(x0, y1) * (1.0 - tx) + at(x1, y1) * tx) * ty
}

fn blank(sizes: &[(u32, u32)]) -> Pages {
    sizes.iter().map(|&(w, h)| vec![Vec3::ZERO; (w * h) as usize]).collect()
}

fn vec_pages<T: Clone>(sizes: &[(u32, u32)], v: T) -> Vec<Vec<T>> {
    sizes.iter().map(|&(w, h)| vec![v.clone(); (w * h) as usize]).collect()
}

fn to_arrays(pages: Pages) -> Vec<Vec<[f32; 3]>> {
    pages.into_iter().map(|p| p.into_iter().map(|v| v.to_array()).collect()).collect()
}

/// Fills empty texels from covered neighbours, ring by ring, `rings` times: bilinear
/// filtering at chart borders then never reads an empty texel.
pub fn dilate(pages: &mut Pages, covered: &[Vec<bool>], sizes: &[(u32, u32)], rings: u32) {
    for ((page, cov), &(w, h)) in pages.iter_mut().zip(covered).zip(sizes) {
        let mut filled = cov.clone();
        for _ in 0..rings {
            let mut next = filled.clone();
            let snapshot = page.clone();
            for y in 0..h as i32 {
                for x in 0..w as i32 {
                    let i = (y as u32 * w + x as u32) as usize;
                    if filled[i] {
                        continue;
                    }
                    let (mut sum, mut n) = (Vec3::ZERO, 0);
                    for (dx, dy) in [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, -1), (-1, 1), (1, 1)] {
                        let (nx, ny) = (x + dx, y + dy);
                        if nx >= 0 && ny >= 0 && nx < w as i32 && ny < h as i32 {
                            let j = (ny as u32 * w + nx as u32) as usize;
                            if filled[j] {
                                sum += snapshot[j];
                                n += 1;
                            }
                        }
                    }
                    if n > 0 {
                        page[i] = sum / n as f32;
                        next[i] = true;
                    }
                }
            }
            filled = next;
        }
    }
}

/// The talk's world-space lightmaps: a top-down grid over the static geometry; each texel
/// looks straight down for the floor and measures, `height` above it, every light's E/pi
/// with distance and occlusion but no direction (the dynamic object's normal is unknown).
fn world_maps(
    rs: &RayScene,
    scene: &Scene,
    lights: &[BakeLight],
    tpu: Option<f32>,
    height: f32,
    eps: f32,
    rays: &AtomicU64,
) -> Vec<WorldMapData> {
    let b = scene.bounds();
    if b.is_empty() {
        return Vec::new();
    }
    let tpu = tpu.unwrap_or_else(|| 64.0 / b.extent().x.max(b.extent().z).max(1e-6));
    let (x0, z0) = (b.min.x, b.min.z);
    let w = ((b.extent().x * tpu).ceil() as u32).clamp(1, 1024);
    let h = ((b.extent().z * tpu).ceil() as u32).clamp(1, 1024);
    let (sx, sz) = (b.extent().x.max(1e-6) / w as f32, b.extent().z.max(1e-6) / h as f32);
    let top = b.max.y + 1.0;
    let per_texel: Vec<Option<Vec<Vec3>>> = (0..w * h)
        .into_par_iter()
        .map(|i| {
            let (tx, ty) = (i % w, i / w);
            let (x, z) = (x0 + (tx as f32 + 0.5) * sx, z0 + (ty as f32 + 0.5) * sz);
            rays.fetch_add(1 + lights.len() as u64, Ordering::Relaxed);
            let floor = rs.intersect(Vec3::new(x, top, z), Vec3::NEG_Y, 0.0, f32::MAX)?;
            let p = floor.position + Vec3::Y * height.max(eps * 2.0);
            Some(
                lights
                    .iter()
                    .map(|l| {
                        let (dir, dist) = l.towards(p);
                        let e = l.unoccluded(p, 1.0);
                        let t_max = if dist.is_finite() { dist - eps } else { f32::MAX };
                        if e != Vec3::ZERO && !rs.occluded(p, dir, t_max) {
                            e / std::f32::consts::PI
                        } else {
                            Vec3::ZERO
                        }
                    })
                    .collect(),
            )
        })
        .collect();
    let covered: Vec<bool> = per_texel.iter().map(Option::is_some).collect();
    // World to map: u = (x - x0) / width, v = (z - z0) / depth (v = 0 is row 0).
    let projection = Mat4::from_cols(
        Vec4::new(1.0 / (w as f32 * sx), 0.0, 0.0, 0.0),
        Vec4::new(0.0, 0.0, 1.0, 0.0),
        Vec4::new(0.0, 1.0 / (h as f32 * sz), 0.0, 0.0),
        Vec4::new(-x0 / (w as f32 * sx), -z0 / (h as f32 * sz), 0.0, 1.0),
    );
    let mut maps = Vec::new();
    let sizes = [(w, h)];
    let mut build = |light: Option<usize>, value: &dyn Fn(&[Vec3]) -> Vec3| {
        let mut page: Pages = vec![per_texel.iter().map(|t| t.as_ref().map_or(Vec3::ZERO, |v| value(v))).collect()];
        dilate(&mut page, std::slice::from_ref(&covered), &sizes, 4);
        maps.push(WorldMapData {
            light,
            width: w,
            height: h,
            texels: page.remove(0).into_iter().map(|v| v.to_array()).collect(),
            projection,
            height_above_floor: height,
        });
    };
    build(None, &|v| v.iter().copied().sum());
    for (k, l) in lights.iter().enumerate() {
        build(Some(l.number), &|v| v[k]);
    }
    maps
}
