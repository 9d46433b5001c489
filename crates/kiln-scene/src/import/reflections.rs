//! `KILN_reflection_probes` (docs/FORMAT.md): a baked file's reflection probes, read back into
//! [`ReflectionProbe`]s and checked whole: finite positions and boxes, a power-of-two size, a
//! positive range, a complete mip chain (from `size` down to 1x1) of six existing images per
//! level, each of its level's size when the images are decoded.

use crate::reflection::ReflectionProbe;
use crate::{Aabb, Scene};
use glam::Vec3;
use serde_json::Value;

/// The extension's name, in `extensionsUsed` and at the root.
pub(crate) const EXTENSION: &str = "KILN_reflection_probes";

/// The largest face side kiln reads (a 4096-texel cube is 400 MB of RGBA8 with its mips).
pub const MAX_SIZE: u32 = 2048;

/// The root object's probes; empty when the file has none. `images_decoded` as in
/// `baked::read`.
pub(super) fn read(json: &Value, scene: &Scene, images_decoded: bool) -> Result<Vec<ReflectionProbe>, String> {
    let Some(root) = json.get("extensions").and_then(|e| e.get(EXTENSION)) else { return Ok(Vec::new()) };
    if root.get("version").and_then(Value::as_u64) != Some(1) {
        return Err(format!("{EXTENSION}.version must be 1 (kiln reads version 1 only)"));
    }
    let probes = root.get("probes").and_then(Value::as_array).ok_or_else(|| format!("{EXTENSION}.probes is missing or not an array"))?;
    probes.iter().enumerate().map(|(i, p)| probe(p, &format!("{EXTENSION}.probes[{i}]"), scene, images_decoded)).collect()
}

fn probe(p: &Value, what: &str, scene: &Scene, images_decoded: bool) -> Result<ReflectionProbe, String> {
    let position = vec3(p.get("position"), &format!("{what}.position"))?;
    let influence = aabb(p.get("influence"), &format!("{what}.influence"))?;
    let parallax = match p.get("parallax") {
        None => None,
        Some(b) => Some(aabb(Some(b), &format!("{what}.parallax"))?),
    };
    let size = p
        .get("size")
        .and_then(Value::as_u64)
        .filter(|s| s.is_power_of_two() && *s <= MAX_SIZE as u64)
        .ok_or_else(|| format!("{what}.size must be a power of two from 1 to {MAX_SIZE}"))? as u32;
    let range = p
        .get("range")
        .and_then(Value::as_f64)
        .map(|r| r as f32)
        .filter(|r| r.is_finite() && *r > 0.0)
        .ok_or_else(|| format!("{what}.range must be a positive finite number (the RGBM range)"))?;
    let levels = p.get("levels").and_then(Value::as_array).ok_or_else(|| format!("{what}.levels is missing or not an array"))?;
    let want = size.trailing_zeros() as usize + 1;
    if levels.len() != want {
        return Err(format!(
            "{what}.levels holds {} levels, but a {size}-texel cube's complete mip chain has {want} (down to 1x1)",
            levels.len()
        ));
    }
    let mut chain = Vec::with_capacity(want);
    for (k, level) in levels.iter().enumerate() {
        let lw = format!("{what}.levels[{k}]");
        let faces = level.as_array().filter(|f| f.len() == 6).ok_or_else(|| format!("{lw} must be an array of 6 image indices"))?;
        let side = size >> k;
        let mut ids = [0usize; 6];
        for (f, v) in faces.iter().enumerate() {
            let i = v.as_u64().ok_or_else(|| format!("{lw}[{f}] must be a non-negative integer"))?;
            let Some(img) = usize::try_from(i).ok().and_then(|i| scene.images.get(i)) else {
                return Err(format!("{lw}[{f}]: image {i} does not exist (the file has {} images)", scene.images.len()));
            };
            if images_decoded && (img.width, img.height) != (side, side) {
                return Err(format!(
                    "{lw}[{f}]: image {i} is {}x{} texels but level {k} of a {size}-texel cube is {side}x{side}",
                    img.width, img.height
                ));
            }
            ids[f] = i as usize;
        }
        chain.push(ids);
    }
    Ok(ReflectionProbe { position, parallax, influence, size, range, levels: chain })
}

fn vec3(v: Option<&Value>, what: &str) -> Result<Vec3, String> {
    let bad = || format!("{what} must be 3 finite numbers");
    let a = v.and_then(Value::as_array).filter(|a| a.len() == 3).ok_or_else(bad)?;
    let c: Vec<f32> = a.iter().map(|x| x.as_f64().map(|x| x as f32).filter(|x| x.is_finite())).collect::<Option<_>>().ok_or_else(bad)?;
    Ok(Vec3::new(c[0], c[1], c[2]))
}

fn aabb(v: Option<&Value>, what: &str) -> Result<Aabb, String> {
    let v = v.ok_or_else(|| format!("{what} is missing"))?;
    let min = vec3(v.get("min"), &format!("{what}.min"))?;
    let max = vec3(v.get("max"), &format!("{what}.max"))?;
    if !min.cmple(max).all() {
        return Err(format!("{what}.min must not exceed {what}.max on any axis"));
    }
    Ok(Aabb { min, max })
}
