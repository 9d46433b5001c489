//! The Portable Float Map: linear 32-bit float RGB, the file kiln writes for linear output
//! (`kiln render -o X.pfm`, `kiln bake --dump`) and Blender's Cycles bakes are read from.
//!
//! kiln writes colour PFMs only: the header `PF\nW H\n-1.0\n` (a negative scale: little-endian)
//! and then the rows bottom to top, as the format has them. [`encode`] takes and [`decode`]
//! gives rows top to bottom, as every other image in kiln is held.

use std::io;
use std::path::Path;

/// A colour PFM's pixels, top row first.
#[derive(Clone, Debug, PartialEq)]
pub struct Pfm {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// Linear RGB, `width * height` of them, row 0 at the top.
    pub pixels: Vec<[f32; 3]>,
}

impl Pfm {
    /// The pixel in column `x` of row `y` (row 0 at the top).
    pub fn pixel(&self, x: u32, y: u32) -> [f32; 3] {
        self.pixels[(y * self.width + x) as usize]
    }
}

/// A little-endian colour PFM of `pixels` (`width * height` of them, row 0 at the top; each
/// pixel's first three channels are written, so RGBA pixels drop their alpha).
pub fn encode<P: AsRef<[f32]>>(width: u32, height: u32, pixels: &[P]) -> Vec<u8> {
    let (w, h) = (width as usize, height as usize);
    assert_eq!(pixels.len(), w * h, "a {w}x{h} PFM holds {} pixels", w * h);
    let mut bytes = format!("PF\n{w} {h}\n-1.0\n").into_bytes();
    bytes.reserve(w * h * 12);
    if w == 0 {
        return bytes;
    }
    for row in pixels.chunks_exact(w).rev() {
        for p in row {
            for c in &p.as_ref()[..3] {
                bytes.extend_from_slice(&c.to_le_bytes());
            }
        }
    }
    bytes
}

/// Reads a little-endian colour PFM (what [`encode`] writes, and Blender writes); the
/// error names the file.
pub fn read(path: &Path) -> io::Result<Pfm> {
    let bytes = std::fs::read(path).map_err(|e| io::Error::new(e.kind(), format!("{}: {e}", path.display())))?;
    decode(&bytes).map_err(|e| io::Error::new(io::ErrorKind::InvalidData, format!("{}: {e}", path.display())))
}

/// Decodes a little-endian colour PFM; the error says what is wrong with it.
pub fn decode(bytes: &[u8]) -> Result<Pfm, String> {
    let mut fields = Vec::new();
    let mut at = 0;
    while fields.len() < 3 {
        let end = at + bytes[at..].iter().position(|&b| b == b'\n').ok_or("not a PFM: its header is cut short")?;
        fields.push(String::from_utf8_lossy(&bytes[at..end]).trim().to_string());
        at = end + 1;
    }
    if fields[0] != "PF" {
        return Err(format!("not a colour PFM (it starts {:?})", fields[0]));
    }
    let size = fields[1].split_once(' ').and_then(|(w, h)| Some((w.trim().parse::<u32>().ok()?, h.trim().parse::<u32>().ok()?)));
    let (width, height) = size.ok_or_else(|| format!("a PFM size of {:?}", fields[1]))?;
    if !fields[2].parse::<f32>().is_ok_and(|s| s < 0.0) {
        return Err(format!("not a little-endian PFM (scale {:?})", fields[2]));
    }
    let data = &bytes[at..];
    let count = width as usize * height as usize;
    if data.len() != count * 12 {
        return Err(format!("a {width}x{height} PFM of {} bytes of pixels, not {}", data.len(), count * 12));
    }
    let f = |i: usize| f32::from_le_bytes([data[i * 4], data[i * 4 + 1], data[i * 4 + 2], data[i * 4 + 3]]);
    let mut pixels = vec![[0.0; 3]; count];
    for (k, p) in pixels.iter_mut().enumerate() {
        // The file's row r (from the bottom) is row height - 1 - r from the top.
        let (x, y) = (k % width as usize, k / width as usize);
        let i = (height as usize - 1 - y) * width as usize + x;
        *p = [f(i * 3), f(i * 3 + 1), f(i * 3 + 2)];
    }
    Ok(Pfm { width, height, pixels })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encodes_bottom_row_first_and_decodes_top_row_first() {
        let pixels = [[1.0, 2.0, 3.0, 9.0], [4.0, 5.0, 6.0, 9.0]];
        let bytes = encode(1, 2, &pixels);
        assert!(bytes.starts_with(b"PF\n1 2\n-1.0\n"));
        // The bottom row (4, 5, 6) comes first in the file.
        assert_eq!(f32::from_le_bytes(bytes[12..16].try_into().unwrap()), 4.0);
        let back = decode(&bytes).unwrap();
        assert_eq!((back.width, back.height), (1, 2));
        assert_eq!(back.pixels, vec![[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]]);
        assert_eq!(back.pixel(0, 1), [4.0, 5.0, 6.0]);
    }

    #[test]
    fn refuses_what_is_not_a_little_endian_colour_pfm() {
        assert!(decode(b"Pf\n1 1\n-1.0\n0000").unwrap_err().contains("colour"));
        assert!(decode(b"PF\n1 1\n1.0\n000000000000").unwrap_err().contains("little-endian"));
        assert!(decode(b"PF\n2 1\n-1.0\n000000000000").unwrap_err().contains("bytes"));
        assert!(decode(b"PF\n1").is_err());
    }
}
