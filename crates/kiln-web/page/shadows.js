// Shadow volumes: casters with kiln-shadow's adjacency, skinned on the CPU, their
// silhouettes per light and frame, counted into the stencil.
// Shadow casters: kiln-shadow's welded positions and adjacency; skinned ones re-skinned on
// the CPU each frame (kiln_anim::skin_primitive, then CasterMesh::set_positions).
function caster(gl, c) {
  const bind = floats(c.positions), count = bind.length / 3;
  const k = {
    count, bind, positions: new Float32Array(bind), remap: uints(c.remap), triangles: uints(c.triangles),
    closed: c.closed, edges: uints(c.edges), openEdges: uints(c.openEdges), openUses: uints(c.openUses),
    influences: c.influences && { joints: uints(c.influences.joints), weights: floats(c.influences.weights), n: c.influences.perVertex },
    planes: null, vertices: gl.createBuffer(), indices: gl.createBuffer(),
  };
  upload(gl, k);
  return k;
}
function upload(gl, k) {
  const v = new Float32Array(k.count * 8);
  for (let i = 0; i < k.count; i++) {
    for (let c = 0; c < 3; c++) { v[i * 4 + c] = k.positions[i * 3 + c]; v[(k.count + i) * 4 + c] = k.positions[i * 3 + c]; }
    v[i * 4 + 3] = 1;
  }
  gl.bindBuffer(gl.ARRAY_BUFFER, k.vertices);
  gl.bufferData(gl.ARRAY_BUFFER, v, gl.DYNAMIC_DRAW);
  const p = k.positions, t = k.triangles;
  k.planes = new Float32Array(t.length / 3 * 4);
  for (let i = 0; i < t.length / 3; i++) {
    const a = [p[t[i * 3] * 3], p[t[i * 3] * 3 + 1], p[t[i * 3] * 3 + 2]];
    const b = [p[t[i * 3 + 1] * 3], p[t[i * 3 + 1] * 3 + 1], p[t[i * 3 + 1] * 3 + 2]];
    const c = [p[t[i * 3 + 2] * 3], p[t[i * 3 + 2] * 3 + 1], p[t[i * 3 + 2] * 3 + 2]];
    const n = cross(sub(b, a), sub(c, a));
    k.planes.set([n[0], n[1], n[2], -dot(n, a)], i * 4);
  }
}
function skinCaster(gl, k, joints) {
  const { joints: js, weights: ws, n } = k.influences;
  for (let v = 0; v < k.remap.length; v++) {
    const w = k.remap[v], p = [k.bind[w * 3], k.bind[w * 3 + 1], k.bind[w * 3 + 2], 1], out = [0, 0, 0];
    for (let i = v * n; i < v * n + n; i++) {
      if (ws[i] > 0) { const q = apply4(joints[js[i]], p); for (let c = 0; c < 3; c++) out[c] += ws[i] * q[c]; }
    }
    k.positions.set(out, w * 3);
  }
  upload(gl, k);
}
// CasterMesh::volume_indices: silhouette sides and, for z-fail, the caps, for a light in
// mesh space (xyz and w = 1, or the direction towards it and w = 0).
function volumeIndices(k, light, mirrored, caps) {
  const n = k.count, out = [], P = k.planes, T = k.triangles, sign = mirrored ? -1 : 1, directional = light[3] === 0;
  const facing = (t) => sign * (P[t * 4] * light[0] + P[t * 4 + 1] * light[1] + P[t * 4 + 2] * light[2] + P[t * 4 + 3] * light[3]) > 0;
  let quads = 0;
  const side = (a, b) => { out.push(a, a + n, b + n, a, b + n, b); quads++; };
  const cap = (t, turned) => {
    const a = T[t * 3], b = turned ? T[t * 3 + 2] : T[t * 3 + 1], c = turned ? T[t * 3 + 1] : T[t * 3 + 2];
    out.push(a, b, c);
    if (!directional) out.push(a + n, c + n, b + n);
  };
  if (k.closed) {
    for (let e = 0; e < k.edges.length; e += 4) {
      const [a, b, t0, t1] = k.edges.subarray(e, e + 4), f0 = facing(t0);
      if (f0 === facing(t1)) continue;
      if (f0 !== mirrored) side(a, b); else side(b, a);
    }
    if (caps) for (let t = 0; t < T.length / 3; t++) if (facing(t)) cap(t, mirrored);
  } else {
    for (let e = 0; e < k.openEdges.length; e += 4) {
      const [a, b, start, end] = k.openEdges.subarray(e, e + 4);
      let net = 0;
      for (let u = start; u < end; u++) {
        const dir = k.openUses[u * 2 + 1] ? 1 : -1;
        net += facing(k.openUses[u * 2]) ? dir : -dir;
      }
      const forward = (net > 0) !== mirrored;
      for (let i = 0; i < Math.abs(net); i++) if (forward) side(a, b); else side(b, a);
    }
    if (caps) for (let t = 0; t < T.length / 3; t++) cap(t, facing(t) === mirrored);
  }
  return { indices: out, sides: quads * 6 };
}
// kiln_shadow::eye_may_be_in_shadow: could the eye sphere lie in the caster sphere's shadow?
function eyeMayBeInShadow(light, caster, eye) {
  const r = caster.radius + eye.radius;
  if (light[3] === 0) {
    const away = unit(light.slice(0, 3)).map((x) => -x), rel = sub(eye.center, caster.center), along = dot(rel, away);
    return along > -r && len(sub(rel, away.map((x) => x * along))) <= r;
  }
  const l = light.slice(0, 3), toCaster = sub(caster.center, l), dist = len(toCaster);
  if (dist <= r) return true;
  const toEye = sub(eye.center, l), eyeDist = len(toEye);
  if (eyeDist + eye.radius < dist - caster.radius) return false;
  const cone = Math.asin(Math.max(-1, Math.min(1, caster.radius / dist)));
  const widen = eyeDist > eye.radius ? Math.asin(Math.max(-1, Math.min(1, eye.radius / eyeDist))) : Math.PI;
  const cos = dot(unit(toCaster), toEye.map((x) => x / Math.max(eyeDist, 1e-12)));
  return Math.acos(Math.max(-1, Math.min(1, cos))) <= cone + widen;
}
const reaches = (light, s) => light.world[3] === 0 || light.reach < 0 || len(sub(s.center, light.world)) <= light.reach + s.radius;

// One light's volumes from its casters into the stencil (ShadowVolumePass::count).
function drawVolumes(gl, s, f, step) {
  const light = D.lights[step.light], { p, u } = s.programs[D.volumeProgram];
  if (step.clear) { gl.disable(gl.SCISSOR_TEST); gl.stencilMask(0xff); gl.clearStencil(0); gl.clear(gl.STENCIL_BUFFER_BIT); }
  gl.useProgram(p);
  gl.uniformMatrix4fv(u('u_viewProjection'), false, f.viewProj);
  gl.uniform4fv(u('u_light'), light.world);
  gl.uniform4fv(u('u_color'), [0, 0, 0, 0]);
  // FrameCtx::volume_extent: volumes end past the light's reach or the farthest surface (or
  // the eye), whichever is nearer; a directional light's go to infinity (0).
  let extent = Infinity;
  if (light.world[3] !== 0) {
    const far = f.draws.reduce((m, at) => Math.max(m, len(sub(at.sphere.center, light.world)) + at.sphere.radius),
      len(sub(f.eyeSphere.center, light.world)) + f.eyeSphere.radius);
    extent = light.reach < 0 ? far : Math.min(far, light.reach);
  }
  gl.uniform1f(u('u_reach'), Number.isFinite(extent) ? extent * D.volumes.extrusionMargin : 0);
  for (let i = 1; i < 8; i++) gl.disableVertexAttribArray(i);
  D.draws.forEach((d, i) => {
    const at = f.draws[i], k = s.casters[d.caster];
    if (!k || (step.dynamicOnly && !d.dynamic) || !reaches(light, at.sphere)) return;
    if (k.influences && at.joints && k.posed !== f.number) { skinCaster(gl, k, at.joints); k.posed = f.number; }
    const zfail = D.forceZfail || eyeMayBeInShadow(light.world, at.sphere, f.eyeSphere);
    const { indices, sides } = volumeIndices(k, apply4(invert(at.model), light.world), !at.frontCCW, zfail);
    if (!indices.length) return;
    const wide = k.count * 2 > 65536;
    gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, k.indices);
    gl.bufferData(gl.ELEMENT_ARRAY_BUFFER, wide ? new Uint32Array(indices) : new Uint16Array(indices), gl.STREAM_DRAW);
    gl.uniformMatrix4fv(u('u_model'), false, at.model);
    gl.bindBuffer(gl.ARRAY_BUFFER, k.vertices);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 4, gl.FLOAT, false, 0, 0);
    const counting = zfail ? D.volumes.zfail : D.volumes.zpass, type = wide ? gl.UNSIGNED_INT : gl.UNSIGNED_SHORT;
    if (sides > 0) { applyState(gl, counting.sides, false, true); gl.drawElements(gl.TRIANGLES, sides, type, 0); }
    if (indices.length > sides) { applyState(gl, counting.caps, false, true); gl.drawElements(gl.TRIANGLES, indices.length - sides, type, sides * (wide ? 4 : 2)); }
  });
}

