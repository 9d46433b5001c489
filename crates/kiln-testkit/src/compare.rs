//! Reading GPU renders and comparing them with the oracle.

use glam::Vec3;
use std::path::Path;

/// Loads a PNG as RGBA8, row 0 at the top. Panics with the path on failure: it is for tests.
pub fn load_png_rgba(path: impl AsRef<Path>) -> (u32, u32, Vec<u8>) {
    let path = path.as_ref();
    let img = image::open(path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display())).to_rgba8();
    (img.width(), img.height(), img.into_raw())
}

/// The linear value of an 8-bit sRGB channel (IEC 61966-2-1), for judging rendered PNGs in
/// linear light.
pub fn linear_from_srgb8(c: u8) -> f32 {
    let c = c as f32 / 255.0;
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

/// Coverage of an RGBA8 image: true where alpha is not 0.
pub fn alpha_mask(rgba: &[u8]) -> Vec<bool> {
    rgba.chunks_exact(4).map(|p| p[3] != 0).collect()
}

/// How many pixels were compared and how many of them agreed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Agreement {
    /// Pixels not excluded.
    pub compared: usize,
    /// Of those, the ones on which both sides agree.
    pub agreeing: usize,
}

impl Agreement {
    /// `agreeing / compared`; 0 when nothing was compared, so that a test whose masks
    /// excluded everything fails instead of passing vacuously.
    pub fn fraction(&self) -> f64 {
        if self.compared == 0 {
            0.0
        } else {
            self.agreeing as f64 / self.compared as f64
        }
    }

    /// `compared - agreeing`: what a test bounds when it allows a few stray pixels.
    pub fn disagreeing(&self) -> usize {
        self.compared - self.agreeing
    }
}

impl std::fmt::Display for Agreement {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{} pixels agree ({:.3}%)", self.agreeing, self.compared, self.fraction() * 100.0)
    }
}

/// Compares two per-pixel masks wherever `exclude` is false.
pub fn compare_masks(gpu: &[bool], oracle: &[bool], exclude: &[bool]) -> Agreement {
    assert!(gpu.len() == oracle.len() && gpu.len() == exclude.len(), "compare_masks: mask sizes differ");
    let mut a = Agreement::default();
    for ((&g, &o), &x) in gpu.iter().zip(oracle).zip(exclude) {
        if !x {
            a.compared += 1;
            a.agreeing += (g == o) as usize;
        }
    }
    a
}

/// Compares normals where the oracle has one and `exclude` is false: a pixel agrees when
/// the GPU has a normal there too, within `max_angle` radians. Coverage differences are
/// [`compare_masks`]'s business; here they count as disagreement.
pub fn compare_normals(gpu: &[Option<Vec3>], oracle: &[Option<Vec3>], exclude: &[bool], max_angle: f32) -> Agreement {
    assert!(gpu.len() == oracle.len() && gpu.len() == exclude.len(), "compare_normals: sizes differ");
    let cos_limit = max_angle.cos();
    let mut a = Agreement::default();
    for ((g, o), &x) in gpu.iter().zip(oracle).zip(exclude) {
        if let (false, Some(o)) = (x, o) {
            a.compared += 1;
            let ok = g.is_some_and(|g| g.normalize_or_zero().dot(o.normalize_or_zero()) >= cos_limit);
            a.agreeing += ok as usize;
        }
    }
    a
}

/// Decodes kiln's "normals" view: `rgb = n * 0.5 + 0.5` stored as linear 8-bit (no sRGB
/// curve). `None` where alpha is 0 (background). The result is not renormalised; 8-bit
/// quantisation leaves its length within about 1% of 1.
pub fn decode_normals_view(rgba: &[u8]) -> Vec<Option<Vec3>> {
    rgba.chunks_exact(4)
        .map(|p| {
            let c = |v: u8| v as f32 / 255.0 * 2.0 - 1.0;
            (p[3] != 0).then(|| Vec3::new(c(p[0]), c(p[1]), c(p[2])))
        })
        .collect()
}

/// Intersection over union of two masks; 1 when both are empty (they are the same).
pub fn iou(a: &[bool], b: &[bool]) -> f64 {
    assert_eq!(a.len(), b.len(), "iou: mask sizes differ");
    let (mut inter, mut union) = (0usize, 0usize);
    for (&x, &y) in a.iter().zip(b) {
        inter += (x && y) as usize;
        union += (x || y) as usize;
    }
    if union == 0 {
        1.0
    } else {
        inter as f64 / union as f64
    }
}

/// Colours of [`write_diff_png`]. Both masks are set: grey.
pub const DIFF_BOTH: [u8; 4] = [160, 160, 160, 255];
/// Neither mask is set: black.
pub const DIFF_NEITHER: [u8; 4] = [0, 0, 0, 255];
/// Only the GPU's mask is set: magenta.
pub const DIFF_GPU_ONLY: [u8; 4] = [255, 0, 255, 255];
/// Only the oracle's mask is set: green.
pub const DIFF_ORACLE_ONLY: [u8; 4] = [0, 255, 0, 255];

/// Writes a picture of where two masks differ, for a failing test to leave behind:
/// grey where both are set, black where neither is, magenta where only the GPU is and
/// green where only the oracle is. Creates the parent folder.
pub fn write_diff_png(path: impl AsRef<Path>, width: u32, height: u32, gpu: &[bool], oracle: &[bool]) -> Result<(), image::ImageError> {
    let n = (width * height) as usize;
    assert!(gpu.len() == n && oracle.len() == n, "write_diff_png: mask sizes differ from {width}x{height}");
    let mut rgba = Vec::with_capacity(n * 4);
    for (&g, &o) in gpu.iter().zip(oracle) {
        rgba.extend_from_slice(match (g, o) {
            (true, true) => &DIFF_BOTH,
            (false, false) => &DIFF_NEITHER,
            (true, false) => &DIFF_GPU_ONLY,
            (false, true) => &DIFF_ORACLE_ONLY,
        });
    }
    let path = path.as_ref();
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    image::save_buffer(path, &rgba, width, height, image::ExtendedColorType::Rgba8)
}
