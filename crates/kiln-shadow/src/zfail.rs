//! The conservative test that chooses z-fail: could the eye (with the near-plane rectangle
//! around it) lie inside a caster's shadow volume? Z-pass is cheaper (no caps) but counts
//! wrongly when volumes are clipped by the near plane; z-fail is right everywhere with a far
//! plane at infinity.

use glam::Vec3;

/// A bounding sphere in world space: the cheap shape the z-fail and reach tests work on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// Its centre.
    pub center: Vec3,
    /// Its radius (0 for a point such as the eye alone).
    pub radius: f32,
}

/// `true` unless the eye sphere (the eye and its near-plane rectangle) is certainly outside the
/// shadow of the caster sphere for a light at `light` (xyz, w = 1) or shining from direction
/// `light.xyz` towards the scene (w = 0, xyz pointing towards the light).
pub fn eye_may_be_in_shadow(light: glam::Vec4, caster: Sphere, eye: Sphere) -> bool {
    let r = caster.radius + eye.radius;
    if light.w == 0.0 {
        // The shadow of a sphere under parallel light: a half cylinder behind it.
        let away = -light.truncate().normalize();
        let rel = eye.center - caster.center;
        let along = rel.dot(away);
        let across = (rel - away * along).length();
        return along > -r && across <= r;
    }
    let l = light.truncate();
    let to_caster = caster.center - l;
    let dist = to_caster.length();
    if dist <= r {
        // The light is inside (or touching) the caster's sphere: anything may be in shadow.
        return true;
    }
    let to_eye = eye.center - l;
    let eye_dist = to_eye.length();
    if eye_dist + eye.radius < dist - caster.radius {
        // The eye is nearer the light than any part of the caster.
        return false;
    }
    // Angular test on the cone from the light around the caster, widened by the eye sphere.
    let cone = (caster.radius / dist).clamp(-1.0, 1.0).asin();
    let widen = if eye_dist > eye.radius { (eye.radius / eye_dist).clamp(-1.0, 1.0).asin() } else { std::f32::consts::PI };
    let angle = to_caster.normalize().dot(to_eye / eye_dist.max(1e-12)).clamp(-1.0, 1.0).acos();
    angle <= cone + widen
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec4;

    #[test]
    fn behind_the_caster_is_possibly_shadowed_beside_it_is_not() {
        let light = Vec4::new(0.0, 10.0, 0.0, 1.0);
        let caster = Sphere { center: Vec3::new(0.0, 1.0, 0.0), radius: 1.0 };
        let eye = |p: Vec3| Sphere { center: p, radius: 0.05 };
        assert!(eye_may_be_in_shadow(light, caster, eye(Vec3::new(0.1, -2.0, 0.0))));
        assert!(!eye_may_be_in_shadow(light, caster, eye(Vec3::new(8.0, 0.5, 0.0))));
        // Between the light and the caster: never in its shadow.
        assert!(!eye_may_be_in_shadow(light, caster, eye(Vec3::new(0.0, 5.0, 0.0))));
        // Directional light from above.
        let sun = Vec4::new(0.0, 1.0, 0.0, 0.0);
        assert!(eye_may_be_in_shadow(sun, caster, eye(Vec3::new(0.5, -50.0, 0.0))));
        assert!(!eye_may_be_in_shadow(sun, caster, eye(Vec3::new(3.0, -50.0, 0.0))));
        assert!(!eye_may_be_in_shadow(sun, caster, eye(Vec3::new(0.0, 5.0, 0.0))));
    }
}
