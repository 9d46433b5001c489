// The frame timer of `kiln bench --suite web` (crates/kiln-bench/src/web.rs), a classic script
// that runs before a page's own scripts: kiln's page (`kiln web`'s index.html, which the
// bench's server serves with this script put in) and the three.js page (js/pages/bench-three.html).
//
// It times the page's frames where the page draws them, in requestAnimationFrame: each
// callback that clears the canvas's context (a frame drawn) is bracketed by gl.finish(), so the
// time holds the page's CPU work for the frame (animation, skinning palettes, shadow-volume
// choices) and the GPU's, to the last pixel (a one-pixel readPixels after gl.finish makes
// sure of that). (EXT_disjoint_timer_query would time the GPU
// alone, and headless Chromium's SwiftShader does not offer it.) After ?warmup=W frames it
// times ?bench=N, then reads the last frame back and sends it and the times to the server:
// POST /frame?label=L (RGBA8, bottom row first), POST /result?label=L (JSON), then GET /done,
// which lets the page's load event, and so Chromium's --dump-dom, finish.
(() => {
  const q = new URLSearchParams(location.search);
  const label = q.get('label') || 'page', warmup = Number(q.get('warmup')) || 0, n = Number(q.get('bench')) || 10;
  let gl = null, cleared = false, done = false, counted = 0;
  const times = [];
  const getContext = HTMLCanvasElement.prototype.getContext;
  HTMLCanvasElement.prototype.getContext = function (kind, ...rest) {
    const c = getContext.call(this, kind, ...rest);
    if (c && !gl && /webgl/.test(kind)) {
      gl = c;
      const clear = c.clear.bind(c);
      c.clear = (mask) => { cleared = true; clear(mask); };
    }
    return c;
  };
  const send = async (result, pixels) => {
    try {
      if (pixels) await fetch(`/frame?label=${label}`, { method: 'POST', body: pixels });
      await fetch(`/result?label=${label}`, { method: 'POST', body: JSON.stringify(result) });
    } finally {
      fetch('/done').catch(() => {});
    }
  };
  const failed = () => / error/.test(document.title);
  const finish = () => {
    done = true;
    const w = gl.drawingBufferWidth, h = gl.drawingBufferHeight, pixels = new Uint8Array(w * h * 4);
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.readPixels(0, 0, w, h, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
    const info = gl.getExtension('WEBGL_debug_renderer_info');
    const sorted = times.slice().sort((a, b) => a - b);
    send({
      label, frames: times, median_ms: sorted[sorted.length >> 1], width: w, height: h, title: document.title,
      webgl: gl.getParameter(gl.VERSION), renderer: info ? gl.getParameter(info.UNMASKED_RENDERER_WEBGL) : gl.getParameter(gl.RENDERER),
    }, pixels);
  };
  // gl.finish() alone returns before SwiftShader has drawn (frames of three lights with shadow
  // maps measured 1.6 ms); reading one pixel back waits for every command before it.
  const pixel = new Uint8Array(4);
  const sync = () => { gl.finish(); gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, pixel); };
  const raf = window.requestAnimationFrame.bind(window);
  window.requestAnimationFrame = (callback) => raf((now) => {
    if (done || !gl) return callback(now);
    if (failed()) {
      done = true;
      send({ label, error: document.title });
      return undefined;
    }
    sync();
    cleared = false;
    const t0 = performance.now();
    const r = callback(now);
    sync();
    const ms = performance.now() - t0;
    if (cleared && !failed()) {
      if (counted++ >= warmup) times.push(ms);
      if (times.length >= n) finish();
    }
    return r;
  });
  // A page that fails stops drawing (kiln's sets its title and stops its loop): look now and then.
  const watch = setInterval(() => {
    if (done) clearInterval(watch);
    else if (failed()) { done = true; clearInterval(watch); send({ label, error: document.title }); }
  }, 250);
  window.addEventListener('error', (e) => { if (!done) { done = true; send({ label, error: String(e.message) }); } });
  window.addEventListener('unhandledrejection', (e) => { if (!done) { done = true; send({ label, error: String(e.reason?.message ?? e.reason) }); } });
})();
