// ?glb=URL&size=WxH&eye=X,Y,Z&target=X,Y,Z&up=X,Y,Z&fov=DEG&near=N&ev=EV&variants=rgbm,ext,none
// Draws the file once per variant, one under the other, each W x H: through the extension from
// KILN_lightmaps (rgbm) or EXT_lightmap (ext), or without it (none: the test's proof that it
// can fail). The title says how it went: "kiln-babylon: ok rgbm:16:0 ..." (variant:lightmapped
// primitives:console errors the plugin logged) or "kiln-babylon: error ...".
import { logged } from './logged.js';
import { Engine } from '@babylonjs/core/Engines/engine.js';
import { Scene } from '@babylonjs/core/scene.js';
import { UniversalCamera } from '@babylonjs/core/Cameras/universalCamera.js';
import { Vector3 } from '@babylonjs/core/Maths/math.vector.js';
import { Color4 } from '@babylonjs/core/Maths/math.color.js';
import { ImageProcessingConfiguration } from '@babylonjs/core/Materials/imageProcessingConfiguration.js';
import { AppendSceneAsync } from '@babylonjs/core/Loading/sceneLoader.js';
import '@babylonjs/core/Loading/loadingScreen.js';
import '@babylonjs/loaders/glTF/2.0/index.js';
import { registerKilnLightmaps, KILN } from 'kiln-babylon';

const q = new URLSearchParams(location.search);
const vec = (name, fallback) => Vector3.FromArray((q.get(name) ?? fallback).split(',').map(Number));

async function draw(variant, w, h) {
  const before = logged.length;
  const canvas = document.createElement('canvas');
  canvas.style.width = `${w}px`;
  canvas.style.height = `${h}px`;
  document.body.appendChild(canvas);
  const engine = new Engine(canvas, false, { preserveDrawingBuffer: true, stencil: true, useExactSrgbConversions: true });
  engine.setSize(w, h);
  const scene = new Scene(engine);
  scene.useRightHandedSystem = true; // glTF's axes, so the camera takes kiln's numbers as they are
  scene.clearColor = new Color4(0, 0, 0, 1);
  const ip = scene.imageProcessingConfiguration;
  ip.toneMappingEnabled = true;
  ip.toneMappingType = ImageProcessingConfiguration.TONEMAPPING_KHR_PBR_NEUTRAL;
  ip.exposure = 2 ** Number(q.get('ev'));

  const options = variant === 'none' ? { enabled: false } : { prefer: variant };
  await AppendSceneAsync(q.get('glb'), scene, { pluginOptions: { gltf: { extensionOptions: { [KILN]: options } } } });

  // kiln's camera contract: a look-at from eye to target with up, vertical fov, near plane.
  const camera = new UniversalCamera('kiln', vec('eye'), scene);
  camera.upVector = vec('up', '0,1,0');
  camera.setTarget(vec('target'));
  camera.fov = (Number(q.get('fov')) * Math.PI) / 180;
  camera.fovMode = UniversalCamera.FOVMODE_VERTICAL_FIXED;
  camera.minZ = Number(q.get('near'));
  camera.maxZ = 1e5;
  scene.activeCamera = camera;
  await scene.whenReadyAsync();
  scene.render();
  const kiln = scene.metadata?.kiln ?? { lightmapped: 0 };
  return `${variant}:${kiln.lightmapped}:${logged.length - before}`;
}

try {
  registerKilnLightmaps();
  const [w, h] = q.get('size').split('x').map(Number);
  const done = [];
  for (const variant of (q.get('variants') ?? 'rgbm').split(',')) done.push(await draw(variant, w, h));
  document.body.dataset.errors = logged.join(' | ');
  document.title = `kiln-babylon: ok ${done.join(' ')}`;
} catch (e) {
  document.title = `kiln-babylon: error ${e?.message ?? e}`;
  console.error(e);
}
fetch('/done').catch(() => {});
