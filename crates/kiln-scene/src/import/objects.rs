//! Cameras and `KHR_lights_punctual` lights, with the ranges the glTF spec gives their values
//! checked: a camera or light outside them has no meaning, and its numbers would reach the
//! renderer's matrices and attenuation as infinities or divisions by zero.

use crate::{CameraDef, LightDef, LightKind, LightMode, Projection};
use glam::Vec3;
use std::f32::consts::{FRAC_PI_2, PI};

fn positive(v: f32, what: &str) -> Result<f32, String> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{what}: must be a positive finite number, not {v}"))
    }
}

fn finite(v: f32, what: &str) -> Result<f32, String> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{what}: must be a finite number, not {v}"))
    }
}

pub(super) fn camera(c: gltf::Camera) -> Result<CameraDef, String> {
    let at = |f: &str| format!("cameras[{}].{f}", c.index());
    let projection = match c.projection() {
        gltf::camera::Projection::Perspective(p) => {
            let fov_y = positive(p.yfov(), &at("perspective.yfov"))?;
            if fov_y >= PI {
                return Err(format!("{}: {fov_y} radians; a field of view must be below pi to form an image", at("perspective.yfov")));
            }
            let near = positive(p.znear(), &at("perspective.znear"))?;
            if let Some(far) = p.zfar() {
                if !(far.is_finite() && far > near) {
                    return Err(format!("{}: {far}, but it must be a finite number greater than znear ({near})", at("perspective.zfar")));
                }
            }
            if let Some(aspect) = p.aspect_ratio() {
                positive(aspect, &at("perspective.aspectRatio"))?;
            }
            Projection::Perspective { fov_y, near }
        }
        gltf::camera::Projection::Orthographic(o) => {
            for (v, f) in [(o.xmag(), "orthographic.xmag"), (o.ymag(), "orthographic.ymag")] {
                if finite(v, &at(f))? == 0.0 {
                    return Err(format!("{}: must not be zero", at(f)));
                }
            }
            let (near, far) = (finite(o.znear(), &at("orthographic.znear"))?, finite(o.zfar(), &at("orthographic.zfar"))?);
            if near < 0.0 {
                return Err(format!("{}: {near}, but it must not be negative", at("orthographic.znear")));
            }
            if far <= near {
                return Err(format!("{}: {far}, but it must be greater than znear ({near})", at("orthographic.zfar")));
            }
            Projection::Orthographic { ymag: o.ymag().abs(), near, far }
        }
    };
    Ok(CameraDef { name: c.name().map(String::from), projection })
}

/// kiln reads OpenGL attenuation factors and a light mode from a light's `extras`:
/// `{"constant_attenuation": kc, "linear_attenuation": kl, "quadratic_attenuation": kq,
///   "light_mode": "baked" | "mixed" | "dynamic"}`.
pub(super) fn light(l: gltf::khr_lights_punctual::Light) -> Result<LightDef, String> {
    let at = |f: &str| format!("extensions.KHR_lights_punctual.lights[{}].{f}", l.index());
    let extras: serde_json::Value =
        l.extras().as_ref().and_then(|raw| serde_json::from_str(raw.get()).ok()).unwrap_or(serde_json::Value::Null);
    let factor = |k: &str| -> Result<Option<f32>, String> {
        extras.get(k).and_then(|v| v.as_f64()).map(|v| finite(v as f32, &at(&format!("extras.{k}")))).transpose()
    };
    let attenuation = match (factor("constant_attenuation")?, factor("linear_attenuation")?, factor("quadratic_attenuation")?) {
        (None, None, None) => None,
        (kc, kl, kq) => Some([kc.unwrap_or(0.0), kl.unwrap_or(0.0), kq.unwrap_or(0.0)]),
    };
    let mode = match extras.get("light_mode").and_then(|v| v.as_str()) {
        None => LightMode::default(),
        Some(s) => s.parse().map_err(|e| format!("{}: {e}", at("extras.light_mode")))?,
    };
    let kind = match l.kind() {
        gltf::khr_lights_punctual::Kind::Directional => LightKind::Directional,
        gltf::khr_lights_punctual::Kind::Point => LightKind::Point,
        gltf::khr_lights_punctual::Kind::Spot { inner_cone_angle: inner, outer_cone_angle: outer } => {
            let inner = finite(inner, &at("spot.innerConeAngle"))?;
            let outer = finite(outer, &at("spot.outerConeAngle"))?;
            if !(0.0 <= inner && inner < outer && outer <= FRAC_PI_2) {
                return Err(format!(
                    "{}: cone angles {inner} and {outer} radians, but glTF requires 0 <= innerConeAngle < outerConeAngle <= pi/2",
                    at("spot")
                ));
            }
            LightKind::Spot { inner_cone: inner, outer_cone: outer }
        }
    };
    let color = Vec3::from_array(l.color());
    if !color.is_finite() {
        return Err(format!("{}: must be finite, not {color}", at("color")));
    }
    let intensity = finite(l.intensity(), &at("intensity"))?;
    let range = l.range().map(|r| positive(r, &at("range"))).transpose()?;
    Ok(LightDef { name: l.name().map(String::from), kind, color, intensity, range, attenuation, mode, spot_falloff: Default::default() })
}

impl std::str::FromStr for LightMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "baked" => Ok(LightMode::Baked),
            "mixed" => Ok(LightMode::Mixed),
            "dynamic" => Ok(LightMode::Dynamic),
            _ => Err(format!("unknown light mode {s:?} (expected baked, mixed or dynamic)")),
        }
    }
}
