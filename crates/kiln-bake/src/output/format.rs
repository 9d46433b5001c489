//! What the baked file holds, as the bake hands it to the writer: [`BakeOutput`] and its
//! [`WorldMapData`], the extension's name and version, each layer's RGBM range, and the glTF
//! enums the writer's modules share.

use glam::Mat4;
use kiln_scene::{LayerKind, LightmappedInstance, Primitive};
use std::collections::{BTreeMap, BTreeSet};

/// The extension's name.
pub const EXTENSION: &str = "KILN_lightmaps";

/// Format version written into `KILN_lightmaps.version`.
pub const FORMAT_VERSION: u32 = 1;

// glTF enums: bufferView targets and accessor component types.
pub(super) const ARRAY_BUFFER: u32 = 34962;
pub(super) const ELEMENT_ARRAY_BUFFER: u32 = 34963;
pub(super) const UNSIGNED_SHORT: u32 = 5123;
pub(super) const UNSIGNED_INT: u32 = 5125;
pub(super) const FLOAT: u32 = 5126;

/// Everything a bake produces, ready to be written with [`super::write_baked_glb`].
#[derive(Clone, Debug, Default)]
pub struct BakeOutput {
    /// Lightmap page sizes (width, height) in texels, shared by every layer.
    pub page_sizes: Vec<(u32, u32)>,
    /// Per layer: kind and, per page, linear E/pi RGB texels (row 0 = top, v = 0), row-major,
    /// `width * height` of them. Each layer is written with an RGBM range of its own that
    /// fits its brightest texel ([`rgbm_range_of`]), as each world map is.
    pub layers: Vec<(LayerKind, Vec<Vec<[f32; 3]>>)>,
    /// Lightmapped nodes: lightmap UV = TEXCOORD_1 * scale + offset on `page`.
    pub instances: Vec<LightmappedInstance>,
    /// Primitives rewritten with TEXCOORD_1, keyed by (mesh index, primitive index) as
    /// `kiln_scene::Scene::meshes[m].primitives[p]` numbers them (the importer skips point and
    /// line primitives; the writer maps back to the file's numbering). Their attributes replace
    /// the original ones in the output: POSITION (with min/max), NORMAL, TANGENT, TEXCOORD_0,
    /// TEXCOORD_1, COLOR_0 and JOINTS/WEIGHTS as present; indices u16 below 65536 vertices,
    /// else u32. Morph targets are kept only when the vertex count is unchanged and the mesh
    /// was not baked in a morphed shape (static meshes at weights not all 0, written in it).
    pub primitives: BTreeMap<(usize, usize), Primitive>,
    /// The rewritten primitives (same keys) whose double-sided surfaces got back twins:
    /// triangles of their own for the back side, with their own lightmap texels. Each is
    /// written with a single-sided copy of its material (`doubleSided` false, the name with
    /// " (sides baked apart)" added), so that each side shows its own light.
    pub sides_baked_apart: BTreeSet<(usize, usize)>,
    /// World-space maps for dynamic geometry: all lights together first, then one per light.
    pub world_maps: Vec<WorldMapData>,
    /// How each light was baked (numbered as `--light N` counts them): `--light-mode`
    /// overrides the lights' extras, and the renderer must know what the bake did.
    pub light_modes: Vec<kiln_scene::LightMode>,
    /// The sky the bake lit the scene with, recorded for renderers; `None`: no sky.
    pub sky: Option<kiln_scene::Sky>,
    /// Light probes for dynamic geometry (`KILN_light_probes`), when the bake placed them.
    pub probes: Option<kiln_probes::ProbeField>,
    /// With direction pages: per page, each texel's irradiance vector of the fully baked
    /// punctual lights (E/pi, luminance; [`kiln_scene::directional`]), written against the
    /// baked layer's texels as RGBA8 direction pages.
    pub direction: Option<Vec<Vec<[f32; 3]>>>,
    /// With direction pages: per page, each texel's soft light gradient deviation
    /// ([`kiln_scene::directional::soft_deviation`]), written as RGBA8 soft direction pages.
    pub soft_direction: Option<Vec<Vec<[f32; 3]>>>,
    /// Reflection probes (`KILN_reflection_probes`), when the bake captured them.
    pub reflections: Vec<ReflectionCapture>,
}

/// One captured reflection probe ([`kiln_scene::reflection::ReflectionProbe`] once read).
#[derive(Clone, Debug)]
pub struct ReflectionCapture {
    /// Where it was captured.
    pub position: glam::Vec3,
    /// The region whose surfaces read it.
    pub influence: kiln_scene::Aabb,
    /// The box its reflections are projected onto.
    pub parallax: Option<kiln_scene::Aabb>,
    /// Texels on a side of level 0.
    pub size: u32,
    /// The RGBM range of every face ([`rgbm_range_of`] over level 0).
    pub range: f32,
    /// Per level (a complete chain down to 1x1), the six faces' linear radiance, in
    /// `kiln_scene::reflection::FACES` order, row 0 at the top.
    pub levels: Vec<[Vec<[f32; 3]>; 6]>,
    /// The same faces as RGBM PNGs, as the file holds them.
    pub pngs: Vec<[Vec<u8>; 6]>,
}

/// The RGBM range kiln writes for a layer or world map holding `texels`: its largest finite
/// channel value exactly (so the brightest texel encodes as 255 and nothing clips), or 1 when
/// no texel is brighter than 1e-6 (a black layer). Infinite and NaN channels do not count;
/// they encode as the range and as 0.
pub fn rgbm_range_of<'a>(texels: impl IntoIterator<Item = &'a [f32; 3]>) -> f32 {
    let max = texels.into_iter().flat_map(|t| t.iter().copied()).filter(|v| v.is_finite()).fold(0.0f32, f32::max);
    if max > 1e-6 {
        max
    } else {
        1.0
    }
}

/// A world-space 2.5D map (see `kiln_scene::WorldMap`).
#[derive(Clone, Debug)]
pub struct WorldMapData {
    /// The light instance it holds, `None` for all lights combined.
    pub light: Option<usize>,
    /// Width in texels (along world x).
    pub width: u32,
    /// Height in texels (along world z).
    pub height: u32,
    /// Linear E/pi RGB, row 0 = top (v = 0), row-major, `width * height` of them.
    pub texels: Vec<[f32; 3]>,
    /// World to map: (u, v) = (projection * (x, y, z, 1)).xy.
    pub projection: Mat4,
    /// Height above the floor below each texel at which the map holds E/pi.
    pub height_above_floor: f32,
}
