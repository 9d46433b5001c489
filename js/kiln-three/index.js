// kiln-three: draws kiln's baked light in three.js (README.md).
//
//   const loader = new GLTFLoader();
//   loader.register((parser) => new KilnLightmapsPlugin(parser));
//
// three.js's `lightMap` is irradiance E: a surface shows lightMap · lightMapIntensity ·
// albedo / π. A kiln texel holds E/π, so a page normalised by its scale S gets
// lightMapIntensity = π · S. kiln lights static surfaces as Lambertian with the base colour as
// albedo; three's MeshStandardMaterial would take 4% and more off the lightmap's light for its
// specular lobe's energy and all of it from metals, so the lightmapped materials add the
// lightmap to their diffuse light as kiln does (onBeforeCompile), and drop `aoMap` (the bake's
// light is already occluded).

import { ClampToEdgeWrapping, DataTexture, HalfFloatType, LinearFilter, NoColorSpace, RGBAFormat, ShaderChunk } from 'three';
import { EXT, KILN, emissionScale, extLightmap, lightInstances, readKilnBake, toHalf } from 'kiln-lightmaps';

export { KILN, EXT };

/** A half-float RGBA texture of a decoded page (E/π / scale), filtered linearly, no mipmaps. */
function pageTexture(page) {
  const half = new Uint16Array(page.rgba.length);
  for (let i = 0; i < half.length; i++) half[i] = toHalf(page.rgba[i]);
  const t = new DataTexture(half, page.width, page.height, RGBAFormat, HalfFloatType);
  t.magFilter = LinearFilter;
  t.minFilter = LinearFilter;
  t.generateMipmaps = false;
  t.wrapS = t.wrapT = ClampToEdgeWrapping;
  t.flipY = false; // row 0 is v = 0, as glTF addresses it
  t.colorSpace = NoColorSpace;
  t.needsUpdate = true;
  return t;
}

// Which three.js punctual lights a static surface must ignore: those whose light the bake
// holds. three numbers its lights per frame as WebGLRenderer does: visible lights in scene
// order, those casting shadows first, then those with a map (a stable sort), then by type.
const LIGHT_TYPES = [['isDirectionalLight', 'NUM_DIR_LIGHTS', 'kilnDirMask', 'directionalLight = directionalLights[ i ];', 'directionalLight.color'],
  ['isPointLight', 'NUM_POINT_LIGHTS', 'kilnPointMask', 'pointLight = pointLights[ i ];', 'pointLight.color'],
  ['isSpotLight', 'NUM_SPOT_LIGHTS', 'kilnSpotMask', 'spotLight = spotLights[ i ];', 'spotLight.color']];

export function lightMasks(scene, camera) {
  const lights = [];
  (function walk(o) {
    if (!o.visible) return;
    if (o.isLight && o.layers.test(camera.layers)) lights.push(o);
    for (const c of o.children) walk(c);
  })(scene);
  lights.sort((a, b) => (b.castShadow ? 2 : 0) - (a.castShadow ? 2 : 0) + (b.map ? 1 : 0) - (a.map ? 1 : 0));
  return LIGHT_TYPES.map(([is]) => lights.filter((l) => l[is]).map((l) => (l.userData.kilnBakedOnStatics ? 0 : 1)));
}

/** Lambertian lightmap, mixed lights masked: the shader of a lightmapped static material. */
export function patchShader(shader, masks) {
  for (const [, num, name] of LIGHT_TYPES) shader.uniforms[name] = masks[name];
  let frag = shader.fragmentShader;
  const maps = ShaderChunk.lights_fragment_maps.replace('irradiance += lightMapIrradiance;', 'kilnLightMap = lightMapIrradiance;');
  if (maps === ShaderChunk.lights_fragment_maps) throw new Error('kiln-three: this three.js has another lights_fragment_maps chunk');
  let begin = ShaderChunk.lights_fragment_begin;
  for (const [, num, name, line, colour] of LIGHT_TYPES) {
    begin = begin.replace(line, `${line}\n\t\t${colour} *= ${name}[ i ];`);
    frag = frag.replace('void main() {', `#if ${num} > 0\nuniform float ${name}[ ${num} ];\n#endif\nvoid main() {`);
  }
  frag = frag
    .replace('#include <lights_fragment_begin>', `vec3 kilnLightMap = vec3( 0.0 );\n${begin}`)
    .replace('#include <lights_fragment_maps>', maps)
    .replace('#include <lights_fragment_end>', '#include <lights_fragment_end>\n\treflectedLight.indirectDiffuse += kilnLightMap * BRDF_Lambert( diffuseColor.rgb );');
  shader.fragmentShader = frag;
}

function onBeforeCompileKiln(shader) {
  patchShader(shader, this.userData.kilnMasks);
}

/** Gives `mesh` (a static, lightmapped primitive) its own material lit by `texture`. */
function lightmap(mesh, texture, intensity, offset, scale) {
  const map = texture.clone();
  map.channel = 1;
  map.offset.set(offset[0], offset[1]);
  map.repeat.set(scale[0], scale[1]);
  map.needsUpdate = true;
  const m = mesh.material.clone();
  m.lightMap = map;
  m.lightMapIntensity = intensity;
  m.aoMap = null;
  m.userData.kilnMasks = { kilnDirMask: { value: [] }, kilnPointMask: { value: [] }, kilnSpotMask: { value: [] } };
  m.onBeforeCompile = onBeforeCompileKiln;
  m.customProgramCacheKey = () => 'kiln-lightmapped';
  m.needsUpdate = true;
  mesh.material = m;
  mesh.userData.kilnStatic = true;
  mesh.onBeforeRender = (renderer, scene, camera) => {
    const masks = lightMasks(scene, camera);
    LIGHT_TYPES.forEach(([, , name], i) => { m.userData.kilnMasks[name].value = masks[i]; });
  };
}

/** The glTF node that `object` (a three.js object GLTFLoader made) belongs to, or -1. */
function nodeOf(parser, object) {
  for (let o = object; o; o = o.parent) {
    const n = parser.associations.get(o)?.nodes;
    if (n !== undefined) return n;
  }
  return -1;
}

/**
 * A GLTFLoader plugin for kiln's bakes: lightmapped primitives get `material.lightMap` (on
 * TEXCOORD_1 through `texture.channel`) and `lightMapIntensity`, from `KILN_lightmaps` (RGBM,
 * decoded once into half-float textures) or else the draft `EXT_lightmap`. Lights whose light
 * on static surfaces is all baked are hidden; mixed lights stay, for dynamic objects only.
 */
export class KilnLightmapsPlugin {
  /**
   * `prefer`: "rgbm" (the default) reads KILN_lightmaps where the file has it, else
   * EXT_lightmap; "ext" reads EXT_lightmap only. `mixed`: "lightmap" (the default) puts the
   * mixed lights' direct light on static surfaces from the lightmaps, as kiln does, and the
   * lights light dynamic objects only; "live" gives the static surfaces the baked layer alone
   * and lets the mixed lights light them too, so that three's shadow maps can darken them (it
   * needs KILN_lightmaps' layers: with EXT_lightmap alone it falls back to "lightmap", with a
   * console error). `log` receives the console errors.
   */
  constructor(parser, { log = console, prefer = 'rgbm', mixed = 'lightmap' } = {}) {
    this.parser = parser;
    this.name = KILN;
    this.log = log;
    this.prefer = prefer;
    this.mixed = mixed;
  }

  async afterRoot(result) {
    const parser = this.parser;
    const json = parser.json;
    const imageBytes = async (i) => {
      const image = json.images?.[i];
      if (image?.bufferView === undefined) throw new Error(`image ${i} is not in the file's buffer`);
      return new Uint8Array(await parser.getDependency('bufferView', image.bufferView));
    };
    let live = this.mixed === 'live';
    const layers = live ? 'baked' : 'all';
    const bake = this.prefer === 'ext' ? null : await readKilnBake(json, imageBytes, this.log, { layers });
    if (live && !bake) {
      this.log.error("kiln: mixed: 'live' needs KILN_lightmaps' layers (EXT_lightmap holds the mixed lights' light too); the mixed lights' light comes from the lightmaps");
      live = false;
    }
    const pages = (bake?.pages ?? []).map((p) => (p ? pageTexture(p) : null));
    const extTextures = new Map();
    const extTexture = (i) => {
      if (!extTextures.has(i)) {
        extTextures.set(i, parser.getDependency('texture', i).then((t) => {
          t.colorSpace = NoColorSpace; // linear data
          return t;
        }).catch((e) => {
          this.log.error(`kiln: EXT_lightmap texture ${i} does not load (${e.message}); drawn without a lightmap`);
          return null;
        }));
      }
      return extTextures.get(i);
    };

    const meshes = [];
    result.scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
    let lit = 0;
    for (const mesh of meshes) {
      if (mesh.isSkinnedMesh || !mesh.geometry.attributes.uv1) continue;
      const node = nodeOf(parser, mesh);
      const place = bake?.placements.get(node);
      if (bake && place) {
        const tex = pages[place.page];
        if (!tex) continue;
        const [su, sv, ou, ov] = place.scaleOffset;
        lightmap(mesh, tex, Math.PI * bake.pages[place.page].scale, [ou, ov], [su, sv]);
        lit++;
      } else if (!bake) {
        const a = parser.associations.get(mesh);
        const material = json.meshes?.[a?.meshes]?.primitives?.[a?.primitives]?.material;
        const e = extLightmap(json, material);
        if (!e || e.texCoord !== 1) continue;
        const tex = await extTexture(e.texture);
        if (!tex) continue;
        lightmap(mesh, tex, e.intensity, e.offset, e.scale);
        lit++;
      }
    }

    // Lights: baked ones are hidden (their light is in the lightmaps and, for dynamic
    // objects, in the world maps this plugin does not draw yet); mixed ones stay, masked out
    // of the lightmapped materials.
    const modes = new Map(lightInstances(json).map((l) => [l.node, l.mode]));
    if (lit > 0) {
      result.scene.traverse((o) => {
        if (!o.isLight) return;
        const mode = modes.get(nodeOf(parser, o));
        if (mode === 'baked') o.visible = false;
        if (mode === 'baked' || (mode === 'mixed' && !live)) o.userData.kilnBakedOnStatics = true;
      });
    }
    // Emission as kiln reads it (Blender's watts brought to its lights' units).
    const emission = emissionScale(json);
    if (emission !== 1) {
      const seen = new Set();
      result.scene.traverse((o) => {
        for (const m of [o.material ?? []].flat()) {
          if (!seen.has(m) && m.emissive) m.emissiveIntensity *= emission;
          seen.add(m);
        }
      });
    }
    result.userData.kiln = { lightmapped: lit, emissionScale: emission, mixed: live ? 'live' : 'lightmap', errors: bake?.errors ?? [] };
  }
}
