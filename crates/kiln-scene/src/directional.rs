//! Directional lightmaps (docs/FORMAT.md, "Direction pages"): what a texel of a direction page
//! holds and how a renderer turns it, with the baked layer's E/pi at the surface's normal,
//! into E/pi at any normal near it (a normal-mapped one).
//!
//! A direction texel is RGBA8, linear: RGB the unit direction `d` towards the baked punctual
//! lights (the direction of their irradiance vector, each light's irradiance on a plane
//! facing it times its direction, summed by luminance), `* 0.5 + 0.5`; A the ratio
//! `m = |V| / lum(E0)` of that vector's length to the luminance of the texel's whole baked
//! light E0 (both as E/pi), stored as `m / (1 + m)`. At a normal `n` of a surface whose
//! interpolated normal is `n0`:
//!
//! ```text
//! p0   = min(m · max(n0·d, 0), 1)                      the punctual lights' share of E0
//! E(n) = E0 · ((1 − p0) · (1 + n·n0) / 2 + m · max(n·d, 0))
//! ```
//!
//! so E(n0) = E0, the punctual part follows Lambert's cosine exactly for one light (and for
//! several of one colour above both horizons), and the soft rest (sky, emitters, bounces) is
//! taken as even over the surface's hemisphere, of which a tilted normal sees
//! (1 + cos θ) / 2. The GLSL twin is `kiln-render/src/shaders/prebaked.glsl`.

use glam::Vec3;

/// The largest ratio `m` a direction texel holds: A = 254 (a light grazing at 1/254 of its
/// normal-incidence irradiance); A is never 255, where `m / (1 + m)` has no finite inverse.
pub const MAX_RATIO: f32 = 254.0;

/// Rec. 709 luminance of linear RGB: the weight of each channel in the ratio `m`.
pub fn luminance(c: Vec3) -> f32 {
    0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z
}

/// The direction texel of irradiance vector `vector` (E/pi units, luminance) at a texel whose
/// baked layer holds `e0` (E/pi, RGB).
pub fn encode(vector: Vec3, e0: Vec3) -> [u8; 4] {
    let len = vector.length();
    let lum = luminance(e0);
    // NaN lengths and luminances hold no direction either.
    let usable = len.is_finite() && len > 1e-12 && lum.is_finite() && lum > 0.0;
    if !usable {
        return [128, 128, 128, 0];
    }
    let d = vector / len;
    let m = (len / lum).min(MAX_RATIO);
    let byte = |x: f32| (x * 255.0).round().clamp(0.0, 255.0) as u8;
    [byte(d.x * 0.5 + 0.5), byte(d.y * 0.5 + 0.5), byte(d.z * 0.5 + 0.5), byte(m / (1.0 + m)).min(254)]
}

/// A direction texel (or a bilinear mix of them, as four 0..1 values) as (unit direction, m).
pub fn decode(texel: [f32; 4]) -> (Vec3, f32) {
    let d = Vec3::new(texel[0], texel[1], texel[2]) * 2.0 - Vec3::ONE;
    let a = texel[3].min(254.0 / 255.0);
    (d / d.length_squared().max(1e-4).sqrt(), a / (1.0 - a))
}

/// E/pi at unit normal `n` of a texel whose baked layer holds `e0` at the interpolated normal
/// `n0`, with direction `d` and ratio `m` ([`decode`]): the module's formula.
pub fn at_normal(e0: Vec3, d: Vec3, m: f32, n: Vec3, n0: Vec3) -> Vec3 {
    let p0 = (m * n0.dot(d).max(0.0)).min(1.0);
    e0 * ((1.0 - p0) * (1.0 + n.dot(n0)) * 0.5 + m * n.dot(d).max(0.0))
}

/// Cycles' bump shadowing term (Conty Estevez, Lecocq and Stein, "A Microfacet-Based
/// Shadowing Function to Solve the Bump Terminator Problem", Ray Tracing Gems, 2019), which
/// Cycles multiplies onto a diffuse surface's light where a normal map changes its normal `n`
/// from the surface's `n0`, for unit direction `l` to the light: g = n0.l / (n.l n0.n), 1 for
/// g >= 1, 0 below 0, else -g^3 + g^2 + g. The GLSL twin is `kiln-render/src/shaders/bump.glsl`.
pub fn bump_shadowing(n: Vec3, n0: Vec3, l: Vec3) -> f32 {
    let below = n.dot(l) * n0.dot(n);
    let g = if below > 0.0 { n0.dot(l) / below } else { 0.0 };
    if g >= 1.0 {
        return 1.0;
    }
    let g = g.max(0.0);
    g * (1.0 + g - g * g)
}

/// [`bump_shadowing`] over light even over the hemisphere, for a mapped normal at cosine `c`
/// to the surface's: the cosine-weighted mean of the term, fitted by 1 − 0.3 √(1 − c), floored
/// at 0.87 (within 0.01 of the integral up to 50 degrees of tilt). The GLSL twin is
/// `bump_shadowing_even` in `kiln-render/src/shaders/bump.glsl`.
pub fn bump_shadowing_even(c: f32) -> f32 {
    (1.0 - 0.3 * (1.0 - c).max(0.0).sqrt()).max(0.87)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_light_follows_lamberts_cosine_and_the_soft_rest_the_hemisphere() {
        let n0 = Vec3::Y;
        let l = Vec3::new(0.9, 0.3, 0.0).normalize();
        // A light of normal-incidence E/pi 10 beside soft light of 2 at n0.
        let (direct, soft) = (10.0, 2.0);
        let e0 = Vec3::splat(direct * n0.dot(l) + soft);
        let (d, m) = decode(encode(l * direct, e0).map(|b| b as f32 / 255.0));
        for tilt in [-0.4f32, -0.1, 0.0, 0.2, 0.5] {
            let n = Vec3::new(tilt.sin(), tilt.cos(), 0.0);
            let want = direct * n.dot(l).max(0.0) + soft * (1.0 + n.dot(n0)) * 0.5;
            let got = at_normal(e0, d, m, n, n0).x;
            assert!((got - want).abs() < 0.01 * want, "tilt {tilt}: {got} vs {want}");
        }
        assert!((at_normal(e0, d, m, n0, n0).x - e0.x).abs() < 1e-3 * e0.x, "exact at the surface's own normal");
    }

    #[test]
    fn bump_shadowing_is_the_papers_smoothed_step() {
        let n0 = Vec3::Z;
        // No normal map, or light from the side the mapped normal leans away from (where it
        // sees less light than the surface): no shadowing.
        assert_eq!(bump_shadowing(n0, n0, Vec3::new(0.6, 0.0, 0.8)), 1.0);
        let n = Vec3::new(0.3, 0.0, 1.0).normalize();
        assert_eq!(bump_shadowing(n, n0, Vec3::new(-0.9, 0.0, 0.3).normalize()), 1.0);
        // A low light on the side it leans to, which the bump's slope would catch more of
        // than the surface allows: g = n0.l / (n.l n0.n) < 1, -g^3 + g^2 + g.
        let l = Vec3::new(0.9, 0.0, 0.3).normalize();
        let g = n0.dot(l) / (n.dot(l) * n0.dot(n));
        assert!(g > 0.0 && g < 1.0, "g = {g}");
        assert!((bump_shadowing(n, n0, l) - (-g * g * g + g * g + g)).abs() < 1e-6);
        // Continuous at g = 1, and nothing from under the surface or behind the mapped normal.
        let edge = |x: f32| bump_shadowing(n, n0, Vec3::new(x, 0.0, 0.5).normalize());
        // From the shadowed side (the light low on +x) towards the unshadowed one.
        let x1 = (0..1000).map(|i| 2.0 - i as f32 * 0.002).find(|&x| edge(x) >= 1.0).unwrap();
        assert!(x1 > 0.0 && edge(x1 + 0.002) > 0.999, "continuous where g reaches 1 (x = {x1})");
        assert!(edge(2.0) < 0.9, "a low light on the leaning side is shadowed");
        assert_eq!(bump_shadowing(n, n0, Vec3::new(0.9, 0.0, -0.1).normalize()), 0.0, "under the surface");
        assert_eq!(bump_shadowing(n, n0, Vec3::new(-1.0, 0.0, 0.2).normalize()), 0.0, "behind the mapped normal");
    }

    #[test]
    fn the_even_lights_bump_shadowing_fits_its_integral() {
        // Midpoint quadrature of the cosine-weighted term over the hemisphere about n0.
        let n0 = Vec3::Z;
        for degrees in [5.0f32, 10.0, 20.0, 30.0, 40.0, 50.0] {
            let t = degrees.to_radians();
            let n = Vec3::new(t.sin(), 0.0, t.cos());
            let (mut shadowed, mut all) = (0.0f64, 0.0f64);
            let (rings, steps) = (200, 400);
            for i in 0..rings {
                let theta = (i as f32 + 0.5) / rings as f32 * std::f32::consts::FRAC_PI_2;
                for j in 0..steps {
                    let phi = (j as f32 + 0.5) / steps as f32 * std::f32::consts::TAU;
                    let l = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
                    let w = (n.dot(l).max(0.0) * theta.sin()) as f64;
                    all += w;
                    shadowed += w * bump_shadowing(n, n0, l) as f64;
                }
            }
            let (want, got) = (shadowed / all, bump_shadowing_even(t.cos()) as f64);
            assert!((got - want).abs() < 0.01, "{degrees} degrees: fit {got:.4}, integral {want:.4}");
        }
    }

    #[test]
    fn texels_without_punctual_light_hold_no_direction() {
        assert_eq!(encode(Vec3::ZERO, Vec3::ONE), [128, 128, 128, 0]);
        assert_eq!(encode(Vec3::X, Vec3::ZERO)[3], 0);
        let (_, m) = decode([0.5, 0.5, 0.5, 0.0]);
        assert_eq!(m, 0.0);
        // A grazing light's ratio is capped where A stays invertible.
        assert_eq!(encode(Vec3::X * 1e6, Vec3::ONE)[3], 254);
    }
}
