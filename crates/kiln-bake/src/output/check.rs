//! What the writer checks before it writes anything: the bake output must be consistent,
//! every rewritten primitive a finite triangle list.

use super::format::BakeOutput;
use crate::error::BakeError;
use glam::Vec4;
use kiln_scene::Primitive;

/// Largest page or world map side, as the importer accepts.
const MAX_SIDE: u32 = 16384;

/// Checks that `out` is consistent before anything is written.
pub(super) fn check_output(out: &BakeOutput) -> Result<(), BakeError> {
    inconsistency(out).map_err(BakeError::Inconsistent)
}

/// The first way `out` contradicts itself, in words.
fn inconsistency(out: &BakeOutput) -> Result<(), String> {
    if let Some(sky) = out.sky {
        if ![sky.horizon, sky.zenith].iter().all(|c| c.is_finite() && c.min_element() >= 0.0) {
            return Err(format!("the sky's radiance must be finite and non-negative, not {sky:?}"));
        }
    }
    let side_ok = |w: u32, h: u32| (1..=MAX_SIDE).contains(&w) && (1..=MAX_SIDE).contains(&h);
    for (p, &(w, h)) in out.page_sizes.iter().enumerate() {
        if !side_ok(w, h) {
            return Err(format!("lightmap page {p} is {w}x{h} texels; sides must be 1 to {MAX_SIDE}"));
        }
    }
    let mut kinds = Vec::new();
    for (l, (kind, pages)) in out.layers.iter().enumerate() {
        if kinds.contains(&kind) {
            return Err(format!("lightmap layer {l} repeats the kind {kind:?}"));
        }
        kinds.push(kind);
        if pages.len() != out.page_sizes.len() {
            return Err(format!("lightmap layer {l} has {} pages, not {}", pages.len(), out.page_sizes.len()));
        }
        for (p, (texels, &(w, h))) in pages.iter().zip(&out.page_sizes).enumerate() {
            if texels.len() != (w * h) as usize {
                return Err(format!("lightmap layer {l} page {p} holds {} texels, not {w}x{h}", texels.len()));
            }
        }
    }
    if let Some(direction) = &out.direction {
        if !kinds.contains(&&kiln_scene::LayerKind::Baked) {
            return Err("direction pages need a baked layer to go with".to_string());
        }
        one_per_page(direction, &out.page_sizes, "direction")?;
    }
    if let Some(soft) = &out.soft_direction {
        if out.direction.is_none() {
            return Err("soft direction pages need direction pages to go with".to_string());
        }
        one_per_page(soft, &out.page_sizes, "soft direction")?;
    }
    for inst in &out.instances {
        if inst.page >= out.page_sizes.len() {
            return Err(format!("lightmapped node {} is on page {}, which does not exist", inst.node, inst.page));
        }
        if !inst.scale_offset.is_finite() {
            return Err(format!("lightmapped node {} has a scale/offset that is not finite", inst.node));
        }
    }
    for (i, m) in out.world_maps.iter().enumerate() {
        if !side_ok(m.width, m.height) {
            return Err(format!("world map {i} is {}x{} texels; sides must be 1 to {MAX_SIDE}", m.width, m.height));
        }
        if m.texels.len() != (m.width * m.height) as usize {
            return Err(format!("world map {i} holds {} texels, not {}x{}", m.texels.len(), m.width, m.height));
        }
        if !m.projection.is_finite() || !m.height_above_floor.is_finite() {
            return Err(format!("world map {i} has a projection or height that is not finite"));
        }
    }
    Ok(())
}

/// The rewritten primitive must be a consistent, finite triangle list.
pub(super) fn check_primitive(p: &Primitive) -> Result<(), String> {
    let n = p.positions.len();
    if n == 0 {
        return Err("it has no vertices".into());
    }
    if p.normals.len() != n {
        return Err(format!("{} normals for {n} vertices", p.normals.len()));
    }
    let lens = [
        ("tangents", p.tangents.as_ref().map(Vec::len)),
        ("TEXCOORD_0", p.uv0.as_ref().map(Vec::len)),
        ("TEXCOORD_1", p.uv1.as_ref().map(Vec::len)),
        ("colours", p.colors.as_ref().map(Vec::len)),
        ("influences", p.influences.as_ref().map(|i| i.joints.len().min(i.weights.len()) / kiln_scene::MAX_INFLUENCES)),
    ];
    for (what, len) in lens {
        if let Some(len) = len.filter(|&l| l != n) {
            return Err(format!("{len} {what} for {n} vertices"));
        }
    }
    if p.uv1.is_none() {
        return Err("it has no TEXCOORD_1".into());
    }
    let finite = p.positions.iter().all(|v| v.is_finite())
        && p.normals.iter().all(|v| v.is_finite())
        && p.tangents.iter().flatten().all(|v| v.is_finite())
        && p.uv0.iter().chain(&p.uv1).flatten().all(|v| v.is_finite())
        && p.colors.iter().flatten().all(|v: &Vec4| v.is_finite());
    if !finite {
        return Err("it holds NaN or infinite values".into());
    }
    if !p.indices.len().is_multiple_of(3) {
        return Err(format!("{} indices is not a whole number of triangles", p.indices.len()));
    }
    if let Some(bad) = p.indices.iter().find(|&&i| i as usize >= n) {
        return Err(format!("index {bad} is past the vertex count {n}"));
    }
    Ok(())
}

/// `pages` ("direction" or "soft direction" pages): one per page, each its page's size.
fn one_per_page(pages: &[Vec<[f32; 3]>], sizes: &[(u32, u32)], what: &str) -> Result<(), String> {
    if pages.len() != sizes.len() {
        return Err(format!("the {what} pages are {}, not one per page ({})", pages.len(), sizes.len()));
    }
    for (p, (texels, &(w, h))) in pages.iter().zip(sizes).enumerate() {
        if texels.len() != (w * h) as usize {
            return Err(format!("{what} page {p} holds {} texels, not {w}x{h}", texels.len()));
        }
    }
    Ok(())
}
