//! The frame's rules for one light's volumes: which casters cast, z-pass or z-fail, where
//! each volume ends and the box its counts must be exact in. kiln-render's front end and the
//! `kiln web` page (through this crate compiled to WebAssembly) both decide by these, so the
//! page draws the renderer's volumes rather than a copy of its rules.

use crate::{caster_extent, eye_may_be_in_box_shadow, eye_may_be_in_shadow, Sphere, VolumeParts};
use glam::{Mat3, Mat4, Vec3, Vec4};

/// Finite shadow volumes end this much past their extent ([`VolumeFrame::caster_reach`]), so
/// the last receiver stays inside after the rasteriser's rounding.
pub const EXTRUSION_MARGIN: f32 = 1.05;

/// A light as its volumes see it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolumeLight {
    /// World position with w = 1, or the direction towards a directional light with w = 0.
    pub world: Vec4,
    /// How far it lights anything (infinite for no cut-off; unused for directional lights).
    pub reach: f32,
}

impl VolumeLight {
    /// Can a caster with these bounds shadow anything this light reaches?
    pub fn reaches(&self, caster: &Sphere) -> bool {
        self.world.w == 0.0 || (caster.center - self.world.truncate()).length() <= self.reach + caster.radius
    }
}

/// How volumes are counted and ended this frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct VolumeRules {
    /// Every volume counts z-fail (a comparison setting).
    pub force_zfail: bool,
    /// Each caster's volume ends where its last shadow ray leaves the box of the receivers,
    /// and each vertex nearer where its own rays do; else every volume of a light ends at one
    /// extent.
    pub caster_extents: bool,
}

/// What one light's volumes need of the frame: the eye (with its near-plane rectangle) and
/// the box of the opaque surfaces drawn, every surface a shadow can fall on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolumeFrame {
    /// The eye sphere ([`eye_sphere`]).
    pub eye: Sphere,
    /// The opaque surfaces' box, near corner.
    pub surfaces_min: Vec3,
    /// Its far corner.
    pub surfaces_max: Vec3,
    /// The rules.
    pub rules: VolumeRules,
}

/// One caster's volume for one light, decided: how it counts and where it ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VolumeDecision {
    /// Counted z-fail (with caps), else z-pass.
    pub zfail: bool,
    /// The light in the caster's mesh space (what [`crate::CasterMesh::volume_indices`] takes).
    pub light_mesh: Vec4,
    /// The transform flips orientation.
    pub mirrored: bool,
    /// The parts to extract.
    pub parts: VolumeParts,
    /// Where the volume ends, margin included (the volume shader's `u_reach`; 0: at infinity).
    pub reach: f32,
    /// The most the transform stretches a length (the shader's `u_stretch`).
    pub stretch: f32,
}

/// The eye and the near-plane rectangle around it, for the z-fail test: `half_height` is
/// `near * tan(fov_y / 2)` for a perspective camera, the half height `ymag` for an
/// orthographic one.
pub fn eye_sphere(eye: Vec3, near: f32, half_height: f32, aspect: f32) -> Sphere {
    let radius = (near * near + half_height * half_height * (1.0 + aspect * aspect)).sqrt();
    Sphere { center: eye, radius: radius * 1.01 }
}

/// At least the most `m`'s linear part lengthens a vector (its largest singular value), and
/// exactly that for rotations and uniform scales: the square root of a Gershgorin bound on the
/// largest eigenvalue of `M^T M` (its largest absolute row sum).
pub fn max_stretch(m: &Mat4) -> f32 {
    let l = Mat3::from_mat4(*m);
    let g = l.transpose() * l;
    let rows = [g.row(0), g.row(1), g.row(2)];
    rows.iter().map(|r| r.abs().element_sum()).fold(0.0f32, f32::max).sqrt()
}

/// How far from a point or spot light its volumes must reach; infinite for a directional
/// light. No surface drawn (`spheres`) lies farther from the light than the far side of its
/// bounding sphere, and the eye lies inside the same ball: a volume ending there (closed
/// there for z-fail) counts every visible surface as the infinite one would, since the
/// segment from the eye to any surface point stays in the ball. Nothing past the light's
/// reach is lit by it either. Shorter volumes cover fewer pixels and are clipped less.
pub fn volume_extent(light: &VolumeLight, spheres: impl IntoIterator<Item = Sphere>, eye: Sphere) -> f32 {
    if light.world.w == 0.0 {
        return f32::INFINITY;
    }
    let at = light.world.truncate();
    let farthest = spheres.into_iter().chain(std::iter::once(eye)).map(|s| (s.center - at).length() + s.radius).fold(0.0f32, f32::max);
    farthest.min(light.reach)
}

impl VolumeFrame {
    /// The box every volume's counts must be exact in: the opaque surfaces drawn and the eye.
    /// Z-pass leaves out the volume's caps, right while the segment from the eye to every
    /// surface stays inside the box, which the caps lie outside.
    pub fn volume_box(&self) -> (Vec3, Vec3) {
        let eye = self.eye;
        (self.surfaces_min.min(eye.center - eye.radius), self.surfaces_max.max(eye.center + eye.radius))
    }

    /// Do a light's volumes end vertex by vertex inside [`VolumeFrame::volume_box`] (the
    /// volume shader's `u_boxOn`)? For per-caster extents, a directional light, or a point or
    /// spot light inside the box.
    pub fn box_on(&self, light: &VolumeLight) -> bool {
        let l = light.world;
        let (lo, hi) = self.volume_box();
        let at = l.truncate();
        self.rules.caster_extents && (l.w == 0.0 || (at.cmpge(lo).all() && at.cmple(hi).all()))
    }

    /// Where one caster's volume ends, margin included: the nearer of the light's
    /// `volume_extent` and the distance at which the caster's last shadow ray leaves the box
    /// of the light's receivers ([`caster_extent`], the box [`VolumeFrame::volume_box`]);
    /// infinite for a volume to infinity.
    pub fn caster_reach(&self, light: &VolumeLight, caster: &Sphere, volume_extent: f32) -> f32 {
        let (lo, hi) = self.volume_box();
        let own = match self.rules.caster_extents {
            true => caster_extent(light.world, caster.center, caster.radius, lo, hi),
            false => None,
        };
        own.unwrap_or(f32::INFINITY).min(volume_extent) * EXTRUSION_MARGIN
    }

    /// Z-fail where the eye may lie in the caster's shadow: both tests are conservative, so
    /// z-pass is safe where either says so.
    pub fn needs_zfail(&self, light: &VolumeLight, sphere: &Sphere, bounds: (Vec3, Vec3)) -> bool {
        self.rules.force_zfail
            || (eye_may_be_in_shadow(light.world, *sphere, self.eye) && eye_may_be_in_box_shadow(light.world, bounds.0, bounds.1, self.eye))
    }

    /// One caster's volume for `light`, counted z-fail where `zfail`: the light in mesh
    /// space, the parts to extract and where it ends.
    pub fn decide(&self, light: &VolumeLight, world: &Mat4, sphere: &Sphere, zfail: bool, volume_extent: f32) -> VolumeDecision {
        let extent = self.caster_reach(light, sphere, volume_extent);
        let finite = extent.is_finite() || self.box_on(light);
        VolumeDecision {
            zfail,
            light_mesh: world.inverse() * light.world,
            mirrored: world.determinant() < 0.0,
            parts: VolumeParts { caps: zfail, finite },
            reach: if extent.is_finite() { extent } else { 0.0 },
            stretch: max_stretch(world),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Quat;

    #[test]
    fn the_stretch_bound_is_exact_for_similarities_and_safe_for_the_rest() {
        assert!((max_stretch(&Mat4::IDENTITY) - 1.0).abs() < 1e-6);
        let turned =
            Mat4::from_scale_rotation_translation(Vec3::splat(2.0), Quat::from_euler(glam::EulerRot::XYZ, 0.3, 1.1, -0.7), Vec3::ONE);
        assert!((max_stretch(&turned) - 2.0).abs() < 1e-5);
        let squashed = Mat4::from_rotation_y(0.8) * Mat4::from_scale(Vec3::new(1.0, 3.0, 2.0));
        let s = max_stretch(&squashed);
        assert!(s >= 3.0 - 1e-5 && s <= 14f32.sqrt(), "{s}");
    }

    #[test]
    fn volumes_end_at_the_farthest_surface_or_the_reach_and_directional_ones_never() {
        let eye = Sphere { center: Vec3::ZERO, radius: 0.1 };
        let s = |x: f32, r: f32| Sphere { center: Vec3::new(x, 0.0, 0.0), radius: r };
        let point = VolumeLight { world: Vec4::new(0.0, 5.0, 0.0, 1.0), reach: f32::INFINITY };
        let far = volume_extent(&point, [s(12.0, 1.0), s(3.0, 2.0)], eye);
        assert!((far - (Vec3::new(12.0, -5.0, 0.0).length() + 1.0)).abs() < 1e-5, "{far}");
        assert_eq!(volume_extent(&VolumeLight { reach: 4.0, ..point }, [s(12.0, 1.0)], eye), 4.0);
        let sun = VolumeLight { world: Vec4::new(0.0, 1.0, 0.0, 0.0), reach: 1.0 };
        assert_eq!(volume_extent(&sun, [s(12.0, 1.0)], eye), f32::INFINITY);
        assert!(sun.reaches(&s(1e6, 1.0)));
        assert!(!VolumeLight { reach: 4.0, ..point }.reaches(&s(12.0, 1.0)));
    }

    #[test]
    fn an_eye_inside_the_shadow_counts_z_fail_and_one_beside_it_z_pass() {
        let rules = VolumeRules { force_zfail: false, caster_extents: true };
        let frame = |eye: Vec3| VolumeFrame {
            eye: Sphere { center: eye, radius: 0.05 },
            surfaces_min: Vec3::splat(-10.0),
            surfaces_max: Vec3::splat(10.0),
            rules,
        };
        let light = VolumeLight { world: Vec4::new(0.0, 8.0, 0.0, 1.0), reach: f32::INFINITY };
        let caster = Sphere { center: Vec3::new(0.0, 4.0, 0.0), radius: 0.5 };
        let bounds = (caster.center - 0.5, caster.center + 0.5);
        assert!(frame(Vec3::new(0.0, 1.0, 0.0)).needs_zfail(&light, &caster, bounds));
        assert!(!frame(Vec3::new(6.0, 1.0, 0.0)).needs_zfail(&light, &caster, bounds));
        let forced = VolumeFrame { rules: VolumeRules { force_zfail: true, ..rules }, ..frame(Vec3::new(6.0, 1.0, 0.0)) };
        assert!(forced.needs_zfail(&light, &caster, bounds));
        let d = frame(Vec3::new(6.0, 1.0, 0.0)).decide(&light, &Mat4::IDENTITY, &caster, false, 100.0);
        assert!(!d.parts.caps && d.parts.finite && d.reach > 0.0 && d.reach < 100.0 * EXTRUSION_MARGIN, "{d:?}");
    }
}
