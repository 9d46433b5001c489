//! `KILN_lightmaps` (docs/FORMAT.md): the baked lighting of a file written by `kiln bake`, read
//! back into [`BakedLighting`]. The extension is read from the raw JSON (`gltf-json` drops
//! extensions it does not know) and checked as strictly as the rest of the file: every index
//! in range, every field present and of the right type, every image the size its page says.

use crate::{BakedLighting, LayerKind, LightmapLayer, LightmappedInstance, Scene, Sky, WorldMap};
use glam::{Mat4, Vec3, Vec4};
use serde_json::Value;

/// The extension's name, in `extensionsUsed`, at the root and on lightmapped nodes.
pub(crate) const EXTENSION: &str = "KILN_lightmaps";

/// The format version this importer reads.
const VERSION: u64 = 1;

/// Lightmap pages and world maps larger than this a side are refused (as images are).
const MAX_SIDE: u64 = 16384;

/// Reads the root and node `KILN_lightmaps` objects. `None` when the file has none.
/// `images_decoded` says whether `scene.images` hold the decoded images (so their sizes can be
/// checked against the pages) or placeholders (`ImportOptions::skip_images`).
pub(super) fn read(json: &Value, scene: &Scene, images_decoded: bool) -> Result<Option<BakedLighting>, String> {
    let nodes: &[Value] = json.get("nodes").and_then(Value::as_array).map_or(&[], Vec::as_slice);
    let Some(root) = json.get("extensions").and_then(|e| e.get(EXTENSION)) else {
        if let Some(i) = nodes.iter().position(|n| node_ext(n).is_some()) {
            return Err(format!("{EXTENSION}: node {i} is lightmapped but the file has no root {EXTENSION} object"));
        }
        return Ok(None);
    };
    let ctx = Ctx { scene, images_decoded, lights: scene.light_instances().len() };
    let root = object(root, EXTENSION)?;

    let version = integer(root.get("version"), &format!("{EXTENSION}.version"))?;
    if version != VERSION {
        return Err(format!("{EXTENSION} version {version}: kiln reads version {VERSION} only"));
    }

    let encoding = object(field(root, "encoding", EXTENSION)?, &format!("{EXTENSION}.encoding"))?;
    match encoding.get("type").and_then(Value::as_str) {
        Some("RGBM") => {}
        Some(other) => return Err(format!("{EXTENSION}.encoding.type {other:?}: kiln reads \"RGBM\" only")),
        None => return Err(format!("{EXTENSION}.encoding.type is missing or not a string")),
    }
    let rgbm_range = number(encoding.get("range"), &format!("{EXTENSION}.encoding.range"))?;
    if rgbm_range <= 0.0 {
        return Err(format!("{EXTENSION}.encoding.range must be a positive number, not {rgbm_range}"));
    }

    let page_sizes = array(field(root, "pages", EXTENSION)?, &format!("{EXTENSION}.pages"))?
        .iter()
        .enumerate()
        .map(|(p, page)| {
            let what = format!("{EXTENSION}.pages[{p}]");
            let page = object(page, &what)?;
            Ok((side(page.get("width"), &format!("{what}.width"))?, side(page.get("height"), &format!("{what}.height"))?))
        })
        .collect::<Result<Vec<_>, String>>()?;

    let mut layers: Vec<LightmapLayer> = Vec::new();
    for (l, layer) in array(field(root, "layers", EXTENSION)?, &format!("{EXTENSION}.layers"))?.iter().enumerate() {
        let what = format!("{EXTENSION}.layers[{l}]");
        let layer = object(layer, &what)?;
        let kind = match layer.get("kind").and_then(Value::as_str) {
            Some("baked") => LayerKind::Baked,
            Some("light") => LayerKind::Light { light: ctx.light(layer.get("light"), &format!("{what}.light"))? },
            Some(other) => return Err(format!("{what}.kind {other:?}: expected \"baked\" or \"light\"")),
            None => return Err(format!("{what}.kind is missing or not a string")),
        };
        if let Some(first) = layers.iter().position(|x| x.kind == kind) {
            return Err(format!("{what} repeats the kind of layer {first}"));
        }
        let images = array(field(layer, "images", &what)?, &format!("{what}.images"))?;
        if images.len() != page_sizes.len() {
            return Err(format!("{what} has {} page images but the file has {} pages", images.len(), page_sizes.len()));
        }
        let pages = images
            .iter()
            .zip(&page_sizes)
            .enumerate()
            .map(|(p, (img, &size))| ctx.image(Some(img), size, &format!("{what}.images[{p}]")))
            .collect::<Result<Vec<_>, String>>()?;
        let range = own_range(layer.get("range"), rgbm_range, &format!("{what}.range"))?;
        layers.push(LightmapLayer { kind, pages, range });
    }

    let mut world_maps = Vec::new();
    if let Some(maps) = root.get("worldMaps") {
        for (w, map) in array(maps, &format!("{EXTENSION}.worldMaps"))?.iter().enumerate() {
            let what = format!("{EXTENSION}.worldMaps[{w}]");
            let map = object(map, &what)?;
            let light = match map.get("light") {
                None => return Err(format!("{what}.light is missing (null for the combined map)")),
                Some(Value::Null) => None,
                Some(v) => Some(ctx.light(Some(v), &format!("{what}.light"))?),
            };
            let size = (side(map.get("width"), &format!("{what}.width"))?, side(map.get("heightTexels"), &format!("{what}.heightTexels"))?);
            let image = ctx.image(map.get("image"), size, &format!("{what}.image"))?;
            let projection = array(field(map, "projection", &what)?, &format!("{what}.projection"))?;
            if projection.len() != 16 {
                return Err(format!("{what}.projection must hold 16 numbers, not {}", projection.len()));
            }
            let mut m = [0.0f32; 16];
            for (k, v) in projection.iter().enumerate() {
                m[k] = number(Some(v), &format!("{what}.projection[{k}]"))?;
            }
            let height = number(map.get("height"), &format!("{what}.height"))?;
            let range = own_range(map.get("range"), rgbm_range, &format!("{what}.range"))?;
            world_maps.push(WorldMap { light, image, projection: Mat4::from_cols_array(&m), height, range });
        }
    }

    let mut instances = Vec::new();
    for (i, node) in nodes.iter().enumerate() {
        let Some(ext) = node_ext(node) else { continue };
        let what = format!("node {i} {EXTENSION}");
        let ext = object(ext, &what)?;
        let page = integer(ext.get("page"), &format!("{what}.page"))?;
        if page >= page_sizes.len() as u64 {
            return Err(format!("{what}.page: page {page} does not exist (the file has {} pages)", page_sizes.len()));
        }
        let so = ext.get("scaleOffset").and_then(Value::as_array);
        let so = match so.map(|a| a.iter().map(Value::as_f64).collect::<Option<Vec<f64>>>()) {
            Some(Some(v)) if v.len() == 4 && v.iter().all(|x| (*x as f32).is_finite()) => {
                Vec4::new(v[0] as f32, v[1] as f32, v[2] as f32, v[3] as f32)
            }
            _ => return Err(format!("{what}.scaleOffset must be 4 finite numbers [su, sv, ou, ov]")),
        };
        let Some(mesh) = scene.nodes.get(i).and_then(|n| n.mesh) else {
            return Err(format!("{what}: the node has no mesh to lightmap"));
        };
        if let Some(p) = scene.meshes[mesh].primitives.iter().position(|p| p.uv1.is_none()) {
            return Err(format!("{what}: mesh {mesh} primitive {p} has no TEXCOORD_1 for the lightmap"));
        }
        instances.push(LightmappedInstance { node: i, page: page as usize, scale_offset: so });
    }

    let mut light_modes = Vec::new();
    if let Some(modes) = root.get("lightModes") {
        for (i, m) in array(modes, &format!("{EXTENSION}.lightModes"))?.iter().enumerate() {
            let mode = m
                .as_str()
                .ok_or_else(|| format!("{EXTENSION}.lightModes[{i}] must be a string"))?
                .parse::<crate::LightMode>()
                .map_err(|e| format!("{EXTENSION}.lightModes[{i}]: {e}"))?;
            light_modes.push(mode);
        }
    }
    let sky = root.get("sky").map(read_sky).transpose()?;
    // One image per page, each its page's size: the direction pages and their soft ones.
    let page_images = |list: &[Value], owner: &str, entry: &str| -> Result<Vec<usize>, String> {
        if list.len() != page_sizes.len() {
            return Err(format!("{owner} has {} page images but the file has {} pages", list.len(), page_sizes.len()));
        }
        list.iter().zip(&page_sizes).enumerate().map(|(p, (img, &size))| ctx.image(Some(img), size, &format!("{entry}[{p}]"))).collect()
    };
    let (mut directional, mut soft_directional) = (Vec::new(), Vec::new());
    if let Some(d) = root.get("directional") {
        let what = format!("{EXTENSION}.directional");
        let images = array(field(object(d, &what)?, "images", &what)?, &format!("{what}.images"))?;
        directional = page_images(images, &what, &format!("{what}.images"))?;
        if let Some(soft) = object(d, &what)?.get("soft") {
            let soft_what = format!("{what}.soft");
            soft_directional = page_images(array(soft, &soft_what)?, &soft_what, &soft_what)?;
        }
    }
    Ok(Some(BakedLighting {
        rgbm_range,
        layers,
        page_sizes,
        instances,
        world_maps,
        light_modes,
        sky,
        probes: None,
        directional,
        soft_directional,
        reflection_probes: Vec::new(),
    }))
}

/// `KILN_lightmaps.sky`: `horizon` and `zenith`, three finite non-negative numbers each.
fn read_sky(v: &Value) -> Result<Sky, String> {
    let what = format!("{EXTENSION}.sky");
    let sky = object(v, &what)?;
    let colour = |name: &str| -> Result<Vec3, String> {
        let c = array(field(sky, name, &what)?, &format!("{what}.{name}"))?;
        let c = c.iter().map(|x| x.as_f64().map(|x| x as f32)).collect::<Option<Vec<f32>>>();
        match c {
            Some(c) if c.len() == 3 && c.iter().all(|x| x.is_finite() && *x >= 0.0) => Ok(Vec3::new(c[0], c[1], c[2])),
            _ => Err(format!("{what}.{name} must be 3 finite non-negative numbers (linear RGB radiance)")),
        }
    };
    Ok(Sky { horizon: colour("horizon")?, zenith: colour("zenith")? })
}

/// A layer's or world map's own RGBM range: `v` when given (a positive number), else the
/// file's `encoding.range`.
fn own_range(v: Option<&Value>, default: f32, what: &str) -> Result<f32, String> {
    let Some(v) = v else { return Ok(default) };
    let range = number(Some(v), what)?;
    if range <= 0.0 {
        return Err(format!("{what} must be a positive number, not {range}"));
    }
    Ok(range)
}

fn node_ext(node: &Value) -> Option<&Value> {
    node.get("extensions").and_then(|e| e.get(EXTENSION))
}

struct Ctx<'a> {
    scene: &'a Scene,
    images_decoded: bool,
    /// Light instances, which `light` fields number.
    lights: usize,
}

impl Ctx<'_> {
    fn light(&self, v: Option<&Value>, what: &str) -> Result<usize, String> {
        let n = integer(v, what)?;
        if n >= self.lights as u64 {
            return Err(format!("{what}: light {n} does not exist (the scene has {} light instances)", self.lights));
        }
        Ok(n as usize)
    }

    /// An image index that must exist and, when images are decoded, be `size` texels.
    fn image(&self, v: Option<&Value>, size: (u32, u32), what: &str) -> Result<usize, String> {
        let i = integer(v, what)?;
        let Some(img) = usize::try_from(i).ok().and_then(|i| self.scene.images.get(i)) else {
            return Err(format!("{what}: image {i} does not exist (the file has {} images)", self.scene.images.len()));
        };
        if self.images_decoded && (img.width, img.height) != size {
            return Err(format!("{what}: image {i} is {}x{} texels but its page or map is {}x{}", img.width, img.height, size.0, size.1));
        }
        Ok(i as usize)
    }
}

fn object<'a>(v: &'a Value, what: &str) -> Result<&'a serde_json::Map<String, Value>, String> {
    v.as_object().ok_or_else(|| format!("{what} must be a JSON object"))
}

fn array<'a>(v: &'a Value, what: &str) -> Result<&'a Vec<Value>, String> {
    v.as_array().ok_or_else(|| format!("{what} must be an array"))
}

fn field<'a>(o: &'a serde_json::Map<String, Value>, key: &str, what: &str) -> Result<&'a Value, String> {
    o.get(key).ok_or_else(|| format!("{what}.{key} is missing"))
}

fn integer(v: Option<&Value>, what: &str) -> Result<u64, String> {
    match v {
        None => Err(format!("{what} is missing")),
        Some(v) => v.as_u64().ok_or_else(|| format!("{what} must be a non-negative integer, not {v}")),
    }
}

fn number(v: Option<&Value>, what: &str) -> Result<f32, String> {
    match v {
        None => Err(format!("{what} is missing")),
        Some(v) => v.as_f64().map(|x| x as f32).filter(|x| x.is_finite()).ok_or_else(|| format!("{what} must be a finite number, not {v}")),
    }
}

fn side(v: Option<&Value>, what: &str) -> Result<u32, String> {
    let n = integer(v, what)?;
    if n == 0 || n > MAX_SIDE {
        return Err(format!("{what} must be 1 to {MAX_SIDE} texels, not {n}"));
    }
    Ok(n as u32)
}

#[cfg(test)]
mod tests {
    use crate::{load_from_bytes, ImportOptions, LayerKind};
    use base64::Engine;
    use serde_json::{json, Value};
    use std::path::Path;

    /// A PNG of `w` x `h` texels as a data: URI.
    fn png_uri(w: u32, h: u32) -> String {
        let mut png = Vec::new();
        let img = image::RgbaImage::from_pixel(w, h, image::Rgba([10, 20, 30, 40]));
        img.write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png).unwrap();
        format!("data:image/png;base64,{}", base64::engine::general_purpose::STANDARD.encode(png))
    }

    /// One triangle with TEXCOORD_1 on node 0, a point light on node 1, three 2x2 images, and a
    /// valid KILN_lightmaps with one page, a baked and a light layer and one world map.
    fn baked_file() -> Value {
        let mut bin = Vec::new();
        for f in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
            bin.extend_from_slice(&f.to_le_bytes());
        }
        for f in [0.0f32, 0.0, 1.0, 0.0, 0.0, 1.0] {
            bin.extend_from_slice(&f.to_le_bytes());
        }
        let uri = format!("data:application/octet-stream;base64,{}", base64::engine::general_purpose::STANDARD.encode(&bin));
        json!({
            "asset": {"version": "2.0"},
            "extensionsUsed": ["KHR_lights_punctual", "KILN_lightmaps"],
            "buffers": [{"byteLength": bin.len(), "uri": uri}],
            "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 24}],
            "accessors": [
                {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
                {"bufferView": 1, "componentType": 5126, "count": 3, "type": "VEC2"}
            ],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_1": 1}}]}],
            "images": [{"uri": png_uri(2, 2)}, {"uri": png_uri(2, 2)}, {"uri": png_uri(2, 2)}],
            "extensions": {
                "KHR_lights_punctual": {"lights": [{"type": "point", "intensity": 5.0}]},
                "KILN_lightmaps": {
                    "version": 1,
                    "encoding": {"type": "RGBM", "range": 8.0},
                    "pages": [{"width": 2, "height": 2}],
                    "layers": [{"kind": "baked", "images": [0]}, {"kind": "light", "light": 0, "images": [1]}],
                    "worldMaps": [{"light": null, "image": 2, "projection": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1],
                                   "height": 1.0, "width": 2, "heightTexels": 2}]
                }
            },
            "nodes": [
                {"mesh": 0, "extensions": {"KILN_lightmaps": {"page": 0, "scaleOffset": [0.5, 0.5, 0.25, 0.0]}}},
                {"extensions": {"KHR_lights_punctual": {"light": 0}}}
            ],
            "scenes": [{"nodes": [0, 1]}]
        })
    }

    fn import(doc: &Value) -> Result<crate::Scene, String> {
        let bytes = serde_json::to_vec(doc).unwrap();
        load_from_bytes(&bytes, Path::new("."), Path::new("baked.gltf"), &ImportOptions::default()).map_err(|e| e.to_string())
    }

    fn refused(doc: &Value, needle: &str) {
        let e = import(doc).expect_err("the hostile file was accepted");
        assert!(e.contains(needle), "error {e:?} does not say {needle:?}");
        assert!(!e.contains('\n'), "error is not one line: {e:?}");
    }

    #[test]
    fn reads_a_valid_extension() {
        let scene = import(&baked_file()).unwrap();
        let baked = scene.baked.expect("baked lighting");
        assert_eq!(baked.rgbm_range, 8.0);
        assert_eq!(baked.page_sizes, vec![(2, 2)]);
        assert_eq!(baked.layers[0].kind, LayerKind::Baked);
        assert_eq!(baked.layers[1].kind, LayerKind::Light { light: 0 });
        assert_eq!(baked.layers[1].pages, vec![1]);
        assert_eq!(baked.instances.len(), 1);
        assert_eq!(baked.instances[0].scale_offset, glam::Vec4::new(0.5, 0.5, 0.25, 0.0));
        assert_eq!(baked.world_maps[0].light, None);
        assert_eq!(baked.world_maps[0].image, 2);
        assert!(!scene.warnings.iter().any(|w| w.contains("KILN_lightmaps")), "{:?}", scene.warnings);
    }

    #[test]
    fn layers_and_maps_have_their_own_range_or_the_files() {
        let mut doc = baked_file();
        doc["extensions"]["KILN_lightmaps"]["layers"][1]["range"] = json!(1870.5);
        let baked = import(&doc).unwrap().baked.unwrap();
        assert_eq!((baked.layers[0].range, baked.layers[1].range, baked.world_maps[0].range), (8.0, 1870.5, 8.0));
        assert_eq!(baked.sky, None);
        for bad in [json!(0), json!(-2.0), json!("big")] {
            let mut doc = baked_file();
            doc["extensions"]["KILN_lightmaps"]["worldMaps"][0]["range"] = bad;
            refused(&doc, "KILN_lightmaps.worldMaps[0].range must be");
        }
    }

    #[test]
    fn reads_the_sky_and_refuses_a_bad_one() {
        let mut doc = baked_file();
        doc["extensions"]["KILN_lightmaps"]["sky"] = json!({"horizon": [0.5, 0.6, 0.7], "zenith": [0.1, 0.2, 3.0]});
        let sky = import(&doc).unwrap().baked.unwrap().sky.unwrap();
        assert_eq!((sky.horizon, sky.zenith), (glam::Vec3::new(0.5, 0.6, 0.7), glam::Vec3::new(0.1, 0.2, 3.0)));
        assert_eq!(sky.radiance(glam::Vec3::NEG_Y), sky.horizon);
        assert_eq!(sky.radiance(glam::Vec3::Y), sky.zenith);
        for bad in [
            json!({"horizon": [1, 1, 1]}),
            json!({"horizon": [1, 1], "zenith": [1, 1, 1]}),
            json!({"horizon": [1, -1, 1], "zenith": [1, 1, 1]}),
        ] {
            let mut doc = baked_file();
            doc["extensions"]["KILN_lightmaps"]["sky"] = bad;
            refused(&doc, "KILN_lightmaps.sky");
        }
    }

    #[test]
    fn a_file_without_the_extension_has_no_baked_lighting() {
        let mut doc = baked_file();
        doc["extensions"].as_object_mut().unwrap().remove("KILN_lightmaps");
        doc["nodes"][0].as_object_mut().unwrap().remove("extensions");
        assert!(import(&doc).unwrap().baked.is_none());
    }

    #[test]
    fn refuses_an_image_index_out_of_range() {
        let mut doc = baked_file();
        doc["extensions"]["KILN_lightmaps"]["layers"][1]["images"][0] = json!(7);
        refused(&doc, "KILN_lightmaps.layers[1].images[0]: image 7 does not exist");
    }

    #[test]
    fn refuses_a_page_count_mismatch() {
        let mut doc = baked_file();
        doc["extensions"]["KILN_lightmaps"]["layers"][0]["images"] = json!([0, 1]);
        refused(&doc, "has 2 page images but the file has 1 pages");
    }

    #[test]
    fn refuses_a_bad_scale_offset() {
        for bad in [json!([1, 1, 0]), json!([1, 1, 0, "x"]), json!("1 1 0 0"), json!([1, 1, 0, 1e300])] {
            let mut doc = baked_file();
            doc["nodes"][0]["extensions"]["KILN_lightmaps"]["scaleOffset"] = bad;
            refused(&doc, "scaleOffset must be 4 finite numbers");
        }
    }

    #[test]
    fn refuses_a_range_that_is_not_positive() {
        for bad in [json!(0), json!(-1.0)] {
            let mut doc = baked_file();
            doc["extensions"]["KILN_lightmaps"]["encoding"]["range"] = bad;
            refused(&doc, "range must be a positive number");
        }
        let mut doc = baked_file();
        doc["extensions"]["KILN_lightmaps"]["encoding"].as_object_mut().unwrap().remove("range");
        refused(&doc, "KILN_lightmaps.encoding.range is missing");
    }

    #[test]
    fn refuses_other_hostile_fields() {
        type Edit = fn(&mut Value);
        let cases: Vec<(Edit, &str)> = vec![
            (|d| d["extensions"]["KILN_lightmaps"]["layers"][1]["light"] = json!(3), "light 3 does not exist"),
            (|d| d["nodes"][0]["extensions"]["KILN_lightmaps"]["page"] = json!(1), "page 1 does not exist"),
            (|d| d["extensions"]["KILN_lightmaps"]["version"] = json!(2), "KILN_lightmaps version 2"),
            (|d| d["extensions"]["KILN_lightmaps"]["pages"][0]["width"] = json!(3), "image 0 is 2x2 texels"),
            (|d| d["extensions"]["KILN_lightmaps"]["worldMaps"][0]["projection"] = json!([1, 0]), "16 numbers"),
            (|d| d["extensions"]["KILN_lightmaps"]["layers"][1]["kind"] = json!("baked"), "repeats the kind"),
            (
                |d| {
                    d["extensions"]["KILN_lightmaps"].as_object_mut().unwrap().remove("pages");
                },
                "pages is missing",
            ),
            (|d| d["nodes"][1]["extensions"]["KILN_lightmaps"] = json!({"page": 0, "scaleOffset": [1, 1, 0, 0]}), "no mesh"),
            (
                |d| {
                    d["extensions"].as_object_mut().unwrap().remove("KILN_lightmaps");
                },
                "no root KILN_lightmaps",
            ),
        ];
        for (mutate, needle) in cases {
            let mut doc = baked_file();
            mutate(&mut doc);
            refused(&doc, needle);
        }
    }
}
