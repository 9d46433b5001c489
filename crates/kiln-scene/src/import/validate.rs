//! Checks on the container and the document before anything is decoded: the GLB header, the
//! glTF version, required extensions, the `gltf` crate's schema and index validation, and
//! what that validation misses and the `gltf` crate's accessors would panic on.

use gltf::json::validation::Checked;
use gltf::json::Root;
use serde_json::Value;

/// Extensions kiln implements. A file that requires any other is refused.
pub const SUPPORTED_EXTENSIONS: &[&str] = &[
    "EXT_meshopt_compression",
    "EXT_texture_webp",
    "KHR_lights_punctual",
    "KHR_materials_emissive_strength",
    "KHR_materials_unlit",
    "KHR_mesh_quantization",
    "KHR_meshopt_compression",
    "KHR_texture_transform",
    "KILN_lightmaps",
    "KILN_light_probes",
    "KILN_reflection_probes",
];

/// What the `gltf` crate does not check about the container: an empty file, one that is neither
/// GLB nor JSON, and the GLB header (it panics on a declared length under 12 bytes and ignores
/// one shorter than the file).
pub(super) fn check_container(bytes: &[u8]) -> Result<(), String> {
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
            let way_out = if version == 1 {
                " (this is binary glTF 1.0: convert it first, e.g. `npx gltf-pipeline -i in.glb -o out.glb`)"
            } else {
                ""
            };
            return Err(format!("GLB version {version}: kiln reads glTF 2.0 (GLB version 2) only{way_out}"));
        }
        if length as usize != bytes.len() {
            return Err(format!(
                "not a valid GLB file: its header gives its length as {length} bytes but the file holds {}; \
                 the file may be truncated or corrupted",
                bytes.len()
            ));
        }
        return check_chunks(bytes);
    }
    let text = bytes.strip_prefix("\u{feff}".as_bytes()).unwrap_or(bytes);
    if text.iter().find(|b| !b.is_ascii_whitespace()) != Some(&b'{') {
        return Err("neither a GLB file (no \"glTF\" magic) nor glTF JSON (no '{'); the file may be corrupted".into());
    }
    Ok(())
}

/// Every GLB chunk, known or not, must fit in the file: the first is JSON, and a chunk whose
/// length runs past the end means a corrupted or truncated file (the `gltf` crate reads only
/// the first two and ignores the rest).
fn check_chunks(bytes: &[u8]) -> Result<(), String> {
    const JSON: u32 = 0x4E4F_534A;
    let mut at = 12usize;
    let mut index = 0;
    while at < bytes.len() {
        let word = |i: usize| bytes.get(i..i + 4).map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]));
        let (Some(length), Some(kind)) = (word(at), word(at + 4)) else {
            return Err(format!("not a valid GLB file: chunk {index} at byte {at} is cut off inside its 8-byte header"));
        };
        if index == 0 && kind != JSON {
            return Err(format!("not a valid GLB file: the first chunk has type 0x{kind:08x}, not JSON"));
        }
        let end = at as u64 + 8 + length as u64;
        if end > bytes.len() as u64 {
            return Err(format!(
                "not a valid GLB file: chunk {index} at byte {at} declares {length} bytes, past the end of the {}-byte file",
                bytes.len()
            ));
        }
        at = end as usize;
        index += 1;
    }
    if index == 0 {
        return Err("not a valid GLB file: it has no JSON chunk".into());
    }
    Ok(())
}

pub(super) fn describe_parse_error(e: gltf::Error) -> String {
    match e {
        gltf::Error::Binary(b) => format!("not a valid GLB file ({b:?}); the file may be truncated or corrupted"),
        gltf::Error::Deserialize(d) => format!("invalid glTF JSON: {d}"),
        other => format!("cannot parse: {other}"),
    }
}

pub(super) fn check_required_extensions(doc: &gltf::Document) -> Result<(), String> {
    if let Some(ext) = doc.extensions_required().find(|e| !SUPPORTED_EXTENSIONS.contains(e)) {
        if ext == "KHR_draco_mesh_compression" {
            // draco-oxide's decoder is an alpha and draco_decoder builds Google's C++ with
            // cmake: no maintained Rust decoder to pick yet (see docs/FORMAT.md).
            return Err("the file's meshes are Draco-compressed (KHR_draco_mesh_compression), which kiln cannot decode; \
                        decompress them (`npx @gltf-transform/cli copy in.glb out.glb`) or recompress them with \
                        meshopt, which kiln reads (`npx @gltf-transform/cli meshopt in.glb out.glb`)"
                .into());
        }
        return Err(format!(
            "the file requires the glTF extension {ext}, which kiln does not support (kiln supports {})",
            SUPPORTED_EXTENSIONS.join(", ")
        ));
    }
    Ok(())
}

/// Checks the document: kiln's own checks first (their messages name the JSON path and the
/// rule), then the `gltf` crate's index and schema validation, minus its own extension
/// allow-list (kiln checked `extensionsRequired` against what it supports already).
pub(super) fn validate(doc: &gltf::Document) -> Result<(), String> {
    use gltf::json::validation::Validate;
    let root = doc.as_json();
    check_version(root)?;
    check_meshes(root)?;
    check_animations(root)?;
    check_images(root)?;
    check_cameras(root)?;
    let mut root = root.clone();
    root.extensions_required.clear();
    let mut errors = Vec::new();
    root.validate(&root, gltf::json::Path::new, &mut |path, error| errors.push(format!("{}: {error}", path())));
    match errors.first() {
        None => check_accessors(doc.as_json()),
        Some(first) if errors.len() == 1 => Err(format!("invalid glTF: {first}")),
        Some(first) => Err(format!("invalid glTF: {first} (and {} more problems)", errors.len() - 1)),
    }
}

/// `MAJOR.MINOR`, as the schema's pattern `^[0-9]+\.[0-9]+$` has it.
fn parse_version(v: &str) -> Option<(u64, u64)> {
    let (major, minor) = v.split_once('.')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    if !digits(major) || !digits(minor) {
        return None;
    }
    Some((major.parse().ok()?, minor.parse().ok()?))
}

/// glTF 2.x only: a major version other than 2 is a different format, and a `minVersion`
/// above 2.0 asks for features kiln does not implement.
fn check_version(root: &Root) -> Result<(), String> {
    let v = &root.asset.version;
    match parse_version(v) {
        None => return Err(format!("asset.version {v:?}: not a glTF version (expected MAJOR.MINOR, e.g. \"2.0\")")),
        Some((2, _)) => {}
        Some(_) => return Err(format!("asset.version {v:?}: kiln reads glTF 2.x only")),
    }
    if let Some(min) = &root.asset.min_version {
        match parse_version(min) {
            None => return Err(format!("asset.minVersion {min:?}: not a glTF version (expected MAJOR.MINOR, e.g. \"2.0\")")),
            Some(m) if m > (2, 0) => {
                return Err(format!("asset.minVersion {min:?}: the file needs glTF {min} to load correctly; kiln implements glTF 2.0"))
            }
            Some(_) => {}
        }
    }
    Ok(())
}

/// The accessor types and component types the glTF 2.0 specification allows each attribute
/// (its table of mesh attributes; KHR_mesh_quantization widens the geometric ones): an index
/// read as a float, or a joint index stored as one, is not a glTF file.
fn check_attribute_types(root: &Root, m: usize, p: usize, prim: &gltf::json::mesh::Primitive) -> Result<(), String> {
    use gltf::json::accessor::{ComponentType as C, Type as T};
    use gltf::json::mesh::Semantic as S;
    let quantized = root.extensions_used.iter().any(|e| e == "KHR_mesh_quantization");
    let accessor = |i: usize| {
        root.accessors.get(i).and_then(|a| match (a.type_, a.component_type) {
            (Checked::Valid(t), Checked::Valid(c)) => Some((t, c.0, a.normalized)),
            _ => None,
        })
    };
    let float_or_unorm = |c: C, normalized: bool| c == C::F32 || (normalized && matches!(c, C::U8 | C::U16));
    for (checked, index) in &prim.attributes {
        let Checked::Valid(semantic) = checked else { continue };
        let Some((t, c, normalized)) = accessor(index.value()) else { continue };
        let ok = match semantic {
            S::Positions | S::Normals | S::Tangents | S::TexCoords(_) if quantized => true,
            S::Positions | S::Normals => t == T::Vec3 && c == C::F32,
            S::Tangents => t == T::Vec4 && c == C::F32,
            S::TexCoords(_) => t == T::Vec2 && float_or_unorm(c, normalized),
            S::Colors(_) => matches!(t, T::Vec3 | T::Vec4) && float_or_unorm(c, normalized),
            S::Joints(_) => t == T::Vec4 && matches!(c, C::U8 | C::U16) && !normalized,
            S::Weights(_) => t == T::Vec4 && float_or_unorm(c, normalized),
            _ => true,
        };
        if !ok {
            let (norm, name) = (if normalized { " normalized" } else { "" }, semantic_name(checked));
            return Err(format!(
                "meshes[{m}].primitives[{p}].attributes[\"{name}\"]: accessor {} is {t:?} of{norm} {c:?}, which glTF does not allow for {name}",
                index.value()
            ));
        }
    }
    if let Some((t, c, _)) = prim.indices.and_then(|i| accessor(i.value())) {
        if t != T::Scalar || !matches!(c, C::U8 | C::U16 | C::U32) {
            return Err(format!(
                "meshes[{m}].primitives[{p}].indices: {t:?} of {c:?}; glTF indices are unsigned byte, short or int scalars"
            ));
        }
    }
    Ok(())
}

fn check_meshes(root: &Root) -> Result<(), String> {
    use gltf::json::mesh::Semantic;
    for (m, mesh) in root.meshes.iter().enumerate() {
        if mesh.primitives.is_empty() {
            return Err(format!("meshes[{m}].primitives: the mesh has no primitives (glTF requires at least one)"));
        }
        // gltf-json's primitive check looks up the POSITION accessor before the index is
        // checked, and panics when it is out of range.
        for (p, prim) in mesh.primitives.iter().enumerate() {
            if let Some(i) = prim.attributes.get(&Checked::Valid(Semantic::Positions)).filter(|i| i.value() >= root.accessors.len()) {
                return Err(format!(
                    "invalid glTF: meshes[{m}].primitives[{p}].attributes[\"POSITION\"]: accessor {} does not exist",
                    i.value()
                ));
            }
            check_attribute_types(root, m, p, prim)?;
        }
    }
    Ok(())
}

/// gltf-json validates an animation's samplers and channel sampler indices but not the
/// channels' targets, which the `gltf` crate then unwraps.
fn check_animations(root: &Root) -> Result<(), String> {
    for (a, anim) in root.animations.iter().enumerate() {
        for (c, ch) in anim.channels.iter().enumerate() {
            let at = format!("animations[{a}].channels[{c}].target");
            let node = ch.target.node.value();
            if node >= root.nodes.len() {
                return Err(format!("{at}.node: node {node} does not exist (the file has {} nodes)", root.nodes.len()));
            }
            if let Checked::Invalid = ch.target.path {
                return Err(format!("{at}.path: not a glTF animation path (expected translation, rotation, scale or weights)"));
            }
        }
    }
    Ok(())
}

/// An image is either a `uri` or a `bufferView` with a `mimeType`; the `gltf` crate unwraps
/// whichever it expects.
fn check_images(root: &Root) -> Result<(), String> {
    for (i, img) in root.images.iter().enumerate() {
        match (&img.uri, &img.buffer_view) {
            (None, None) => return Err(format!("images[{i}]: it has neither a uri nor a bufferView (glTF requires one of them)")),
            (Some(_), Some(_)) => return Err(format!("images[{i}]: it has both a uri and a bufferView (glTF allows only one)")),
            (None, Some(_)) if img.mime_type.is_none() => {
                return Err(format!("images[{i}].mimeType: missing (glTF requires it for an image in a bufferView)"))
            }
            _ => {}
        }
    }
    Ok(())
}

/// The projection object named by `type` must be present: the `gltf` crate unwraps it.
fn check_cameras(root: &Root) -> Result<(), String> {
    use gltf::json::camera::Type;
    for (i, cam) in root.cameras.iter().enumerate() {
        let missing = match cam.type_ {
            Checked::Valid(Type::Perspective) => cam.perspective.is_none().then_some("perspective"),
            Checked::Valid(Type::Orthographic) => cam.orthographic.is_none().then_some("orthographic"),
            Checked::Invalid => return Err(format!("cameras[{i}].type: expected \"perspective\" or \"orthographic\"")),
        };
        if let Some(field) = missing {
            return Err(format!("cameras[{i}].{field}: missing (its type is {field})"));
        }
    }
    Ok(())
}

/// Fields whose value is an index into a document array or a GL enum: `gltf-json` reads them
/// as `u32` and wraps larger numbers silently (`"mesh": 4294967296` became mesh 0, `"mode":
/// 4294967300` became TRIANGLES).
const INDEX_KEYS: &[&str] = &[
    "scene",
    "mesh",
    "skin",
    "camera",
    "material",
    "indices",
    "bufferView",
    "buffer",
    "sampler",
    "source",
    "index",
    "input",
    "output",
    "light",
    "skeleton",
    "inverseBindMatrices",
    "node",
    "mode",
    "componentType",
    "texCoord",
    "byteStride",
    "target",
    "magFilter",
    "minFilter",
    "wrapS",
    "wrapT",
];
/// Arrays of indices, and objects whose values are indices.
const INDEX_LIST_KEYS: &[&str] = &["children", "joints", "nodes", "attributes"];

fn too_big(v: &Value) -> bool {
    v.as_u64().is_some_and(|n| n > u32::MAX as u64)
        || (v.is_number() && !v.is_u64() && !v.is_i64() && v.as_f64().is_some_and(|f| f.fract() == 0.0 && f.abs() > u32::MAX as f64))
}

/// Walks the document (not `extras`, nor the KILN_lightmaps extension, whose numbers are its
/// own) for index fields past `u32`.
fn check_index_sizes(v: &Value, path: &mut String) -> Result<(), String> {
    match v {
        Value::Object(map) => {
            for (k, child) in map {
                if k == "extras" || k == "KILN_lightmaps" {
                    continue;
                }
                let len = path.len();
                path.push_str(&format!(".{k}"));
                if INDEX_KEYS.contains(&k.as_str()) && too_big(child) {
                    return Err(format!("{}: {child} is far past any index or enum value glTF allows", &path[1..]));
                }
                if INDEX_LIST_KEYS.contains(&k.as_str()) {
                    let items: Vec<&Value> = match child {
                        Value::Array(a) => a.iter().collect(),
                        Value::Object(o) => o.values().collect(),
                        _ => Vec::new(),
                    };
                    if let Some(big) = items.into_iter().find(|i| too_big(i)) {
                        return Err(format!("{}: {big} is far past any index glTF allows", &path[1..]));
                    }
                }
                check_index_sizes(child, path)?;
                path.truncate(len);
            }
        }
        Value::Array(a) => {
            for (i, child) in a.iter().enumerate() {
                let len = path.len();
                path.push_str(&format!("[{i}]"));
                check_index_sizes(child, path)?;
                path.truncate(len);
            }
        }
        _ => {}
    }
    Ok(())
}

/// A JSON number as the `f32` kiln computes with (1e39 is a valid JSON number but an infinite
/// `f32`).
fn number(v: &Value) -> Option<f32> {
    v.as_f64().map(|x| x as f32)
}

/// A number at `at` must be finite and within `[lo, hi]`; a non-number is left to the schema
/// check.
fn in_range(v: &Value, at: &str, lo: f32, hi: f32) -> Result<(), String> {
    match number(v) {
        Some(x) if !x.is_finite() => Err(format!("{at}: {v} is not a finite 32-bit number")),
        Some(x) if x < lo || x > hi => {
            let range = if hi == f32::MAX { format!("at least {lo}") } else { format!("within [{lo}, {hi}]") };
            Err(format!("{at}: {v}, but glTF requires a value {range}"))
        }
        _ => Ok(()),
    }
}

fn each_in_range(v: &Value, at: &str, lo: f32, hi: f32) -> Result<(), String> {
    match v.as_array() {
        Some(a) => a.iter().enumerate().try_for_each(|(i, x)| in_range(x, &format!("{at}[{i}]"), lo, hi)),
        None => Ok(()),
    }
}

/// A textureInfo's KHR_texture_transform must be finite.
fn check_texture_info(info: &Value, at: &str) -> Result<(), String> {
    if let Some(t) = info.pointer("/extensions/KHR_texture_transform") {
        let at = format!("{at}.extensions.KHR_texture_transform");
        each_in_range(&t["offset"], &format!("{at}.offset"), f32::MIN, f32::MAX)?;
        each_in_range(&t["scale"], &format!("{at}.scale"), f32::MIN, f32::MAX)?;
        in_range(&t["rotation"], &format!("{at}.rotation"), f32::MIN, f32::MAX)?;
    }
    Ok(())
}

/// What the schema bounds and `gltf-json` does not check, on the document as JSON: index fields
/// past `u32`, material factors, light colours and intensities, node transforms.
pub(super) fn validate_json(v: &Value) -> Result<(), String> {
    check_index_sizes(v, &mut String::new())?;
    let list = |k: &str| v.get(k).and_then(Value::as_array).map(Vec::as_slice).unwrap_or(&[]);
    for (i, m) in list("materials").iter().enumerate() {
        let at = format!("materials[{i}]");
        let pbr = &m["pbrMetallicRoughness"];
        each_in_range(&pbr["baseColorFactor"], &format!("{at}.pbrMetallicRoughness.baseColorFactor"), 0.0, 1.0)?;
        in_range(&pbr["metallicFactor"], &format!("{at}.pbrMetallicRoughness.metallicFactor"), 0.0, 1.0)?;
        in_range(&pbr["roughnessFactor"], &format!("{at}.pbrMetallicRoughness.roughnessFactor"), 0.0, 1.0)?;
        each_in_range(&m["emissiveFactor"], &format!("{at}.emissiveFactor"), 0.0, 1.0)?;
        in_range(&m["alphaCutoff"], &format!("{at}.alphaCutoff"), 0.0, f32::MAX)?;
        in_range(&m["occlusionTexture"]["strength"], &format!("{at}.occlusionTexture.strength"), 0.0, 1.0)?;
        in_range(&m["normalTexture"]["scale"], &format!("{at}.normalTexture.scale"), f32::MIN, f32::MAX)?;
        if let Some(s) = m.pointer("/extensions/KHR_materials_emissive_strength/emissiveStrength") {
            in_range(s, &format!("{at}.extensions.KHR_materials_emissive_strength.emissiveStrength"), 0.0, f32::MAX)?;
        }
        for (field, info) in [
            ("pbrMetallicRoughness.baseColorTexture", &pbr["baseColorTexture"]),
            ("pbrMetallicRoughness.metallicRoughnessTexture", &pbr["metallicRoughnessTexture"]),
            ("normalTexture", &m["normalTexture"]),
            ("occlusionTexture", &m["occlusionTexture"]),
            ("emissiveTexture", &m["emissiveTexture"]),
        ] {
            check_texture_info(info, &format!("{at}.{field}"))?;
        }
    }
    let lights = v.pointer("/extensions/KHR_lights_punctual/lights").and_then(Value::as_array).map(Vec::as_slice).unwrap_or(&[]);
    for (i, l) in lights.iter().enumerate() {
        let at = format!("extensions.KHR_lights_punctual.lights[{i}]");
        each_in_range(&l["color"], &format!("{at}.color"), 0.0, 1.0)?;
        in_range(&l["intensity"], &format!("{at}.intensity"), 0.0, f32::MAX)?;
    }
    for (i, n) in list("nodes").iter().enumerate() {
        let at = format!("nodes[{i}]");
        if n.get("matrix").is_some() {
            if let Some(k) = ["translation", "rotation", "scale"].into_iter().find(|k| n.get(*k).is_some()) {
                return Err(format!("{at}: it has both a matrix and a {k} (glTF allows a matrix or TRS properties, not both)"));
            }
        }
        for k in ["translation", "rotation", "scale", "matrix"] {
            each_in_range(&n[k], &format!("{at}.{k}"), f32::MIN, f32::MAX)?;
        }
        if let Some(q) = n["rotation"].as_array().filter(|q| q.len() == 4) {
            let len = q.iter().filter_map(number).map(|x| x * x).sum::<f32>().sqrt();
            if (len - 1.0).abs() > 1e-2 {
                return Err(format!("{at}.rotation: {}, a quaternion of length {len}; glTF requires a unit quaternion", n["rotation"]));
            }
        }
    }
    for (i, a) in list("animations").iter().enumerate() {
        for k in ["channels", "samplers"] {
            if a[k].as_array().is_some_and(Vec::is_empty) {
                return Err(format!("animations[{i}].{k}: empty (glTF requires at least one)"));
            }
        }
    }
    for (i, b) in list("buffers").iter().enumerate() {
        // A meshopt fallback buffer has no bytes at all: its views decode into it.
        if i > 0 && b.get("uri").is_none() && !super::meshopt::is_fallback(v, i) {
            return Err(format!("buffers[{i}]: it has no uri; only buffers[0] may refer to the GLB binary chunk"));
        }
    }
    let strings = |k: &str| list(k).iter().filter_map(Value::as_str).collect::<Vec<_>>();
    let used = strings("extensionsUsed");
    if let Some(r) = strings("extensionsRequired").into_iter().find(|r| !used.contains(r)) {
        return Err(format!("extensionsRequired: {r} is not listed in extensionsUsed (glTF requires every required extension there too)"));
    }
    Ok(())
}

fn semantic_name(s: &Checked<gltf::json::mesh::Semantic>) -> String {
    match s {
        Checked::Valid(s) => s.to_string(),
        Checked::Invalid => "an unknown attribute".into(),
    }
}

/// Accessors and views: counts of at least one, offsets aligned to the component size (glTF:
/// `byteOffset` and `bufferView.byteOffset + byteOffset` are multiples of it), strides that are
/// multiples of 4, and only buffer 0 in the GLB binary chunk.
fn check_accessors(root: &Root) -> Result<(), String> {
    for (i, b) in root.buffers.iter().enumerate() {
        if b.byte_length.0 == 0 {
            return Err(format!("buffers[{i}].byteLength: 0 (glTF requires at least 1)"));
        }
    }
    for (i, v) in root.buffer_views.iter().enumerate() {
        if let Some(b) = root.buffers.get(v.buffer.value()) {
            let end = v.byte_offset.map_or(0, |o| o.0) as u128 + v.byte_length.0 as u128;
            if end > b.byte_length.0 as u128 {
                return Err(format!(
                    "bufferViews[{i}]: it ends at byte {end}, past the end of buffer {} ({} bytes)",
                    v.buffer.value(),
                    b.byte_length.0
                ));
            }
        }
    }
    for (i, v) in root.buffer_views.iter().enumerate() {
        if v.byte_length.0 == 0 {
            return Err(format!("bufferViews[{i}].byteLength: 0 (glTF requires at least 1)"));
        }
        if let Some(s) = v.byte_stride {
            if !s.0.is_multiple_of(4) {
                return Err(format!("bufferViews[{i}].byteStride: {} is not a multiple of 4", s.0));
            }
        }
    }
    for (i, a) in root.accessors.iter().enumerate() {
        if a.count.0 == 0 {
            return Err(format!("accessors[{i}].count: 0 (glTF requires at least 1)"));
        }
        let size = match a.component_type {
            Checked::Valid(t) => component_size(t.0),
            Checked::Invalid => continue,
        };
        let offset = a.byte_offset.map_or(0, |o| o.0);
        if !offset.is_multiple_of(size) {
            return Err(format!("accessors[{i}].byteOffset: {offset} is not a multiple of its component size ({size} bytes)"));
        }
        if let Some(view) = a.buffer_view.and_then(|v| root.buffer_views.get(v.value())) {
            let total = view.byte_offset.map_or(0, |o| o.0).wrapping_add(offset);
            if !total.is_multiple_of(size) {
                return Err(format!(
                    "accessors[{i}]: it starts {total} bytes into its buffer, not a multiple of its component size ({size} bytes)"
                ));
            }
        }
        let components = match a.type_ {
            Checked::Valid(t) => {
                use gltf::json::accessor::Type::*;
                match t {
                    Scalar => 1u64,
                    Vec2 => 2,
                    Vec3 => 3,
                    Vec4 | Mat2 => 4,
                    Mat3 => 9,
                    Mat4 => 16,
                }
            }
            Checked::Invalid => continue,
        };
        let element = components * size;
        if let Some(view) = a.buffer_view.and_then(|v| root.buffer_views.get(v.value())) {
            // Every accessor, used or not: its elements must lie inside its view.
            let stride = view.byte_stride.map_or(element, |s| s.0 as u64);
            let need = offset as u128 + stride as u128 * (a.count.0 as u128).saturating_sub(1) + element as u128;
            if need > view.byte_length.0 as u128 {
                return Err(format!(
                    "accessors[{i}]: {} elements of {element} bytes (stride {stride}, offset {offset}) need {need} bytes, \
                     but its buffer view holds {} (bufferViews[{}])",
                    a.count.0,
                    view.byte_length.0,
                    a.buffer_view.map_or(0, |v| v.value())
                ));
            }
        }
        if let Some(s) = &a.sparse {
            if s.count.0 == 0 {
                return Err(format!("accessors[{i}].sparse.count: 0 (glTF requires at least 1)"));
            }
            let index_size = match s.indices.component_type {
                Checked::Valid(t) => component_size(t.0),
                Checked::Invalid => continue,
            };
            for (what, view, at, each) in [
                ("indices", s.indices.buffer_view, s.indices.byte_offset.0, index_size),
                ("values", s.values.buffer_view, s.values.byte_offset.0, element),
            ] {
                if let Some(v) = root.buffer_views.get(view.value()) {
                    let need = at as u128 + s.count.0 as u128 * each as u128;
                    if need > v.byte_length.0 as u128 {
                        return Err(format!(
                            "accessors[{i}].sparse.{what}: {} entries at offset {at} need {need} bytes, but bufferView {} holds {}",
                            s.count.0,
                            view.value(),
                            v.byte_length.0
                        ));
                    }
                }
            }
        }
    }
    // glTF: every attribute of a primitive, and of each of its morph targets, has the same count.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, prim) in mesh.primitives.iter().enumerate() {
            let count = |a: &gltf::json::Index<gltf::json::Accessor>| root.accessors.get(a.value()).map(|a| a.count.0);
            let mut counts = prim.attributes.iter().filter_map(|(sem, a)| Some((semantic_name(sem), count(a)?)));
            let Some((first, n)) = counts.next() else { continue };
            if let Some((other, k)) = counts.find(|(_, k)| *k != n) {
                return Err(format!(
                    "meshes[{m}].primitives[{p}].attributes: {other} has {k} elements but {first} has {n} (glTF requires the same count)"
                ));
            }
            for (t, target) in prim.targets.iter().flatten().enumerate() {
                for (name, a) in [("POSITION", &target.positions), ("NORMAL", &target.normals), ("TANGENT", &target.tangents)] {
                    if let Some(k) = a.as_ref().and_then(count).filter(|&k| k != n) {
                        return Err(format!(
                            "meshes[{m}].primitives[{p}].targets[{t}].{name}: {k} elements, but the primitive's attributes have {n}"
                        ));
                    }
                }
            }
        }
    }
    Ok(())
}

/// Bytes per component of an accessor's (or a sparse index list's) component type.
fn component_size(t: gltf::json::accessor::ComponentType) -> u64 {
    use gltf::json::accessor::ComponentType::*;
    match t {
        I8 | U8 => 1,
        I16 | U16 => 2,
        U32 | F32 => 4,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn versions() {
        assert_eq!(parse_version("2.0"), Some((2, 0)));
        assert_eq!(parse_version("2.10"), Some((2, 10)));
        assert_eq!(parse_version("2"), None);
        assert_eq!(parse_version("2.0.1"), None);
        assert_eq!(parse_version("v2.0"), None);
        assert_eq!(parse_version(".0"), None);
    }
}
