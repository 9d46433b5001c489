// Light probes: the file's field loaded into the module (kiln-probes checks it as kiln
// render's import does) and, once per frame, each dynamic node's SH looked up there by
// kiln-probes' own light_objects, the rule kiln render runs (the centre of the node's posed
// draws' bounds, a walk from last frame's tetrahedron). drawSurfaces hands it to u_sh.
function loadProbes() {
  const P = D.probes;
  if (!P) return;
  const positions = floats(P.positions), sh = floats(P.sh), tets = uints(P.tetrahedra);
  const neighbors = new Int32Array(uints(P.neighbors).buffer), cuts = floats(P.cuts);
  const ok = withArrays([positions, sh, tets, neighbors, cuts],
    (p, s, t, n, c) => volumeModule.probes_load(p, positions.length, s, sh.length, t, tets.length, n, c));
  if (!ok) throw new Error('the light probes in data.js do not fit together');
}
// Per dynamic node this frame, its light (kiln_probes::ObjectLight; OBJECT_FLOATS = 61 each in
// the module's answer: the node, the two samples' 27 coefficients, the samples' positions).
function probeLight(f) {
  const n = D.draws.length, bounds = new Float32Array(n * 7), nodes = new Uint32Array(n);
  D.draws.forEach((d, i) => { bounds.set([...f.draws[i].box[0], ...f.draws[i].box[1], d.dynamic ? 1 : 0], i * 7); nodes[i] = d.node; });
  const w = volumeModule, count = withArrays([bounds, nodes], (b, k) => w.probe_light(b, k, n));
  const answer = new Float32Array(w.memory.buffer, w.probe_answer(), count * 61), out = new Map();
  for (let o = 0; o < count; o++) {
    const at = o * 61 + 1;
    out.set(answer[o * 61], { a: answer.slice(at, at + 27), b: answer.slice(at + 27, at + 54), ends: [answer.slice(at + 54, at + 57), answer.slice(at + 57, at + 60)] });
  }
  return out;
}
// What a draw whose node has no light from the probes reads (kiln-render's default): none.
const NO_PROBE_LIGHT = { a: new Float32Array(27), b: new Float32Array(27), ends: [[0, 0, 0], [0, 0, 0]] };
