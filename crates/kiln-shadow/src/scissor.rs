//! Each light's screen bounds, for the scissor of its stencil clear, volumes and light pass.

use glam::{Mat4, Vec3, Vec4};

/// A pixel rectangle in GL's convention (origin at the bottom left).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ScissorRect {
    /// Left edge, in pixels from the left.
    pub x: i32,
    /// Bottom edge, in pixels from the bottom.
    pub y: i32,
    /// Width in pixels (positive).
    pub width: i32,
    /// Height in pixels (positive).
    pub height: i32,
}

/// Distance beyond which a point light of peak irradiance `intensity` (times colour, at
/// 1 m) contributes less than `threshold` irradiance with inverse-square falloff, capped by
/// the light's `range` when it has one. With OpenGL attenuation factors the distance solves
/// kc + kl d + kq d^2 = intensity / threshold.
pub fn light_cutoff_distance(intensity: f32, range: Option<f32>, attenuation: Option<[f32; 3]>, threshold: f32) -> f32 {
    let ratio = (intensity / threshold.max(1e-12)).max(0.0);
    let d = match attenuation {
        Some([kc, kl, kq]) if kc + kl + kq > 0.0 => {
            if kq > 0.0 {
                (-kl + (kl * kl - 4.0 * kq * (kc - ratio)).max(0.0).sqrt()) / (2.0 * kq)
            } else if kl > 0.0 {
                ((ratio - kc) / kl).max(0.0)
            } else if kc < ratio {
                f32::INFINITY
            } else {
                0.0
            }
        }
        _ => ratio.sqrt(),
    };
    match range {
        Some(r) if r > 0.0 => d.min(r),
        _ => d,
    }
}

/// The screen rectangle that holds the light's sphere of influence, or `None` when the sphere
/// is entirely off screen. `Some(full screen)` when it cannot be bounded (the eye inside it,
/// or the sphere crossing the eye plane). `view_proj` maps world to clip space.
pub fn light_scissor(view_proj: &Mat4, view: &Mat4, center: Vec3, radius: f32, width: u32, height: u32) -> Option<ScissorRect> {
    let full = ScissorRect { x: 0, y: 0, width: width as i32, height: height as i32 };
    if !radius.is_finite() {
        return Some(full);
    }
    // Near the eye plane the projection of the sphere's box is unbounded.
    let c_view = view.transform_point3(center);
    if -c_view.z - radius <= 1e-4 {
        return Some(full);
    }
    // The projected corners of the sphere's bounding cube bound its projection.
    let (mut lo, mut hi) = (glam::Vec2::splat(f32::INFINITY), glam::Vec2::splat(f32::NEG_INFINITY));
    for i in 0..8 {
        let corner = center
            + Vec3::new(
                if i & 1 == 0 { -radius } else { radius },
                if i & 2 == 0 { -radius } else { radius },
                if i & 4 == 0 { -radius } else { radius },
            );
        let clip: Vec4 = *view_proj * corner.extend(1.0);
        if clip.w <= 1e-6 {
            return Some(full);
        }
        let ndc = glam::Vec2::new(clip.x, clip.y) / clip.w;
        lo = lo.min(ndc);
        hi = hi.max(ndc);
    }
    pixel_rect(lo, hi, width, height)
}

/// The pixels covering the NDC rectangle `lo..hi`, clamped to the image; `None` if empty.
pub(crate) fn pixel_rect(lo: glam::Vec2, hi: glam::Vec2, width: u32, height: u32) -> Option<ScissorRect> {
    let to_px = |v: f32, size: u32| (v * 0.5 + 0.5) * size as f32;
    let x0 = to_px(lo.x, width).floor().max(0.0) as i32;
    let y0 = to_px(lo.y, height).floor().max(0.0) as i32;
    let x1 = (to_px(hi.x, width).ceil() as i32).min(width as i32);
    let y1 = (to_px(hi.y, height).ceil() as i32).min(height as i32);
    if x1 <= x0 || y1 <= y0 {
        return None;
    }
    Some(ScissorRect { x: x0, y: y0, width: x1 - x0, height: y1 - y0 })
}

/// Is pixel position `px` inside `rect`, or within a pixel of it (the rectangle's rounding)?
#[cfg(test)]
pub(crate) fn within_a_pixel(px: (f32, f32), rect: ScissorRect) -> bool {
    px.0 >= rect.x as f32 - 1.0
        && px.0 <= (rect.x + rect.width) as f32 + 1.0
        && px.1 >= rect.y as f32 - 1.0
        && px.1 <= (rect.y + rect.height) as f32 + 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inverse_square_cutoff_and_range() {
        assert!((light_cutoff_distance(100.0, None, None, 1.0) - 10.0).abs() < 1e-5);
        assert_eq!(light_cutoff_distance(100.0, Some(3.0), None, 1.0), 3.0);
        // Linear attenuation alone (OpenGL's kl term): 1 / (kl d) = threshold / I.
        assert!((light_cutoff_distance(10.0, None, Some([0.0, 2.0, 0.0]), 1.0) - 5.0).abs() < 1e-5);
        let d = light_cutoff_distance(10.0, None, Some([1.0, 0.5, 0.25]), 0.5);
        assert!((1.0 + 0.5 * d + 0.25 * d * d - 20.0).abs() < 1e-3);
    }

    /// Every receiver point whose segment to the light crosses the caster's sphere projects
    /// inside the shadow scissor: for a light below the caster's top (the shadow runs far
    /// along the floor), beside it, and for a directional light.
    #[test]
    fn shadow_scissor_holds_every_shadowed_receiver_point() {
        let view = Mat4::look_at_rh(Vec3::new(0.5, 4.5, 5.0), Vec3::ZERO, Vec3::Y);
        let vp = Mat4::perspective_rh_gl(50f32.to_radians(), 4.0 / 3.0, 0.05, 100.0) * view;
        let receivers = (Vec3::new(-5.0, 0.0, -5.0), Vec3::new(5.0, 1.4, 5.0));
        let (c, r) = (Vec3::new(1.2, 0.7, 0.0), 0.9);
        for light in [Vec4::new(0.0, 1.2, 0.1, 1.0), Vec4::new(-2.5, 3.0, 2.0, 1.0), Vec3::new(-1.0, 2.0, 0.5).normalize().extend(0.0)] {
            let rect = shadow_scissor(&vp, light, &[(c, r, f32::INFINITY)], receivers, 160, 120).expect("the shadow is on screen");
            let mut checked = 0;
            for i in 0..=100 {
                for k in 0..=100 {
                    let p = Vec3::new(-5.0 + i as f32 * 0.1, 0.0, -5.0 + k as f32 * 0.1);
                    let (from, dir) = if light.w == 0.0 { (p, light.truncate()) } else { (p, light.truncate() - p) };
                    let len = if light.w == 0.0 { 100.0 } else { dir.length() };
                    let dir = dir / dir.length();
                    let t = (c - from).dot(dir).clamp(0.0, len);
                    if (from + dir * t - c).length() > r {
                        continue; // lit
                    }
                    let clip = vp * p.extend(1.0);
                    if clip.w <= 0.0 {
                        continue;
                    }
                    let px = ((clip.x / clip.w * 0.5 + 0.5) * 160.0, (clip.y / clip.w * 0.5 + 0.5) * 120.0);
                    if px.0 < 0.0 || px.1 < 0.0 || px.0 >= 160.0 || px.1 >= 120.0 {
                        continue;
                    }
                    checked += 1;
                    assert!(within_a_pixel(px, rect), "light {light}: shadowed floor point {p} at pixel {px:?} is outside {rect:?}");
                }
            }
            assert!(checked > 50, "light {light}: too few shadowed points to test ({checked})");
        }
    }

    #[test]
    fn scissor_bounds_the_projected_sphere() {
        let view = Mat4::look_at_rh(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, Vec3::Y);
        let proj = Mat4::perspective_rh_gl(1.0, 1.0, 0.1, 100.0);
        let vp = proj * view;
        let r = light_scissor(&vp, &view, Vec3::ZERO, 1.0, 100, 100).unwrap();
        // Centred, and small compared with the screen.
        assert!((r.x + r.width / 2 - 50).abs() <= 1 && (r.y + r.height / 2 - 50).abs() <= 1);
        assert!(r.width < 40 && r.width > 10);
        // Off screen to the left.
        assert!(light_scissor(&vp, &view, Vec3::new(-40.0, 0.0, 0.0), 1.0, 100, 100).is_none());
        // Around the eye: everything.
        assert_eq!(light_scissor(&vp, &view, Vec3::new(0.0, 0.0, 9.0), 2.0, 100, 100).unwrap().width, 100);
    }
}

/// The screen rectangle where the shadows of `casters` (bounding spheres: centre, radius,
/// and the distance its volume ends at, infinite for none; see [`crate::caster_extent`]) can
/// fall on receivers inside `receivers` (a box: the surfaces drawn, or less). Conservative:
/// each caster's shadow lies inside the cone (a cylinder for a directional light) that its
/// sphere casts from the light, between the sphere and the box's farthest corner or the
/// volume's end, whichever is nearer, and inside the box; the rectangle bounds both
/// projections. Much tighter than the light's own reach when
/// only a few small dynamic casters cast. `None`: nothing on screen; full screen when
/// something lies behind the eye.
pub fn shadow_scissor(
    view_proj: &Mat4,
    light: Vec4,
    casters: &[(Vec3, f32, f32)],
    receivers: (Vec3, Vec3),
    width: u32,
    height: u32,
) -> Option<ScissorRect> {
    let full = ScissorRect { x: 0, y: 0, width: width as i32, height: height as i32 };
    let (lo, hi) = receivers;
    let corners: Vec<Vec3> = (0..8)
        .map(|i| {
            Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z })
        })
        .collect();
    let mut points = Vec::with_capacity(casters.len() * 2 * CONE_SIDES);
    for &(c, r, extent) in casters {
        if !shadow_hull(light, c, r, extent, &corners, &mut points) {
            return Some(full);
        }
    }
    let shadows = screen_bounds(view_proj, &points)?;
    let box_bounds = screen_bounds(view_proj, &corners)?;
    let (lo, hi) = (shadows.0.max(box_bounds.0), shadows.1.min(box_bounds.1));
    pixel_rect(lo, hi, width, height)
}

/// Sides of the polygon that stands for a shadow cone's circular cross-section.
pub(crate) const CONE_SIDES: usize = 8;

/// Pushes the corners of a convex hull of one caster's shadow: its cone or cylinder from the
/// sphere (`c`, `r`) out to the farthest of `corners` or to where its volume ends (`extent`
/// from the light, or from each caster vertex for a directional light), with a polygonal
/// cross-section drawn around the circle. False when the light lies inside the sphere (the
/// shadow may go anywhere).
pub(crate) fn shadow_hull(light: Vec4, c: Vec3, r: f32, extent: f32, corners: &[Vec3], out: &mut Vec<Vec3>) -> bool {
    // A regular polygon around a circle of radius 1 has its corners at 1 / cos(pi / n).
    let widen = 1.0 / (std::f32::consts::PI / CONE_SIDES as f32).cos();
    let ring = |centre: Vec3, axis: Vec3, radius: f32, out: &mut Vec<Vec3>| {
        let (u, v) = axis.any_orthonormal_pair();
        for k in 0..CONE_SIDES {
            let a = k as f32 / CONE_SIDES as f32 * std::f32::consts::TAU;
            out.push(centre + (u * a.cos() + v * a.sin()) * radius * widen);
        }
    };
    if light.w == 0.0 {
        // Directional: a cylinder of radius r from just in front of the sphere, away from the
        // light, past the far side of the box.
        let away = -light.truncate().normalize_or_zero();
        if away == Vec3::ZERO {
            return false;
        }
        let far = corners.iter().map(|p| (*p - c).dot(away)).fold(r, f32::max).min(r + extent);
        ring(c - away * r, away, r, out);
        ring(c + away * far, away, r, out);
        return true;
    }
    let l = light.truncate();
    let to_c = c - l;
    let d = to_c.length();
    if d <= r * 1.001 {
        return false;
    }
    let axis = to_c / d;
    let tan = r / (d * d - r * r).sqrt();
    let near = d - r;
    let far = corners.iter().map(|p| (*p - l).dot(axis)).fold(d + r, f32::max).min(extent.max(d + r));
    ring(l + axis * near, axis, near * tan, out);
    ring(l + axis * far, axis, far * tan, out);
    true
}

/// The NDC bounds of projected points; `None` for no points, the whole screen (-1..1) when
/// one lies behind the eye.
pub(crate) fn screen_bounds(view_proj: &Mat4, points: &[Vec3]) -> Option<(glam::Vec2, glam::Vec2)> {
    if points.is_empty() {
        return None;
    }
    let (mut min, mut max) = (glam::Vec2::splat(f32::INFINITY), glam::Vec2::splat(f32::NEG_INFINITY));
    for p in points {
        let clip = *view_proj * p.extend(1.0);
        if clip.w <= 1e-6 {
            return Some((glam::Vec2::splat(-1.0), glam::Vec2::splat(1.0)));
        }
        let ndc = glam::Vec2::new(clip.x, clip.y) / clip.w;
        min = min.min(ndc);
        max = max.max(ndc);
    }
    Some((min, max))
}

/// The overlap of two rectangles, `None` when they do not meet.
pub fn intersect(a: ScissorRect, b: ScissorRect) -> Option<ScissorRect> {
    let (x0, y0) = (a.x.max(b.x), a.y.max(b.y));
    let (x1, y1) = ((a.x + a.width).min(b.x + b.width), (a.y + a.height).min(b.y + b.height));
    (x1 > x0 && y1 > y0).then_some(ScissorRect { x: x0, y: y0, width: x1 - x0, height: y1 - y0 })
}

#[cfg(test)]
mod shadow_scissor_tests {
    use super::*;

    #[test]
    fn a_small_caster_under_a_light_shadows_a_small_rectangle() {
        let view = Mat4::look_at_rh(Vec3::new(0.0, 8.0, 8.0), Vec3::ZERO, Vec3::Y);
        let vp = Mat4::perspective_rh_gl(1.0, 1.0, 0.1, 100.0) * view;
        let room = (Vec3::new(-5.0, 0.0, -5.0), Vec3::new(5.0, 3.0, 5.0));
        let r =
            shadow_scissor(&vp, Vec4::new(0.0, 2.9, 0.0, 1.0), &[(Vec3::new(0.5, 0.9, 0.0), 0.3, f32::INFINITY)], room, 200, 200).unwrap();
        assert!(r.width < 120 && r.height < 120, "{r:?}");
        // It holds the caster itself and the floor point straight below it.
        for p in [Vec3::new(0.5, 0.9, 0.0), Vec3::new(0.55, 0.0, 0.0)] {
            let c = vp * p.extend(1.0);
            let (x, y) = (((c.x / c.w) * 0.5 + 0.5) * 200.0, ((c.y / c.w) * 0.5 + 0.5) * 200.0);
            assert!(x >= r.x as f32 && x <= (r.x + r.width) as f32 && y >= r.y as f32 && y <= (r.y + r.height) as f32);
        }
    }
}
