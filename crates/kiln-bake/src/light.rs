//! Light arriving at a surface point, in the units the lightmaps and the world-space maps
//! share: irradiance E, of which a texel stores E/pi (the value that multiplies albedo to
//! give outgoing radiance). A point or spot light of intensity I gives E = I cos(theta) / d^2
//! times the range window (or 1 / (kc + kl d + kq d^2) with OpenGL factors), a directional
//! light E = I cos(theta); emissive triangles are area lights of radiance L.

use glam::Vec3;
use kiln_scene::{LightKind, LightMode, Scene, SpotFalloff};

/// A light of the scene in world space, ready for sampling.
#[derive(Clone, Debug)]
pub struct BakeLight {
    /// Numbered as `--light N` counts them.
    pub number: usize,
    /// Directional, point or spot (with its cone).
    pub kind: LightKind,
    /// World-space position (unused for directional lights).
    pub position: Vec3,
    /// Unit direction the light shines along.
    pub direction: Vec3,
    /// Colour times intensity.
    pub radiant: Vec3,
    /// Distance at which the light's smooth window reaches zero, if any.
    pub range: Option<f32>,
    /// OpenGL-style constant, linear and quadratic falloff factors, replacing the inverse
    /// square law when present.
    pub attenuation: Option<[f32; 3]>,
    /// How the bake treats it.
    pub mode: LightMode,
    /// How a spot's cone falls off.
    pub spot_falloff: SpotFalloff,
}

impl BakeLight {
    /// Every light instance of `scene`, with `mode_override` replacing each light's mode.
    pub fn all(scene: &Scene, mode_override: Option<LightMode>) -> Vec<BakeLight> {
        scene
            .light_instances()
            .iter()
            .enumerate()
            .map(|(number, li)| {
                let l = &scene.lights[li.light];
                BakeLight {
                    number,
                    kind: l.kind,
                    position: li.position,
                    direction: li.direction,
                    radiant: l.color * l.intensity,
                    range: l.range,
                    attenuation: l.attenuation,
                    mode: mode_override.unwrap_or(l.mode),
                    spot_falloff: l.spot_falloff,
                }
            })
            .collect()
    }

    /// Unit direction from `p` towards the light and the distance (infinite for directional).
    pub fn towards(&self, p: Vec3) -> (Vec3, f32) {
        match self.kind {
            LightKind::Directional => (-self.direction, f32::INFINITY),
            _ => {
                let d = self.position - p;
                let len = d.length();
                (d / len.max(1e-20), len)
            }
        }
    }

    /// Irradiance at `p` from this light ignoring occlusion, with `cos_theta` the cosine
    /// factor to apply (1 for the world maps' "no direction").
    pub fn unoccluded(&self, p: Vec3, cos_theta: f32) -> Vec3 {
        let (l, d) = self.towards(p);
        let falloff = match self.kind {
            LightKind::Directional => 1.0,
            _ => match self.attenuation {
                Some([kc, kl, kq]) if kc + kl + kq > 0.0 => 1.0 / (kc + kl * d + kq * d * d),
                _ => {
                    let window = self.range.filter(|r| *r > 0.0).map_or(1.0, |r| (1.0 - (d / r).powi(4)).clamp(0.0, 1.0).powi(2));
                    window / (d * d).max(1e-12)
                }
            },
        };
        let cone = match self.kind {
            LightKind::Spot { inner_cone, outer_cone } => spot_cone(self.spot_falloff, inner_cone, outer_cone, (-l).dot(self.direction)),
            _ => 1.0,
        };
        self.radiant * (cos_theta.max(0.0) * falloff * cone)
    }
}

/// The fraction of a spot light's intensity that leaves at cosine `cos_axis` to its axis.
pub fn spot_cone(falloff: SpotFalloff, inner_cone: f32, outer_cone: f32, cos_axis: f32) -> f32 {
    let smooth = |t: f32| {
        let t = t.clamp(0.0, 1.0);
        t * t * (3.0 - 2.0 * t)
    };
    let e0 = outer_cone.cos();
    match falloff {
        SpotFalloff::Gltf => smooth((cos_axis - e0) / (inner_cone.cos() - e0).max(1e-6)),
        SpotFalloff::Blender => {
            if cos_axis <= e0 {
                return 0.0;
            }
            let blend = if outer_cone > 0.0 { (1.0 - inner_cone / outer_cone).clamp(0.0, 1.0) } else { 0.0 };
            let spread = blend * (1.0 - e0);
            let step = if spread > 0.0 { smooth((cos_axis - e0) / spread) } else { 1.0 };
            cos_axis * step
        }
    }
}

/// Emissive triangles of the static scene, for area-light sampling proportional to power.
#[derive(Clone, Debug, Default)]
pub(crate) struct AreaLights {
    pub triangles: Vec<AreaTriangle>,
    /// Cumulative power (area x luminance of radiance x mean texture luminance), for picking
    /// a triangle.
    cdf: Vec<f32>,
    total: f32,
}

#[derive(Clone, Copy, Debug)]
pub(crate) struct AreaTriangle {
    pub v: [Vec3; 3],
    /// Unit normal of the emitting side; both sides emit when `double_sided`.
    pub normal: Vec3,
    pub double_sided: bool,
    pub area: f32,
    /// Emitted radiance (linear RGB): the emissive factor (strength included), which the
    /// emissive texture, if any, multiplies point by point.
    pub radiance: Vec3,
    /// The mean luminance of the emissive texture over the triangle (1 without one): with
    /// `area` and `radiance` it gives the triangle's power.
    pub texture_luminance: f32,
    /// The emissive texture (index into `Scene::textures`) and its coordinates per corner.
    pub texture: Option<(usize, [glam::Vec2; 3])>,
    /// The triangle's id in the ray scene.
    pub id: u32,
}

impl AreaTriangle {
    /// Luminance of the radiance averaged over the triangle.
    fn mean_luminance(&self) -> f32 {
        luminance(self.radiance) * self.texture_luminance
    }
}

impl AreaLights {
    /// Area lights of `triangles`, picked in proportion to their power.
    pub fn new(triangles: Vec<AreaTriangle>) -> Self {
        let mut cdf = Vec::with_capacity(triangles.len());
        let mut total = 0.0;
        for t in &triangles {
            total += t.area * t.mean_luminance();
            cdf.push(total);
        }
        Self { triangles, cdf, total }
    }

    /// Probability density per unit area of sampling a point on triangle `i`.
    pub fn pdf_area(&self, i: usize) -> f32 {
        self.triangles[i].mean_luminance() / self.total
    }

    /// Whether nothing emits.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty() || self.total <= 0.0
    }

    /// A point on an emitter for uniform numbers (u0, u1, u2): (triangle, point, its
    /// barycentric weights, pdf per area).
    pub fn sample(&self, u0: f32, u1: f32, u2: f32) -> (usize, Vec3, Vec3, f32) {
        let target = u0 * self.total;
        let i = self.cdf.partition_point(|&c| c <= target).min(self.triangles.len() - 1);
        let t = &self.triangles[i];
        // Uniform on the triangle.
        let su = u1.sqrt();
        let w = Vec3::new(1.0 - su, u2 * su, su - u2 * su);
        let p = t.v[0] * w.x + t.v[1] * w.y + t.v[2] * w.z;
        (i, p, w, self.pdf_area(i))
    }
}

/// Rec. 709 luminance of linear RGB: the format's own (direction pages weigh by it), so the
/// bake's sampling and its direction sums use the same.
pub(crate) use kiln_scene::directional::luminance;

/// Cosine-weighted direction about `n` for uniform numbers (u1, u2).
pub fn cosine_direction(n: Vec3, u1: f32, u2: f32) -> Vec3 {
    let (t, b) = n.any_orthonormal_pair();
    let r = u1.sqrt();
    let phi = std::f32::consts::TAU * u2;
    let (s, c) = phi.sin_cos();
    (t * (r * c) + b * (r * s) + n * (1.0 - u1).max(0.0).sqrt()).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(i: f32) -> BakeLight {
        BakeLight {
            number: 0,
            kind: LightKind::Point,
            position: Vec3::new(0.0, 2.0, 0.0),
            direction: Vec3::NEG_Z,
            radiant: Vec3::splat(i),
            range: None,
            attenuation: None,
            mode: LightMode::Baked,
            spot_falloff: SpotFalloff::Gltf,
        }
    }

    /// Blender's spot cone against Cycles' own: E under a spot over a floor divided by a
    /// point light's of the same power, by angle from the axis, as
    /// `tools/blender/spot_falloff.py` measured it (`assets/references/spot-falloff.json`).
    #[test]
    fn blender_spots_fall_off_as_cycles_measures() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets/references/spot-falloff.json");
        let json: serde_json::Value = serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap();
        let mut checked = 0;
        for m in json["measurements"].as_array().unwrap() {
            let (size, blend) = (m["size_deg"].as_f64().unwrap() as f32, m["blend"].as_f64().unwrap() as f32);
            // What Blender's exporter writes.
            let outer = (size / 2.0).to_radians();
            let inner = outer - outer * blend;
            for r in m["ratio_by_angle"].as_array().unwrap() {
                let (deg, want) = (r[0].as_f64().unwrap() as f32, r[1].as_f64().unwrap() as f32);
                let got = spot_cone(SpotFalloff::Blender, inner, outer, deg.to_radians().cos());
                // The floor pixels are 1 cm wide: near the cone's edge the ratio changes fast.
                let slope = (spot_cone(SpotFalloff::Blender, inner, outer, (deg - 0.3).to_radians().cos())
                    - spot_cone(SpotFalloff::Blender, inner, outer, (deg + 0.3).to_radians().cos()))
                .abs();
                assert!((got - want).abs() <= 0.01 + slope, "{size} deg, blend {blend}, at {deg} deg: {got}, Cycles {want}");
                checked += 1;
            }
        }
        assert!(checked > 100, "{checked} angles");
        // glTF's cone has no cosine: 1 inside the inner cone.
        assert_eq!(spot_cone(SpotFalloff::Gltf, 0.3, 0.5, 0.2f32.cos()), 1.0);
    }

    #[test]
    fn inverse_square_with_cosine() {
        let l = point(8.0);
        // Straight below at 2 m: 8 / 4.
        assert!((l.unoccluded(Vec3::ZERO, 1.0).x - 2.0).abs() < 1e-6);
        // At (2, 0, 0): d^2 = 8, cos = 2 / sqrt(8).
        let p = Vec3::new(2.0, 0.0, 0.0);
        let (dir, _) = l.towards(p);
        let e = l.unoccluded(p, dir.dot(Vec3::Y)).x;
        assert!((e - 8.0 / 8.0 * (2.0 / 8f32.sqrt())).abs() < 1e-6);
    }

    #[test]
    fn cosine_directions_have_the_cosine_mean() {
        // E[cos] under cosine-weighted sampling is 2/3.
        let mut r = crate::rng::Rng::new(1, 0, 0);
        let n = Vec3::new(0.3, 0.9, 0.1).normalize();
        let m: f32 = (0..20000).map(|_| cosine_direction(n, r.next_f32(), r.next_f32()).dot(n)).sum::<f32>() / 20000.0;
        assert!((m - 2.0 / 3.0).abs() < 0.01, "{m}");
    }
}
