//! Times the bake's layout stages (lightmap UVs, texels, buried texels) on
//! `distinct_props_on_floor(N)` and stops before the light: `cargo run --release -p kiln-bake
//! --example layout_scale -- 64`.

use kiln_bake::{BakeOptions, Progress};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;
use std::time::Instant;

struct Clock {
    started: Instant,
    last: Mutex<(String, Instant)>,
    stop: AtomicBool,
}

impl Progress for Clock {
    fn stage(&self, name: &str, _: u64) {
        let mut last = self.last.lock().unwrap();
        let now = Instant::now();
        println!("{:<20} {:>7.2} s  (at {:.2} s)", last.0, (now - last.1).as_secs_f64(), (now - self.started).as_secs_f64());
        *last = (name.to_string(), now);
        if name == "denoiser guides" || name == "direct light" {
            self.stop.store(true, Ordering::Relaxed);
        }
    }
    fn advance(&self, _: u64) {}
    fn cancelled(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

fn main() {
    let props: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(64);
    let scene = kiln_scene::procedural::distinct_props_on_floor(props);
    let tris: usize = scene.meshes.iter().flat_map(|m| &m.primitives).map(|p| p.triangle_count()).sum();
    println!("{props} props, {tris} triangles");
    let now = Instant::now();
    let clock = Clock { started: now, last: Mutex::new(("start".into(), now)), stop: AtomicBool::new(false) };
    let r = kiln_bake::bake(&scene, &BakeOptions::default(), &clock);
    println!("stopped after {:.2} s: {}", now.elapsed().as_secs_f64(), r.err().map_or("finished".into(), |e| e.to_string()));
}
