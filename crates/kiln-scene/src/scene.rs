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
    pub skins: Vec<Skin>,
    pub animations: Vec<Animation>,
    /// Present in files written by `kiln bake`.
    pub baked: Option<BakedLighting>,
    pub extensions_used: Vec<String>,
    pub extensions_required: Vec<String>,
    /// Things the importer repaired or ignored, one line each.
    pub warnings: Vec<String>,
}

/// One node of the hierarchy. `world` is filled in by [`Scene::update_world_transforms`].
#[derive(Clone, Debug, Default)]
pub struct Node {
    pub name: Option<String>,
    /// The local transform. Animation writes `trs` and rebuilds this from it.
    pub local: Mat4,
    /// `local` decomposed (exact for glTF TRS nodes; matrix nodes are never animated).
    pub trs: Trs,
    pub world: Mat4,
    pub children: Vec<usize>,
    pub parent: Option<usize>,
    pub mesh: Option<usize>,
    /// The skin its mesh is bound to.
    pub skin: Option<usize>,
    pub camera: Option<usize>,
    pub light: Option<usize>,
    /// True when reachable from `Scene::roots`.
    pub in_scene: bool,
    /// Marked dynamic in its extras (`{"dynamic": true}`), even if nothing animates it.
    pub marked_dynamic: bool,
}

/// Translation, rotation, scale: a node's local transform as glTF animates it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trs {
    pub translation: Vec3,
    pub rotation: glam::Quat,
    pub scale: Vec3,
}

impl Default for Trs {
    fn default() -> Self {
        Self { translation: Vec3::ZERO, rotation: glam::Quat::IDENTITY, scale: Vec3::ONE }
    }
}

impl Trs {
    pub fn matrix(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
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
    /// Skinning influences, if the primitive is skinned.
    pub influences: Option<Influences>,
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

/// At most this many joints influence one vertex (two JOINTS/WEIGHTS sets, the most that fits
/// GLES2's 8 vertex attributes beside position, normal and UVs).
pub const MAX_INFLUENCES: usize = 8;

/// Per-vertex joint influences, [`MAX_INFLUENCES`] slots per vertex sorted by weight (largest
/// first), unused slots with weight 0 and joint 0. Weights sum to 1.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Influences {
    /// Indices into the skin's `joints`.
    pub joints: Vec<u16>,
    pub weights: Vec<f32>,
    /// The largest number of non-zero weights any vertex has (1..=8).
    pub max_used: usize,
    /// How many influences the file gave at most, before reduction to [`MAX_INFLUENCES`].
    pub max_in_file: usize,
}

impl Influences {
    pub fn vertex(&self, v: usize) -> impl Iterator<Item = (u16, f32)> + '_ {
        let r = v * MAX_INFLUENCES..(v + 1) * MAX_INFLUENCES;
        self.joints[r.clone()].iter().copied().zip(self.weights[r].iter().copied()).filter(|(_, w)| *w > 0.0)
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
    Spot {
        inner_cone: f32,
        outer_cone: f32,
    },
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

/// A glTF skin.
#[derive(Clone, Debug, PartialEq)]
pub struct Skin {
    pub name: Option<String>,
    /// Node indices of the joints.
    pub joints: Vec<usize>,
    /// One per joint (identity where the file gives none).
    pub inverse_bind: Vec<Mat4>,
    pub skeleton: Option<usize>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    Step,
    Linear,
    /// Values hold (in-tangent, value, out-tangent) per keyframe.
    CubicSpline,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnimatedPath {
    Translation,
    Rotation,
    Scale,
}

/// One keyframe track. `values` holds `components` floats per value (three values per
/// keyframe for cubic splines); `times` strictly increase.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    pub node: usize,
    pub path: AnimatedPath,
    pub interpolation: Interpolation,
    pub times: Vec<f32>,
    pub values: Vec<f32>,
}

/// A glTF animation clip.
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    pub name: Option<String>,
    pub channels: Vec<Channel>,
    /// Morph-target weight channels, which kiln does not animate, counted for `kiln info`.
    pub ignored_channels: usize,
    /// First and last keyframe time over all channels, in the file's own time units.
    pub start: f32,
    pub end: f32,
}

/// A mesh placed in the world.
#[derive(Clone, Copy, Debug)]
pub struct MeshInstance {
    pub node: usize,
    pub mesh: usize,
    pub world: Mat4,
    pub skin: Option<usize>,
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

    /// Adds a point light as a new root node at the end of the node list (so it is numbered
    /// after every light the file has). Returns its node.
    pub fn add_point_light(&mut self, name: &str, position: Vec3, color: Vec3, intensity: f32) -> usize {
        self.lights.push(LightDef {
            name: Some(name.into()),
            kind: LightKind::Point,
            color,
            intensity,
            range: None,
            attenuation: None,
            mode: LightMode::Dynamic,
        });
        let local = Mat4::from_translation(position);
        self.nodes.push(Node {
            name: Some(name.into()),
            local,
            trs: Trs { translation: position, ..Default::default() },
            world: local,
            light: Some(self.lights.len() - 1),
            in_scene: true,
            ..Default::default()
        });
        self.roots.push(self.nodes.len() - 1);
        self.nodes.len() - 1
    }

    /// Per node: is it dynamic (design guide: skinned, animated — itself or an ancestor — or
    /// marked so in its extras)? Everything else is static world geometry, baked.
    pub fn dynamic_nodes(&self) -> Vec<bool> {
        let mut dynamic: Vec<bool> = self.nodes.iter().map(|n| n.skin.is_some() || n.marked_dynamic).collect();
        for a in &self.animations {
            for c in &a.channels {
                dynamic[c.node] = true;
            }
        }
        // Down the hierarchy: a child of a moving node moves.
        let mut stack: Vec<(usize, bool)> = self.roots.iter().map(|&r| (r, false)).collect();
        while let Some((n, parent_dynamic)) = stack.pop() {
            dynamic[n] |= parent_dynamic;
            for &c in &self.nodes[n].children {
                stack.push((c, dynamic[n]));
            }
        }
        dynamic
    }

    /// Mesh instances of the shown scene, in node order.
    pub fn mesh_instances(&self) -> Vec<MeshInstance> {
        self.nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| n.in_scene)
            .filter_map(|(i, n)| n.mesh.map(|mesh| MeshInstance { node: i, mesh, world: n.world, skin: n.skin }))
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
        self.nodes.iter().enumerate().filter(|(_, n)| n.in_scene).filter_map(|(i, n)| n.camera.map(|c| (i, c))).collect()
    }

    /// World-space bounds of every mesh instance.
    pub fn bounds(&self) -> Aabb {
        self.mesh_instances().iter().fold(Aabb::EMPTY, |acc, inst| {
            self.meshes[inst.mesh].primitives.iter().fold(acc, |acc, p| acc.union(&p.bounds.transformed(&inst.world)))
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

/// Where an appended scene's items landed in the scene it was appended to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct AppendOffsets {
    pub nodes: usize,
    pub animations: usize,
    /// The node that holds the appended scene's roots (its placement).
    pub root: usize,
}

impl Scene {
    /// Appends `other` under a new root node with local transform `placement` (how
    /// `--add CHARACTER@X,Y,Z,YAW` places characters into a world). Every index of `other`
    /// is shifted; nothing of `self` moves.
    pub fn append(&mut self, mut other: Scene, placement: Mat4, name: &str) -> AppendOffsets {
        let (n0, m0, mat0, t0, i0, c0, l0, s0, a0) = (
            self.nodes.len(),
            self.meshes.len(),
            self.materials.len(),
            self.textures.len(),
            self.images.len(),
            self.cameras.len(),
            self.lights.len(),
            self.skins.len(),
            self.animations.len(),
        );
        let shift_ref = |r: &mut Option<TextureRef>| {
            if let Some(r) = r {
                r.texture += t0;
            }
        };
        for m in &mut other.materials {
            shift_ref(&mut m.base_color_texture);
            shift_ref(&mut m.emissive_texture);
            shift_ref(&mut m.normal_texture);
        }
        for t in &mut other.textures {
            t.image += i0;
        }
        for mesh in &mut other.meshes {
            for p in &mut mesh.primitives {
                p.material = p.material.map(|m| m + mat0);
            }
        }
        let root = n0 + other.nodes.len();
        for n in &mut other.nodes {
            n.children.iter_mut().for_each(|c| *c += n0);
            n.parent = Some(n.parent.map_or(root, |p| p + n0));
            n.mesh = n.mesh.map(|m| m + m0);
            n.camera = n.camera.map(|c| c + c0);
            n.light = n.light.map(|l| l + l0);
            n.skin = n.skin.map(|s| s + s0);
        }
        // Nodes outside the shown scene of `other` stay detached.
        let children: Vec<usize> = other.roots.iter().map(|r| r + n0).collect();
        for (i, n) in other.nodes.iter_mut().enumerate() {
            if n.parent == Some(root) && !children.contains(&(i + n0)) {
                n.parent = None;
            }
        }
        for s in &mut other.skins {
            s.joints.iter_mut().for_each(|j| *j += n0);
            s.skeleton = s.skeleton.map(|k| k + n0);
        }
        for a in &mut other.animations {
            a.channels.iter_mut().for_each(|c| c.node += n0);
        }
        self.nodes.append(&mut other.nodes);
        let (scale, rotation, translation) = placement.to_scale_rotation_translation();
        self.nodes.push(Node {
            name: Some(name.into()),
            local: placement,
            trs: Trs { translation, rotation, scale },
            world: placement,
            children,
            ..Default::default()
        });
        self.roots.push(root);
        self.meshes.append(&mut other.meshes);
        self.materials.append(&mut other.materials);
        self.textures.append(&mut other.textures);
        self.images.append(&mut other.images);
        self.cameras.append(&mut other.cameras);
        self.lights.append(&mut other.lights);
        self.skins.append(&mut other.skins);
        self.animations.append(&mut other.animations);
        self.warnings.append(&mut other.warnings);
        self.update_world_transforms();
        AppendOffsets { nodes: n0, animations: a0, root }
    }
}

/// Prebaked lighting carried by a baked file (`KILN_lightmaps`, see docs/FORMAT.md).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BakedLighting {
    /// RGBM range: a texel (r, g, b, m) in 0..1 decodes to E/pi = (r, g, b) * m * range.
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
}

#[derive(Clone, Debug, PartialEq)]
pub enum LayerKind {
    /// Indirect light of every light, plus the direct light of fully baked lights and of
    /// emissive surfaces: what static surfaces show before any light pass.
    Baked,
    /// One mixed light's direct light with static occlusion; `light` numbers it as
    /// `--light N` does.
    Light { light: usize },
}

#[derive(Clone, Debug, PartialEq)]
pub struct LightmapLayer {
    pub kind: LayerKind,
    /// One image (index into `Scene::images`, RGBM) per page.
    pub pages: Vec<usize>,
}

/// A lightmapped mesh instance: lightmap UV = TEXCOORD_1 * scale + offset, on `page`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightmappedInstance {
    pub node: usize,
    pub page: usize,
    /// (scale u, scale v, offset u, offset v).
    pub scale_offset: Vec4,
}

/// A top-down map of E/pi (distance and occlusion, no direction) at `height` above the floor
/// below each texel: the talk's world-space lightmap. `light: None` is the combined map.
#[derive(Clone, Debug, PartialEq)]
pub struct WorldMap {
    pub light: Option<usize>,
    /// RGBM image index.
    pub image: usize,
    /// World to map: (u, v) = (projection * (x, y, z, 1)).xy, in [0, 1] over the map.
    pub projection: Mat4,
    pub height: f32,
}
