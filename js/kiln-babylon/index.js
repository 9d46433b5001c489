// kiln-babylon: draws kiln's baked light in Babylon.js 9 (README.md).
//
//   import { registerKilnLightmaps } from 'kiln-babylon';
//   registerKilnLightmaps();   // before loading: every glTF the loader reads gets it
//
// Babylon's PBR lightmap (useLightmapAsShadowmap off) is added to the final colour as it is:
// outgoing radiance. A kiln texel holds E/π, which multiplies the albedo to give that radiance,
// so a material plugin multiplies the lightmap by the base albedo (colour x texture x vertex
// colour, before metalness: kiln's Lambertian statics) before Babylon adds it.

import { Constants } from '@babylonjs/core/Engines/constants.js';
import { MaterialPluginBase } from '@babylonjs/core/Materials/materialPluginBase.js';
import { RawTexture } from '@babylonjs/core/Materials/Textures/rawTexture.js';
import { registerGLTFExtension, unregisterGLTFExtension } from '@babylonjs/loaders/glTF/2.0/glTFLoaderExtensionRegistry.js';
import { EXT, KILN, emissionScale, extLightmap, lightInstances, readKilnBake, toHalf } from 'kiln-lightmaps';

export { KILN, EXT };

/** Multiplies a PBR material's lightmap by its base albedo (see the top of this file). */
class KilnAlbedoLightmap extends MaterialPluginBase {
  constructor(material) {
    super(material, 'KilnAlbedoLightmap', 200, { KILN_ALBEDO_LIGHTMAP: false });
    this._enable(true);
  }

  prepareDefines(defines) {
    defines.KILN_ALBEDO_LIGHTMAP = true;
  }

  getClassName() {
    return 'KilnAlbedoLightmap';
  }

  isCompatible(shaderLanguage) {
    return shaderLanguage === 0; // GLSL
  }

  getCustomCode(shaderType) {
    if (shaderType !== 'fragment') return null;
    return {
      CUSTOM_FRAGMENT_BEFORE_LIGHTS: 'vec3 kilnAlbedo = surfaceAlbedo;',
      CUSTOM_FRAGMENT_BEFORE_FINALCOLORCOMPOSITION: '#ifdef LIGHTMAP\nlightmapColor.rgb *= kilnAlbedo;\n#endif',
    };
  }
}

/** A half-float RGBA texture of a decoded page (E/π / scale), bilinear, no mipmaps. */
function pageTexture(page, scene) {
  const half = new Uint16Array(page.rgba.length);
  for (let i = 0; i < half.length; i++) half[i] = toHalf(page.rgba[i]);
  const t = new RawTexture(half, page.width, page.height, Constants.TEXTUREFORMAT_RGBA, scene, false, false,
    Constants.TEXTURE_BILINEAR_SAMPLINGMODE, Constants.TEXTURETYPE_HALF_FLOAT);
  t.wrapU = t.wrapV = Constants.TEXTURE_CLAMP_ADDRESSMODE;
  t.gammaSpace = false;
  return t;
}

/** Gives `mesh` (a static, lightmapped primitive) its own material lit by `texture` x `level`. */
function lightmap(mesh, texture, level, [ou, ov], [su, sv]) {
  const map = texture.clone();
  map.coordinatesIndex = 1;
  map.uRotationCenter = map.vRotationCenter = 0;
  map.uOffset = ou;
  map.vOffset = ov;
  map.uScale = su;
  map.vScale = sv;
  map.level = level;
  map.gammaSpace = false;
  const m = mesh.material.clone(`${mesh.material.name} (kiln lightmap)`);
  m.lightmapTexture = map;
  m.useLightmapAsShadowmap = false;
  m.ambientTexture = null; // the bake's light is already occluded
  new KilnAlbedoLightmap(m);
  mesh.material = m;
}

/**
 * The Babylon glTF loader extension: lightmapped primitives get `lightmapTexture` (TEXCOORD_1,
 * `coordinatesIndex` 1) from `KILN_lightmaps` (RGBM decoded once to half floats) or else the
 * draft `EXT_lightmap`; lights whose light on static surfaces is all baked are disabled, and
 * mixed ones exclude the lightmapped meshes (they light dynamic objects only).
 */
export class KilnLightmaps {
  /**
   * `options` (from `registerKilnLightmaps`, overridden per load by the loader's
   * `extensionOptions.KILN_lightmaps`): `prefer` "rgbm" (the default: KILN_lightmaps where
   * the file has it, else EXT_lightmap) or "ext" (EXT_lightmap only); `log` for errors.
   */
  constructor(loader, options = {}) {
    const { log = console, prefer = 'rgbm' } = { ...options, ...loader.parent?.extensionOptions?.[KILN] };
    this.name = KILN;
    this.enabled = true;
    this.order = 1000;
    this._loader = loader;
    this.log = log;
    this.prefer = prefer;
    // Nodes drawing one mesh each get their own place on the atlas: no instances.
    if (loader.gltf?.extensions?.[KILN] && loader.parent) loader.parent.createInstances = false;
  }

  dispose() {
    this._loader = null;
  }

  async onReady() {
    const loader = this._loader;
    const json = loader.gltf;
    const scene = loader.babylonScene;
    const imageBytes = async (i) => {
      const view = json.bufferViews?.[json.images?.[i]?.bufferView];
      if (!view) throw new Error(`image ${i} is not in the file's buffer`);
      const data = await loader.loadBufferViewAsync(`/bufferViews/${json.images[i].bufferView}`, view);
      return new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    };
    const bake = this.prefer === 'ext' ? null : await readKilnBake(json, imageBytes, this.log);
    const pages = (bake?.pages ?? []).map((p) => (p ? pageTexture(p, scene) : null));
    const extTextures = new Map();
    const extTexture = (i) => {
      if (!extTextures.has(i)) {
        const info = { index: i, texCoord: 1, nonColorData: true }; // linear data: no sRGB buffer
        extTextures.set(i, loader.loadTextureInfoAsync(`/textures/${i}`, info, () => {}).catch((e) => {
          this.log.error(`kiln: EXT_lightmap texture ${i} does not load (${e.message}); drawn without a lightmap`);
          return null;
        }));
      }
      return extTextures.get(i);
    };

    const lightmapped = new Set();
    for (const node of json.nodes ?? []) {
      const place = bake?.placements.get(node.index);
      const meshDef = json.meshes?.[node.mesh];
      for (const [p, mesh] of (node._primitiveBabylonMeshes ?? []).entries()) {
        if (!mesh.material || mesh.skeleton || !mesh.isVerticesDataPresent('uv2')) continue;
        if (bake && place) {
          const tex = pages[place.page];
          if (!tex) continue;
          const [su, sv, ou, ov] = place.scaleOffset;
          lightmap(mesh, tex, bake.pages[place.page].scale, [ou, ov], [su, sv]);
          lightmapped.add(mesh);
        } else if (!bake) {
          const e = extLightmap(json, meshDef?.primitives?.[p]?.material);
          if (!e || e.texCoord !== 1) continue;
          const tex = await extTexture(e.texture);
          if (!tex) continue;
          lightmap(mesh, tex, e.intensity / Math.PI, e.offset, e.scale);
          lightmapped.add(mesh);
        }
      }
    }

    if (lightmapped.size > 0) {
      for (const { node, mode } of lightInstances(json)) {
        const parent = json.nodes[node]._babylonTransformNode;
        for (const light of scene.lights.filter((l) => l.parent === parent)) {
          if (mode === 'baked') light.setEnabled(false);
          if (mode === 'mixed') light.excludedMeshes.push(...lightmapped);
        }
      }
    }
    const emission = emissionScale(json);
    if (emission !== 1) {
      for (const m of new Set(scene.meshes.map((mesh) => mesh.material).filter(Boolean))) {
        if (m.emissiveIntensity !== undefined) m.emissiveIntensity *= emission;
      }
    }
    scene.metadata = { ...(scene.metadata ?? {}), kiln: { lightmapped: lightmapped.size, emissionScale: emission, errors: bake?.errors ?? [] } };
  }
}

/**
 * Registers the extension with Babylon's glTF loader, for every file it loads (files without
 * kiln's light are left as they are). `options`: `{ prefer: "rgbm" | "ext", log }`.
 */
export function registerKilnLightmaps(options = {}) {
  unregisterGLTFExtension(KILN);
  registerGLTFExtension(KILN, false, (loader) => new KilnLightmaps(loader, options));
}
