// kiln-lightmaps: reads what `kiln bake` puts into a glTF file (docs/FORMAT.md), for any
// engine. Engine plugins (kiln-three, kiln-babylon) turn its answers into their materials.
//
// A lightmap texel holds E/π (linear): the value that multiplies a surface's albedo to give
// the light it returns. Pages come out normalised, texel = E/π / scale, so that an engine
// whose lightmap is irradiance E (three.js) multiplies by π·scale and one whose lightmap is
// E/π times albedo by scale.

/** kiln's own extension (RGBM, every layer) and the draft one (one 8-bit map per page). */
export const KILN = 'KILN_lightmaps';
export const EXT = 'EXT_lightmap';
/** The `KILN_lightmaps` version this package reads. */
export const KILN_VERSION = 1;

const PNG_SIGNATURE = [137, 80, 78, 71, 13, 10, 26, 10];

async function inflate(bytes) {
  const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('deflate'));
  return new Uint8Array(await new Response(stream).arrayBuffer());
}

function paeth(a, b, c) {
  const p = a + b - c;
  const pa = Math.abs(p - a);
  const pb = Math.abs(p - b);
  const pc = Math.abs(p - c);
  return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
}

/**
 * Decodes an 8-bit RGB or RGBA, non-interlaced PNG (what kiln writes) to its bytes exactly as
 * stored: no colour management, no premultiplication (a browser's image decoding would
 * premultiply RGBM's alpha and lose the colour of dim texels). Returns
 * `{ width, height, channels, data }`; throws on anything else or on corrupt data.
 */
export async function decodePng(bytes) {
  const b = bytes instanceof Uint8Array ? bytes : new Uint8Array(bytes);
  if (b.length < 8 || PNG_SIGNATURE.some((v, i) => b[i] !== v)) throw new Error('not a PNG');
  const view = new DataView(b.buffer, b.byteOffset, b.byteLength);
  let width = 0, height = 0, channels = 0;
  const idat = [];
  for (let at = 8; at + 8 <= b.length;) {
    const length = view.getUint32(at);
    const type = String.fromCharCode(b[at + 4], b[at + 5], b[at + 6], b[at + 7]);
    const data = b.subarray(at + 8, at + 8 + length);
    if (data.length !== length) throw new Error(`PNG chunk ${type} runs past the end`);
    if (type === 'IHDR') {
      width = view.getUint32(at + 8);
      height = view.getUint32(at + 12);
      const [depth, colour, , , interlace] = data.subarray(8, 13);
      channels = { 2: 3, 6: 4 }[colour] ?? 0;
      if (depth !== 8 || !channels || interlace !== 0) {
        throw new Error(`PNG of bit depth ${depth}, colour type ${colour}, interlace ${interlace}: kiln writes 8-bit RGB(A), not interlaced`);
      }
    } else if (type === 'IDAT') {
      idat.push(data);
    } else if (type === 'IEND') {
      break;
    }
    at += 12 + length;
  }
  if (!width || !height || !idat.length) throw new Error('PNG without IHDR or IDAT');
  const raw = await inflate(new Uint8Array(await new Blob(idat).arrayBuffer()));
  const stride = width * channels;
  if (raw.length < (stride + 1) * height) throw new Error('PNG data shorter than its size');
  const out = new Uint8Array(stride * height);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)];
    const src = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    const row = y * stride;
    for (let x = 0; x < stride; x++) {
      const a = x >= channels ? out[row + x - channels] : 0;
      const up = y > 0 ? out[row - stride + x] : 0;
      const c = x >= channels && y > 0 ? out[row - stride + x - channels] : 0;
      const v = src[x];
      switch (filter) {
        case 0: out[row + x] = v; break;
        case 1: out[row + x] = v + a; break;
        case 2: out[row + x] = v + up; break;
        case 3: out[row + x] = v + ((a + up) >> 1); break;
        case 4: out[row + x] = v + paeth(a, up, c); break;
        default: throw new Error(`PNG row ${y} has filter ${filter}`);
      }
    }
  }
  return { width, height, channels, data: out };
}

/** Adds the E/π of RGBM bytes (docs/FORMAT.md: rgb · a · R) into `sum` (RGB floats). */
export function addRgbm(rgba, range, sum) {
  const k = range / (255 * 255);
  for (let i = 0, j = 0; j < sum.length; i += 4, j += 3) {
    const m = rgba[i + 3] * k;
    sum[j] += rgba[i] * m;
    sum[j + 1] += rgba[i + 1] * m;
    sum[j + 2] += rgba[i + 2] * m;
  }
}

/** IEEE half-float bits of `v` (round to nearest even; overflow to infinity). */
export function toHalf(v) {
  const f = new Float32Array([v]);
  const x = new Uint32Array(f.buffer)[0];
  const sign = (x >>> 16) & 0x8000;
  const exp = (x >>> 23) & 0xff;
  let mant = x & 0x7fffff;
  if (exp === 0xff) return sign | 0x7c00 | (mant ? 0x200 : 0);
  let e = exp - 127 + 15;
  if (e >= 0x1f) return sign | 0x7c00;
  if (e <= 0) {
    if (e < -10) return sign;
    mant |= 0x800000;
    const shift = 14 - e;
    let h = mant >>> shift;
    const rest = mant & ((1 << shift) - 1), half = 1 << (shift - 1);
    if (rest > half || (rest === half && (h & 1))) h++;
    return sign | h;
  }
  let h = (e << 10) | (mant >>> 13);
  const rest = mant & 0x1fff;
  if (rest > 0x1000 || (rest === 0x1000 && (h & 1))) h++;
  return sign | h;
}

/**
 * The light instances of the shown scene as kiln numbers them (FORMAT.md, "Light
 * numbering"): nodes reachable from the scene's roots that carry a KHR_lights_punctual
 * light, in node order, each `{ node, light, mode }`; the mode is the bake's
 * (`KILN_lightmaps.lightModes`), else the light's `light_mode` extra, else "mixed".
 */
export function lightInstances(json) {
  const nodes = json.nodes ?? [];
  const scene = json.scenes?.[json.scene ?? 0];
  const reached = new Set();
  const stack = [...(scene?.nodes ?? [])];
  while (stack.length) {
    const n = stack.pop();
    if (reached.has(n) || !nodes[n]) continue;
    reached.add(n);
    stack.push(...(nodes[n].children ?? []));
  }
  const defs = json.extensions?.KHR_lights_punctual?.lights ?? [];
  const modes = json.extensions?.[KILN]?.lightModes ?? [];
  return [...reached].sort((a, b) => a - b)
    .filter((n) => nodes[n].extensions?.KHR_lights_punctual?.light !== undefined)
    .map((node, i) => {
      const light = nodes[node].extensions.KHR_lights_punctual.light;
      return { node, light, mode: modes[i] ?? defs[light]?.extras?.light_mode ?? 'mixed' };
    });
}

/**
 * The static light of a `KILN_lightmaps` bake, per page: every layer decoded and summed (the
 * baked layer and each mixed light's direct light), normalised by the page's brightest
 * channel. `imageBytes(i)` resolves glTF image i's encoded bytes. Returns `null` when the file
 * has no such extension or one of another version (with a console error naming it), else
 * `{ pages, placements, errors }`: `pages[p]` is `{ width, height, scale, rgba }` (Float32
 * RGBA, alpha 1, texel = E/π / scale, row 0 = v 0) or `null` when its images would not
 * decode (`errors` says why: that page's materials get no lightmap); `placements` maps a node
 * index to `{ page, scaleOffset }`. `layers: 'baked'` sums the baked layer alone, leaving out
 * the mixed lights' direct light (for an engine that draws the mixed lights on static surfaces
 * itself, with its own shadows).
 */
export async function readKilnBake(json, imageBytes, log = console, { layers: which = 'all' } = {}) {
  const ext = json.extensions?.[KILN];
  if (!ext) return null;
  if (ext.version !== KILN_VERSION) {
    log.error(`kiln: ${KILN} version ${ext.version} is not one this plugin reads (${KILN_VERSION}); drawing the file without its lightmaps. Update the plugin.`);
    return null;
  }
  const errors = [];
  const pages = await Promise.all((ext.pages ?? []).map(async ({ width, height }, p) => {
    try {
      const sum = new Float32Array(width * height * 3);
      for (const layer of ext.layers ?? []) {
        if (which === 'baked' && layer.kind !== 'baked') continue;
        const png = await decodePng(await imageBytes(layer.images[p]));
        if (png.width !== width || png.height !== height || png.channels !== 4) {
          throw new Error(`image ${layer.images[p]} is ${png.width}x${png.height}x${png.channels}, not the page's ${width}x${height} RGBA`);
        }
        addRgbm(png.data, layer.range ?? ext.encoding.range, sum);
      }
      let scale = 0;
      for (const v of sum) if (Number.isFinite(v) && v > scale) scale = v;
      if (!(scale > 1e-6)) scale = 1;
      const rgba = new Float32Array(width * height * 4);
      for (let i = 0, j = 0; j < sum.length; i += 4, j += 3) {
        rgba[i] = sum[j] / scale;
        rgba[i + 1] = sum[j + 1] / scale;
        rgba[i + 2] = sum[j + 2] / scale;
        rgba[i + 3] = 1;
      }
      return { width, height, scale, rgba };
    } catch (e) {
      const why = `kiln: lightmap page ${p} does not decode (${e.message}); its surfaces are drawn without a lightmap`;
      log.error(why);
      errors.push(why);
      return null;
    }
  }));
  const placements = new Map();
  (json.nodes ?? []).forEach((node, i) => {
    const at = node.extensions?.[KILN];
    if (at) placements.set(i, { page: at.page, scaleOffset: at.scaleOffset });
  });
  return { pages, placements, errors };
}

/**
 * A material's `EXT_lightmap`: `{ texture, texCoord, intensity, offset, scale }` (offset and
 * scale from the texture info's KHR_texture_transform, else identity), or `null`. The
 * texture's bytes are linear; byte / 255 · intensity is the irradiance E.
 */
export function extLightmap(json, materialIndex) {
  const e = json.materials?.[materialIndex]?.extensions?.[EXT];
  if (!e || !Number.isInteger(e.index)) return null;
  const t = e.extensions?.KHR_texture_transform ?? {};
  return {
    texture: e.index,
    texCoord: e.texCoord ?? 0,
    intensity: e.intensity ?? 1,
    offset: t.offset ?? [0, 0],
    scale: t.scale ?? [1, 1],
  };
}

/** Blender's lumens per watt (kiln-scene's BLENDER_LUMENS_PER_WATT). */
export const BLENDER_LUMENS_PER_WATT = 683;

/**
 * The factor kiln multiplies every material's emission by, as kiln's importer reads the file
 * (DESIGN.md, "Light units"): Blender's exporter in its physical mode writes lights in lux and
 * candela (watts times 683) but emission in watts, so kiln brings emission to the lights'
 * units, as Blender shows the scene: 683 for a file whose generator is Blender's exporter
 * with a light brighter than 100 and an emissive material, else 1.
 */
export function emissionScale(json) {
  const fromBlender = (json.asset?.generator ?? '').startsWith('Khronos glTF Blender I/O');
  const lights = json.extensions?.KHR_lights_punctual?.lights ?? [];
  const photometric = lights.some((l) => (l.intensity ?? 1) * Math.max(...(l.color ?? [1, 1, 1])) > 100);
  const emits = (json.materials ?? []).some((m) => Math.max(...(m.emissiveFactor ?? [0, 0, 0])) > 0);
  return fromBlender && photometric && emits ? BLENDER_LUMENS_PER_WATT : 1;
}
