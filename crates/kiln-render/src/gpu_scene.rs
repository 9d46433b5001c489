//! A scene's meshes and textures on the GPU.
//!
//! Index buffers follow the GPU: u32 where OES_element_index_uint exists, otherwise each
//! primitive with more than 65,536 vertices is split into batches whose vertices are
//! re-indexed to fit u16. Textures follow the GLES2 NPOT rules (see `kiln_gl::upload_plan`).

use crate::passes::attributes;
use glam::Vec4;
use kiln_gl::{glow, upload_plan, Buffer, Capabilities, Gl, MinFilter, SamplerState, Texture2D, WrapMode};
use kiln_scene::{Aabb, Filter, Primitive, Scene, Wrap};

pub struct GpuScene {
    /// Per mesh, per primitive (same indices as the scene).
    pub meshes: Vec<Vec<GpuPrimitive>>,
    pub textures: Vec<Texture2D>,
    /// 1x1 white, bound where a material has no texture so one shader serves both.
    pub white: Texture2D,
}

pub struct GpuPrimitive {
    pub batches: Vec<Batch>,
    pub material: Option<usize>,
    pub bounds: Aabb,
}

pub struct Batch {
    /// (attribute location, buffer, components); attributes a primitive lacks are absent.
    pub attributes: Vec<(u32, Buffer, i32)>,
    pub indices: Buffer,
    pub index_type: u32,
    pub index_count: i32,
}

fn f32_bytes(v: &[f32]) -> &[u8] {
    // SAFETY: f32 has no padding or invalid bit patterns; alignment only decreases.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast(), std::mem::size_of_val(v)) }
}

/// Splits a triangle list into batches of at most `max_vertices` distinct vertices each,
/// returning for each batch the original vertex indices it uses and its local triangle list.
pub fn split_for_u16(indices: &[u32], vertex_count: usize, max_vertices: usize) -> Vec<(Vec<u32>, Vec<u16>)> {
    let mut batches = Vec::new();
    let mut remap = vec![u32::MAX; vertex_count];
    let mut used: Vec<u32> = Vec::new();
    let mut local: Vec<u16> = Vec::new();
    for tri in indices.chunks_exact(3) {
        let new = tri.iter().filter(|&&v| remap[v as usize] == u32::MAX).count();
        if used.len() + new > max_vertices {
            for &v in &used {
                remap[v as usize] = u32::MAX;
            }
            batches.push((std::mem::take(&mut used), std::mem::take(&mut local)));
        }
        for &v in tri {
            if remap[v as usize] == u32::MAX {
                remap[v as usize] = used.len() as u32;
                used.push(v);
            }
            local.push(remap[v as usize] as u16);
        }
    }
    if !local.is_empty() {
        batches.push((used, local));
    }
    batches
}

fn sampler_state(s: &kiln_scene::Sampler) -> SamplerState {
    let wrap = |w| match w {
        Wrap::Repeat => WrapMode::Repeat,
        Wrap::MirroredRepeat => WrapMode::MirroredRepeat,
        Wrap::ClampToEdge => WrapMode::ClampToEdge,
    };
    let min = match s.mipmap {
        None => if s.min == Filter::Linear { MinFilter::Linear } else { MinFilter::Nearest },
        Some(between) => MinFilter::Mipmap { linear: s.min == Filter::Linear, between_levels_linear: between == Filter::Linear },
    };
    SamplerState { mag_linear: s.mag == Filter::Linear, min, wrap_s: wrap(s.wrap_s), wrap_t: wrap(s.wrap_t) }
}

impl GpuScene {
    pub fn upload(gl: &Gl, caps: &Capabilities, scene: &Scene) -> Result<Self, String> {
        let textures = scene
            .textures
            .iter()
            .map(|t| {
                let img = &scene.images[t.image];
                let plan = upload_plan(img.width, img.height, sampler_state(&t.sampler), caps);
                match plan.resize_to {
                    None => Texture2D::new_rgba8(gl, img.width, img.height, Some(&img.rgba8), plan.sampler, plan.mipmaps),
                    Some((w, h)) => {
                        let src = image::RgbaImage::from_raw(img.width, img.height, img.rgba8.clone())
                            .ok_or_else(|| format!("{}: pixel data does not match its size", img.name))?;
                        let resized = image::imageops::resize(&src, w, h, image::imageops::FilterType::Triangle);
                        Texture2D::new_rgba8(gl, w, h, Some(resized.as_raw()), plan.sampler, plan.mipmaps)
                    }
                }
            })
            .collect::<Result<Vec<_>, _>>()?;
        let white = Texture2D::new_rgba8(gl, 1, 1, Some(&[255; 4]), SamplerState::CLAMPED_LINEAR, false)?;
        let meshes = scene
            .meshes
            .iter()
            .map(|m| m.primitives.iter().map(|p| upload_primitive(gl, caps, p)).collect::<Result<Vec<_>, _>>())
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self { meshes, textures, white })
    }
}

fn upload_primitive(gl: &Gl, caps: &Capabilities, p: &Primitive) -> Result<GpuPrimitive, String> {
    let whole: Vec<u32> = (0..p.positions.len() as u32).collect();
    // (vertex subset, index bytes, index type, count) per batch.
    let plans: Vec<(Vec<u32>, Vec<u8>, u32, usize)> = if p.positions.len() <= 1 << 16 {
        let idx: Vec<u16> = p.indices.iter().map(|&i| i as u16).collect();
        vec![(whole, idx.iter().flat_map(|i| i.to_le_bytes()).collect(), glow::UNSIGNED_SHORT, idx.len())]
    } else if caps.element_index_uint() {
        vec![(whole, p.indices.iter().flat_map(|i| i.to_le_bytes()).collect(), glow::UNSIGNED_INT, p.indices.len())]
    } else {
        split_for_u16(&p.indices, p.positions.len(), 1 << 16)
            .into_iter()
            .map(|(verts, idx)| (verts, idx.iter().flat_map(|i| i.to_le_bytes()).collect(), glow::UNSIGNED_SHORT, idx.len()))
            .collect()
    };
    let mut batches = Vec::new();
    for (verts, index_bytes, index_type, count) in plans {
        let gather = |src: &[f32], n: usize| -> Vec<f32> {
            verts.iter().flat_map(|&v| src[v as usize * n..v as usize * n + n].iter().copied()).collect()
        };
        let flat3 = |v: &[glam::Vec3]| v.iter().flat_map(|x| x.to_array()).collect::<Vec<f32>>();
        let flat2 = |v: &[glam::Vec2]| v.iter().flat_map(|x| x.to_array()).collect::<Vec<f32>>();
        let flat4 = |v: &[Vec4]| v.iter().flat_map(|x| x.to_array()).collect::<Vec<f32>>();
        let mut streams: Vec<(u32, Vec<f32>, i32)> = vec![
            (attributes::POSITION, gather(&flat3(&p.positions), 3), 3),
            (attributes::NORMAL, gather(&flat3(&p.normals), 3), 3),
        ];
        if let Some(uv) = &p.uv0 {
            streams.push((attributes::UV0, gather(&flat2(uv), 2), 2));
        }
        if let Some(uv) = &p.uv1 {
            streams.push((attributes::UV1, gather(&flat2(uv), 2), 2));
        }
        if let Some(c) = &p.colors {
            streams.push((attributes::COLOR, gather(&flat4(c), 4), 4));
        }
        let attributes = streams
            .into_iter()
            .map(|(loc, data, n)| Ok((loc, Buffer::new(gl, glow::ARRAY_BUFFER, f32_bytes(&data), glow::STATIC_DRAW)?, n)))
            .collect::<Result<Vec<_>, String>>()?;
        let indices = Buffer::new(gl, glow::ELEMENT_ARRAY_BUFFER, &index_bytes, glow::STATIC_DRAW)?;
        batches.push(Batch { attributes, indices, index_type, index_count: count as i32 });
    }
    Ok(GpuPrimitive { batches, material: p.material, bounds: p.bounds })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn u16_split_keeps_every_triangle_and_bounds_each_batch() {
        // A strip of 1000 triangles over 1002 vertices, split into batches of at most 100.
        let idx: Vec<u32> = (0..1000u32).flat_map(|i| [i, i + 1, i + 2]).collect();
        let batches = split_for_u16(&idx, 1002, 100);
        assert!(batches.len() >= 10);
        let mut rebuilt = Vec::new();
        for (verts, local) in &batches {
            assert!(verts.len() <= 100);
            rebuilt.extend(local.iter().map(|&l| verts[l as usize]));
        }
        assert_eq!(rebuilt, idx);
    }
}
