//! How far one caster's shadow volume must reach: no farther than where the last of its
//! shadow rays leaves the box that holds every receiver.
//!
//! Every surface a volume can shadow lies in a box B. A ray from a point light inside B, in
//! direction `u`, leaves B at `t_exit(u) = min over faces f with u·n_f > 0 of h_f / (u·n_f)`
//! (`h_f` the light's distance to face f's plane). The caster's shadow rays form the cone from
//! the light through its bounding sphere (axis `d`, half-angle `a = asin(r / dist)`), and
//! since the largest of minima is at most the smallest of maxima,
//!
//! `max over the cone of t_exit <= min over f of max over the cone of h_f / (u·n_f)
//!  = min over f of h_f / cos(theta_f + a)`
//!
//! with `theta_f` the angle between `d` and `n_f` (a face with `theta_f + a >= 90°` gives
//! infinity: some ray of the cone runs parallel to it). A volume closed at that distance holds
//! every point of B the infinite volume holds, so it gives every receiver the same winding
//! number: z-fail counts from the receiver outwards and z-pass from the eye (outside the
//! volume whenever z-pass is chosen) to the receiver, and both count a closed surface. A
//! directional light is the same with `a = 0` and the rays starting anywhere in the sphere:
//! `min over f of (h_f(centre) + r) / (u·n_f)`, measured from each caster vertex.

use glam::{Vec3, Vec4};

/// The distance from the light (a point light: `light.w == 1`) or from each caster vertex
/// (a directional light, `light.w == 0`, the direction towards it) past which no receiver
/// inside the box `lo..hi` can be shadowed by a caster inside the sphere (`c`, `r`); `None`
/// where no such bound follows (the light outside the box or inside the sphere, or the cone
/// unbounded along every face), so the caller keeps its own extent.
pub fn caster_extent(light: Vec4, c: Vec3, r: f32, lo: Vec3, hi: Vec3) -> Option<f32> {
    // The six outward face normals and the signed plane offsets along them.
    let faces = [(Vec3::X, hi.x), (Vec3::NEG_X, -lo.x), (Vec3::Y, hi.y), (Vec3::NEG_Y, -lo.y), (Vec3::Z, hi.z), (Vec3::NEG_Z, -lo.z)];
    let (from, d, sin_a) = if light.w == 0.0 {
        let d = -light.truncate().normalize_or_zero();
        if d == Vec3::ZERO {
            return None;
        }
        (c, d, 0.0)
    } else {
        let l = light.truncate();
        if l.cmplt(lo).any() || l.cmpgt(hi).any() {
            return None;
        }
        let to_c = c - l;
        let dist = to_c.length();
        if dist <= r * 1.0001 {
            return None;
        }
        (l, to_c / dist, r / dist)
    };
    let cos_a = (1.0 - sin_a * sin_a).max(0.0).sqrt();
    let mut best = f32::INFINITY;
    for (n, offset) in faces {
        let cos_t = d.dot(n);
        if cos_t <= 0.0 {
            continue;
        }
        let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
        let cos_ta = cos_t * cos_a - sin_t * sin_a;
        if cos_ta <= 1e-4 {
            continue;
        }
        // A directional light's rays start anywhere in the sphere: up to r nearer the face.
        let h = offset - from.dot(n) + if light.w == 0.0 { r } else { 0.0 };
        best = best.min(h.max(0.0) / cos_ta);
    }
    best.is_finite().then_some(best)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where a ray from `o` along unit `u` leaves the box (o inside it).
    fn exit(o: Vec3, u: Vec3, lo: Vec3, hi: Vec3) -> f32 {
        let mut t = f32::INFINITY;
        for k in 0..3 {
            if u[k] > 1e-9 {
                t = t.min((hi[k] - o[k]) / u[k]);
            } else if u[k] < -1e-9 {
                t = t.min((lo[k] - o[k]) / u[k]);
            }
        }
        t
    }

    /// A small deterministic generator (no dependency for a test).
    struct Lcg(u64);
    impl Lcg {
        fn f(&mut self) -> f32 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((self.0 >> 40) as f32) / (1u64 << 24) as f32
        }
        fn in_ball(&mut self) -> Vec3 {
            loop {
                let p = Vec3::new(self.f(), self.f(), self.f()) * 2.0 - 1.0;
                if p.length_squared() <= 1.0 {
                    return p;
                }
            }
        }
    }

    /// Every ray from a point light through the caster's sphere leaves the room no farther
    /// than the bound, over many lights and casters; and a caster under a ceiling light gets
    /// the floor's distance rather than the room's far corner.
    #[test]
    fn point_light_rays_through_the_sphere_leave_the_box_within_the_bound() {
        let (lo, hi) = (Vec3::new(-6.0, 0.0, -6.0), Vec3::new(6.0, 3.0, 6.0));
        let mut g = Lcg(7);
        let mut bounded = 0;
        for _ in 0..300 {
            let l = lo + (hi - lo) * Vec3::new(g.f(), g.f(), g.f());
            let c = lo + (hi - lo) * Vec3::new(g.f(), g.f(), g.f());
            let r = 0.05 + g.f() * 1.0;
            let Some(t) = caster_extent(l.extend(1.0), c, r, lo, hi) else { continue };
            bounded += 1;
            for _ in 0..200 {
                let p = c + g.in_ball() * r;
                let u = (p - l).normalize();
                let e = exit(l, u, lo, hi);
                assert!(e <= t * 1.0001 + 1e-4, "light {l} caster {c} r {r}: a ray leaves at {e} > {t}");
            }
        }
        assert!(bounded > 150, "only {bounded} cases bounded");
        let t = caster_extent(Vec4::new(-2.0, 2.6, 1.0, 1.0), Vec3::new(-1.5, 0.9, 0.0), 0.95, lo, hi).unwrap();
        assert!(t < 6.0, "{t}");
        // The light outside the box, or inside the caster: no bound.
        assert!(caster_extent(Vec4::new(0.0, 5.0, 0.0, 1.0), Vec3::new(0.0, 1.0, 0.0), 0.5, lo, hi).is_none());
        assert!(caster_extent(Vec4::new(0.0, 1.0, 0.0, 1.0), Vec3::new(0.0, 1.2, 0.0), 0.5, lo, hi).is_none());
    }

    /// For a directional light every ray from a point of the sphere along the light's
    /// direction leaves the box within the bound, measured from that point.
    #[test]
    fn directional_rays_from_the_sphere_leave_the_box_within_the_bound() {
        let (lo, hi) = (Vec3::new(-6.0, 0.0, -6.0), Vec3::new(6.0, 3.0, 6.0));
        let mut g = Lcg(11);
        for _ in 0..200 {
            let towards = (g.in_ball() + Vec3::Y * 0.5).normalize();
            let r = 0.05 + g.f() * 1.0;
            let c = lo + r + (hi - lo - 2.0 * r).max(Vec3::ZERO) * Vec3::new(g.f(), g.f(), g.f());
            let t = caster_extent(towards.extend(0.0), c, r, lo, hi).expect("a direction always leaves a box");
            for _ in 0..100 {
                let p = (c + g.in_ball() * r).clamp(lo, hi);
                let e = exit(p, -towards, lo, hi);
                assert!(e <= t * 1.0001 + 1e-4, "towards {towards}: a ray leaves at {e} > {t}");
            }
        }
    }
}
