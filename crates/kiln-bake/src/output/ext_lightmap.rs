//! The draft `EXT_lightmap` (docs/FORMAT.md, "EXT_lightmap"): per lightmapped material, one
//! texture of linear irradiance, 8-bit normalised, its scale in `intensity`, read through
//! `TEXCOORD_1` with the node's atlas placement as `KHR_texture_transform`.
//!
//! The draft is material-level (Mozilla Hubs' `MOZ_lightmap` of `{index, texCoord,
//! intensity}`), while kiln places each node on its page with a scale-offset of its own. So
//! every lightmapped node gets materials of its own: a material only that node uses carries
//! the extension itself; one shared with other nodes is copied for it (" (lightmap of node
//! N)"), and a mesh other nodes also use is copied (same accessors, so no new bytes).

use super::format::{rgbm_range_of, BakeOutput};
use super::json::{arr, index_of, obj};
use super::writer::Writer;
use crate::error::BakeError;
use serde_json::{json, Value};
use std::collections::{BTreeMap, BTreeSet};

/// The draft extension's name.
pub const EXT_LIGHTMAP: &str = "EXT_lightmap";
const TEXTURE_TRANSFORM: &str = "KHR_texture_transform";
// glTF sampler enums: LINEAR, CLAMP_TO_EDGE.
const LINEAR: u32 = 9729;
const CLAMP_TO_EDGE: u32 = 33071;

/// Which lightmap encodings `kiln bake` writes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LightmapFormat {
    /// kiln's own `KILN_lightmaps` (RGBM, every layer and world map): the file kiln wrote
    /// before `EXT_lightmap` existed, byte for byte.
    #[default]
    Rgbm,
    /// Only the draft `EXT_lightmap` (one composite map per page): for web engines; kiln's
    /// own renderers then draw the file unbaked.
    Ext,
    /// Both.
    Both,
}

impl LightmapFormat {
    /// Whether `KILN_lightmaps` is written.
    pub fn rgbm(self) -> bool {
        self != LightmapFormat::Ext
    }
    /// Whether `EXT_lightmap` is written.
    pub fn ext(self) -> bool {
        self != LightmapFormat::Rgbm
    }
}

/// The light static surfaces show, per page: every layer summed (the baked layer and each
/// mixed light's direct light), linear E/π.
pub fn composite_pages(out: &BakeOutput) -> Vec<Vec<[f32; 3]>> {
    (0..out.page_sizes.len())
        .map(|p| {
            let (w, h) = out.page_sizes[p];
            let mut sum = vec![[0.0f32; 3]; (w * h) as usize];
            for (_, pages) in &out.layers {
                for (s, t) in sum.iter_mut().zip(pages.get(p).into_iter().flatten()) {
                    for c in 0..3 {
                        s[c] += t[c];
                    }
                }
            }
            sum
        })
        .collect()
}

/// One page as `EXT_lightmap` data: RGB8 bytes of E/π / `scale` (rounded, clamped to 0..255)
/// and `scale`, the page's brightest channel ([`rgbm_range_of`]), so that
/// irradiance = byte / 255 · π · scale.
pub fn normalise(texels: &[[f32; 3]]) -> (Vec<u8>, f32) {
    let scale = rgbm_range_of(texels);
    let byte = |c: f32| if c.is_finite() { (c / scale * 255.0).round().clamp(0.0, 255.0) as u8 } else { 0 };
    (texels.iter().flat_map(|t| t.map(byte)).collect(), scale)
}

/// Writes each page as an image and texture and puts `EXT_lightmap` on the materials of every
/// lightmapped node (after `place_instances` checked them); lists the extensions as used.
pub(super) fn write(w: &mut Writer, out: &BakeOutput) -> Result<(), BakeError> {
    if out.instances.is_empty() {
        return Ok(());
    }
    let sampler = {
        let all = arr(&mut w.doc, "samplers");
        all.push(json!({"magFilter": LINEAR, "minFilter": LINEAR, "wrapS": CLAMP_TO_EDGE, "wrapT": CLAMP_TO_EDGE,
                        "name": "EXT_lightmap"}));
        all.len() - 1
    };
    let mut pages = Vec::new();
    for (p, texels) in composite_pages(out).iter().enumerate() {
        let (width, height) = out.page_sizes[p];
        let (rgb, scale) = normalise(texels);
        let image = w.push_png(super::pages::png(&rgb, width, height, image::ExtendedColorType::Rgb8)?, &format!("EXT_lightmap page {p}"));
        let textures = arr(&mut w.doc, "textures");
        textures.push(json!({"sampler": sampler, "source": image, "name": format!("EXT_lightmap page {p}")}));
        pages.push((textures.len() - 1, scale));
    }
    let mut uses = Uses::of(&w.doc, out.instances.iter().map(|i| i.node).collect());
    for inst in &out.instances {
        let (texture, scale) = pages[inst.page];
        let so = inst.scale_offset.to_array().map(|f| f as f64);
        let mut info = json!({"index": texture, "texCoord": 1, "intensity": (std::f64::consts::PI * scale as f64)});
        if so != [1.0, 1.0, 0.0, 0.0] {
            info["extensions"] = json!({TEXTURE_TRANSFORM: {"offset": [so[2], so[3]], "scale": [so[0], so[1]]}});
        }
        let mesh = own_mesh(&mut w.doc, &mut uses, inst.node)?;
        let count = w.doc["meshes"][mesh]["primitives"].as_array().map_or(0, Vec::len);
        let mut copies: BTreeMap<Option<usize>, usize> = BTreeMap::new();
        for p in 0..count {
            let material = index_of(w.doc["meshes"][mesh]["primitives"][p].get("material"));
            let target = match copies.get(&material) {
                Some(&m) => m,
                None => {
                    let m = own_material(&mut w.doc, &uses, material, inst.node)?;
                    let exts = obj(&mut w.doc["materials"][m]).entry("extensions").or_insert_with(|| json!({}));
                    obj(exts).insert(EXT_LIGHTMAP.into(), info.clone());
                    copies.insert(material, m);
                    m
                }
            };
            obj(&mut w.doc["meshes"][mesh]["primitives"][p]).insert("material".into(), target.into());
        }
    }
    let used = arr(&mut w.doc, "extensionsUsed");
    for name in [EXT_LIGHTMAP, TEXTURE_TRANSFORM] {
        if !used.iter().any(|e| e == name) {
            used.push(name.into());
        }
    }
    Ok(())
}

/// Which nodes use each mesh and each material (through their mesh), as the input had them.
struct Uses {
    mesh_nodes: BTreeMap<usize, BTreeSet<usize>>,
    material_nodes: BTreeMap<usize, BTreeSet<usize>>,
    /// The meshes as they were, for copies.
    meshes: Value,
    lightmapped: BTreeSet<usize>,
    /// Meshes a lightmapped node has made its own.
    taken: BTreeSet<usize>,
}

impl Uses {
    fn of(doc: &Value, lightmapped: BTreeSet<usize>) -> Self {
        let mut mesh_nodes: BTreeMap<usize, BTreeSet<usize>> = BTreeMap::new();
        let mut material_nodes: BTreeMap<usize, BTreeSet<usize>> = BTreeMap::new();
        for (n, node) in doc.get("nodes").and_then(Value::as_array).into_iter().flatten().enumerate() {
            let Some(m) = index_of(node.get("mesh")) else { continue };
            mesh_nodes.entry(m).or_default().insert(n);
            let prims = doc.pointer(&format!("/meshes/{m}/primitives")).and_then(Value::as_array);
            for material in prims.into_iter().flatten().filter_map(|p| index_of(p.get("material"))) {
                material_nodes.entry(material).or_default().insert(n);
            }
        }
        let meshes = doc.get("meshes").cloned().unwrap_or(Value::Null);
        Self { mesh_nodes, material_nodes, meshes, lightmapped, taken: BTreeSet::new() }
    }
}

fn only(users: Option<&BTreeSet<usize>>, node: usize) -> bool {
    users.is_some_and(|u| u.len() == 1 && u.contains(&node))
}

/// The mesh `node` draws, copied for it when other nodes draw it too (the first lightmapped
/// node keeps it when every node that draws it is lightmapped).
fn own_mesh(doc: &mut Value, uses: &mut Uses, node: usize) -> Result<usize, BakeError> {
    let mesh =
        index_of(doc["nodes"][node].get("mesh")).ok_or_else(|| BakeError::Inconsistent(format!("lightmapped node {node} has no mesh")))?;
    let users = uses.mesh_nodes.get(&mesh);
    if users.is_some_and(|u| u.is_subset(&uses.lightmapped)) && uses.taken.insert(mesh) {
        return Ok(mesh);
    }
    let mut copy = uses.meshes[mesh].clone();
    let name = copy.get("name").and_then(Value::as_str).unwrap_or("mesh").to_string();
    copy["name"] = format!("{name} (lightmap of node {node})").into();
    let meshes = arr(doc, "meshes");
    meshes.push(copy);
    let copy = meshes.len() - 1;
    doc["nodes"][node]["mesh"] = copy.into();
    Ok(copy)
}

/// The material `node` can carry its lightmap on: `material` itself when only that node uses
/// it, else a copy (the glTF default material, `None`, is always a new one).
fn own_material(doc: &mut Value, uses: &Uses, material: Option<usize>, node: usize) -> Result<usize, BakeError> {
    let original = match material {
        Some(m) if only(uses.material_nodes.get(&m), node) => return Ok(m),
        Some(m) => doc
            .pointer(&format!("/materials/{m}"))
            .cloned()
            .ok_or_else(|| BakeError::Inconsistent(format!("material {m} does not exist")))?,
        None => json!({"name": "default"}),
    };
    let mut copy = original;
    let name = copy.get("name").and_then(Value::as_str).unwrap_or("material").to_string();
    copy["name"] = format!("{name} (lightmap of node {node})").into();
    let materials = arr(doc, "materials");
    materials.push(copy);
    Ok(materials.len() - 1)
}

#[cfg(test)]
mod tests {
    use super::normalise;

    /// The brightest channel is 255 and the scale is exactly its value; every channel is the
    /// nearest of 256 steps of the scale (so dim light loses range: 1% of the scale is 2 or 3).
    #[test]
    fn normalised_bytes_round_to_the_nearest_step_of_the_page_scale() {
        let texels = [[100.0, 50.0, 0.0], [1.0, 0.5, 0.196], [f32::NAN, -1.0, 200.0]];
        let (rgb, scale) = normalise(&texels);
        assert_eq!(scale, 200.0);
        assert_eq!(rgb, vec![128, 64, 0, 1, 1, 0, 0, 0, 255]);
        for (t, b) in texels.iter().flatten().zip(&rgb) {
            if t.is_finite() && *t >= 0.0 {
                assert!((*b as f32 / 255.0 * scale - t).abs() <= 0.5 * scale / 255.0 + 1e-4, "{t} -> {b}");
            }
        }
    }
}
