// node --test: the parts of the plugin that need no GPU, against three.js 0.187 itself.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { DirectionalLight, Group, PerspectiveCamera, PointLight, ShaderLib, SpotLight, UniformsUtils } from 'three';
import { lightMasks, patchShader } from '../index.js';

test("the lightmapped shader adds the lightmap as Lambertian diffuse and masks the bake's lights", () => {
  const shader = { uniforms: UniformsUtils.clone(ShaderLib.physical.uniforms), vertexShader: ShaderLib.physical.vertexShader,
    fragmentShader: ShaderLib.physical.fragmentShader };
  const masks = { kilnDirMask: { value: [1] }, kilnPointMask: { value: [0] }, kilnSpotMask: { value: [] } };
  patchShader(shader, masks);
  const f = shader.fragmentShader;
  assert.ok(!f.includes('#include <lights_fragment_maps>') && !f.includes('#include <lights_fragment_begin>'));
  assert.ok(f.includes('kilnLightMap = lightMapIrradiance;') && !f.includes('irradiance += lightMapIrradiance;'));
  assert.ok(f.includes('reflectedLight.indirectDiffuse += kilnLightMap * BRDF_Lambert( diffuseColor.rgb );'));
  for (const [colour, mask] of [['directionalLight', 'kilnDirMask'], ['pointLight', 'kilnPointMask'], ['spotLight', 'kilnSpotMask']]) {
    assert.ok(f.includes(`${colour}.color *= ${mask}[ i ];`), `${mask} applied`);
    assert.equal(shader.uniforms[mask], masks[mask]);
  }
});

test("lights are masked in three's own order: shadow casters first, then by type", () => {
  const scene = new Group();
  const point = new PointLight();
  point.userData.kilnBakedOnStatics = true;
  const shadowPoint = new PointLight();
  shadowPoint.castShadow = true;
  const sun = new DirectionalLight();
  sun.userData.kilnBakedOnStatics = true;
  const hidden = new SpotLight();
  hidden.visible = false;
  scene.add(point, sun, shadowPoint, hidden);
  assert.deepEqual(lightMasks(scene, new PerspectiveCamera()), [[0], [1, 0], []]);
});
