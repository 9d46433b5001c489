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

/// `true` unless the eye sphere is certainly outside the shadow of a caster inside the box
/// `lo..hi`: tighter than [`eye_may_be_in_shadow`] for flat and long casters (floors,
/// walls), whose spheres are far larger than they are. A point is in shadow only if its
/// segment to the light (its ray, for a directional light) crosses the caster, so its box.
/// Every such segment from a point of the eye sphere runs within the sphere's radius of the
/// one from its centre (the segments meet at the light), so it is enough that this one
/// misses the box grown by that radius.
pub fn eye_may_be_in_box_shadow(light: glam::Vec4, lo: Vec3, hi: Vec3, eye: Sphere) -> bool {
    let (lo, hi) = (lo - Vec3::splat(eye.radius), hi + Vec3::splat(eye.radius));
    let o = eye.center;
    let (dir, t_max) = if light.w == 0.0 { (light.truncate(), f32::INFINITY) } else { (light.truncate() - o, 1.0) };
    // Slab test of the segment o + t dir, t in [0, t_max].
    let (mut t0, mut t1) = (0.0f32, t_max);
    for k in 0..3 {
        if dir[k].abs() < 1e-12 {
            if o[k] < lo[k] || o[k] > hi[k] {
                return false;
            }
            continue;
        }
        let (a, b) = ((lo[k] - o[k]) / dir[k], (hi[k] - o[k]) / dir[k]);
        t0 = t0.max(a.min(b));
        t1 = t1.min(a.max(b));
        if t0 > t1 {
            return false;
        }
    }
    true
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

    #[test]
    fn a_floor_below_the_eye_and_light_never_shadows_the_eye_but_a_wall_between_does() {
        let eye = Sphere { center: Vec3::new(4.5, 5.5, 8.0), radius: 0.07 };
        let light = Vec4::new(-2.0, 2.6, 1.0, 1.0);
        // The floor's sphere holds the eye's whole neighbourhood; its box does not.
        let (lo, hi) = (Vec3::new(-6.0, 0.0, -6.0), Vec3::new(6.0, 0.0, 6.0));
        assert!(eye_may_be_in_shadow(light, Sphere { center: Vec3::ZERO, radius: 8.5 }, eye));
        assert!(!eye_may_be_in_box_shadow(light, lo, hi, eye));
        // A wall across the segment from the eye to the light.
        assert!(eye_may_be_in_box_shadow(light, Vec3::new(-5.0, 0.0, 4.0), Vec3::new(5.0, 6.0, 4.2), eye));
        // The same wall beside it, and a sun low behind the eye.
        assert!(!eye_may_be_in_box_shadow(light, Vec3::new(-5.0, 0.0, -4.2), Vec3::new(5.0, 6.0, -4.0), eye));
        let sun = Vec4::new(0.0, 0.2, 1.0, 0.0);
        assert!(!eye_may_be_in_box_shadow(sun, lo, hi, eye));
        assert!(eye_may_be_in_box_shadow(sun, Vec3::new(-5.0, 0.0, 20.0), Vec3::new(5.0, 9.0, 21.0), eye));
        // Grown by the eye's radius: a box just off the segment still counts.
        let grazing = Sphere { radius: 0.5, ..eye };
        assert!(eye_may_be_in_box_shadow(light, Vec3::new(3.85, 5.6, 7.0), Vec3::new(3.95, 5.7, 7.8), grazing));
        assert!(!eye_may_be_in_box_shadow(light, Vec3::new(3.85, 5.6, 7.0), Vec3::new(3.95, 5.7, 7.8), eye));
    }
}
