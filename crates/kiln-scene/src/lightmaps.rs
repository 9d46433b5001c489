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
