//! kiln's standard benchmarks (`kiln bench`): figures measured side by side in one run, on
//! fixed scenes (kiln-scene's [`kiln_scene::procedural`] module builds them).
//!
//! [`run`] measures the suites a [`BenchOptions`] asks for, prints each suite's table on
//! stdout as it goes, and returns the results as the JSON that `kiln bench --json` writes;
//! [`plot::charts`] draws them. Inside: `frames` (the render, skinning, shadow and prebaked
//! suites), `bake` (the bake and scale suites), `floor` (the bake's error floor split into its
//! parts: noise, bias, the filter's, the encoding's), `cycles` (Blender's Cycles baking the same
//! scene, when it is on PATH), `timing` (frame timing shared by the frame suites), `web`
//! (kiln's page against three.js's in headless Chromium) and `serve` (its HTTP server).

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

mod bake;
mod cycles;
mod floor;
mod frames;
pub mod plot;
pub mod preview;
mod probes;
mod serve;
mod surfaces;
mod timing;
mod web;

pub use frames::shadow_scene;
pub use web::WritePage;

use kiln_render::Renderer;
use kiln_scene::ImportOptions;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The results of a run, as `kiln bench --json` writes them.
pub type Results = serde_json::Map<String, serde_json::Value>;

/// One suite of benchmarks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Suite {
    /// Import time of glTF files.
    Import,
    /// Frame time of the demo scene and of the imported files.
    Render,
    /// Skinning throughput of each shader and the CPU, and posing time.
    Skinning,
    /// Shadow volumes: frame time by configuration, silhouette extraction.
    Shadows,
    /// Bake speed and noise (and Cycles', with Blender on PATH).
    Bake,
    /// The preview loop: a Blender room's draft bake against its default bake, time and error.
    Preview,
    /// Frames over a bake against all lights dynamic.
    Prebaked,
    /// `kiln demo` from nothing, bake included.
    Demo,
    /// The light probes' lookup per object and the frame against world maps.
    Probes,
    /// What normal maps and the metal-roughness-occlusion map add to a dynamically lit frame.
    Surfaces,
    /// Bakes of up to a million triangles (only when asked for: minutes).
    Scale,
    /// kiln's web page against a three.js page of the same world in headless Chromium (only
    /// when asked for: it needs Chromium and three.js from npm).
    Web,
}

impl Suite {
    /// Every suite and its name, as `kiln bench --suite` takes them.
    pub const NAMES: [(&'static str, Suite); 12] = [
        ("import", Suite::Import),
        ("render", Suite::Render),
        ("skinning", Suite::Skinning),
        ("shadows", Suite::Shadows),
        ("bake", Suite::Bake),
        ("preview", Suite::Preview),
        ("prebaked", Suite::Prebaked),
        ("demo", Suite::Demo),
        ("probes", Suite::Probes),
        ("surfaces", Suite::Surfaces),
        ("scale", Suite::Scale),
        ("web", Suite::Web),
    ];

    /// The suite of this name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::NAMES.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
    }
}

/// What to measure.
#[derive(Clone, Debug)]
pub struct BenchOptions {
    /// glTF files whose import time to measure (empty: [`default_files`]).
    pub files: Vec<PathBuf>,
    /// Frames rendered per configuration.
    pub frames: u32,
    /// The suites to run (empty: every one but [`Suite::Scale`] and [`Suite::Web`]).
    pub suites: Vec<Suite>,
    /// The scale suite's scenes: how many props of 16,384 triangles stand on the floor.
    pub scale_props: Vec<usize>,
    /// Where the web suite writes each page's last timed frame (`web-kiln.png`,
    /// `web-three.png`); `None`: nowhere.
    pub frames_dir: Option<PathBuf>,
}

impl BenchOptions {
    fn wants(&self, suite: Suite) -> bool {
        self.suites.contains(&suite) || (self.suites.is_empty() && !matches!(suite, Suite::Scale | Suite::Web))
    }
}

/// The test assets to import: under `$KILN_ASSETS/models` when set, else under the `assets/`
/// folder of the workspace this library was compiled in, so any working directory will do.
pub fn default_files() -> anyhow::Result<Vec<PathBuf>> {
    let root = assets_root().join("models");
    let files: Vec<PathBuf> =
        ["BoxTextured/glTF-Binary/BoxTextured.glb", "CornellBox/CornellBox.glb", "MixedLightingExample/MixedLightingExample.gltf"]
            .iter()
            .map(|p| root.join(p))
            .collect();
    if let Some(missing) = files.iter().find(|p| !p.exists()) {
        anyhow::bail!(
            "bench: the test asset {} is missing; set KILN_ASSETS to a folder holding models/ (the repository's assets/), or name the files to import",
            missing.display()
        );
    }
    Ok(files)
}

/// The test assets' folder: `$KILN_ASSETS` when set, else the `assets/` folder of the
/// workspace this library was compiled in.
fn assets_root() -> PathBuf {
    let root = std::env::var_os("KILN_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets")));
    root.canonicalize().unwrap_or(root)
}

/// Runs the suites `o` asks for, printing each one's table, and returns the results.
/// `demo` writes everything `kiln demo` writes, bake included, into the folder it is given
/// (the demo suite times it; the folder is removed afterwards); `web_page` writes `kiln web`'s
/// folder for the flags it is given (the web suite's kiln page).
pub fn run(o: &BenchOptions, demo: &mut dyn FnMut(&Path) -> anyhow::Result<()>, web_page: &mut WritePage) -> anyhow::Result<Results> {
    let mut results = Results::new();
    let files = if !o.wants(Suite::Import) && !o.wants(Suite::Render) {
        Vec::new()
    } else if o.files.is_empty() {
        default_files()?
    } else {
        o.files.clone()
    };
    let (imports, loaded) = bench_import(&files)?;
    results.insert("import".into(), imports.into());

    let (ctx, renderer) = Renderer::headless()?;
    println!(
        "\nGL renderer: {} ({}); CPU threads: {}",
        renderer.caps.renderer,
        renderer.caps.version,
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    if o.wants(Suite::Render) {
        results.insert("frames".into(), frames::bench_render(&ctx, &renderer, &loaded, o.frames)?.into());
    }
    if o.wants(Suite::Skinning) {
        results.insert("skinning".into(), frames::bench_skinning(&ctx, &renderer.caps, o.frames)?);
    }
    if o.wants(Suite::Shadows) {
        results.insert("shadows".into(), frames::bench_shadows(&ctx, &renderer.caps, o.frames)?);
    }
    if o.wants(Suite::Bake) {
        results.insert("bake".into(), bake::bench_bake()?);
    }
    if o.wants(Suite::Preview) {
        results.insert("preview".into(), preview::bench_preview(&ctx, &renderer.caps)?);
    }
    if o.wants(Suite::Prebaked) {
        results.insert("prebaked".into(), frames::bench_prebaked(&ctx, &renderer.caps, o.frames)?);
    }
    if o.wants(Suite::Probes) {
        results.insert("probes".into(), probes::bench_probes(&ctx, &renderer.caps, o.frames)?);
    }
    if o.wants(Suite::Surfaces) {
        results.insert("surfaces".into(), surfaces::bench_surfaces(&ctx, &renderer.caps, o.frames, o.frames_dir.as_deref())?);
    }
    if o.suites.contains(&Suite::Scale) {
        results.insert("scale".into(), bake::bench_scale(&o.scale_props)?);
    }
    if o.suites.contains(&Suite::Web) {
        results.insert("web".into(), web::bench_web(o.frames, web_page, o.frames_dir.as_deref())?);
    }
    if o.wants(Suite::Demo) {
        // `kiln demo` as a newcomer runs it, bake included (a fresh folder: no cached bake).
        let dir = std::env::temp_dir().join(format!("kiln-bench-demo-{}", std::process::id()));
        let t = Instant::now();
        demo(&dir)?;
        let secs = t.elapsed().as_secs_f64();
        let _ = std::fs::remove_dir_all(&dir);
        println!("\nkiln demo, from nothing to every image (bake included): {secs:.1} s (target: under 60 s on 2 cores)");
        results.insert("demo_seconds".into(), secs.into());
    }
    results.insert("gl_renderer".into(), renderer.caps.renderer.clone().into());
    Ok(results)
}

/// Files and the scenes imported from them.
type Loaded = Vec<(PathBuf, kiln_scene::Scene)>;

/// Import time of each file (best of five), printed; returns the rows and the scenes.
fn bench_import(files: &[PathBuf]) -> anyhow::Result<(Vec<serde_json::Value>, Loaded)> {
    println!("{:<60} {:>12} {:>10}", "import", "ms (best/5)", "triangles");
    let mut imports = Vec::new();
    let mut loaded = Vec::new();
    for f in files {
        let mut best = f64::INFINITY;
        let mut tris = 0;
        for _ in 0..5 {
            let t = Instant::now();
            let s = kiln_scene::load(f, &ImportOptions::default())?;
            best = best.min(t.elapsed().as_secs_f64() * 1e3);
            tris = s.triangle_count();
        }
        println!("{:<60} {:>12.2} {:>10}", f.display(), best, tris);
        loaded.push((f.clone(), kiln_scene::load(f, &ImportOptions::default())?));
        imports.push(serde_json::json!({"file": f.display().to_string(), "best_ms": best, "triangles": tris}));
    }
    Ok((imports, loaded))
}

/// The triangles a scene draws: each mesh instance's.
fn triangles(scene: &kiln_scene::Scene) -> usize {
    scene.mesh_instances().iter().map(|i| scene.meshes[i.mesh].primitives.iter().map(|p| p.triangle_count()).sum::<usize>()).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suites_go_by_their_names_and_scale_only_when_asked_for() {
        assert_eq!(Suite::from_name("prebaked"), Some(Suite::Prebaked));
        assert_eq!(Suite::from_name("preview"), Some(Suite::Preview));
        assert_eq!(Suite::from_name("nothing"), None);
        let o = BenchOptions { files: Vec::new(), frames: 1, suites: Vec::new(), scale_props: Vec::new(), frames_dir: None };
        assert!(o.wants(Suite::Bake) && !o.wants(Suite::Scale) && !o.wants(Suite::Web));
        let o = BenchOptions { suites: vec![Suite::Scale], ..o };
        assert!(o.wants(Suite::Scale) && !o.wants(Suite::Bake));
    }
}
