//! Where casters' shadows fall on the screen when only some boxes can receive them: the
//! cone that bounds each caster's shadow ([`crate::shadow_scissor`]'s) clipped to each
//! receiver's own box, not to one box around every surface. A mixed light's take-out pass
//! draws static surfaces only, so its scissor needs only where the walkers' shadows meet
//! the floor, the walls and the pillars; the box of the whole room also holds the air
//! between a walker and its shadow, and the cone's far end below the floor.

use crate::scissor::{pixel_rect, screen_bounds, shadow_hull, ScissorRect, CONE_SIDES};
use glam::{Mat4, Vec3, Vec4};

/// A caster for [`shadow_footprint`]: its bounding sphere and box (world space) and where
/// its volume ends ([`crate::caster_extent`]; infinite for none).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootprintCaster {
    /// Bounding sphere centre.
    pub centre: Vec3,
    /// Bounding sphere radius.
    pub radius: f32,
    /// Bounding box, near corner.
    pub min: Vec3,
    /// Bounding box, far corner.
    pub max: Vec3,
    /// Where its volume ends.
    pub extent: f32,
}

/// The screen rectangle where the shadows of `casters` can fall on points inside the boxes `receivers`
/// (each `(min, max)`, inside `bounds`, the box the cones are cut to); `None` where no
/// shadow meets a receiver on screen. Conservative: every receiver point whose segment to
/// the light crosses a caster lies in that caster's cone and in its own box, so in their
/// intersection, a convex body whose corners are the ends of the cone's edges clipped to the
/// box and of the box's edges clipped to the cone; the rectangle holds their projections. A
/// corner behind the eye plane gives the whole screen. The cone is the pyramid from the light
/// over the caster's box (a prism along a directional light), which is tighter than the cone
/// over its sphere for a tall, thin caster such as a walker; the sphere's cone where the
/// light is in or beside the box.
pub fn shadow_footprint(
    view_proj: &Mat4,
    light: Vec4,
    casters: &[FootprintCaster],
    bounds: (Vec3, Vec3),
    receivers: &[(Vec3, Vec3)],
    width: u32,
    height: u32,
) -> Option<ScissorRect> {
    let full = ScissorRect { x: 0, y: 0, width: width as i32, height: height as i32 };
    let corners = box_corners(bounds.0, bounds.1);
    let mut ring = Vec::with_capacity(2 * CONE_SIDES);
    let mut bounds_ndc: Option<(glam::Vec2, glam::Vec2)> = None;
    for caster in casters {
        // The sphere's cone and the box's pyramid each hold the shadow: on each receiver the
        // shadow is inside both their rectangles.
        let mut cones = Vec::with_capacity(2);
        if box_hull(light, caster, &corners, &mut ring) {
            cones.push(Convex::of_rings(&ring));
        }
        ring.clear();
        if shadow_hull(light, caster.centre, caster.radius, caster.extent, &corners, &mut ring) {
            cones.push(Convex::of_rings(&ring));
        }
        if cones.is_empty() {
            return Some(full);
        }
        for &(lo, hi) in receivers {
            // A flat receiver (a floor) has a box of no thickness: give every box a skin.
            let receiver = Convex::of_box(lo - SKIN, hi + SKIN);
            let mut on_receiver: Option<(glam::Vec2, glam::Vec2)> = None;
            for cone in &cones {
                let mut points = Vec::new();
                intersection_corners(cone, &receiver, &mut points);
                let Some((a, b)) = screen_bounds(view_proj, &points) else {
                    on_receiver = None;
                    break;
                };
                on_receiver = Some(on_receiver.map_or((a, b), |(c, d)| (a.max(c), b.min(d))));
            }
            if let Some((a, b)) = on_receiver.filter(|(a, b)| a.cmple(*b).all()) {
                bounds_ndc = Some(bounds_ndc.map_or((a, b), |(c, d)| (a.min(c), b.max(d))));
            }
        }
    }
    let (lo, hi) = bounds_ndc?;
    pixel_rect(lo, hi, width, height)
}

/// Boxes grow by this much (metres) before clipping, and planes are crossed at this slack.
const SKIN: f32 = 1e-3;

fn box_corners(lo: Vec3, hi: Vec3) -> Vec<Vec3> {
    (0..8)
        .map(|i| {
            Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z })
        })
        .collect()
}

/// The pyramid from a point light over the caster's box, or the prism along a directional
/// light, as a near and a far ring of four points (`ring`, emptied first); false (and `ring`
/// empty) where the light is in the box or beside its near side. The rings are the box's
/// extent across the axis, in tangents of the angle from it for a point light, at the box's
/// nearest distance along the axis and at the farthest of the `bounds` corners (or the end
/// of the volume): every ray from the light through the box lies inside between them.
fn box_hull(light: Vec4, caster: &FootprintCaster, bounds: &[Vec3], ring: &mut Vec<Vec3>) -> bool {
    ring.clear();
    let c = box_corners(caster.min, caster.max);
    let centre = (caster.min + caster.max) * 0.5;
    let point = light.w != 0.0;
    let (from, axis) = match point {
        true => (light.truncate(), (centre - light.truncate()).normalize_or_zero()),
        false => (centre, -light.truncate().normalize_or_zero()),
    };
    if axis == Vec3::ZERO {
        return false;
    }
    // Across the axis: along the box's tallest side where it can, which a walker's is.
    let size = caster.max - caster.min;
    let long = if size.y >= size.x && size.y >= size.z {
        Vec3::Y
    } else if size.x >= size.z {
        Vec3::X
    } else {
        Vec3::Z
    };
    let v = (long - axis * long.dot(axis)).try_normalize().unwrap_or_else(|| axis.any_orthonormal_vector());
    let u = axis.cross(v);
    let (mut lo, mut hi) = (glam::Vec2::splat(f32::INFINITY), glam::Vec2::splat(f32::NEG_INFINITY));
    let (mut near, mut top) = (f32::INFINITY, f32::NEG_INFINITY);
    for p in &c {
        let d = *p - from;
        let along = d.dot(axis);
        let across = glam::Vec2::new(d.dot(u), d.dot(v));
        let at = match point {
            true if along <= 1e-3 => return false,
            true => across / along,
            false => across,
        };
        (near, top) = (near.min(along), top.max(along));
        lo = lo.min(at);
        hi = hi.max(at);
    }
    let far = bounds.iter().map(|p| (*p - from).dot(axis)).fold(near, f32::max);
    // A point light's volume ends `extent` from the light, a directional one's that far
    // past each caster vertex; a shadow that ends before the receivers keeps a thin slab.
    let far = if point { far.min(caster.extent) } else { far.min(top + caster.extent) }.max(near + 1e-3);
    for t in [near, far] {
        for corner in [lo, glam::Vec2::new(hi.x, lo.y), hi, glam::Vec2::new(lo.x, hi.y)] {
            let scale = if point { t } else { 1.0 };
            ring.push(from + axis * t + (u * corner.x + v * corner.y) * scale);
        }
    }
    true
}

/// A convex body as its edges and its outward planes (n, d: inside where n . x <= d).
struct Convex {
    edges: Vec<(Vec3, Vec3)>,
    planes: Vec<(Vec3, f32)>,
}

impl Convex {
    /// A cone as `box_hull` or `shadow_hull` builds it: a near ring and a far ring of as many
    /// points each, point k of one above point k of the other, so its sides are planar.
    fn of_rings(ring: &[Vec3]) -> Self {
        let n = ring.len() / 2;
        let centre = ring.iter().copied().sum::<Vec3>() / ring.len() as f32;
        let mut planes = Vec::with_capacity(n + 2);
        let mut push = |a: Vec3, b: Vec3, c: Vec3| {
            let normal = (b - a).cross(c - a).normalize_or_zero();
            if normal == Vec3::ZERO {
                return;
            }
            let normal = if normal.dot(centre - a) > 0.0 { -normal } else { normal };
            planes.push((normal, normal.dot(a)));
        };
        for k in 0..n {
            // Through the far ring's edge (never a point) and the near ring's corner.
            push(ring[k], ring[n + k], ring[n + (k + 1) % n]);
        }
        push(ring[0], ring[1], ring[2]);
        push(ring[n], ring[n + 1], ring[n + 2]);
        let edges =
            (0..n).flat_map(|k| [(ring[k], ring[(k + 1) % n]), (ring[n + k], ring[n + (k + 1) % n]), (ring[k], ring[n + k])]).collect();
        Self { edges, planes }
    }

    fn of_box(lo: Vec3, hi: Vec3) -> Self {
        let c = box_corners(lo, hi);
        let pairs = [(0, 1), (2, 3), (4, 5), (6, 7), (0, 2), (1, 3), (4, 6), (5, 7), (0, 4), (1, 5), (2, 6), (3, 7)];
        let planes =
            vec![(Vec3::X, hi.x), (Vec3::NEG_X, -lo.x), (Vec3::Y, hi.y), (Vec3::NEG_Y, -lo.y), (Vec3::Z, hi.z), (Vec3::NEG_Z, -lo.z)];
        Self { edges: pairs.iter().map(|&(i, j)| (c[i], c[j])).collect(), planes }
    }
}

/// Adds the corners of the intersection of two convex bodies to `out`: each corner is where
/// an edge of one meets the other (three planes, two of them one body's), so the ends of each
/// body's edges clipped to the other hold them.
fn intersection_corners(a: &Convex, b: &Convex, out: &mut Vec<Vec3>) {
    for (one, other) in [(a, b), (b, a)] {
        for &(p, q) in &one.edges {
            clip_segment(p, q, &other.planes, out);
        }
    }
}

/// Clips segment `a..b` to the half-spaces `n . x <= d` (crossed with a little slack, so the
/// kept part errs outwards) and adds its ends to `out` when some of it is left.
fn clip_segment(a: Vec3, b: Vec3, planes: &[(Vec3, f32)], out: &mut Vec<Vec3>) {
    let (mut t0, mut t1) = (0.0f32, 1.0f32);
    for &(n, d) in planes {
        let (fa, fb) = (n.dot(a) - d - SKIN, n.dot(b) - d - SKIN);
        match (fa > 0.0, fb > 0.0) {
            (true, true) => return,
            (true, false) => t0 = t0.max(fa / (fa - fb)),
            (false, true) => t1 = t1.min(fa / (fa - fb)),
            (false, false) => {}
        }
    }
    if t0 <= t1 {
        out.push(a.lerp(b, t0));
        out.push(a.lerp(b, t1));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scissor::within_a_pixel;
    use crate::{shadow_scissor, Sphere};

    fn pixel(vp: &Mat4, p: Vec3, (w, h): (f32, f32)) -> Option<(f32, f32)> {
        let c = *vp * p.extend(1.0);
        (c.w > 0.0).then(|| ((c.x / c.w * 0.5 + 0.5) * w, (c.y / c.w * 0.5 + 0.5) * h))
    }

    fn area(r: Option<ScissorRect>) -> i32 {
        r.map_or(0, |r| r.width * r.height)
    }

    /// A ball and a walker-sized box, each under two point lights and a sun, shadowing a
    /// floor and a wall (ray cast on a grid of each against its sphere and box): every shadowed
    /// point's pixel is inside the footprint, and the footprint is smaller than the scissor of
    /// the sphere's cone cut to the room's box.
    #[test]
    fn the_footprint_holds_every_shadowed_receiver_point_and_is_tighter_than_the_room_box() {
        let view = Mat4::look_at_rh(Vec3::new(4.5, 5.5, 8.0), Vec3::new(0.0, 0.5, 0.0), Vec3::Y);
        let vp = Mat4::perspective_rh_gl(50f32.to_radians(), 4.0 / 3.0, 0.05, 100.0) * view;
        let size = (320.0, 240.0);
        let room = (Vec3::new(-6.0, 0.0, -6.0), Vec3::new(6.0, 3.0, 6.0));
        let floor = (Vec3::new(-6.0, 0.0, -6.0), Vec3::new(6.0, 0.0, 6.0));
        let wall = (Vec3::new(-6.0, 0.0, -6.15), Vec3::new(6.0, 3.0, -5.85));
        let ball = |c: Vec3, r: f32| FootprintCaster { centre: c, radius: r, min: c - r, max: c + r, extent: f32::INFINITY };
        let walker = {
            let (min, max) = (Vec3::new(-1.8, 0.0, -3.2), Vec3::new(-1.2, 1.8, -2.8));
            let centre = (min + max) * 0.5;
            FootprintCaster { centre, radius: (max - centre).length(), min, max, extent: f32::INFINITY }
        };
        let lights = [Vec4::new(-2.0, 2.6, -1.0, 1.0), Vec4::new(2.5, 2.4, -1.5, 1.0), Vec3::new(0.3, 1.0, 0.8).normalize().extend(0.0)];
        for caster in [ball(Vec3::new(-1.5, 0.9, -3.0), 0.9), walker] {
            for light in lights {
                let fp = shadow_footprint(&vp, light, &[caster], room, &[floor, wall], size.0 as u32, size.1 as u32);
                let rect = fp.expect("the shadow is on screen");
                let loose = shadow_scissor(&vp, light, &[(caster.centre, caster.radius, f32::INFINITY)], room, 320, 240);
                assert!(area(Some(rect)) < area(loose), "light {light}: {rect:?} against {loose:?}");
                let mut checked = 0;
                let floor_points =
                    (0..=120).flat_map(|i| (0..=120).map(move |k| Vec3::new(-6.0 + i as f32 * 0.1, 0.0, -6.0 + k as f32 * 0.1)));
                let wall_points = (0..=120).flat_map(|i| (0..=30).map(move |k| Vec3::new(-6.0 + i as f32 * 0.1, k as f32 * 0.1, -5.85)));
                for p in floor_points.chain(wall_points) {
                    let (dir, len) = match light.w {
                        0.0 => (light.truncate(), 100.0),
                        _ => ((light.truncate() - p).normalize(), (light.truncate() - p).length()),
                    };
                    // A caster lies in its sphere and in its box: a point it shadows has its
                    // segment to the light through both.
                    let t = (caster.centre - p).dot(dir).clamp(0.0, len);
                    let by_sphere = (p + dir * t - caster.centre).length() <= caster.radius;
                    let by_box = crate::eye_may_be_in_box_shadow(light, caster.min, caster.max, Sphere { center: p, radius: 0.0 });
                    if !by_sphere || !by_box {
                        continue;
                    }
                    let Some(px) = pixel(&vp, p, size) else { continue };
                    if px.0 < 0.0 || px.1 < 0.0 || px.0 >= size.0 || px.1 >= size.1 {
                        continue;
                    }
                    checked += 1;
                    assert!(within_a_pixel(px, rect), "light {light}: shadowed point {p} at pixel {px:?} is outside {rect:?}");
                }
                assert!(checked > 20, "light {light}: too few shadowed points ({checked})");
            }
        }
    }

    #[test]
    fn a_shadow_that_meets_no_receiver_has_no_footprint() {
        let view = Mat4::look_at_rh(Vec3::new(0.0, 8.0, 8.0), Vec3::ZERO, Vec3::Y);
        let vp = Mat4::perspective_rh_gl(1.0, 1.0, 0.1, 100.0) * view;
        let room = (Vec3::new(-5.0, 0.0, -5.0), Vec3::new(5.0, 3.0, 5.0));
        // A light straight above the caster; the only receiver is a pillar far to its side.
        let pillar = (Vec3::new(4.0, 0.0, 4.0), Vec3::new(4.5, 3.0, 4.5));
        let c = Vec3::new(0.0, 0.9, 0.0);
        let caster = FootprintCaster { centre: c, radius: 0.3, min: c - 0.3, max: c + 0.3, extent: f32::INFINITY };
        assert_eq!(shadow_footprint(&vp, Vec4::new(0.0, 2.9, 0.0, 1.0), &[caster], room, &[pillar], 200, 200), None);
        // The light inside the caster's box: the whole screen.
        let inside = shadow_footprint(&vp, c.extend(1.0), &[caster], room, &[pillar], 200, 200);
        assert_eq!(inside.map(|r| (r.width, r.height)), Some((200, 200)));
    }
}
