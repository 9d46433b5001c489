//! The camera contract of `kiln render` (see the README): a right-handed look-at view, a
//! vertical field of view, aspect W/H and, for perspective, a far plane at infinity.

use crate::Aabb;
use glam::{Mat4, Vec3, Vec4};

/// How view space maps to clip space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Projection {
    /// OpenGL-style perspective with the far plane at infinity. `fov_y` in radians.
    Perspective {
        /// Vertical field of view, radians.
        fov_y: f32,
        /// Near plane distance.
        near: f32,
    },
    /// Orthographic; `xmag`/`ymag` are half extents as in glTF. The width follows the aspect.
    Orthographic {
        /// Half the view's height.
        ymag: f32,
        /// Near plane distance.
        near: f32,
        /// Far plane distance.
        far: f32,
    },
}

impl Projection {
    /// Clip-from-view matrix for an image of aspect `width / height`.
    pub fn matrix(&self, aspect: f32) -> Mat4 {
        match *self {
            Projection::Perspective { fov_y, near } => infinite_perspective(fov_y, aspect, near),
            Projection::Orthographic { ymag, near, far } => {
                let xmag = ymag * aspect;
                Mat4::from_cols(
                    Vec4::new(1.0 / xmag, 0.0, 0.0, 0.0),
                    Vec4::new(0.0, 1.0 / ymag, 0.0, 0.0),
                    Vec4::new(0.0, 0.0, 2.0 / (near - far), 0.0),
                    Vec4::new(0.0, 0.0, (far + near) / (near - far), 1.0),
                )
            }
        }
    }

    /// The near plane's distance from the eye.
    pub fn near(&self) -> f32 {
        match *self {
            Projection::Perspective { near, .. } | Projection::Orthographic { near, .. } => near,
        }
    }
}

/// OpenGL perspective (clip z in [-w, w]) whose far plane is at infinity: a point at
/// view depth `d` lands at NDC z = 1 - 2 near / d, and w = 0 points land exactly on 1.
/// glam has no such matrix in the GL depth convention, so it is written out here.
pub fn infinite_perspective(fov_y: f32, aspect: f32, near: f32) -> Mat4 {
    let f = 1.0 / (fov_y * 0.5).tan();
    Mat4::from_cols(
        Vec4::new(f / aspect, 0.0, 0.0, 0.0),
        Vec4::new(0.0, f, 0.0, 0.0),
        Vec4::new(0.0, 0.0, -1.0, -1.0),
        Vec4::new(0.0, 0.0, -2.0 * near, 0.0),
    )
}

/// A camera: where it is (the view matrix) and how it projects.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// View-from-world.
    pub view: Mat4,
    /// How it projects.
    pub projection: Projection,
}

impl Camera {
    /// Right-handed look-at. Fails when `eye == target` or `up` is parallel to the view axis.
    pub fn look_at(eye: Vec3, target: Vec3, up: Vec3, projection: Projection) -> Result<Self, String> {
        let forward = target - eye;
        if forward.length_squared().partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || !eye.is_finite() || !target.is_finite() {
            return Err("the eye and the target must be distinct finite points".into());
        }
        if forward.normalize().cross(up.normalize_or_zero()).length_squared() < 1e-10 {
            return Err("--up must not be parallel to the line from the eye to the target".into());
        }
        Ok(Self { view: Mat4::look_at_rh(eye, target, up), projection })
    }

    /// A camera whose world transform (as a glTF camera node's) is `world`: it looks down its -Z.
    pub fn from_world_transform(world: Mat4, projection: Projection) -> Self {
        Self { view: world.inverse(), projection }
    }

    /// The eye position in world space.
    pub fn eye(&self) -> Vec3 {
        self.view.inverse().transform_point3(Vec3::ZERO)
    }

    /// Unit view direction in world space.
    pub fn forward(&self) -> Vec3 {
        self.view.inverse().transform_vector3(Vec3::NEG_Z).normalize()
    }

    /// The default camera of the contract: it looks at the centre of `bounds` from the
    /// direction [`FRAMING_DIRECTION`], far enough that the bounding sphere fits the smaller
    /// field of view with a 5% margin. `near` defaults to [`default_near`].
    ///
    /// Never fails: bounds too large to frame in `f32` (the importer refuses them, but posed
    /// or combined scenes can still reach them) fall back to framing the unit sphere about the
    /// origin, and a field of view outside (0, pi) to 50 degrees.
    pub fn frame_bounds(bounds: &Aabb, fov_y: f32, aspect: f32, near: Option<f32>) -> Self {
        let fov_y = if fov_y > 0.0 && fov_y < std::f32::consts::PI { fov_y } else { 50f32.to_radians() };
        let aspect = if aspect.is_finite() && aspect > 0.0 { aspect } else { 1.0 };
        let near = near.unwrap_or_else(|| default_near(bounds));
        let near = if near.is_finite() && near > 0.0 { near } else { 0.01 };
        let (center, radius) = if bounds.is_empty() { (Vec3::ZERO, 1.0) } else { (bounds.center(), bounds.radius().max(1e-4)) };
        let fov_x = 2.0 * ((fov_y * 0.5).tan() * aspect).atan();
        let half = 0.5 * fov_y.min(fov_x);
        let place = |center: Vec3, radius: f32| {
            let eye = center + FRAMING_DIRECTION.normalize() * (1.05 * radius / half.sin());
            Self::look_at(eye, center, Vec3::Y, Projection::Perspective { fov_y, near })
        };
        match place(center, radius) {
            Ok(camera) if camera.view.is_finite() => camera,
            _ => Self {
                view: Mat4::look_at_rh(FRAMING_DIRECTION.normalize() * 3.0, Vec3::ZERO, Vec3::Y),
                projection: Projection::Perspective { fov_y, near: 0.01 },
            },
        }
    }
}

/// Where the framing camera sits relative to the scene centre: in front (+Z), to the right
/// (+X) and above (+Y), so that three faces of a box are visible.
pub const FRAMING_DIRECTION: Vec3 = Vec3::new(0.6, 0.5, 1.0);

/// Near plane used when none is given: 1/1000 of the scene's bounding radius, at least 1e-4.
pub fn default_near(bounds: &Aabb) -> f32 {
    if bounds.is_empty() {
        0.01
    } else {
        (bounds.radius() * 1e-3).max(1e-4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn infinite_perspective_maps_near_to_minus_one_and_infinity_to_one() {
        let p = infinite_perspective(1.0, 1.5, 0.1);
        let near = p * Vec4::new(0.0, 0.0, -0.1, 1.0);
        assert!((near.z / near.w + 1.0).abs() < 1e-6);
        let far = p * Vec4::new(0.0, 0.0, -1.0, 0.0);
        assert!((far.z / far.w - 1.0).abs() < 1e-6);
    }

    #[test]
    fn framing_fits_the_bounding_sphere() {
        let b = Aabb { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) };
        let cam = Camera::frame_bounds(&b, 50f32.to_radians(), 4.0 / 3.0, None);
        let d = cam.eye().length();
        assert!(d * (25f32.to_radians()).sin() >= 3f32.sqrt());
        assert!((cam.forward() + cam.eye().normalize()).length() < 1e-5);
    }

    #[test]
    fn framing_never_panics_on_bounds_too_large_for_f32() {
        for reach in [1e30f32, f32::MAX, f32::INFINITY] {
            let b = Aabb { min: Vec3::splat(-reach), max: Vec3::splat(reach) };
            let cam = Camera::frame_bounds(&b, 50f32.to_radians(), 4.0 / 3.0, None);
            assert!(cam.view.is_finite() && cam.projection.near().is_finite(), "{reach}");
        }
        let b = Aabb { min: Vec3::splat(-1.0), max: Vec3::splat(1.0) };
        assert!(Camera::frame_bounds(&b, f32::NAN, 0.0, Some(f32::INFINITY)).view.is_finite());
    }
}
