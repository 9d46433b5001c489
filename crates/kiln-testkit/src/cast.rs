//! Casting whole images, and the per-pixel masks tests compare against GPU renders.

use crate::camera::{CameraRay, OracleCamera, OracleOrthoCamera};
use glam::Vec3;
use kiln_rays::{Hit, RayScene};
use std::sync::Mutex;

/// What the oracle sees through each pixel: `hits[y * width + x]`, row 0 at the top.
#[derive(Clone, Debug)]
pub struct OracleImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// The nearest visible hit per pixel, `None` where the ray met nothing.
    pub hits: Vec<Option<Hit>>,
}

/// Casts one ray through the centre of every pixel of a perspective camera. A hit counts
/// only where its view depth is at least `near`: the ray starts on the near plane, so
/// geometry in front of it is clipped away as on the GPU.
pub fn cast_camera(scene: &RayScene, cam: &OracleCamera) -> OracleImage {
    let (forward, _, _) = cam.basis();
    cast(scene, cam.width, cam.height, cam.eye, forward, |x, y| cam.ray(x, y))
}

/// [`cast_camera`] for an orthographic camera: view depths in `[near, far]` are visible.
pub fn cast_orthographic(scene: &RayScene, cam: &OracleOrthoCamera) -> OracleImage {
    let (forward, _, _) = cam.basis();
    cast(scene, cam.width, cam.height, cam.eye, forward, |x, y| cam.ray(x, y))
}

/// Rows are handed out in bands to all cores; tests cast tens of thousands of rays.
fn cast(scene: &RayScene, width: u32, height: u32, eye: Vec3, forward: Vec3, ray: impl Fn(u32, u32) -> CameraRay + Sync) -> OracleImage {
    let w = width as usize;
    let mut hits = vec![None; w * height as usize];
    const BAND_ROWS: usize = 8;
    if w > 0 {
        let bands = Mutex::new(hits.chunks_mut(w * BAND_ROWS).enumerate());
        let threads = std::thread::available_parallelism().map_or(1, |n| n.get()).min(16);
        std::thread::scope(|s| {
            for _ in 0..threads {
                s.spawn(|| loop {
                    let Some((band, out)) = bands.lock().unwrap().next() else { break };
                    for (i, px) in out.iter_mut().enumerate() {
                        let (x, y) = ((i % w) as u32, (band * BAND_ROWS + i / w) as u32);
                        let r = ray(x, y);
                        *px = scene.intersect(r.origin, r.dir, r.t_min, r.t_max).map(|mut h| {
                            h.view_depth = (h.position - eye).dot(forward);
                            h
                        });
                    }
                });
            }
        });
    }
    OracleImage { width, height, hits }
}

impl OracleImage {
    /// The hit through pixel `(x, y)` (column, row from the top).
    pub fn hit(&self, x: u32, y: u32) -> Option<&Hit> {
        self.hits[(y * self.width + x) as usize].as_ref()
    }

    /// True where the pixel's ray hit something.
    pub fn coverage(&self) -> Vec<bool> {
        self.hits.iter().map(Option::is_some).collect()
    }

    /// Per pixel, the global id of the triangle hit (see [`RayScene`]).
    pub fn triangle_ids(&self) -> Vec<Option<u32>> {
        self.hits.iter().map(|h| h.map(|h| h.triangle)).collect()
    }

    /// Per pixel, the world-space shading normal, to compare with the normals view.
    pub fn shading_normals(&self) -> Vec<Option<Vec3>> {
        self.hits.iter().map(|h| h.map(|h| h.shading_normal)).collect()
    }

    /// Per pixel, the distance along the camera's forward axis, to compare with the depth view.
    pub fn view_depths(&self) -> Vec<Option<f32>> {
        self.hits.iter().map(|h| h.map(|h| h.view_depth)).collect()
    }

    /// True for pixels whose 3x3 neighbourhood (clamped at the border) holds a coverage
    /// change or a different triangle that is not on the same plane: silhouettes, creases
    /// and occlusion boundaries, the pixels tests set aside. A flat face split into several
    /// coplanar triangles has no edges inside it. Two triangles are on one plane when their
    /// front normals are within 1 degree, they face the ray alike, and each neighbour's hit
    /// lies on this pixel's triangle plane (so a face in front of a parallel wall still
    /// makes an edge).
    pub fn edge_mask(&self) -> Vec<bool> {
        let cos_limit = 1f32.to_radians().cos();
        self.neighbourhood_mask(|a, b| {
            a.triangle != b.triangle
                && (a.back_face != b.back_face || a.geometric_normal.dot(b.geometric_normal) < cos_limit || off_plane(a, b, 1e-4))
        })
    }

    /// Edges for shading comparisons: coverage changes, neighbours whose shading normals
    /// differ by more than `max_angle` (radians), and depth discontinuities, i.e. a
    /// neighbour's hit further than `max_depth_ratio * view_depth` off this pixel's triangle
    /// plane. Smooth surfaces split into many triangles produce no edges inside them.
    pub fn normal_edge_mask(&self, max_angle: f32, max_depth_ratio: f32) -> Vec<bool> {
        let cos_limit = max_angle.cos();
        self.neighbourhood_mask(|a, b| a.shading_normal.dot(b.shading_normal) < cos_limit || off_plane(a, b, max_depth_ratio))
    }

    /// Marks pixels with a coverage change in their clamped 3x3 neighbourhood, or a covered
    /// neighbour for which `differs(this, neighbour)` holds.
    fn neighbourhood_mask(&self, differs: impl Fn(&Hit, &Hit) -> bool) -> Vec<bool> {
        let (w, h) = (self.width as i64, self.height as i64);
        let mut mask = vec![false; self.hits.len()];
        for y in 0..h {
            for x in 0..w {
                let here = &self.hits[(y * w + x) as usize];
                'search: for ny in (y - 1).max(0)..=(y + 1).min(h - 1) {
                    for nx in (x - 1).max(0)..=(x + 1).min(w - 1) {
                        let there = &self.hits[(ny * w + nx) as usize];
                        let edge = match (here, there) {
                            (Some(a), Some(b)) => differs(a, b),
                            (None, None) => false,
                            _ => true,
                        };
                        if edge {
                            mask[(y * w + x) as usize] = true;
                            break 'search;
                        }
                    }
                }
            }
        }
        mask
    }
}

/// Whether `b`'s hit lies off the plane of `a`'s triangle by more than `ratio` times the
/// larger view depth (the scale of what one pixel can resolve there).
fn off_plane(a: &Hit, b: &Hit, ratio: f32) -> bool {
    let dist = a.geometric_normal.dot(b.position - a.position).abs();
    dist > ratio * a.view_depth.abs().max(b.view_depth.abs())
}

/// Grows a mask by `radius` pixels in every direction (square neighbourhood), e.g. to set
/// aside a wider band around edges.
pub fn dilate(mask: &[bool], width: u32, height: u32, radius: u32) -> Vec<bool> {
    assert_eq!(mask.len(), (width * height) as usize, "dilate: mask size");
    let (w, h, r) = (width as i64, height as i64, radius as i64);
    // Separable: a horizontal pass, then a vertical one.
    let pass = |src: &[bool], dx: i64, dy: i64| -> Vec<bool> {
        let mut out = vec![false; src.len()];
        for y in 0..h {
            for x in 0..w {
                out[(y * w + x) as usize] = (-r..=r).any(|k| {
                    let (sx, sy) = (x + k * dx, y + k * dy);
                    sx >= 0 && sx < w && sy >= 0 && sy < h && src[(sy * w + sx) as usize]
                });
            }
        }
        out
    };
    let horizontal = pass(mask, 1, 0);
    pass(&horizontal, 0, 1)
}
