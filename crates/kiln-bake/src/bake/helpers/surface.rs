//! What rays need of the materials they meet: texture lookups as a GPU makes them (bilinear
//! between texel centres, the sampler's wrap, sRGB decoded for colour), alpha-masked
//! cut-outs that light passes through, and the texture coordinates of a point on a triangle.

use glam::{Vec2, Vec3};
use kiln_scene::{AlphaMode, Image, Primitive, Scene, TextureRef, Wrap};

/// The sRGB transfer function undone: an 8-bit colour value (0..1) to linear.
pub(crate) fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Where texel coordinate `i` (possibly outside the image) reads under `wrap`.
fn wrap_index(i: i64, n: u32, wrap: Wrap) -> u32 {
    let n = n as i64;
    (match wrap {
        Wrap::ClampToEdge => i.clamp(0, n - 1),
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::MirroredRepeat => {
            let m = i.rem_euclid(2 * n);
            if m < n {
                m
            } else {
                2 * n - 1 - m
            }
        }
    }) as u32
}

/// Texture `texture` of `scene` at `uv`, bilinear between texel centres with its sampler's
/// wrap modes. `decode` turns a texel's RGBA (0..1) into the values to interpolate (sRGB
/// colour is decoded before filtering, as GL does for sRGB textures).
pub(crate) fn sample(scene: &Scene, texture: usize, uv: Vec2, decode: impl Fn([f32; 4]) -> [f32; 4]) -> [f32; 4] {
    let t = &scene.textures[texture];
    let img: &Image = &scene.images[t.image];
    if img.width == 0 || img.height == 0 || !uv.is_finite() {
        return [1.0; 4];
    }
    let x = uv.x * img.width as f32 - 0.5;
    let y = uv.y * img.height as f32 - 0.5;
    let (x0, y0) = (x.floor(), y.floor());
    let (fx, fy) = (x - x0, y - y0);
    let (x0, y0) = (x0 as i64, y0 as i64);
    let at = |dx: i64, dy: i64| {
        let px = img.pixel(wrap_index(x0 + dx, img.width, t.sampler.wrap_s), wrap_index(y0 + dy, img.height, t.sampler.wrap_t));
        decode(px.map(|c| c as f32 / 255.0))
    };
    let (a, b, c, d) = (at(0, 0), at(1, 0), at(0, 1), at(1, 1));
    std::array::from_fn(|k| (a[k] * (1.0 - fx) + b[k] * fx) * (1.0 - fy) + (c[k] * (1.0 - fx) + d[k] * fx) * fy)
}

/// Decodes the colour channels of an sRGB texel (alpha stays linear).
pub(crate) fn srgb_texel(t: [f32; 4]) -> [f32; 4] {
    [srgb_to_linear(t[0]), srgb_to_linear(t[1]), srgb_to_linear(t[2]), t[3]]
}

/// The texture coordinates `tex` reads at each corner of triangle `corners` of `prim`, with
/// `KHR_texture_transform` applied (interpolating them is exact: the transform is affine).
/// `None` when the primitive lacks the UV set.
pub(crate) fn corner_uvs(prim: &Primitive, corners: [u32; 3], tex: &TextureRef) -> Option<[Vec2; 3]> {
    let uvs = prim.uv(tex.tex_coord)?;
    let uv = |i: u32| {
        let uv = uvs.get(i as usize).copied().unwrap_or(Vec2::ZERO);
        tex.transform.map_or(uv, |m| (m * uv.extend(1.0)).truncate())
    };
    Some(corners.map(uv))
}

/// Interpolates per-corner values with barycentric weights `w`.
pub(crate) fn at_barycentric<T>(v: [T; 3], w: Vec3) -> T
where
    T: std::ops::Mul<f32, Output = T> + std::ops::Add<Output = T> + Copy,
{
    v[0] * w.x + v[1] * w.y + v[2] * w.z
}

/// One alpha-masked or blended triangle: what its alpha is made of.
#[derive(Clone, Copy, Debug)]
struct AlphaTriangle {
    /// `MASK`'s cutoff; `None` for `BLEND`.
    cutoff: Option<f32>,
    /// Base colour factor alpha times COLOR_0 alpha, per corner.
    alpha: [f32; 3],
    /// The base colour texture and its coordinates per corner.
    texture: Option<(usize, [Vec2; 3])>,
}

/// The triangles of the ray scene that light passes through, as the renderer draws them:
/// `MASK` triangles where their base colour alpha (factor x COLOR_0 x texture alpha at the
/// point) is below the cutoff, where the renderer discards the fragment; `BLEND` triangles in
/// proportion to their transparency, 1 - alpha. That is how a path tracer such as Cycles
/// treats an alpha-blended pane: the share alpha of the light is stopped (and reflected),
/// the rest goes on untinted.
#[derive(Default)]
pub(crate) struct SeeThrough {
    /// Per ray-scene triangle id: its index in `triangles`, or `u32::MAX`. Empty when nothing
    /// is masked or blended (every hit then blocks without a lookup).
    of_triangle: Vec<u32>,
    triangles: Vec<AlphaTriangle>,
    /// Some triangle is blended.
    any_blended: bool,
}

impl SeeThrough {
    /// The masked and blended triangles of `ray_scene`, numbered as
    /// [`kiln_rays::RayScene::new`] numbers its triangles.
    pub fn new(ray_scene: &Scene) -> Self {
        let any = ray_scene.materials.iter().any(|m| m.alpha_mode != AlphaMode::Opaque);
        if !any {
            return Self::default();
        }
        let mut c = Self::default();
        for inst in ray_scene.mesh_instances() {
            for p in &ray_scene.meshes[inst.mesh].primitives {
                let m = ray_scene.material_of(p);
                let cutoff = match m.alpha_mode {
                    AlphaMode::Opaque => None,
                    AlphaMode::Mask(cutoff) => Some(Some(cutoff)),
                    AlphaMode::Blend => Some(None),
                };
                for t in p.indices.chunks_exact(3) {
                    let Some(cutoff) = cutoff else {
                        c.of_triangle.push(u32::MAX);
                        continue;
                    };
                    let corners = [t[0], t[1], t[2]];
                    let vertex_alpha = |i: u32| p.colors.as_ref().and_then(|c| c.get(i as usize)).map_or(1.0, |c| c.w);
                    let alpha = corners.map(|i| m.base_color.w * vertex_alpha(i));
                    let texture = m.base_color_texture.and_then(|tex| Some((tex.texture, corner_uvs(p, corners, &tex)?)));
                    c.of_triangle.push(c.triangles.len() as u32);
                    c.triangles.push(AlphaTriangle { cutoff, alpha, texture });
                    c.any_blended |= cutoff.is_none();
                }
            }
        }
        c
    }

    /// Whether some triangle is masked or blended: without any, every hit blocks and ray
    /// queries need no per-hit test (an Embree filter callback costs on every candidate).
    pub fn any(&self) -> bool {
        !self.of_triangle.is_empty()
    }

    /// Whether some triangle is blended (light through it needs [`SeeThrough::transmits`]).
    pub fn any_blended(&self) -> bool {
        self.any_blended
    }

    /// Whether light passes through ray-scene triangle `id` at barycentric weights `w`
    /// entirely: a masked triangle where it is cut out, a blended one only where its alpha
    /// is 0.
    pub fn passes(&self, scene: &Scene, id: u32, w: Vec3) -> bool {
        self.transmits(scene, id, w) >= 1.0
    }

    /// The share of light that passes through ray-scene triangle `id` at barycentric weights
    /// `w`: 0 for an opaque one, 0 or 1 for a masked one, 1 - alpha for a blended one.
    pub fn transmits(&self, scene: &Scene, id: u32, w: Vec3) -> f32 {
        let Some(&k) = self.of_triangle.get(id as usize) else { return 0.0 };
        if k == u32::MAX {
            return 0.0;
        }
        let m = &self.triangles[k as usize];
        let mut alpha = at_barycentric(m.alpha, w);
        if let Some((texture, uvs)) = m.texture {
            alpha *= sample(scene, texture, at_barycentric(uvs, w), |t| t)[3];
        }
        match m.cutoff {
            Some(cutoff) => (alpha < cutoff) as u8 as f32,
            None => (1.0 - alpha).clamp(0.0, 1.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_modes_read_the_texels_gl_reads() {
        assert_eq!([-1, 0, 3, 4, 5].map(|i| wrap_index(i, 4, Wrap::Repeat)), [3, 0, 3, 0, 1]);
        assert_eq!([-1, 0, 3, 4, 5].map(|i| wrap_index(i, 4, Wrap::ClampToEdge)), [0, 0, 3, 3, 3]);
        assert_eq!([-2, -1, 0, 3, 4, 5, 8].map(|i| wrap_index(i, 4, Wrap::MirroredRepeat)), [1, 0, 0, 3, 3, 2, 0]);
    }

    #[test]
    fn bilinear_lookups_interpolate_between_texel_centres() {
        let mut scene = Scene::default();
        // 2x1: black, white.
        scene.images.push(Image { name: "bw".into(), width: 2, height: 1, rgba8: vec![0, 0, 0, 255, 255, 255, 255, 255] });
        let sampler = kiln_scene::Sampler { wrap_s: Wrap::ClampToEdge, ..Default::default() };
        scene.textures.push(kiln_scene::Texture { image: 0, sampler });
        let at = |scene: &Scene, u: f32| sample(scene, 0, Vec2::new(u, 0.5), srgb_texel)[0];
        assert_eq!(at(&scene, 0.25), 0.0);
        assert_eq!(at(&scene, 0.75), 1.0);
        assert!((at(&scene, 0.5) - 0.5).abs() < 1e-6, "decoded before filtering: {}", at(&scene, 0.5));
        assert_eq!(at(&scene, 0.0), 0.0, "clamped at the edge");
        scene.textures[0].sampler.wrap_s = Wrap::Repeat;
        assert!((at(&scene, 0.0) - 0.5).abs() < 1e-6, "repeat wraps to the other side");
        assert!((srgb_to_linear(0.5) - 0.214).abs() < 1e-3);
    }
}
