//! Independent oracles for kiln's GPU render tests: a CPU ray caster over a
//! [`kiln_scene::Scene`] and helpers to compare its answers with rendered images.
//! [`asset`] finds the repository's test files (`assets/models/`) and fails the test, rather
//! than letting it skip, when one is missing.
//!
//! The ray caster shares nothing with the renderer but the scene model. In particular its
//! cameras are derived from the camera contract itself, not from `kiln_scene::camera`:
//!
//! * Image `W x H`, row 0 at the top, pixel centres at half-integers:
//!   `ndc_x = (x + 0.5) / W * 2 - 1`, `ndc_y = 1 - (y + 0.5) / H * 2`.
//! * Right-handed look-at: `f = normalize(target - eye)`, `r = normalize(f x up)`,
//!   `u = r x f`.
//! * Perspective: vertical field of view `fov_y`, aspect `W / H`, ray direction
//!   `f + r * ndc_x * tan(fov_y / 2) * aspect + u * ndc_y * tan(fov_y / 2)`; points closer
//!   than `near` along `f` are clipped, the far plane is at infinity.
//! * Orthographic: `ymag` is the half height in world units, `xmag = ymag * aspect`, rays
//!   run along `f` from the eye plane, view depths `[near, far]` are visible.
//!
//! Like the GPU, the oracle culls back faces of single-sided materials, treats the winding
//! of mirrored instances as clockwise (glTF), and interpolates vertex normals transformed by
//! the inverse transpose of the world matrix.
//!
//! ```no_run
//! use kiln_testkit::*;
//! # let scene = kiln_scene::procedural::demo_scene();
//! let rays = RayScene::new(&scene);
//! let cam = OracleCamera {
//!     eye: glam::Vec3::new(0.0, 2.0, 8.0), target: glam::Vec3::ZERO, up: glam::Vec3::Y,
//!     fov_y: 50f32.to_radians(), near: 0.01, width: 320, height: 240,
//! };
//! let oracle = cast_camera(&rays, &cam);
//! let (_, _, rgba) = load_png_rgba("kiln-out/demo.png");
//! let agreement = compare_masks(&alpha_mask(&rgba), &oracle.coverage(), &oracle.edge_mask());
//! assert!(agreement.fraction() > 0.995, "{agreement}");
//! ```

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

mod assets;
mod camera;
mod cast;
mod compare;
pub mod gltf;
pub mod hostile;
pub mod reflections;
mod texels;
mod validator;

pub use assets::{asset, assets_dir};
pub use camera::{look_at_basis, pixel_ndc, CameraRay, OracleCamera, OracleOrthoCamera};
pub use cast::{cast_camera, cast_orthographic, dilate, OracleImage};
pub use compare::{
    alpha_mask, compare_masks, compare_normals, decode_normals_view, iou, linear_from_srgb8, load_png_rgba, write_diff_png, Agreement,
    DIFF_BOTH, DIFF_GPU_ONLY, DIFF_NEITHER, DIFF_ORACLE_ONLY,
};
pub use gltf::GltfBuilder;
pub use kiln_rays::{Hit, RayScene, TriangleInfo};
pub use texels::{texel_centres, TexelOnSurface};
pub use validator::{repo_root, validate_gltf, validator_counts};

#[cfg(test)]
mod tests;
