// ?glb=URL&size=WxH&eye=X,Y,Z&target=X,Y,Z&up=X,Y,Z&fov=DEG&near=N&ev=EV[&prefer=ext][&plugin=0]
// The title says how it went: "kiln-three: ok lightmapped=N" or "kiln-three: error ...".
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { KilnLightmapsPlugin } from 'kiln-three';

const q = new URLSearchParams(location.search);
const vec = (name, fallback) => (q.get(name) ?? fallback).split(',').map(Number);
try {
  const [w, h] = q.get('size').split('x').map(Number);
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
  // ?plugin=0 draws the file as three.js alone does (the test's proof that it can fail).
  if (q.get('plugin') !== '0') loader.register((parser) => new KilnLightmapsPlugin(parser, { prefer: q.get('prefer') ?? 'rgbm' }));
  const gltf = await loader.loadAsync(q.get('glb'));

  // kiln's camera contract: a look-at from eye to target with up, vertical fov, near plane.
  const camera = new THREE.PerspectiveCamera(Number(q.get('fov')), w / h, Number(q.get('near')), 1e5);
  camera.position.fromArray(vec('eye'));
  camera.up.fromArray(vec('up', '0,1,0'));
  camera.lookAt(new THREE.Vector3().fromArray(vec('target')));
  renderer.render(gltf.scene, camera);
  const kiln = gltf.userData.kiln ?? {};
  document.title = shaderError ? `kiln-three: error ${shaderError}`
    : `kiln-three: ok lightmapped=${kiln.lightmapped} errors=${(kiln.errors ?? []).length}`;
} catch (e) {
  document.title = `kiln-three: error ${e.message}`;
}
fetch('/done').catch(() => {});
