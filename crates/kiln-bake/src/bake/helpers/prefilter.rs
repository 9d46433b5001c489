//! Reflection probes' mip chain: level 0 is the capture; level k is the capture prefiltered
//! for roughness [`level_roughness`]`(k, levels)` with the light model's lobe
//! (`kiln-render/src/shaders/specular.glsl`): normalised Blinn-Phong of exponent
//! n = 2 / alpha^2 - 2, alpha = max(r, 1/8)^2, under the N = V = R assumption, where the
//! half vector sits halfway between R and L, so a texel towards L weighs cos(theta / 2)^n =
//! ((1 + R.L) / 2)^(n / 2) times its solid angle (theta the angle between R and L).
//!
//! Brute force, each destination texel summing the source texels of its lobe: from the
//! capture's box-filtered mip whose texels are at most half the lobe's width (at least 8 a
//! side, never coarser than the level itself), and only inside the cone where the weight
//! exceeds [`CUTOFF`] of its peak (a window per face, from the cone's rim projected onto the
//! face). A written-out loop rather than a crate: the lobe is kiln's own, and the sums are
//! small (a 128-texel probe's chain costs about 20 million weights).

use glam::Vec3;
use kiln_scene::reflection::{level_roughness, CubeFace, FACES};
use rayon::prelude::*;

/// A cube's six faces (in [`FACES`] order), each `size * size` texels, row 0 at the top.
pub type Faces = [Vec<Vec3>; 6];

/// Weights below this fraction of the lobe's peak are left out (their sum is about this
/// fraction of the whole).
pub const CUTOFF: f32 = 1e-4;

/// The light model's Blinn-Phong exponent for roughness `r` (specular.glsl's
/// `specular_exponent`).
pub fn specular_exponent(r: f32) -> f32 {
    let a = r.max(0.125).powi(2);
    2.0 / (a * a) - 2.0
}

/// The complete mip chain of `level0` (`size` a side, a power of two): `log2(size) + 1`
/// levels down to 1x1, each prefiltered for its roughness.
pub fn mip_chain(level0: Faces, size: u32) -> Vec<Faces> {
    let levels = size.trailing_zeros() as usize + 1;
    // The box-filtered mips the prefilter reads from.
    let mut boxes = vec![level0];
    for j in 1..levels {
        let s = size >> j;
        let prev = &boxes[j - 1];
        let next: Faces = std::array::from_fn(|f| {
            let p = &prev[f];
            (0..s * s)
                .map(|i| {
                    let (x, y) = (2 * (i % s), 2 * (i / s));
                    let at = |x: u32, y: u32| p[(y * 2 * s + x) as usize];
                    (at(x, y) + at(x + 1, y) + at(x, y + 1) + at(x + 1, y + 1)) * 0.25
                })
                .collect()
        });
        boxes.push(next);
    }
    let mut chain = vec![boxes[0].clone()];
    for k in 1..levels {
        let n = specular_exponent(level_roughness(k, levels));
        // The lobe's width (its standard deviation in theta: cos(theta/2)^n ~ exp(-n theta^2 / 8)).
        let width = 2.0 / n.max(1e-6).sqrt();
        let want = (std::f32::consts::PI / width).ceil().max(8.0) as u32;
        let m = want.next_power_of_two().clamp(size >> k, size).min(size);
        let j = (size / m).trailing_zeros() as usize;
        chain.push(prefilter(&boxes[j], m, size >> k, n));
    }
    chain
}

/// `source` (`m` a side) prefiltered with the lobe of exponent `n` into faces `s` a side.
pub fn prefilter(source: &Faces, m: u32, s: u32, n: f32) -> Faces {
    let texels: Vec<(Vec3, f32)> =
        FACES.iter().flat_map(|f| (0..m * m).map(move |i| (f.texel_direction(i % m, i / m, m), solid_angle(i % m, i / m, m)))).collect();
    // Where the weight falls to CUTOFF of its peak: ((1 + c) / 2)^(n / 2) = CUTOFF.
    let c_min = 2.0 * CUTOFF.powf(2.0 / n.max(1e-6)) - 1.0;
    let out: Vec<Vec3> = (0..6 * s * s)
        .into_par_iter()
        .map(|i| {
            let face = FACES[(i / (s * s)) as usize];
            let r = face.texel_direction(i % s, (i / s) % s, s);
            let (mut sum, mut weight) = (Vec3::ZERO, 0.0f32);
            for (f, &src) in FACES.iter().enumerate() {
                let Some((x0, x1, y0, y1)) = window(src, r, c_min, m) else { continue };
                for y in y0..y1 {
                    for x in x0..x1 {
                        let t = f * (m * m) as usize + (y * m + x) as usize;
                        let (l, omega) = texels[t];
                        let c = r.dot(l);
                        if c < c_min {
                            continue;
                        }
                        let w = ((1.0 + c) * 0.5).powf(0.5 * n) * omega;
                        sum += source[f][(y * m + x) as usize] * w;
                        weight += w;
                    }
                }
            }
            if weight > 0.0 {
                sum / weight
            } else {
                Vec3::ZERO
            }
        })
        .collect();
    std::array::from_fn(|f| out[f * (s * s) as usize..(f + 1) * (s * s) as usize].to_vec())
}

/// The solid angle of texel (`x`, `y`) of a face `m` texels on a side: the integral of
/// dA / (1 + u^2 + v^2)^(3/2) over it, from its corners (atan(u v / sqrt(1 + u^2 + v^2))).
pub fn solid_angle(x: u32, y: u32, m: u32) -> f32 {
    let corner = |u: f64, v: f64| (u * v).atan2((1.0 + u * u + v * v).sqrt());
    let at = |i: u32| 2.0 * i as f64 / m as f64 - 1.0;
    let (u0, u1, v0, v1) = (at(x), at(x + 1), at(y), at(y + 1));
    (corner(u1, v1) - corner(u0, v1) - corner(u1, v0) + corner(u0, v0)) as f32
}

/// The texel rectangle [x0, x1) x [y0, y1) of face `face` (`m` a side) that holds every
/// direction within the cone about `r` where r.d >= `c_min`; `None` when the cone misses the
/// face. The whole face when the cone reaches the face's horizon.
fn window(face: CubeFace, r: Vec3, c_min: f32, m: u32) -> Option<(u32, u32, u32, u32)> {
    let axis = face.direction(0.5, 0.5);
    let whole = Some((0, m, 0, m));
    if c_min <= 0.0 {
        return whole;
    }
    let (sin, cos) = ((1.0 - c_min * c_min).max(0.0).sqrt(), c_min);
    let tangent = if r.x.abs() < 0.9 { Vec3::X } else { Vec3::Y }.cross(r).normalize();
    let bitangent = r.cross(tangent);
    const RIM: usize = 32;
    let rim: Vec<Vec3> = (0..RIM)
        .map(|i| {
            let phi = i as f32 * std::f32::consts::TAU / RIM as f32;
            r * cos + (tangent * phi.cos() + bitangent * phi.sin()) * sin
        })
        .collect();
    let ahead: Vec<f32> = rim.iter().map(|d| d.dot(axis)).collect();
    if ahead.iter().all(|a| *a <= 0.0) && r.dot(axis) <= 0.0 {
        return None;
    }
    if ahead.iter().any(|a| *a <= 1e-3) {
        return whole;
    }
    // The face's s and t axes: direction(s, t) = axis + (2s - 1) u + (2t - 1) v.
    let u = face.direction(1.0, 0.5) - axis;
    let v = face.direction(0.5, 1.0) - axis;
    let (mut s0, mut s1, mut t0, mut t1) = (f32::MAX, f32::MIN, f32::MAX, f32::MIN);
    for (d, a) in rim.iter().zip(&ahead) {
        let p = *d / *a;
        let (s, t) = (0.5 * (p.dot(u) + 1.0), 0.5 * (p.dot(v) + 1.0));
        (s0, s1, t0, t1) = (s0.min(s), s1.max(s), t0.min(t), t1.max(t));
    }
    let lo = |x: f32| ((x * m as f32).floor() as i64 - 1).clamp(0, m as i64) as u32;
    let hi = |x: f32| ((x * m as f32).ceil() as i64 + 1).clamp(0, m as i64) as u32;
    let (x0, x1, y0, y1) = (lo(s0), hi(s1), lo(t0), hi(t1));
    (x0 < x1 && y0 < y1).then_some((x0, x1, y0, y1))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A cube of black texels but one of value `v` at (face, x, y), `m` a side.
    fn one_bright(m: u32, face: usize, x: u32, y: u32, v: f32) -> Faces {
        let mut faces: Faces = std::array::from_fn(|_| vec![Vec3::ZERO; (m * m) as usize]);
        faces[face][(y * m + x) as usize] = Vec3::splat(v);
        faces
    }

    /// The texel's solid angle by brute force: 64 x 64 sub-squares of dA / r^3 (independent
    /// of the closed form above).
    fn numeric_solid_angle(x: u32, y: u32, m: u32) -> f64 {
        let k = 64;
        let side = 2.0 / m as f64 / k as f64;
        let mut sum = 0.0;
        for j in 0..k {
            for i in 0..k {
                let u = -1.0 + 2.0 * x as f64 / m as f64 + (i as f64 + 0.5) * side;
                let v = -1.0 + 2.0 * y as f64 / m as f64 + (j as f64 + 0.5) * side;
                sum += side * side / (1.0 + u * u + v * v).powf(1.5);
            }
        }
        sum
    }

    #[test]
    fn texel_solid_angles_sum_to_the_sphere() {
        let m = 16;
        let total: f64 = (0..m * m).map(|i| solid_angle(i % m, i / m, m) as f64).sum::<f64>() * 6.0;
        assert!((total - 4.0 * std::f64::consts::PI).abs() < 1e-4, "{total}");
        for (x, y) in [(0, 0), (3, 9), (7, 8)] {
            assert!((solid_angle(x, y, m) as f64 - numeric_solid_angle(x, y, m)).abs() < 1e-6);
        }
    }

    /// One bright texel prefiltered: every destination texel against the closed-form lobe,
    /// value * ((1 + R.L) / 2)^(n/2) * its solid angle over the lobe's integral over the
    /// sphere, 4 pi / (n / 2 + 1).
    #[test]
    fn one_bright_texel_spreads_as_the_closed_form_lobe() {
        let m = 32;
        let (face, x, y, v) = (4, 13, 20, 1000.0);
        let src = one_bright(m, face, x, y, v);
        let l = FACES[face].texel_direction(x, y, m);
        let omega = numeric_solid_angle(x, y, m);
        for (r, s) in [(0.25f32, 32), (0.5, 16), (0.75, 8), (1.0, 4)] {
            let n = specular_exponent(r) as f64;
            let out = prefilter(&src, m, s, n as f32);
            let integral = 4.0 * std::f64::consts::PI / (n / 2.0 + 1.0);
            let (mut worst, mut total_ours, mut total_want) = (0.0f64, 0.0f64, 0.0f64);
            for (f, texels) in out.iter().enumerate() {
                for (i, got) in texels.iter().enumerate() {
                    let d = FACES[f].texel_direction(i as u32 % s, i as u32 / s, s);
                    let c = d.dot(l) as f64;
                    let want = v as f64 * ((1.0 + c) / 2.0).powf(n / 2.0) * omega / integral;
                    let peak = v as f64 * omega / integral;
                    worst = worst.max((got.x as f64 - want).abs() / peak);
                    let o = solid_angle(i as u32 % s, i as u32 / s, s) as f64;
                    total_ours += got.x as f64 * o;
                    total_want += want * o;
                }
            }
            // Within 3% of the lobe's peak everywhere, and the light it spreads within 3%.
            assert!(worst < 0.03, "roughness {r}: worst {worst}");
            assert!((total_ours / total_want - 1.0).abs() < 0.03, "roughness {r}: {total_ours} vs {total_want}");
        }
    }

    #[test]
    fn the_chain_is_complete_and_keeps_a_uniform_cube_uniform() {
        let size = 16;
        let level0: Faces = std::array::from_fn(|_| vec![Vec3::new(0.5, 1.0, 2.0); (size * size) as usize]);
        let chain = mip_chain(level0, size);
        assert_eq!(chain.len(), 5);
        for (k, level) in chain.iter().enumerate() {
            for face in level {
                assert_eq!(face.len(), ((size >> k) * (size >> k)) as usize);
                assert!(face.iter().all(|t| (*t - Vec3::new(0.5, 1.0, 2.0)).length() < 1e-4), "level {k}");
            }
        }
    }

    #[test]
    fn the_last_level_is_the_cube_s_mean_radiance() {
        let size = 8;
        let chain = mip_chain(one_bright(size, 2, 3, 4, 100.0), size);
        let last = chain.last().unwrap();
        let want = 100.0 * numeric_solid_angle(3, 4, size) / (4.0 * std::f64::consts::PI);
        for face in last {
            assert!((face[0].x as f64 - want).abs() < 1e-3 * want + 1e-6, "{} vs {want}", face[0].x);
        }
    }
}
