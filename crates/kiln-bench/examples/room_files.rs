//! Writes the shadow and prebaked suites' room as files for `kiln render --repeat N --stats`:
//! `room.glb` (its three lights dynamic), `room.mixed.glb` (baked with its lights mixed, at the
//! prebaked suite's settings) and `walker.glb` (the procedural walker, placed with `--add`).
//! `cargo run --release -p kiln-bench --example room_files -- DIR`; docs/benchmarks.md has the
//! render commands.

use anyhow::Context;
use kiln_scene::procedural::{humanoid, shadow_room, WALKER_COLOR};

fn main() -> anyhow::Result<()> {
    let dir = std::path::PathBuf::from(std::env::args().nth(1).context("usage: room_files DIR")?);
    std::fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let source = dir.join("room.glb");
    std::fs::write(&source, kiln_scene::to_glb(&shadow_room()))?;
    let room = kiln_scene::load(&source, &kiln_scene::ImportOptions::default())?;
    let o = kiln_bake::BakeOptions {
        light_mode: Some(kiln_scene::LightMode::Mixed),
        indirect_samples: 16,
        area_samples: 4,
        ..Default::default()
    };
    let baked = kiln_bake::bake(&room, &o, &kiln_bake::Silent).map_err(anyhow::Error::msg)?;
    let glb = kiln_bake::output::write_baked_glb(&source, &baked.output).map_err(anyhow::Error::msg)?;
    std::fs::write(dir.join("room.mixed.glb"), glb)?;
    std::fs::write(dir.join("walker.glb"), kiln_scene::to_glb(&humanoid(WALKER_COLOR)))?;
    Ok(())
}
