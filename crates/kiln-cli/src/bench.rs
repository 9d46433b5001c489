//! `kiln bench`: the flags of kiln-bench's suites, the JSON file and the charts.

use crate::output;
use anyhow::Context;
use clap::Args;
use std::path::PathBuf;

#[derive(Args)]
pub struct BenchArgs {
    /// glTF files whose import time to measure (default: three of the repository's test assets, from
    /// $KILN_ASSETS when set, else the assets/ folder of the checkout kiln was built from)
    pub files: Vec<PathBuf>,
    /// Frames rendered per configuration (as kiln render --repeat; also spelt --frames)
    #[arg(long = "repeat", alias = "frames", value_name = "N", default_value_t = 30)]
    pub frames: u32,
    /// Also write the results as JSON
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,
    /// Run only these suites (repeatable): import, render, skinning, shadows, bake, preview,
    /// prebaked, demo, probes, surfaces; scale and web are run only when named: scale bakes scenes of up
    /// to a million triangles (minutes), web times kiln's web page against a three.js page of
    /// the same world in headless Chromium (it needs chromium and js/kiln-three's npm packages)
    #[arg(long = "suite", value_name = "SUITE", value_parser = ["import", "render", "skinning", "shadows", "bake", "preview", "prebaked", "demo", "probes", "surfaces", "scale", "web"])]
    pub suites: Vec<String>,
    /// The scale suite's scenes: how many props of 16,384 triangles stand on the floor
    #[arg(long, value_name = "N,N,...", value_delimiter = ',', default_value = "4,16,64")]
    pub scale_props: Vec<usize>,
    /// Also draw the results as PNG charts into this folder: the bake's error against time beside
    /// Cycles', each frame suite's time split by pass, the web suite's two pages (and their last
    /// frames, web-kiln.png and web-three.png)
    #[arg(long, value_name = "DIR")]
    pub plot: Option<PathBuf>,
    /// Measure nothing: draw the charts of `--plot` from a file an earlier `--json` wrote
    #[arg(long, value_name = "FILE", requires = "plot")]
    pub from_json: Option<PathBuf>,
}

pub fn run(a: BenchArgs) -> anyhow::Result<()> {
    if let (Some(dir), Some(file)) = (&a.plot, &a.from_json) {
        let text = std::fs::read(file).with_context(|| format!("{}: cannot read the results", file.display()))?;
        let results: kiln_bench::Results =
            serde_json::from_slice(&text).with_context(|| format!("{}: not the JSON that kiln bench --json writes", file.display()))?;
        return plot_into(&results, dir);
    }
    let options = kiln_bench::BenchOptions {
        files: a.files.clone(),
        frames: a.frames,
        // clap admits only the suites' names.
        suites: a.suites.iter().filter_map(|s| kiln_bench::Suite::from_name(s)).collect(),
        scale_props: a.scale_props.clone(),
        frames_dir: a.plot.clone(),
    };
    // The demo suite times `kiln demo` as a newcomer runs it: a fresh folder, bake included.
    let mut demo = |dir: &std::path::Path| {
        crate::demo::write(&crate::demo::Demo { out: dir.to_path_buf(), size: (960, 540), frames: 24, rebake: true }).map(drop)
    };
    // The web suite's kiln page is `kiln web`'s, written from the flags it gives.
    let mut web_page = |flags: &[String]| {
        use clap::Parser;
        #[derive(Parser)]
        struct Wrapper {
            #[command(flatten)]
            web: crate::web::WebArgs,
        }
        crate::web::run(Wrapper::try_parse_from(std::iter::once("kiln").chain(flags.iter().map(String::as_str)))?.web)
    };
    let results = kiln_bench::run(&options, &mut demo, &mut web_page)?;
    if let Some(path) = &a.json {
        output::write_atomically(path, serde_json::to_string_pretty(&results)?.as_bytes())?;
        crate::say::info!("kiln: wrote {}", path.display());
    }
    match &a.plot {
        Some(dir) => plot_into(&results, dir),
        None => Ok(()),
    }
}

/// Draws the charts of `results` into `dir` (created if needed), naming each file written.
fn plot_into(results: &kiln_bench::Results, dir: &std::path::Path) -> anyhow::Result<()> {
    let charts = kiln_bench::plot::charts(results)?;
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the folder for the charts", dir.display()))?;
    let mut written = Vec::new();
    for chart in charts {
        let path = dir.join(&chart.name);
        output::write_png(&path, chart.width, chart.height, &chart.rgba)?;
        written.push(path);
    }
    if written.is_empty() {
        anyhow::bail!("bench --plot: the results hold no suite with charts (bake, render, shadows, prebaked, surfaces, scale, web)");
    }
    for path in written {
        crate::say::info!("kiln: wrote {}", path.display());
    }
    Ok(())
}
