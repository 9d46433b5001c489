// Shadow volumes: every decision and silhouette comes from kiln-shadow's own Rust, compiled to
// WebAssembly (crates/kiln-web-wasm, inlined below as WASM_BASE64): which casters a light
// reaches, z-pass or z-fail, where each volume ends, the box its counts are exact in, the
// planes, spreads, silhouette sides and caps. This file only poses casters on the CPU,
// uploads what the module answers and draws it.
let volumeModule = null;
async function loadVolumeModule() {
  const { instance } = await WebAssembly.instantiate(bytes(WASM_BASE64), {});
  volumeModule = instance.exports;
}
// Copies a typed array into the module's memory; the caller frees it.
function toModule(array) {
  const w = volumeModule, ptr = w.kiln_alloc(array.byteLength);
  new Uint8Array(w.memory.buffer, ptr, array.byteLength).set(new Uint8Array(array.buffer, array.byteOffset, array.byteLength));
  return ptr;
}
function withArrays(arrays, f) {
  const ptrs = arrays.map(toModule);
  try { return f(...ptrs); } finally { ptrs.forEach((p, i) => volumeModule.kiln_free(p, arrays[i].byteLength)); }
}

// Shadow casters: kiln-shadow's welded positions, remap and triangles, rebuilt into its
// CasterMesh by the module; skinned ones re-skinned on the CPU each frame
// (kiln_anim::skin_primitive) and posed in the module (CasterMesh::set_positions).
function caster(gl, c) {
  const positions = floats(c.positions), remap = uints(c.remap), triangles = uints(c.triangles);
  const id = withArrays([positions, remap, triangles], (p, r, t) => volumeModule.caster_new(p, positions.length, r, remap.length, t, triangles.length));
  if (id === 0xffffffff) throw new Error('a shadow caster in data.js does not fit together');
  const k = {
    id, count: positions.length / 3, welded: positions, remap,
    influences: c.influences && { joints: uints(c.influences.joints), weights: floats(c.influences.weights), n: c.influences.perVertex },
    morph: c.morph && { base: floats(c.morph.base), targets: c.morph.targets.map(floats) },
    vertices: gl.createBuffer(), indices: gl.createBuffer(),
  };
  upload(gl, k);
  return k;
}
// The module's volume vertex buffer (CasterMesh::volume_vertices) into the caster's buffer.
function upload(gl, k) {
  const w = volumeModule, n = w.caster_vertex_floats(k.id);
  gl.bindBuffer(gl.ARRAY_BUFFER, k.vertices);
  gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(w.memory.buffer, w.caster_vertices(k.id), n), gl.DYNAMIC_DRAW);
}
// A posed caster: morphed (its original vertices plus the weighted displacements), then
// skinned (glTF 3.7.3), as kiln_anim::pose_primitive poses kiln-render's.
function poseCaster(gl, k, joints, weights) {
  let shape = null;
  if (k.morph) {
    shape = k.morph.base.slice();
    if (weights) k.morph.targets.forEach((d, t) => { const w = weights[t] || 0; if (w !== 0) for (let i = 0; i < shape.length; i++) shape[i] += w * d[i]; });
  }
  const at = (v) => (shape ? [shape[v * 3], shape[v * 3 + 1], shape[v * 3 + 2], 1] : [k.welded[k.remap[v] * 3], k.welded[k.remap[v] * 3 + 1], k.welded[k.remap[v] * 3 + 2], 1]);
  let posed = shape;
  if (k.influences && joints) {
    const { joints: js, weights: ws, n } = k.influences;
    posed = new Float32Array(k.remap.length * 3);
    for (let v = 0; v < k.remap.length; v++) {
      const p = at(v);
      for (let i = v * n; i < v * n + n; i++) {
        if (ws[i] > 0) { const q = apply4(joints[js[i]], p); for (let c = 0; c < 3; c++) posed[v * 3 + c] += ws[i] * q[c]; }
      }
    }
  }
  withArrays([posed], (p) => volumeModule.caster_pose(k.id, p, posed.length));
  upload(gl, k);
}

// Once per frame, for every light's volumes: the skinned and morphed casters posed, and the draws as the
// module reads them (kiln_web_wasm::DRAW_FLOATS each, and each draw's caster id).
function volumeDraws(gl, s, f) {
  const draws = new Float32Array(D.draws.length * 23), casters = new Uint32Array(D.draws.length);
  D.draws.forEach((d, i) => {
    const at = f.draws[i], k = d.caster === null ? null : s.casters[d.caster];
    if (k && ((k.influences && at.joints) || k.morph)) poseCaster(gl, k, at.joints, at.weights);
    draws.set(at.model, i * 23);
    draws.set([...at.box[0], ...at.box[1], d.dynamic ? 1 : 0], i * 23 + 16);
    casters[i] = k ? k.id : 0xffffffff;
  });
  return { draws, casters };
}

// One light's volumes from its casters into the stencil (ShadowVolumePass::count), as the
// module's Page::light_volumes decides them for this frame.
function drawVolumes(gl, s, f, step) {
  const light = D.lights[step.light], { p, u } = s.programs[D.volumeProgram];
  if (step.clear) { gl.disable(gl.SCISSOR_TEST); gl.stencilMask(0xff); gl.clearStencil(0); gl.clear(gl.STENCIL_BUFFER_BIT); }
  const { draws, casters } = f.volumeDraws || (f.volumeDraws = volumeDraws(gl, s, f));
  // The frame as the module reads it (kiln_web_wasm::FRAME_FLOATS).
  const frame = new Float32Array([...light.world, light.reach < 0 ? Infinity : light.reach, ...f.eye, f.near, f.halfHeight, f.aspect,
    D.volumes.forceZfail ? 1 : 0, D.volumes.casterExtents ? 1 : 0, step.dynamicOnly ? 1 : 0]);
  const w = volumeModule;
  const count = withArrays([frame, draws, casters], (fp, dp, cp) => w.light_volumes(fp, dp, cp, D.draws.length));
  const answer = new Float32Array(w.memory.buffer, w.answer(), 8 + count * 7);
  gl.useProgram(p);
  gl.uniformMatrix4fv(u('u_viewProjection'), false, f.viewProj);
  gl.uniform4fv(u('u_light'), light.world);
  gl.uniform4fv(u('u_color'), [0, 0, 0, 0]);
  gl.uniform1f(u('u_boxOn'), answer[0]);
  gl.uniform3fv(u('u_boxMin'), answer.subarray(1, 4));
  gl.uniform3fv(u('u_boxMax'), answer.subarray(4, 7));
  gl.uniform1f(u('u_margin'), D.volumes.extrusionMargin);
  for (let i = 1; i < 8; i++) gl.disableVertexAttribArray(i);
  for (let v = 0; v < count; v++) {
    const [draw, zfail, reach, stretch, first, sides, total] = answer.subarray(8 + v * 7, 15 + v * 7);
    const at = f.draws[draw], k = s.casters[D.draws[draw].caster];
    const wide = k.count * 2 > 65536;
    const indices = new Uint32Array(w.memory.buffer, w.answer_indices() + first * 4, total);
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, k.indices);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, wide ? new Uint32Array(indices) : new Uint16Array(indices), gl.STREAM_DRAW);
    gl.uniformMatrix4fv(u('u_model'), false, at.model);
    gl.uniform1f(u('u_reach'), reach);
    gl.uniform1f(u('u_stretch'), stretch);
    gl.bindBuffer(gl.ARRAY_BUFFER, k.vertices);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 4, gl.FLOAT, false, 0, 0);
    const counting = zfail ? D.volumes.zfail : D.volumes.zpass, type = wide ? gl.UNSIGNED_INT : gl.UNSIGNED_SHORT;
    if (sides > 0) { applyState(gl, counting.sides, false, true); gl.drawElements(gl.TRIANGLES, sides, type, 0); }
    if (total > sides) { applyState(gl, counting.caps, false, true); gl.drawElements(gl.TRIANGLES, total - sides, type, sides * (wide ? 4 : 2)); }
  }
}
