//! Checks on the container and the document before anything is decoded: the GLB header, the
//! glTF version, required extensions, the `gltf` crate's schema and index validation, and
//! what that validation misses and the `gltf` crate's accessors would panic on.

use gltf::json::validation::Checked;
use gltf::json::Root;

/// Extensions kiln implements. A file that requires any other is refused.
pub const SUPPORTED_EXTENSIONS: &[&str] =
    &["KHR_lights_punctual", "KHR_materials_emissive_strength", "KHR_mesh_quantization", "KHR_texture_transform", "KILN_lightmaps"];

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

pub(super) fn describe_parse_error(e: gltf::Error) -> String {
    match e {
        gltf::Error::Binary(b) => format!("not a valid GLB file ({b:?}); the file may be truncated or corrupted"),
        gltf::Error::Deserialize(d) => format!("invalid glTF JSON: {d}"),
        other => format!("cannot parse: {other}"),
    }
}

pub(super) fn check_required_extensions(doc: &gltf::Document) -> Result<(), String> {
    if let Some(ext) = doc.extensions_required().find(|e| !SUPPORTED_EXTENSIONS.contains(e)) {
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
        None => Ok(()),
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
