//! Blender's exporter's light conventions, and how kiln tells a file follows them.
//!
//! In its default (physical) lighting mode the exporter writes lights as watts times 683 (over
//! 4 pi for point and spot lights) but emission strength as it is, in Blender's watt-based
//! units; and Blender draws a spot's cone its own way. Files it writes name it in
//! `asset.generator`. A tool that rewrites the file (gltfpack, glTF-Transform) replaces that
//! string and drops names and extras, but keeps what Blender leaves in the content: lights of
//! whole watts (to a tenth) times 683, and Principled BSDF's defaults written as
//! `KHR_materials_ior` 1.45 beside `KHR_materials_specular`. Either fingerprint, in a file
//! whose generator is such a tool or absent, counts as Blender (docs/DESIGN.md says why these).

use crate::{LightKind, Scene};
use serde_json::Value;

/// Whose conventions a file's light values follow.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Units {
    /// Blender's where the file shows them: its exporter's generator string, or, where a tool
    /// such as gltfpack replaced that, Blender's fingerprints in the content (see
    /// docs/DESIGN.md, "Units and conventions").
    #[default]
    Auto,
    /// Blender's exporter's: emission in watt units (times 683 to meet the lights' lux and
    /// candela), Blender's spot cone and Cycles' bump shadowing on normal maps.
    Blender,
    /// glTF's as written: emission as it is, the glTF spot falloff.
    Gltf,
}

/// Lumens per watt: Blender's glTF exporter, in its default (physical) lighting mode, writes
/// lights as watts times this (over 4 pi for point and spot lights) and emission strength as
/// it is, in Blender's watt-based units.
pub const BLENDER_LUMENS_PER_WATT: f32 = 683.0;

/// A light value above this in a file from Blender's exporter means its physical lighting
/// mode (a 0.15 W/m^2 sun or a 1.8 W lamp; the other modes write watts without the 683).
const BLENDER_PHOTOMETRIC_LIGHT: f32 = 100.0;

/// Generators that rewrite a file and keep its content's units: their output is judged by
/// the content.
const REWRITERS: &[&str] = &["gltfpack", "glTF-Transform", "meshoptimizer", "gltf-pipeline"];

/// Whether the generator string is Blender's exporter's.
fn blender_generator(json: &Value) -> bool {
    json.pointer("/asset/generator").and_then(Value::as_str).is_some_and(|g| g.starts_with("Khronos glTF Blender I/O"))
}

/// Whether the generator is absent or a tool that rewrites other tools' files.
fn rewritten(json: &Value) -> bool {
    match json.pointer("/asset/generator").and_then(Value::as_str) {
        None => true,
        Some(g) => REWRITERS.iter().any(|r| g.starts_with(r)),
    }
}

/// Watts as Blender's exporter wrote them: a whole number of tenths, to float precision.
fn whole_tenths(watts: f64) -> bool {
    let tenths = watts * 10.0;
    tenths >= 0.5 && (tenths - tenths.round()).abs() <= 1e-5 * tenths
}

/// Every light is Blender's power (watts to a tenth) times 683, over 4 pi for point and spot.
fn lights_in_blender_watts(scene: &Scene) -> bool {
    !scene.lights.is_empty()
        && scene.lights.iter().all(|l| {
            let over = match l.kind {
                LightKind::Directional => 1.0,
                _ => 4.0 * std::f64::consts::PI,
            };
            whole_tenths(l.intensity as f64 * over / BLENDER_LUMENS_PER_WATT as f64)
        })
}

/// Principled BSDF's defaults as Blender 3's exporter writes them on every material: IOR 1.45
/// (`KHR_materials_ior`) beside a `KHR_materials_specular`.
fn principled_defaults(json: &Value) -> bool {
    json.get("materials").and_then(Value::as_array).is_some_and(|ms| {
        ms.iter().any(|m| {
            let ior = m.pointer("/extensions/KHR_materials_ior/ior").and_then(Value::as_f64);
            ior.is_some_and(|i| (i - 1.45).abs() < 1e-6) && m.pointer("/extensions/KHR_materials_specular").is_some()
        })
    })
}

/// Whether the file follows Blender's conventions, and why (for the warning).
fn detect(json: &Value, units: Units, scene: &Scene) -> Option<&'static str> {
    match units {
        Units::Blender => Some("--units blender"),
        Units::Gltf => None,
        Units::Auto if blender_generator(json) => Some("Blender's exporter wrote it"),
        Units::Auto if rewritten(json) && lights_in_blender_watts(scene) => {
            Some("its lights are Blender's whole watts times 683, as Blender's exporter writes them")
        }
        Units::Auto if rewritten(json) && principled_defaults(json) => Some("its materials carry Blender's Principled BSDF defaults"),
        Units::Auto => None,
    }
}

/// Files that follow Blender's conventions get Blender's spot cone
/// ([`crate::SpotFalloff::Blender`]) and, on normal-mapped materials, Cycles' bump shadowing
/// term ([`crate::Material::bump_shadowing`]), as Blender shows them; where their lights are in lux and
/// candela (the physical lighting mode) and something emits, emission is brought to the
/// lights' units (times 683), as Blender itself shows the scene, with a warning.
pub(super) fn units(json: &Value, units: Units, scene: &mut Scene) {
    let Some(why) = detect(json, units, scene) else { return };
    for l in &mut scene.lights {
        l.spot_falloff = crate::SpotFalloff::Blender;
    }
    for m in &mut scene.materials {
        m.bump_shadowing = m.normal_texture.is_some();
    }
    let photometric =
        units == Units::Blender || scene.lights.iter().any(|l| l.intensity * l.color.max_element() > BLENDER_PHOTOMETRIC_LIGHT);
    let emits = scene.materials.iter().any(|m| m.emissive.max_element() > 0.0);
    if photometric && emits {
        for m in &mut scene.materials {
            m.emissive *= BLENDER_LUMENS_PER_WATT;
        }
        scene.warnings.push(format!(
            "emission times {BLENDER_LUMENS_PER_WATT}: Blender's conventions ({why}; --units gltf turns them off): \
             the lights are in lux and candela (watts times 683) but emission in watts"
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blender_watts_are_whole_tenths() {
        // LampTable's 200 W spot and 150 W point as Blender wrote them, and as gltfpack did.
        for cd in [10870.28261317645, 10870.2822, 8152.711959882338, 8152.71191] {
            assert!(whole_tenths(cd * 4.0 * std::f64::consts::PI / 683.0), "{cd}");
        }
        assert!(whole_tenths(2732.0 / 683.0), "a 4 W/m^2 sun");
        for cd in [100.0, 1000.0, 5.0, 54.0] {
            assert!(!whole_tenths(cd * 4.0 * std::f64::consts::PI / 683.0), "{cd} cd is not Blender's");
        }
        assert!(!whole_tenths(3.0 / 683.0), "a 3 lux sun");
    }
}
