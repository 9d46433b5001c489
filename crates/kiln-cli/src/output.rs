//! Writing results without ever leaving a half-written file: write beside the target, then rename.

use anyhow::Context;
use std::path::Path;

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
