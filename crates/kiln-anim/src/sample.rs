//! Keyframe sampling.

use glam::{Quat, Vec3, Vec4};
use kiln_scene::{AnimatedPath, Channel, Interpolation};

/// A sampled value for one animated path.
#[derive(Clone, Debug, PartialEq)]
pub enum Sampled {
    /// A node translation.
    Translation(Vec3),
    /// A node rotation, normalised.
    Rotation(Quat),
    /// A node scale.
    Scale(Vec3),
    /// A node's morph-target weights, one per target.
    Weights(Vec<f32>),
}

/// The floats of one stored value: key `key`'s `part` (cubic splines store (in-tangent, value,
/// out-tangent) per key).
fn value(ch: &Channel, key: usize, part: usize) -> &[f32] {
    let n = ch.components();
    let per_key = if ch.interpolation == Interpolation::CubicSpline { 3 } else { 1 };
    let at = (key * per_key + part) * n;
    &ch.values[at..at + n]
}

fn vec4(v: &[f32]) -> Vec4 {
    Vec4::new(v[0], v[1], v[2], v.get(3).copied().unwrap_or(0.0))
}

fn wrap(ch: &Channel, v: Vec<f32>) -> Sampled {
    match ch.path {
        AnimatedPath::Translation => Sampled::Translation(vec4(&v).truncate()),
        AnimatedPath::Scale => Sampled::Scale(vec4(&v).truncate()),
        AnimatedPath::Rotation => Sampled::Rotation(Quat::from_vec4(vec4(&v)).normalize()),
        AnimatedPath::Weights => Sampled::Weights(v),
    }
}

/// The channel's value at time `t` (in the file's own time units). Before the first keyframe
/// it holds the first value, after the last the last (glTF 2.0, 3.11.2). Every component
/// interpolates alike (a weights channel's one per target), except LINEAR rotations (slerp).
pub fn sample_channel(ch: &Channel, t: f32) -> Sampled {
    let times = &ch.times;
    let cubic = ch.interpolation == Interpolation::CubicSpline;
    let mid = if cubic { 1 } else { 0 };
    let last = times.len() - 1;
    if t <= times[0] || last == 0 {
        return wrap(ch, value(ch, 0, mid).to_vec());
    }
    if t >= times[last] {
        return wrap(ch, value(ch, last, mid).to_vec());
    }
    // The key k with times[k] <= t < times[k + 1].
    let k = times.partition_point(|&x| x <= t) - 1;
    let dt = times[k + 1] - times[k];
    // Equal keyframe times (a step in the data) take the later value.
    let s = if dt > 0.0 { (t - times[k]) / dt } else { 1.0 };
    match ch.interpolation {
        Interpolation::Step => wrap(ch, value(ch, k, 0).to_vec()),
        Interpolation::Linear => {
            let (a, b) = (value(ch, k, 0), value(ch, k + 1, 0));
            if ch.path == AnimatedPath::Rotation {
                // Spherical linear interpolation along the shorter arc, then normalised.
                let (qa, qb) = (Quat::from_vec4(vec4(a)).normalize(), Quat::from_vec4(vec4(b)).normalize());
                Sampled::Rotation(qa.slerp(qb, s).normalize())
            } else {
                wrap(ch, a.iter().zip(b).map(|(a, b)| a + (b - a) * s).collect())
            }
        }
        Interpolation::CubicSpline => {
            // Hermite spline with tangents scaled by the key interval (glTF 2.0, Appendix C).
            let (s2, s3) = (s * s, s * s * s);
            let (h00, h10, h01, h11) = (2.0 * s3 - 3.0 * s2 + 1.0, s3 - 2.0 * s2 + s, -2.0 * s3 + 3.0 * s2, s3 - s2);
            let (v0, b0, v1, a1) = (value(ch, k, 1), value(ch, k, 2), value(ch, k + 1, 1), value(ch, k + 1, 0));
            let p = (0..v0.len()).map(|i| v0[i] * h00 + b0[i] * dt * h10 + v1[i] * h01 + a1[i] * dt * h11).collect();
            wrap(ch, p)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ch(path: AnimatedPath, interpolation: Interpolation, times: &[f32], values: &[f32]) -> Channel {
        Channel { node: 0, path, interpolation, times: times.to_vec(), values: values.to_vec() }
    }

    fn t3(s: Sampled) -> Vec3 {
        match s {
            Sampled::Translation(v) | Sampled::Scale(v) => v,
            _ => panic!("not a vector"),
        }
    }

    #[test]
    fn step_holds_the_previous_key() {
        let c = ch(AnimatedPath::Translation, Interpolation::Step, &[1.0, 2.0, 3.0], &[0., 0., 0., 5., 5., 5., 9., 9., 9.]);
        assert_eq!(t3(sample_channel(&c, 0.0)), Vec3::ZERO);
        assert_eq!(t3(sample_channel(&c, 1.99)), Vec3::ZERO);
        assert_eq!(t3(sample_channel(&c, 2.0)), Vec3::splat(5.0));
        assert_eq!(t3(sample_channel(&c, 2.5)), Vec3::splat(5.0));
        assert_eq!(t3(sample_channel(&c, 7.0)), Vec3::splat(9.0));
    }

    #[test]
    fn linear_interpolates_and_clamps_at_the_ends() {
        let c = ch(AnimatedPath::Scale, Interpolation::Linear, &[0.5, 1.5], &[1., 2., 3., 3., 2., 1.]);
        assert_eq!(t3(sample_channel(&c, 0.0)), Vec3::new(1.0, 2.0, 3.0));
        assert!((t3(sample_channel(&c, 0.75)) - Vec3::new(1.5, 2.0, 2.5)).length() < 1e-6);
        assert_eq!(t3(sample_channel(&c, 9.0)), Vec3::new(3.0, 2.0, 1.0));
    }

    #[test]
    fn linear_rotation_is_slerp_on_the_short_arc() {
        // 0 and 90 degrees about Z; the second stored negated (same rotation, far hemisphere).
        let q0 = Quat::IDENTITY;
        let q1 = -Quat::from_rotation_z(std::f32::consts::FRAC_PI_2);
        let c = ch(AnimatedPath::Rotation, Interpolation::Linear, &[0.0, 1.0], &[q0.x, q0.y, q0.z, q0.w, q1.x, q1.y, q1.z, q1.w]);
        let Sampled::Rotation(q) = sample_channel(&c, 0.5) else { panic!() };
        // Halfway is 45 degrees, whichever sign the quaternion has.
        let want = Quat::from_rotation_z(std::f32::consts::FRAC_PI_4);
        assert!(q.dot(want).abs() > 1.0 - 1e-6, "{q:?}");
        // Slerp keeps constant angular speed: a quarter of the way is 22.5 degrees.
        let Sampled::Rotation(q) = sample_channel(&c, 0.25) else { panic!() };
        assert!(q.dot(Quat::from_rotation_z(std::f32::consts::PI / 8.0)).abs() > 1.0 - 1e-6);
    }

    #[test]
    fn cubic_spline_matches_the_hermite_form_with_scaled_tangents() {
        // Scalar-like track on x: keys at t = 0 and t = 2, values 0 and 1, out-tangent of the
        // first 1.0, in-tangent of the second -0.5 (units per second).
        // Layout per key: in-tangent, value, out-tangent.
        let vals = [9., 0., 0., 0., 0., 0., 1., 0., 0., -0.5, 0., 0., 1., 0., 0., 7., 0., 0.];
        let c = ch(AnimatedPath::Translation, Interpolation::CubicSpline, &[0.0, 2.0], &vals);
        // s = 0.5, dt = 2: p = 0.5*v0 + 0.125*dt*b0 + 0.5*v1 - 0.125*dt*a1 = 0 + 0.25 + 0.5 + 0.125
        let x = t3(sample_channel(&c, 1.0)).x;
        assert!((x - 0.875).abs() < 1e-6, "{x}");
        // s = 0.25: h00 = 0.84375, h10 = 0.140625, h01 = 0.15625, h11 = -0.046875
        let x = t3(sample_channel(&c, 0.5)).x;
        let want = 0.140625 * 2.0 * 1.0 + 0.15625 * 1.0 + (-0.046875) * 2.0 * -0.5;
        assert!((x - want).abs() < 1e-6, "{x} vs {want}");
        // Outside the keys: the values, never the tangents.
        assert_eq!(t3(sample_channel(&c, -1.0)).x, 0.0);
        assert_eq!(t3(sample_channel(&c, 5.0)).x, 1.0);
        assert_eq!(t3(sample_channel(&c, 2.0)).x, 1.0);
    }

    #[test]
    fn cubic_spline_rotation_is_normalised() {
        let a = Quat::from_rotation_y(0.2);
        let b = Quat::from_rotation_y(1.2);
        let z = [0.0f32; 4];
        let mut vals = Vec::new();
        for q in [a, b] {
            vals.extend(z);
            vals.extend(q.to_array());
            vals.extend(z);
        }
        let c = ch(AnimatedPath::Rotation, Interpolation::CubicSpline, &[0.0, 1.0], &vals);
        let Sampled::Rotation(q) = sample_channel(&c, 0.5) else { panic!() };
        assert!((q.length() - 1.0).abs() < 1e-6);
        assert!(q.dot(Quat::from_rotation_y(0.7)).abs() > 0.999);
    }

    #[test]
    fn weights_interpolate_every_target_alike() {
        // Two targets, three keys: step, linear and cubic spline (in-tangent, value,
        // out-tangent per key, each a pair of weights).
        let w = |s: Sampled| match s {
            Sampled::Weights(w) => w,
            _ => panic!("not weights"),
        };
        let c = ch(AnimatedPath::Weights, Interpolation::Linear, &[0.0, 1.0, 3.0], &[0.0, 1.0, 1.0, 0.0, 0.5, 0.5]);
        assert_eq!(c.components(), 2);
        assert_eq!(w(sample_channel(&c, 0.25)), vec![0.25, 0.75]);
        assert_eq!(w(sample_channel(&c, 2.0)), vec![0.75, 0.25]);
        assert_eq!(w(sample_channel(&c, 9.0)), vec![0.5, 0.5]);
        let c = ch(AnimatedPath::Weights, Interpolation::Step, &[0.0, 1.0], &[0.2, 0.4, 0.6, 0.8]);
        assert_eq!(w(sample_channel(&c, 0.99)), vec![0.2, 0.4]);
        assert_eq!(w(sample_channel(&c, 1.0)), vec![0.6, 0.8]);
        // Cubic: keys at 0 and 2, values (0, 1) and (1, 0), out-tangent of the first (1, 0)
        // and in-tangent of the second (-0.5, 0): the first weight is the Hermite case of the
        // translation test above, the second a plain smooth step from 1 to 0.
        let vals = [9., 9., 0., 1., 1., 0., -0.5, 0., 1., 0., 7., 7.];
        let c = ch(AnimatedPath::Weights, Interpolation::CubicSpline, &[0.0, 2.0], &vals);
        assert_eq!(c.components(), 2);
        let got = w(sample_channel(&c, 1.0));
        assert!((got[0] - 0.875).abs() < 1e-6 && (got[1] - 0.5).abs() < 1e-6, "{got:?}");
    }

    #[test]
    fn a_single_key_is_constant() {
        let c = ch(AnimatedPath::Translation, Interpolation::Linear, &[0.3], &[1., 2., 3.]);
        assert_eq!(t3(sample_channel(&c, 0.0)), Vec3::new(1., 2., 3.));
        assert_eq!(t3(sample_channel(&c, 10.0)), Vec3::new(1., 2., 3.));
    }
}
