use crate::{Aabb, Projection};
use glam::{Mat4, Vec2, Vec3, Vec4};

/// A scene ready to draw: meshes made of triangle lists, materials, decoded images, and the
/// node hierarchy with every instance's world transform already resolved.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    pub meshes: Vec<Mesh>,
    pub materials: Vec<Material>,
    pub textures: Vec<Texture>,
    pub images: Vec<Image>,
    pub nodes: Vec<Node>,
    /// Root nodes of the scene that is shown (glTF `scene`, else the first scene).
    pub roots: Vec<usize>,
    pub cameras: Vec<CameraDef>,
    pub lights: Vec<LightDef>,
    pub skins: Vec<SkinInfo>,
    pub animations: Vec<AnimationInfo>,
    pub extensions_used: Vec<String>,
    pub extensions_required: Vec<String>,
    /// Things the importer repaired or ignored, one line each.
    pub warnings: Vec<String>,
}

/// One node of the hierarchy. `world` is filled in by [`Scene::update_world_transforms`].
#[derive(Clone, Debug, Default)]
pub struct Node {
    pub name: Option<String>,
    pub local: Mat4,
    pub world: Mat4,
    pub children: Vec<usize>,
    pub parent: Option<usize>,
    pub mesh: Option<usize>,
    pub camera: Option<usize>,
    pub light: Option<usize>,
    /// True when reachable from `Scene::roots`.
    pub in_scene: bool,
}

#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub name: Option<String>,
    pub primitives: Vec<Primitive>,
}

/// A triangle list. Every attribute array has one entry per vertex.
#[derive(Clone, Debug, Default)]
pub struct Primitive {
    pub positions: Vec<Vec3>,
    /// Always present: generated flat when the file has none, as glTF asks.
    pub normals: Vec<Vec3>,
    pub tangents: Option<Vec<Vec4>>,
    pub uv0: Option<Vec<Vec2>>,
    pub uv1: Option<Vec<Vec2>>,
    pub colors: Option<Vec<Vec4>>,
    /// Three per triangle, counter-clockwise front faces.
    pub indices: Vec<u32>,
    pub material: Option<usize>,
    pub bounds: Aabb,
}

impl Primitive {
    pub fn triangle_count(&self) -> usize {
        self.indices.len() / 3
    }

    /// Texture coordinates of set `n` (0 or 1), if present.
    pub fn uv(&self, n: u32) -> Option<&[Vec2]> {
        match n {
            0 => self.uv0.as_deref(),
            1 => self.uv1.as_deref(),
            _ => None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AlphaMode {
    Opaque,
    /// Alpha test: fragments with alpha below the cutoff are discarded.
    Mask(f32),
    Blend,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextureRef {
    pub texture: usize,
    /// Which TEXCOORD_n set it reads.
    pub tex_coord: u32,
    /// `KHR_texture_transform` as a matrix applied to (u, v, 1), if the file gives one.
    pub transform: Option<glam::Mat3>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    pub name: Option<String>,
    /// Linear RGBA.
    pub base_color: Vec4,
    pub base_color_texture: Option<TextureRef>,
    /// Linear RGB, already multiplied by `KHR_materials_emissive_strength`.
    pub emissive: Vec3,
    pub emissive_texture: Option<TextureRef>,
    pub normal_texture: Option<TextureRef>,
    pub alpha_mode: AlphaMode,
    pub double_sided: bool,
}

impl Default for Material {
    /// The glTF default material.
    fn default() -> Self {
        Self {
            name: None,
            base_color: Vec4::ONE,
            base_color_texture: None,
            emissive: Vec3::ZERO,
            emissive_texture: None,
            normal_texture: None,
            alpha_mode: AlphaMode::Opaque,
            double_sided: false,
        }
    }
}

/// Texture wrap modes, as glTF (and GL) define them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    Repeat,
    MirroredRepeat,
    ClampToEdge,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Filter {
    Nearest,
    Linear,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sampler {
    pub mag: Filter,
    pub min: Filter,
    /// `Some(filter)` when the minification filter reads mipmaps (filter between levels).
    pub mipmap: Option<Filter>,
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
}

impl Default for Sampler {
    /// What kiln uses where glTF leaves the choice to the implementation: trilinear, repeat.
    fn default() -> Self {
        Self { mag: Filter::Linear, min: Filter::Linear, mipmap: Some(Filter::Linear), wrap_s: Wrap::Repeat, wrap_t: Wrap::Repeat }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    pub image: usize,
    pub sampler: Sampler,
}

/// A decoded image: RGBA8, row 0 at the top, colour values as stored in the file (sRGB for
/// base colour and emissive, linear for data textures).
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub name: String,
    pub width: u32,
    pub height: u32,
    pub rgba8: Vec<u8>,
}

impl Image {
    /// A 1x1 image of one colour.
    pub fn solid(name: &str, rgba: [u8; 4]) -> Self {
        Self { name: name.into(), width: 1, height: 1, rgba8: rgba.to_vec() }
    }

    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        [self.rgba8[i], self.rgba8[i + 1], self.rgba8[i + 2], self.rgba8[i + 3]]
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct CameraDef {
    pub name: Option<String>,
    pub projection: Projection,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LightKind {
    Directional,
    Point,
    /// Cone angles in radians.
    Spot { inner_cone: f32, outer_cone: f32 },
}

/// How the baker and the renderer treat a light (design guide, "The frame").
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

#[derive(Clone, Debug, PartialEq)]
pub struct LightDef {
    pub name: Option<String>,
    pub kind: LightKind,
    /// Linear RGB.
    pub color: Vec3,
    /// Radiometric, without the 683 lm/W factor (design guide, "Light units").
    pub intensity: f32,
    pub range: Option<f32>,
    /// OpenGL constant, linear, quadratic attenuation from the light's extras, if given.
    pub attenuation: Option<[f32; 3]>,
    pub mode: LightMode,
}

/// A glTF skin, as listed by `kiln info`.
#[derive(Clone, Debug, PartialEq)]
pub struct SkinInfo {
    pub name: Option<String>,
    /// Node indices of the joints.
    pub joints: Vec<usize>,
}

/// A glTF animation clip, as listed by `kiln info`.
#[derive(Clone, Debug, PartialEq)]
pub struct AnimationInfo {
    pub name: Option<String>,
    pub channels: usize,
    /// First and last keyframe time over all samplers, in the file's own time units.
    pub start: f32,
    pub end: f32,
}

/// A mesh placed in the world.
#[derive(Clone, Copy, Debug)]
pub struct MeshInstance {
    pub node: usize,
    pub mesh: usize,
    pub world: Mat4,
}

/// A light placed in the world, numbered as `--light N` counts them.
#[derive(Clone, Copy, Debug)]
pub struct LightInstance {
    pub node: usize,
    pub light: usize,
    pub position: Vec3,
    /// Unit direction the light shines along (its node's -Z).
    pub direction: Vec3,
}

impl Scene {
    /// Recomputes `Node::world` from the local transforms, walking down from the roots.
    /// The importer guarantees the hierarchy is a forest.
    pub fn update_world_transforms(&mut self) {
        let mut stack: Vec<(usize, Mat4)> = self.roots.iter().map(|&r| (r, Mat4::IDENTITY)).collect();
        while let Some((n, parent)) = stack.pop() {
            let world = parent * self.nodes[n].local;
            self.nodes[n].world = world;
            self.nodes[n].in_scene = true;
            for &c in &self.nodes[n].children {
                stack.push((c, world));
            }
        }
    }

    /// Mesh instances of the shown scene, in node order.
    pub fn mesh_instances(&self) -> Vec<MeshInstance> {
        self.nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| n.in_scene)
            .filter_map(|(i, n)| n.mesh.map(|mesh| MeshInstance { node: i, mesh, world: n.world }))
            .collect()
    }

    /// Light instances in the order their nodes come in the glTF `nodes` array.
    pub fn light_instances(&self) -> Vec<LightInstance> {
        self.nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| n.in_scene)
            .filter_map(|(i, n)| {
                n.light.map(|light| LightInstance {
                    node: i,
                    light,
                    position: n.world.transform_point3(Vec3::ZERO),
                    direction: n.world.transform_vector3(Vec3::NEG_Z).normalize_or_zero(),
                })
            })
            .collect()
    }

    /// Camera instances (node index, camera index) in node order.
    pub fn camera_instances(&self) -> Vec<(usize, usize)> {
        self.nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| n.in_scene)
            .filter_map(|(i, n)| n.camera.map(|c| (i, c)))
            .collect()
    }

    /// World-space bounds of every mesh instance.
    pub fn bounds(&self) -> Aabb {
        self.mesh_instances().iter().fold(Aabb::EMPTY, |acc, inst| {
            self.meshes[inst.mesh]
                .primitives
                .iter()
                .fold(acc, |acc, p| acc.union(&p.bounds.transformed(&inst.world)))
        })
    }

    pub fn triangle_count(&self) -> usize {
        self.meshes.iter().flat_map(|m| &m.primitives).map(Primitive::triangle_count).sum()
    }

    /// The material a primitive uses, or the glTF default.
    pub fn material_of(&self, primitive: &Primitive) -> std::borrow::Cow<'_, Material> {
        match primitive.material {
            Some(m) => std::borrow::Cow::Borrowed(&self.materials[m]),
            None => std::borrow::Cow::Owned(Material::default()),
        }
    }
}
