//! Writing results without ever leaving a half-written file: write beside the target, then rename.

use anyhow::Context;
use std::path::{Path, PathBuf};

/// Fails early, before any work, when `path` could not be written for want of its folder.
pub fn check_output_folder(path: &Path) -> anyhow::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !dir.is_dir() {
        anyhow::bail!("{}: the output folder {} does not exist", path.display(), dir.display());
    }
    Ok(())
}

pub fn write_atomically(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    check_output_folder(path)?;
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().with_context(|| format!("{}: not a file path", path.display()))?;
    let tmp = dir.join(format!(".{}.{}.tmp", name.to_string_lossy(), std::process::id()));
    let result = std::fs::write(&tmp, bytes).and_then(|_| std::fs::rename(&tmp, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result.with_context(|| format!("{}: cannot write", path.display()))
}

/// Encodes RGBA8 (row 0 at the top) as PNG and writes it atomically.
pub fn write_png(path: &Path, width: u32, height: u32, rgba: &[u8]) -> anyhow::Result<()> {
    let mut bytes = Vec::new();
    image::write_buffer_with_format(
        &mut std::io::Cursor::new(&mut bytes),
        rgba,
        width,
        height,
        image::ExtendedColorType::Rgba8,
        image::ImageFormat::Png,
    )
    .with_context(|| format!("{}: cannot encode PNG", path.display()))?;
    write_atomically(path, &bytes)
}

/// Does `path` ask for linear float output?
pub fn is_pfm(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("pfm"))
}

/// Writes linear RGB as a Portable Float Map ([`kiln_scene::pfm`]: little-endian, rows
/// bottom to top, as the format has them) atomically.
pub fn write_pfm(path: &Path, image: &kiln_render::LinearImage) -> anyhow::Result<()> {
    write_atomically(path, &kiln_scene::pfm::encode(image.width, image.height, &image.pixels))
}

/// The extensions of the images kiln writes, as its errors name them.
const IMAGE_EXTENSIONS: &str = ".png (8-bit sRGB) or .pfm (linear float)";

fn extension(path: &Path) -> String {
    path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default()
}

/// A `--screenshot` path: a .png, else an error naming it (clap's value parser).
pub fn png_path(s: &str) -> Result<PathBuf, String> {
    let p = PathBuf::from(s);
    match extension(&p).as_str() {
        "png" => Ok(p),
        _ => Err("kiln writes screenshots as .png; name the file FILE.png".into()),
    }
}

/// `kiln render -o`: a .png or a .pfm, else an error naming both (clap's value parser).
pub fn image_path(s: &str) -> Result<PathBuf, String> {
    let p = PathBuf::from(s);
    match extension(&p).as_str() {
        "png" | "pfm" => Ok(p),
        _ => Err(format!("kiln render writes {IMAGE_EXTENSIONS}; name the file FILE.png or FILE.pfm")),
    }
}

/// `kiln bake -o`: a .glb, or a .gltf (written with its buffer beside it), or with `--shard`
/// a .part (the shard file), else an error naming them (clap's value parser; `kiln bake`
/// checks that a .part goes with `--shard` and the others without).
pub fn gltf_path(s: &str) -> Result<PathBuf, String> {
    let p = PathBuf::from(s);
    match extension(&p).as_str() {
        "glb" | "gltf" | "part" => Ok(p),
        _ => Err("kiln bake writes .glb (one file) or .gltf (JSON with its buffer in a .bin beside it), \
                  or with --shard a .part; name the file FILE.glb, FILE.gltf or FILE.part"
            .into()),
    }
}

/// Is this a shard file's name (`kiln bake --shard I/N -o FILE.part`)?
pub fn is_part(p: &Path) -> bool {
    extension(p) == "part"
}

/// Writes a binary glTF (`glb`, as the baker makes it) to `path`: as it is for a .glb, or
/// for a .gltf as the JSON with its binary chunk in `STEM.bin` beside it (the buffer's
/// `uri`). Each file is written to a temporary file and renamed, the .bin first, so the
/// .gltf never names a buffer that is not there.
pub fn write_gltf(path: &Path, glb: &[u8]) -> anyhow::Result<()> {
    if extension(path) != "gltf" {
        return write_atomically(path, glb);
    }
    let (mut json, bin) = split_glb(glb).with_context(|| format!("{}: the baked file is not a binary glTF", path.display()))?;
    if let Some(bin) = bin {
        let stem = path.file_stem().with_context(|| format!("{}: not a file path", path.display()))?;
        let bin_name = format!("{}.bin", stem.to_string_lossy());
        let buffer = json
            .get_mut("buffers")
            .and_then(|b| b.get_mut(0))
            .and_then(|b| b.as_object_mut())
            .with_context(|| format!("{}: the baked file has a binary chunk but no buffer", path.display()))?;
        // glTF URIs are percent-encoded: a name with spaces or '%' must be escaped.
        let uri: String = bin_name
            .bytes()
            .map(|b| match b {
                b'A'..=b'Z' | b'a'..=b'z' | b'0'..=b'9' | b'-' | b'_' | b'.' | b'~' => (b as char).to_string(),
                _ => format!("%{b:02X}"),
            })
            .collect();
        buffer.insert("uri".into(), serde_json::Value::String(uri));
        // The GLB chunk is padded to four bytes; a .bin holds the buffer's bytes exactly.
        let length = buffer.get("byteLength").and_then(|l| l.as_u64()).map_or(bin.len(), |l| (l as usize).min(bin.len()));
        write_atomically(&path.with_file_name(&bin_name), &bin[..length])?;
    }
    let text = serde_json::to_vec(&json).with_context(|| format!("{}: cannot encode the JSON", path.display()))?;
    write_atomically(path, &text)
}

/// A GLB's JSON and its binary chunk (glTF 2.0, section 4.4).
fn split_glb(glb: &[u8]) -> anyhow::Result<(serde_json::Value, Option<&[u8]>)> {
    let word = |at: usize| glb.get(at..at + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
    anyhow::ensure!(glb.starts_with(b"glTF") && word(4) == Some(2), "no GLB 2 header");
    let chunk = |at: usize| -> Option<(usize, &[u8])> {
        let (len, kind) = (word(at)?, word(at + 4)?);
        Some((kind, glb.get(at + 8..at + 8 + len)?))
    };
    let (kind, json) = chunk(12).context("no JSON chunk")?;
    anyhow::ensure!(kind == 0x4E4F_534A, "the first chunk is not JSON");
    let json: serde_json::Value = serde_json::from_slice(json)?;
    let next = 12 + 8 + word(12).unwrap_or(0);
    let bin = chunk(next).filter(|(kind, _)| *kind == 0x004E_4942).map(|(_, b)| b);
    Ok((json, bin))
}
