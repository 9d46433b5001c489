//! What the `gltf` crate's types cannot hold, brought to what they can before it parses the
//! document: glTF 1.0 named as such, a scene without `nodes` (glTF 2.0 allows it; gltf-json
//! requires the field), and textures whose image is only in EXT_texture_webp or
//! KHR_texture_basisu (gltf-json knows neither and reads `source` alone).

use serde_json::Value;

/// glTF 1.0 is a different format (objects keyed by id, shaders in the file): the `gltf`
/// crate would fail on it with a JSON type error. Named, with the way out.
pub(super) fn check_generation(json: &Value) -> Result<(), String> {
    let version = json.pointer("/asset/version").and_then(Value::as_str);
    let keyed_by_id = ["accessors", "meshes", "nodes", "buffers"].iter().any(|k| json.get(*k).is_some_and(Value::is_object));
    let one = version.is_some_and(|v| v.starts_with("1.")) || (keyed_by_id && !version.is_some_and(|v| v.starts_with("2.")));
    if one {
        return Err(format!(
            "asset.version {:?}: a glTF 1.0 file; kiln reads glTF 2.0 only: convert it first, e.g. \
             `npx gltf-pipeline -i in.gltf -o out.gltf` (gltf-pipeline upgrades glTF 1.0 to 2.0)",
            version.unwrap_or("1.0")
        ));
    }
    Ok(())
}

/// Which image a texture shows, from its extensions: WebP (decoded by the `image` crate) first,
/// else the core `source`. A KHR_texture_basisu image without a core fallback is an error:
/// no maintained Rust crate transcodes Basis Universal (the `basis-universal` bindings build
/// the C++ transcoder and are unmaintained since 2022), so the way out is named.
fn texture_source(t: &Value, i: usize) -> Result<Option<u64>, String> {
    let ext = |name: &str| t.pointer(&format!("/extensions/{name}/source")).and_then(Value::as_u64);
    if let Some(webp) = ext("EXT_texture_webp") {
        return Ok(Some(webp));
    }
    let core = t.get("source").and_then(Value::as_u64);
    if core.is_none() && ext("KHR_texture_basisu").is_some() {
        return Err(format!(
            "textures[{i}]: its only image is KTX2/Basis Universal (KHR_texture_basisu), which kiln cannot decode; \
             re-encode the textures as PNG, JPEG or WebP (gltfpack without -tc, or `gltf-transform png in.glb out.glb`)"
        ));
    }
    Ok(core)
}

/// Rewrites what `check_generation` lets through into JSON the `gltf` crate parses, returning
/// whether anything changed: scenes get `nodes: []` where they have none, and each texture's
/// `source` is the image kiln decodes.
pub(super) fn normalize(json: &mut Value) -> Result<bool, String> {
    let mut changed = false;
    for s in json.get_mut("scenes").and_then(Value::as_array_mut).into_iter().flatten() {
        if let Some(o) = s.as_object_mut().filter(|o| !o.contains_key("nodes")) {
            o.insert("nodes".into(), Value::Array(Vec::new()));
            changed = true;
        }
    }
    for (i, t) in json.get_mut("textures").and_then(Value::as_array_mut).into_iter().flatten().enumerate() {
        let source = texture_source(t, i)?;
        if let (Some(o), Some(s)) = (t.as_object_mut(), source) {
            if o.get("source").and_then(Value::as_u64) != Some(s) {
                o.insert("source".into(), s.into());
                changed = true;
            }
        }
    }
    Ok(changed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn webp_is_preferred_and_basisu_needs_a_fallback() {
        let mut d = json!({"textures": [
            {"source": 0, "extensions": {"EXT_texture_webp": {"source": 1}}},
            {"extensions": {"EXT_texture_webp": {"source": 2}}},
            {"source": 3, "extensions": {"KHR_texture_basisu": {"source": 4}}}
        ], "scenes": [{}]});
        assert!(normalize(&mut d).unwrap());
        assert_eq!(d["textures"][0]["source"], 1);
        assert_eq!(d["textures"][1]["source"], 2);
        assert_eq!(d["textures"][2]["source"], 3);
        assert_eq!(d["scenes"][0]["nodes"], json!([]));
        assert!(!normalize(&mut d).unwrap(), "a second pass changes nothing");
        let mut ktx = json!({"textures": [{"extensions": {"KHR_texture_basisu": {"source": 0}}}]});
        let e = normalize(&mut ktx).unwrap_err();
        assert!(e.contains("KHR_texture_basisu") && e.contains("gltfpack"), "{e}");
    }

    #[test]
    fn gltf_1_is_named() {
        for d in [json!({"asset": {"version": "1.0"}}), json!({"accessors": {"a": {}}, "asset": {}})] {
            let e = check_generation(&d).unwrap_err();
            assert!(e.contains("glTF 1.0") && e.contains("gltf-pipeline"), "{e}");
        }
        check_generation(&json!({"asset": {"version": "2.0"}, "accessors": []})).unwrap();
    }
}
