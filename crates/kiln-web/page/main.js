// The page's life: the exposure, the controls and keys, the frame loop.
// The exposure: the first frame's EV as kiln render picks it; then, unless locked (X, or a
// fixed --exposure), it adapts towards what the meter says as kiln view's does.
const X = D.exposure, M = X.meter;
Object.assign(state, { look: { ev: D.frame.exposureEv, target: D.frame.exposureEv, locked: !X.adapt, toneMap: D.frame.toneMap, lastMeter: -Infinity, meters: 0 } });
// Eye adaptation by kiln-exposure's rule (adapt, in the volume module), as kiln view's.
const adapt = (ev, target, dt) => volumeModule.adapt_ev(ev, target, dt);
// Orbit and fly controls about the target, as kiln view's; until the first move the file's
// exact view is used.
const cam = D.camera;
const offset = sub(cam.eye, cam.target);
Object.assign(state, { orbit: {
  moved: false, target: cam.target.slice(), dist: len(offset),
  yaw: Math.atan2(offset[0], offset[2]), pitch: Math.asin(Math.max(-1, Math.min(1, offset[1] / len(offset)))),
} });
function view() {
  if (!state.orbit.moved) return { view: cam.view, eye: cam.eye };
  const c = Math.cos(state.orbit.pitch), t = state.orbit.target;
  const eye = [0, 1, 2].map((i) => t[i] + state.orbit.dist * [c * Math.sin(state.orbit.yaw), Math.sin(state.orbit.pitch), c * Math.cos(state.orbit.yaw)][i]);
  return { view: lookAt(eye, t, [0, 1, 0]), eye };
}
canvas.addEventListener('pointerdown', (e) => canvas.setPointerCapture(e.pointerId));
canvas.addEventListener('pointermove', (e) => {
  if (!canvas.hasPointerCapture(e.pointerId)) return;
  state.orbit.moved = true;
  state.orbit.yaw -= e.movementX * 0.008;
  state.orbit.pitch = Math.max(-1.5, Math.min(1.5, state.orbit.pitch + e.movementY * 0.008));
});
canvas.addEventListener('wheel', (e) => { e.preventDefault(); state.orbit.moved = true; state.orbit.dist *= Math.exp(e.deltaY * 0.001); }, { passive: false });
// Time: ?paused=1 holds the first frame, ?seek=S starts S seconds after it; space plays/pauses.
Object.assign(state, { clock: { playing: params.get('paused') !== '1', elapsed: Number(params.get('seek')) || 0 } });
// The mode: kiln view's V, L and H keys pick one of the plans kiln web made.
Object.assign(state, { mode: { view: D.modes.first.view, lighting: D.modes.first.lighting, shadows: D.modes.first.shadows } });
const modeKey = () => (state.mode.view === 'final' ? state.mode.view + ' ' + state.mode.lighting + ' ' + (state.mode.shadows ? 'on' : 'off') : state.mode.view);
const plan = () => D.plans[D.planOfMode[modeKey()]];
const next = (list, x) => list[(list.indexOf(x) + 1) % list.length];
const TONE_MAPS = ['none', 'neutral', 'aces'];
// kiln view's keys (Viewer::key), with its steps.
function key(k) {
  const step = 0.08, fly = state.orbit.dist * 0.05, sy = Math.sin(state.orbit.yaw), cy = Math.cos(state.orbit.yaw), t = state.orbit.target;
  const move = { ArrowLeft: () => { state.orbit.yaw -= step; }, ArrowRight: () => { state.orbit.yaw += step; },
    ArrowUp: () => { state.orbit.pitch = Math.min(state.orbit.pitch + step, 1.5); }, ArrowDown: () => { state.orbit.pitch = Math.max(state.orbit.pitch - step, -1.5); },
    w: () => { state.orbit.dist = Math.max(state.orbit.dist * 0.92, 1e-3); }, s: () => { state.orbit.dist *= 1.08; },
    a: () => { t[0] -= cy * fly; t[2] += sy * fly; }, d: () => { t[0] += cy * fly; t[2] -= sy * fly; },
    q: () => { t[1] -= fly; }, e: () => { t[1] += fly; } }[k.length === 1 ? k.toLowerCase() : k];
  if (move) { move(); state.orbit.moved = true; return true; }
  switch (k.toLowerCase()) {
    case ' ': state.clock.playing = !state.clock.playing; break;
    case '.': state.clock.playing = false; state.clock.elapsed += 1 / 30; break;
    case 'l': state.mode.lighting = next(D.modes.lighting, state.mode.lighting); break;
    case 'v': state.mode.view = next(D.modes.views, state.mode.view); break;
    case 'h': state.mode.shadows = !state.mode.shadows; break;
    // ToneMap's values: 0 none, 1 neutral, 2 ACES; T cycles neutral, ACES, none.
    case 't': state.look.toneMap = (state.look.toneMap + 1) % 3; break;
    case 'x': state.look.locked = !state.look.locked; break;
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

state.frameNumber = 0;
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
  pose(state.clock.elapsed);
  const v = view(), aspect = w / h;
  // The camera's near plane goes to the volume module, which makes the eye sphere of it.
  const f = {
    number: ++state.frameNumber, viewProj: mul(perspective(cam.fovY, aspect, cam.near), v.view), eye: v.eye,
    axis: [-v.view[2], -v.view[6], -v.view[10]], draws: D.draws.map(placeDraw),
    near: cam.near, halfHeight: cam.near * Math.tan(cam.fovY / 2), aspect,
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
  const probes = D.reflectionProbes || [];
  const cubeImages = await Promise.all(probes.map((p) => Promise.all(p.levels.map((faces) => Promise.all(faces.map((png) => loadImage({ png })))))));
  await loadVolumeModule();
  loadProbes();
  const s = {
    programs: D.programs.map((r) => program(gl, r)),
    textures: D.textures.map((t, i) => texture(gl, t, images[i])),
    cubes: probes.map((p, i) => cubeTexture(gl, p, cubeImages[i])),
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
    if (state.frameNumber === 0 || state.look.locked || !steps.some((st) => st.op === 'resolve')) return;
    if ((now - state.look.lastMeter) / 1000 >= X.meterIntervalSeconds) {
      const ev = meter(gl, s);
      if (ev !== null) state.look.target = ev;
      state.look.lastMeter = now;
      state.look.meters++;
    }
    state.look.ev = adapt(state.look.ev, state.look.target, dt);
  }
  const first = { elapsed: state.clock.elapsed, playing: state.clock.playing, ev: state.look.ev };
  let last = performance.now(), lastDrawn = last, ms = 0, drawn = '';
  const tick = (now) => {
    if (state.failed) return;
    const steps = plan(), wasDrawn = drawn !== '';
    let seen;
    if (fixedFrames) {
      // ?frames=N: the N frames again from the first whenever the window or mode changes.
      seen = [state.orbit.yaw, state.orbit.pitch, state.orbit.dist, state.orbit.target, modeKey(), state.look.toneMap, state.look.locked, canvas.clientWidth, canvas.clientHeight].join();
      if (seen === drawn) { requestAnimationFrame(loop); return; }
      Object.assign(state.clock, { elapsed: first.elapsed, playing: first.playing });
      Object.assign(state.look, { ev: first.ev, target: first.ev, lastMeter: -Infinity, meters: 0 });
      state.frameNumber = 0;
      for (let i = 0; i < fixedFrames; i++) {
        if (i > 0 && state.clock.playing) state.clock.elapsed += fixedStep;
        expose(steps, i * fixedStep * 1000, fixedStep);
        frame(gl, s, steps);
      }
      drawn = seen;
    } else {
      if (state.clock.playing && state.frameNumber > 0) state.clock.elapsed += (now - last) / 1000;
      expose(steps, now, Math.min((now - lastDrawn) / 1000, 0.25));
      // Draw only when something changed: the time, the view, the mode, the exposure (to
      // 1/1000 EV) or the window.
      seen = [state.clock.elapsed, state.clock.playing, state.orbit.yaw, state.orbit.pitch, state.orbit.dist, state.orbit.target, modeKey(), state.look.ev.toFixed(3), state.look.toneMap,
        canvas.clientWidth, canvas.clientHeight].join();
      if (seen === drawn) { last = now; lastDrawn = now; requestAnimationFrame(loop); return; }
      drawn = seen;
      frame(gl, s, steps);
    }
    const consecutive = !fixedFrames && wasDrawn && state.clock.playing;
    const err = gl.getError();
    if (err !== gl.NO_ERROR) throw new Error('GL error 0x' + err.toString(16) + ' while drawing');
    if (document.title === 'kiln: loading') document.title = 'kiln: ready';
    // The frame time while playing: the time between frames drawn one after the other.
    if (consecutive) ms = ms ? ms * 0.9 + (now - last) * 0.1 : now - last;
    last = now;
    lastDrawn = now;
    // The EV in use, the frames drawn and the meter reads, on <body> for scripts.
    Object.assign(document.body.dataset, { ev: state.look.ev.toFixed(4), frames: state.frameNumber, meters: state.look.meters, mode: modeKey() });
    hud.textContent = (ms ? ms.toFixed(1) + ' ms/frame  ' : '') + canvas.width + 'x' + canvas.height + '  ' + modeKey().replace(/ on$/, ', shadows').replace(/ off$/, ', no shadows') +
      '  EV ' + state.look.ev.toFixed(2) + (state.look.locked ? ' (locked)' : '') + ' ' + TONE_MAPS[state.look.toneMap] + '  ' + s.target.format + ' target  ' +
      (s.perPixel ? 'per-pixel' : 'per-vertex') + ' base lights' + (clips.length ? (state.clock.playing ? '  playing' : '  paused') : '');
    requestAnimationFrame(loop);
  };
  const loop = (now) => { try { tick(now); } catch (e) { fail(e.message); } };
  requestAnimationFrame(loop);
}

start().catch((e) => fail(e.message));

