//! Primitive decoding: attributes, topology conversion to triangle lists, index checks,
//! flat normals where the file has none.

use super::accessor::{read_floats, read_indices};
use crate::{Aabb, Primitive};
use glam::{Vec2, Vec3, Vec4};
use gltf::mesh::{Mode, Semantic};

fn vec3s(f: &[f32]) -> Vec<Vec3> {
    f.chunks_exact(3).map(|c| Vec3::new(c[0], c[1], c[2])).collect()
}

fn attribute(
    p: &gltf::Primitive,
    sem: Semantic,
    buffers: &[Vec<u8>],
    want: &[usize],
    count: usize,
) -> Result<Option<(Vec<f32>, usize)>, String> {
    let Some(acc) = p.get(&sem) else { return Ok(None) };
    let (data, n) = read_floats(&acc, buffers).map_err(|e| format!("{sem:?}: {e}"))?;
    if !want.contains(&n) {
        return Err(format!("{sem:?} has {n} components, expected {want:?}"));
    }
    if data.len() / n != count {
        return Err(format!("{sem:?} has {} elements but POSITION has {count}", data.len() / n));
    }
    if data.iter().any(|v| !v.is_finite()) {
        return Err(format!("{sem:?} holds NaN or infinite values"));
    }
    Ok(Some((data, n)))
}

/// Decodes one primitive. Points and lines return `Ok(None)` with a warning: kiln draws surfaces.
pub(super) fn primitive(p: &gltf::Primitive, buffers: &[Vec<u8>], warnings: &mut Vec<String>) -> Result<Option<Primitive>, String> {
    let mode = p.mode();
    if matches!(mode, Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip) {
        warnings.push(format!("skipping a primitive drawn as {mode:?}: kiln renders triangles only"));
        return Ok(None);
    }
    let pos_acc = p.get(&Semantic::Positions).ok_or("it has no POSITION attribute")?;
    let count = pos_acc.count();
    let (pos, _) = attribute(p, Semantic::Positions, buffers, &[3], count)?.ok_or("it has no POSITION attribute")?;
    if let Some(far) = pos.iter().find(|v| v.is_nan() || v.abs() > super::MAX_COORDINATE) {
        return Err(format!(
            "POSITION holds the coordinate {far:e}, beyond {:e}, the largest kiln accepts (lengths computed from it would overflow)",
            super::MAX_COORDINATE
        ));
    }
    let positions = vec3s(&pos);
    let raw_indices = match p.indices() {
        Some(acc) => read_indices(&acc, buffers)?,
        None => (0..count as u32).collect(),
    };
    if let Some(bad) = raw_indices.iter().find(|&&i| i as usize >= count) {
        return Err(format!("index {bad} is past the vertex count {count}"));
    }
    let mut indices = triangulate(mode, &raw_indices, warnings);
    let before = indices.len() / 3;
    drop_degenerate(&positions, &mut indices);
    if indices.len() / 3 < before {
        // They cover no pixel and no texel; kept, a few hundred bytes of zeros could make the
        // baker chart millions of them.
        warnings.push(format!("dropped {} degenerate (zero-area) triangles of {before}", before - indices.len() / 3));
    }

    let normals = attribute(p, Semantic::Normals, buffers, &[3], count)?.map(|(f, _)| vec3s(&f));
    let tangents = attribute(p, Semantic::Tangents, buffers, &[4], count)?
        .map(|(f, _)| f.chunks_exact(4).map(|c| Vec4::new(c[0], c[1], c[2], c[3])).collect());
    let uv = |set| -> Result<Option<Vec<Vec2>>, String> {
        Ok(attribute(p, Semantic::TexCoords(set), buffers, &[2], count)?
            .map(|(f, _)| f.chunks_exact(2).map(|c| Vec2::new(c[0], c[1])).collect()))
    };
    let colors = attribute(p, Semantic::Colors(0), buffers, &[3, 4], count)?
        .map(|(f, n)| f.chunks_exact(n).map(|c| Vec4::new(c[0], c[1], c[2], if n == 4 { c[3] } else { 1.0 })).collect());
    let influences = super::skin::influences(p, buffers, count, warnings)?;
    let mut prim = Primitive {
        influences,
        targets: super::morph::targets(p, buffers, count)?,
        bounds: Aabb::from_points(&positions),
        positions,
        normals: Vec::new(),
        tangents,
        uv0: uv(0)?,
        uv1: uv(1)?,
        colors,
        indices,
        material: p.material().index(),
    };
    match normals {
        Some(n) => prim.normals = n.into_iter().map(|n| n.normalize_or_zero()).collect(),
        None => make_flat(&mut prim),
    }
    Ok(Some(prim))
}

/// Triangle lists from lists, strips and fans, following the glTF spec's vertex order so that
/// front faces stay counter-clockwise. Degenerate strip/fan triangles are dropped.
pub(crate) fn triangulate(mode: Mode, idx: &[u32], warnings: &mut Vec<String>) -> Vec<u32> {
    let mut out = Vec::with_capacity(idx.len().saturating_sub(2) * 3);
    match mode {
        Mode::TriangleStrip => {
            for i in 0..idx.len().saturating_sub(2) {
                let t = if i % 2 == 0 { [idx[i], idx[i + 1], idx[i + 2]] } else { [idx[i + 1], idx[i], idx[i + 2]] };
                if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                    out.extend_from_slice(&t);
                }
            }
        }
        Mode::TriangleFan => {
            for i in 1..idx.len().saturating_sub(1) {
                let t = [idx[i], idx[i + 1], idx[0]];
                if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                    out.extend_from_slice(&t);
                }
            }
        }
        _ => {
            if !idx.len().is_multiple_of(3) {
                warnings.push(format!("a triangle list has {} indices, not a multiple of 3; the rest is dropped", idx.len()));
            }
            out.extend_from_slice(&idx[..idx.len() / 3 * 3]);
        }
    }
    out
}

/// Removes the triangles with no area: two corners the same vertex, or all three on a line.
fn drop_degenerate(positions: &[Vec3], indices: &mut Vec<u32>) {
    let mut kept = 0;
    for t in 0..indices.len() / 3 {
        let [a, b, c] = [indices[3 * t], indices[3 * t + 1], indices[3 * t + 2]];
        let [pa, pb, pc] = [positions[a as usize], positions[b as usize], positions[c as usize]];
        if a != b && b != c && a != c && (pb - pa).cross(pc - pa) != Vec3::ZERO {
            indices.copy_within(3 * t..3 * t + 3, 3 * kept);
            kept += 1;
        }
    }
    indices.truncate(3 * kept);
}

/// glTF: "When normals are not specified, client implementations MUST calculate flat normals."
/// Every triangle gets its own three vertices so that its normal is its face's.
fn make_flat(p: &mut Primitive) {
    let old = std::mem::take(&mut p.indices);
    p.gather_vertices(&old);
    p.normals = p
        .positions
        .chunks_exact(3)
        .flat_map(|t| {
            let n = (t[1] - t[0]).cross(t[2] - t[0]).normalize_or_zero();
            [n; 3]
        })
        .collect();
    p.indices = (0..p.positions.len() as u32).collect();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_alternate_winding_and_fans_pivot_on_the_first_vertex() {
        let mut w = Vec::new();
        assert_eq!(triangulate(Mode::TriangleStrip, &[0, 1, 2, 3], &mut w), vec![0, 1, 2, 2, 1, 3]);
        assert_eq!(triangulate(Mode::TriangleFan, &[0, 1, 2, 3], &mut w), vec![1, 2, 0, 2, 3, 0]);
        assert_eq!(triangulate(Mode::Triangles, &[0, 1, 2, 3], &mut w), vec![0, 1, 2]);
        assert_eq!(w.len(), 1);
    }
}
