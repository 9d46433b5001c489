// The import map of the three.js pages (three.html, bench-three.html, the README example's
// test page): three.js from npm (js/kiln-three/node_modules) and kiln's plugins. A classic
// script, before any module: an import map added so is in force for the modules after it.
const map = document.createElement('script');
map.type = 'importmap';
map.textContent = JSON.stringify({ imports: {
  three: '/js/kiln-three/node_modules/three/build/three.module.js',
  'three/addons/': '/js/kiln-three/node_modules/three/examples/jsm/',
  'kiln-lightmaps': '/js/kiln-lightmaps/index.js',
  'kiln-three': '/js/kiln-three/index.js',
} });
document.currentScript.after(map);
