// ?world=URL&walker=URL&size=WxH&eye=X,Y,Z&target=X,Y,Z&fov=DEG&near=N&ev=EV&walkers=X,Z,YAW,T;...
// The three.js side of `kiln bench --suite web`: the baked world through kiln-three, its
// mixed lights lighting every surface live (`mixed: 'live'`: the statics' lightmap holds the
// baked layer alone) so that their PCF shadow maps (1024x1024, one cube per point light, which
// every mesh casts into) put the walkers' shadows on the floor and walls as kiln's stencil
// volumes do, and the pillars' as kiln's lightmaps hold them; the walker's glTF
// cloned once per walker (a SkinnedMesh each, skinned on the GPU), placed at X, Z turned YAW
// degrees, playing its "walk" clip looped from T seconds. NeutralToneMapping at 2^EV, a
// camera by kiln's camera contract, nothing else. The title says "three: drawing" once it
// draws, "three: error ..." on failure; the frame timer does the rest.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { clone } from 'three/addons/utils/SkeletonUtils.js';
import { KilnLightmapsPlugin } from 'kiln-three';

const q = new URLSearchParams(location.search);
const vec = (name, fallback) => (q.get(name) ?? fallback).split(',').map(Number);

async function start() {
  const [w, h] = q.get('size').split('x').map(Number);
  const renderer = new THREE.WebGLRenderer({ antialias: false });
  renderer.setPixelRatio(1);
  renderer.setSize(w, h);
  renderer.toneMapping = THREE.NeutralToneMapping;
  renderer.toneMappingExposure = 2 ** Number(q.get('ev'));
  renderer.setClearColor(0x000000, 1);
  renderer.shadowMap.enabled = true;
  renderer.shadowMap.type = THREE.PCFShadowMap;
  document.body.appendChild(renderer.domElement);

  const loader = new GLTFLoader();
  loader.register((parser) => new KilnLightmapsPlugin(parser, { mixed: 'live' }));
  const [world, walker] = await Promise.all([loader.loadAsync(q.get('world')), new GLTFLoader().loadAsync(q.get('walker'))]);
  if (!world.userData.kiln?.lightmapped || world.userData.kiln.mixed !== 'live') throw new Error('the world has no lightmaps kiln-three reads');
  const scene = world.scene;
  // The statics cast too: the lights are live on them, and a pillar must still shadow the floor.
  scene.traverse((o) => {
    if (o.isMesh) { o.receiveShadow = true; o.castShadow = true; }
    if (o.isLight && o.visible && !o.isAmbientLight) {
      o.castShadow = true;
      o.shadow.mapSize.set(1024, 1024);
      o.shadow.camera.near = 0.05;
      o.shadow.bias = -0.002;
    }
  });
  const clip = walker.animations.find((a) => a.name === 'walk');
  if (!clip) throw new Error('the walker has no "walk" clip');
  const mixers = [];
  for (const spot of (q.get('walkers') ?? '').split(';').filter((s) => s)) {
    const [x, z, yaw, t] = spot.split(',').map(Number);
    const body = clone(walker.scene);
    body.position.set(x, 0, z);
    body.rotation.y = THREE.MathUtils.degToRad(yaw);
    body.traverse((o) => { if (o.isMesh) { o.castShadow = true; o.receiveShadow = true; o.frustumCulled = false; } });
    scene.add(body);
    const mixer = new THREE.AnimationMixer(body);
    mixer.clipAction(clip).play();
    mixer.setTime(t);
    mixers.push(mixer);
  }
  const camera = new THREE.PerspectiveCamera(Number(q.get('fov')), w / h, Number(q.get('near')), 1e5);
  camera.position.fromArray(vec('eye'));
  camera.up.fromArray(vec('up', '0,1,0'));
  camera.lookAt(new THREE.Vector3().fromArray(vec('target')));
  let shaderError = null;
  renderer.debug.onShaderError = (gl, program, vs, fs) => { shaderError = gl.getShaderInfoLog(fs) || gl.getShaderInfoLog(vs) || gl.getProgramInfoLog(program); };
  let last = null;
  const frame = (now) => {
    try {
      const dt = last === null ? 0 : (now - last) / 1000;
      last = now;
      for (const m of mixers) m.update(dt);
      renderer.render(scene, camera);
      if (shaderError) throw new Error(shaderError);
      if (document.title === 'kiln: loading') document.title = 'three: drawing';
      requestAnimationFrame(frame);
    } catch (e) {
      document.title = `three: error ${e?.message ?? e}`;
    }
  };
  requestAnimationFrame(frame);
}

start().catch((e) => { document.title = `three: error ${e?.message ?? e}`; });
