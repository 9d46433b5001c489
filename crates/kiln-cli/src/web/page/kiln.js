// kiln web: draws the baked world in data.js (window.KILN) with WebGL1, the frame kiln render
// draws: the surface programs' base pass into a linear target, then the resolve (exposure,
// tone curve, sRGB, background). The programs are kiln-render's own GLSL ES 1.00 chunks,
// composed from its recipes by compose() below, which is kiln_gl::compose_source's rule.
'use strict';
(function () {
  const D = window.KILN;
  const canvas = document.getElementById('view');
  const hud = document.getElementById('hud');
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

  // Streams and u16 index batches (WebGL1 guarantees no 32-bit indices).
  function primitive(gl, p) {
    return p.batches.map((b) => {
      const buffer = (target, data) => {
        const buf = gl.createBuffer();
        gl.bindBuffer(target, buf);
        gl.bufferData(target, data, gl.STATIC_DRAW);
        return buf;
      };
      const attributes = b.attributes.map(([loc, n, data]) => [loc, n, buffer(gl.ARRAY_BUFFER, bytes(data))]);
      return { attributes, indices: buffer(gl.ELEMENT_ARRAY_BUFFER, bytes(b.indices)), count: b.count };
    });
  }

  // The linear accumulation target: half float where the browser renders to it, else RGBA8.
  function target(gl, w, h) {
    const half = gl.getExtension('OES_texture_half_float');
    const renders = gl.getExtension('EXT_color_buffer_half_float');
    const fb = gl.createFramebuffer();
    const depth = gl.createRenderbuffer();
    gl.bindRenderbuffer(gl.RENDERBUFFER, depth);
    gl.renderbufferStorage(gl.RENDERBUFFER, gl.DEPTH_STENCIL, w, h);
    for (const type of half && renders ? [half.HALF_FLOAT_OES, gl.UNSIGNED_BYTE] : [gl.UNSIGNED_BYTE]) {
      const color = gl.createTexture();
      gl.bindTexture(gl.TEXTURE_2D, color);
      gl.texImage2D(gl.TEXTURE_2D, 0, gl.RGBA, w, h, 0, gl.RGBA, type, null);
      for (const [k, v] of [[gl.TEXTURE_MIN_FILTER, gl.NEAREST], [gl.TEXTURE_MAG_FILTER, gl.NEAREST],
        [gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE], [gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE]]) gl.texParameteri(gl.TEXTURE_2D, k, v);
      gl.bindFramebuffer(gl.FRAMEBUFFER, fb);
      gl.framebufferTexture2D(gl.FRAMEBUFFER, gl.COLOR_ATTACHMENT0, gl.TEXTURE_2D, color, 0);
      gl.framebufferRenderbuffer(gl.FRAMEBUFFER, gl.DEPTH_STENCIL_ATTACHMENT, gl.RENDERBUFFER, depth);
      if (gl.checkFramebufferStatus(gl.FRAMEBUFFER) === gl.FRAMEBUFFER_COMPLETE) {
        return { fb, color, depth, w, h, format: type === gl.UNSIGNED_BYTE ? 'RGBA8' : 'half float' };
      }
      gl.deleteTexture(color);
    }
    throw new Error('no complete framebuffer for the accumulation target');
  }

  // Column-major 4x4 matrices, as GL takes them.
  function mul(a, b) {
    const m = new Float32Array(16);
    for (let c = 0; c < 4; c++) for (let r = 0; r < 4; r++) {
      m[c * 4 + r] = a[r] * b[c * 4] + a[4 + r] * b[c * 4 + 1] + a[8 + r] * b[c * 4 + 2] + a[12 + r] * b[c * 4 + 3];
    }
    return m;
  }
  // The camera contract's projection: vertical field of view, far plane at infinity.
  function perspective(fovY, aspect, near) {
    const f = 1 / Math.tan(fovY / 2);
    return [f / aspect, 0, 0, 0, 0, f, 0, 0, 0, 0, -1, -1, 0, 0, -2 * near, 0];
  }
  const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
  const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
  const unit = (a) => { const l = Math.hypot(a[0], a[1], a[2]); return [a[0] / l, a[1] / l, a[2] / l]; };
  function lookAt(eye, at, up) {
    const f = unit(sub(at, eye)), s = unit(cross(f, up)), u = cross(s, f);
    return [s[0], u[0], -f[0], 0, s[1], u[1], -f[1], 0, s[2], u[2], -f[2], 0, -dot(s, eye), -dot(u, eye), dot(f, eye), 1];
  }

  // Orbit controls about the target; until the first move the file's exact view is used.
  const cam = D.camera;
  const offset = sub(cam.eye, cam.target);
  const orbit = { moved: false, dist: Math.hypot(...offset), yaw: Math.atan2(offset[0], offset[2]),
    pitch: Math.asin(Math.max(-1, Math.min(1, offset[1] / Math.hypot(...offset)))) };
  function view() {
    if (!orbit.moved) return { view: cam.view, eye: cam.eye };
    const c = Math.cos(orbit.pitch);
    const eye = [0, 1, 2].map((i) => cam.target[i] + orbit.dist * [c * Math.sin(orbit.yaw), Math.sin(orbit.pitch), c * Math.cos(orbit.yaw)][i]);
    return { view: lookAt(eye, cam.target, [0, 1, 0]), eye };
  }
  canvas.addEventListener('pointerdown', (e) => canvas.setPointerCapture(e.pointerId));
  canvas.addEventListener('pointermove', (e) => {
    if (!canvas.hasPointerCapture(e.pointerId)) return;
    orbit.moved = true;
    orbit.yaw -= e.movementX * 0.008;
    orbit.pitch = Math.max(-1.55, Math.min(1.55, orbit.pitch + e.movementY * 0.008));
  });
  canvas.addEventListener('wheel', (e) => { e.preventDefault(); orbit.moved = true; orbit.dist *= Math.exp(e.deltaY * 0.001); }, { passive: false });
  window.addEventListener('keydown', (e) => { if (e.key === 'h' || e.key === 'H') hud.style.display = hud.style.display ? '' : 'none'; });
  if (new URLSearchParams(location.search).get('hud') === '0') hud.style.display = 'none';

  function checkLimits(gl) {
    const maxTex = gl.getParameter(gl.MAX_TEXTURE_SIZE);
    const big = D.textures.find((t) => t.width > maxTex || t.height > maxTex);
    if (big) throw new Error('a ' + big.width + 'x' + big.height + ' texture exceeds MAX_TEXTURE_SIZE ' + maxTex);
    const units = 2 + D.lightmaps.layers.length;
    const maxUnits = gl.getParameter(gl.MAX_TEXTURE_IMAGE_UNITS);
    if (units > maxUnits) throw new Error(units + ' texture units needed, MAX_TEXTURE_IMAGE_UNITS is ' + maxUnits);
  }

  function drawSurfaces(gl, s, programs, viewProj, eye, axis) {
    const f = D.frame;
    for (const d of D.draws) {
      const { p, u } = programs[d.program];
      gl.useProgram(p);
      gl.uniformMatrix4fv(u('u_model'), false, d.model);
      gl.uniformMatrix3fv(u('u_normalMatrix'), false, d.normalMatrix);
      gl.uniformMatrix4fv(u('u_viewProjection'), false, viewProj);
      gl.uniform3fv(u('u_eye'), eye);
      gl.uniform3fv(u('u_viewAxis'), axis);
      gl.uniform4fv(u('u_baseColorFactor'), d.baseColor);
      gl.uniform3fv(u('u_emissive'), d.emissive);
      gl.uniform1f(u('u_alphaCutoff'), d.alphaCutoff);
      gl.uniform1f(u('u_exposure'), Math.pow(2, f.exposureEv));
      gl.uniform1f(u('u_toneMap'), f.toneMap);
      gl.uniform3fv(u('u_ambient'), [0, 0, 0]); // a baked frame's ambient is in its bake
      gl.uniform1f(u('u_headlight'), f.headlight);
      if (d.uvTransform) gl.uniformMatrix3fv(u('u_baseUVTransform'), false, d.uvTransform);
      // Units: 0 base colour, 1 emission, 2 the baked layer, 3.. the mixed lights' layers.
      const bind = (unit, tex, name) => { gl.activeTexture(gl.TEXTURE0 + unit); gl.bindTexture(gl.TEXTURE_2D, tex); gl.uniform1i(u(name), unit); };
      bind(0, d.baseTexture === null ? s.white : s.textures[d.baseTexture], 'u_baseColorTexture');
      if (d.emissiveTexture !== null) bind(1, s.textures[d.emissiveTexture], 'u_emissiveTexture');
      if (d.lightmap) {
        D.lightmaps.layers.forEach((pages, k) => bind(2 + k, s.textures[pages[d.lightmap.page]], k ? 'u_layer' + k : 'u_lightmap'));
        gl.uniform1f(u('u_lightmapRange'), D.lightmaps.range);
        gl.uniform4fv(u('u_lightmapScaleOffset'), d.lightmap.scaleOffset);
      }
      if (d.cull) gl.enable(gl.CULL_FACE); else gl.disable(gl.CULL_FACE);
      gl.frontFace(d.frontCCW ? gl.CCW : gl.CW);
      for (const b of s.primitives[d.primitive]) {
        for (const [loc, value] of [[2, [0, 0, 0, 0]], [3, [0, 0, 0, 0]], [4, [1, 1, 1, 1]], [5, [0, 0, 0, 1]]]) {
          gl.disableVertexAttribArray(loc);
          gl.vertexAttrib4fv(loc, value);
        }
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

  function resolve(gl, s, w, h) {
    const f = D.frame;
    const { p, u } = s.programs[0];
    gl.bindFramebuffer(gl.FRAMEBUFFER, null);
    gl.viewport(0, 0, w, h);
    gl.disable(gl.DEPTH_TEST);
    gl.disable(gl.CULL_FACE);
    gl.useProgram(p);
    gl.activeTexture(gl.TEXTURE0);
    gl.bindTexture(gl.TEXTURE_2D, s.target.color);
    gl.uniform1i(u('u_scene'), 0);
    gl.uniform2f(u('u_size'), w, h);
    gl.uniform1f(u('u_exposureEv'), f.exposureEv);
    gl.uniform1f(u('u_toneMap'), f.toneMap);
    gl.uniform1f(u('u_output'), 0);
    gl.uniform4fv(u('u_background'), f.background);
    for (let loc = 1; loc < 8; loc++) gl.disableVertexAttribArray(loc);
    gl.bindBuffer(gl.ARRAY_BUFFER, s.triangle);
    gl.enableVertexAttribArray(0);
    gl.vertexAttribPointer(0, 2, gl.FLOAT, false, 0, 0);
    gl.drawArrays(gl.TRIANGLES, 0, 3);
  }

  function frame(gl, s) {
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
    const v = view();
    const viewProj = mul(perspective(cam.fovY, w / h, cam.near), v.view);
    gl.bindFramebuffer(gl.FRAMEBUFFER, s.target.fb);
    gl.viewport(0, 0, w, h);
    gl.colorMask(true, true, true, true);
    gl.depthMask(true);
    gl.disable(gl.BLEND);
    gl.clearColor(0, 0, 0, 0);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT | gl.STENCIL_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    gl.depthFunc(gl.LEQUAL);
    drawSurfaces(gl, s, s.programs, viewProj, v.eye, [-v.view[2], -v.view[6], -v.view[10]]);
    resolve(gl, s, w, h);
  }

  async function start() {
    if (!D || D.format !== 1) throw new Error('data.js is missing or from another kiln version');
    const gl = canvas.getContext('webgl', { antialias: false, depth: false, stencil: false, premultipliedAlpha: false });
    if (!gl) throw new Error('no WebGL: this browser or GPU offers no WebGL1 context');
    checkLimits(gl);
    const images = await Promise.all(D.textures.map(loadImage));
    const s = {
      programs: D.programs.map((r) => program(gl, r)),
      textures: D.textures.map((t, i) => texture(gl, t, images[i])),
      white: texture(gl, { sampler: { min: gl.LINEAR, mag: gl.LINEAR, wrapS: gl.CLAMP_TO_EDGE, wrapT: gl.CLAMP_TO_EDGE } },
        new ImageData(new Uint8ClampedArray([255, 255, 255, 255]), 1, 1)),
      primitives: D.primitives.map((p) => primitive(gl, p)),
      triangle: gl.createBuffer(),
      target: null,
    };
    gl.bindBuffer(gl.ARRAY_BUFFER, s.triangle);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array([-1, -1, 3, -1, -1, 3]), gl.STATIC_DRAW);
    let last = performance.now(), ms = 0;
    const tick = (now) => {
      if (failed) return;
      frame(gl, s);
      const err = gl.getError();
      if (err !== gl.NO_ERROR) throw new Error('GL error 0x' + err.toString(16) + ' while drawing');
      if (document.title === 'kiln: loading') document.title = 'kiln: ready';
      ms = ms ? ms * 0.9 + (now - last) * 0.1 : now - last;
      last = now;
      hud.textContent = ms.toFixed(1) + ' ms/frame  ' + canvas.width + 'x' + canvas.height + '  EV ' + D.frame.exposureEv.toFixed(2) + '  ' + s.target.format + ' target';
      requestAnimationFrame(tick);
    };
    requestAnimationFrame(tick);
  }

  start().catch((e) => fail(e.message));
})();
