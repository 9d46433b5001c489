//! Rewritten primitives: their attributes and indices as new accessors in BIN, replacing the
//! input's, and morph targets dropped where the vertex count changed or the bake flattened
//! the mesh at its default weights.

use super::check::check_primitive;
use super::format::{ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER, FLOAT, UNSIGNED_INT, UNSIGNED_SHORT};
use super::json::{accessor_refs, index_of, obj};
use super::writer::Writer;
use crate::error::BakeError;
use kiln_scene::Primitive;
use serde_json::{json, Map, Value};
use std::collections::{BTreeMap, BTreeSet};

impl Writer {
    /// Replaces the attributes and indices of the rewritten primitives with new accessors.
    /// Returns the accessors the old attributes, indices and dropped targets used.
    pub fn rewrite_primitives(&mut self, primitives: &BTreeMap<(usize, usize), Primitive>) -> Result<BTreeSet<usize>, BakeError> {
        let mut drop_morphs = BTreeSet::new();
        let mut replaced = BTreeSet::new();
        for (&(m, p), prim) in primitives {
            let problem = |cause: String| BakeError::RewrittenPrimitive { mesh: m, primitive: p, cause };
            let file_p = self.file_primitive(m, p).ok_or_else(|| problem("the input has no such primitive".into()))?;
            let n = prim.positions.len();
            check_primitive(prim).map_err(problem)?;
            let old_count = self.doc["meshes"][m]["primitives"][file_p]
                .pointer("/attributes/POSITION")
                .and_then(|a| index_of(Some(a)))
                .and_then(|a| self.doc["accessors"].get(a))
                .and_then(|a| index_of(a.get("count")));
            let has_targets = self.doc["meshes"][m]["primitives"][file_p].get("targets").is_some();
            // A static mesh baked at morph weights that are not all 0 comes without its
            // targets (`kiln_scene::morph_static_meshes`): it is written in that shape.
            if has_targets && (old_count != Some(n) || prim.targets.is_empty()) {
                drop_morphs.insert(m);
            }
            let mut old = json!({"meshes": [{"primitives": [self.doc["meshes"][m]["primitives"][file_p].clone()]}]});
            accessor_refs(&mut old, |a| replaced.extend(index_of(Some(&*a))));
            let attributes = self.write_attributes(prim);
            let indices = self.write_indices(&prim.indices, n);
            let target = obj(&mut self.doc["meshes"][m]["primitives"][file_p]);
            target.insert("attributes".into(), attributes);
            target.insert("indices".into(), indices.into());
            target.remove("mode"); // triangles
            if let Some(exts) = target.get_mut("extensions").and_then(Value::as_object_mut) {
                // It would decode to the old geometry.
                exts.remove("KHR_draco_mesh_compression");
            }
        }
        for m in drop_morphs {
            self.drop_morph_targets(m);
        }
        Ok(replaced)
    }

    /// Gives each primitive in `keys` a single-sided copy of its material (one copy per
    /// material): their back faces are triangles of their own now.
    pub fn single_sided_copies(&mut self, keys: &BTreeSet<(usize, usize)>) -> Result<(), BakeError> {
        let mut copies: BTreeMap<Option<usize>, usize> = BTreeMap::new();
        for &(m, p) in keys {
            let problem = |cause: String| BakeError::RewrittenPrimitive { mesh: m, primitive: p, cause };
            let file_p = self.file_primitive(m, p).ok_or_else(|| problem("the input has no such primitive".into()))?;
            let material = index_of(self.doc["meshes"][m]["primitives"][file_p].get("material"));
            let copy = match copies.get(&material) {
                Some(&c) => c,
                None => {
                    let mut copy = match material {
                        Some(i) => self
                            .doc
                            .get("materials")
                            .and_then(|a| a.get(i))
                            .cloned()
                            .ok_or_else(|| problem(format!("material {i} does not exist")))?,
                        None => json!({}),
                    };
                    let name = copy.get("name").and_then(Value::as_str).unwrap_or("default").to_string();
                    copy["name"] = format!("{name} (sides baked apart)").into();
                    copy["doubleSided"] = false.into();
                    let all = obj(&mut self.doc).entry("materials").or_insert_with(|| json!([]));
                    let all = all.as_array_mut().ok_or_else(|| problem("materials is not an array".into()))?;
                    all.push(copy);
                    copies.insert(material, all.len() - 1);
                    all.len() - 1
                }
            };
            obj(&mut self.doc["meshes"][m]["primitives"][file_p]).insert("material".into(), copy.into());
        }
        Ok(())
    }

    /// The file's index of `Scene::meshes[m].primitives[p]`: the importer skips point and line
    /// primitives.
    fn file_primitive(&self, m: usize, p: usize) -> Option<usize> {
        let prims = self.doc.get("meshes")?.get(m)?.get("primitives")?.as_array()?;
        prims.iter().enumerate().filter(|(_, prim)| !matches!(prim.get("mode").and_then(Value::as_u64), Some(0..=3))).nth(p).map(|(i, _)| i)
    }

    fn write_attributes(&mut self, prim: &Primitive) -> Value {
        let n = prim.positions.len();
        let mut attributes = Map::new();
        let (mut min, mut max) = (prim.positions[0], prim.positions[0]);
        for &p in &prim.positions {
            min = min.min(p);
            max = max.max(p);
        }
        let f64s = |v: glam::Vec3| v.to_array().map(|f| f as f64).to_vec();
        let pos = self.float_accessor(prim.positions.iter().flat_map(|v| v.to_array()), n, "VEC3", Some((f64s(min), f64s(max))));
        attributes.insert("POSITION".into(), pos.into());
        // The validator wants unit normals and tangents, and tangent w = ±1.
        let normals = prim.normals.iter().flat_map(|v| v.normalize_or(glam::Vec3::Y).to_array());
        attributes.insert("NORMAL".into(), self.float_accessor(normals, n, "VEC3", None).into());
        if let Some(t) = &prim.tangents {
            let tangents = t.iter().flat_map(|t| {
                let xyz = t.truncate().normalize_or(glam::Vec3::X);
                xyz.extend(if t.w < 0.0 { -1.0 } else { 1.0 }).to_array()
            });
            attributes.insert("TANGENT".into(), self.float_accessor(tangents, n, "VEC4", None).into());
        }
        for (set, uv) in [(0, &prim.uv0), (1, &prim.uv1)] {
            if let Some(uv) = uv {
                let a = self.float_accessor(uv.iter().flat_map(|v| v.to_array()), n, "VEC2", None);
                attributes.insert(format!("TEXCOORD_{set}"), a.into());
            }
        }
        // glTF numbers TEXCOORD_n from 0 without gaps: a primitive that had no UVs gets its
        // lightmap UVs as TEXCOORD_0 too (the same accessor; no texture of its reads them).
        if prim.uv0.is_none() {
            if let Some(a) = attributes.get("TEXCOORD_1").cloned() {
                attributes.insert("TEXCOORD_0".into(), a);
            }
        }
        if let Some(c) = &prim.colors {
            let a = self.float_accessor(c.iter().flat_map(|v| v.to_array()), n, "VEC4", None);
            attributes.insert("COLOR_0".into(), a.into());
        }
        if let Some(inf) = &prim.influences {
            const SLOTS: usize = kiln_scene::MAX_INFLUENCES;
            let sets = if inf.max_used > 4 { 2 } else { 1 };
            for set in 0..sets {
                let slots = |v: usize| v * SLOTS + set * 4..v * SLOTS + set * 4 + 4;
                let joints: Vec<u8> =
                    (0..n).flat_map(|v| inf.joints[slots(v)].iter().flat_map(|j| j.to_le_bytes()).collect::<Vec<_>>()).collect();
                let view = self.push_view(&joints, Some(ARRAY_BUFFER));
                let a = self.push_accessor(json!({"bufferView": view, "componentType": UNSIGNED_SHORT, "count": n, "type": "VEC4"}));
                attributes.insert(format!("JOINTS_{set}"), a.into());
                let weights = (0..n).flat_map(|v| inf.weights[slots(v)].to_vec());
                let a = self.float_accessor(weights, n, "VEC4", None);
                attributes.insert(format!("WEIGHTS_{set}"), a.into());
            }
        }
        Value::Object(attributes)
    }

    fn float_accessor(
        &mut self,
        values: impl Iterator<Item = f32>,
        count: usize,
        ty: &str,
        min_max: Option<(Vec<f64>, Vec<f64>)>,
    ) -> usize {
        let bytes: Vec<u8> = values.flat_map(f32::to_le_bytes).collect();
        let view = self.push_view(&bytes, Some(ARRAY_BUFFER));
        let mut a = json!({"bufferView": view, "componentType": FLOAT, "count": count, "type": ty});
        if let Some((min, max)) = min_max {
            a["min"] = min.into();
            a["max"] = max.into();
        }
        self.push_accessor(a)
    }

    fn write_indices(&mut self, indices: &[u32], vertices: usize) -> usize {
        // A primitive the importer left without triangles (every one zero-area) still has its
        // vertices and its lightmap UVs, as every primitive of a lightmapped mesh must; glTF has
        // no empty accessor, so it gets one degenerate triangle, which draws nothing and which
        // the importer drops again.
        let indices = if indices.is_empty() { &[0, 0, 0][..] } else { indices };
        let (bytes, ty): (Vec<u8>, u32) = if vertices < 65536 {
            (indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect(), UNSIGNED_SHORT)
        } else {
            (indices.iter().flat_map(|&i| i.to_le_bytes()).collect(), UNSIGNED_INT)
        };
        let view = self.push_view(&bytes, Some(ELEMENT_ARRAY_BUFFER));
        self.push_accessor(json!({"bufferView": view, "componentType": ty, "count": indices.len(), "type": "SCALAR"}))
    }

    /// Drops mesh `m`'s morph targets everywhere they are named: every primitive's targets,
    /// the mesh's and its nodes' default weights, and animation channels of those weights
    /// (animations left without channels go too).
    fn drop_morph_targets(&mut self, m: usize) {
        if let Some(prims) = self.doc["meshes"][m].get_mut("primitives").and_then(Value::as_array_mut) {
            for p in prims {
                obj(p).remove("targets");
            }
        }
        obj(&mut self.doc["meshes"][m]).remove("weights");
        let mut nodes = BTreeSet::new();
        if let Some(all) = self.doc.get_mut("nodes").and_then(Value::as_array_mut) {
            for (i, n) in all.iter_mut().enumerate() {
                if index_of(n.get("mesh")) == Some(m) {
                    obj(n).remove("weights");
                    nodes.insert(i);
                }
            }
        }
        if let Some(anims) = self.doc.get_mut("animations").and_then(Value::as_array_mut) {
            for a in anims.iter_mut() {
                if let Some(channels) = a.get_mut("channels").and_then(Value::as_array_mut) {
                    channels.retain(|c| {
                        let t = c.get("target");
                        let weights = t.and_then(|t| t.get("path")).and_then(Value::as_str) == Some("weights");
                        !(weights && index_of(t.and_then(|t| t.get("node"))).is_some_and(|n| nodes.contains(&n)))
                    });
                }
            }
            anims.retain(|a| a.get("channels").and_then(Value::as_array).is_some_and(|c| !c.is_empty()));
        }
    }
}
