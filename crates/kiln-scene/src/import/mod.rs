//! glTF 2.0 import: validate, load buffers and images, decode meshes, resolve the hierarchy.

mod accessor;
mod baked;
mod images;
mod mesh;
mod skin;

use crate::{AlphaMode, CameraDef, ImportError, LightDef, LightKind, LightMode, Material, Mesh, Node, Projection, Scene, TextureRef, Trs};
use base64::Engine;
use glam::{Mat3, Mat4, Vec3, Vec4};
use std::path::{Path, PathBuf};

/// Extensions kiln implements. A file that requires any other is refused.
pub const SUPPORTED_EXTENSIONS: &[&str] =
    &["KHR_lights_punctual", "KHR_materials_emissive_strength", "KHR_mesh_quantization", "KHR_texture_transform", "KILN_lightmaps"];

/// Refuse files larger than this before reading them: no real level comes near it, and a
/// hostile file should not make kiln read gigabytes.
const MAX_FILE_BYTES: u64 = 2 << 30;

#[derive(Clone, Debug, Default)]
pub struct ImportOptions {
    /// Skip decoding images (for `kiln info`, which only counts them).
    pub skip_images: bool,
}

/// Imports a .gltf or .glb file.
pub fn load(path: impl AsRef<Path>, options: &ImportOptions) -> Result<Scene, ImportError> {
    let path = path.as_ref();
    let bytes = read_file(path).map_err(|cause| ImportError::new(path, cause))?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    load_from_bytes(&bytes, &base, path, options)
}

fn read_file(path: &Path) -> Result<Vec<u8>, String> {
    let meta = std::fs::metadata(path).map_err(|e| format!("cannot read the file: {e}"))?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(format!("the file is {} bytes, more than kiln accepts ({MAX_FILE_BYTES})", meta.len()));
    }
    std::fs::read(path).map_err(|e| format!("cannot read the file: {e}"))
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
}

impl RawGltf {
    /// Reads a data: URI or a file beside the glTF file, with the importer's checks (regular
    /// files only, size limit).
    pub fn read_uri(&self, uri: &str) -> Result<Vec<u8>, String> {
        read_uri(&self.base, uri)
    }
}

/// Reads and checks a .gltf or .glb file without decoding it (see [`RawGltf`]).
pub fn load_raw(path: impl AsRef<Path>) -> Result<RawGltf, ImportError> {
    let path = path.as_ref();
    let err = |cause: String| ImportError::new(path, cause);
    let bytes = read_file(path).map_err(err)?;
    let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
    check_container(&bytes).map_err(err)?;
    let gltf = gltf::Gltf::from_slice_without_validation(&bytes).map_err(|e| err(describe_parse_error(e)))?;
    check_required_extensions(&gltf.document).map_err(err)?;
    validate(&gltf.document).map_err(err)?;
    let importer = Importer { base: base.clone(), options: ImportOptions { skip_images: true } };
    let buffers = importer.load_buffers(&gltf.document, gltf.blob.as_deref()).map_err(err)?;
    let json = raw_json(&bytes).map_err(err)?;
    Ok(RawGltf { root: gltf.document.into_json(), json, buffers, base })
}

fn check_required_extensions(doc: &gltf::Document) -> Result<(), String> {
    if let Some(ext) = doc.extensions_required().find(|e| !SUPPORTED_EXTENSIONS.contains(e)) {
        return Err(format!(
            "the file requires the glTF extension {ext}, which kiln does not support (kiln supports {})",
            SUPPORTED_EXTENSIONS.join(", ")
        ));
    }
    Ok(())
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

/// Imports glTF or GLB bytes. `base` resolves relative URIs; `name` is used in errors.
pub fn load_from_bytes(bytes: &[u8], base: &Path, name: &Path, options: &ImportOptions) -> Result<Scene, ImportError> {
    Importer { base: base.to_path_buf(), options: options.clone() }.run(bytes).map_err(|cause| ImportError::new(name, cause))
}

struct Importer {
    base: PathBuf,
    options: ImportOptions,
}

impl Importer {
    fn run(&self, bytes: &[u8]) -> Result<Scene, String> {
        check_container(bytes)?;
        let gltf = gltf::Gltf::from_slice_without_validation(bytes).map_err(describe_parse_error)?;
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
        let buffers = self.load_buffers(doc, gltf.blob.as_deref())?;
        scene.images = if self.options.skip_images {
            doc.images().map(|i| crate::Image::solid(&format!("image {}", i.index()), [255; 4])).collect()
        } else {
            doc.images().map(|i| images::decode(&i, &buffers, &self.base)).collect::<Result<_, _>>()?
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
        scene.cameras = doc.cameras().map(camera).collect::<Result<_, _>>()?;
        scene.lights = match doc.lights() {
            Some(lights) => lights.map(light).collect::<Result<_, _>>()?,
            None => Vec::new(),
        };
        scene.skins = doc.skins().map(|s| skin::skin(&s, &buffers)).collect::<Result<_, _>>()?;
        scene.animations = doc.animations().map(|a| skin::animation(&a, &buffers)).collect::<Result<_, _>>()?;
        scene.nodes = nodes(doc)?;
        skin::check_bindings(&scene)?;
        scene.roots = roots(doc, &scene.nodes)?;
        scene.update_world_transforms();
        if scene.extensions_used.iter().any(|e| e == baked::EXTENSION) {
            scene.baked = baked::read(&raw_json(bytes)?, &scene, !self.options.skip_images)?;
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
                    gltf::buffer::Source::Uri(uri) => self.read_uri(uri).map_err(|e| format!("buffer {}: {e}", b.index()))?,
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

    /// Reads a data: URI or a file relative to the glTF file.
    fn read_uri(&self, uri: &str) -> Result<Vec<u8>, String> {
        read_uri(&self.base, uri)
    }
}

pub(crate) fn read_uri(base: &Path, uri: &str) -> Result<Vec<u8>, String> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (meta, payload) = rest.split_once(',').ok_or("malformed data: URI (no comma)")?;
        if !meta.ends_with(";base64") {
            return Err("data: URIs must be base64-encoded".into());
        }
        return base64::engine::general_purpose::STANDARD.decode(payload.trim()).map_err(|e| format!("bad base64 in a data: URI: {e}"));
    }
    let decoded = percent_decode(uri);
    let path = base.join(&decoded);
    let cannot = |e: &dyn std::fmt::Display| format!("cannot read {}: {e}", path.display());
    // A device or FIFO (/dev/zero, /dev/stdin) would never end or never start: regular files only.
    let meta = std::fs::metadata(&path).map_err(|e| cannot(&e))?;
    if !meta.is_file() {
        return Err(cannot(&"not a regular file"));
    }
    if meta.len() > MAX_FILE_BYTES {
        return Err(cannot(&format_args!("{} bytes, more than kiln accepts ({MAX_FILE_BYTES})", meta.len())));
    }
    std::fs::read(&path).map_err(|e| cannot(&e))
}

/// URIs in glTF are percent-encoded (spaces as %20).
fn percent_decode(s: &str) -> String {
    let hex = |c: u8| (c as char).to_digit(16).map(|d| d as u8);
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' && i + 2 < b.len() {
            if let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2])) {
                out.push(h << 4 | l);
                i += 3;
                continue;
            }
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// What the `gltf` crate does not check about the container: an empty file, one that is neither
/// GLB nor JSON, and the GLB header (it panics on a declared length under 12 bytes and ignores
/// one shorter than the file).
fn check_container(bytes: &[u8]) -> Result<(), String> {
    if bytes.is_empty() {
        return Err("the file is empty".into());
    }
    if bytes.starts_with(b"glTF") || (bytes.len() < 12 && b"glTF".starts_with(&bytes[..bytes.len().min(4)])) {
        let word = |at: usize| bytes.get(at..at + 4).map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]));
        let (Some(version), Some(length)) = (word(4), word(8)) else {
            return Err(format!(
                "not a valid GLB file: {} bytes, shorter than the 12-byte GLB header; the file may be truncated",
                bytes.len()
            ));
        };
        if version != 2 {
            return Err(format!("GLB version {version}: kiln reads glTF 2.0 (GLB version 2) only"));
        }
        if length as usize != bytes.len() {
            return Err(format!(
                "not a valid GLB file: its header gives its length as {length} bytes but the file holds {}; \
                 the file may be truncated or corrupted",
                bytes.len()
            ));
        }
        return Ok(());
    }
    let text = bytes.strip_prefix("\u{feff}".as_bytes()).unwrap_or(bytes);
    if text.iter().find(|b| !b.is_ascii_whitespace()) != Some(&b'{') {
        return Err("neither a GLB file (no \"glTF\" magic) nor glTF JSON (no '{'); the file may be corrupted".into());
    }
    Ok(())
}

fn describe_parse_error(e: gltf::Error) -> String {
    match e {
        gltf::Error::Binary(b) => format!("not a valid GLB file ({b:?}); the file may be truncated or corrupted"),
        gltf::Error::Deserialize(d) => format!("invalid glTF JSON: {d}"),
        other => format!("cannot parse: {other}"),
    }
}

/// Runs the `gltf` crate's index and schema validation, minus its own extension allow-list
/// (kiln checked `extensionsRequired` against what it supports already).
fn validate(doc: &gltf::Document) -> Result<(), String> {
    use gltf::json::validation::Validate;
    let mut root = doc.as_json().clone();
    root.extensions_required.clear();
    // gltf-json's primitive check looks up the POSITION accessor before the index is checked,
    // and panics when it is out of range.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let position = prim.attributes.get(&gltf::json::validation::Checked::Valid(gltf::json::mesh::Semantic::Positions));
            if let Some(i) = position.filter(|i| i.value() >= root.accessors.len()) {
                return Err(format!(
                    "invalid glTF: meshes[{m}].primitives[{p}].attributes[\"POSITION\"]: accessor {} does not exist",
                    i.value()
                ));
            }
        }
    }
    let mut errors = Vec::new();
    root.validate(&root, gltf::json::Path::new, &mut |path, error| errors.push(format!("{}: {error}", path())));
    match errors.first() {
        None => Ok(()),
        Some(first) if errors.len() == 1 => Err(format!("invalid glTF: {first}")),
        Some(first) => Err(format!("invalid glTF: {first} (and {} more problems)", errors.len() - 1)),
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
        alpha_mode: match m.alpha_mode() {
            gltf::material::AlphaMode::Opaque => AlphaMode::Opaque,
            gltf::material::AlphaMode::Mask => AlphaMode::Mask(m.alpha_cutoff().unwrap_or(0.5)),
            gltf::material::AlphaMode::Blend => AlphaMode::Blend,
        },
        double_sided: m.double_sided(),
    }
}

/// A material's texture that reads a TEXCOORD set the primitive lacks would sample garbage.
fn check_texture_coordinates(scene: &Scene) -> Result<(), String> {
    for (mi, mesh) in scene.meshes.iter().enumerate() {
        for (pi, p) in mesh.primitives.iter().enumerate() {
            let m = scene.material_of(p);
            for t in [m.base_color_texture, m.emissive_texture, m.normal_texture].into_iter().flatten() {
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

fn finite_positive(v: f32, what: &str) -> Result<f32, String> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{what} must be a positive finite number, not {v}"))
    }
}

fn camera(c: gltf::Camera) -> Result<CameraDef, String> {
    let what = |f: &str| format!("camera {} {f}", c.index());
    let projection = match c.projection() {
        gltf::camera::Projection::Perspective(p) => {
            Projection::Perspective { fov_y: finite_positive(p.yfov(), &what("yfov"))?, near: finite_positive(p.znear(), &what("znear"))? }
        }
        gltf::camera::Projection::Orthographic(o) => {
            Projection::Orthographic { ymag: finite_positive(o.ymag().abs(), &what("ymag"))?, near: o.znear(), far: o.zfar() }
        }
    };
    Ok(CameraDef { name: c.name().map(String::from), projection })
}

/// kiln reads OpenGL attenuation factors and a light mode from a light's `extras`:
/// `{"constant_attenuation": kc, "linear_attenuation": kl, "quadratic_attenuation": kq,
///   "light_mode": "baked" | "mixed" | "dynamic"}`.
fn light(l: gltf::khr_lights_punctual::Light) -> Result<LightDef, String> {
    let extras: serde_json::Value =
        l.extras().as_ref().and_then(|raw| serde_json::from_str(raw.get()).ok()).unwrap_or(serde_json::Value::Null);
    let factor = |k: &str| extras.get(k).and_then(|v| v.as_f64()).map(|v| v as f32);
    let attenuation = match (factor("constant_attenuation"), factor("linear_attenuation"), factor("quadratic_attenuation")) {
        (None, None, None) => None,
        (kc, kl, kq) => Some([kc.unwrap_or(0.0), kl.unwrap_or(0.0), kq.unwrap_or(0.0)]),
    };
    let mode = match extras.get("light_mode").and_then(|v| v.as_str()) {
        None => LightMode::default(),
        Some(s) => s.parse().map_err(|e| format!("light {}: {e}", l.index()))?,
    };
    let kind = match l.kind() {
        gltf::khr_lights_punctual::Kind::Directional => LightKind::Directional,
        gltf::khr_lights_punctual::Kind::Point => LightKind::Point,
        gltf::khr_lights_punctual::Kind::Spot { inner_cone_angle, outer_cone_angle } => {
            LightKind::Spot { inner_cone: inner_cone_angle, outer_cone: outer_cone_angle }
        }
    };
    let color = Vec3::from_array(l.color());
    if !color.is_finite() || !l.intensity().is_finite() {
        return Err(format!("light {}: colour and intensity must be finite", l.index()));
    }
    Ok(LightDef {
        name: l.name().map(String::from),
        kind,
        color,
        intensity: l.intensity(),
        range: l.range().filter(|r| *r > 0.0),
        attenuation,
        mode,
    })
}

impl std::str::FromStr for LightMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "baked" => Ok(LightMode::Baked),
            "mixed" => Ok(LightMode::Mixed),
            "dynamic" => Ok(LightMode::Dynamic),
            _ => Err(format!("unknown light mode {s:?} (expected baked, mixed or dynamic)")),
        }
    }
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
    // With one parent per node, a cycle is a walk upwards that never ends.
    for start in 0..nodes.len() {
        let mut at = start;
        for _ in 0..=nodes.len() {
            match nodes[at].parent {
                Some(p) if p == start => return Err(format!("the node hierarchy has a cycle through node {start}")),
                Some(p) => at = p,
                None => break,
            }
        }
    }
    Ok(nodes)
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
