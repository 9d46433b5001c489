//! EXT_meshopt_compression (and its ratified twin KHR_meshopt_compression): buffer views whose
//! bytes are meshoptimizer's vertex or index codec, decoded before anything reads them.
//!
//! The decoders are meshoptimizer's own (the `meshopt` crate, already in the tree for shadow
//! proxies): the reference implementation gltfpack encodes with, safe on untrusted input
//! (a corrupt stream is an error code, never a read out of bounds). kiln checks every field
//! the decoders trust (strides, counts, the source range) first.
//!
//! A compressed view names, through its own `buffer`, `byteOffset` and `byteLength`, where its
//! decoded bytes go: usually a *fallback* buffer that has no data of its own. The decoded
//! bytes are written there and the extension is removed from the document, so the rest of the
//! importer (and the baker's writer, which copies views) sees an ordinary glTF file.

use serde_json::Value;

/// The extension's names: the EXT original and the KHR version, which reads the same.
pub(crate) const EXTENSIONS: [&str; 2] = ["EXT_meshopt_compression", "KHR_meshopt_compression"];

/// The most bytes one compressed view may decode to (a forged `count` must not allocate
/// gigabytes before the stream is found corrupt).
const MAX_DECODED_BYTES: u64 = 1 << 30;

/// The extension object of `v` (a buffer or a buffer view), under either name.
fn extension(v: &Value) -> Option<&Value> {
    EXTENSIONS.iter().find_map(|e| v.get("extensions")?.get(*e))
}

/// Whether buffer `b` is only a fallback: no bytes of its own, a place for decoded views.
pub(super) fn is_fallback(json: &Value, b: usize) -> bool {
    json.get("buffers")
        .and_then(|bs| bs.get(b))
        .and_then(extension)
        .and_then(|e| e.get("fallback"))
        .and_then(Value::as_bool)
        .unwrap_or(false)
}

/// Whether the document uses the extension at all.
pub(super) fn used(json: &Value) -> bool {
    json.get("extensionsUsed")
        .and_then(Value::as_array)
        .is_some_and(|u| u.iter().any(|e| e.as_str().is_some_and(|e| EXTENSIONS.contains(&e))))
}

/// One compressed view's extension fields.
struct Stream {
    buffer: usize,
    offset: usize,
    length: usize,
    stride: usize,
    count: usize,
    mode: String,
    filter: String,
}

fn stream(view: usize, ext: &Value) -> Result<Stream, String> {
    let at = format!("bufferViews[{view}].extensions.EXT_meshopt_compression");
    let int = |k: &str, default: Option<u64>| -> Result<usize, String> {
        match ext.get(k) {
            None => default.map(|d| d as usize).ok_or_else(|| format!("{at}.{k}: missing (the extension requires it)")),
            Some(v) => v
                .as_u64()
                .filter(|&n| n <= u32::MAX as u64)
                .map(|n| n as usize)
                .ok_or_else(|| format!("{at}.{k}: {v} is not a non-negative 32-bit integer")),
        }
    };
    let word = |k: &str, default: &str| -> Result<String, String> {
        match ext.get(k) {
            None => Ok(default.into()),
            Some(v) => v.as_str().map(String::from).ok_or_else(|| format!("{at}.{k}: {v} is not a string")),
        }
    };
    Ok(Stream {
        buffer: int("buffer", None)?,
        offset: int("byteOffset", Some(0))?,
        length: int("byteLength", None)?,
        stride: int("byteStride", None)?,
        count: int("count", None)?,
        mode: word("mode", "")?,
        filter: word("filter", "NONE")?,
    })
}

/// meshoptimizer's decoders return 0, or a negative code for a malformed stream: -1 a header
/// or format version it does not know, -2 data that ends early, -3 bytes left over.
fn native(code: i32, at: &str) -> Result<(), String> {
    let why = match code {
        0 => return Ok(()),
        -1 => "its header is not meshoptimizer's, or names a format version this decoder does not read",
        -2 => "it is cut short or corrupt",
        -3 => "it holds more bytes than its data (corrupt, or the wrong byteLength)",
        _ => "it is corrupt",
    };
    Err(format!("{at}: the compressed stream cannot be decoded: {why} (meshoptimizer error {code}); re-export the file"))
}

/// What the decoders trust: a known mode and filter, the strides they take, whole triangles,
/// and a size kiln allocates.
fn check_stream(s: &Stream, at: &str) -> Result<(), String> {
    let stride_ok = match s.mode.as_str() {
        "ATTRIBUTES" => s.stride > 0 && s.stride.is_multiple_of(4) && s.stride <= 256,
        "TRIANGLES" | "INDICES" => s.stride == 2 || s.stride == 4,
        other => return Err(format!("{at}.mode: {other:?}, not ATTRIBUTES, TRIANGLES or INDICES")),
    };
    if !stride_ok {
        return Err(format!("{at}.byteStride: {} is not allowed for mode {} (EXT_meshopt_compression)", s.stride, s.mode));
    }
    if s.mode == "TRIANGLES" && !s.count.is_multiple_of(3) {
        return Err(format!("{at}.count: {} is not a multiple of 3, which mode TRIANGLES requires", s.count));
    }
    let size = s.count as u64 * s.stride as u64;
    if size > MAX_DECODED_BYTES {
        return Err(format!(
            "{at}: {} elements of {} bytes would decode to {size} bytes, more than kiln accepts ({MAX_DECODED_BYTES})",
            s.count, s.stride
        ));
    }
    let filter_ok = match s.filter.as_str() {
        "NONE" => true,
        _ if s.mode != "ATTRIBUTES" => return Err(format!("{at}.filter: {} is only allowed with mode ATTRIBUTES", s.filter)),
        "OCTAHEDRAL" | "COLOR" => s.stride == 4 || s.stride == 8,
        "QUATERNION" => s.stride == 8,
        "EXPONENTIAL" => s.stride.is_multiple_of(4),
        other => return Err(format!("{at}.filter: {other:?}, not NONE, OCTAHEDRAL, QUATERNION, EXPONENTIAL or COLOR")),
    };
    if !filter_ok {
        return Err(format!("{at}.byteStride: {} is not allowed with filter {}", s.stride, s.filter));
    }
    Ok(())
}

/// Decodes one checked stream into `count * stride` bytes.
fn decode_stream(s: &Stream, src: &[u8], at: &str) -> Result<Vec<u8>, String> {
    let mut out = vec![0u8; s.count * s.stride];
    // SAFETY: `out` holds exactly `count * stride` bytes, which is what each decoder writes for
    // `count` elements of `stride` bytes; `src` is read only within its length, which the
    // decoders are given (meshoptimizer checks every read against it).
    let code = unsafe {
        let (dst, src_ptr) = (out.as_mut_ptr().cast(), src.as_ptr());
        match s.mode.as_str() {
            "ATTRIBUTES" => ::meshopt::ffi::meshopt_decodeVertexBuffer(dst, s.count, s.stride, src_ptr, src.len()),
            "TRIANGLES" => ::meshopt::ffi::meshopt_decodeIndexBuffer(dst, s.count, s.stride, src_ptr, src.len()),
            _ => ::meshopt::ffi::meshopt_decodeIndexSequence(dst, s.count, s.stride, src_ptr, src.len()),
        }
    };
    native(code, at)?;
    filter(s, &mut out);
    Ok(out)
}

/// Applies the view's (checked) filter to the decoded bytes in place.
fn filter(s: &Stream, out: &mut [u8]) {
    if s.filter == "NONE" {
        return;
    }
    // SAFETY: `out` holds `count` elements of `stride` bytes, the stride each filter accepts
    // (`check_stream`); the filters work in place within those bytes.
    unsafe {
        let (p, n) = (out.as_mut_ptr().cast(), s.count);
        match s.filter.as_str() {
            "OCTAHEDRAL" => ::meshopt::ffi::meshopt_decodeFilterOct(p, n, s.stride),
            "QUATERNION" => ::meshopt::ffi::meshopt_decodeFilterQuat(p, n, s.stride),
            "EXPONENTIAL" => ::meshopt::ffi::meshopt_decodeFilterExp(p, n, s.stride),
            _ => ::meshopt::ffi::meshopt_decodeFilterColor(p, n, s.stride),
        }
    }
}

/// Decodes every compressed view of `json` into `buffers` (a fallback buffer grows to hold
/// what its views decode to) and removes the extension from the document. `buffers` are the
/// file's buffers, fallback ones empty.
pub(super) fn decode(json: &mut Value, buffers: &mut [Vec<u8>]) -> Result<(), String> {
    let views = json.get("bufferViews").and_then(Value::as_array).cloned().unwrap_or_default();
    for (i, view) in views.iter().enumerate() {
        let Some(ext) = extension(view) else { continue };
        let at = format!("bufferViews[{i}].extensions.EXT_meshopt_compression");
        let s = stream(i, ext)?;
        check_stream(&s, &at)?;
        let src = buffers
            .get(s.buffer)
            .filter(|_| !is_fallback(json, s.buffer))
            .ok_or_else(|| format!("{at}.buffer: buffer {} does not exist or holds no data", s.buffer))?;
        let src = s.offset.checked_add(s.length).and_then(|end| src.get(s.offset..end)).ok_or_else(|| {
            format!("{at}: bytes {}..+{} run past the end of buffer {} ({} bytes)", s.offset, s.length, s.buffer, src.len())
        })?;
        let target = view.get("buffer").and_then(Value::as_u64).unwrap_or(u64::MAX) as usize;
        let offset = view.get("byteOffset").and_then(Value::as_u64).unwrap_or(0) as usize;
        let length = view.get("byteLength").and_then(Value::as_u64).unwrap_or(0) as usize;
        if s.count as u64 * s.stride as u64 > length as u64 {
            return Err(format!(
                "bufferViews[{i}]: its {} elements of {} bytes (EXT_meshopt_compression) do not fit its byteLength {length}",
                s.count, s.stride
            ));
        }
        let decoded = decode_stream(&s, src, &at)?;
        let declared = json.pointer(&format!("/buffers/{target}/byteLength")).and_then(Value::as_u64).unwrap_or(0) as usize;
        let buffer = buffers.get_mut(target).ok_or_else(|| format!("bufferViews[{i}].buffer: buffer {target} does not exist"))?;
        let end = offset + length;
        if end > declared {
            return Err(format!("bufferViews[{i}]: it ends at byte {end}, past the end of buffer {target} ({declared} bytes)"));
        }
        if buffer.len() < end {
            buffer.resize(end, 0);
        }
        buffer[offset..offset + decoded.len()].copy_from_slice(&decoded);
    }
    strip(json);
    Ok(())
}

/// Removes the extension from views, buffers and the extension lists: what is left describes
/// the decoded data.
fn strip(json: &mut Value) {
    for list in ["bufferViews", "buffers"] {
        for v in json.get_mut(list).and_then(Value::as_array_mut).into_iter().flatten() {
            if let Some(exts) = v.get_mut("extensions").and_then(Value::as_object_mut) {
                for e in EXTENSIONS {
                    exts.remove(e);
                }
                if exts.is_empty() {
                    v.as_object_mut().map(|o| o.remove("extensions"));
                }
            }
        }
    }
    for list in ["extensionsUsed", "extensionsRequired"] {
        if let Some(a) = json.get_mut(list).and_then(Value::as_array_mut) {
            a.retain(|e| !e.as_str().is_some_and(|e| EXTENSIONS.contains(&e)));
        }
    }
}
