//! Cameras of the oracle, written straight from the camera contract (see the crate docs) so
//! that they share no code with `kiln_scene::camera`: a mistake there must not be copied here.

use glam::{Vec2, Vec3};

/// One primary ray: `origin + t * dir` with `dir` of unit length, valid for `t` in
/// `[t_min, t_max]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CameraRay {
    /// Where the ray starts (the eye, or a point on the eye plane when orthographic).
    pub origin: Vec3,
    /// Unit direction.
    pub dir: Vec3,
    /// The near clip, as a ray parameter.
    pub t_min: f32,
    /// The far clip, as a ray parameter (infinite for perspective).
    pub t_max: f32,
}

/// Orthonormal camera frame `(forward, right, true_up)` of a right-handed look-at.
///
/// Panics when `eye == target` or `up` is parallel to the view axis: a test that builds such
/// a camera is wrong, and NaN rays would only hide that.
pub fn look_at_basis(eye: Vec3, target: Vec3, up: Vec3) -> (Vec3, Vec3, Vec3) {
    let f = (target - eye).normalize_or_zero();
    let r = f.cross(up).normalize_or_zero();
    assert!(f != Vec3::ZERO && r != Vec3::ZERO, "oracle camera: eye {eye} target {target} up {up} do not define a view");
    (f, r, r.cross(f))
}

/// NDC of the centre of pixel `(x, y)`; row 0 is the top of the image (NDC y = +1).
pub fn pixel_ndc(x: u32, y: u32, width: u32, height: u32) -> Vec2 {
    Vec2::new((x as f32 + 0.5) / width as f32 * 2.0 - 1.0, 1.0 - (y as f32 + 0.5) / height as f32 * 2.0)
}

/// Inverse of [`pixel_ndc`] on continuous coordinates: pixel `(i, j)` covers
/// `[i, i+1) x [j, j+1)`, so its centre maps to `(i + 0.5, j + 0.5)`.
fn ndc_to_pixel(ndc: Vec2, width: u32, height: u32) -> Vec2 {
    Vec2::new((ndc.x + 1.0) * 0.5 * width as f32, (1.0 - ndc.y) * 0.5 * height as f32)
}

/// A perspective camera of the contract: right-handed look-at, vertical field of view
/// `fov_y` (radians), aspect `width / height`, near plane `near`, far plane at infinity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OracleCamera {
    /// The eye, in world space.
    pub eye: Vec3,
    /// The point looked at.
    pub target: Vec3,
    /// The world direction that appears upwards (need not be perpendicular to the view).
    pub up: Vec3,
    /// Vertical field of view, radians.
    pub fov_y: f32,
    /// Near plane distance along the view axis.
    pub near: f32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl OracleCamera {
    /// Width over height.
    pub fn aspect(&self) -> f32 {
        self.width as f32 / self.height as f32
    }

    /// `(forward, right, true_up)`, see [`look_at_basis`].
    pub fn basis(&self) -> (Vec3, Vec3, Vec3) {
        look_at_basis(self.eye, self.target, self.up)
    }

    /// The contract's ray direction through the centre of pixel `(x, y)`, not normalised:
    /// its component along the forward axis is exactly 1, so `t` along it is view depth.
    pub fn ray_direction(&self, x: u32, y: u32) -> Vec3 {
        let (f, r, u) = self.basis();
        let ndc = pixel_ndc(x, y, self.width, self.height);
        let tan = (self.fov_y * 0.5).tan();
        f + r * (ndc.x * tan * self.aspect()) + u * (ndc.y * tan)
    }

    /// The primary ray of pixel `(x, y)` with a unit direction. It starts on the near plane
    /// (`t_min` is where its view depth reaches `near`), as GL clipping does.
    pub fn ray(&self, x: u32, y: u32) -> CameraRay {
        let d = self.ray_direction(x, y);
        let len = d.length();
        // d's forward component is 1, so view depth = t * (1 / len) along the unit ray.
        CameraRay { origin: self.eye, dir: d / len, t_min: self.near * len, t_max: f32::INFINITY }
    }

    /// Continuous pixel coordinates of world point `p` (pixel `(i, j)` spans
    /// `[i, i+1) x [j, j+1)`), or `None` when `p` is not in front of the eye.
    pub fn project(&self, p: Vec3) -> Option<Vec2> {
        let (f, r, u) = self.basis();
        let d = p - self.eye;
        let depth = d.dot(f);
        if depth.is_nan() || depth <= 0.0 {
            return None;
        }
        let tan = (self.fov_y * 0.5).tan();
        let ndc = Vec2::new(d.dot(r) / (depth * tan * self.aspect()), d.dot(u) / (depth * tan));
        Some(ndc_to_pixel(ndc, self.width, self.height))
    }
}

/// The orthographic variant of the contract: `ymag` is the half height of the view in world
/// units, `xmag = ymag * aspect`; visible view depths are `[near, far]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OracleOrthoCamera {
    /// The centre of the eye plane, in world space.
    pub eye: Vec3,
    /// The point looked at (only its direction from the eye matters).
    pub target: Vec3,
    /// The world direction that appears upwards.
    pub up: Vec3,
    /// Half the view's height, in world units.
    pub ymag: f32,
    /// Nearest visible view depth.
    pub near: f32,
    /// Farthest visible view depth.
    pub far: f32,
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
}

impl OracleOrthoCamera {
    /// Width over height.
    pub fn aspect(&self) -> f32 {
        self.width as f32 / self.height as f32
    }

    /// `(forward, right, true_up)`, see [`look_at_basis`].
    pub fn basis(&self) -> (Vec3, Vec3, Vec3) {
        look_at_basis(self.eye, self.target, self.up)
    }

    /// The primary ray of pixel `(x, y)`: it leaves the eye plane along the forward axis, so
    /// `t` is view depth and the clip range is `[near, far]` directly.
    pub fn ray(&self, x: u32, y: u32) -> CameraRay {
        let (f, r, u) = self.basis();
        let ndc = pixel_ndc(x, y, self.width, self.height);
        let origin = self.eye + r * (ndc.x * self.ymag * self.aspect()) + u * (ndc.y * self.ymag);
        CameraRay { origin, dir: f, t_min: self.near, t_max: self.far }
    }

    /// Continuous pixel coordinates of world point `p` (see [`OracleCamera::project`]); any
    /// depth is accepted.
    pub fn project(&self, p: Vec3) -> Vec2 {
        let (_, r, u) = self.basis();
        let d = p - self.eye;
        let ndc = Vec2::new(d.dot(r) / (self.ymag * self.aspect()), d.dot(u) / self.ymag);
        ndc_to_pixel(ndc, self.width, self.height)
    }
}
