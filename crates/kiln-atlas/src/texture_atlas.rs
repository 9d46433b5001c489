//! The diffuse texture atlas: many base-colour textures packed into a few power-of-two pages,
//! with the texture coordinates of the primitives that sample them remapped.
//!
//! Fewer textures mean fewer texture binds and so fewer draw-call breaks; POT pages are what
//! GLES2 can mipmap. Only what an atlas can reproduce goes in; everything else is left as it
//! was and listed, with the reason, in [`AtlasReport::kept_out`]:
//!
//! * textures used as anything but base colour (emissive, normal, metallic-roughness,
//!   occlusion): only base colour is atlased, and sharing one image between an atlased and an
//!   unatlased slot would need two UV mappings for one image;
//! * textures a primitive samples with UVs outside `[0, 1]` (beyond [`UV_EPSILON`]): those
//!   repeat, and a sub-rectangle of a page cannot wrap;
//! * textures whose material reads the same `TEXCOORD_n` for another of its textures:
//!   remapping that set for the base colour would break the other texture;
//! * textures a primitive samples without having the UV set they read;
//! * textures with nearest filtering: atlas pages filter linearly, which would change the look;
//! * images larger than a page minus its padding, or whose pixel data does not match their size.
//!
//! The scene's existing textures and images are never removed or renumbered: atlas pages are
//! appended as new images (`"atlas page N"`) and textures, and materials are pointed at them.
//! Images only the atlas used before stay in the scene, unreferenced.

use crate::pack::{pack, PackRequest};
use glam::Vec2;
use kiln_scene::{Filter, Image, Sampler, Scene, Texture, Wrap};

/// How far outside `[0, 1]` a texture coordinate may be and still count as inside (float noise
/// from exporters); such coordinates are clamped when remapped.
pub const UV_EPSILON: f32 = 1e-4;

/// Options for [`build_texture_atlas`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AtlasOptions {
    /// Largest page side in texels (rounded down to a power of two if it is not one).
    pub max_page: u32,
    /// Texels around each texture, filled by extending its edges (as clamp-to-edge would), so
    /// that bilinear filtering and the first few mip levels do not pick up neighbours. With 0,
    /// even bilinear filtering bleeds at the rectangle edges.
    pub padding: u32,
}

impl Default for AtlasOptions {
    fn default() -> Self {
        Self { max_page: 2048, padding: 4 }
    }
}

/// What [`build_texture_atlas`] did.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct AtlasReport {
    /// Indices (into `Scene::textures`) of the textures now read from an atlas page, ascending.
    pub atlased_textures: Vec<usize>,
    /// Every other texture, ascending, with the first reason found for leaving it out.
    pub kept_out: Vec<(usize, String)>,
    /// Number of atlas pages added.
    pub pages: usize,
}

/// The sampler of every atlas page.
///
/// * Linear mag/min: what the base-colour textures going in use (nearest ones are kept out).
/// * Trilinear mipmaps: pages are power-of-two precisely so GLES2 can mipmap them, and a
///   minified unmipmapped atlas shimmers and thrashes the texture cache. The price is that
///   levels coarser than about `log2(padding)` mix neighbouring rectangles at their borders,
///   which only shows on distant, small surfaces.
/// * Clamp-to-edge: atlased UVs never leave their rectangle, and the page's outer border must
///   not wrap to the opposite side.
pub const ATLAS_SAMPLER: Sampler = Sampler {
    mag: Filter::Linear,
    min: Filter::Linear,
    mipmap: Some(Filter::Linear),
    wrap_s: Wrap::ClampToEdge,
    wrap_t: Wrap::ClampToEdge,
};

/// Returns a new [`Scene`] in which every base-colour texture that can go into the atlas is
/// replaced by a texture referencing an atlas page image, and the UVs of the primitives that
/// sample it are remapped: `u' = (x + u*w) / page_w`, `v' = (y + v*h) / page_h`, where `(x, y)`
/// is the top-left texel of the texture's `w` x `h` rectangle on its page. Image row 0 is at the
/// top and glTF's `v = 0` is the top row, so no flip is involved. Incoming UVs are clamped to
/// `[0, 1]` first.
///
/// Each primitive's UV set is remapped once, for the base-colour texture of its own material;
/// primitives in different meshes that use the same texture are each remapped. Textures that
/// share an image share its rectangle. The result is deterministic.
pub fn build_texture_atlas(scene: &Scene, opts: &AtlasOptions) -> (Scene, AtlasReport) {
    let atlased = select_textures(scene, opts);
    let mut report = AtlasReport::default();
    for (t, reason) in atlased.iter().enumerate() {
        match reason {
            None => report.atlased_textures.push(t),
            Some(why) => report.kept_out.push((t, why.clone())),
        }
    }
    if report.atlased_textures.is_empty() {
        return (scene.clone(), report);
    }

    // One rectangle per distinct image, in order of first use, so the packing order (and with
    // it the result) depends only on the scene.
    let mut images: Vec<usize> = Vec::new();
    let mut rect_of_texture = vec![usize::MAX; scene.textures.len()];
    for &t in &report.atlased_textures {
        let image = scene.textures[t].image;
        rect_of_texture[t] = match images.iter().position(|&i| i == image) {
            Some(r) => r,
            None => {
                images.push(image);
                images.len() - 1
            }
        };
    }
    let requests: Vec<PackRequest> =
        images.iter().map(|&i| PackRequest { width: scene.images[i].width, height: scene.images[i].height }).collect();
    let packed = match pack(&requests, opts.padding, opts.max_page) {
        Ok(p) => p,
        // select_textures already keeps out what cannot fit, so this is a safety net only.
        Err(e) => {
            let why = format!("packing failed: {e}");
            report.kept_out.extend(report.atlased_textures.drain(..).map(|t| (t, why.clone())));
            report.kept_out.sort_by_key(|(t, _)| *t);
            return (scene.clone(), report);
        }
    };

    let mut out = scene.clone();
    // Compose the pages: each image at its placement, its edges extended into the padding.
    let first_page_texture = out.textures.len();
    for (n, &(w, h)) in packed.page_sizes.iter().enumerate() {
        let mut page = Image { name: format!("atlas page {n}"), width: w, height: h, rgba8: vec![0; (w * h * 4) as usize] };
        for (r, &image) in images.iter().enumerate() {
            let place = packed.placements[r];
            if place.page == n {
                blit_with_padding(&mut page, &scene.images[image], place.x, place.y, opts.padding);
            }
        }
        out.images.push(page);
        out.textures.push(Texture { image: out.images.len() - 1, sampler: ATLAS_SAMPLER });
    }
    report.pages = packed.page_sizes.len();

    // Remap the UVs first, reading the original materials, then repoint the materials.
    for mesh in &mut out.meshes {
        for prim in &mut mesh.primitives {
            let Some(base) = prim.material.and_then(|m| scene.materials.get(m)).and_then(|m| m.base_color_texture) else {
                continue;
            };
            if atlased.get(base.texture).is_none_or(|r| r.is_some()) {
                continue;
            }
            let r = rect_of_texture[base.texture];
            let place = packed.placements[r];
            let (pw, ph) = packed.page_sizes[place.page];
            let image = &scene.images[images[r]];
            let uvs = match base.tex_coord {
                0 => prim.uv0.as_mut(),
                1 => prim.uv1.as_mut(),
                _ => None,
            };
            // select_textures kept out every texture sampled by a primitive missing its UV set.
            let uvs = uvs.expect("atlased texture sampled through a missing UV set");
            let (x, y, w, h) = (place.x as f32, place.y as f32, image.width as f32, image.height as f32);
            for uv in uvs.iter_mut() {
                let c = uv.clamp(Vec2::ZERO, Vec2::ONE);
                *uv = Vec2::new((x + c.x * w) / pw as f32, (y + c.y * h) / ph as f32);
            }
        }
    }
    for material in &mut out.materials {
        if let Some(base) = material.base_color_texture.as_mut() {
            if atlased.get(base.texture).is_some_and(|r| r.is_none()) {
                let page = packed.placements[rect_of_texture[base.texture]].page;
                base.texture = first_page_texture + page;
            }
        }
    }
    (out, report)
}

/// Decides, per texture, whether it goes into the atlas: `None` if it does, else the reason
/// it stays out (the first one found).
fn select_textures(scene: &Scene, opts: &AtlasOptions) -> Vec<Option<String>> {
    let n = scene.textures.len();
    let mut reason: Vec<Option<String>> = vec![None; n];
    let mut keep_out = |t: usize, why: String| {
        if let Some(r) = reason.get_mut(t) {
            r.get_or_insert(why);
        }
    };

    // Material slots.
    let mut used_as_base = vec![false; n];
    for (mi, m) in scene.materials.iter().enumerate() {
        let others = [
            ("emissive", m.emissive_texture),
            ("normal", m.normal_texture),
            ("metallic-roughness", m.metallic_roughness_texture),
            ("occlusion", m.occlusion_texture),
        ];
        for (slot, r) in others {
            if let Some(r) = r {
                keep_out(r.texture, format!("used for {slot} by material {mi}; only base colour is atlased"));
            }
        }
        if let Some(base) = m.base_color_texture {
            if let Some(u) = used_as_base.get_mut(base.texture) {
                *u = true;
            }
            if base.transform.is_some() {
                // The transformed UVs, not the stored ones, would have to fit the rectangle.
                keep_out(base.texture, format!("material {mi} applies KHR_texture_transform to it"));
            }
            for (slot, r) in others {
                if r.is_some_and(|r| r.tex_coord == base.tex_coord) {
                    keep_out(
                        base.texture,
                        format!("material {mi} also reads TEXCOORD_{} for its {slot} texture, which remapping would break", base.tex_coord),
                    );
                }
            }
        }
    }

    // The textures and their images.
    let cap = if opts.max_page == 0 { 0 } else { 1u64 << (31 - opts.max_page.leading_zeros()) };
    let room = cap.saturating_sub(2 * u64::from(opts.padding));
    for (t, tex) in scene.textures.iter().enumerate() {
        if !used_as_base[t] {
            keep_out(t, "not used as a base-colour texture".into());
        }
        // Nearest magnification is a look (pixel art) that linear atlas pages would blur away;
        // nearest minification within a mip level is not visible at a distance.
        if tex.sampler.mag == Filter::Nearest {
            keep_out(t, "nearest magnification; atlas pages filter linearly".into());
        }
        let Some(img) = scene.images.get(tex.image) else {
            keep_out(t, format!("image {} does not exist", tex.image));
            continue;
        };
        if img.width == 0 || img.height == 0 || img.rgba8.len() as u64 != u64::from(img.width) * u64::from(img.height) * 4 {
            keep_out(t, format!("image {} has no pixels or pixel data that does not match its size", tex.image));
        } else if u64::from(img.width) > room || u64::from(img.height) > room {
            keep_out(
                t,
                format!("image {}x{} is larger than a {cap}x{cap} page minus {} texels of padding", img.width, img.height, opts.padding),
            );
        }
    }

    // The primitives that sample them: the UV set must exist and stay inside [0, 1].
    let lo = -UV_EPSILON;
    let hi = 1.0 + UV_EPSILON;
    for (mi, mesh) in scene.meshes.iter().enumerate() {
        for (pi, prim) in mesh.primitives.iter().enumerate() {
            let Some(base) = prim.material.and_then(|m| scene.materials.get(m)).and_then(|m| m.base_color_texture) else {
                continue;
            };
            let set = base.tex_coord;
            match prim.uv(set) {
                None => keep_out(base.texture, format!("primitive {pi} of mesh {mi} has no TEXCOORD_{set}")),
                Some(uvs) => {
                    // Written so that NaN counts as outside.
                    if let Some(uv) = uvs.iter().find(|uv| !(uv.x >= lo && uv.x <= hi && uv.y >= lo && uv.y <= hi)) {
                        keep_out(
                            base.texture,
                            format!(
                                "primitive {pi} of mesh {mi} has TEXCOORD_{set} ({}, {}) outside [0, 1]: it repeats, which an atlas rectangle cannot",
                                uv.x, uv.y
                            ),
                        );
                    }
                }
            }
        }
    }
    reason
}

/// Copies `src` into `page` with its top-left texel at `(x, y)` and fills the `padding` texels
/// around it with the nearest edge texel (corners with the corner texel), as clamp-to-edge
/// sampling of `src` would read them. The caller guarantees the padded rectangle is inside.
fn blit_with_padding(page: &mut Image, src: &Image, x: u32, y: u32, padding: u32) {
    let p = padding as i64;
    let (sw, sh) = (i64::from(src.width), i64::from(src.height));
    for dy in -p..sh + p {
        let sy = dy.clamp(0, sh - 1);
        let py = i64::from(y) + dy;
        for dx in -p..sw + p {
            let sx = dx.clamp(0, sw - 1);
            let px = i64::from(x) + dx;
            let s = ((sy * sw + sx) * 4) as usize;
            let d = ((py * i64::from(page.width) + px) * 4) as usize;
            page.rgba8[d..d + 4].copy_from_slice(&src.rgba8[s..s + 4]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Mat4, Vec3, Vec4};
    use kiln_scene::procedural::{plane_primitive, SceneBuilder};
    use kiln_scene::{Primitive, TextureRef};

    /// A small deterministic generator (xorshift).
    struct Rng(u64);
    impl Rng {
        fn next_f32(&mut self) -> f32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 40) as f32 / (1u64 << 24) as f32
        }
    }

    /// A gradient that differs in every texel (red along x, green along y) and between images
    /// (blue is `tag`), so any off-by-one or swapped rectangle shows.
    fn gradient(name: &str, w: u32, h: u32, tag: u8) -> Image {
        let mut rgba8 = Vec::new();
        for y in 0..h {
            for x in 0..w {
                rgba8.extend_from_slice(&[(x * 255 / (w - 1).max(1)) as u8, (y * 255 / (h - 1).max(1)) as u8, tag, 255]);
            }
        }
        Image { name: name.into(), width: w, height: h, rgba8 }
    }

    /// One texture with the default (linear, repeat) sampler per image, one material per
    /// texture, one textured quad per material; returns the scene.
    fn textured_quads(sizes: &[(u32, u32)]) -> Scene {
        let mut b = SceneBuilder::default();
        let mut materials = Vec::new();
        for (i, _) in sizes.iter().enumerate() {
            materials.push(b.material(&format!("m{i}"), Vec4::ONE));
        }
        for (i, &m) in materials.iter().enumerate() {
            let mesh = b.mesh(&format!("quad{i}"), vec![plane_primitive(1.0, 1, Some(m))]);
            b.node(&format!("quad{i}"), Mat4::from_translation(Vec3::X * i as f32), Some(mesh));
        }
        let mut scene = b.build();
        for (i, &(w, h)) in sizes.iter().enumerate() {
            scene.images.push(gradient(&format!("img{i}"), w, h, 40 + 50 * i as u8));
            scene.textures.push(Texture { image: i, sampler: Sampler::default() });
            scene.materials[i].base_color_texture = Some(TextureRef { texture: i, tex_coord: 0, transform: None });
        }
        scene
    }

    /// Nearest-texel sampling with clamp-to-edge, the way GL does it.
    fn sample(img: &Image, uv: Vec2) -> [u8; 4] {
        let x = ((uv.x * img.width as f32).floor() as i64).clamp(0, i64::from(img.width) - 1);
        let y = ((uv.y * img.height as f32).floor() as i64).clamp(0, i64::from(img.height) - 1);
        img.pixel(x as u32, y as u32)
    }

    /// The image a primitive's base colour reads, and the UV set it reads it through.
    fn base_of<'a>(scene: &'a Scene, prim: &'a Primitive) -> Option<(&'a Image, &'a [Vec2])> {
        let base = scene.material_of(prim).base_color_texture?;
        Some((&scene.images[scene.textures[base.texture].image], prim.uv(base.tex_coord)?))
    }

    /// For random points on every textured triangle, the atlas scene samples the same texel as
    /// the original. The points are taken as barycentric weights on the triangle's vertex UVs
    /// in both scenes, which is what the rasteriser's interpolation does. Returns how many
    /// samples were compared.
    fn assert_same_sampling(before: &Scene, after: &Scene, per_primitive: usize) -> usize {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut compared = 0;
        for (mesh_b, mesh_a) in before.meshes.iter().zip(&after.meshes) {
            for (pb, pa) in mesh_b.primitives.iter().zip(&mesh_a.primitives) {
                let (Some((img_b, uv_b)), Some((img_a, uv_a))) = (base_of(before, pb), base_of(after, pa)) else {
                    continue;
                };
                for _ in 0..per_primitive {
                    let t = (rng.next_f32() * pb.triangle_count() as f32) as usize;
                    let tri = &pb.indices[t * 3..t * 3 + 3];
                    let (mut a, mut b) = (rng.next_f32(), rng.next_f32());
                    if a + b > 1.0 {
                        (a, b) = (1.0 - a, 1.0 - b);
                    }
                    let w = [1.0 - a - b, a, b];
                    let lerp = |uv: &[Vec2]| (0..3).map(|k| uv[tri[k] as usize] * w[k]).sum::<Vec2>();
                    let (ub, ua) = (lerp(uv_b), lerp(uv_a));
                    // Skip points within float noise of a texel boundary of the original.
                    let f = (ub * Vec2::new(img_b.width as f32, img_b.height as f32)).fract();
                    if f.min_element() < 1e-2 || f.max_element() > 1.0 - 1e-2 {
                        continue;
                    }
                    assert_eq!(sample(img_b, ub), sample(img_a, ua), "uv {ub} -> {ua}");
                    compared += 1;
                }
            }
        }
        compared
    }

    /// The rectangle (x, y, w, h) a primitive's remapped UVs cover on its page, in texels.
    fn rect_of(after: &Scene, prim: &Primitive) -> (u32, u32, u32, u32) {
        let (page, uvs) = base_of(after, prim).unwrap();
        let size = Vec2::new(page.width as f32, page.height as f32);
        let lo = uvs.iter().fold(Vec2::ONE, |m, &u| m.min(u)) * size;
        let hi = uvs.iter().fold(Vec2::ZERO, |m, &u| m.max(u)) * size;
        let (lo, hi) = (lo.round(), hi.round());
        (lo.x as u32, lo.y as u32, (hi.x - lo.x) as u32, (hi.y - lo.y) as u32)
    }

    #[test]
    fn atlas_samples_like_the_originals() {
        let scene = textured_quads(&[(16, 8), (32, 32), (12, 20)]);
        let (out, report) = build_texture_atlas(&scene, &AtlasOptions::default());
        assert_eq!(report.atlased_textures, vec![0, 1, 2]);
        assert!(report.kept_out.is_empty(), "{:?}", report.kept_out);
        assert_eq!(report.pages, 1);

        // Pages are appended; nothing that was there is renumbered or changed.
        assert_eq!(out.images.len(), 4);
        assert_eq!(&out.images[..3], &scene.images[..]);
        assert_eq!(&out.textures[..3], &scene.textures[..]);
        let page = &out.images[3];
        assert_eq!(page.name, "atlas page 0");
        assert!(page.width.is_power_of_two() && page.height.is_power_of_two());
        assert_eq!(out.textures[3], Texture { image: 3, sampler: ATLAS_SAMPLER });
        assert_eq!(out.textures[3].sampler.wrap_s, Wrap::ClampToEdge);
        for m in &out.materials {
            assert_eq!(m.base_color_texture, Some(TextureRef { texture: 3, tex_coord: 0, transform: None }));
        }
        let compared = assert_same_sampling(&scene, &out, 2000);
        assert!(compared > 5000, "only {compared} samples compared");
    }

    #[test]
    fn padding_repeats_the_edge_texels() {
        let scene = textured_quads(&[(16, 8), (32, 32), (12, 20)]);
        for padding in [1, 4] {
            let (out, _) = build_texture_atlas(&scene, &AtlasOptions { max_page: 2048, padding });
            for (i, mesh) in out.meshes.iter().enumerate() {
                let prim = &mesh.primitives[0];
                let (page, _) = base_of(&out, prim).unwrap();
                let src = &scene.images[i];
                let (x, y, w, h) = rect_of(&out, prim);
                assert_eq!((w, h), (src.width, src.height));
                assert!(x >= padding && y >= padding);
                let p = padding as i64;
                for dy in -p..i64::from(h) + p {
                    for dx in -p..i64::from(w) + p {
                        let sx = dx.clamp(0, i64::from(w) - 1) as u32;
                        let sy = dy.clamp(0, i64::from(h) - 1) as u32;
                        let got = page.pixel((i64::from(x) + dx) as u32, (i64::from(y) + dy) as u32);
                        assert_eq!(got, src.pixel(sx, sy), "padding {padding}, image {i}, offset ({dx}, {dy})");
                    }
                }
            }
        }
    }

    #[test]
    fn repeating_uvs_keep_a_texture_out() {
        let mut scene = textured_quads(&[(16, 8), (32, 32), (12, 20)]);
        // Quad 1 tiles its texture twice; a second quad samples texture 2 beyond its edge too,
        // so texture 2 stays out even though quad 2 itself is in range.
        for uv in scene.meshes[1].primitives[0].uv0.as_mut().unwrap() {
            *uv *= 2.0;
        }
        let mut extra = plane_primitive(1.0, 1, Some(2));
        extra.uv0.as_mut().unwrap()[0].x = 1.0 + 1e-3;
        scene.meshes[0].primitives.push(extra);
        // Float noise within the epsilon does not count.
        scene.meshes[0].primitives[0].uv0.as_mut().unwrap()[0] = Vec2::new(-5e-5, 1.0 + 5e-5);

        let (out, report) = build_texture_atlas(&scene, &AtlasOptions::default());
        assert_eq!(report.atlased_textures, vec![0]);
        assert_eq!(report.kept_out.iter().map(|(t, _)| *t).collect::<Vec<_>>(), vec![1, 2]);
        assert!(report.kept_out.iter().all(|(_, why)| why.contains("outside [0, 1]")), "{:?}", report.kept_out);
        // The kept-out textures and the UVs that read them are untouched.
        assert_eq!(out.materials[1], scene.materials[1]);
        assert_eq!(out.materials[2], scene.materials[2]);
        assert_eq!(out.meshes[1].primitives[0].uv0, scene.meshes[1].primitives[0].uv0);
        assert_eq!(out.meshes[2].primitives[0].uv0, scene.meshes[2].primitives[0].uv0);
        assert_eq!(out.meshes[0].primitives[1].uv0, scene.meshes[0].primitives[1].uv0);
        // The noisy UV was clamped into the rectangle.
        let (x, y, _, _) = rect_of(&out, &out.meshes[0].primitives[0]);
        let page = &out.images[out.textures[out.materials[0].base_color_texture.unwrap().texture].image];
        let uv = out.meshes[0].primitives[0].uv0.as_ref().unwrap()[0];
        assert_eq!(uv.x, x as f32 / page.width as f32);
        assert!((uv.y - (y + 8) as f32 / page.height as f32).abs() < 1e-6);
        assert!(assert_same_sampling(&scene, &out, 500) > 0);
    }

    #[test]
    fn other_material_slots_keep_textures_out() {
        let mut scene = textured_quads(&[(16, 8), (32, 32), (12, 20), (8, 8)]);
        // Texture 3 is material 0's normal map on TEXCOORD_0: the base colour (texture 0) reads
        // the same set, so it stays out too.
        scene.materials[0].normal_texture = Some(TextureRef { texture: 3, tex_coord: 0, transform: None });
        // Material 1's emissive map reads TEXCOORD_1: its base colour can still be atlased.
        for p in &mut scene.meshes[1].primitives {
            p.uv1 = p.uv0.clone();
        }
        scene.materials[1].emissive_texture = Some(TextureRef { texture: 2, tex_coord: 1, transform: None });

        let (out, report) = build_texture_atlas(&scene, &AtlasOptions::default());
        assert_eq!(report.atlased_textures, vec![1]);
        let why = |t: usize| report.kept_out.iter().find(|(k, _)| *k == t).map(|(_, w)| w.as_str()).unwrap();
        assert!(why(0).contains("TEXCOORD_0") && why(0).contains("normal"), "{}", why(0));
        assert!(why(2).contains("emissive"), "{}", why(2));
        assert!(why(3).contains("normal"), "{}", why(3));
        // Material 1 reads the page; its emissive map and TEXCOORD_1 are as they were.
        assert_eq!(out.materials[1].emissive_texture, scene.materials[1].emissive_texture);
        assert_eq!(out.meshes[1].primitives[0].uv1, scene.meshes[1].primitives[0].uv1);
        assert_ne!(out.meshes[1].primitives[0].uv0, scene.meshes[1].primitives[0].uv0);
        assert_eq!(out.materials[0], scene.materials[0]);
        assert_eq!(out.meshes[0].primitives[0].uv0, scene.meshes[0].primitives[0].uv0);
        assert!(assert_same_sampling(&scene, &out, 500) > 0);
    }

    #[test]
    fn unatlasable_images_and_samplers_stay_out() {
        let mut scene = textured_quads(&[(16, 8), (57, 10), (12, 20), (4, 4)]);
        // Texture 3 filters nearest; texture 2 has no UV set 1 on its primitive; texture 1 is
        // too wide for a 64 page with 4 texels of padding on each side.
        scene.textures[3].sampler.mag = Filter::Nearest;
        scene.materials[2].base_color_texture = Some(TextureRef { texture: 2, tex_coord: 1, transform: None });
        // An unused texture is listed too.
        scene.textures.push(Texture { image: 0, sampler: Sampler::default() });

        let (_, report) = build_texture_atlas(&scene, &AtlasOptions { max_page: 64, padding: 4 });
        assert_eq!(report.atlased_textures, vec![0]);
        let reasons: Vec<&str> = report.kept_out.iter().map(|(_, w)| w.as_str()).collect();
        assert_eq!(report.kept_out.iter().map(|(t, _)| *t).collect::<Vec<_>>(), vec![1, 2, 3, 4]);
        assert!(reasons[0].contains("larger than"), "{}", reasons[0]);
        assert!(reasons[1].contains("no TEXCOORD_1"), "{}", reasons[1]);
        assert!(reasons[2].contains("nearest"), "{}", reasons[2]);
        assert!(reasons[3].contains("not used"), "{}", reasons[3]);
        // 56 wide fits exactly.
        let scene = textured_quads(&[(56, 56)]);
        let (out, report) = build_texture_atlas(&scene, &AtlasOptions { max_page: 64, padding: 4 });
        assert_eq!((report.atlased_textures.len(), report.pages), (1, 1));
        assert_eq!((out.images[1].width, out.images[1].height), (64, 64));
    }

    #[test]
    fn small_pages_spill_over() {
        let scene = textured_quads(&[(40, 40), (30, 40), (40, 20), (20, 20), (50, 10)]);
        let (out, report) = build_texture_atlas(&scene, &AtlasOptions { max_page: 64, padding: 2 });
        assert_eq!(report.atlased_textures.len(), 5);
        assert!(report.pages >= 3, "{} pages", report.pages);
        assert_eq!(out.images.len(), 5 + report.pages);
        for (n, page) in out.images[5..].iter().enumerate() {
            assert_eq!(page.name, format!("atlas page {n}"));
            assert!(page.width <= 64 && page.height <= 64);
            assert!(page.width.is_power_of_two() && page.height.is_power_of_two());
        }
        assert!(assert_same_sampling(&scene, &out, 1000) > 2000);
    }

    #[test]
    fn shared_textures_and_images_share_a_rectangle() {
        let mut scene = textured_quads(&[(16, 8), (32, 32)]);
        // Texture 2 is image 0 again with another sampler; material 2 uses it on a new mesh,
        // and a second mesh reuses material 0.
        scene.textures.push(Texture { image: 0, sampler: Sampler { wrap_s: Wrap::ClampToEdge, ..Sampler::default() } });
        scene.materials.push(kiln_scene::Material {
            base_color_texture: Some(TextureRef { texture: 2, tex_coord: 0, transform: None }),
            ..Default::default()
        });
        scene.meshes.push(kiln_scene::Mesh { name: None, primitives: vec![plane_primitive(2.0, 1, Some(2))], weights: Vec::new() });
        scene.meshes.push(kiln_scene::Mesh { name: None, primitives: vec![plane_primitive(3.0, 1, Some(0))], weights: Vec::new() });

        let (out, report) = build_texture_atlas(&scene, &AtlasOptions::default());
        assert_eq!(report.atlased_textures, vec![0, 1, 2]);
        let r0 = rect_of(&out, &out.meshes[0].primitives[0]);
        assert_eq!(rect_of(&out, &out.meshes[2].primitives[0]), r0);
        assert_eq!(rect_of(&out, &out.meshes[3].primitives[0]), r0);
        assert_ne!(rect_of(&out, &out.meshes[1].primitives[0]), r0);
        assert!(assert_same_sampling(&scene, &out, 500) > 0);
    }

    #[test]
    fn atlas_is_deterministic() {
        let scene = textured_quads(&[(16, 8), (32, 32), (12, 20), (7, 30), (30, 7)]);
        let a = build_texture_atlas(&scene, &AtlasOptions::default());
        let b = build_texture_atlas(&scene, &AtlasOptions::default());
        assert_eq!(a.1, b.1);
        assert_eq!(a.0.images, b.0.images);
        assert_eq!(format!("{:?}", a.0.meshes), format!("{:?}", b.0.meshes));
    }

    #[test]
    fn nothing_to_atlas_leaves_the_scene_alone() {
        let scene = textured_quads(&[]);
        let (out, report) = build_texture_atlas(&scene, &AtlasOptions::default());
        assert_eq!(report, AtlasReport::default());
        assert!(out.images.is_empty() && out.textures.is_empty());
    }
}
