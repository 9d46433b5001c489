//! Lightmap pages in memory: allocation, bilinear lookups and dilation.

use crate::bake::ctx::Pages;
use glam::Vec3;

/// Pages of black texels.
pub(crate) fn blank(sizes: &[(u32, u32)]) -> Pages {
    sizes.iter().map(|&(w, h)| vec![Vec3::ZERO; (w * h) as usize]).collect()
}

/// Pages with every texel `v`.
pub(crate) fn vec_pages<T: Clone>(sizes: &[(u32, u32)], v: T) -> Vec<Vec<T>> {
    sizes.iter().map(|&(w, h)| vec![v.clone(); (w * h) as usize]).collect()
}

/// Pages as the output holds them.
pub(crate) fn to_arrays(pages: Pages) -> Vec<Vec<[f32; 3]>> {
    pages.into_iter().map(|p| p.into_iter().map(|v| v.to_array()).collect()).collect()
}

/// Bilinear lookup in texel space (texel centres at +0.5), clamped to the page's edges.
pub(crate) fn bilinear(page: &[Vec3], w: u32, h: u32, x: f32, y: f32) -> Vec3 {
    let fx = (x - 0.5).clamp(0.0, w as f32 - 1.0);
    let fy = (y - 0.5).clamp(0.0, h as f32 - 1.0);
    let (x0, y0) = (fx.floor() as u32, fy.floor() as u32);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (tx, ty) = (fx - x0 as f32, fy - y0 as f32);
    let at = |x: u32, y: u32| page[(y * w + x) as usize];
    (at(x0, y0) * (1.0 - tx) + at(x1, y0) * tx) * (1.0 - ty) + (at(x0, y1) * (1.0 - tx) + at(x1, y1) * tx) * ty
}

/// Fills empty texels from covered neighbours, ring by ring, `rings` times: bilinear
/// filtering at chart borders then never reads an empty texel.
///
/// `pages` and `covered` hold one row-major `width * height` page per entry of `sizes`;
/// every texel that is not covered and has a filled one among its 8 neighbours takes their
/// mean, and counts as filled for the next ring.
pub fn dilate(pages: &mut Pages, covered: &[Vec<bool>], sizes: &[(u32, u32)], rings: u32) {
    for ((page, cov), &(w, h)) in pages.iter_mut().zip(covered).zip(sizes) {
        let mut filled = cov.clone();
        for _ in 0..rings {
            filled = dilate_ring(page, &filled, w, h);
        }
    }
}

/// One ring of [`dilate`] on one page; returns the texels filled after it.
fn dilate_ring(page: &mut [Vec3], filled: &[bool], w: u32, h: u32) -> Vec<bool> {
    let mut next = filled.to_vec();
    let snapshot = page.to_vec();
    for y in 0..h as i32 {
        for x in 0..w as i32 {
            let i = (y as u32 * w + x as u32) as usize;
            if filled[i] {
                continue;
            }
            let (mut sum, mut n) = (Vec3::ZERO, 0);
            for (dx, dy) in [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, -1), (-1, 1), (1, 1)] {
                let (nx, ny) = (x + dx, y + dy);
                if nx >= 0 && ny >= 0 && nx < w as i32 && ny < h as i32 {
                    let j = (ny as u32 * w + nx as u32) as usize;
                    if filled[j] {
                        sum += snapshot[j];
                        n += 1;
                    }
                }
            }
            if n > 0 {
                page[i] = sum / n as f32;
                next[i] = true;
            }
        }
    }
    next
}
