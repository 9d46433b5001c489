//! What the file asks for and kiln does not draw, in one table: each feature gets one warning
//! line naming it and the materials, meshes or nodes that use it (`kiln info` lists the same
//! lines under "not drawn"). A feature kiln learns to draw leaves the table, and its warning
//! stops.

use serde_json::Value;

/// Where a feature sits in the document.
#[derive(Clone, Copy, PartialEq)]
enum Owner {
    Material,
    Mesh,
    Node,
}

impl Owner {
    fn list(self) -> &'static str {
        match self {
            Owner::Material => "materials",
            Owner::Mesh => "meshes",
            Owner::Node => "nodes",
        }
    }
}

/// A feature kiln does not draw: what the warning calls it, what kiln draws instead, and
/// whether one material, mesh or node (as JSON) uses it.
struct Feature {
    owner: Owner,
    name: &'static str,
    instead: &'static str,
    present: fn(&Value) -> bool,
}

fn has(v: &Value, pointer: &str) -> bool {
    v.pointer(pointer).is_some()
}

/// The table.
const FEATURES: &[Feature] = &[Feature {
    owner: Owner::Node,
    name: "EXT_mesh_gpu_instancing",
    instead: "the mesh is drawn once, at the node",
    present: |n| has(n, "/extensions/EXT_mesh_gpu_instancing"),
}];

/// Material extensions kiln draws; every other `KHR_materials_*`-style extension on a
/// material is listed as not drawn.
const MATERIAL_EXTENSIONS_DRAWN: &[&str] = &["KHR_materials_emissive_strength", "KHR_materials_unlit"];

/// The texture slots of a material, as JSON pointers into it.
pub(super) const TEXTURE_SLOTS: &[(&str, &str)] = &[
    ("baseColorTexture", "/pbrMetallicRoughness/baseColorTexture"),
    ("metallicRoughnessTexture", "/pbrMetallicRoughness/metallicRoughnessTexture"),
    ("normalTexture", "/normalTexture"),
    ("occlusionTexture", "/occlusionTexture"),
    ("emissiveTexture", "/emissiveTexture"),
];

/// The TEXCOORD set a textureInfo reads (KHR_texture_transform may override it).
pub(super) fn tex_coord(info: &Value) -> u64 {
    info.pointer("/extensions/KHR_texture_transform/texCoord").or_else(|| info.get("texCoord")).and_then(Value::as_u64).unwrap_or(0)
}

/// "material 3 "Glass"", as warnings name things.
fn label(owner: Owner, i: usize, v: &Value) -> String {
    let kind = &owner.list()[..owner.list().len() - if owner == Owner::Mesh { 2 } else { 1 }];
    match v.get("name").and_then(Value::as_str) {
        Some(n) => format!("{kind} {i} {n:?}"),
        None => format!("{kind} {i}"),
    }
}

/// One line: the feature, who uses it (the first five named), what kiln draws instead.
fn line(name: &str, users: &[String], instead: &str) -> String {
    let shown = users.iter().take(5).cloned().collect::<Vec<_>>().join(", ");
    let more = if users.len() > 5 { format!(" and {} more", users.len() - 5) } else { String::new() };
    format!("not drawn: {name} ({shown}{more}); {instead}")
}

/// Every feature of the document kiln does not draw, one line each, and the names of the
/// extensions those lines cover (so the file-level "ignoring the optional extension" line is
/// not said twice).
pub(super) fn not_drawn(json: &Value) -> (Vec<String>, Vec<String>) {
    let list = |k: &str| json.get(k).and_then(Value::as_array).map(Vec::as_slice).unwrap_or(&[]);
    let mut lines = Vec::new();
    let mut covered = Vec::new();
    for f in FEATURES {
        let users: Vec<String> =
            list(f.owner.list()).iter().enumerate().filter(|(_, v)| (f.present)(v)).map(|(i, v)| label(f.owner, i, v)).collect();
        if !users.is_empty() {
            lines.push(line(f.name, &users, f.instead));
            if f.name.starts_with("EXT_") || f.name.starts_with("KHR_") {
                covered.push(f.name.to_string());
            }
        }
    }
    // Material extensions, in the order the file first uses them. A kiln bake's EXT_lightmap
    // is its second encoding of the light kiln reads from KILN_lightmaps: no news.
    let materials = list("materials");
    let kiln_baked = list("extensionsUsed").iter().any(|e| e.as_str() == Some(super::baked::EXTENSION));
    let mut extensions: Vec<String> = Vec::new();
    for m in materials {
        for e in m.get("extensions").and_then(Value::as_object).into_iter().flat_map(|o| o.keys()) {
            let own = kiln_baked && e == "EXT_lightmap";
            if !MATERIAL_EXTENSIONS_DRAWN.contains(&e.as_str()) && !own && !extensions.contains(e) {
                extensions.push(e.clone());
            }
        }
    }
    for e in extensions {
        let users: Vec<String> = materials
            .iter()
            .enumerate()
            .filter(|(_, m)| m.pointer(&format!("/extensions/{e}")).is_some())
            .map(|(i, m)| label(Owner::Material, i, m))
            .collect();
        lines.push(line(&e, &users, "the core material is drawn"));
        covered.push(e);
    }
    // Textures on TEXCOORD_2 and up: kiln's primitives carry TEXCOORD_0 and _1 only.
    for (slot, pointer) in TEXTURE_SLOTS {
        let users: Vec<String> = materials
            .iter()
            .enumerate()
            .filter(|(_, m)| m.pointer(pointer).is_some_and(|t| tex_coord(t) >= 2))
            .map(|(i, m)| label(Owner::Material, i, m))
            .collect();
        if !users.is_empty() {
            lines.push(line(
                &format!("a {slot} on TEXCOORD_2 or up"),
                &users,
                "kiln reads TEXCOORD_0 and _1 only; the texture is left out",
            ));
        }
    }
    (lines, covered)
}

/// A texture on TEXCOORD_2 or up is left out (see [`not_drawn`]) where the primitives that use
/// its material have that set; a primitive without it makes the file wrong, as with any set.
pub(super) fn check_high_tex_coords(json: &Value) -> Result<(), String> {
    let materials = json.get("materials").and_then(Value::as_array).map(Vec::as_slice).unwrap_or(&[]);
    for (mi, mesh) in json.get("meshes").and_then(Value::as_array).into_iter().flatten().enumerate() {
        for (pi, p) in mesh["primitives"].as_array().into_iter().flatten().enumerate() {
            let Some(m) = p.get("material").and_then(Value::as_u64).and_then(|m| materials.get(m as usize)) else { continue };
            for (_, pointer) in TEXTURE_SLOTS {
                let Some(set) = m.pointer(pointer).map(tex_coord).filter(|&n| n >= 2) else { continue };
                if p.pointer(&format!("/attributes/TEXCOORD_{set}")).is_none() {
                    return Err(format!("mesh {mi} primitive {pi}: its material samples TEXCOORD_{set} which the primitive lacks"));
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn each_feature_is_one_line_naming_its_users() {
        let d = json!({
            "materials": [
                {"name": "Rock", "occlusionTexture": {"index": 0}, "extensions": {"KHR_materials_clearcoat": {}}},
                {"occlusionTexture": {"index": 0}, "pbrMetallicRoughness": {"roughnessFactor": 0.2, "baseColorTexture": {"index": 0, "texCoord": 2}}},
                {"extensions": {"KHR_materials_unlit": {}, "KHR_materials_emissive_strength": {"emissiveStrength": 2}}}
            ],
            "meshes": [{"primitives": [{"attributes": {}}]}, {"name": "Face", "primitives": [{"attributes": {}, "targets": [{}]}]}]
        });
        let (lines, covered) = not_drawn(&d);
        // Occlusion, metal and roughness are drawn (the light model's specular and ambient),
        // and so are morph targets.
        assert_eq!(lines.len(), 2, "{lines:#?}");
        assert!(lines[0].starts_with("not drawn: KHR_materials_clearcoat (material 0 \"Rock\")"), "{}", lines[0]);
        assert!(lines[1].starts_with("not drawn: a baseColorTexture on TEXCOORD_2 or up (material 1)"), "{}", lines[1]);
        assert_eq!(covered, ["KHR_materials_clearcoat"]);
        assert!(not_drawn(&json!({"materials": [{}], "meshes": []})).0.is_empty(), "a plain file warns of nothing");
    }
}
