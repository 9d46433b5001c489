//! Rectangle packing into power-of-two pages.
//!
//! Used for the diffuse texture atlas and, later, for lightmap charts. GLES2 can only mipmap
//! and repeat power-of-two (POT) textures, so every page is POT in each dimension (width and
//! height independently) and no larger than `max_page`.
//!
//! # Algorithm
//!
//! Skyline bottom-left: the occupied part of a page is described by its skyline (a list of
//! horizontal segments, each with the height filled below it, y growing downwards), and
//! each rectangle goes where its bottom edge ends up highest (smallest `y + h`), ties going
//! to the leftmost spot. Rectangles are placed tallest first, then widest, ties by input
//! index, which keeps skylines flat and makes the result depend only on the input.
//!
//! Pages are filled one after another:
//! * if everything that is left fits on one `max_page` page, the smallest POT page (by area,
//!   then the squarest, then the wider) that holds it all is used, so the last page is tight;
//! * otherwise a `max_page` page takes whatever fits, in order, and is then shrunk to the
//!   smallest POT size that covers its content; the rest goes on to the next page.

use std::fmt;

/// One rectangle to place: its content size, without padding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PackRequest {
    /// Content width in texels.
    pub width: u32,
    /// Content height in texels.
    pub height: u32,
}

/// Where a rectangle went: the page and the top-left corner of its *content*. The padding
/// lies around it, from `(x - padding, y - padding)`, and always inside the page.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Placement {
    /// Index into [`PackedPages::page_sizes`].
    pub page: usize,
    /// Left edge of the content, in texels from the page's left.
    pub x: u32,
    /// Top edge of the content, in texels from the page's top.
    pub y: u32,
}

/// The result of [`pack`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PackedPages {
    /// One per request, in request order.
    pub placements: Vec<Placement>,
    /// `(width, height)` of each page; each a power of two no larger than `max_page`.
    pub page_sizes: Vec<(u32, u32)>,
}

/// Why [`pack`] failed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PackError {
    /// Request `index` with its padding (`width + 2*padding` by `height + 2*padding`) does not
    /// fit on the largest allowed page (`max_page` rounded down to a power of two).
    TooLarge {
        /// The request's position in the input.
        index: usize,
        /// Its content width.
        width: u32,
        /// Its content height.
        height: u32,
        /// The padding asked for on every side.
        padding: u32,
        /// The largest page side allowed.
        max_page: u32,
    },
}

impl fmt::Display for PackError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PackError::TooLarge { index, width, height, padding, max_page } => {
                write!(f, "rectangle {index} ({width}x{height} with {padding} padding) does not fit a {max_page}x{max_page} page")
            }
        }
    }
}

impl std::error::Error for PackError {}

/// The smallest power of two `>= n` (1 for 0).
///
/// # Panics
/// When `n > 2^31`, whose next power of two does not fit a `u32`.
pub fn nearest_pot(n: u32) -> u32 {
    n.max(1).checked_next_power_of_two().expect("nearest_pot: no power of two >= n fits a u32")
}

/// The largest power of two `<= n` (0 for 0).
fn floor_pot(n: u32) -> u32 {
    if n == 0 {
        0
    } else {
        1 << (31 - n.leading_zeros())
    }
}

/// Packs `rects`, each surrounded by `padding` free texels on every side, onto power-of-two
/// pages no larger than `max_page` (rounded down to a power of two if it is not one).
///
/// The output is deterministic: the same input always gives the same placements. Rectangles
/// of zero width or height still get a cell (of at least one texel with their padding), so
/// every request has a valid placement.
pub fn pack(rects: &[PackRequest], padding: u32, max_page: u32) -> Result<PackedPages, PackError> {
    let cap = floor_pot(max_page);
    // Footprints: content plus padding on both sides. u64 so huge paddings cannot overflow;
    // at least 1 so that a degenerate request still occupies (and owns) a cell.
    let mut footprints = Vec::with_capacity(rects.len());
    for (index, r) in rects.iter().enumerate() {
        let w = (u64::from(r.width) + 2 * u64::from(padding)).max(1);
        let h = (u64::from(r.height) + 2 * u64::from(padding)).max(1);
        if w > u64::from(cap) || h > u64::from(cap) {
            return Err(PackError::TooLarge { index, width: r.width, height: r.height, padding, max_page: cap });
        }
        footprints.push((w as u32, h as u32));
    }

    // Tallest first, then widest, then by index: a total order, so the result is deterministic.
    let mut order: Vec<usize> = (0..rects.len()).collect();
    order.sort_by(|&a, &b| {
        let (wa, ha) = footprints[a];
        let (wb, hb) = footprints[b];
        hb.cmp(&ha).then(wb.cmp(&wa)).then(a.cmp(&b))
    });

    let mut placements = vec![Placement { page: 0, x: 0, y: 0 }; rects.len()];
    let mut page_sizes = Vec::new();
    let mut remaining = order;
    while !remaining.is_empty() {
        let page = page_sizes.len();
        // Try a full-size page first: it tells whether the rest fits on one page at all.
        let (spots, leftover) = pack_page(&remaining, &footprints, cap, cap);
        let full = covering_pot(&spots, &footprints);
        let (spots, size) = if leftover.is_empty() {
            // Everything left fits: look for a smaller page. The cap x cap candidate always
            // succeeds, so the fallback is only there to avoid a panic path.
            tightest_page(&remaining, &footprints, cap).unwrap_or((spots, full))
        } else {
            (spots, full)
        };
        for (i, x, y) in spots {
            placements[i] = Placement { page, x: x + padding, y: y + padding };
        }
        page_sizes.push(size);
        remaining = leftover;
    }
    Ok(PackedPages { placements, page_sizes })
}

/// Packs every rectangle of `order` onto the smallest POT page that holds them all (area,
/// then squareness, then width first), if one no larger than `cap` does.
fn tightest_page(order: &[usize], footprints: &[(u32, u32)], cap: u32) -> Option<(Spots, (u32, u32))> {
    let max_w = order.iter().map(|&i| footprints[i].0).max().unwrap_or(1);
    let max_h = order.iter().map(|&i| footprints[i].1).max().unwrap_or(1);
    let area: u64 = order.iter().map(|&i| u64::from(footprints[i].0) * u64::from(footprints[i].1)).sum();
    let log_cap = cap.trailing_zeros();
    let mut candidates: Vec<(u32, u32)> = (0..=log_cap)
        .flat_map(|a| (0..=log_cap).map(move |b| (1u32 << a, 1u32 << b)))
        .filter(|&(w, h)| w >= max_w && h >= max_h && u64::from(w) * u64::from(h) >= area)
        .collect();
    candidates.sort_by_key(|&(w, h)| (u64::from(w) * u64::from(h), w.trailing_zeros().abs_diff(h.trailing_zeros()), std::cmp::Reverse(w)));
    for (w, h) in candidates {
        let (spots, leftover) = pack_page(order, footprints, w, h);
        if leftover.is_empty() {
            // The content may still not reach the candidate's far edges; shrink to what it covers.
            let size = covering_pot(&spots, footprints);
            return Some((spots, size));
        }
    }
    None
}

/// Footprints placed on one page: `(index, x, y)` of their top-left corner.
type Spots = Vec<(usize, u32, u32)>;

/// The smallest POT page covering every placed footprint.
fn covering_pot(spots: &[(usize, u32, u32)], footprints: &[(u32, u32)]) -> (u32, u32) {
    let w = spots.iter().map(|&(i, x, _)| x + footprints[i].0).max().unwrap_or(1);
    let h = spots.iter().map(|&(i, _, y)| y + footprints[i].1).max().unwrap_or(1);
    (nearest_pot(w), nearest_pot(h))
}

/// Places the footprints of `order`, in that order, on one `width` x `height` page. Returns
/// the placed `(index, x, y)` (top-left of the footprint) and the indices that did not fit,
/// still in order.
fn pack_page(order: &[usize], footprints: &[(u32, u32)], width: u32, height: u32) -> (Spots, Vec<usize>) {
    let mut sky = Skyline::new(width, height);
    let mut placed = Vec::new();
    let mut leftover = Vec::new();
    for &i in order {
        let (w, h) = footprints[i];
        match sky.insert(w, h) {
            Some((x, y)) => placed.push((i, x, y)),
            None => leftover.push(i),
        }
    }
    (placed, leftover)
}

/// A horizontal run of the skyline: texels `x..x + width` are filled from row 0 down to `y`.
#[derive(Clone, Copy, Debug)]
struct Segment {
    x: u32,
    y: u32,
    width: u32,
}

/// The filled outline of one page; segments are sorted by `x`, contiguous and cover the width.
struct Skyline {
    width: u32,
    height: u32,
    segments: Vec<Segment>,
}

impl Skyline {
    fn new(width: u32, height: u32) -> Self {
        Self { width, height, segments: vec![Segment { x: 0, y: 0, width }] }
    }

    /// Places a `w` x `h` rectangle bottom-left (lowest resulting bottom edge, then leftmost)
    /// and returns its top-left corner, or `None` when it fits nowhere on the page.
    fn insert(&mut self, w: u32, h: u32) -> Option<(u32, u32)> {
        let mut best: Option<(u32, u32, usize)> = None; // (bottom, x, segment)
        for i in 0..self.segments.len() {
            let Some(y) = self.fit(i, w, h) else { continue };
            let x = self.segments[i].x;
            let bottom = y + h;
            if best.is_none_or(|(bb, bx, _)| (bottom, x) < (bb, bx)) {
                best = Some((bottom, x, i));
            }
        }
        let (bottom, x, i) = best?;
        self.add(i, x, bottom, w);
        Some((x, bottom - h))
    }

    /// The top row at which a `w` x `h` rectangle starting at segment `i` would rest, if it
    /// stays inside the page: the highest filled level under its span.
    fn fit(&self, i: usize, w: u32, h: u32) -> Option<u32> {
        let x = self.segments[i].x;
        if x + w > self.width {
            return None;
        }
        // Segments are contiguous, so those starting before the right end are the ones under it.
        let end = x + w;
        let y = self.segments[i..].iter().take_while(|s| s.x < end).map(|s| s.y).max().unwrap_or(0);
        (y + h <= self.height).then_some(y)
    }

    /// Raises the skyline over `x..x + w` to `y`, starting at segment `i` (whose `x` it is).
    fn add(&mut self, i: usize, x: u32, y: u32, w: u32) {
        let end = x + w;
        // Segments from i on that lie completely under the new one go; one that sticks out
        // past its right end is cut to start there.
        let mut j = i;
        while j < self.segments.len() && self.segments[j].x + self.segments[j].width <= end {
            j += 1;
        }
        if j < self.segments.len() && self.segments[j].x < end {
            let s = &mut self.segments[j];
            s.width -= end - s.x;
            s.x = end;
        }
        self.segments.splice(i..j, [Segment { x, y, width: w }]);
        // Neighbours at the same level merge, which keeps the list short.
        let mut k = 0;
        while k + 1 < self.segments.len() {
            if self.segments[k].y == self.segments[k + 1].y {
                self.segments[k].width += self.segments[k + 1].width;
                self.segments.remove(k + 1);
            } else {
                k += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (xorshift) so the tests need no extra crates.
    struct Rng(u64);
    impl Rng {
        fn next(&mut self) -> u64 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            self.0
        }
        fn range(&mut self, lo: u32, hi: u32) -> u32 {
            lo + (self.next() % u64::from(hi - lo + 1)) as u32
        }
    }

    fn random_rects(seed: u64, n: usize, lo: u32, hi: u32) -> Vec<PackRequest> {
        let mut rng = Rng(seed);
        (0..n).map(|_| PackRequest { width: rng.range(lo, hi), height: rng.range(lo, hi) }).collect()
    }

    /// Checks every property `pack` promises: one placement per request, POT pages within
    /// `max_page`, padded footprints inside their page and no two footprints overlapping.
    fn check(rects: &[PackRequest], padding: u32, max_page: u32, packed: &PackedPages) {
        assert_eq!(packed.placements.len(), rects.len());
        for &(w, h) in &packed.page_sizes {
            assert!(w.is_power_of_two() && h.is_power_of_two(), "page {w}x{h} is not POT");
            assert!(w <= max_page && h <= max_page, "page {w}x{h} exceeds {max_page}");
        }
        // Padded footprints as (page, x0, y0, x1, y1), half-open.
        let boxes: Vec<(usize, u32, u32, u32, u32)> = rects
            .iter()
            .zip(&packed.placements)
            .map(|(r, p)| {
                assert!(p.page < packed.page_sizes.len());
                assert!(p.x >= padding && p.y >= padding, "padding sticks out of the page");
                let fw = (r.width + 2 * padding).max(1);
                let fh = (r.height + 2 * padding).max(1);
                (p.page, p.x - padding, p.y - padding, p.x - padding + fw, p.y - padding + fh)
            })
            .collect();
        for (i, b) in boxes.iter().enumerate() {
            let (pw, ph) = packed.page_sizes[b.0];
            assert!(b.3 <= pw && b.4 <= ph, "rect {i} {b:?} leaves its {pw}x{ph} page");
            for (j, c) in boxes.iter().enumerate().skip(i + 1) {
                let overlap = b.0 == c.0 && b.1 < c.3 && c.1 < b.3 && b.2 < c.4 && c.2 < b.4;
                assert!(!overlap, "rects {i} {b:?} and {j} {c:?} overlap");
            }
        }
        // Every page is used: no empty page is ever opened.
        for page in 0..packed.page_sizes.len() {
            assert!(packed.placements.iter().any(|p| p.page == page), "page {page} is empty");
        }
    }

    #[test]
    fn nearest_pot_rounds_up() {
        assert_eq!(nearest_pot(0), 1);
        assert_eq!(nearest_pot(1), 1);
        assert_eq!(nearest_pot(2), 2);
        assert_eq!(nearest_pot(3), 4);
        assert_eq!(nearest_pot(1000), 1024);
        assert_eq!(nearest_pot(1024), 1024);
        assert_eq!(nearest_pot(1 << 31), 1 << 31);
        assert_eq!(floor_pot(1000), 512);
        assert_eq!(floor_pot(1024), 1024);
    }

    #[test]
    fn empty_input_gives_no_pages() {
        let packed = pack(&[], 4, 2048).unwrap();
        assert!(packed.placements.is_empty() && packed.page_sizes.is_empty());
    }

    #[test]
    fn single_rect_gets_a_tight_pot_page() {
        let rects = [PackRequest { width: 100, height: 30 }];
        let packed = pack(&rects, 2, 2048).unwrap();
        check(&rects, 2, 2048, &packed);
        assert_eq!(packed.page_sizes, vec![(128, 64)]);
        assert_eq!(packed.placements[0], Placement { page: 0, x: 2, y: 2 });
    }

    #[test]
    fn random_rects_do_not_overlap() {
        for (seed, padding) in [(1u64, 0u32), (2, 1), (3, 4), (4, 7)] {
            let rects = random_rects(seed, 300, 1, 60);
            let packed = pack(&rects, padding, 1024).unwrap();
            check(&rects, padding, 1024, &packed);
        }
    }

    #[test]
    fn equal_squares_pack_perfectly() {
        // 64 squares of 32 (30 + 2 padding) exactly fill a 256x256 page.
        let rects = vec![PackRequest { width: 30, height: 30 }; 64];
        let packed = pack(&rects, 1, 2048).unwrap();
        check(&rects, 1, 2048, &packed);
        assert_eq!(packed.page_sizes, vec![(256, 256)]);
    }

    #[test]
    fn packing_is_reasonably_dense() {
        let rects = random_rects(11, 200, 4, 40);
        let packed = pack(&rects, 0, 2048).unwrap();
        check(&rects, 0, 2048, &packed);
        assert_eq!(packed.page_sizes.len(), 1);
        let used: u64 = rects.iter().map(|r| u64::from(r.width * r.height)).sum();
        let (w, h) = packed.page_sizes[0];
        // A POT page can be up to twice the content on its own; skyline loses a bit more.
        assert!(used * 3 >= u64::from(w * h), "only {used} of {w}x{h} used");
    }

    #[test]
    fn many_rects_spill_into_several_pages() {
        let rects = random_rects(5, 400, 20, 90);
        let packed = pack(&rects, 2, 256).unwrap();
        check(&rects, 2, 256, &packed);
        let area: u64 = rects.iter().map(|r| u64::from((r.width + 4) * (r.height + 4))).sum();
        let min_pages = area.div_ceil(256 * 256) as usize;
        assert!(packed.page_sizes.len() >= min_pages.max(2));
        // Full pages are not wasted: no more than about twice the ideal count.
        assert!(packed.page_sizes.len() <= 2 * min_pages + 1, "{} pages for {min_pages}", packed.page_sizes.len());
        // All pages but the last were filled to the limit before a new one opened.
        for &(w, h) in &packed.page_sizes[..packed.page_sizes.len() - 1] {
            assert_eq!((w, h), (256, 256));
        }
    }

    #[test]
    fn packing_is_deterministic() {
        let rects = random_rects(9, 250, 1, 120);
        let a = pack(&rects, 3, 512).unwrap();
        let b = pack(&rects, 3, 512).unwrap();
        assert_eq!(a, b);
        check(&rects, 3, 512, &a);
    }

    #[test]
    fn non_pot_max_page_rounds_down() {
        let rects = random_rects(6, 100, 10, 200);
        let packed = pack(&rects, 1, 1000).unwrap();
        check(&rects, 1, 512, &packed);
    }

    #[test]
    fn zero_sized_rects_get_cells() {
        let rects = [PackRequest { width: 0, height: 0 }, PackRequest { width: 0, height: 5 }, PackRequest { width: 3, height: 3 }];
        for padding in [0, 2] {
            let packed = pack(&rects, padding, 64).unwrap();
            check(&rects, padding, 64, &packed);
        }
    }

    #[test]
    fn oversized_rect_is_an_error() {
        let rects = [PackRequest { width: 10, height: 10 }, PackRequest { width: 250, height: 10 }];
        assert!(pack(&rects, 3, 256).is_ok());
        let err = pack(&rects, 4, 256).unwrap_err();
        assert_eq!(err, PackError::TooLarge { index: 1, width: 250, height: 10, padding: 4, max_page: 256 });
        assert!(pack(&rects, u32::MAX, 256).is_err(), "padding must not overflow");
        assert!(pack(&rects, 0, 0).is_err());
    }
}
