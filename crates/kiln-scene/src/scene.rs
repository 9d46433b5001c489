use crate::{Aabb, BakedLighting, LightMode, Projection};
use glam::{Mat4, Vec2, Vec3, Vec4};

/// A scene ready to draw: meshes made of triangle lists, materials, decoded images, and the
/// node hierarchy with every instance's world transform already resolved.
#[derive(Clone, Debug, Default)]
pub struct Scene {
    /// The meshes, indexed by `Node::mesh`.
    pub meshes: Vec<Mesh>,
    /// The materials, indexed by `Primitive::material`.
    pub materials: Vec<Material>,
    /// The textures, indexed by `TextureRef::texture`.
    pub textures: Vec<Texture>,
    /// The decoded images, indexed by `Texture::image` (and the baked lighting's pages).
    pub images: Vec<Image>,
    /// Every node of the file, in file order (shown or not: see `Node::in_scene`).
    pub nodes: Vec<Node>,
    /// Root nodes of the scene that is shown (glTF `scene`, else the first scene).
    pub roots: Vec<usize>,
    /// The file's cameras, indexed by `Node::camera`.
    pub cameras: Vec<CameraDef>,
    /// The file's `KHR_lights_punctual` lights, indexed by `Node::light`.
    pub lights: Vec<LightDef>,
    /// The skins, indexed by `Node::skin`.
    pub skins: Vec<Skin>,
    /// The animation clips.
    pub animations: Vec<Animation>,
    /// Present in files written by `kiln bake`.
    pub baked: Option<BakedLighting>,
    /// The file's `extensionsUsed`.
    pub extensions_used: Vec<String>,
    /// The file's `extensionsRequired` (all of them supported, or the import failed).
    pub extensions_required: Vec<String>,
    /// Things the importer repaired or ignored, one line each.
    pub warnings: Vec<String>,
    /// What the file asks for and kiln does not draw, one line per feature naming who uses it
    /// (also among `warnings`; `kiln info` lists them).
    pub not_drawn: Vec<String>,
}

/// One node of the hierarchy. `world` is filled in by [`Scene::update_world_transforms`].
#[derive(Clone, Debug, Default)]
pub struct Node {
    /// The node's name in the file, if any.
    pub name: Option<String>,
    /// The local transform. Animation writes `trs` and rebuilds this from it.
    pub local: Mat4,
    /// `local` decomposed (exact for glTF TRS nodes; matrix nodes are never animated).
    pub trs: Trs,
    /// The world transform: the parent's world times `local`.
    pub world: Mat4,
    /// Child node indices.
    pub children: Vec<usize>,
    /// The parent node, `None` for a root (or a node outside every scene).
    pub parent: Option<usize>,
    /// The mesh drawn at this node.
    pub mesh: Option<usize>,
    /// The skin its mesh is bound to.
    pub skin: Option<usize>,
    /// The camera placed at this node.
    pub camera: Option<usize>,
    /// The light placed at this node.
    pub light: Option<usize>,
    /// True when reachable from `Scene::roots`.
    pub in_scene: bool,
    /// Marked dynamic in its extras (`{"dynamic": true}`), even if nothing animates it.
    pub marked_dynamic: bool,
    /// Marked as a light probe's place in its extras (`{"kiln_probe": true}`): `kiln bake
    /// --probe-spacing` adds a probe at its world position.
    pub marked_probe: bool,
    /// Marked as a reflection probe's place in its extras (`{"kiln_reflection_probe": true}`):
    /// `kiln bake` captures a reflection probe at its world position.
    pub marked_reflection_probe: bool,
    /// Its mesh's morph-target weights where the node gives its own (glTF `node.weights`, or
    /// a weights channel's pose); `None` takes `Mesh::weights`.
    pub weights: Option<Vec<f32>>,
}

/// Translation, rotation, scale: a node's local transform as glTF animates it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Trs {
    /// Translation.
    pub translation: Vec3,
    /// Rotation, a unit quaternion.
    pub rotation: glam::Quat,
    /// Scale, per axis.
    pub scale: Vec3,
}

impl Default for Trs {
    fn default() -> Self {
        Self { translation: Vec3::ZERO, rotation: glam::Quat::IDENTITY, scale: Vec3::ONE }
    }
}

impl Trs {
    /// The local transform matrix: translation * rotation * scale.
    pub fn matrix(&self) -> Mat4 {
        Mat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

#[derive(Clone, Debug, Default)]
/// A glTF mesh: the primitives drawn together at every node that names it.
pub struct Mesh {
    /// The mesh's name in the file, if any.
    pub name: Option<String>,
    /// Its triangle lists (points and lines are dropped on import).
    pub primitives: Vec<Primitive>,
    /// The default weight of each morph target (glTF `mesh.weights`, zeros where the file
    /// gives none); every primitive has this many targets.
    pub weights: Vec<f32>,
}

/// A triangle list. Every attribute array has one entry per vertex.
#[derive(Clone, Debug, Default)]
pub struct Primitive {
    /// Vertex positions, in mesh space.
    pub positions: Vec<Vec3>,
    /// Always present: generated flat when the file has none, as glTF asks.
    pub normals: Vec<Vec3>,
    /// Tangents (xyz, and the bitangent sign in w), if the file has them.
    pub tangents: Option<Vec<Vec4>>,
    /// TEXCOORD_0, if present.
    pub uv0: Option<Vec<Vec2>>,
    /// TEXCOORD_1 (the lightmap UVs of a baked file), if present.
    pub uv1: Option<Vec<Vec2>>,
    /// COLOR_0 as RGBA (alpha 1 where the file gives RGB), if present.
    pub colors: Option<Vec<Vec4>>,
    /// Skinning influences, if the primitive is skinned.
    pub influences: Option<Influences>,
    /// Morph targets (glTF `targets`), one per entry of `Mesh::weights`.
    pub targets: Vec<crate::MorphTarget>,
    /// Three per triangle, counter-clockwise front faces.
    pub indices: Vec<u32>,
    /// Index into `Scene::materials`; `None` uses the glTF default material.
    pub material: Option<usize>,
    /// Bounds of `positions`, in mesh space.
    pub bounds: Aabb,
}

impl Primitive {
    /// Rebuilds every vertex attribute from `source`: new vertex `k` is old vertex
    /// `source[k]`. Indices are left to the caller.
    pub fn gather_vertices(&mut self, source: &[u32]) {
        fn gather<T: Copy>(v: &[T], source: &[u32]) -> Vec<T> {
            source.iter().map(|&i| v[i as usize]).collect()
        }
        // Normals may be missing yet (flat normals are made after gathering).
        if self.normals.len() == self.positions.len() {
            self.normals = gather(&self.normals, source);
        }
        self.positions = gather(&self.positions, source);
        self.tangents = self.tangents.as_ref().map(|v| gather(v, source));
        self.uv0 = self.uv0.as_ref().map(|v| gather(v, source));
        self.uv1 = self.uv1.as_ref().map(|v| gather(v, source));
        self.colors = self.colors.as_ref().map(|v| gather(v, source));
        for t in &mut self.targets {
            t.positions = gather(&t.positions, source);
            t.normals = t.normals.as_ref().map(|v| gather(v, source));
            t.tangents = t.tangents.as_ref().map(|v| gather(v, source));
        }
        self.influences = self.influences.as_ref().map(|inf| {
            let m = crate::MAX_INFLUENCES;
            let mut out = crate::Influences { max_used: inf.max_used, max_in_file: inf.max_in_file, ..Default::default() };
            for &i in source {
                let r = i as usize * m..(i as usize + 1) * m;
                out.joints.extend_from_slice(&inf.joints[r.clone()]);
                out.weights.extend_from_slice(&inf.weights[r]);
            }
            out
        });
    }

    /// How many triangles `indices` holds.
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
    /// Weights, one per joint slot; the used slots of a vertex sum to 1.
    pub weights: Vec<f32>,
    /// The largest number of non-zero weights any vertex has (1..=8).
    pub max_used: usize,
    /// How many influences the file gave at most, before reduction to [`MAX_INFLUENCES`].
    pub max_in_file: usize,
}

impl Influences {
    /// The (joint, weight) pairs with non-zero weight of vertex `v`.
    pub fn vertex(&self, v: usize) -> impl Iterator<Item = (u16, f32)> + '_ {
        let r = v * MAX_INFLUENCES..(v + 1) * MAX_INFLUENCES;
        self.joints[r.clone()].iter().copied().zip(self.weights[r].iter().copied()).filter(|(_, w)| *w > 0.0)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
/// How a material's alpha is used.
pub enum AlphaMode {
    /// Alpha is ignored: fully opaque.
    Opaque,
    /// Alpha test: fragments with alpha below the cutoff are discarded.
    Mask(f32),
    /// Alpha blending, drawn after the opaque geometry.
    Blend,
}

#[derive(Clone, Copy, Debug, PartialEq)]
/// A material's use of a texture.
pub struct TextureRef {
    /// Index into `Scene::textures`.
    pub texture: usize,
    /// Which TEXCOORD_n set it reads.
    pub tex_coord: u32,
    /// `KHR_texture_transform` as a matrix applied to (u, v, 1), if the file gives one.
    pub transform: Option<glam::Mat3>,
}

#[derive(Clone, Debug, PartialEq)]
/// A glTF metallic-roughness material, reduced to what kiln draws.
pub struct Material {
    /// The material's name in the file, if any.
    pub name: Option<String>,
    /// Linear RGBA.
    pub base_color: Vec4,
    /// The base colour texture (sRGB), multiplied by `base_color`.
    pub base_color_texture: Option<TextureRef>,
    /// Linear RGB, already multiplied by `KHR_materials_emissive_strength` (and by 683 in files
    /// from Blender's exporter in its physical lighting mode: see
    /// [`crate::import::BLENDER_LUMENS_PER_WATT`]).
    pub emissive: Vec3,
    /// The emissive texture (sRGB), multiplied by `emissive`.
    pub emissive_texture: Option<TextureRef>,
    /// The tangent-space normal map (linear; xy scaled by `normal_scale`).
    pub normal_texture: Option<TextureRef>,
    /// `normalTexture.scale`: how strongly the map tilts the normal.
    pub normal_scale: f32,
    /// Cycles' bump shadowing term on the normal-mapped diffuse light (files that follow
    /// Blender's conventions: [`crate::import::Units`]; docs/DESIGN.md, Surfaces).
    pub bump_shadowing: bool,
    /// `metallicFactor`: 0 dielectric, 1 metal (glTF's default is 1).
    pub metallic: f32,
    /// `roughnessFactor`: 0 mirror-smooth, 1 fully rough (glTF's default is 1).
    pub roughness: f32,
    /// `metallicRoughnessTexture` (linear): B multiplies `metallic`, G `roughness`.
    pub metallic_roughness_texture: Option<TextureRef>,
    /// `occlusionTexture` (linear): R is the light that reaches the point from around it.
    pub occlusion_texture: Option<TextureRef>,
    /// `occlusionTexture.strength`: occlusion = 1 + strength * (R - 1).
    pub occlusion_strength: f32,
    /// How alpha is used.
    pub alpha_mode: AlphaMode,
    /// Whether back faces are drawn (and lit from their side).
    pub double_sided: bool,
    /// KHR_materials_unlit: drawn as its base colour alone, no light on it (nor baked for it).
    pub unlit: bool,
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
            normal_scale: 1.0,
            bump_shadowing: false,
            metallic: 1.0,
            roughness: 1.0,
            metallic_roughness_texture: None,
            occlusion_texture: None,
            occlusion_strength: 1.0,
            alpha_mode: AlphaMode::Opaque,
            double_sided: false,
            unlit: false,
        }
    }
}

/// Texture wrap modes, as glTF (and GL) define them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wrap {
    /// The texture repeats.
    Repeat,
    /// The texture repeats, mirrored every other time.
    MirroredRepeat,
    /// Coordinates outside 0..1 read the edge texel.
    ClampToEdge,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
/// Texture filtering.
pub enum Filter {
    /// The nearest texel.
    Nearest,
    /// Bilinear between the four nearest texels.
    Linear,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
/// How a texture is sampled.
pub struct Sampler {
    /// Magnification filter.
    pub mag: Filter,
    /// Minification filter within a mip level.
    pub min: Filter,
    /// `Some(filter)` when the minification filter reads mipmaps (filter between levels).
    pub mipmap: Option<Filter>,
    /// Wrap mode along u.
    pub wrap_s: Wrap,
    /// Wrap mode along v.
    pub wrap_t: Wrap,
}

impl Default for Sampler {
    /// What kiln uses where glTF leaves the choice to the implementation: trilinear, repeat.
    fn default() -> Self {
        Self { mag: Filter::Linear, min: Filter::Linear, mipmap: Some(Filter::Linear), wrap_s: Wrap::Repeat, wrap_t: Wrap::Repeat }
    }
}

#[derive(Clone, Debug, PartialEq)]
/// A glTF texture: an image and how it is sampled.
pub struct Texture {
    /// Index into `Scene::images`.
    pub image: usize,
    /// How it is sampled.
    pub sampler: Sampler,
}

/// A decoded image: RGBA8, row 0 at the top, colour values as stored in the file (sRGB for
/// base colour and emissive, linear for data textures).
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// The image's name in the file, or `image N`.
    pub name: String,
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` RGBA8 pixels, row by row from the top.
    pub rgba8: Vec<u8>,
}

impl Image {
    /// A 1x1 image of one colour.
    pub fn solid(name: &str, rgba: [u8; 4]) -> Self {
        Self { name: name.into(), width: 1, height: 1, rgba8: rgba.to_vec() }
    }

    /// The RGBA8 pixel at column `x`, row `y` (row 0 at the top). Panics outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = ((y * self.width + x) * 4) as usize;
        [self.rgba8[i], self.rgba8[i + 1], self.rgba8[i + 2], self.rgba8[i + 3]]
    }
}

#[derive(Clone, Debug, PartialEq)]
/// A glTF camera: how it projects (its node places it).
pub struct CameraDef {
    /// The camera's name in the file, if any.
    pub name: Option<String>,
    /// Its projection (the aspect ratio is the image's at render time).
    pub projection: Projection,
}

#[derive(Clone, Copy, Debug, PartialEq)]
/// What kind of punctual light a light is.
pub enum LightKind {
    /// Shines along its node's -Z everywhere, without falloff.
    Directional,
    /// Shines from its node's origin in every direction.
    Point,
    /// Cone angles in radians.
    Spot {
        /// Angle from the axis where the falloff starts.
        inner_cone: f32,
        /// Angle from the axis where the light ends.
        outer_cone: f32,
    },
}

#[derive(Clone, Debug, PartialEq)]
/// A `KHR_lights_punctual` light (its node places and aims it).
pub struct LightDef {
    /// The light's name in the file, if any.
    pub name: Option<String>,
    /// Directional, point or spot.
    pub kind: LightKind,
    /// Linear RGB.
    pub color: Vec3,
    /// Radiometric: the file's value taken without the 683 lm/W factor. A point or spot light
    /// gives irradiance `E = I cos θ / d²` (times the range window, or `1 / (kc + kl d + kq
    /// d²)` with `attenuation`), a directional one `E = I cos θ`.
    pub intensity: f32,
    /// Distance beyond which the light has no effect, if the file gives one (positive).
    pub range: Option<f32>,
    /// OpenGL constant, linear, quadratic attenuation from the light's extras, if given.
    pub attenuation: Option<[f32; 3]>,
    /// Whether it is baked, mixed or dynamic.
    pub mode: LightMode,
    /// How a spot light's cone falls off (ignored for other kinds).
    pub spot_falloff: SpotFalloff,
}

/// How a spot light's light falls off across its cone.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum SpotFalloff {
    /// glTF's: a smooth step of the cosine to the axis from the outer cone (0) to the inner
    /// cone (1).
    #[default]
    Gltf,
    /// Blender's, for files from Blender's exporter (which writes `outer = size / 2` and
    /// `inner = outer (1 - blend)`): Cycles multiplies the light by the cosine to the axis and
    /// by a smooth step from the outer cone over the last `blend (1 - cos outer)` of the
    /// cosine, with `blend = 1 - inner / outer`. Measured with Blender 3.4's Cycles
    /// (`tools/blender/spot_falloff.py`).
    Blender,
}

/// A glTF skin.
#[derive(Clone, Debug, PartialEq)]
pub struct Skin {
    /// The skin's name in the file, if any.
    pub name: Option<String>,
    /// Node indices of the joints.
    pub joints: Vec<usize>,
    /// One per joint (identity where the file gives none).
    pub inverse_bind: Vec<Mat4>,
    /// The node the file names as the skeleton's root, if any.
    pub skeleton: Option<usize>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
/// How an animation sampler interpolates between keyframes.
pub enum Interpolation {
    /// Holds each keyframe's value until the next.
    Step,
    /// Linear (spherical linear for rotations).
    Linear,
    /// Values hold (in-tangent, value, out-tangent) per keyframe.
    CubicSpline,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
/// Which part of a node's transform a channel animates.
pub enum AnimatedPath {
    /// `Trs::translation`.
    Translation,
    /// `Trs::rotation`.
    Rotation,
    /// `Trs::scale`.
    Scale,
    /// `Node::weights`: one float per morph target of the node's mesh.
    Weights,
}

/// One keyframe track. `values` holds [`Channel::components`] floats per value (three values
/// per keyframe for cubic splines); `times` strictly increase.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// The node it animates.
    pub node: usize,
    /// What it animates.
    pub path: AnimatedPath,
    /// How it interpolates.
    pub interpolation: Interpolation,
    /// Keyframe times, in the file's own time units.
    pub times: Vec<f32>,
    /// Keyframe values (3 or 4 floats each, or one per morph target for weights; three values
    /// per keyframe for cubic splines).
    pub values: Vec<f32>,
}

impl Channel {
    /// Floats per value: 4 for rotations, 3 for translations and scales, the mesh's morph
    /// target count for weights.
    pub fn components(&self) -> usize {
        match self.path {
            AnimatedPath::Rotation => 4,
            AnimatedPath::Translation | AnimatedPath::Scale => 3,
            AnimatedPath::Weights => {
                let per_key = if self.interpolation == Interpolation::CubicSpline { 3 } else { 1 };
                self.values.len() / (self.times.len() * per_key).max(1)
            }
        }
    }
}

/// A glTF animation clip.
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    /// The clip's name in the file, if any.
    pub name: Option<String>,
    /// Its translation, rotation, scale and morph-weight tracks.
    pub channels: Vec<Channel>,
    /// First and last keyframe time over all channels, in the file's own time units.
    pub start: f32,
    /// See `start`.
    pub end: f32,
}

/// A mesh placed in the world.
#[derive(Clone, Copy, Debug)]
pub struct MeshInstance {
    /// The node that places it.
    pub node: usize,
    /// Index into `Scene::meshes`.
    pub mesh: usize,
    /// The node's world transform.
    pub world: Mat4,
    /// The skin that deforms it, if any.
    pub skin: Option<usize>,
}

/// A light placed in the world, numbered as `--light N` counts them.
#[derive(Clone, Copy, Debug)]
pub struct LightInstance {
    /// The node that places it.
    pub node: usize,
    /// Index into `Scene::lights`.
    pub light: usize,
    /// World-space position (its node's origin).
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
            spot_falloff: SpotFalloff::Gltf,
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

    /// Per node: is it dynamic (skinned, animated — itself or an ancestor — or marked so in
    /// its extras)? Those move, so their light cannot be precomputed; everything else is
    /// static world geometry, baked.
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

    /// Triangles in every mesh (counted once per mesh, not per instance).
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
