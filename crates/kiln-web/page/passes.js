// GL resources and the passes: programs composed from kiln-render's recipes, textures,
// targets, render states, surface steps, the resolve and the exposure meter.
function program(gl, recipe) {
  const p = gl.createProgram();
  for (const [stage, type] of [['vertex', gl.VERTEX_SHADER], ['fragment', gl.FRAGMENT_SHADER]]) {
    const s = gl.createShader(type);
    // kiln_gl::compose_source's output: its header, then the chunks (each ends a line).
    gl.shaderSource(s, recipe.header[stage] + recipe[stage].map((c) => D.chunks[c]).join(''));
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

// A reflection probe's cube map (kiln_gl::TextureCube): every level's six faces as kiln web
// wrote them (cubed RGBM), from the first level that fits MAX_CUBE_MAP_TEXTURE_SIZE, clamped,
// trilinear. `images[k][f]` is level k's face f in GL's order.
function cubeTexture(gl, probe, images) {
  const max = gl.getParameter(gl.MAX_CUBE_MAP_TEXTURE_SIZE);
  const first = Math.max(0, Math.log2(probe.size) - Math.floor(Math.log2(max)));
  const tex = gl.createTexture();
  gl.bindTexture(gl.TEXTURE_CUBE_MAP, tex);
  gl.pixelStorei(gl.UNPACK_COLORSPACE_CONVERSION_WEBGL, gl.NONE);
  gl.pixelStorei(gl.UNPACK_PREMULTIPLY_ALPHA_WEBGL, false);
  images.slice(first).forEach((faces, k) => faces.forEach((img, f) => {
    gl.texImage2D(gl.TEXTURE_CUBE_MAP_POSITIVE_X + f, k, gl.RGBA, gl.RGBA, gl.UNSIGNED_BYTE, img);
  }));
  for (const [k, v] of [[gl.TEXTURE_MIN_FILTER, gl.LINEAR_MIPMAP_LINEAR], [gl.TEXTURE_MAG_FILTER, gl.LINEAR],
    [gl.TEXTURE_WRAP_S, gl.CLAMP_TO_EDGE], [gl.TEXTURE_WRAP_T, gl.CLAMP_TO_EDGE]]) gl.texParameteri(gl.TEXTURE_CUBE_MAP, k, v);
  return { tex, first, probe };
}

// environment.glsl's uniforms for a probe (kiln-render's set_environment).
function setEnvironment(gl, u, cube) {
  const p = cube.probe, box = p.box;
  gl.uniform4fv(u('u_probePosition'), [...p.position, p.range]);
  gl.uniform4fv(u('u_probeBoxMin'), box ? [...box[0], 1] : [0, 0, 0, 0]);
  gl.uniform4fv(u('u_probeBoxMax'), box ? [...box[1], p.levels.length - 1] : [0, 0, 0, p.levels.length - 1]);
  gl.uniform1f(u('u_probeFirstLevel'), cube.first);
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

// kiln-render's batches: streams, u16 indices and, for skins, the joints of the palette. A
// morphed batch keeps, per stream its targets displace (`geometry::batch_targets_json`), the
// base data and the displacements for the CPU's sum.
function primitive(gl, p) {
  return p.batches.map((b) => ({
    attributes: b.attributes.map(([loc, n, data]) => [loc, n, buffer(gl, gl.ARRAY_BUFFER, bytes(data))]),
    indices: buffer(gl, gl.ELEMENT_ARRAY_BUFFER, bytes(b.indices)),
    count: b.count,
    palette: b.palette,
    morph: b.morph && b.morph.map(([loc, renormalise, targets]) => {
      const [, n, data] = b.attributes.find(([l]) => l === loc);
      return { loc, n, renormalise, base: floats(data), targets: targets.map((d) => d && floats(d)) };
    }),
  }));
}

// A morphed draw's batches with its displaced streams summed on the CPU, as kiln-render sums
// them where no displacement fits as an attribute (the GLES2 minimums: kiln_scene's
// morphed_sum, normals and tangents renormalised, the tangent's w kept), rebuilt when its
// weights change.
function morphedBatches(gl, s, index, batches, weights) {
  const cache = s.morphed || (s.morphed = new Map());
  let m = cache.get(index);
  if (!m) {
    const own = (b, loc) => b.morph.some((stream) => stream.loc === loc);
    m = { weights: null, batches: batches.map((b) => ({ ...b, attributes: b.attributes.map(([loc, n, buf]) => [loc, n, own(b, loc) ? gl.createBuffer() : buf]) })) };
    cache.set(index, m);
  }
  if (m.weights && m.weights.length === weights.length && m.weights.every((w, i) => w === weights[i])) return m.batches;
  m.weights = weights.slice();
  batches.forEach((b, k) => {
    for (const { loc, n, renormalise, base, targets } of b.morph) {
      const sum = base.slice(), count = base.length / n;
      targets.forEach((delta, i) => {
        const w = weights[i] || 0;
        if (w === 0 || !delta) return;
        for (let v = 0; v < count; v++) for (let c = 0; c < 3; c++) sum[v * n + c] += w * delta[v * 3 + c];
      });
      if (renormalise) {
        for (let v = 0; v < count; v++) {
          const l = Math.hypot(sum[v * n], sum[v * n + 1], sum[v * n + 2]);
          for (let c = 0; c < 3; c++) sum[v * n + c] = l > 0 ? sum[v * n + c] / l : 0;
        }
      }
      const [, , buf] = m.batches[k].attributes.find(([l]) => l === loc);
      gl.bindBuffer(gl.ARRAY_BUFFER, buf);
      gl.bufferData(gl.ARRAY_BUFFER, sum, gl.DYNAMIC_DRAW);
    }
  });
  return m.batches;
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
    gl.uniform1f(u('u_exposure'), Math.pow(2, state.look.ev));
    gl.uniform1f(u('u_toneMap'), state.look.toneMap);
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
    it.layers.forEach((t, k) => bind(3 + k, s.textures[t], 'u_layers[' + k + ']'));
    // The material's normal, metal-roughness and occlusion textures and the lightmap's
    // direction and soft direction pages (the item's), on the units kiln-render gives this program (texture_units).
    for (const [sampler, unit, field] of D.programs[it.program[s.perPixel ? 0 : 1]].units) {
      if (field === 'environment') {
        // The item's reflection probe: its cube on the unit kiln-render gives it.
        const cube = s.cubes[it.reflection];
        gl.activeTexture(gl.TEXTURE0 + unit);
        gl.bindTexture(gl.TEXTURE_CUBE_MAP, cube.tex);
        gl.uniform1i(u(sampler), unit);
        setEnvironment(gl, u, cube);
        continue;
      }
      const itemOwn = field === 'directionMap' || field === 'softDirectionMap';
      bind(unit, s.textures[itemOwn ? it[field] : d[field]], sampler);
    }
    gl.uniform1f(u('u_normalScale'), d.normalScale);
    gl.uniform1f(u('u_metallic'), d.metallic);
    gl.uniform1f(u('u_roughness'), d.roughness);
    gl.uniform1f(u('u_occlusionStrength'), d.occlusionStrength);
    if (it.directionLight !== null) gl.uniform4fv(u('u_directionLight'), D.lights[it.directionLight].world);
    // The node's light from the probes (FrameCtx::probe_light), once per frame for all steps.
    if (it.probes) {
      const l = (f.probes || (f.probes = probeLight(f))).get(d.node) || NO_PROBE_LIGHT;
      gl.uniform3fv(u('u_sh[0]'), l.a);
      gl.uniform3fv(u('u_sh2[0]'), l.b);
      gl.uniform3fv(u('u_probeA'), l.ends[0]);
      gl.uniform3fv(u('u_probeB'), l.ends[1]);
    }
    // Directional programs turn each light's layer by that light (kiln-render's layer_lights).
    const layerLights = u('u_layerLights[0]');
    if (layerLights) gl.uniform4fv(layerLights, it.layerLights.flatMap((n) => (n === null ? [0, 0, 0, 0] : D.lights[n].world)));
    applyState(gl, step.state, d.cull, at.frontCCW);
    const batches = s.primitives[d.primitive];
    for (const b of at.weights ? morphedBatches(gl, s, it.draw, batches, at.weights) : batches) {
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

// The resolve: the accumulation target exposed and encoded into the canvas (output 0), or
// its meter (output 1: log2 luminance before exposure in 16 bits) into a small target. The
// final view's picture is drawn over the baked sky where the file has one (seen through
// `viewMatrix`), else over the background.
function resolve(gl, s, w, h, output, viewMatrix) {
  const f = D.frame;
  // One program per job (the picture per tone curve and background, the meter): no branches
  // on uniforms.
  const r = D.resolvePrograms, sky = !output && f.sky && state.mode.view === 'final';
  // Only the picture has a tone curve; the diffuse-light view is linear light (curve 0: none).
  const curve = state.mode.view === 'final' ? state.look.toneMap : 0;
  const { p, u } = s.programs[output ? r.meter : (sky ? r.pictureSky : r.picture)[curve]];
  gl.viewport(0, 0, w, h);
  applyState(gl, FULLSCREEN, false, true);
  gl.useProgram(p);
  gl.activeTexture(gl.TEXTURE0);
  gl.bindTexture(gl.TEXTURE_2D, s.target.color);
  gl.uniform1i(u('u_scene'), 0);
  // The meter's pixels sample the accumulation at their own centres, one in every few.
  gl.uniform2f(u('u_size'), w, h);
  gl.uniform1f(u('u_exposureEv'), state.look.ev);
  if (output) gl.uniform1f(u('u_output'), output);
  gl.uniform4fv(u('u_background'), f.background);
  if (sky) {
    // kiln_render's SkyView: the view matrix's rows are the camera's axes.
    const v = viewMatrix, t = Math.tan(cam.fovY / 2), e = Math.pow(2, state.look.ev);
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
  // The EV by kiln-exposure's rule (ev_from_meter, in the volume module): the picture's, or
  // the linear views' (the diffuse-light view) without a curve.
  const px = s.meter.pixels, picture = state.mode.view === 'final' ? 1 : 0;
  const ev = withArrays([px], (p) => volumeModule.meter_ev(p, px.length, state.look.ev, picture));
  return Number.isNaN(ev) ? null : ev;
}

