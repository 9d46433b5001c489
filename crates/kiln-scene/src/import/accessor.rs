//! Accessor decoding with every range checked before anything is allocated.
//!
//! The `gltf` crate's own readers trust the file; kiln does not, so it decodes accessors here:
//! a view or accessor that reaches past its buffer, a stride smaller than an element, or a
//! count that the data cannot hold is an error, never a panic or a huge allocation.

use gltf::accessor::{DataType, Dimensions};

/// Accessors without a buffer view are all zeros (plus sparse values). Their count is not
/// backed by any data, so it is capped to keep a hostile count from allocating gigabytes.
const MAX_UNBACKED_ELEMENTS: usize = 1 << 22;

pub(crate) fn components(d: Dimensions) -> Option<usize> {
    Some(match d {
        Dimensions::Scalar => 1,
        Dimensions::Vec2 => 2,
        Dimensions::Vec3 => 3,
        Dimensions::Vec4 => 4,
        Dimensions::Mat4 => 16,
        // mat2/mat3 carry per-column padding for small component types; no attribute kiln
        // reads uses them.
        Dimensions::Mat2 | Dimensions::Mat3 => return None,
    })
}

fn component_size(t: DataType) -> usize {
    match t {
        DataType::I8 | DataType::U8 => 1,
        DataType::I16 | DataType::U16 => 2,
        DataType::U32 | DataType::F32 => 4,
    }
}

fn decode_component(bytes: &[u8], t: DataType, normalized: bool) -> f32 {
    match t {
        DataType::F32 => f32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        DataType::U32 => u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]) as f32,
        DataType::I8 => {
            let v = bytes[0] as i8 as f32;
            if normalized {
                (v / 127.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U8 => {
            let v = bytes[0] as f32;
            if normalized {
                v / 255.0
            } else {
                v
            }
        }
        DataType::I16 => {
            let v = i16::from_le_bytes([bytes[0], bytes[1]]) as f32;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U16 => {
            let v = u16::from_le_bytes([bytes[0], bytes[1]]) as f32;
            if normalized {
                v / 65535.0
            } else {
                v
            }
        }
    }
}

fn decode_index(bytes: &[u8], t: DataType) -> Option<u32> {
    Some(match t {
        DataType::U8 => bytes[0] as u32,
        DataType::U16 => u16::from_le_bytes([bytes[0], bytes[1]]) as u32,
        DataType::U32 => u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]),
        _ => return None,
    })
}

/// The bytes of a buffer view, checked against its buffer, and its stride.
fn view_bytes<'b>(view: &gltf::buffer::View, buffers: &'b [Vec<u8>]) -> Result<&'b [u8], String> {
    let buffer = buffers.get(view.buffer().index()).ok_or_else(|| format!("bufferView {} names a missing buffer", view.index()))?;
    let end = view.offset().checked_add(view.length());
    match end {
        Some(end) if end <= buffer.len() => Ok(&buffer[view.offset()..end]),
        _ => Err(format!(
            "bufferView {} (offset {}, length {}) runs past the end of buffer {} ({} bytes)",
            view.index(),
            view.offset(),
            view.length(),
            view.buffer().index(),
            buffer.len()
        )),
    }
}

/// Checks that `count` elements of `elem` bytes at `offset` with `stride` fit in `len` bytes.
fn check_span(what: &str, offset: usize, stride: usize, elem: usize, count: usize, len: usize) -> Result<(), String> {
    if count == 0 {
        return Ok(());
    }
    let need = (count as u128 - 1) * stride as u128 + offset as u128 + elem as u128;
    if need > len as u128 {
        return Err(format!(
            "{what} needs {need} bytes ({count} elements, stride {stride}, offset {offset}) but its buffer view holds {len}"
        ));
    }
    Ok(())
}

/// Iterates over an accessor's elements as raw byte slices, or `None` for a view-less accessor.
fn element_bytes<'b>(acc: &gltf::Accessor, buffers: &'b [Vec<u8>], elem: usize) -> Result<Option<(&'b [u8], usize)>, String> {
    let Some(view) = acc.view() else { return Ok(None) };
    let bytes = view_bytes(&view, buffers)?;
    let stride = view.stride().unwrap_or(elem);
    if stride < elem {
        return Err(format!("accessor {}: byteStride {stride} is smaller than its element ({elem} bytes)", acc.index()));
    }
    check_span(&format!("accessor {}", acc.index()), acc.offset(), stride, elem, acc.count(), bytes.len())?;
    // A zero-count accessor may sit at the very end of its view.
    Ok(Some((bytes.get(acc.offset()..).unwrap_or(&[]), stride)))
}

/// Decodes an accessor to `count * components` floats (normalized integers mapped to
/// [0,1] or [-1,1] as the glTF spec says), sparse substitution included.
pub(crate) fn read_floats(acc: &gltf::Accessor, buffers: &[Vec<u8>]) -> Result<(Vec<f32>, usize), String> {
    let n = components(acc.dimensions())
        .ok_or_else(|| format!("accessor {}: type {:?} is not supported here", acc.index(), acc.dimensions()))?;
    let t = acc.data_type();
    let cs = component_size(t);
    let elem = n * cs;
    let count = acc.count();
    let data = element_bytes(acc, buffers, elem)?;
    if data.is_none() && count > MAX_UNBACKED_ELEMENTS {
        return Err(format!("accessor {}: count {count} without a bufferView is implausibly large", acc.index()));
    }
    let mut out = Vec::with_capacity(count * n);
    match data {
        Some((bytes, stride)) => {
            for i in 0..count {
                let e = &bytes[i * stride..i * stride + elem];
                for c in 0..n {
                    out.push(decode_component(&e[c * cs..], t, acc.normalized()));
                }
            }
        }
        None => out.resize(count * n, 0.0),
    }
    if let Some(sparse) = acc.sparse() {
        let k = sparse.count();
        if k > count {
            return Err(format!("accessor {}: sparse count {k} exceeds the accessor count {count}", acc.index()));
        }
        let idx = sparse.indices();
        let it = idx.index_type();
        let its = match it {
            gltf::accessor::sparse::IndexType::U8 => DataType::U8,
            gltf::accessor::sparse::IndexType::U16 => DataType::U16,
            gltf::accessor::sparse::IndexType::U32 => DataType::U32,
        };
        let ibytes = view_bytes(&idx.view(), buffers)?;
        let isz = component_size(its);
        check_span("sparse indices", idx.offset(), isz, isz, k, ibytes.len())?;
        let vals = sparse.values();
        let vbytes = view_bytes(&vals.view(), buffers)?;
        check_span("sparse values", vals.offset(), elem, elem, k, vbytes.len())?;
        let mut previous = None;
        for s in 0..k {
            let at = idx.offset() + s * isz;
            let target = decode_index(&ibytes[at..at + isz], its).unwrap() as usize;
            if target >= count {
                return Err(format!("accessor {}: sparse index {target} is past its count {count}", acc.index()));
            }
            if previous.is_some_and(|p| target <= p) {
                return Err(format!(
                    "accessor {}: sparse indices must be strictly increasing, but {target} follows {}",
                    acc.index(),
                    previous.unwrap_or(0)
                ));
            }
            previous = Some(target);
            let e = &vbytes[vals.offset() + s * elem..];
            for c in 0..n {
                out[target * n + c] = decode_component(&e[c * cs..], t, acc.normalized());
            }
        }
    }
    Ok((out, n))
}

/// Decodes an index accessor (u8, u16 or u32 scalars).
pub(crate) fn read_indices(acc: &gltf::Accessor, buffers: &[Vec<u8>]) -> Result<Vec<u32>, String> {
    let t = acc.data_type();
    if acc.dimensions() != Dimensions::Scalar || !matches!(t, DataType::U8 | DataType::U16 | DataType::U32) {
        return Err(format!("accessor {}: indices must be unsigned byte, short or int scalars", acc.index()));
    }
    if acc.sparse().is_some() {
        // Rare for indices; decode through the float path would lose u32 precision.
        return Err(format!("accessor {}: sparse index accessors are not supported", acc.index()));
    }
    let cs = component_size(t);
    let Some((bytes, stride)) = element_bytes(acc, buffers, cs)? else {
        return Err(format!("accessor {}: an index accessor needs a bufferView", acc.index()));
    };
    Ok((0..acc.count()).map(|i| decode_index(&bytes[i * stride..], t).unwrap()).collect())
}
