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
//!
//! A *soft direction page* (FORMAT.md, "Soft direction pages") turns the soft rest by where
//! it comes from: its texel holds the deviation `G'` of the soft light's L1 gradient from the
//! even hemisphere's (rgb its direction `* 0.5 + 0.5`, a = |G'| / (1 + |G'|)), and the soft
//! rest's share of E0 is then turned by
//!
//! ```text
//! t(n) = max((1 + n·n0) / 2 + (n − n0)·G', 0)
//! ```
//!
//! which is today's even rule where G' = 0 (texels, files and draws without the page).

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
    encode_unit_ratio(vector / len, len / lum)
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

/// E/pi at unit normal `n` as [`at_normal`], the soft rest turned by its gradient deviation
/// `soft` ([`decode_soft`]; zero: even over the hemisphere, exactly [`at_normal`]).
pub fn at_normal_soft(e0: Vec3, d: Vec3, m: f32, soft: Vec3, n: Vec3, n0: Vec3) -> Vec3 {
    let p0 = (m * n0.dot(d).max(0.0)).min(1.0);
    e0 * ((1.0 - p0) * soft_turn(soft, n, n0) + m * n.dot(d).max(0.0))
}

/// What a tilted normal `n` sees of soft light at a surface of normal `n0`, relative to E at
/// n0, for gradient deviation `soft`: `max((1 + n·n0) / 2 + (n − n0)·soft, 0)` (module docs).
pub fn soft_turn(soft: Vec3, n: Vec3, n0: Vec3) -> f32 {
    ((1.0 + n.dot(n0)) * 0.5 + (n - n0).dot(soft)).max(0.0)
}

/// The deviation G' of the soft light's L1 gradient from the even hemisphere's at a texel of
/// unit normal `n0`, from the soft light's moments (luminance, over the hemisphere): `e` = ∫ L
/// cos, `vector` = ∫ L ω, `radiance` = ∫ L. The gradient is `δ V / E` with directionality
/// `δ = |V| / ∫ L`: for light even over the hemisphere (δ = 1/2, V = E n0) it is n0 / 2, the
/// (1 + cos θ) / 2 rule, so G' = 0; for light from one direction (δ = 1) it gives Lambert's
/// cosine exactly. Zero (even) where there is no soft light.
pub fn soft_deviation(e: f32, vector: Vec3, radiance: f32, n0: Vec3) -> Vec3 {
    let len = vector.length();
    let usable = e.is_finite() && e > 0.0 && radiance.is_finite() && radiance > 0.0 && len.is_finite();
    match usable {
        true => vector * (len / (radiance * e)) - n0 * 0.5,
        false => Vec3::ZERO,
    }
}

/// The soft direction texel of gradient deviation `deviation` ([`soft_deviation`]): its
/// direction and its length (capped at [`MAX_RATIO`]); (128, 128, 128, 0), even, for none.
pub fn encode_soft(deviation: Vec3) -> [u8; 4] {
    let len = deviation.length();
    match len.is_finite() && len > 1e-6 {
        true => encode_unit_ratio(deviation / len, len),
        false => [128, 128, 128, 0],
    }
}

/// A soft direction texel (or a bilinear mix, as four 0..1 values): the gradient deviation G'.
pub fn decode_soft(texel: [f32; 4]) -> Vec3 {
    let (d, g) = decode(texel);
    d * g
}

/// Unit direction `d` as `* 0.5 + 0.5` and ratio `g` as `g / (1 + g)`, capped at
/// [`MAX_RATIO`]: a texel of either page.
fn encode_unit_ratio(d: Vec3, g: f32) -> [u8; 4] {
    let g = g.min(MAX_RATIO);
    let byte = |x: f32| (x * 255.0).round().clamp(0.0, 255.0) as u8;
    [byte(d.x * 0.5 + 0.5), byte(d.y * 0.5 + 0.5), byte(d.z * 0.5 + 0.5), byte(g / (1.0 + g)).min(254)]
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

    /// Numerical moments and irradiance of radiance `l` over the hemisphere about +Z: (∫ L cos,
    /// ∫ L ω, ∫ L) and E at normal `n` (midpoint rule on a fine grid).
    fn integrate(l: &dyn Fn(Vec3) -> f32, normals: &[Vec3]) -> (f32, Vec3, f32, Vec<f32>) {
        let (rings, steps) = (300, 600);
        let (mut e, mut v, mut r) = (0.0f64, [0.0f64; 3], 0.0f64);
        let mut at = vec![0.0f64; normals.len()];
        for i in 0..rings {
            let theta = (i as f32 + 0.5) / rings as f32 * std::f32::consts::FRAC_PI_2;
            for j in 0..steps {
                let phi = (j as f32 + 0.5) / steps as f32 * std::f32::consts::TAU;
                let w = Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos());
                let dw = (theta.sin() * std::f32::consts::FRAC_PI_2 / rings as f32 * std::f32::consts::TAU / steps as f32) as f64;
                let lw = l(w) as f64 * dw;
                e += lw * w.z as f64;
                r += lw;
                for k in 0..3 {
                    v[k] += lw * w[k] as f64;
                }
                for (a, n) in at.iter_mut().zip(normals) {
                    *a += lw * n.dot(w).max(0.0) as f64;
                }
            }
        }
        (e as f32, Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32), r as f32, at.into_iter().map(|x| x as f32).collect())
    }

    fn tilted_normals() -> Vec<Vec3> {
        let mut out = Vec::new();
        for tilt in [10.0f32, 20.0, 27.0] {
            for k in 0..12 {
                let (t, a) = (tilt.to_radians(), (k as f32 * 30.0).to_radians());
                out.push(Vec3::new(t.sin() * a.cos(), t.sin() * a.sin(), t.cos()));
            }
        }
        out
    }

    #[test]
    fn soft_light_from_one_side_turns_by_its_gradient() {
        let n0 = Vec3::Z;
        let normals = tilted_normals();
        // A lit floor below a wall: radiance from the lower half of the wall's hemisphere,
        // brighter towards the floor right below (as a spot-lit floor seen from a wall).
        let floor = |w: Vec3| if w.y < 0.0 { 0.3 - w.y } else { 0.0 };
        let (e, v, r, want) = integrate(&floor, &normals);
        let soft = decode_soft(encode_soft(soft_deviation(e, v, r, n0)).map(|b| b as f32 / 255.0));
        let (mut worst_l1, mut worst_even) = (0.0f32, 0.0f32);
        for (n, want) in normals.iter().zip(&want) {
            let got = e * soft_turn(soft, *n, n0);
            let even = e * soft_turn(Vec3::ZERO, *n, n0);
            worst_l1 = worst_l1.max((got / want - 1.0).abs());
            worst_even = worst_even.max((even / want - 1.0).abs());
        }
        eprintln!("floor below: worst {:.1}% turned by the gradient, {:.1}% by the even rule", worst_l1 * 100.0, worst_even * 100.0);
        // The even rule is off by far more here; the gradient's, by its linear form.
        assert!(worst_l1 < 0.12, "turned by the gradient: worst {:.1}%", worst_l1 * 100.0);
        assert!(worst_even > 0.5, "the even rule is what this is for: worst {:.1}%", worst_even * 100.0);
        // Exact at the surface's own normal.
        assert!((soft_turn(soft, n0, n0) - 1.0).abs() < 1e-6);
    }

    #[test]
    fn soft_light_even_over_the_hemisphere_turns_as_before_and_one_direction_by_lamberts_cosine() {
        let n0 = Vec3::Z;
        let normals = tilted_normals();
        let (e, v, r, want) = integrate(&|_| 1.0, &normals);
        let soft = decode_soft(encode_soft(soft_deviation(e, v, r, n0)).map(|b| b as f32 / 255.0));
        assert!(soft.length() < 0.01, "even light: no deviation ({soft})");
        for (n, want) in normals.iter().zip(&want) {
            assert!((e * soft_turn(soft, *n, n0) / want - 1.0).abs() < 0.01, "{n}");
        }
        // A small bright patch (10 degrees across) 60 degrees off the normal: near Lambert's
        // cosine about its centre.
        let c = Vec3::new(0.0, -60f32.to_radians().sin(), 60f32.to_radians().cos());
        let patch = |w: Vec3| if w.dot(c) > 5f32.to_radians().cos() { 1.0 } else { 0.0 };
        let (e, v, r, want) = integrate(&patch, &normals);
        let soft = decode_soft(encode_soft(soft_deviation(e, v, r, n0)).map(|b| b as f32 / 255.0));
        for (n, want) in normals.iter().zip(&want) {
            assert!((e * soft_turn(soft, *n, n0) / want - 1.0).abs() < 0.05, "{n}");
        }
        // No soft light: the even texel.
        assert_eq!(encode_soft(soft_deviation(0.0, Vec3::ZERO, 0.0, n0)), [128, 128, 128, 0]);
        assert_eq!(decode_soft([128.0 / 255.0, 128.0 / 255.0, 128.0 / 255.0, 0.0]), Vec3::ZERO);
    }

    #[test]
    fn without_a_soft_page_the_turn_is_todays() {
        let (n0, d) = (Vec3::Y, Vec3::new(0.6, 0.8, 0.0));
        for n in [Vec3::Y, Vec3::new(0.3, 0.95, 0.0).normalize(), Vec3::new(0.0, 0.9, -0.43).normalize()] {
            assert_eq!(at_normal_soft(Vec3::ONE, d, 0.5, Vec3::ZERO, n, n0), at_normal(Vec3::ONE, d, 0.5, n, n0));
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
