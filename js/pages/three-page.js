// ?glb=URL&size=WxH&eye=X,Y,Z&target=X,Y,Z&up=X,Y,Z&fov=DEG&near=N&ev=EV&variants=rgbm,ext,none
// Draws the file once per variant, one under the other, each W x H: through the plugin from
// KILN_lightmaps (rgbm) or EXT_lightmap (ext), or without it (none: the test's proof that it
// can fail). The title says how it went: "kiln-three: ok rgbm:16:0 ..." (variant:lightmapped
// primitives:console errors the plugin logged) or "kiln-three: error ...".
import { logged } from './logged.js';
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { KilnLightmapsPlugin } from 'kiln-three';

const q = new URLSearchParams(location.search);
const vec = (name, fallback) => (q.get(name) ?? fallback).split(',').map(Number);

async function draw(variant, w, h) {
  const before = logged.length;
  const renderer = new THREE.WebGLRenderer({ antialias: false, preserveDrawingBuffer: true });
  let shaderError = null;
  renderer.debug.onShaderError = (gl, program, vs, fs) => { shaderError = gl.getShaderInfoLog(fs) || gl.getShaderInfoLog(vs) || gl.getProgramInfoLog(program); };
  renderer.setPixelRatio(1);
  renderer.setSize(w, h);
  renderer.toneMapping = THREE.NeutralToneMapping;
  renderer.toneMappingExposure = 2 ** Number(q.get('ev'));
  renderer.setClearColor(0x000000, 1);
  document.body.appendChild(renderer.domElement);

  const loader = new GLTFLoader();
  if (variant !== 'none') loader.register((parser) => new KilnLightmapsPlugin(parser, { prefer: variant }));
  const gltf = await loader.loadAsync(q.get('glb'));

  // kiln's camera contract: a look-at from eye to target with up, vertical fov, near plane.
  const camera = new THREE.PerspectiveCamera(Number(q.get('fov')), w / h, Number(q.get('near')), 1e5);
  camera.position.fromArray(vec('eye'));
  camera.up.fromArray(vec('up', '0,1,0'));
  camera.lookAt(new THREE.Vector3().fromArray(vec('target')));
  renderer.render(gltf.scene, camera);
  if (shaderError) throw new Error(shaderError);
  const kiln = gltf.userData.kiln ?? { lightmapped: 0 };
  return `${variant}:${kiln.lightmapped}:${logged.length - before}`;
}

try {
  const [w, h] = q.get('size').split('x').map(Number);
  const done = [];
  for (const variant of (q.get('variants') ?? 'rgbm').split(',')) done.push(await draw(variant, w, h));
  document.body.dataset.errors = logged.join(' | ');
  document.title = `kiln-three: ok ${done.join(' ')}`;
} catch (e) {
  document.title = `kiln-three: error ${e?.message ?? e}`;
}
fetch('/done').catch(() => {});
