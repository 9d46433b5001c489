//! kiln's standard benchmarks (`kiln bench`): figures measured side by side in one run, on
//! fixed scenes (kiln-scene's [`kiln_scene::procedural`] module builds them).
//!
//! [`run`] measures the suites a [`BenchOptions`] asks for, prints each suite's table on
//! stdout as it goes, and returns the results as the JSON that `kiln bench --json` writes;
//! [`plot::charts`] draws them. Inside: `frames` (the render, skinning, shadow and prebaked
//! suites), `bake` (the bake and scale suites), `cycles` (Blender's Cycles baking the same
//! scene, when it is on PATH) and `timing` (frame timing shared by the frame suites).

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

mod bake;
mod cycles;
mod frames;
pub mod plot;
mod probes;
mod timing;

pub use frames::shadow_scene;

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
    /// Frames over a bake against all lights dynamic.
    Prebaked,
    /// `kiln demo` from nothing, bake included.
    Demo,
    /// The light probes' lookup per object and the frame against world maps.
    Probes,
    /// Bakes of up to a million triangles (only when asked for: minutes).
    Scale,
}

impl Suite {
    /// Every suite and its name, as `kiln bench --suite` takes them.
    pub const NAMES: [(&'static str, Suite); 9] = [
        ("import", Suite::Import),
        ("render", Suite::Render),
        ("skinning", Suite::Skinning),
        ("shadows", Suite::Shadows),
        ("bake", Suite::Bake),
        ("prebaked", Suite::Prebaked),
        ("demo", Suite::Demo),
        ("probes", Suite::Probes),
        ("scale", Suite::Scale),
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
    /// The suites to run (empty: every one but [`Suite::Scale`]).
    pub suites: Vec<Suite>,
    /// The scale suite's scenes: how many props of 16,384 triangles stand on the floor.
    pub scale_props: Vec<usize>,
}

impl BenchOptions {
    fn wants(&self, suite: Suite) -> bool {
        self.suites.contains(&suite) || (self.suites.is_empty() && suite != Suite::Scale)
    }
}

/// The test assets to import: under `$KILN_ASSETS/models` when set, else under the `assets/`
/// folder of the workspace this library was compiled in, so any working directory will do.
pub fn default_files() -> anyhow::Result<Vec<PathBuf>> {
    let root = std::env::var_os("KILN_ASSETS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../../assets")))
        .join("models");
    let root = root.canonicalize().unwrap_or(root);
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

/// Runs the suites `o` asks for, printing each one's table, and returns the results.
/// `demo` writes everything `kiln demo` writes, bake included, into the folder it is given
/// (the demo suite times it; the folder is removed afterwards).
pub fn run(o: &BenchOptions, demo: &mut dyn FnMut(&Path) -> anyhow::Result<()>) -> anyhow::Result<Results> {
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
    if o.wants(Suite::Prebaked) {
        results.insert("prebaked".into(), frames::bench_prebaked(&ctx, &renderer.caps, o.frames)?);
    }
    if o.wants(Suite::Probes) {
        results.insert("probes".into(), probes::bench_probes(&ctx, &renderer.caps, o.frames)?);
    }
    if o.suites.contains(&Suite::Scale) {
        results.insert("scale".into(), bake::bench_scale(&o.scale_props)?);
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
        assert_eq!(Suite::from_name("nothing"), None);
        let o = BenchOptions { files: Vec::new(), frames: 1, suites: Vec::new(), scale_props: Vec::new() };
        assert!(o.wants(Suite::Bake) && !o.wants(Suite::Scale));
        let o = BenchOptions { suites: vec![Suite::Scale], ..o };
        assert!(o.wants(Suite::Scale) && !o.wants(Suite::Bake));
    }
}
