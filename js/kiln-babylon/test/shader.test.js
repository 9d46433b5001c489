// node --test: the PBR shader code the extension's material plugin relies on is Babylon's.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';

const core = new URL('../node_modules/@babylonjs/core/Shaders/', import.meta.url);
const read = (f) => readFileSync(new URL(f, core), 'utf8');

test('the base albedo is known before the lightmap and added as radiance after the lights', () => {
  const pbr = read('pbr.fragment.js');
  const albedo = pbr.indexOf('vec3 surfaceAlbedo=albedoOpacityOut.surfaceAlbedo;');
  const before = pbr.indexOf('#define CUSTOM_FRAGMENT_BEFORE_LIGHTS');
  const reflectivity = pbr.indexOf('surfaceAlbedo=reflectivityOut.surfaceAlbedo;');
  const composition = pbr.indexOf('#define CUSTOM_FRAGMENT_BEFORE_FINALCOLORCOMPOSITION');
  assert.ok(albedo > 0 && albedo < before && before < reflectivity && reflectivity < composition, 'injection points in order');
  const final = read('ShadersInclude/pbrBlockFinalColorComposition.js');
  assert.match(final, /#ifdef USELIGHTMAPASSHADOWMAP[\s\S]*#else\nfinalColor\.rgb\+=lightmapColor\.rgb;/);
  assert.match(read('ShadersInclude/pbrBlockLightmapInit.js'), /lightmapColor\.rgb\*=vLightmapInfos\.y;/);
});
