// kiln web: draws the baked world in data.js (window.KILN) with WebGL1, the frame kiln render
// draws. An ES module: kiln web writes it into index.html, since browsers run inline modules
// from file:// but load module files only through a server.
// Every decision of that frame was taken by kiln render's own code when the page was
// written: the steps (base pass, shadow volumes, light passes, resolve), each step's GL state,
// each draw's program and prebaked light, the batches and palettes, for every mode the keys
// choose (view, dynamic lighting, shadows). The page walks the current mode's steps.
// What moves it computes each frame: the clips that play (step, linear, slerp, cubic spline),
// the nodes' transforms, joint matrices, bounds, and each caster's skinned positions and
// silhouette (the walk of kiln-shadow's CasterMesh::volume_indices over its adjacency).
// The programs are kiln-render's GLSL ES 1.00 chunks, composed from its recipes by
// compose() below, which is kiln_gl::compose_source's rule.
// Eye adaptation meters the accumulation target with the resolve's meter output and picks the
// EV by kiln-render's auto-exposure rule (its constants are in data.js).
const D = window.KILN;
const canvas = document.getElementById('view');
const hud = document.getElementById('hud');
const params = new URLSearchParams(location.search);
let failed = false;

function fail(why) {
  failed = true;
  document.title = 'kiln: error: ' + why;
  hud.style.display = '';
  hud.textContent = 'kiln: error: ' + why;
}
window.addEventListener('error', (e) => fail(e.message));
window.addEventListener('unhandledrejection', (e) => fail(String(e.reason && e.reason.message || e.reason)));

// kiln_gl::compose_source: version, precision, defines, then the chunks, each ending a line.
function compose(stage, defines, chunks) {
  let s = '#version 100\n';
  s += stage === 'vertex' ? 'precision highp float;\n'
    : '#ifdef GL_FRAGMENT_PRECISION_HIGH\nprecision highp float;\n#else\nprecision mediump float;\n#endif\n';
  for (const [name, value] of defines) s += '#define ' + name + ' ' + value + '\n';
  for (const c of chunks) s += D.chunks[c].endsWith('\n') ? D.chunks[c] : D.chunks[c] + '\n';
  return s;
}

const bytes = (b64) => Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
const floats = (b64) => new Float32Array(bytes(b64).buffer);
const uints = (b64) => new Uint32Array(bytes(b64).buffer);

function program(gl, recipe) {
  const p = gl.createProgram();
  for (const [stage, type] of [['vertex', gl.VERTEX_SHADER], ['fragment', gl.FRAGMENT_SHADER]]) {
    const s = gl.createShader(type);
    gl.shaderSource(s, compose(stage, recipe.defines, recipe[stage]));
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) {
      throw new Error(recipe.name + ' ' + stage + ' shader: ' + gl.getShaderInfoLog(s));
    }
    gl.attachShader(p, s);
  }
  for (const [loc, name] of recipe.attributes) gl.bindAttribLocation(p, loc, name);
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(recipe.name + ': ' + gl.getProgramInfoLog(p));
  const locations = {};
  const u = (name) => (name in locations ? locations[name] : (locations[name] = gl.getUniformLocation(p, name)));
  return { p, u };
}

function texture(gl, t, img) {
  const tex = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_2D, tex);
  // The bytes as they are: no colour management or premultiplication (RGBM alpha is data).
  gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
  gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
  gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, img);
  const s = t.sampler;
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MIN_FILTER, s.min);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_MAG_FILTER, s.mag);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_S, s.wrapS);
  gl.texParameteri(gl.TEXTURE_2D, gl.TEXTURE_WRAP_T, s.wrapT);
  if (s.mipmaps) gl.generateMipmap(gl.TEXTURE_2D);
  return tex;
}

function loadImage(t) {
  return new Promise((resolve, reject) => {
    const img = new Image();
    img.onload = () => resolve(img);
    img.onerror = () => reject(new Error('a texture would not decode'));
    img.src = 'data:image/png;base64,' + t.png;
  });
}

function buffer(gl, target, data, usage) {
  const buf = gl.createBuffer();
  gl.bindBuffer(target, buf);
  gl.bufferData(target, data, usage || gl.STATIC_DRAW);
  return buf;
}

// kiln-render's batches: streams, u16 indices and, for skins, the joints of the palette.
function primitive(gl, p) {
  return p.batches.map((b) => ({
    attributes: b.attributes.map(([loc, n, data]) => [loc, n, buffer(gl, gl.ARRAY_BUFFER, bytes(data))]),
    indices: buffer(gl, gl.ELEMENT_ARRAY_BUFFER, bytes(b.indices)),
    count: b.count,
    palette: b.palette,
  }));
}

// The linear accumulation target (depth and stencil): half float where it renders, else RGBA8.
// ?stencil=0 asks for a depth buffer without stencil, so the check below meets a target that
// really has no stencil bits (as on a GPU that offers none).
function target(gl, w, h) {
  const half = gl.getExtension('OES_texture_half_float');
  const renders = gl.getExtension('EXT_color_buffer_half_float');
  const stencil = params.get('stencil') !== '0';
  const fb = gl.createFramebuffer();
  const depth = gl.createRenderbuffer();
  gl.bindRenderbuffer(gl.RENDERBUFFER, depth);
  gl.renderbufferStorage(gl.RENDERBUFFER, stencil ? gl.DEPTH_STENCIL : gl.DEPTH_COMPONENT16, w, h);
  for (const type of half && renders ? [half.HALF_FLOAT_OES, gl.UNSIGNED_BYTE] : [gl.UNSIGNED_BYTE]) {
    const color = gl.createTexture();
    gl.bindTexture(gl.TEXTURE_2D, color);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, w, h, 0, gl.RGBA, type, null);
    for (const [k, v] of [[gl.TEXTURE_MIN_FILTER, gl.NEAREST], [gl.TEXTURE_MAG_FILTER, gl.NEAREST],
      [gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE], [gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE]]) gl.texParameteri(gl.TEXTURE_2D, k, v);
    gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, color, 0);
    gl.framebufferRenderbuffer(gl.FRAMEBUFFER, stencil ? gl.DEPTH_STENCIL_ATTACHMENT : gl.DEPTH_ATTACHMENT, gl.RENDERBUFFER, depth);
    if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) === gl.FRAMEBUFFER_COMPLETE) {
      return { fb, color, depth, w, h, stencilBits: gl.getParameter(gl.STENCIL_BITS), format: type === gl.UNSIGNED_BYTE ? 'RGBA8' : 'half float' };
    }
    gl.deleteTexture(color);
  }
  throw new Error('no complete framebuffer for the accumulation target');
}

// Does a plan read or write the stencil (kiln-render's Step::uses_stencil)?
const usesStencil = (steps) => steps.some((s) => s.op === 'volumes' || (s.op === 'surfaces' && s.state.stencil));

// Column-major 4x4 matrices, as GL and glam take them.
function mul(a, b) {
  const m = new Float32Array(16);
  for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) {
    m[c * 4 + r] = a[r] * b[c * 4] + a[4 + r] * b[c * 4 + 1] + a[8 + r] * b[c * 4 + 2] + a[12 + r] * b[c * 4 + 3];
  }
  return m;
}
const apply4 = (m, v) => [0, 1, 2, 3].map((r) => m[r] * v[0] + m[4 + r] * v[1] + m[8 + r] * v[2] + m[12 + r] * v[3]);
function invert(m) {
  const [a00, a01, a02, a03, a10, a11, a12, a13, a20, a21, a22, a23, a30, a31, a32, a33] = m;
  const b00 = a00 * a11 - a01 * a10, b01 = a00 * a12 - a02 * a10, b02 = a00 * a13 - a03 * a10;
  const b03 = a01 * a12 - a02 * a11, b04 = a01 * a13 - a03 * a11, b05 = a02 * a13 - a03 * a12;
  const b06 = a20 * a31 - a21 * a30, b07 = a20 * a32 - a22 * a30, b08 = a20 * a33 - a23 * a30;
  const b09 = a21 * a32 - a22 * a31, b10 = a21 * a33 - a23 * a31, b11 = a22 * a33 - a23 * a32;
  const d = 1 / (b00 * b11 - b01 * b10 + b02 * b09 + b03 * b08 - b04 * b07 + b05 * b06);
  return new Float32Array([
    (a11 * b11 - a12 * b10 + a13 * b09) * d, (a02 * b10 - a01 * b11 - a03 * b09) * d,
    (a31 * b05 - a32 * b04 + a33 * b03) * d, (a22 * b04 - a21 * b05 - a23 * b03) * d,
    (a12 * b08 - a10 * b11 - a13 * b07) * d, (a00 * b11 - a02 * b08 + a03 * b07) * d,
    (a32 * b02 - a30 * b05 - a33 * b01) * d, (a20 * b05 - a22 * b02 + a23 * b01) * d,
    (a10 * b10 - a11 * b08 + a13 * b06) * d, (a01 * b08 - a00 * b10 - a03 * b06) * d,
    (a30 * b04 - a31 * b02 + a33 * b00) * d, (a21 * b02 - a20 * b04 - a23 * b00) * d,
    (a11 * b07 - a10 * b09 - a12 * b06) * d, (a00 * b09 - a01 * b07 + a02 * b06) * d,
    (a31 * b01 - a30 * b03 - a32 * b00) * d, (a20 * b03 - a21 * b01 + a22 * b00) * d]);
}
// glam's Mat4::from_scale_rotation_translation.
function fromTrs([t, q, s]) {
  const [x, y, z, w] = q, x2 = x + x, y2 = y + y, z2 = z + z;
  const xx = x * x2, xy = x * y2, xz = x * z2, yy = y * y2, yz = y * z2, zz = z * z2, wx = w * x2, wy = w * y2, wz = w * z2;
  return new Float32Array([(1 - (yy + zz)) * s[0], (xy + wz) * s[0], (xz - wy) * s[0], 0,
    (xy - wz) * s[1], (1 - (xx + zz)) * s[1], (yz + wx) * s[1], 0,
    (xz + wy) * s[2], (yz - wx) * s[2], (1 - (xx + yy)) * s[2], 0, t[0], t[1], t[2], 1]);
}
// The inverse transpose of the upper 3x3 (column-major 3x3) and the 3x3 determinant.
function normalMatrix(m) {
  const c0 = [m[0], m[1], m[2]], c1 = [m[4], m[5], m[6]], c2 = [m[8], m[9], m[10]];
  const det = dot(c0, cross(c1, c2));
  const r = [cross(c1, c2), cross(c2, c0), cross(c0, c1)].map((v) => v.map((x) => x / det));
  return { matrix: new Float32Array([].concat(...r)), det };
}
// The camera contract's projection: vertical field of view, far plane at infinity.
function perspective(fovY, aspect, near) {
  const f = 1 / Math.tan(fovY / 2);
  return [f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, -1, -1, 0, 0, -2 * near, 0];
}
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const len = (a) => Math.hypot(a[0], a[1], a[2]);
const unit = (a) => { const l = len(a); return [a[0] / l, a[1] / l, a[2] / l]; };
function lookAt(eye, at, up) {
  const f = unit(sub(at, eye)), s = unit(cross(f, up)), u = cross(s, f);
  return [s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0, -dot(s, eye), -dot(u, eye), dot(f, eye), 1];
}

// kiln_anim::sample_channel: the value at t, held before the first and after the last key.
function sample(ch, t) {
  const times = ch.times, n = ch.path === 'r' ? 4 : 3, cubic = ch.interpolation === 'CUBICSPLINE';
  const value = (key, part) => Array.from(ch.values.subarray(((key * (cubic ? 3 : 1)) + part) * n, ((key * (cubic ? 3 : 1)) + part + 1) * n));
  const normalise = (v) => { if (n === 4) { const l = Math.hypot(...v); return v.map((x) => x / l); } return v; };
  const last = times.length - 1, mid = cubic ? 1 : 0;
  if (t <= times[0] || last === 0) return normalise(value(0, mid));
  if (t >= times[last]) return normalise(value(last, mid));
  let k = 0;
  while (times[k + 1] <= t) k++;
  const dt = times[k + 1] - times[k], s = dt > 0 ? (t - times[k]) / dt : 1;
  if (ch.interpolation === 'STEP') return normalise(value(k, 0));
  if (!cubic) {
    let a = value(k, 0), b = value(k + 1, 0);
    if (n === 3) return a.map((x, i) => x + (b[i] - x) * s);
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
const nodes = D.nodes.map((n) => ({ parent: n.parent, local: new Float32Array(n.local), trs: n.trs.map((v) => v.slice()), world: null, children: [] }));
nodes.forEach((n, i) => { if (n.parent !== null) nodes[n.parent].children.push(i); });
const clips = D.animations.map((a) => ({ ...a, channels: a.channels.map((c) => ({ ...c, times: floats(c.times), values: floats(c.values) })) }));
function pose(elapsed) {
  const animated = new Set();
  for (const clip of clips) {
    let t = clip.time + elapsed;
    if (D.loop && clip.end > clip.start) t = clip.start + (((t - clip.start) % (clip.end - clip.start)) + (clip.end - clip.start)) % (clip.end - clip.start);
    for (const ch of clip.channels) {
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
// bounding sphere (the bind box through every joint the primitive uses, as kiln-render's).
const skins = D.skins.map((s) => ({ joints: s.joints, inverseBind: floats(s.inverseBind) }));
function boxOf(min, max, m, box) {
  for (let i = 0; i < 8; i++) {
    const p = apply4(m, [i & 1 ? max[0] : min[0], i & 2 ? max[1] : min[1], i & 4 ? max[2] : min[2], 1]);
    for (let k = 0; k < 3; k++) { box[0][k] = Math.min(box[0][k], p[k]); box[1][k] = Math.max(box[1][k], p[k]); }
  }
}
function placeDraw(d) {
  const model = nodes[d.node].world, prim = D.primitives[d.primitive];
  const { matrix, det } = normalMatrix(model);
  let joints = null;
  const box = [[Infinity, Infinity, Infinity], [-Infinity, -Infinity, -Infinity]];
  const [min, max] = prim.bounds;
  if (d.skin !== null) {
    const skin = skins[d.skin], toMesh = invert(model);
    joints = skin.joints.map((j, k) => mul(mul(toMesh, nodes[j].world), skin.inverseBind.subarray(k * 16, k * 16 + 16)));
  }
  if (joints && prim.usedJoints.length) for (const j of prim.usedJoints) boxOf(min, max, mul(model, joints[j]), box);
  else boxOf(min, max, model, box);
  const center = [0, 1, 2].map((k) => (box[0][k] + box[1][k]) / 2);
  return { model, normal: matrix, frontCCW: det >= 0, joints, sphere: { center, radius: len(sub(box[1], box[0])) / 2 } };
}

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

// A kiln_gl::RenderState as kiln render wrote it (GL enums; null where off).
function applyState(gl, s, cull, frontCCW) {
  if (s.depthFunc === null) gl.disable(gl.DEPTH_TEST); else { gl.enable(gl.DEPTH_TEST); gl.depthFunc(s.depthFunc); }
  gl.depthMask(s.depthWrite);
  gl.stencilMask(0xff);
  if (s.stencil) {
    gl.enable(gl.STENCIL_TEST);
    gl.stencilFunc(s.stencil.func, s.stencil.ref, 0xff);
    gl.stencilOpSeparate(gl.FRONT, ...s.stencil.front);
    gl.stencilOpSeparate(gl.BACK, ...s.stencil.back);
  } else gl.disable(gl.STENCIL_TEST);
  if (s.blend) { gl.enable(gl.BLEND); gl.blendEquation(s.blend.equation); gl.blendFuncSeparate(...s.blend.factors); } else gl.disable(gl.BLEND);
  gl.colorMask(s.colorWrite, s.colorWrite, s.colorWrite, s.colorWrite);
  if (s.cull && cull) { gl.enable(gl.CULL_FACE); gl.cullFace(gl.BACK); } else gl.disable(gl.CULL_FACE);
  gl.frontFace(frontCCW ? gl.CCW : gl.CW);
  if (s.polygonOffset) { gl.enable(gl.POLYGON_OFFSET_FILL); gl.polygonOffset(...s.polygonOffset); } else gl.disable(gl.POLYGON_OFFSET_FILL);
}
const FULLSCREEN = { depthFunc: null, depthWrite: false, stencil: null, blend: null, colorWrite: true, cull: false, polygonOffset: null };

function drawSurfaces(gl, s, f, step) {
  const packed = [].concat(...step.lights.map((i) => D.lights[i].packed));
  for (const it of step.items) {
    const d = D.draws[it.draw], at = f.draws[it.draw];
    const { p, u } = s.programs[it.program[s.perPixel ? 0 : 1]];
    gl.useProgram(p);
    gl.uniformMatrix4fv(u('u_model'), false, at.model);
    gl.uniformMatrix3fv(u('u_normalMatrix'), false, at.normal);
    gl.uniformMatrix4fv(u('u_viewProjection'), false, f.viewProj);
    gl.uniform3fv(u('u_eye'), f.eye);
    gl.uniform3fv(u('u_viewAxis'), f.axis);
    gl.uniform4fv(u('u_baseColorFactor'), d.baseColor);
    gl.uniform3fv(u('u_emissive'), d.emissive);
    gl.uniform1f(u('u_alphaCutoff'), d.alphaCutoff);
    gl.uniform1f(u('u_exposure'), Math.pow(2, look.ev));
    gl.uniform1f(u('u_toneMap'), look.toneMap);
    gl.uniform4fv(u('u_flatColor'), step.flatColor);
    gl.uniform3fv(u('u_ambient'), [0, 0, 0]); // a baked frame's ambient is in its bake
    gl.uniform1f(u('u_headlight'), D.frame.headlight);
    if (packed.length) { gl.uniform1i(u('u_lightCount'), step.lights.length); gl.uniform4fv(u('u_lights'), packed); }
    if (d.uvTransform) gl.uniformMatrix3fv(u('u_baseUVTransform'), false, d.uvTransform);
    // Units: 0 base colour, 1 emission, 2 the prebaked light, 3.. its extra layers.
    const bind = (unit, tex, name) => { gl.activeTexture(gl.TEXTURE0 + unit); gl.bindTexture(gl.TEXTURE_2D, tex); gl.uniform1i(u(name), unit); };
    bind(0, d.baseTexture === null ? s.white : s.textures[d.baseTexture], 'u_baseColorTexture');
    if (d.emissiveTexture !== null) bind(1, s.textures[d.emissiveTexture], 'u_emissiveTexture');
    if (it.lightmap !== null) {
      bind(2, s.textures[it.lightmap], 'u_lightmap');
      gl.uniform1f(u('u_lightmapRange'), it.lightmapRange);
      if (it.scaleOffset) gl.uniform4fv(u('u_lightmapScaleOffset'), it.scaleOffset);
      if (it.worldMapProjection) gl.uniformMatrix4fv(u('u_worldMapProjection'), false, it.worldMapProjection);
    }
    it.layers.forEach((t, k) => bind(3 + k, s.textures[t], 'u_layer' + (k + 1)));
    if (it.directionLight !== null) gl.uniform4fv(u('u_directionLight'), D.lights[it.directionLight].world);
    applyState(gl, step.state, d.cull, at.frontCCW);
    for (const b of s.primitives[d.primitive]) {
      if (at.joints && b.palette.length) {
        // Three rows of each joint's matrix (the skinning chunk's u_joints layout).
        const rows = new Float32Array(b.palette.length * 12);
        b.palette.forEach((j, i) => { const m = at.joints[j]; for (let r = 0; r < 3; r++) rows.set([m[r], m[4 + r], m[8 + r], m[12 + r]], i * 12 + r * 4); });
        gl.uniform4fv(u('u_joints[0]'), rows);
      }
      // Values a missing attribute reads: white vertex colour, zero UVs and tangents.
      for (const [loc, value] of [[2, [0, 0, 0, 0]], [3, [0, 0, 0, 0]], [4, [1, 1, 1, 1]], [5, [0, 0, 0, 1]]]) {
        gl.disableVertexAttribArray(loc);
        gl.vertexAttrib4fv(loc, value);
      }
      for (const loc of [6, 7]) gl.disableVertexAttribArray(loc);
      for (const [loc, n, buf] of b.attributes) {
        gl.bindBuffer(gl.ARRAY_BUFFER, buf);
        gl.enableVertexAttribArray(loc);
        gl.vertexAttribPointer(loc, n, gl.FLOAT, false, 0, 0);
      }
      gl.bindBuffer(gl.ELEMENT_ARRAY_BUFFER, b.indices);
      gl.drawElements(gl.TRIANGLES, b.count, gl.UNSIGNED_SHORT, 0);
    }
  }
}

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
    const state = zfail ? D.volumes.zfail : D.volumes.zpass, type = wide ? gl.UNSIGNED_INT : gl.UNSIGNED_SHORT;
    if (sides > 0) { applyState(gl, state.sides, false, true); gl.drawElements(gl.TRIANGLES, sides, type, 0); }
    if (indices.length > sides) { applyState(gl, state.caps, false, true); gl.drawElements(gl.TRIANGLES, indices.length - sides, type, sides * (wide ? 4 : 2)); }
  });
}

// The resolve: the accumulation target exposed and encoded into the canvas (output 0), or
// its meter (output 1: log2 luminance before exposure in 16 bits) into a small target. The
// final view's picture is drawn over the baked sky where the file has one (seen through
// `viewMatrix`), else over the background.
function resolve(gl, s, w, h, output, viewMatrix) {
  const f = D.frame;
  // One program per job (the picture per tone curve and background, the meter): no branches
  // on uniforms.
  const r = D.resolvePrograms, sky = !output && f.sky && mode.view === 'final';
  const { p, u } = s.programs[output ? r.meter : (sky ? r.pictureSky : r.picture)[look.toneMap]];
  gl.viewport(0, 0, w, h);
  applyState(gl, FULLSCREEN, false, true);
  gl.useProgram(p);
  gl.activeTexture(gl.TEXTURE0);
  gl.bindTexture(gl.TEXTURE_2D, s.target.color);
  gl.uniform1i(u('u_scene'), 0);
  // The meter's pixels sample the accumulation at their own centres, one in every few.
  gl.uniform2f(u('u_size'), w, h);
  gl.uniform1f(u('u_exposureEv'), look.ev);
  if (output) gl.uniform1f(u('u_output'), output);
  gl.uniform4fv(u('u_background'), f.background);
  if (sky) {
    // kiln_render's SkyView: the view matrix's rows are the camera's axes.
    const v = viewMatrix, t = Math.tan(cam.fovY / 2), e = Math.pow(2, look.ev);
    gl.uniform3fv(u('u_forward'), [-v[2], -v[6], -v[10]]);
    gl.uniform3fv(u('u_right'), [v[0], v[4], v[8]].map((x) => x * t * w / h));
    gl.uniform3fv(u('u_up'), [v[1], v[5], v[9]].map((x) => x * t));
    gl.uniform3fv(u('u_skyHorizon'), f.sky.horizon.map((x) => x * e));
    gl.uniform3fv(u('u_skyZenith'), f.sky.zenith.map((x) => x * e));
  }
  for (let loc = 1; loc < 8; loc++) gl.disableVertexAttribArray(loc);
  gl.bindBuffer(gl.ARRAY_BUFFER, s.triangle);
  gl.enableVertexAttribArray(0);
  gl.vertexAttribPointer(0, 2, gl.FLOAT, false, 0, 0);
  gl.drawArrays(gl.TRIANGLES, 0, 3);
}

// The exposure: the first frame's EV as kiln render picks it; then, unless locked (X, or a
// fixed --exposure), it adapts towards what the meter says as kiln view's does.
const X = D.exposure, M = X.meter;
const look = { ev: D.frame.exposureEv, target: D.frame.exposureEv, locked: !X.adapt, toneMap: D.frame.toneMap, lastMeter: -Infinity, meters: 0 };
// kiln view's Exposure::adapt: exponential with its time constant, at most so many EV a second.
function adapt(ev, target, dt) {
  const step = (target - ev) * (1 - Math.exp(-dt / X.adaptationSeconds)), limit = X.maxEvPerSecond * dt;
  return ev + Math.max(-limit, Math.min(limit, step));
}
// Renderer::auto_exposure's rule over the metered frame: the median of the lit pixels to 18%
// grey, lowered while the brightest 3% would blow, never past the darkest median.
function meter(gl, s) {
  const mw = Math.min(M.width, s.target.w), mh = Math.max(1, Math.round(s.target.h * mw / s.target.w));
  if (!s.meter || s.meter.w !== mw || s.meter.h !== mh) {
    if (s.meter) { gl.deleteFramebuffer(s.meter.fb); gl.deleteTexture(s.meter.color); }
    const color = gl.createTexture(), fb = gl.createFramebuffer();
    gl.bindTexture(gl.TEXTURE_2D, color);
    gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, mw, mh, 0, gl.RGBA, gl.UNSIGNED_BYTE, null);
    gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
    gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, color, 0);
    s.meter = { fb, color, w: mw, h: mh, pixels: new Uint8Array(mw * mh * 4) };
  }
  gl.bindFramebuffer(gl.FRAMEBUFFER, s.meter.fb);
  // The resolve's meter output at the meter's size: each pixel samples the accumulation
  // target (nearest) at its own centre, so the meter sees the frame scaled down.
  resolve(gl, s, mw, mh, 1);
  gl.readPixels(0, 0, mw, mh, gl.RGBA, gl.UNSIGNED_BYTE, s.meter.pixels);
  gl.bindFramebuffer(gl.FRAMEBUFFER, null);
  const px = s.meter.pixels, logs = [];
  for (let i = 0; i < px.length; i += 4) {
    if (px[i + 3] === 0) continue;
    const l = M.range[0] + ((px[i] * 256 + px[i + 1]) / 65535) * (M.range[1] - M.range[0]);
    if (l > M.unlitExposedLog2 - look.ev) logs.push(l);
  }
  if (!logs.length) return null;
  logs.sort((a, b) => a - b);
  const at = (q) => logs[Math.round((logs.length - 1) * q)];
  const median = at(0.5);
  const ev = Math.max(Math.min(M.midGreyLog2 - median, Math.log2(M.highlight[1]) - at(M.highlight[0])), Math.log2(M.darkestMedian) - median);
  return Math.max(M.evLimits[0], Math.min(M.evLimits[1], ev));
}

// Orbit and fly controls about the target, as kiln view's; until the first move the file's
// exact view is used.
const cam = D.camera;
const offset = sub(cam.eye, cam.target);
const orbit = {
  moved: false, target: cam.target.slice(), dist: len(offset),
  yaw: Math.atan2(offset[0], offset[2]), pitch: Math.asin(Math.max(-1, Math.min(1, offset[1] / len(offset)))),
};
function view() {
  if (!orbit.moved) return { view: cam.view, eye: cam.eye };
  const c = Math.cos(orbit.pitch), t = orbit.target;
  const eye = [0, 1, 2].map((i) => t[i] + orbit.dist * [c * Math.sin(orbit.yaw), Math.sin(orbit.pitch), c * Math.cos(orbit.yaw)][i]);
  return { view: lookAt(eye, t, [0, 1, 0]), eye };
}
canvas.addEventListener('pointerdown', (e) => canvas.setPointerCapture(e.pointerId));
canvas.addEventListener('pointermove', (e) => {
  if (!canvas.hasPointerCapture(e.pointerId)) return;
  orbit.moved = true;
  orbit.yaw -= e.movementX * 0.008;
  orbit.pitch = Math.max(-1.5, Math.min(1.5, orbit.pitch + e.movementY * 0.008));
});
canvas.addEventListener('wheel', (e) => { e.preventDefault(); orbit.moved = true; orbit.dist *= Math.exp(e.deltaY * 0.001); }, { passive: false });
// Time: ?paused=1 holds the first frame, ?seek=S starts S seconds after it; space plays/pauses.
const clock = { playing: params.get('paused') !== '1', elapsed: Number(params.get('seek')) || 0 };
// The mode: kiln view's V, L and H keys pick one of the plans kiln web made.
const mode = { view: D.modes.first.view, lighting: D.modes.first.lighting, shadows: D.modes.first.shadows };
const modeKey = () => (mode.view === 'final' ? mode.view + ' ' + mode.lighting + ' ' + (mode.shadows ? 'on' : 'off') : mode.view);
const plan = () => D.plans[D.planOfMode[modeKey()]];
const next = (list, x) => list[(list.indexOf(x) + 1) % list.length];
const TONE_MAPS = ['none', 'neutral', 'aces'];
// kiln view's keys (Viewer::key), with its steps.
function key(k) {
  const step = 0.08, fly = orbit.dist * 0.05, sy = Math.sin(orbit.yaw), cy = Math.cos(orbit.yaw), t = orbit.target;
  const move = { ArrowLeft: () => { orbit.yaw -= step; }, ArrowRight: () => { orbit.yaw += step; },
    ArrowUp: () => { orbit.pitch = Math.min(orbit.pitch + step, 1.5); }, ArrowDown: () => { orbit.pitch = Math.max(orbit.pitch - step, -1.5); },
    w: () => { orbit.dist = Math.max(orbit.dist * 0.92, 1e-3); }, s: () => { orbit.dist *= 1.08; },
    a: () => { t[0] -= cy * fly; t[2] += sy * fly; }, d: () => { t[0] += cy * fly; t[2] -= sy * fly; },
    q: () => { t[1] -= fly; }, e: () => { t[1] += fly; } }[k.length === 1 ? k.toLowerCase() : k];
  if (move) { move(); orbit.moved = true; return true; }
  switch (k.toLowerCase()) {
    case ' ': clock.playing = !clock.playing; break;
    case '.': clock.playing = false; clock.elapsed += 1 / 30; break;
    case 'l': mode.lighting = next(D.modes.lighting, mode.lighting); break;
    case 'v': mode.view = next(D.modes.views, mode.view); break;
    case 'h': mode.shadows = !mode.shadows; break;
    // ToneMap's values: 0 none, 1 neutral, 2 ACES; T cycles neutral, ACES, none.
    case 't': look.toneMap = (look.toneMap + 1) % 3; break;
    case 'x': look.locked = !look.locked; break;
    case 'i': hud.style.display = hud.style.display ? '' : 'none'; break;
    default: return false;
  }
  return true;
}
window.addEventListener('keydown', (e) => { if (!e.ctrlKey && !e.metaKey && !e.altKey && key(e.key)) e.preventDefault(); });
// ?keys=l,v,ArrowLeft,... presses keys before the first frame (Space for the space bar),
// through the same handler. ?frames=N draws N frames from the first, each ?step=S seconds
// (default 1/60) after the last, on a clock of its own, and holds the last: the frames are
// the same whatever the browser's timing, and drawn again from the first when the window
// changes (tests compare them with kiln render).
for (const k of (params.get('keys') || '').split(',').filter((k) => k)) key(k === 'Space' ? ' ' : k);
const fixedFrames = Number(params.get('frames')) || 0, fixedStep = Number(params.get('step')) || 1 / 60;
if (params.get('hud') === '0') hud.style.display = 'none';

function checkLimits(gl) {
  const need = [['MAX_VERTEX_UNIFORM_VECTORS', D.limits.vertexVectors], ['MAX_TEXTURE_IMAGE_UNITS', D.limits.textureUnits], ['MAX_VERTEX_ATTRIBS', 8]];
  for (const [name, n] of need) if (gl.getParameter(gl[name]) < n) throw new Error(name + ' is ' + gl.getParameter(gl[name]) + ', the page needs ' + n);
  const maxTex = gl.getParameter(gl.MAX_TEXTURE_SIZE);
  const big = D.textures.find((t) => t.width > maxTex || t.height > maxTex);
  if (big) throw new Error('a ' + big.width + 'x' + big.height + ' texture exceeds MAX_TEXTURE_SIZE ' + maxTex);
}

let frameNumber = 0;
function frame(gl, s, steps) {
  const w = Math.max(1, Math.round(canvas.clientWidth * devicePixelRatio));
  const h = Math.max(1, Math.round(canvas.clientHeight * devicePixelRatio));
  if (canvas.width !== w || canvas.height !== h || !s.target) {
    const max = Math.min(gl.getParameter(gl.MAX_RENDERBUFFER_SIZE), ...gl.getParameter(gl.MAX_VIEWPORT_DIMS));
    if (w > max || h > max) throw new Error('a ' + w + 'x' + h + ' canvas exceeds the GPU\'s ' + max + ' pixel limit');
    canvas.width = w;
    canvas.height = h;
    if (s.target) { gl.deleteFramebuffer(s.target.fb); gl.deleteTexture(s.target.color); gl.deleteRenderbuffer(s.target.depth); }
    s.target = target(gl, w, h);
  }
  // Shadow volumes and the shadow mask count in the stencil of the target they draw into.
  if (usesStencil(steps)) {
    const output = steps[0].target === 'output';
    if (!(output ? s.outputStencilBits : s.target.stencilBits)) {
      throw new Error('no stencil: the ' + (output ? 'canvas' : 'accumulation target') + ' has no stencil bits, which shadow volumes need');
    }
  }
  pose(clock.elapsed);
  const v = view(), aspect = w / h;
  // The eye with its near-plane rectangle (FrameCtx::eye_sphere), for the z-fail test.
  const hn = cam.near * Math.tan(cam.fovY / 2);
  const f = {
    number: ++frameNumber, viewProj: mul(perspective(cam.fovY, aspect, cam.near), v.view), eye: v.eye,
    axis: [-v.view[2], -v.view[6], -v.view[10]], draws: D.draws.map(placeDraw),
    eyeSphere: { center: v.eye, radius: Math.sqrt(cam.near * cam.near + hn * hn * (1 + aspect * aspect)) * 1.01 },
  };
  for (const step of steps) {
    if (step.op === 'begin') {
      gl.bindFramebuffer(gl.FRAMEBUFFER, step.target === 'output' ? null : s.target.fb);
      gl.viewport(0, 0, w, h);
      applyState(gl, { ...FULLSCREEN, depthWrite: true }, false, true);
      gl.clearColor(...step.clear);
      gl.clearDepth(1);
      gl.clearStencil(0);
      gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT | gl.STENCIL_BUFFER_BIT);
    } else if (step.op === 'surfaces') drawSurfaces(gl, s, f, step);
    else if (step.op === 'volumes') drawVolumes(gl, s, f, step);
    else if (step.op === 'resolve') { gl.bindFramebuffer(gl.FRAMEBUFFER, null); resolve(gl, s, w, h, 0, v.view); }
  }
}

async function start() {
  if (!D || D.format !== 3) throw new Error('data.js is missing or from another kiln version');
  // The canvas has depth and stencil for the views drawn straight into it (albedo, normals,
  // the shadow mask); ?stencil=0 asks for none anywhere (the no-stencil check's test).
  const stencil = params.get('stencil') !== '0';
  const gl = canvas.getContext('webgl', { antialias: false, depth: true, stencil, premultipliedAlpha: false });
  if (!gl) throw new Error('no WebGL: this browser or GPU offers no WebGL1 context');
  checkLimits(gl);
  // Casters of more than 32,768 welded vertices need 32-bit indices, as in kiln-render.
  const wideIndices = !!gl.getExtension('OES_element_index_uint');
  const images = await Promise.all(D.textures.map(loadImage));
  const s = {
    programs: D.programs.map((r) => program(gl, r)),
    textures: D.textures.map((t, i) => texture(gl, t, images[i])),
    white: texture(gl, { sampler: { min: gl.LINEAR, mag: gl.LINEAR, wrapS: gl.CLAMP_TO_EDGE, wrapT: gl.CLAMP_TO_EDGE } },
      new ImageData(new Uint8ClampedArray([255, 255, 255, 255]), 1, 1)),
    primitives: D.primitives.map((p) => primitive(gl, p)),
    casters: D.casters.map((c) => caster(gl, c)).map((k) => (k.count * 2 > 65536 && !wideIndices ? null : k)),
    // The eight-light base pass goes per pixel only where the fragment budget holds it.
    perPixel: gl.getParameter(gl.MAX_FRAGMENT_UNIFORM_VECTORS) >= D.limits.baseLightsFragmentVectors,
    triangle: buffer(gl, gl.ARRAY_BUFFER, new Float32Array([-1, -1, 3, -1, -1, 3])),
    outputStencilBits: gl.getParameter(gl.STENCIL_BITS),
    target: null,
    meter: null,
  };
  // Eye adaptation, on the views that show the picture: from the first frame's EV towards
  // the meter's, read from the last frame every meterIntervalSeconds (`now` in ms, `dt` in s).
  function expose(steps, now, dt) {
    if (frameNumber === 0 || look.locked || !steps.some((st) => st.op === 'resolve')) return;
    if ((now - look.lastMeter) / 1000 >= X.meterIntervalSeconds) {
      const ev = meter(gl, s);
      if (ev !== null) look.target = ev;
      look.lastMeter = now;
      look.meters++;
    }
    look.ev = adapt(look.ev, look.target, dt);
  }
  const first = { elapsed: clock.elapsed, playing: clock.playing, ev: look.ev };
  let last = performance.now(), lastDrawn = last, ms = 0, drawn = '';
  const tick = (now) => {
    if (failed) return;
    const steps = plan(), wasDrawn = drawn !== '';
    let state;
    if (fixedFrames) {
      // ?frames=N: the N frames again from the first whenever the window or mode changes.
      state = [orbit.yaw, orbit.pitch, orbit.dist, orbit.target, modeKey(), look.toneMap, look.locked, canvas.clientWidth, canvas.clientHeight].join();
      if (state === drawn) { requestAnimationFrame(loop); return; }
      Object.assign(clock, { elapsed: first.elapsed, playing: first.playing });
      Object.assign(look, { ev: first.ev, target: first.ev, lastMeter: -Infinity, meters: 0 });
      frameNumber = 0;
      for (let i = 0; i < fixedFrames; i++) {
        if (i > 0 && clock.playing) clock.elapsed += fixedStep;
        expose(steps, i * fixedStep * 1000, fixedStep);
        frame(gl, s, steps);
      }
      drawn = state;
    } else {
      if (clock.playing && frameNumber > 0) clock.elapsed += (now - last) / 1000;
      expose(steps, now, Math.min((now - lastDrawn) / 1000, 0.25));
      // Draw only when something changed: the time, the view, the mode, the exposure (to
      // 1/1000 EV) or the window.
      state = [clock.elapsed, clock.playing, orbit.yaw, orbit.pitch, orbit.dist, orbit.target, modeKey(), look.ev.toFixed(3), look.toneMap,
        canvas.clientWidth, canvas.clientHeight].join();
      if (state === drawn) { last = now; lastDrawn = now; requestAnimationFrame(loop); return; }
      drawn = state;
      frame(gl, s, steps);
    }
    const consecutive = !fixedFrames && wasDrawn && clock.playing;
    const err = gl.getError();
    if (err !== gl.NO_ERROR) throw new Error('GL error 0x' + err.toString(16) + ' while drawing');
    if (document.title === 'kiln: loading') document.title = 'kiln: ready';
    // The frame time while playing: the time between frames drawn one after the other.
    if (consecutive) ms = ms ? ms * 0.9 + (now - last) * 0.1 : now - last;
    last = now;
    lastDrawn = now;
    // The EV in use, the frames drawn and the meter reads, on <body> for scripts.
    Object.assign(document.body.dataset, { ev: look.ev.toFixed(4), frames: frameNumber, meters: look.meters, mode: modeKey() });
    hud.textContent = (ms ? ms.toFixed(1) + ' ms/frame  ' : '') + canvas.width + 'x' + canvas.height + '  ' + modeKey().replace(/ on$/, ', shadows').replace(/ off$/, ', no shadows') +
      '  EV ' + look.ev.toFixed(2) + (look.locked ? ' (locked)' : '') + ' ' + TONE_MAPS[look.toneMap] + '  ' + s.target.format + ' target  ' +
      (s.perPixel ? 'per-pixel' : 'per-vertex') + ' base lights' + (clips.length ? (clock.playing ? '  playing' : '  paused') : '');
    requestAnimationFrame(loop);
  };
  const loop = (now) => { try { tick(now); } catch (e) { fail(e.message); } };
  requestAnimationFrame(loop);
}

start().catch((e) => fail(e.message));
