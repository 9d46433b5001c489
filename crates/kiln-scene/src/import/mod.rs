//! glTF 2.0 import: validate, load buffers and images, decode meshes, resolve the hierarchy.
//!
//! The file-access rule: a buffer or image URI is either a `data:` URI or a relative path
//! that, percent-decoded, normalised and with symlinks resolved, names a regular file inside
//! the glTF file's folder. Absolute paths (`/…`, `file:///…`, `C:\…`, `\\server\…`) and other
//! schemes are refused; [`ImportOptions::allowed_dirs`] admits further folders.

mod accessor;
mod baked;
mod files;
mod images;
mod mesh;
mod objects;
mod skin;
mod validate;

use crate::{AlphaMode, ImportError, Material, Mesh, Node, Scene, TextureRef, Trs};
use glam::{Mat3, Mat4, Vec3, Vec4};
use std::path::{Path, PathBuf};

pub use validate::SUPPORTED_EXTENSIONS;
use validate::{check_container, check_required_extensions, describe_parse_error, validate, validate_json};

/// The largest coordinate magnitude kiln accepts, in positions and in the scene's world-space
/// bounds. kiln computes lengths and squared distances in `f32`, which overflow to infinity
/// near 1e19; nothing real (a planet in millimetres is 1e10) comes near this.
pub const MAX_COORDINATE: f32 = 1e15;

/// How [`load`] reads a file.
#[derive(Clone, Debug, Default)]
pub struct ImportOptions {
    /// Skip decoding images (for `kiln info`, which only counts them).
    pub skip_images: bool,
    /// Folders, besides the glTF file's own, that its external URIs (buffers, images) may
    /// name files in, relative or absolute (the CLI's `--allow-path DIR`). Without them kiln
    /// reads only files inside the glTF file's folder: a relative URI that climbs out of it
    /// (`../`, `%2e%2e/`, `sub/../../`, a symlink) and every absolute path is refused.
    pub allowed_dirs: Vec<PathBuf>,
}

/// Imports a .gltf or .glb file.
pub fn load(path: impl AsRef<Path>, options: &ImportOptions) -> Result<Scene, ImportError> {
    let path = path.as_ref();
    let bytes = read_file(path).map_err(|cause| ImportError::new(path, cause))?;
    load_from_bytes(&bytes, &folder_of(path), path, options)
}

/// The folder a file's relative URIs resolve against.
fn folder_of(path: &Path) -> PathBuf {
    path.parent().map(Path::to_path_buf).unwrap_or_default()
}

fn read_file(path: &Path) -> Result<Vec<u8>, String> {
    files::read_regular_file(path).map_err(|e| format!("cannot read the file: {e}"))
}

/// A glTF file as it is stored, checked as [`load`] checks it (container, schema and index
/// validation, buffers present and long enough) but not decoded: what a program that rewrites
/// the file (the baker's writer) starts from.
#[derive(Clone, Debug)]
pub struct RawGltf {
    /// The validated document as `gltf-json` types. Extensions `gltf-json` does not know are
    /// not in it: use `json` to keep them.
    pub root: gltf::json::Root,
    /// The same document as generic JSON, exactly as the file has it (every extension and
    /// extra).
    pub json: serde_json::Value,
    /// Every buffer's bytes, `byteLength` long (the GLB chunk's padding removed).
    pub buffers: Vec<Vec<u8>>,
    /// The folder relative URIs resolve against.
    pub base: PathBuf,
    /// Which files `read_uri` may read.
    access: files::Access,
}

impl RawGltf {
    /// Reads a data: URI or a file the glTF file names, with the importer's checks (the
    /// file-access rule of [`ImportOptions::allowed_dirs`], regular files only, size limit).
    pub fn read_uri(&self, uri: &str) -> Result<Vec<u8>, String> {
        self.access.read_uri(uri)
    }
}

/// Reads and checks a .gltf or .glb file without decoding it (see [`RawGltf`]), reading only
/// files inside its folder.
pub fn load_raw(path: impl AsRef<Path>) -> Result<RawGltf, ImportError> {
    load_raw_with(path, &ImportOptions::default())
}

/// [`load_raw`] with the file-access rule of `options` (`skip_images` does not matter: nothing
/// is decoded).
pub fn load_raw_with(path: impl AsRef<Path>, options: &ImportOptions) -> Result<RawGltf, ImportError> {
    let path = path.as_ref();
    let err = |cause: String| ImportError::new(path, cause);
    let bytes = read_file(path).map_err(err)?;
    check_container(&bytes).map_err(err)?;
    let gltf = gltf::Gltf::from_slice_without_validation(&bytes).map_err(|e| err(describe_parse_error(e)))?;
    check_required_extensions(&gltf.document).map_err(err)?;
    validate(&gltf.document).map_err(err)?;
    let json = raw_json(&bytes).map_err(err)?;
    validate_json(&json).map_err(err)?;
    let importer = Importer::new(&folder_of(path), &ImportOptions { skip_images: true, allowed_dirs: options.allowed_dirs.clone() });
    let buffers = importer.load_buffers(&gltf.document, gltf.blob.as_deref()).map_err(err)?;
    let base = importer.access.base().to_path_buf();
    Ok(RawGltf { root: gltf.document.into_json(), json, buffers, base, access: importer.access })
}

/// The file's JSON as generic JSON (the GLB JSON chunk, or the whole .gltf).
fn raw_json(bytes: &[u8]) -> Result<serde_json::Value, String> {
    let text: std::borrow::Cow<[u8]> = if bytes.starts_with(b"glTF") {
        gltf::binary::Glb::from_slice(bytes).map_err(|e| format!("not a valid GLB file ({e:?})"))?.json
    } else {
        std::borrow::Cow::Borrowed(bytes.strip_prefix("\u{feff}".as_bytes()).unwrap_or(bytes))
    };
    serde_json::from_slice(&text).map_err(|e| format!("invalid glTF JSON: {e}"))
}

/// Imports glTF or GLB bytes. `base` resolves relative URIs (and is the folder the file-access
/// rule keeps them in); `name` is used in errors.
pub fn load_from_bytes(bytes: &[u8], base: &Path, name: &Path, options: &ImportOptions) -> Result<Scene, ImportError> {
    Importer::new(base, options).run(bytes).map_err(|cause| ImportError::new(name, cause))
}

struct Importer {
    access: files::Access,
    skip_images: bool,
}

impl Importer {
    fn new(base: &Path, options: &ImportOptions) -> Self {
        Importer { access: files::Access::new(base, &options.allowed_dirs), skip_images: options.skip_images }
    }

    fn run(&self, bytes: &[u8]) -> Result<Scene, String> {
        check_container(bytes)?;
        let gltf = gltf::Gltf::from_slice_without_validation(bytes).map_err(describe_parse_error)?;
        let json = raw_json(bytes)?;
        let doc = &gltf.document;
        let mut scene = Scene {
            extensions_used: doc.extensions_used().map(String::from).collect(),
            extensions_required: doc.extensions_required().map(String::from).collect(),
            ..Default::default()
        };
        check_required_extensions(doc)?;
        for ext in scene.extensions_used.iter().filter(|e| !SUPPORTED_EXTENSIONS.contains(&e.as_str())) {
            // Optional extensions only add to what core glTF already describes; drawing the
            // core is correct, if less rich.
            scene.warnings.push(format!("ignoring the optional glTF extension {ext}"));
        }
        validate(doc)?;
        validate_json(&json)?;
        let buffers = self.load_buffers(doc, gltf.blob.as_deref())?;
        scene.images = if self.skip_images {
            doc.images().map(|i| crate::Image::solid(&format!("image {}", i.index()), [255; 4])).collect()
        } else {
            doc.images().map(|i| images::decode(&i, &buffers, &self.access)).collect::<Result<_, _>>()?
        };
        scene.textures = doc.textures().map(images::texture).collect();
        scene.materials = doc.materials().map(material).collect();
        scene.meshes = doc
            .meshes()
            .map(|m| {
                let mut primitives = Vec::new();
                for p in m.primitives() {
                    if let Some(prim) = mesh::primitive(&p, &buffers, &mut scene.warnings)
                        .map_err(|e| format!("mesh {} primitive {}: {e}", m.index(), p.index()))?
                    {
                        primitives.push(prim);
                    }
                }
                Ok(Mesh { name: m.name().map(String::from), primitives })
            })
            .collect::<Result<_, String>>()?;
        check_texture_coordinates(&scene)?;
        normal_map_tangents(&mut scene)?;
        scene.cameras = doc.cameras().map(objects::camera).collect::<Result<_, _>>()?;
        scene.lights = match doc.lights() {
            Some(lights) => lights.map(objects::light).collect::<Result<_, _>>()?,
            None => Vec::new(),
        };
        blender_emission_units(doc, &mut scene);
        scene.skins = doc.skins().map(|s| skin::skin(&s, &buffers)).collect::<Result<_, _>>()?;
        scene.animations = doc.animations().map(|a| skin::animation(&a, &buffers)).collect::<Result<_, _>>()?;
        scene.nodes = nodes(doc)?;
        skin::check_bindings(&scene)?;
        scene.roots = roots(doc, &scene.nodes)?;
        scene.update_world_transforms();
        check_world(&scene)?;
        if scene.extensions_used.iter().any(|e| e == baked::EXTENSION) {
            scene.baked = baked::read(&json, &scene, !self.skip_images)?;
        }
        Ok(scene)
    }

    fn load_buffers(&self, doc: &gltf::Document, blob: Option<&[u8]>) -> Result<Vec<Vec<u8>>, String> {
        doc.buffers()
            .map(|b| {
                let mut data = match b.source() {
                    gltf::buffer::Source::Bin => {
                        blob.ok_or_else(|| format!("buffer {} refers to the GLB binary chunk, which is missing", b.index()))?.to_vec()
                    }
                    gltf::buffer::Source::Uri(uri) => self.access.read_uri(uri).map_err(|e| format!("buffers[{}].uri {e}", b.index()))?,
                };
                if data.len() < b.length() {
                    return Err(format!(
                        "buffer {} declares {} bytes but holds only {} (truncated file?)",
                        b.index(),
                        b.length(),
                        data.len()
                    ));
                }
                // The GLB chunk's padding (or a longer file) is not part of the buffer: views must
                // fit in `byteLength`.
                data.truncate(b.length());
                Ok(data)
            })
            .collect()
    }
}

fn texture_ref(info: Option<gltf::texture::Info>) -> Option<TextureRef> {
    info.map(|i| {
        let t = i.texture_transform();
        TextureRef {
            texture: i.texture().index(),
            // KHR_texture_transform may override the TEXCOORD set.
            tex_coord: t.as_ref().and_then(|t| t.tex_coord()).unwrap_or(i.tex_coord()),
            transform: t.map(|t| texture_transform(t.offset(), t.rotation(), t.scale())),
        }
    })
}

/// The occlusion texture's reference (the gltf crate reads no KHR_texture_transform on it,
/// as on the normal texture).
fn occlusion_ref(o: &gltf::material::OcclusionTexture) -> TextureRef {
    TextureRef { texture: o.texture().index(), tex_coord: o.tex_coord(), transform: None }
}

/// Lumens per watt: Blender's glTF exporter, in its default (physical) lighting mode, writes
/// lights as watts times this (over 4 pi for point and spot lights) and emission strength as
/// it is, in Blender's watt-based units.
pub const BLENDER_LUMENS_PER_WATT: f32 = 683.0;

/// A light value above this in a file from Blender's exporter means its physical lighting
/// mode (a 0.15 W/m^2 sun or a 1.8 W lamp; the other modes write watts without the 683).
const BLENDER_PHOTOMETRIC_LIGHT: f32 = 100.0;

/// Files from Blender's exporter in its physical lighting mode carry lights in lux and
/// candela but emission in watt units: emission is brought to the lights' units (times 683),
/// as Blender itself shows the scene, with a warning.
/// Their spot lights get Blender's cone ([`crate::SpotFalloff::Blender`]) too, as Blender
/// shows them.
fn blender_emission_units(doc: &gltf::Document, scene: &mut Scene) {
    let from_blender = doc.as_json().asset.generator.as_deref().is_some_and(|g| g.starts_with("Khronos glTF Blender I/O"));
    if from_blender {
        for l in &mut scene.lights {
            l.spot_falloff = crate::SpotFalloff::Blender;
        }
    }
    let photometric = scene.lights.iter().any(|l| l.intensity * l.color.max_element() > BLENDER_PHOTOMETRIC_LIGHT);
    let emits = scene.materials.iter().any(|m| m.emissive.max_element() > 0.0);
    if from_blender && photometric && emits {
        for m in &mut scene.materials {
            m.emissive *= BLENDER_LUMENS_PER_WATT;
        }
        scene.warnings.push(format!(
            "emission times {BLENDER_LUMENS_PER_WATT}: Blender's exporter wrote the lights in lux and candela (watts times 683) but emission in watts"
        ));
    }
}

/// KHR_texture_transform: uv' = T(offset) * R(rotation) * S(scale) * uv, the spec's order.
pub fn texture_transform(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> Mat3 {
    let (s, c) = rotation.sin_cos();
    let t = Mat3::from_cols(Vec3::X, Vec3::Y, Vec3::new(offset[0], offset[1], 1.0));
    let r = Mat3::from_cols(Vec3::new(c, -s, 0.0), Vec3::new(s, c, 0.0), Vec3::Z);
    t * r * Mat3::from_diagonal(Vec3::new(scale[0], scale[1], 1.0))
}

fn material(m: gltf::Material) -> Material {
    let pbr = m.pbr_metallic_roughness();
    let strength = m.emissive_strength().unwrap_or(1.0);
    Material {
        name: m.name().map(String::from),
        base_color: Vec4::from_array(pbr.base_color_factor()),
        base_color_texture: texture_ref(pbr.base_color_texture()),
        emissive: Vec3::from_array(m.emissive_factor()) * strength,
        emissive_texture: texture_ref(m.emissive_texture()),
        normal_texture: m.normal_texture().map(|n| TextureRef { texture: n.texture().index(), tex_coord: n.tex_coord(), transform: None }),
        normal_scale: m.normal_texture().map_or(1.0, |n| n.scale()),
        metallic: pbr.metallic_factor(),
        roughness: pbr.roughness_factor(),
        metallic_roughness_texture: texture_ref(pbr.metallic_roughness_texture()),
        occlusion_texture: m.occlusion_texture().map(|o| occlusion_ref(&o)),
        occlusion_strength: m.occlusion_texture().map_or(1.0, |o| o.strength()),
        alpha_mode: match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Mask => AlphaMode::Mask(m.alpha_cutoff().unwrap_or(0.5)),
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        },
        double_sided: m.double_sided(),
    }
}

/// Normal-mapped primitives need tangents: a file's TANGENT must have w = ±1 (the
/// bitangent's sign); without one they get MikkTSpace tangents for the normal texture's UVs,
/// as glTF says. A primitive MikkTSpace finds no tangent space for is drawn without its normal
/// map, with a warning.
fn normal_map_tangents(scene: &mut Scene) -> Result<(), String> {
    let materials = &scene.materials;
    for (mi, mesh) in scene.meshes.iter_mut().enumerate() {
        for (pi, p) in mesh.primitives.iter_mut().enumerate() {
            if let Some(t) = &p.tangents {
                if let Some(k) = t.iter().position(|t| t.w != 1.0 && t.w != -1.0) {
                    return Err(format!("mesh {mi} primitive {pi}: TANGENT {k} has w = {}, not 1 or -1 (glTF 3.7.2.1)", t[k].w));
                }
                continue;
            }
            let Some(normal) = p.material.and_then(|m| materials.get(m)).and_then(|m| m.normal_texture) else { continue };
            if !crate::tangents::generate_tangents(p, normal.tex_coord) {
                scene.warnings.push(format!(
                    "mesh {mi} primitive {pi}: its UVs give its normal map no tangent space (MikkTSpace found none); drawn without the normal map"
                ));
            }
        }
    }
    Ok(())
}

/// A material's texture that reads a TEXCOORD set the primitive lacks would sample garbage.
fn check_texture_coordinates(scene: &Scene) -> Result<(), String> {
    for (mi, mesh) in scene.meshes.iter().enumerate() {
        for (pi, p) in mesh.primitives.iter().enumerate() {
            let m = scene.material_of(p);
            for t in [m.base_color_texture, m.emissive_texture, m.normal_texture, m.metallic_roughness_texture, m.occlusion_texture]
                .into_iter()
                .flatten()
            {
                if p.uv(t.tex_coord).is_none() {
                    return Err(format!(
                        "mesh {mi} primitive {pi}: its material samples TEXCOORD_{} which the primitive lacks",
                        t.tex_coord
                    ));
                }
            }
        }
    }
    Ok(())
}

fn nodes(doc: &gltf::Document) -> Result<Vec<Node>, String> {
    let mut nodes: Vec<Node> = doc
        .nodes()
        .map(|n| {
            let local = Mat4::from_cols_array_2d(&n.transform().matrix());
            if !local.is_finite() {
                return Err(format!("node {} has a transform that is not finite", n.index()));
            }
            let trs = match n.transform() {
                gltf::scene::Transform::Decomposed { translation, rotation, scale } => Trs {
                    translation: Vec3::from_array(translation),
                    rotation: glam::Quat::from_array(rotation).normalize(),
                    scale: Vec3::from_array(scale),
                },
                gltf::scene::Transform::Matrix { .. } => {
                    let (scale, rotation, translation) = local.to_scale_rotation_translation();
                    Trs { translation, rotation, scale }
                }
            };
            Ok(Node {
                name: n.name().map(String::from),
                local,
                trs,
                skin: n.skin().map(|s| s.index()),
                world: local,
                children: n.children().map(|c| c.index()).collect(),
                parent: None,
                mesh: n.mesh().map(|m| m.index()),
                camera: n.camera().map(|c| c.index()),
                light: n.light().map(|l| l.index()),
                in_scene: false,
                marked_dynamic: n
                    .extras()
                    .as_ref()
                    .and_then(|raw| serde_json::from_str::<serde_json::Value>(raw.get()).ok())
                    .and_then(|v| v.get("dynamic").and_then(|d| d.as_bool()))
                    .unwrap_or(false),
            })
        })
        .collect::<Result<_, _>>()?;
    for i in 0..nodes.len() {
        for c in nodes[i].children.clone() {
            if let Some(p) = nodes[c].parent {
                return Err(format!("node {c} is a child of both node {p} and node {i}; the hierarchy must be a tree"));
            }
            nodes[c].parent = Some(i);
        }
    }
    check_acyclic(&nodes)?;
    Ok(nodes)
}

/// With one parent per node, a cycle is a walk upwards that never reaches a root. Each walk
/// stops at the first node an earlier walk finished, so every node is walked once: linear in
/// the node count however deep the hierarchy (a quadratic check took minutes on a chain of
/// 100,000 nodes).
fn check_acyclic(nodes: &[Node]) -> Result<(), String> {
    #[derive(Clone, Copy, PartialEq)]
    enum State {
        Unseen,
        OnThisWalk,
        ReachesARoot,
    }
    let mut state = vec![State::Unseen; nodes.len()];
    let mut walk = Vec::new();
    for start in 0..nodes.len() {
        let mut at = Some(start);
        while let Some(i) = at {
            match state[i] {
                State::ReachesARoot => break,
                State::OnThisWalk => return Err(format!("nodes[{i}]: the node hierarchy has a cycle through node {i}")),
                State::Unseen => {
                    state[i] = State::OnThisWalk;
                    walk.push(i);
                    at = nodes[i].parent;
                }
            }
        }
        for i in walk.drain(..) {
            state[i] = State::ReachesARoot;
        }
    }
    Ok(())
}

/// World transforms that overflow (scales multiplied down a deep hierarchy) or geometry placed
/// beyond [`MAX_COORDINATE`] would turn into infinities in the renderer's framing and depth
/// math.
fn check_world(scene: &Scene) -> Result<(), String> {
    if let Some(i) = scene.nodes.iter().position(|n| n.in_scene && !n.world.is_finite()) {
        return Err(format!("nodes[{i}]: its world transform is not finite (the transforms of it and its ancestors overflow)"));
    }
    if let Some((i, n)) =
        scene.nodes.iter().enumerate().find(|(_, n)| n.in_scene && n.world.w_axis.truncate().abs().max_element() > MAX_COORDINATE)
    {
        return Err(format!(
            "nodes[{i}]: its world position {} is beyond {MAX_COORDINATE:e}, the largest coordinate kiln accepts",
            n.world.w_axis.truncate()
        ));
    }
    let b = scene.bounds();
    if !b.is_empty() {
        let reach = b.min.abs().max(b.max.abs()).max_element();
        if reach.is_nan() || reach > MAX_COORDINATE {
            return Err(format!(
                "the scene's world-space bounds reach {reach:e}, beyond {MAX_COORDINATE:e}, the largest coordinate kiln accepts \
                 (node transforms place geometry too far out)"
            ));
        }
    }
    Ok(())
}

fn roots(doc: &gltf::Document, nodes: &[Node]) -> Result<Vec<usize>, String> {
    let scene = doc.default_scene().or_else(|| doc.scenes().next());
    let roots: Vec<usize> = match scene {
        Some(s) => s.nodes().map(|n| n.index()).collect(),
        None => (0..nodes.len()).filter(|&i| nodes[i].parent.is_none()).collect(),
    };
    for &r in &roots {
        if let Some(p) = nodes[r].parent {
            return Err(format!("scene root node {r} is also a child of node {p}"));
        }
    }
    let mut sorted = roots.clone();
    sorted.sort_unstable();
    if sorted.windows(2).any(|w| w[0] == w[1]) {
        return Err("a scene lists the same root node twice".into());
    }
    Ok(roots)
}

#[cfg(test)]
mod tests;
