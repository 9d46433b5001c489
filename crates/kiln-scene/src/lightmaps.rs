//! The prebaked lighting a file written by `kiln bake` carries.

use glam::{Mat4, Vec3, Vec4};

/// How the baker and the renderer treat a light: what of its light is precomputed into the
/// lightmaps, and what is evaluated (and shadowed) every frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LightMode {
    /// Everything baked into the lightmap; costs nothing at run time.
    Baked,
    /// Baked per light for static geometry, dynamic shadows from shadow volumes.
    #[default]
    Mixed,
    /// Evaluated with the OpenGL light model every frame.
    Dynamic,
}

/// Prebaked lighting carried by a baked file (`KILN_lightmaps`, see docs/FORMAT.md).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BakedLighting {
    /// The file's RGBM range (`encoding.range`): the default of every layer and world map
    /// that gives none of its own, and in kiln's files the largest of them. Decode a layer
    /// with [`LightmapLayer::range`] and a world map with [`WorldMap::range`], not this.
    pub rgbm_range: f32,
    /// Lightmap layers: the same atlas layout, different light.
    pub layers: Vec<LightmapLayer>,
    /// Page sizes (texels), shared by every layer.
    pub page_sizes: Vec<(u32, u32)>,
    /// Which nodes are lightmapped, on which page, and where.
    pub instances: Vec<LightmappedInstance>,
    /// World-space 2.5D maps for dynamic geometry.
    pub world_maps: Vec<WorldMap>,
    /// How each light was baked, numbered as `--light N` counts them (empty in files
    /// written before kiln recorded it: the lights' own extras then tell).
    pub light_modes: Vec<LightMode>,
    /// The sky the bake lit the scene with (`KILN_lightmaps.sky`), so that a renderer can
    /// match its background; `None`: no sky (nothing but the scene's lights and emitters).
    pub sky: Option<Sky>,
    /// Light probes for dynamic geometry (`KILN_light_probes`), checked whole on load.
    pub probes: Option<std::sync::Arc<kiln_probes::ProbeField>>,
    /// Direction pages (`KILN_lightmaps.directional`, [`crate::directional`]): one RGBA8 image
    /// (index into `Scene::images`) per page, for the baked layer; empty when the bake made
    /// none (no normal-mapped static surface, or `kiln bake --directional off`).
    pub directional: Vec<usize>,
    /// Soft direction pages (`KILN_lightmaps.directional.soft`, [`crate::directional`]): one
    /// RGBA8 image per page, or none (the soft light taken as even over the hemisphere).
    pub soft_directional: Vec<usize>,
    /// Reflection probes (`KILN_reflection_probes`, [`crate::reflection`]): cube maps of the
    /// baked radiance for the specular half of baked light; empty when the bake made none.
    pub reflection_probes: Vec<crate::reflection::ReflectionProbe>,
}

/// Light from infinity around the scene, in linear radiance (the units of `emissiveFactor`:
/// a white Lambertian plane open to a uniform sky of radiance L holds E/pi = L).
///
/// The radiance towards a unit direction d is `horizon + (zenith - horizon) * max(d.y, 0)`:
/// `zenith` straight up (+Y, glTF's up), `horizon` at the horizon and below it. A uniform sky
/// has both equal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sky {
    /// Radiance (linear RGB) towards the horizon and every direction below it.
    pub horizon: Vec3,
    /// Radiance (linear RGB) straight up.
    pub zenith: Vec3,
}

impl Sky {
    /// A sky of the same radiance in every direction.
    pub fn uniform(radiance: Vec3) -> Self {
        Self { horizon: radiance, zenith: radiance }
    }

    /// The radiance arriving from unit direction `dir` (pointing away from the scene).
    pub fn radiance(&self, dir: Vec3) -> Vec3 {
        let t = dir.y.clamp(0.0, 1.0);
        self.horizon * (1.0 - t) + self.zenith * t
    }

    /// Whether the sky sheds no light at all.
    pub fn is_black(&self) -> bool {
        self.horizon.max_element() <= 0.0 && self.zenith.max_element() <= 0.0
    }
}

#[derive(Clone, Debug, PartialEq)]
/// What a lightmap layer holds.
pub enum LayerKind {
    /// Indirect light of every light, plus the direct light of fully baked lights and of
    /// emissive surfaces: what static surfaces show before any light pass.
    Baked,
    /// One mixed light's direct light with static occlusion; `light` numbers it as
    /// `--light N` does.
    Light {
        /// The light, as `--light N` numbers them.
        light: usize,
    },
}

#[derive(Clone, Debug, PartialEq)]
/// One lightmap layer: a page image per atlas page.
pub struct LightmapLayer {
    /// What light it holds.
    pub kind: LayerKind,
    /// One image (index into `Scene::images`, RGBM) per page.
    pub pages: Vec<usize>,
    /// The RGBM range of this layer's pages: a texel (r, g, b, m) in 0..1 decodes to
    /// E/pi = (r, g, b) * m * range (the layer's `range`, else the file's `encoding.range`).
    pub range: f32,
}

/// A lightmapped mesh instance: lightmap UV = TEXCOORD_1 * scale + offset, on `page`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightmappedInstance {
    /// The lightmapped node.
    pub node: usize,
    /// The lightmap page (index into `BakedLighting::page_sizes` and each layer's `pages`).
    pub page: usize,
    /// (scale u, scale v, offset u, offset v).
    pub scale_offset: Vec4,
}

/// A top-down map of E/pi (distance and occlusion, no direction) at `height` above the floor
/// below each texel, which lights dynamic geometry moving over it cheaply (one texture
/// fetch). `light: None` is the combined map.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldMap {
    /// The light it holds, as `--light N` numbers them; `None` for every light combined.
    pub light: Option<usize>,
    /// RGBM image index.
    pub image: usize,
    /// World to map: (u, v) = (projection * (x, y, z, 1)).xy, in [0, 1] over the map.
    pub projection: Mat4,
    /// Height above the floor, in scene units, at which the light was measured.
    pub height: f32,
    /// The RGBM range of its image (the map's `range`, else the file's `encoding.range`).
    pub range: f32,
}

/// Reads a lightmapped surface's texels at a world point seen from above: through the
/// primitive's lightmap UVs (TEXCOORD_1) and its instance's placement on the page, bilinear
/// between texel centres. For floors and other surfaces that face up: a point (x, z) is looked
/// up in the first triangle that covers it in plan.
#[derive(Clone, Debug)]
pub struct LightmapLookup {
    page: usize,
    size: (u32, u32),
    /// Each triangle's corners: world (x, z) and lightmap UV on the page.
    triangles: Vec<[(glam::Vec2, glam::Vec2); 3]>,
}

impl LightmapLookup {
    /// The lookup of `primitive` drawn at `world` as lightmapped `instance`, on a page of
    /// `page_size` texels; `None` when the primitive has no lightmap UVs.
    pub fn new(instance: &LightmappedInstance, primitive: &crate::Primitive, world: Mat4, page_size: (u32, u32)) -> Option<Self> {
        let uv1 = primitive.uv1.as_ref()?;
        let so = instance.scale_offset;
        let triangles = primitive
            .indices
            .chunks_exact(3)
            .map(|t| {
                let corner = |k: usize| {
                    let i = t[k] as usize;
                    let p = world.transform_point3(primitive.positions[i]);
                    (glam::Vec2::new(p.x, p.z), uv1[i] * glam::Vec2::new(so.x, so.y) + glam::Vec2::new(so.z, so.w))
                };
                [corner(0), corner(1), corner(2)]
            })
            .collect();
        Some(Self { page: instance.page, size: page_size, triangles })
    }

    /// The page the surface's texels are on.
    pub fn page(&self) -> usize {
        self.page
    }

    /// `texels` (one value per texel of the page, row 0 at the top) at world (x, z), if the
    /// surface is there.
    pub fn sample(&self, texels: &[f32], x: f32, z: f32) -> Option<f32> {
        let p = glam::Vec2::new(x, z);
        for [(a, ua), (b, ub), (c, uc)] in &self.triangles {
            let d = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
            if d.abs() < 1e-12 {
                continue;
            }
            let l1 = ((p.x - a.x) * (c.y - a.y) - (c.x - a.x) * (p.y - a.y)) / d;
            let l2 = ((b.x - a.x) * (p.y - a.y) - (p.x - a.x) * (b.y - a.y)) / d;
            let l0 = 1.0 - l1 - l2;
            if l0 < -1e-5 || l1 < -1e-5 || l2 < -1e-5 {
                continue;
            }
            let uv = *ua * l0 + *ub * l1 + *uc * l2;
            let (w, h) = self.size;
            let (fx, fy) = (uv.x * w as f32 - 0.5, uv.y * h as f32 - 0.5);
            let (x0, y0) = (fx.floor(), fy.floor());
            let (tx, ty) = (fx - x0, fy - y0);
            let at = |x: f32, y: f32| texels[(y.clamp(0.0, h as f32 - 1.0) as u32 * w + x.clamp(0.0, w as f32 - 1.0) as u32) as usize];
            let top = at(x0, y0) * (1.0 - tx) + at(x0 + 1.0, y0) * tx;
            let bottom = at(x0, y0 + 1.0) * (1.0 - tx) + at(x0 + 1.0, y0 + 1.0) * tx;
            return Some(top * (1.0 - ty) + bottom * ty);
        }
        None
    }
}

impl BakedLighting {
    /// The lookup of lightmapped `node`'s first primitive in `scene` (the scene this bake
    /// belongs to), or `None` when the node is not lightmapped.
    pub fn lookup(&self, scene: &crate::Scene, node: usize) -> Option<LightmapLookup> {
        let instance = self.instances.iter().find(|i| i.node == node)?;
        let primitive = scene.meshes[scene.nodes[node].mesh?].primitives.first()?;
        LightmapLookup::new(instance, primitive, scene.nodes[node].world, *self.page_sizes.get(instance.page)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_lookup_reads_texels_through_the_placement_bilinearly() {
        // A 2x2 m floor whose TEXCOORD_1 spans the unit square, placed on the left half of a
        // 4x2 page, its node moved 10 m along +x.
        let mut floor = crate::procedural::plane_primitive(2.0, 1, None);
        floor.uv1 = Some(floor.positions.iter().map(|p| glam::Vec2::new((p.x + 1.0) / 2.0, (p.z + 1.0) / 2.0)).collect());
        let mut scene = crate::Scene::default();
        scene.meshes.push(crate::Mesh { name: None, primitives: vec![floor], weights: Vec::new() });
        let world = Mat4::from_translation(Vec3::new(10.0, 0.0, 0.0));
        scene.nodes.push(crate::Node { mesh: Some(0), local: world, world, ..Default::default() });
        let baked = BakedLighting {
            page_sizes: vec![(4, 2)],
            instances: vec![LightmappedInstance { node: 0, page: 0, scale_offset: Vec4::new(0.5, 1.0, 0.0, 0.0) }],
            ..Default::default()
        };
        let lookup = baked.lookup(&scene, 0).expect("a lightmapped floor");
        assert_eq!(lookup.page(), 0);
        let texels = [0.0, 1.0, 7.0, 7.0, 2.0, 3.0, 7.0, 7.0];
        // Texel (0, 0)'s centre is at u = 0.125 of the page: a quarter of the floor across.
        let near = |x: f32, z: f32, want: f32| {
            let got = lookup.sample(&texels, x, z).expect("on the floor");
            assert!((got - want).abs() < 1e-5, "({x}, {z}): {got}, expected {want}");
        };
        near(9.5, -0.5, 0.0);
        near(10.5, 0.5, 3.0);
        near(10.0, 0.0, 1.5);
        assert_eq!(lookup.sample(&texels, 0.0, 0.0), None, "off the floor");
        assert!(baked.lookup(&scene, 1).is_none());
    }
}
