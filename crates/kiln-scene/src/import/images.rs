//! Image decoding (PNG, JPEG, WebP; buffer views, data: URIs and files) and sampler translation.

use crate::{Filter, Image, Sampler, Texture, Wrap};

/// Images above this many pixels a side are refused: no GLES2 GPU samples them, and the
/// decoder should not allocate for a forged header.
const MAX_IMAGE_SIDE: u32 = 16384;
/// ... and so are images of more pixels than an 8192 x 8192 one: a PNG of a few hundred
/// kilobytes can inflate to 16384 x 16384 (1 GiB of RGBA), which kiln would then upload and a
/// bake embed.
pub const MAX_IMAGE_PIXELS: u64 = 8192 * 8192;

pub(super) fn decode(img: &gltf::Image, buffers: &[Vec<u8>], access: &super::files::Access) -> Result<Image, String> {
    let name = img.name().map(String::from).unwrap_or_else(|| format!("image {}", img.index()));
    let bytes: std::borrow::Cow<[u8]> = match img.source() {
        gltf::image::Source::View { view, .. } => {
            let buf = &buffers[view.buffer().index()];
            let end = view.offset().checked_add(view.length()).filter(|&e| e <= buf.len());
            match end {
                Some(end) => std::borrow::Cow::Borrowed(&buf[view.offset()..end]),
                None => return Err(format!("{name}: its bufferView runs past the end of the buffer")),
            }
        }
        gltf::image::Source::Uri { uri, .. } => {
            std::borrow::Cow::Owned(access.read_uri(uri).map_err(|e| format!("images[{}].uri {e}", img.index()))?)
        }
    };
    let reader = || image::ImageReader::new(std::io::Cursor::new(&bytes[..])).with_guessed_format().map_err(|e| format!("{name}: {e}"));
    if reader()?.format().is_some() {
        // The header's size, before anything is allocated for the pixels.
        let (w, h) = reader()?.into_dimensions().map_err(|e| format!("{name}: cannot decode: {e}"))?;
        if w == 0 || h == 0 || w > MAX_IMAGE_SIDE || h > MAX_IMAGE_SIDE || w as u64 * h as u64 > MAX_IMAGE_PIXELS {
            return Err(format!(
                "{name}: {w}x{h} pixels; kiln accepts images of 1 to {MAX_IMAGE_SIDE} pixels a side and at most {MAX_IMAGE_PIXELS} pixels (8192x8192)"
            ));
        }
    }
    let mut reader = reader()?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    limits.max_alloc = Some(1 << 30);
    reader.limits(limits);
    if reader.format().is_none() {
        return Err(format!("{name}: not a PNG, JPEG or WebP image"));
    }
    let decoded = reader.decode().map_err(|e| format!("{name}: cannot decode: {e}"))?;
    let rgba = decoded.into_rgba8();
    Ok(Image { name, width: rgba.width(), height: rgba.height(), rgba8: rgba.into_raw() })
}

fn wrap(w: gltf::texture::WrappingMode) -> Wrap {
    match w {
        gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
    }
}

pub(super) fn texture(t: gltf::Texture) -> Texture {
    use gltf::texture::{MagFilter, MinFilter};
    let s = t.sampler();
    let default = Sampler::default();
    let mag = match s.mag_filter() {
        Some(MagFilter::Nearest) => Filter::Nearest,
        Some(MagFilter::Linear) => Filter::Linear,
        None => default.mag,
    };
    let (min, mipmap) = match s.min_filter() {
        None => (default.min, default.mipmap),
        Some(MinFilter::Nearest) => (Filter::Nearest, None),
        Some(MinFilter::Linear) => (Filter::Linear, None),
        Some(MinFilter::NearestMipmapNearest) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(MinFilter::LinearMipmapNearest) => (Filter::Linear, Some(Filter::Nearest)),
        Some(MinFilter::NearestMipmapLinear) => (Filter::Nearest, Some(Filter::Linear)),
        Some(MinFilter::LinearMipmapLinear) => (Filter::Linear, Some(Filter::Linear)),
    };
    Texture { image: t.source().index(), sampler: Sampler { mag, min, mipmap, wrap_s: wrap(s.wrap_s()), wrap_t: wrap(s.wrap_t()) } }
}
