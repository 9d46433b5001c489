//! kiln web: a folder with a WebGL1 page that draws a baked world as `kiln render` does, from
//! kiln-render's own GLSL ES 1.00 sources (GLES2 is WebGL1) and its own decisions.
//!
//! The page is `index.html`, with the renderer inlined as its ES module ([`index_html`]),
//! and `data.js` ([`page_data`]: the scene, shader chunks, the plan of every mode the page's
//! keys choose and the first frame, assigned to `window.KILN` by a classic script). It opens
//! from `file://`: no server, no network, no build step.
//!
//! The renderer is a few files under `page/`, stitched in order into the one module (module
//! files load from `file://` only through a server): `state.js` (data.js's decoders and the
//! page's one state object), `math.js`, `animation.js` (clips, poses, placements),
//! `shadows.js` (casters and volumes, decided and extracted by kiln-shadow's own code as
//! WebAssembly: [`VOLUME_WASM`]), `probes.js` (each dynamic node's light probe SH, looked up
//! by kiln-probes in the same module), `passes.js` (programs, textures, targets,
//! render states, surface steps, the resolve, the meter) and `main.js` (exposure, controls,
//! the frame loop).
//!
//! Modules here: `data` (the page's data object and its modes), `textures`, `geometry`
//! (primitives, casters, nodes, clips) and `encode` (base64, PNG, GL enums, programs).

#![warn(missing_docs)]

mod data;
mod encode;
mod geometry;
mod textures;

pub use data::{orbit_target, page_data, scene_centre, FirstFrame, LIGHTING_CYCLE};

const INDEX_HTML: &str = include_str!("../page/index.html");

/// The renderer's files, in the order they are stitched into the page's module.
const PAGE_MODULES: [(&str, &str); 7] = [
    ("state.js", include_str!("../page/state.js")),
    ("math.js", include_str!("../page/math.js")),
    ("animation.js", include_str!("../page/animation.js")),
    ("shadows.js", include_str!("../page/shadows.js")),
    ("probes.js", include_str!("../page/probes.js")),
    ("passes.js", include_str!("../page/passes.js")),
    ("main.js", include_str!("../page/main.js")),
];

/// The page's share of the frame front end as WebAssembly (crates/kiln-web-wasm, built by
/// tools/build-wasm.sh): kiln-shadow's volume rules and silhouettes, kiln-exposure's rules
/// and kiln-probes' lookup.
pub const VOLUME_WASM: &[u8] = include_bytes!("../page/kiln_web.wasm");

/// The page's renderer: the volume module as base64, then its files stitched in order into
/// one module's source.
pub fn renderer_module() -> String {
    use base64::Engine;
    let mut out = String::new();
    out.push_str("// ---- crates/kiln-web-wasm, built by tools/build-wasm.sh\n");
    out.push_str(&format!("const WASM_BASE64 = '{}';\n", base64::engine::general_purpose::STANDARD.encode(VOLUME_WASM)));
    for (name, source) in PAGE_MODULES {
        out.push_str(&format!("// ---- page/{name}\n"));
        out.push_str(source.trim_end());
        out.push('\n');
    }
    out
}

/// index.html with the renderer inlined as its module script.
pub fn index_html() -> String {
    let module = renderer_module();
    // Nothing in the module may end its script element early.
    assert!(!module.to_ascii_lowercase().contains("</script"), "the page's renderer must not contain a closing script tag");
    INDEX_HTML.replacen("/*KILN_JS*/", module.trim_end(), 1)
}

/// data.js: the page's data object assigned to `window.KILN`, with a first line naming the
/// file it came from.
pub fn data_js(source_name: &str, data: &serde_json::Value) -> String {
    format!("// kiln web: the scene, shader chunks and first frame of {source_name}\nwindow.KILN = {data};\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_stitches_every_module_once_in_order() {
        let html = index_html();
        let at: Vec<usize> = PAGE_MODULES.iter().map(|(name, _)| html.find(&format!("// ---- page/{name}\n")).expect(name)).collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "modules out of order: {at:?}");
        assert!(html.contains("<script type=\"module\">") && html.contains("function program("));
        // The one state object is declared once, before any module reads it.
        assert_eq!(html.matches("const state = ").count(), 1);
        assert!(html.find("const state = ").unwrap() < at[1]);
    }
}
