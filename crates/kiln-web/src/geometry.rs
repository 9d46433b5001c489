//! What the page draws and poses: primitives in kiln-render's batches, shadow casters with
//! kiln-shadow's adjacency, the node hierarchy and the clips that play.

use crate::encode::{b64, f32s, u32s};
use kiln_scene::{AnimatedPath, Interpolation, Scene, MAX_INFLUENCES};
use serde_json::{json, Value};

/// WebGL1 guarantees no 32-bit indices: batches of at most 65,536 vertices.
const MAX_BATCH_VERTICES: usize = 1 << 16;

/// A primitive's batches as kiln-render cuts them for the GLES2 minimums (u16 indices, the
/// palette of 128 vertex uniform vectors), with each batch's palette.
pub(crate) fn primitive_json(p: &kiln_scene::Primitive, palette_joints: u16) -> Value {
    let batches: Vec<Value> = kiln_render::primitive_batches(p, MAX_BATCH_VERTICES, palette_joints)
        .iter()
        .map(|b| {
            let attributes: Vec<Value> = b.streams.iter().map(|(loc, data, n)| json!([loc, n, f32s(data.iter().copied())])).collect();
            let indices: Vec<u8> = b.indices.iter().flat_map(|&i| (i as u16).to_le_bytes()).collect();
            let mut batch = json!({"attributes": attributes, "indices": b64(&indices), "count": b.indices.len(), "palette": b.palette});
            if !p.targets.is_empty() {
                batch["morph"] = batch_targets_json(p, &b.vertices);
            }
            batch
        })
        .collect();
    // Joints some vertex uses: a skinned draw's bounds are its bind box through each of them.
    let used: Vec<u16> = match &p.influences {
        Some(inf) => {
            let mut used: Vec<u16> = (0..p.positions.len()).flat_map(|v| inf.vertex(v).map(|(j, _)| j)).collect();
            used.sort_unstable();
            used.dedup();
            used
        }
        None => Vec::new(),
    };
    let target_bounds: Vec<Value> = p.targets.iter().map(|t| json!([t.bounds.min.to_array(), t.bounds.max.to_array()])).collect();
    json!({
        "batches": batches,
        "bounds": [p.bounds.min.to_array(), p.bounds.max.to_array()],
        "targetBounds": target_bounds,
        "usedJoints": used,
    })
}

/// A batch's morphed streams, for the page to sum on the CPU as kiln-render does at the GLES2
/// minimums (no displacement attribute fits past the eight fixed ones there:
/// `attributes::morph_gpu_targets`): per stream some target displaces, its attribute
/// location, whether the sum is renormalised (normals, tangents' xyz) and each target's
/// displacements in the batch's vertex order (`null` where a target has none). Tangents only
/// where the batch draws them.
fn batch_targets_json(p: &kiln_scene::Primitive, vertices: &[u32]) -> Value {
    use kiln_render::attributes::{NORMAL, POSITION, TANGENT};
    let gather = |v: &[glam::Vec3]| f32s(vertices.iter().flat_map(|&i| v[i as usize].to_array()));
    let displaced = |of: fn(&kiln_scene::MorphTarget) -> Option<&[glam::Vec3]>| -> Option<Vec<Value>> {
        p.targets.iter().any(|t| of(t).is_some()).then(|| p.targets.iter().map(|t| json!(of(t).map(gather))).collect())
    };
    let mut streams = vec![json!([POSITION, false, displaced(|t| Some(&t.positions))])];
    if let Some(normals) = displaced(|t| t.normals.as_deref()) {
        streams.push(json!([NORMAL, true, normals]));
    }
    if let Some(tangents) = displaced(|t| t.tangents.as_deref()).filter(|_| kiln_render::tangent_stream(p)) {
        streams.push(json!([TANGENT, true, tangents]));
    }
    Value::Array(streams)
}

/// A shadow caster: kiln-shadow's welded mesh (positions, remap, triangles), which the page's
/// WebAssembly rebuilds into the same `CasterMesh` to extract its volumes each frame, and,
/// when skinned, the influences of the original vertices (the page skins positions on the
/// CPU each frame, as kiln-render does for its casters). Dynamic casters cast from the same
/// shadow proxy as in kiln render (`proxy`), simplified here: meshoptimizer has no
/// WebAssembly build in the page.
/// A morphed caster also carries its original vertices' positions and each target's position
/// displacements: the page morphs, then skins, each frame, as kiln-render poses its casters
/// (`kiln_anim::pose_primitive`).
pub(crate) fn caster_json(p: &kiln_scene::Primitive, skinned: bool, morphed: bool, proxy: bool) -> Value {
    let m = if proxy {
        kiln_shadow::CasterMesh::proxy(&p.positions, &p.indices, kiln_render::SHADOW_PROXY_ERROR)
    } else {
        kiln_shadow::CasterMesh::new(&p.positions, &p.indices)
    };
    let influences = p.influences.as_ref().filter(|_| skinned).map(|inf| {
        json!({
            "joints": u32s(inf.joints.iter().map(|&j| j as u32)),
            "weights": f32s(inf.weights.iter().copied()),
            "perVertex": MAX_INFLUENCES,
        })
    });
    let flat = |v: &[glam::Vec3]| f32s(v.iter().flat_map(|x| x.to_array()));
    let morph =
        morphed.then(|| json!({"base": flat(&p.positions), "targets": p.targets.iter().map(|t| flat(&t.positions)).collect::<Vec<_>>()}));
    json!({
        "positions": f32s(m.positions.iter().flat_map(|p| p.to_array())),
        "remap": u32s(m.remap.iter().copied()),
        "triangles": u32s(m.triangles.iter().flatten().copied()),
        "influences": influences,
        "morph": morph,
    })
}

/// The scene's nodes: parent, local matrix and TRS (animated nodes rebuild the matrix from it).
pub(crate) fn nodes_json(scene: &Scene) -> Value {
    let nodes: Vec<Value> = scene
        .nodes
        .iter()
        .map(|n| {
            let t = &n.trs;
            json!({
                "parent": n.parent,
                "local": n.local.to_cols_array(),
                "trs": [t.translation.to_array(), t.rotation.to_array(), t.scale.to_array()],
            })
        })
        .collect();
    Value::Array(nodes)
}

/// The clips that play, each from its first frame's time.
pub(crate) fn animations_json(scene: &Scene, playing: &[(usize, f32)]) -> Value {
    let clips: Vec<Value> = playing
        .iter()
        .map(|&(anim, time)| {
            let a = &scene.animations[anim];
            let channels: Vec<Value> = a
                .channels
                .iter()
                .map(|c| {
                    // A weight channel's values per key: one per target (three times that for
                    // a cubic spline's tangents and value).
                    let per_key = if c.interpolation == Interpolation::CubicSpline { 3 } else { 1 };
                    let width = c.values.len() / (c.times.len() * per_key).max(1);
                    json!({
                        "node": c.node,
                        "path": match c.path { AnimatedPath::Translation => "t", AnimatedPath::Rotation => "r", AnimatedPath::Scale => "s", AnimatedPath::Weights => "w" },
                        "width": width,
                        "interpolation": match c.interpolation {
                            Interpolation::Step => "STEP",
                            Interpolation::Linear => "LINEAR",
                            Interpolation::CubicSpline => "CUBICSPLINE",
                        },
                        "times": f32s(c.times.iter().copied()),
                        "values": f32s(c.values.iter().copied()),
                    })
                })
                .collect();
            json!({"name": a.name, "start": a.start, "end": a.end, "time": time, "channels": channels})
        })
        .collect();
    Value::Array(clips)
}
