//! glTF 2.0 import: validate, load buffers and images, decode meshes, resolve the hierarchy.
//!
//! The file-access rule: a buffer or image URI is either a `data:` URI or a relative path
//! that, percent-decoded, normalised and with symlinks resolved, names a regular file inside
//! the glTF file's folder. Absolute paths (`/…`, `file:///…`, `C:\…`, `\\server\…`) and other
//! schemes are refused; [`ImportOptions::allowed_dirs`] admits further folders.

mod accessor;
mod baked;
mod blender;
mod compat;
mod files;
mod images;
mod mesh;
mod meshopt;
mod morph;
mod objects;
mod probes;
mod reflections;
pub use reflections::MAX_SIZE as MAX_REFLECTION_SIZE;
mod skin;
mod unsupported;
mod validate;

use crate::{AlphaMode, ImportError, Material, Mesh, Node, Scene, TextureRef, Trs};
use glam::{Mat3, Mat4, Vec3, Vec4};
use std::path::{Path, PathBuf};

pub use blender::{Units, BLENDER_LUMENS_PER_WATT};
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
    /// Whose light units the file follows (the CLI's `--units`): Blender's exporter's, glTF's,
    /// or, by default, whichever the file shows ([`Units::Auto`]).
    pub units: Units,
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
    /// extra), but for EXT_meshopt_compression: its views are decoded into `buffers` and the
    /// extension removed.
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
    let Parsed { document, blob, .. } = parse(&bytes).map_err(err)?;
    // The writer keeps the file as it is: its JSON before `compat` rewrote it for gltf-json
    // (a WebP texture keeps its fallback `source`), only the compressed views decoded.
    let mut json = raw_json(&bytes).map_err(err)?;
    check_required_extensions(&document).map_err(err)?;
    validate(&document).map_err(err)?;
    validate_json(&json).map_err(err)?;
    let importer = Importer::new(
        &folder_of(path),
        &ImportOptions { skip_images: true, allowed_dirs: options.allowed_dirs.clone(), units: options.units },
    );
    let buffers = importer.load_buffers(&document, &mut json, blob.as_deref()).map_err(err)?;
    let base = importer.access.base().to_path_buf();
    let mut root = document.into_json();
    // The views are decoded: what the document says of them now is what they hold.
    let plain = |list: &mut Vec<String>| list.retain(|e| !meshopt::EXTENSIONS.contains(&e.as_str()));
    plain(&mut root.extensions_used);
    plain(&mut root.extensions_required);
    Ok(RawGltf { root, json, buffers, base, access: importer.access })
}

/// A document as the `gltf` crate holds it, the same as generic JSON, and the GLB binary chunk.
struct Parsed {
    document: gltf::Document,
    json: serde_json::Value,
    blob: Option<Vec<u8>>,
}

/// Parses a .gltf or .glb file's bytes: the container checked, glTF 1.0 named, and what
/// gltf-json cannot hold rewritten first (see `compat`).
fn parse(bytes: &[u8]) -> Result<Parsed, String> {
    check_container(bytes)?;
    let parsed = gltf::Gltf::from_slice_without_validation(bytes);
    let mut json = match raw_json(bytes) {
        Ok(json) => json,
        Err(e) => return Err(parsed.err().map(describe_parse_error).unwrap_or(e)),
    };
    compat::check_generation(&json)?;
    let changed = compat::normalize(&mut json)?;
    let gltf = match parsed {
        Ok(gltf) if !changed => gltf,
        Err(e) if !changed => return Err(describe_parse_error(e)),
        _ => {
            let text = serde_json::to_vec(&json).map_err(|e| format!("invalid glTF JSON: {e}"))?;
            let root = gltf::json::deserialize::from_slice(&text).map_err(|e| describe_parse_error(gltf::Error::Deserialize(e)))?;
            let blob = if bytes.starts_with(b"glTF") {
                gltf::binary::Glb::from_slice(bytes).map_err(describe_parse_error)?.bin.map(|b| b.into_owned())
            } else {
                None
            };
            gltf::Gltf { document: gltf::Document::from_json_without_validation(root), blob }
        }
    };
    Ok(Parsed { document: gltf.document, json, blob: gltf.blob })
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
    units: Units,
}

impl Importer {
    fn new(base: &Path, options: &ImportOptions) -> Self {
        Importer { access: files::Access::new(base, &options.allowed_dirs), skip_images: options.skip_images, units: options.units }
    }

    fn run(&self, bytes: &[u8]) -> Result<Scene, String> {
        let Parsed { document, mut json, blob } = parse(bytes)?;
        let doc = &document;
        let mut scene = Scene {
            extensions_used: doc.extensions_used().map(String::from).collect(),
            extensions_required: doc.extensions_required().map(String::from).collect(),
            ..Default::default()
        };
        check_required_extensions(doc)?;
        // `kiln bake --lightmap-format both` writes the draft EXT_lightmap beside KILN_lightmaps:
        // a second encoding of the light kiln reads from its own extension, so no news.
        let kiln_baked = scene.extensions_used.iter().any(|e| e == baked::EXTENSION);
        let own = |e: &str| kiln_baked && e == "EXT_lightmap";
        let (not_drawn, covered) = unsupported::not_drawn(&json);
        for ext in scene.extensions_used.iter().filter(|e| !SUPPORTED_EXTENSIONS.contains(&e.as_str()) && !covered.contains(e) && !own(e)) {
            // Optional extensions only add to what core glTF already describes; drawing the
            // core is correct, if less rich.
            scene.warnings.push(format!("ignoring the optional glTF extension {ext}"));
        }
        scene.warnings.extend(not_drawn.iter().cloned());
        scene.not_drawn = not_drawn;
        validate(doc)?;
        validate_json(&json)?;
        unsupported::check_high_tex_coords(&json)?;
        let buffers = self.load_buffers(doc, &mut json, blob.as_deref())?;
        scene.images = if self.skip_images {
            doc.images().map(|i| crate::Image::solid(&format!("image {}", i.index()), [255; 4])).collect()
        } else {
            doc.images().map(|i| images::decode(&i, &buffers, &self.access)).collect::<Result<_, _>>()?
        };
        scene.textures = doc.textures().map(images::texture).collect();
        scene.materials = doc.materials().map(|m| material(m, &json)).collect::<Result<_, _>>()?;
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
                let weights = morph::mesh_weights(&m)?;
                Ok(Mesh { name: m.name().map(String::from), primitives, weights })
            })
            .collect::<Result<_, String>>()?;
        check_texture_coordinates(&scene)?;
        normal_map_tangents(&mut scene)?;
        scene.cameras = doc.cameras().map(objects::camera).collect::<Result<_, _>>()?;
        scene.lights = match doc.lights() {
            Some(lights) => lights.map(objects::light).collect::<Result<_, _>>()?,
            None => Vec::new(),
        };
        blender::units(&json, self.units, &mut scene);
        scene.skins = doc.skins().map(|s| skin::skin(&s, &buffers)).collect::<Result<_, _>>()?;
        scene.animations = doc.animations().map(|a| skin::animation(&a, &buffers)).collect::<Result<_, _>>()?;
        scene.nodes = nodes(doc)?;
        skin::check_bindings(&scene)?;
        scene.roots = roots(doc, &scene.nodes)?;
        scene.update_world_transforms();
        check_world(&scene)?;
        let conflicts = crate::static_morph_conflicts(&scene);
        scene.warnings.extend(conflicts);
        if scene.extensions_used.iter().any(|e| e == baked::EXTENSION) {
            scene.baked = baked::read(&json, &scene, !self.skip_images)?;
        }
        if let Some(field) = probes::read(&json)? {
            let baked = scene
                .baked
                .as_mut()
                .ok_or_else(|| format!("{} needs the file's {} (bake it with kiln bake)", probes::EXTENSION, baked::EXTENSION))?;
            baked.probes = Some(std::sync::Arc::new(field));
        }
        let reflection_probes = reflections::read(&json, &scene, !self.skip_images)?;
        if !reflection_probes.is_empty() {
            let baked = scene
                .baked
                .as_mut()
                .ok_or_else(|| format!("{} needs the file's {} (bake it with kiln bake)", reflections::EXTENSION, baked::EXTENSION))?;
            baked.reflection_probes = reflection_probes;
        }
        Ok(scene)
    }

    /// Every buffer's bytes, compressed views decoded (EXT_meshopt_compression, removed from
    /// `json` then).
    fn load_buffers(&self, doc: &gltf::Document, json: &mut serde_json::Value, blob: Option<&[u8]>) -> Result<Vec<Vec<u8>>, String> {
        let mut buffers = doc
            .buffers()
            .map(|b| {
                if meshopt::is_fallback(json, b.index()) && matches!(b.source(), gltf::buffer::Source::Bin) {
                    // No bytes of its own: the decoded views are written into it.
                    return Ok(Vec::new());
                }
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
            .collect::<Result<Vec<_>, String>>()?;
        if meshopt::used(json) {
            meshopt::decode(json, &mut buffers)?;
        }
        Ok(buffers)
    }
}

/// A material's texture, or `None` where it reads TEXCOORD_2 or up, which kiln's primitives
/// do not carry (`unsupported` says so once per file).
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
    .filter(|t| t.tex_coord < 2)
}

/// The normal or occlusion texture's reference: the gltf crate reads no KHR_texture_transform
/// on those two, so it is read from the extension's JSON (`at` names the slot in errors).
fn raw_texture_ref(texture: usize, tex_coord: u32, info: &serde_json::Value, at: &str) -> Result<TextureRef, String> {
    let Some(t) = info.pointer("/extensions/KHR_texture_transform") else { return Ok(TextureRef { texture, tex_coord, transform: None }) };
    // The same type (and defaults) the gltf crate reads the other textures' transforms into.
    let t: gltf::json::extensions::texture::TextureTransform =
        serde_json::from_value(t.clone()).map_err(|e| format!("{at}.extensions.KHR_texture_transform: {e}"))?;
    Ok(TextureRef {
        texture,
        tex_coord: t.tex_coord.unwrap_or(tex_coord),
        transform: Some(texture_transform(t.offset.0, t.rotation.0, t.scale.0)),
    })
}

/// KHR_texture_transform: uv' = T(offset) * R(rotation) * S(scale) * uv, the spec's order.
pub fn texture_transform(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> Mat3 {
    let (s, c) = rotation.sin_cos();
    let t = Mat3::from_cols(Vec3::X, Vec3::Y, Vec3::new(offset[0], offset[1], 1.0));
    let r = Mat3::from_cols(Vec3::new(c, -s, 0.0), Vec3::new(s, c, 0.0), Vec3::Z);
    t * r * Mat3::from_diagonal(Vec3::new(scale[0], scale[1], 1.0))
}

fn material(m: gltf::Material, json: &serde_json::Value) -> Result<Material, String> {
    let pbr = m.pbr_metallic_roughness();
    let strength = m.emissive_strength().unwrap_or(1.0);
    let i = m.index().unwrap_or(0);
    let slot = |name: &str| &json["materials"][i][name];
    let at = |name: &str| format!("materials[{i}].{name}");
    let normal_texture = m
        .normal_texture()
        .map(|n| raw_texture_ref(n.texture().index(), n.tex_coord(), slot("normalTexture"), &at("normalTexture")))
        .transpose()?;
    let occlusion_texture = m
        .occlusion_texture()
        .map(|o| raw_texture_ref(o.texture().index(), o.tex_coord(), slot("occlusionTexture"), &at("occlusionTexture")))
        .transpose()?;
    Ok(Material {
        name: m.name().map(String::from),
        base_color: Vec4::from_array(pbr.base_color_factor()),
        base_color_texture: texture_ref(pbr.base_color_texture()),
        emissive: Vec3::from_array(m.emissive_factor()) * strength,
        emissive_texture: texture_ref(m.emissive_texture()),
        normal_texture: normal_texture.filter(|t| t.tex_coord < 2),
        normal_scale: m.normal_texture().map_or(1.0, |n| n.scale()),
        bump_shadowing: false,
        metallic: pbr.metallic_factor(),
        roughness: pbr.roughness_factor(),
        metallic_roughness_texture: texture_ref(pbr.metallic_roughness_texture()),
        occlusion_texture: occlusion_texture.filter(|t| t.tex_coord < 2),
        occlusion_strength: m.occlusion_texture().map_or(1.0, |o| o.strength()),
        alpha_mode: match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Mask => AlphaMode::Mask(m.alpha_cutoff().unwrap_or(0.5)),
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        },
        double_sided: m.double_sided(),
        unlit: m.unlit(),
    })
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
                marked_dynamic: extra_flag(&n, "dynamic"),
                marked_probe: extra_flag(&n, "kiln_probe"),
                marked_reflection_probe: extra_flag(&n, "kiln_reflection_probe"),
                weights: morph::node_weights(&n)?,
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

/// A yes/no extra: `true`/`false`, or 1/0 as Blender 3's exporter writes a boolean custom
/// property (Blender keeps them as integers).
fn flag(v: &serde_json::Value) -> Option<bool> {
    v.as_bool().or_else(|| match v.as_i64() {
        Some(0) => Some(false),
        Some(1) => Some(true),
        _ => None,
    })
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

/// Whether a node's extras hold `key: true`.
fn extra_flag(n: &gltf::Node, key: &str) -> bool {
    n.extras()
        .as_ref()
        .and_then(|raw| serde_json::from_str::<serde_json::Value>(raw.get()).ok())
        .and_then(|v| v.get(key).and_then(flag))
        .unwrap_or(false)
}
