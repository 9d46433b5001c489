// node --test: the engine-free core against independent references (PNGs made with node's
// zlib under every row filter, half floats from their definition, FORMAT.md's rules).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { deflateSync, crc32 } from 'node:zlib';
import { addRgbm, decodePng, emissionScale, lightInstances, readKilnBake, toHalf } from '../index.js';

function chunk(type, data) {
  const out = Buffer.alloc(12 + data.length);
  out.writeUInt32BE(data.length, 0);
  out.write(type, 4, 'latin1');
  data.copy(out, 8);
  const crc = typeof crc32 === 'function' ? crc32(out.subarray(4, 8 + data.length)) : 0;
  out.writeUInt32BE(crc >>> 0, 8 + data.length);
  return out;
}

/** A PNG of `pixels` (width x height x channels bytes), row y filtered with filters[y % 5]. */
function png(width, height, channels, pixels, filters = [0, 1, 2, 3, 4]) {
  const stride = width * channels;
  const raw = Buffer.alloc((stride + 1) * height);
  const paeth = (a, b, c) => {
    const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
    return pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
  };
  for (let y = 0; y < height; y++) {
    const f = filters[y % filters.length];
    raw[y * (stride + 1)] = f;
    for (let x = 0; x < stride; x++) {
      const v = pixels[y * stride + x];
      const a = x >= channels ? pixels[y * stride + x - channels] : 0;
      const b = y > 0 ? pixels[(y - 1) * stride + x] : 0;
      const c = x >= channels && y > 0 ? pixels[(y - 1) * stride + x - channels] : 0;
      const pred = [0, a, b, (a + b) >> 1, paeth(a, b, c)][f];
      raw[y * (stride + 1) + 1 + x] = (v - pred) & 255;
    }
  }
  const ihdr = Buffer.alloc(13);
  ihdr.writeUInt32BE(width, 0);
  ihdr.writeUInt32BE(height, 4);
  ihdr[8] = 8;
  ihdr[9] = channels === 4 ? 6 : 2;
  const z = deflateSync(raw);
  // Two IDAT chunks, as encoders split long data.
  const half = z.length >> 1;
  return new Uint8Array(Buffer.concat([Buffer.from([137, 80, 78, 71, 13, 10, 26, 10]), chunk('IHDR', ihdr),
    chunk('IDAT', z.subarray(0, half)), chunk('IDAT', z.subarray(half)), chunk('IEND', Buffer.alloc(0))]));
}

function noise(n, seed) {
  const out = new Uint8Array(n);
  let s = seed;
  for (let i = 0; i < n; i++) {
    s = (s * 1103515245 + 12345) >>> 0;
    out[i] = s >>> 24;
  }
  return out;
}

test('PNGs decode to their stored bytes under every row filter', async () => {
  for (const channels of [3, 4]) {
    const [w, h] = [13, 11];
    const pixels = noise(w * h * channels, channels);
    for (const filters of [[0], [1], [2], [3], [4], [0, 1, 2, 3, 4]]) {
      const got = await decodePng(png(w, h, channels, pixels, filters));
      assert.deepEqual([got.width, got.height, got.channels], [w, h, channels]);
      assert.deepEqual(got.data, pixels, `filters ${filters}`);
    }
  }
});

test('corrupt and unsupported PNGs are refused', async () => {
  const good = png(4, 4, 4, noise(64, 9));
  await assert.rejects(decodePng(good.subarray(0, 40)), /PNG|chunk|end|deflate|unexpected/i);
  await assert.rejects(decodePng(new Uint8Array([1, 2, 3, 4, 5, 6, 7, 8, 9])), /not a PNG/);
  const gray = png(4, 4, 4, noise(64, 9));
  gray[8 + 8 + 9] = 0; // colour type 0 (grey) in IHDR
  await assert.rejects(decodePng(gray), /colour type 0/);
});

test('half floats round to nearest even, from their definition', () => {
  const value = (h) => {
    const e = (h >> 10) & 31, m = h & 1023, s = h & 0x8000 ? -1 : 1;
    if (e === 0) return s * m * 2 ** -24;
    if (e === 31) return m ? NaN : s * Infinity;
    return s * (1 + m / 1024) * 2 ** (e - 15);
  };
  assert.equal(toHalf(1), 0x3c00);
  assert.equal(toHalf(-2), 0xc000);
  assert.equal(toHalf(65504), 0x7bff);
  assert.equal(toHalf(1e6), 0x7c00);
  assert.equal(toHalf(0), 0);
  // Every value is within half a unit in the last place of the nearest half.
  for (let i = 0; i < 20000; i++) {
    const v = Math.exp((i / 20000) * 30 - 20) * (i % 2 ? 1 : -1);
    const h = value(toHalf(v));
    const ulp = Math.max(2 ** -24, 2 ** (Math.floor(Math.log2(Math.abs(v))) - 10));
    assert.ok(Math.abs(h - v) <= ulp / 2 + 1e-12 * Math.abs(v), `${v} -> ${h}`);
  }
});

test('RGBM decodes as FORMAT.md says: rgb x a x R', () => {
  const sum = new Float32Array(3);
  addRgbm(new Uint8Array([255, 128, 0, 51]), 10, sum);
  const m = (51 / 255) * 10;
  assert.deepEqual([...sum].map((v) => +v.toFixed(5)), [m, (128 / 255) * m, 0].map((v) => +v.toFixed(5)));
});

test('lights are numbered as kiln numbers them, with the bake modes first', () => {
  const json = {
    scene: 0,
    scenes: [{ nodes: [3, 0] }],
    nodes: [{ children: [2] }, { extensions: { KHR_lights_punctual: { light: 0 } } }, { extensions: { KHR_lights_punctual: { light: 1 } } },
      { extensions: { KHR_lights_punctual: { light: 0 } } }],
    extensions: { KHR_lights_punctual: { lights: [{ extras: { light_mode: 'dynamic' } }, {}] }, KILN_lightmaps: { lightModes: ['baked'] } },
  };
  // Node 1 is not in the scene; nodes 2 and 3 are, in node order.
  assert.deepEqual(lightInstances(json), [{ node: 2, light: 1, mode: 'baked' }, { node: 3, light: 0, mode: 'dynamic' }]);
});

test('another KILN_lightmaps version and a corrupt page are refused with a console error that names them', async () => {
  const errors = [];
  const log = { error: (m) => errors.push(m) };
  assert.equal(await readKilnBake({ extensions: { KILN_lightmaps: { version: 2 } } }, null, log), null);
  assert.match(errors[0], /KILN_lightmaps version 2 is not one this plugin reads \(1\)/);
  const json = {
    nodes: [{ mesh: 0, extensions: { KILN_lightmaps: { page: 1, scaleOffset: [1, 1, 0, 0] } } }],
    extensions: { KILN_lightmaps: { version: 1, encoding: { type: 'RGBM', range: 4 }, pages: [{ width: 2, height: 1 }, { width: 2, height: 1 }],
      layers: [{ kind: 'baked', images: [0, 1], range: 4 }] } },
  };
  const images = [png(2, 1, 4, new Uint8Array([255, 0, 0, 255, 0, 255, 0, 128])), new Uint8Array([1, 2, 3])];
  const bake = await readKilnBake(json, async (i) => images[i], log);
  assert.equal(bake.pages[1], null);
  assert.match(errors[1], /lightmap page 1 does not decode/);
  assert.equal(bake.pages[0].scale, 4);
  assert.deepEqual([...bake.pages[0].rgba], [...new Float32Array([1, 0, 0, 1, 0, 128 / 255, 0, 1])]);
  assert.deepEqual(bake.placements.get(0), { page: 1, scaleOffset: [1, 1, 0, 0] });
});

test("layers: 'baked' sums the baked layer alone, leaving the mixed lights' direct light out", async () => {
  const json = {
    extensions: { KILN_lightmaps: { version: 1, encoding: { type: 'RGBM', range: 4 }, pages: [{ width: 1, height: 1 }],
      layers: [{ kind: 'baked', images: [0], range: 4 }, { kind: 'light', light: 0, images: [1], range: 4 }] } },
  };
  const images = [png(1, 1, 4, new Uint8Array([255, 0, 0, 255])), png(1, 1, 4, new Uint8Array([0, 255, 0, 255]))];
  const all = await readKilnBake(json, async (i) => images[i]);
  const baked = await readKilnBake(json, async (i) => images[i], console, { layers: 'baked' });
  // Every layer: red 4 plus green 4; the baked layer alone: red 4.
  assert.deepEqual([all.pages[0].scale, ...all.pages[0].rgba], [4, 1, 1, 0, 1]);
  assert.deepEqual([baked.pages[0].scale, ...baked.pages[0].rgba], [4, 1, 0, 0, 1]);
});

test("Blender's emission is brought to its lights' units as kiln's importer does", () => {
  const blender = { asset: { generator: 'Khronos glTF Blender I/O v3.4.50' }, materials: [{ emissiveFactor: [1, 0, 0] }],
    extensions: { KHR_lights_punctual: { lights: [{ intensity: 2732 }] } } };
  assert.equal(emissionScale(blender), 683);
  assert.equal(emissionScale({ ...blender, asset: { generator: 'kiln' } }), 1);
  assert.equal(emissionScale({ ...blender, extensions: { KHR_lights_punctual: { lights: [{ intensity: 50 }] } } }), 1);
});
