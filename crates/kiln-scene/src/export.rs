//! Writes a [`Scene`] as a self-contained .glb: what `kiln demo` builds in code becomes a file
//! that `kiln bake` and any other glTF tool can read. Meshes, materials (base colour,
//! emission, alpha mode, double-sidedness, metal and roughness, and their textures as PNG
//! with `KHR_texture_transform`), nodes, skins, animations and `KHR_lights_punctual` lights
//! (with kiln's extras) round-trip through the importer.

use crate::{AlphaMode, AnimatedPath, Filter, Interpolation, LightKind, LightMode, Scene, TextureRef, Wrap};
use serde_json::{json, Value};

struct Bin {
    data: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Bin {
    fn push(&mut self, bytes: &[u8], target: Option<u32>) -> usize {
        while !self.data.len().is_multiple_of(4) {
            self.data.push(0);
        }
        let mut view = json!({"buffer": 0, "byteOffset": self.data.len(), "byteLength": bytes.len()});
        if let Some(t) = target {
            view["target"] = t.into();
        }
        self.data.extend_from_slice(bytes);
        self.views.push(view);
        self.views.len() - 1
    }

    fn floats(&mut self, v: &[f32], n: usize, minmax: bool, target: Option<u32>) -> usize {
        let bytes: Vec<u8> = v.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.push(&bytes, target);
        let ty = match n {
            1 => "SCALAR",
            2 => "VEC2",
            3 => "VEC3",
            4 => "VEC4",
            _ => "MAT4",
        };
        let mut acc = json!({"bufferView": view, "componentType": 5126, "count": v.len() / n, "type": ty});
        if minmax && !v.is_empty() {
            let mut lo = vec![f32::INFINITY; n];
            let mut hi = vec![f32::NEG_INFINITY; n];
            for c in v.chunks_exact(n) {
                for k in 0..n {
                    lo[k] = lo[k].min(c[k]);
                    hi[k] = hi[k].max(c[k]);
                }
            }
            acc["min"] = lo.into();
            acc["max"] = hi.into();
        }
        self.accessors.push(acc);
        self.accessors.len() - 1
    }

    fn u16s(&mut self, v: &[u16], ty: &str, target: Option<u32>) -> usize {
        let bytes: Vec<u8> = v.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.push(&bytes, target);
        let n = if ty == "VEC4" { 4 } else { 1 };
        self.accessors.push(json!({"bufferView": view, "componentType": 5123, "count": v.len() / n, "type": ty}));
        self.accessors.len() - 1
    }

    fn u32s(&mut self, v: &[u32]) -> usize {
        let bytes: Vec<u8> = v.iter().flat_map(|f| f.to_le_bytes()).collect();
        let view = self.push(&bytes, Some(34963));
        self.accessors.push(json!({"bufferView": view, "componentType": 5125, "count": v.len(), "type": "SCALAR"}));
        self.accessors.len() - 1
    }
}

/// The scene as GLB bytes.
pub fn to_glb(scene: &Scene) -> Vec<u8> {
    let mut bin = Bin { data: Vec::new(), views: Vec::new(), accessors: Vec::new() };
    let flat2 = |v: &[glam::Vec2]| v.iter().flat_map(|x| x.to_array()).collect::<Vec<f32>>();
    let flat3 = |v: &[glam::Vec3]| v.iter().flat_map(|x| x.to_array()).collect::<Vec<f32>>();
    let meshes: Vec<Value> = scene
        .meshes
        .iter()
        .map(|m| {
            let prims: Vec<Value> = m
                .primitives
                .iter()
                .map(|p| {
                    let mut attrs = serde_json::Map::new();
                    attrs.insert("POSITION".into(), bin.floats(&flat3(&p.positions), 3, true, Some(34962)).into());
                    attrs.insert("NORMAL".into(), bin.floats(&flat3(&p.normals), 3, false, Some(34962)).into());
                    if let Some(uv) = &p.uv0 {
                        attrs.insert("TEXCOORD_0".into(), bin.floats(&flat2(uv), 2, false, Some(34962)).into());
                    }
                    if let Some(uv) = &p.uv1 {
                        attrs.insert("TEXCOORD_1".into(), bin.floats(&flat2(uv), 2, false, Some(34962)).into());
                    }
                    if let Some(c) = &p.colors {
                        let f: Vec<f32> = c.iter().flat_map(|x| x.to_array()).collect();
                        attrs.insert("COLOR_0".into(), bin.floats(&f, 4, false, Some(34962)).into());
                    }
                    if let Some(inf) = &p.influences {
                        // Two sets of four: kiln keeps at most eight influences.
                        for set in 0..(inf.max_used.div_ceil(4)).max(1) {
                            let (mut j, mut w) = (Vec::new(), Vec::new());
                            for v in 0..p.positions.len() {
                                for k in set * 4..set * 4 + 4 {
                                    j.push(inf.joints[v * crate::MAX_INFLUENCES + k]);
                                    w.push(inf.weights[v * crate::MAX_INFLUENCES + k]);
                                }
                            }
                            attrs.insert(format!("JOINTS_{set}"), bin.u16s(&j, "VEC4", Some(34962)).into());
                            attrs.insert(format!("WEIGHTS_{set}"), bin.floats(&w, 4, false, Some(34962)).into());
                        }
                    }
                    let indices = if p.positions.len() <= 1 << 16 {
                        let i: Vec<u16> = p.indices.iter().map(|&i| i as u16).collect();
                        bin.u16s(&i, "SCALAR", Some(34963))
                    } else {
                        bin.u32s(&p.indices)
                    };
                    let mut prim = json!({"attributes": attrs, "indices": indices});
                    if let Some(m) = p.material {
                        prim["material"] = m.into();
                    }
                    if !p.targets.is_empty() {
                        prim["targets"] = p.targets.iter().map(|t| morph_target(&mut bin, t)).collect::<Vec<_>>().into();
                    }
                    prim
                })
                .collect();
            let mut mesh = json!({"primitives": prims});
            if !m.weights.is_empty() {
                mesh["weights"] = m.weights.clone().into();
            }
            if let Some(n) = &m.name {
                mesh["name"] = n.clone().into();
            }
            mesh
        })
        .collect();
    let materials: Vec<Value> = scene
        .materials
        .iter()
        .map(|m| {
            let mut v = json!({"pbrMetallicRoughness": {"baseColorFactor": m.base_color.to_array(), "metallicFactor": m.metallic}});
            if m.roughness != 1.0 {
                v["pbrMetallicRoughness"]["roughnessFactor"] = m.roughness.into();
            }
            if let Some(n) = &m.name {
                v["name"] = n.clone().into();
            }
            let e = m.emissive;
            if e.max_element() > 0.0 {
                // emissiveFactor is limited to 1; the rest goes into the strength extension.
                let strength = e.max_element().max(1.0);
                v["emissiveFactor"] = (e / strength).to_array().to_vec().into();
                if strength > 1.0 {
                    v["extensions"] = json!({"KHR_materials_emissive_strength": {"emissiveStrength": strength}});
                }
            }
            match m.alpha_mode {
                AlphaMode::Opaque => {}
                AlphaMode::Mask(c) => {
                    v["alphaMode"] = "MASK".into();
                    v["alphaCutoff"] = c.into();
                }
                AlphaMode::Blend => v["alphaMode"] = "BLEND".into(),
            }
            if m.double_sided {
                v["doubleSided"] = true.into();
            }
            if let Some(t) = &m.base_color_texture {
                v["pbrMetallicRoughness"]["baseColorTexture"] = texture_info(t);
            }
            if let Some(t) = &m.metallic_roughness_texture {
                v["pbrMetallicRoughness"]["metallicRoughnessTexture"] = texture_info(t);
            }
            if let Some(t) = &m.normal_texture {
                v["normalTexture"] = texture_info(t);
                v["normalTexture"]["scale"] = m.normal_scale.into();
            }
            if let Some(t) = &m.occlusion_texture {
                v["occlusionTexture"] = texture_info(t);
                v["occlusionTexture"]["strength"] = m.occlusion_strength.into();
            }
            if let Some(t) = &m.emissive_texture {
                v["emissiveTexture"] = texture_info(t);
            }
            v
        })
        .collect();
    let (images, samplers, textures) = texture_lists(scene, &mut bin);
    let nodes: Vec<Value> = scene
        .nodes
        .iter()
        .map(|n| {
            let mut v = json!({
                "translation": n.trs.translation.to_array(),
                "rotation": n.trs.rotation.to_array(),
                "scale": n.trs.scale.to_array(),
            });
            if let Some(name) = &n.name {
                v["name"] = name.clone().into();
            }
            if !n.children.is_empty() {
                v["children"] = n.children.clone().into();
            }
            if let Some(m) = n.mesh {
                v["mesh"] = m.into();
            }
            if let Some(s) = n.skin {
                v["skin"] = s.into();
            }
            if let Some(w) = &n.weights {
                v["weights"] = w.clone().into();
            }
            if let Some(l) = n.light {
                v["extensions"] = json!({"KHR_lights_punctual": {"light": l}});
            }
            if n.marked_dynamic {
                v["extras"] = json!({"dynamic": true});
            }
            if n.marked_probe {
                v["extras"]["kiln_probe"] = true.into();
            }
            if n.marked_reflection_probe {
                v["extras"]["kiln_reflection_probe"] = true.into();
            }
            v
        })
        .collect();
    let skins: Vec<Value> = scene
        .skins
        .iter()
        .map(|s| {
            let m: Vec<f32> = s.inverse_bind.iter().flat_map(|m| m.to_cols_array()).collect();
            let acc = bin.floats(&m, 16, false, None);
            let mut v = json!({"joints": s.joints, "inverseBindMatrices": acc});
            if let Some(k) = s.skeleton {
                v["skeleton"] = k.into();
            }
            v
        })
        .collect();
    let animations: Vec<Value> = scene
        .animations
        .iter()
        .map(|a| {
            let (mut samplers, mut channels) = (Vec::new(), Vec::new());
            for c in &a.channels {
                let input = bin.floats(&c.times, 1, true, None);
                // Weights are scalars, one per target per keyframe (glTF 3.11.2).
                let n = if c.path == AnimatedPath::Weights { 1 } else { c.components() };
                let output = bin.floats(&c.values, n, false, None);
                let interpolation = match c.interpolation {
                    Interpolation::Step => "STEP",
                    Interpolation::Linear => "LINEAR",
                    Interpolation::CubicSpline => "CUBICSPLINE",
                };
                samplers.push(json!({"input": input, "output": output, "interpolation": interpolation}));
                let path = match c.path {
                    AnimatedPath::Translation => "translation",
                    AnimatedPath::Rotation => "rotation",
                    AnimatedPath::Scale => "scale",
                    AnimatedPath::Weights => "weights",
                };
                channels.push(json!({"sampler": samplers.len() - 1, "target": {"node": c.node, "path": path}}));
            }
            let mut v = json!({"samplers": samplers, "channels": channels});
            if let Some(n) = &a.name {
                v["name"] = n.clone().into();
            }
            v
        })
        .collect();
    let lights: Vec<Value> = scene
        .lights
        .iter()
        .map(|l| {
            let mut v = json!({"color": l.color.to_array(), "intensity": l.intensity});
            match l.kind {
                LightKind::Point => v["type"] = "point".into(),
                LightKind::Directional => v["type"] = "directional".into(),
                LightKind::Spot { inner_cone, outer_cone } => {
                    v["type"] = "spot".into();
                    v["spot"] = json!({"innerConeAngle": inner_cone, "outerConeAngle": outer_cone});
                }
            }
            if let Some(r) = l.range {
                v["range"] = r.into();
            }
            if let Some(n) = &l.name {
                v["name"] = n.clone().into();
            }
            let mut extras = serde_json::Map::new();
            extras.insert(
                "light_mode".into(),
                match l.mode {
                    LightMode::Baked => "baked",
                    LightMode::Mixed => "mixed",
                    LightMode::Dynamic => "dynamic",
                }
                .into(),
            );
            if let Some([kc, kl, kq]) = l.attenuation {
                extras.insert("constant_attenuation".into(), kc.into());
                extras.insert("linear_attenuation".into(), kl.into());
                extras.insert("quadratic_attenuation".into(), kq.into());
            }
            v["extras"] = extras.into();
            v
        })
        .collect();
    let mut root = json!({
        "asset": {"version": "2.0", "generator": "kiln"},
        "scene": 0,
        "scenes": [{"nodes": scene.roots}],
        "nodes": nodes,
        "meshes": meshes,
        "materials": materials,
        "accessors": bin.accessors,
        "bufferViews": bin.views,
        "buffers": [{"byteLength": bin.data.len()}],
    });
    let mut used = Vec::new();
    if !lights.is_empty() {
        root["extensions"] = json!({"KHR_lights_punctual": {"lights": lights}});
        used.push("KHR_lights_punctual");
    }
    if scene.materials.iter().any(|m| m.emissive.max_element() > 1.0) {
        used.push("KHR_materials_emissive_strength");
    }
    if !textures.is_empty() {
        root["images"] = images.into();
        root["samplers"] = samplers.into();
        root["textures"] = textures.into();
    }
    let slots = |m: &crate::Material| {
        [m.base_color_texture, m.metallic_roughness_texture, m.normal_texture, m.occlusion_texture, m.emissive_texture]
    };
    if scene.materials.iter().flat_map(slots).flatten().any(|t| t.transform.is_some()) {
        used.push("KHR_texture_transform");
    }
    if !used.is_empty() {
        root["extensionsUsed"] = used.into();
    }
    if !skins.is_empty() {
        root["skins"] = skins.into();
    }
    if !animations.is_empty() {
        root["animations"] = animations.into();
    }
    if materials_empty(&root) {
        root.as_object_mut().unwrap().remove("materials");
    }
    glb(&serde_json::to_vec(&root).expect("JSON serialises"), &bin.data)
}

/// A material's textureInfo, with `KHR_texture_transform` where the reference has one (the
/// importer's T * R * S matrix taken apart: its columns are S-scaled rotations, then the offset).
fn texture_info(t: &TextureRef) -> Value {
    let mut v = json!({"index": t.texture});
    if t.tex_coord != 0 {
        v["texCoord"] = t.tex_coord.into();
    }
    if let Some(m) = t.transform {
        let (sx, sy) = (m.x_axis.truncate().length(), m.y_axis.truncate().length());
        let rotation = m.y_axis.x.atan2(m.y_axis.y);
        v["extensions"] = json!({"KHR_texture_transform": {"offset": [m.z_axis.x, m.z_axis.y], "rotation": rotation, "scale": [sx, sy]}});
    }
    v
}

/// glTF's images (PNG in the binary chunk), samplers and textures, one sampler per texture.
fn texture_lists(scene: &Scene, bin: &mut Bin) -> (Vec<Value>, Vec<Value>, Vec<Value>) {
    let images = scene
        .images
        .iter()
        .map(|img| {
            use image::ImageEncoder;
            let mut png = Vec::new();
            image::codecs::png::PngEncoder::new(&mut png)
                .write_image(&img.rgba8, img.width, img.height, image::ExtendedColorType::Rgba8)
                .expect("an RGBA8 image of its own size encodes");
            json!({"bufferView": bin.push(&png, None), "mimeType": "image/png", "name": img.name})
        })
        .collect();
    let filter = |f: Filter| if f == Filter::Nearest { 9728 } else { 9729 };
    let wrap = |w: Wrap| match w {
        Wrap::Repeat => 10497,
        Wrap::MirroredRepeat => 33648,
        Wrap::ClampToEdge => 33071,
    };
    let samplers = scene
        .textures
        .iter()
        .map(|t| {
            let s = t.sampler;
            // NEAREST/LINEAR_MIPMAP_NEAREST/LINEAR: 9984 + 1 (linear within) + 2 (linear between).
            let min = match s.mipmap {
                None => filter(s.min),
                Some(between) => 9984 + (s.min == Filter::Linear) as u32 + 2 * (between == Filter::Linear) as u32,
            };
            json!({"magFilter": filter(s.mag), "minFilter": min, "wrapS": wrap(s.wrap_s), "wrapT": wrap(s.wrap_t)})
        })
        .collect();
    let textures = scene.textures.iter().enumerate().map(|(i, t)| json!({"source": t.image, "sampler": i})).collect();
    (images, samplers, textures)
}

fn materials_empty(root: &Value) -> bool {
    root["materials"].as_array().is_some_and(|m| m.is_empty())
}

/// GLB container: header, JSON chunk padded with spaces, BIN chunk padded with zeros.
fn glb(json: &[u8], bin: &[u8]) -> Vec<u8> {
    let pad = |n: usize| (4 - n % 4) % 4;
    let (jp, bp) = (pad(json.len()), pad(bin.len()));
    let total = 12 + 8 + json.len() + jp + 8 + bin.len() + bp;
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&((json.len() + jp) as u32).to_le_bytes());
    out.extend_from_slice(&0x4E4F_534Au32.to_le_bytes());
    out.extend_from_slice(json);
    out.extend(std::iter::repeat_n(b' ', jp));
    out.extend_from_slice(&((bin.len() + bp) as u32).to_le_bytes());
    out.extend_from_slice(&0x004E_4942u32.to_le_bytes());
    out.extend_from_slice(bin);
    out.extend(std::iter::repeat_n(0u8, bp));
    out
}

/// A morph target's attributes (glTF requires POSITION's min and max).
fn morph_target(bin: &mut Bin, t: &crate::MorphTarget) -> Value {
    let flat = |v: &[glam::Vec3]| v.iter().flat_map(|x| x.to_array()).collect::<Vec<f32>>();
    let mut out = json!({"POSITION": bin.floats(&flat(&t.positions), 3, true, Some(34962))});
    if let Some(n) = &t.normals {
        out["NORMAL"] = bin.floats(&flat(n), 3, false, Some(34962)).into();
    }
    if let Some(x) = &t.tangents {
        out["TANGENT"] = bin.floats(&flat(x), 3, false, Some(34962)).into();
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_demo_scene_round_trips_through_the_importer() {
        let scene = crate::procedural::demo_scene();
        let bytes = to_glb(&scene);
        let back =
            crate::load_from_bytes(&bytes, std::path::Path::new("."), std::path::Path::new("demo.glb"), &Default::default()).unwrap();
        assert_eq!(back.meshes.len(), scene.meshes.len());
        assert_eq!(back.triangle_count(), scene.triangle_count());
        assert_eq!(back.skins.len(), scene.skins.len());
        assert_eq!(back.animations.len(), scene.animations.len());
        assert_eq!(back.light_instances().len(), scene.light_instances().len());
        assert_eq!(back.lights.iter().map(|l| l.mode).collect::<Vec<_>>(), scene.lights.iter().map(|l| l.mode).collect::<Vec<_>>());
        let (a, b) = (scene.bounds(), back.bounds());
        assert!((a.min - b.min).length() < 1e-4 && (a.max - b.max).length() < 1e-4);
        for (m, n) in scene.materials.iter().zip(&back.materials) {
            assert!((m.base_color - n.base_color).length() < 1e-6 && (m.emissive - n.emissive).length() < 1e-4);
        }
    }

    #[test]
    fn authored_surfaces_round_trip_with_their_maps_and_transforms() {
        let scene = crate::showcase::authored_courtyard();
        let back =
            crate::load_from_bytes(&to_glb(&scene), std::path::Path::new("."), std::path::Path::new("c.glb"), &Default::default()).unwrap();
        assert_eq!(back.images, scene.images, "the maps' texels");
        assert_eq!(back.textures, scene.textures);
        for (m, n) in scene.materials.iter().zip(&back.materials) {
            assert_eq!(
                (m.metallic, m.roughness, m.normal_scale, m.occlusion_strength),
                (n.metallic, n.roughness, n.normal_scale, n.occlusion_strength)
            );
            for (a, b) in [
                (m.normal_texture, n.normal_texture),
                (m.metallic_roughness_texture, n.metallic_roughness_texture),
                (m.occlusion_texture, n.occlusion_texture),
            ] {
                assert_eq!(a.map(|t| (t.texture, t.tex_coord)), b.map(|t| (t.texture, t.tex_coord)), "{:?}", m.name);
                let (ta, tb) = (a.and_then(|t| t.transform), b.and_then(|t| t.transform));
                assert_eq!(ta.is_some(), tb.is_some(), "{:?}", m.name);
                if let (Some(ta), Some(tb)) = (ta, tb) {
                    assert!(ta.abs_diff_eq(tb, 1e-5), "{ta} against {tb}");
                }
            }
        }
        // MikkTSpace on the same positions, normals and UVs gives the same tangents.
        let tangents = |s: &Scene| s.meshes.iter().flat_map(|m| &m.primitives).filter_map(|p| p.tangents.clone()).collect::<Vec<_>>();
        assert!(!tangents(&scene).is_empty());
        assert_eq!(tangents(&back), tangents(&scene));
    }

    #[test]
    fn normal_and_occlusion_maps_keep_their_texture_transform_through_the_importer() {
        // The gltf crate reads no KHR_texture_transform on these two: the importer reads it
        // from the JSON (`import::raw_texture_ref`), as the base colour's is read.
        let mut scene = crate::showcase::authored_courtyard();
        let turned = crate::import::texture_transform([0.25, -0.5], 0.7, [3.0, 2.0]);
        let m = scene.materials.iter_mut().find(|m| m.normal_texture.is_some()).expect("a normal-mapped material");
        for t in [&mut m.normal_texture, &mut m.occlusion_texture, &mut m.metallic_roughness_texture].into_iter().flatten() {
            t.transform = Some(turned);
        }
        let back =
            crate::load_from_bytes(&to_glb(&scene), std::path::Path::new("."), std::path::Path::new("c.glb"), &Default::default()).unwrap();
        let n = back.materials.iter().find(|m| m.normal_texture.is_some()).unwrap();
        for t in [n.normal_texture, n.occlusion_texture, n.metallic_roughness_texture] {
            let got = t.and_then(|t| t.transform).expect("the transform read back");
            assert!(got.abs_diff_eq(turned, 1e-5), "{got} against {turned}");
        }
    }

    #[test]
    fn a_rotated_and_offset_texture_transform_round_trips() {
        let m = crate::import::texture_transform([0.25, -0.5], 0.7, [3.0, 2.0]);
        let t = TextureRef { texture: 0, tex_coord: 0, transform: Some(m) };
        let e = &texture_info(&t)["extensions"]["KHR_texture_transform"];
        let f = |k: &str, i: usize| e[k][i].as_f64().unwrap() as f32;
        let back = crate::import::texture_transform(
            [f("offset", 0), f("offset", 1)],
            e["rotation"].as_f64().unwrap() as f32,
            [f("scale", 0), f("scale", 1)],
        );
        assert!(back.abs_diff_eq(m, 1e-6), "{back} against {m}");
    }
}
