// kiln web: draws the baked world in data.js (window.KILN) with WebGL1, the frame kiln render
// draws. An ES module: kiln web writes it into index.html, since browsers run inline modules
// from file:// but load module files only through a server.
// Every decision of that frame was taken by kiln render's own code when the page was
// written: the steps (base pass, shadow volumes, light passes, resolve), each step's GL state,
// each draw's program and prebaked light, the batches and palettes, for every mode the keys
// choose (view, dynamic lighting, shadows). The page walks the current mode's steps.
// What moves it computes each frame: the clips that play (step, linear, slerp, cubic spline),
// the nodes' transforms, joint matrices, bounds and each skinned caster's positions. Shadow
// volumes (which casters, z-pass or z-fail, reaches, silhouettes) and the exposure (the EV a
// meter frame asks for, adaptation) come from kiln's own Rust as WebAssembly (shadows.js).
// The programs are kiln-render's GLSL ES 1.00 chunks after the headers
// kiln_gl::compose_source wrote (program() in passes.js appends them).
const D = window.KILN;
const canvas = document.getElementById('view');
const hud = document.getElementById('hud');
const params = new URLSearchParams(location.search);
// The page's one mutable state, filled in by main.js: whether it state.failed, the exposure
// (look), the orbit camera, the clock, the mode the keys chose and the frames drawn.
const state = { failed: false };

function fail(why) {
  state.failed = true;
  document.title = 'kiln: error: ' + why;
  hud.style.display = '';
  hud.textContent = 'kiln: error: ' + why;
}
window.addEventListener('error', (e) => fail(e.message));
window.addEventListener('unhandledrejection', (e) => fail(String(e.reason && e.reason.message || e.reason)));

const bytes = (b64) => Uint8Array.from(atob(b64), (c) => c.charCodeAt(0));
const floats = (b64) => new Float32Array(bytes(b64).buffer);
const uints = (b64) => new Uint32Array(bytes(b64).buffer);

