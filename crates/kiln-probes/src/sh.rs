//! L2 real spherical harmonics (9 coefficients per colour channel) for irradiance, after
//! Ramamoorthi and Hanrahan, "An Efficient Representation for Irradiance Environment Maps"
//! (SIGGRAPH 2001).
//!
//! The basis is the real SH in glTF's world axes (x, y, z as they are, no z-up remap), in the
//! order Y00; Y1-1 (y), Y10 (z), Y11 (x); Y2-2 (xy), Y2-1 (yz), Y20 (3z^2 - 1), Y21 (xz),
//! Y22 (x^2 - y^2), with the constants of [`basis`]. A radiance function L projects to
//! coefficients L_lm; the irradiance it gives a surface of normal n is, to L2,
//! `E(n) = sum A_l L_lm Y_lm(n)` with A_0 = pi, A_1 = 2pi/3, A_2 = pi/4.
//!
//! What probes store ([`Sh9`]) is already convolved and divided by pi: `E(n)/pi = sum c_lm
//! Y_lm(n)`, the same E/pi a lightmap texel holds, so a shader multiplies by albedo alone.
//!
//! L2 irradiance rings: the L2 truncation of a single bright direction's irradiance is
//! negative over a band on the far side (about -4% of its peak). Sloan's deringing window
//! (`1 / (1 + lambda l^2 (l+1)^2)`, "Stupid Spherical Harmonics Tricks") needs lambda near 0.5
//! to make that kernel non-negative, which leaves 41% of the light facing the source. The
//! window here scales band 1 alone: with band 2 kept whole, band 1 at [`BAND1_SAFE`] is the
//! non-negative kernel of the highest peak (a search over (w1, w2) in steps of 0.002 and 0.005
//! found w1 = 0.838, w2 = 1; 0.835 keeps a margin), 98% of the unwindowed one. Each probe
//! takes `w1 = 1 - s (1 - BAND1_SAFE)` with `s` in [0, 1] as small as keeps every direction
//! non-negative for it ([`Sh9::from_radiance`], bisected); at `s = 1` the kernel itself is
//! non-negative, so no non-negative radiance can give negative light.

use glam::Vec3;
use std::f32::consts::PI;

/// The nine real SH basis functions at unit direction `d`.
pub fn basis(d: Vec3) -> [f32; 9] {
    let (x, y, z) = (d.x, d.y, d.z);
    [
        0.282_094_8,
        0.488_602_5 * y,
        0.488_602_5 * z,
        0.488_602_5 * x,
        1.092_548_4 * x * y,
        1.092_548_4 * y * z,
        0.315_391_57 * (3.0 * z * z - 1.0),
        1.092_548_4 * x * z,
        0.546_274_2 * (x * x - y * y),
    ]
}

/// The band of each coefficient.
const BAND: [usize; 9] = [0, 1, 1, 1, 2, 2, 2, 2, 2];

/// Ramamoorthi and Hanrahan's convolution constants of the clamped cosine, per band.
pub const A: [f32; 3] = [PI, 2.0 * PI / 3.0, PI / 4.0];

/// Band 1's weight at which the windowed L2 kernel of a single direction is non-negative
/// everywhere (checked by `the_safe_window_keeps_every_kernel_non_negative`), so any
/// non-negative radiance gives non-negative irradiance.
pub const BAND1_SAFE: f32 = 0.835;

/// The deringing window of band `l` at strength `s` in [0, 1] (module docs).
pub fn window(l: usize, s: f32) -> f32 {
    if l == 1 {
        1.0 - s * (1.0 - BAND1_SAFE)
    } else {
        1.0
    }
}

/// Radiance projected onto the basis, RGB: L_lm (not yet convolved).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Radiance(pub [Vec3; 9]);

impl Radiance {
    /// Adds a sample of radiance `l` from direction `d` with weight `w` (solid angle: `4 pi /
    /// n` for `n` uniform directions).
    pub fn add(&mut self, d: Vec3, l: Vec3, w: f32) {
        for (c, y) in self.0.iter_mut().zip(basis(d)) {
            *c += l * (y * w);
        }
    }

    /// Adds a distant point source: irradiance `e` at normal incidence, from direction `d`
    /// (radiance e times a delta at d).
    pub fn add_delta(&mut self, d: Vec3, e: Vec3) {
        self.add(d, e, 1.0);
    }

    /// The E/pi coefficients with window strength `s` (0: no window, 1: [`BAND1_SAFE`]).
    pub fn irradiance(&self, s: f32) -> Sh9 {
        let mut c = [Vec3::ZERO; 9];
        for (i, v) in self.0.iter().enumerate() {
            let l = BAND[i];
            c[i] = *v * (A[l] * window(l, s) / PI);
        }
        Sh9(c)
    }
}

/// E/pi as L2 SH: `E(n)/pi = sum c[i] basis(n)[i]`, RGB (module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sh9(pub [Vec3; 9]);

impl Sh9 {
    /// E/pi towards unit normal `n`, clamped at 0 (as the shader does; windowed coefficients
    /// do not go below it).
    pub fn eval(&self, n: Vec3) -> Vec3 {
        self.eval_raw(n).max(Vec3::ZERO)
    }

    /// E/pi towards `n` without the clamp.
    pub fn eval_raw(&self, n: Vec3) -> Vec3 {
        self.0.iter().zip(basis(n)).map(|(c, y)| *c * y).sum()
    }

    /// The probe's coefficients from projected radiance, windowed just enough that no
    /// direction of `directions` reads below a thousandth of the mean light (module docs).
    pub fn from_radiance(r: &Radiance, directions: &[Vec3]) -> Self {
        let ok = |sh: &Sh9| {
            let floor = sh.0[0] * (0.282_094_8 * -1e-3);
            directions.iter().all(|&d| sh.eval_raw(d).cmpge(floor).all())
        };
        let plain = r.irradiance(0.0);
        if ok(&plain) {
            return plain;
        }
        let (mut lo, mut hi) = (0.0f32, 1.0f32);
        for _ in 0..16 {
            let mid = 0.5 * (lo + hi);
            if ok(&r.irradiance(mid)) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        r.irradiance(hi)
    }

    /// Weighted sum of probes' coefficients.
    pub fn blend(probes: &[Sh9], weights: &[(u32, f32)]) -> Self {
        let mut c = [Vec3::ZERO; 9];
        for &(p, w) in weights {
            for (o, v) in c.iter_mut().zip(probes[p as usize].0) {
                *o += v * w;
            }
        }
        Sh9(c)
    }

    /// Whether every coefficient is finite.
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|v| v.is_finite())
    }
}

/// `n` directions spread evenly over the sphere (a spherical Fibonacci lattice), each
/// standing for `4 pi / n` steradians.
pub fn sphere_directions(n: usize) -> Vec<Vec3> {
    let golden = PI * (3.0 - 5f32.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2.0 * i as f32 + 1.0) / n as f32;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * i as f32;
            Vec3::new(r * phi.cos(), r * phi.sin(), z)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn project(n: usize, f: impl Fn(Vec3) -> Vec3) -> Radiance {
        let mut r = Radiance::default();
        let w = 4.0 * PI / n as f32;
        for d in sphere_directions(n) {
            r.add(d, f(d), w);
        }
        r
    }

    fn worst(a: &Sh9, b: impl Fn(Vec3) -> Vec3) -> f32 {
        sphere_directions(500).into_iter().map(|n| (a.eval_raw(n) - b(n)).abs().max_element()).fold(0.0, f32::max)
    }

    #[test]
    fn a_constant_sky_gives_its_radiance_everywhere() {
        // A uniform sky of radiance L: E = pi L for every normal, so E/pi = L.
        let l = Vec3::new(0.2, 0.5, 1.0);
        let sh = project(4096, |_| l).irradiance(0.0);
        assert!(worst(&sh, |_| l) < 1e-4 * 1.0, "{}", worst(&sh, |_| l));
        for c in &sh.0[1..] {
            assert!(c.abs().max_element() < 1e-4, "higher bands of a constant: {c}");
        }
    }

    #[test]
    fn a_clamped_cosine_lobe_matches_the_closed_form() {
        // Radiance max(0, w.d): its coefficients are A_l Y_lm(d) (Ramamoorthi and Hanrahan),
        // so the L2 irradiance is sum_l A_l^2 (2l+1)/(4pi) P_l(n.d), divided by pi here.
        let d = Vec3::new(0.3, 0.8, -0.52).normalize();
        let sh = project(8192, |w| Vec3::splat(w.dot(d).max(0.0))).irradiance(0.0);
        let closed = |n: Vec3| {
            let t = n.dot(d);
            let p = [1.0, t, 1.5 * t * t - 0.5];
            let e: f32 = (0..3).map(|l| A[l] * A[l] * (2 * l + 1) as f32 / (4.0 * PI) * p[l]).sum();
            Vec3::splat(e / PI)
        };
        let peak = closed(d).x;
        let err = worst(&sh, closed);
        assert!(err < 1e-3 * peak, "worst {err} of peak {peak}");
        // And the exact irradiance of that lobe, (pi/3)(1 + t)^2 ... checked at two normals: at
        // n = d the exact E is 2pi/3, and L2 is within Ramamoorthi and Hanrahan's few percent.
        let exact_at_d = 2.0 * PI / 3.0 / PI;
        assert!((sh.eval(d).x - exact_at_d).abs() < 0.05 * exact_at_d, "{} vs {exact_at_d}", sh.eval(d).x);
    }

    #[test]
    fn a_point_source_is_exact_and_the_window_keeps_it_non_negative() {
        let d = Vec3::new(-0.2, 0.9, 0.4).normalize();
        let mut r = Radiance::default();
        r.add_delta(d, Vec3::ONE * 2.0);
        let plain = r.irradiance(0.0);
        let dirs = sphere_directions(1024);
        let lowest = |sh: &Sh9| dirs.iter().map(|&n| sh.eval_raw(n).x).fold(f32::MAX, f32::min);
        assert!(lowest(&plain) < -0.03 * plain.eval(d).x, "unwindowed L2 rings below zero");
        let sh = Sh9::from_radiance(&r, &dirs);
        // Checked on directions other than those it was fitted on.
        let floor = sh.0[0].x * 0.282_094_8 * -1e-3 - 1e-6;
        for (i, n) in sphere_directions(20011).into_iter().enumerate() {
            assert!(sh.eval_raw(n).x >= floor, "direction {i} {n}: {}", sh.eval_raw(n).x);
        }
        // Facing the source it keeps most of the cosine's 2 / pi (E/pi of E0 = 2 at normal
        // incidence).
        assert!(sh.eval(d).x > 0.9 * 2.0 / PI && sh.eval(d).x < 2.0 / PI * 1.1, "{}", sh.eval(d).x);
    }

    #[test]
    fn the_safe_window_keeps_every_kernel_non_negative() {
        // The windowed kernel of one direction as a function of t = n.d.
        for k in 0..=2000 {
            let t = -1.0 + k as f32 / 1000.0;
            let p = [1.0, t, 1.5 * t * t - 0.5];
            let e: f32 = (0..3).map(|l| A[l] * window(l, 1.0) * (2 * l + 1) as f32 / (4.0 * PI) * p[l]).sum();
            assert!(e >= 0.0, "t {t}: {e}");
        }
        // Not vacuous: without the window it goes negative.
        let t = -0.533f32;
        let p = [1.0, t, 1.5 * t * t - 0.5];
        let e: f32 = (0..3).map(|l| A[l] * (2 * l + 1) as f32 / (4.0 * PI) * p[l]).sum();
        assert!(e < 0.0);
    }
}
