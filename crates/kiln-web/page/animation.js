// The scene as it moves: clips sampled, nodes posed, joints and each draw's placement.
// A channel's value at `t`: a translation, rotation (normalised) or scale, or a weight per
// morph target (`width` of them).
function sample(ch, t) {
  const rotation = ch.path === 'r', times = ch.times, cubic = ch.interpolation === 'CUBICSPLINE';
  const n = ch.path === 'w' ? ch.width : rotation ? 4 : 3;
  const value = (key, part) => Array.from(ch.values.subarray(((key * (cubic ? 3 : 1)) + part) * n, ((key * (cubic ? 3 : 1)) + part + 1) * n));
  const normalise = (v) => { if (rotation) { const l = Math.hypot(...v); return v.map((x) => x / l); } return v; };
  const last = times.length - 1, mid = cubic ? 1 : 0;
  if (t <= times[0] || last === 0) return normalise(value(0, mid));
  if (t >= times[last]) return normalise(value(last, mid));
  let k = 0;
  while (times[k + 1] <= t) k++;
  const dt = times[k + 1] - times[k], s = dt > 0 ? (t - times[k]) / dt : 1;
  if (ch.interpolation === 'STEP') return normalise(value(k, 0));
  if (!cubic) {
    let a = value(k, 0), b = value(k + 1, 0);
    if (!rotation) return a.map((x, i) => x + (b[i] - x) * s);
    // glam's Quat::slerp on the shorter arc, then normalised.
    a = normalise(a); b = normalise(b);
    let d = a.reduce((acc, x, i) => acc + x * b[i], 0);
    if (d < 0) { b = b.map((x) => -x); d = -d; }
    if (d > 1 - 1.1920929e-7) return normalise(a.map((x, i) => x + (b[i] - x) * s));
    const theta = Math.acos(d), sa = Math.sin(theta * (1 - s)), sb = Math.sin(theta * s), st = Math.sin(theta);
    return normalise(a.map((x, i) => (x * sa + b[i] * sb) / st));
  }
  // The Hermite spline with tangents scaled by the key interval (glTF 2.0, Appendix C).
  const s2 = s * s, s3 = s2 * s;
  const v0 = value(k, 1), b0 = value(k, 2), v1 = value(k + 1, 1), a1 = value(k + 1, 0);
  return normalise(v0.map((x, i) => x * (2 * s3 - 3 * s2 + 1) + b0[i] * dt * (s3 - 2 * s2 + s) + v1[i] * (-2 * s3 + 3 * s2) + a1[i] * dt * (s3 - s2)));
}

// The scene's nodes posed at `elapsed` seconds after the first frame (kiln_anim's
// apply_animation for each clip in turn, then the world transforms from the roots).
// A node's `weights` are a weight channel's (null until one plays: the draw's own then).
const nodes = D.nodes.map((n) => ({ parent: n.parent, local: new Float32Array(n.local), trs: n.trs.map((v) => v.slice()), weights: null, world: null, children: [] }));
nodes.forEach((n, i) => { if (n.parent !== null) nodes[n.parent].children.push(i); });
const clips = D.animations.map((a) => ({ ...a, channels: a.channels.map((c) => ({ ...c, times: floats(c.times), values: floats(c.values) })) }));
function pose(elapsed) {
  const animated = new Set();
  for (const clip of clips) {
    let t = clip.time + elapsed;
    if (D.loop && clip.end > clip.start) t = clip.start + (((t - clip.start) % (clip.end - clip.start)) + (clip.end - clip.start)) % (clip.end - clip.start);
    for (const ch of clip.channels) {
      if (ch.path === 'w') { nodes[ch.node].weights = sample(ch, t); continue; }
      nodes[ch.node].trs['trs'.indexOf(ch.path)] = sample(ch, t);
      animated.add(ch.node);
    }
  }
  for (const i of animated) nodes[i].local = fromTrs(nodes[i].trs);
  const stack = D.roots.map((r) => [r, null]);
  while (stack.length) {
    const [i, parent] = stack.pop();
    nodes[i].world = parent ? mul(parent, nodes[i].local) : nodes[i].local;
    for (const c of nodes[i].children) stack.push([c, nodes[i].world]);
  }
}

// Per draw and frame: transforms, joint matrices (kiln_anim::joint_matrices) and the world
// bounds (the bind box through every joint the primitive uses, as kiln-render's), which the
// volume module makes each caster's sphere of.
const skins = D.skins.map((s) => ({ joints: s.joints, inverseBind: floats(s.inverseBind) }));
function boxOf(min, max, m, box) {
  for (let i = 0; i < 8; i++) {
    const p = apply4(m, [i & 1 ? max[0] : min[0], i & 2 ? max[1] : min[1], i & 4 ? max[2] : min[2], 1]);
    for (let k = 0; k < 3; k++) { box[0][k] = Math.min(box[0][k], p[k]); box[1][k] = Math.max(box[1][k], p[k]); }
  }
}
// A morphed draw's weights this frame, or null where it draws its base shape (every weight 0,
// as kiln_anim::is_morphed has it).
function drawWeights(d) {
  const w = d.weights && (nodes[d.node].weights || d.weights);
  return w && w.some((x) => x !== 0) ? w : null;
}
// The mesh-space box of a primitive under `weights` (kiln_scene's morphed_bounds): the base
// box plus each target's displacement box times its weight.
function morphedBounds(prim, weights) {
  const [min, max] = prim.bounds.map((v) => v.slice());
  if (weights) {
    prim.targetBounds.forEach(([lo, hi], t) => {
      const w = weights[t] || 0;
      if (w === 0 || lo[0] > hi[0]) return;
      for (let k = 0; k < 3; k++) { min[k] += Math.min(lo[k] * w, hi[k] * w); max[k] += Math.max(lo[k] * w, hi[k] * w); }
    });
  }
  return [min, max];
}
function placeDraw(d) {
  const model = nodes[d.node].world, prim = D.primitives[d.primitive];
  const { matrix, det } = normalMatrix(model);
  let joints = null;
  const box = [[Infinity, Infinity, Infinity], [-Infinity, -Infinity, -Infinity]];
  const weights = drawWeights(d);
  const [min, max] = morphedBounds(prim, weights);
  if (d.skin !== null) {
    const skin = skins[d.skin], toMesh = invert(model);
    joints = skin.joints.map((j, k) => mul(mul(toMesh, nodes[j].world), skin.inverseBind.subarray(k * 16, k * 16 + 16)));
  }
  if (joints && prim.usedJoints.length) for (const j of prim.usedJoints) boxOf(min, max, mul(model, joints[j]), box);
  else boxOf(min, max, model, box);
  return { model, normal: matrix, frontCCW: det >= 0, joints, weights, box };
}

