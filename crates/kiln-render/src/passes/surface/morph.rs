//! Morphed draws' GL side: the base streams the CPU rebuilt with the weights the GPU does not
//! apply (kept per instance, rebuilt only when those weights change), and the chosen targets'
//! displacements bound where the program reads them.

use crate::attributes::{self, MorphLayout};
use crate::front::{Draw, MorphSplit};
use crate::gpu_scene::{Batch, GpuPrimitive, GpuScene};
use kiln_gl::{glow, Buffer, Gl};
use kiln_scene::Scene;
use std::collections::HashMap;

/// A batch's rebuilt base streams: (location, buffer, components).
pub type Streams = Vec<(u32, Buffer, i32)>;

/// One instance's rebuilt base streams, per batch, and the CPU weights they hold.
struct Rebuilt {
    cpu: Vec<f32>,
    batches: Vec<Streams>,
}

/// The rebuilt base streams of the scene last drawn, per (node, mesh, primitive).
#[derive(Default)]
pub struct MorphStreams {
    scene: u64,
    rebuilt: HashMap<(usize, usize, usize), Rebuilt>,
}

/// How one draw is morphed in this frame.
pub struct MorphDraw<'m> {
    /// The GPU's targets and weights.
    pub split: MorphSplit,
    /// The layout its program reads.
    pub layout: MorphLayout,
    /// Base streams to bind over the batch's own, per batch (where the CPU moved any).
    pub streams: Option<&'m [Streams]>,
}

impl MorphStreams {
    /// How draw `d` is morphed, its base streams rebuilt first where the CPU's weights changed;
    /// `None` for a draw that is not morphed.
    pub fn prepare(&mut self, gl: &Gl, gpu: &GpuScene, scene: &Scene, d: &Draw) -> Option<MorphDraw<'_>> {
        if d.weights.is_empty() {
            return None;
        }
        if self.scene != gpu.id {
            self.scene = gpu.id;
            self.rebuilt.clear();
        }
        let prim = &gpu.meshes[d.mesh][d.primitive];
        let split = MorphSplit::new(&d.weights, prim.morph.targets as usize);
        let layout = prim.morph;
        if !split.cpu_moves() {
            return Some(MorphDraw { split, layout, streams: None });
        }
        let key = (d.node, d.mesh, d.primitive);
        let stale = self.rebuilt.get(&key).is_none_or(|r| r.cpu != split.cpu);
        if stale {
            let source = &scene.meshes[d.mesh].primitives[d.primitive];
            // With no target on the GPU the CPU's sum is the whole morph, renormalised here;
            // otherwise the shader completes the sum and renormalises it.
            let moved = source.morphed_sum(&split.cpu, layout.targets == 0);
            let batches = prim.batches.iter().map(|b| rebuilt_streams(gl, prim, b, &moved)).collect();
            self.rebuilt.insert(key, Rebuilt { cpu: split.cpu.clone(), batches });
        }
        let streams = self.rebuilt.get(&key).map(|r| r.batches.as_slice());
        Some(MorphDraw { split, layout, streams })
    }
}

/// A batch's position, normal and (where drawn) tangent streams from morphed vertices.
fn rebuilt_streams(gl: &Gl, prim: &GpuPrimitive, b: &Batch, moved: &kiln_scene::Morphed) -> Streams {
    let stream = |loc: u32, flat: Vec<f32>, n: i32| {
        // SAFETY: f32 has no padding or invalid bit patterns; alignment only decreases.
        let bytes = unsafe { std::slice::from_raw_parts(flat.as_ptr().cast::<u8>(), std::mem::size_of_val(flat.as_slice())) };
        Buffer::new(gl, glow::ARRAY_BUFFER, bytes, glow::STREAM_DRAW).ok().map(|buf| (loc, buf, n))
    };
    let v = &b.vertices;
    let mut out = Vec::new();
    out.extend(stream(attributes::POSITION, v.iter().flat_map(|&i| moved.positions[i as usize].to_array()).collect(), 3));
    out.extend(stream(attributes::NORMAL, v.iter().flat_map(|&i| moved.normals[i as usize].to_array()).collect(), 3));
    if let (true, Some(t)) = (prim.tangents, &moved.tangents) {
        out.extend(stream(attributes::TANGENT, v.iter().flat_map(|&i| t[i as usize].to_array()).collect(), 4));
    }
    out
}

/// Binds a batch's morph displacements for the GPU's targets (a target without a normal or
/// tangent displacement reads 0) and returns the locations it enabled.
///
/// # Safety
/// `gl` is the current context and owns the batch's buffers.
pub unsafe fn bind_targets(gl: &Gl, batch: &Batch, m: &MorphDraw) -> Vec<u32> {
    use glow::HasContext;
    let mut enabled = Vec::new();
    for (k, &(target, _)) in m.split.gpu.iter().enumerate().take(m.layout.targets as usize) {
        let t = &batch.targets[target];
        let (p, n, tan) = m.layout.locations(k as u32);
        for (loc, buffer) in [(Some(p), Some(&t.position)), (n, t.normal.as_ref()), (tan, t.tangent.as_ref())] {
            let Some(loc) = loc else { continue };
            // SAFETY: as the caller promises; each buffer holds three floats per vertex.
            unsafe {
                match buffer {
                    Some(b) => {
                        b.bind();
                        gl.enable_vertex_attrib_array(loc);
                        gl.vertex_attrib_pointer_f32(loc, 3, glow::FLOAT, false, 0, 0);
                        enabled.push(loc);
                    }
                    None => {
                        gl.disable_vertex_attrib_array(loc);
                        gl.vertex_attrib_3_f32(loc, 0.0, 0.0, 0.0);
                    }
                }
            }
        }
    }
    enabled
}
