//! `kiln bake`: the world export.

use crate::{output, say};
use anyhow::{bail, Context};
use clap::Args;
use kiln_bake::{BakeOptions, Progress};
use kiln_scene::LightMode;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;

#[derive(Args, Clone, Debug)]
#[command(after_help = EXAMPLES)]
pub struct BakeArgs {
    /// The glTF 2.0 scene to bake (.gltf or .glb)
    pub input: PathBuf,
    /// The baked file to write: a .glb, or a .gltf with its buffer in a .bin beside it
    /// (written to temporary files, then renamed)
    #[arg(short, long, value_name = "FILE", value_parser = output::gltf_path, help_heading = "Output")]
    pub output: PathBuf,
    /// Lightmap encodings to write: rgbm (kiln's KILN_lightmaps, every layer and world map),
    /// ext (the draft EXT_lightmap for web engines: one 8-bit map per page; kiln draws such
    /// a file unbaked) or both (docs/FORMAT.md, docs/engines.md)
    #[arg(long, value_enum, value_name = "rgbm|ext|both", default_value_t = LightmapFormatArg::Both, help_heading = "Output")]
    pub lightmap_format: LightmapFormatArg,
    /// Direction pages beside the baked layer, so that normal maps show under baked light
    /// (4 bytes a texel; docs/FORMAT.md): auto where a static surface has a normal map
    #[arg(long, value_enum, value_name = "auto|on|off", default_value_t = DirectionalArg::Auto, help_heading = "Output")]
    pub directional: DirectionalArg,
    /// Reflection probes (cube maps of the baked light, for glossy surfaces; docs/FORMAT.md):
    /// auto where some material's roughness can fall below 0.5, on, off
    #[arg(long, value_enum, value_name = "auto|on|off", default_value_t = DirectionalArg::Auto, help_heading = "Output")]
    pub reflection_probes: DirectionalArg,
    /// Capture a reflection probe here (repeatable; inside the static bounds); with these or
    /// nodes whose extras say kiln_reflection_probe, no probes are placed automatically
    #[arg(long, value_name = "X,Y,Z", value_parser = crate::args::vec3, allow_hyphen_values = true, help_heading = "Output")]
    pub reflection_probe: Vec<glam::Vec3>,
    /// Texels on a side of each reflection probe face (a power of two, 1 to 2048)
    #[arg(long, value_name = "N", default_value_t = kiln_bake::DEFAULT_REFLECTION_SIZE, value_parser = parse_reflection_size, help_heading = "Output")]
    pub reflection_size: u32,
    #[command(flatten)]
    pub files: crate::args::FileAccess,
    /// Lightmap texels per world unit (default: a density that gives the static surfaces
    /// about 512x512 texels in all, whatever the scene's units; 256x256 at --quality draft)
    #[arg(long, value_name = "TEXELS", help_heading = LAYOUT)]
    pub texels_per_unit: Option<f32>,
    /// Largest lightmap page side, in texels, 16 to 16384 (rounded up to a power of two)
    #[arg(long, visible_alias = "max-lightmap-size", value_name = "TEXELS", default_value_t = 1024, help_heading = LAYOUT)]
    pub max_page: u32,
    /// Empty texels around each chart (the margin), filled by dilation: 0 to 16
    #[arg(long, visible_alias = "margin", value_name = "TEXELS", default_value_t = 2,
          value_parser = clap::value_parser!(u32).range(0..=16), help_heading = LAYOUT)]
    pub padding: u32,
    /// Surface points per texel side, 1 to 8 (default 2, four points per texel; 1 at
    /// --quality draft)
    #[arg(long, value_name = "N", help_heading = LAYOUT)]
    pub supersample: Option<u32>,
    /// Diffuse interreflection bounces: auto gathers 3 and adds the rest as a geometric series
    /// of the last (an estimate, no rays); N, 0 to 16, gathers exactly N and adds nothing
    #[arg(long, value_name = "auto|N", default_value = "auto", value_parser = parse_bounces, help_heading = SAMPLING)]
    pub bounces: Bounces,
    /// Soft-light sampling preset: the rays per texel and bounce (and for the sky) that every
    /// texel starts with, the most it may take, and the relative error at which it stops
    /// (guided: the rays of texels whose light comes from a few directions are aimed);
    /// default: standard, and draft with --watch
    #[arg(long, value_enum, help_heading = SAMPLING)]
    pub quality: Option<QualityArg>,
    /// Relative standard error of each texel's soft light (before the denoiser) at which it
    /// stops sampling; darker texels than a fifth of the mean are held to that fifth's
    /// absolute error (default: the --quality preset's; 0: every texel takes --samples)
    #[arg(long, value_name = "E", help_heading = SAMPLING)]
    pub target_error: Option<f32>,
    /// Cosine-weighted rays per texel and bounce that every texel starts with, 1 to 65536
    /// (the fewest it takes; default: the --quality preset's)
    #[arg(long, visible_alias = "min-samples", value_name = "RAYS",
          value_parser = clap::value_parser!(u32).range(1..=65536), help_heading = SAMPLING)]
    pub samples: Option<u32>,
    /// The most rays per texel and bounce a texel may take to reach --target-error, up to
    /// 65536 (default: the --quality preset's, and never fewer than --samples)
    #[arg(long, value_name = "RAYS", value_parser = clap::value_parser!(u32).range(1..=65536), help_heading = SAMPLING)]
    pub max_samples: Option<u32>,
    /// With --bounces auto: stop at the 3 gathered, without the estimated tail (the same as
    /// --bounces 3)
    #[arg(long, help_heading = SAMPLING)]
    pub no_bounce_tail: bool,
    /// Emitter samples per texel that every texel starts with, 1 to 65536 (emissive
    /// materials are area lights; default 32, 8 at --quality draft); texels not yet within
    /// --target-error double them, up to the multiple of this that --max-samples is of --samples
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u32).range(1..=65536), help_heading = SAMPLING)]
    pub area_samples: Option<u32>,
    /// Levels of the edge-aware denoiser, 0 to 8, of the soft light: each bounce's, the
    /// sky's and the emissive surfaces' (0: off; each level doubles its reach: 2 reach 3
    /// texels each way, 5 reach 15). The direct light of punctual lights is never filtered
    #[arg(long, visible_alias = "denoise", value_name = "LEVELS", default_value_t = 2,
          value_parser = clap::value_parser!(u32).range(0..=8), help_heading = SAMPLING)]
    pub indirect_filter: u32,
    /// Seed of the random numbers; the same input and seed give the same bytes
    #[arg(long, default_value_t = 1, help_heading = SAMPLING)]
    pub seed: u64,
    /// Bake every light in this mode: baked (all in the lightmap), mixed (its direct light
    /// in a layer of its own, shadowed live by characters) or dynamic (lit every frame, not
    /// baked). Default:
    /// each light's `light_mode` extra, else mixed
    #[arg(long, value_name = "baked|mixed|dynamic", help_heading = "Light")]
    pub light_mode: Option<LightMode>,
    /// Light the scene with a uniform sky of this linear radiance (an open white floor
    /// under it holds E/pi = R,G,B); default: the sky a baked input recorded, else none
    #[arg(long, value_name = "R,G,B", value_parser = parse_rgb, conflicts_with = "sky_gradient", help_heading = "Light")]
    pub sky: Option<[f32; 3]>,
    /// Light the scene with a sky whose linear radiance goes from the horizon's (and below)
    /// to the zenith's with the sine of the elevation
    #[arg(long, value_name = "HORIZON_R,G,B:ZENITH_R,G,B", value_parser = parse_sky_gradient, help_heading = "Light")]
    pub sky_gradient: Option<([f32; 3], [f32; 3])>,
    /// World-space map texels per world unit (default: 64 texels along the longer side)
    #[arg(long, value_name = "TEXELS", help_heading = WORLD_MAPS)]
    pub world_map_texels_per_unit: Option<f32>,
    /// Height above the floor, in scene units, at which the world-space maps measure light
    #[arg(long, value_name = "HEIGHT", default_value_t = 1.0, help_heading = WORLD_MAPS)]
    pub world_map_height: f32,
    /// Skip the world-space maps (the light of characters and other dynamic geometry)
    #[arg(long, help_heading = WORLD_MAPS)]
    pub no_world_maps: bool,
    /// Light probes for dynamic geometry on a grid this many metres apart ("auto": the
    /// longest side of the static bounds over 8; "off": none), down to a quarter of it near
    /// surfaces, plus nodes whose extras say kiln_probe
    #[arg(long, value_name = "METRES|auto|off", default_value = "auto", value_parser = parse_probe_spacing, help_heading = WORLD_MAPS)]
    pub probe_spacing: ProbeSpacing,
    /// Also write every layer as linear float images (PFM) into this folder
    #[arg(long, value_name = "DIR", help_heading = "Output")]
    pub dump: Option<PathBuf>,
    /// Also write pictures of the bake into this folder: each page with its charts outlined,
    /// a texel-density map, the texels found inside geometry, and report.md (charts,
    /// utilisation, texel-size spread, rays per texel, seconds per stage)
    #[arg(long, value_name = "DIR", help_heading = "Output")]
    pub report: Option<PathBuf>,
    /// Refuse, before baking, a bake that would light more lightmap texels than this (each
    /// takes about 1 KB of memory while baking: the default is about 1.5 GB)
    #[arg(long, value_name = "TEXELS", default_value_t = kiln_bake::DEFAULT_MAX_TEXELS,
          value_parser = clap::value_parser!(u64).range(1..), help_heading = "Resources")]
    pub max_texels: u64,
    /// Worker threads (default: every core)
    #[arg(short = 'j', long, value_name = "N", value_parser = clap::builder::RangedU64ValueParser::<usize>::new().range(1..),
          help_heading = "Resources")]
    pub threads: Option<usize>,
    /// Bake shard I of N (I from 1) of one round of a bake split over processes or machines,
    /// and write -o as a shard file; `kiln merge` joins a round's shards (docs/distributed.md)
    #[arg(long, value_name = "I/N", value_parser = crate::shard::parse_shard, help_heading = DISTRIBUTED)]
    pub shard: Option<(u32, u32)>,
    /// Bake, then bake again each time the input file changes (at --quality draft unless
    /// --quality is given), until Ctrl-C: each result written whole and summed up in a line;
    /// an input that fails gets its error line and the watch goes on
    #[arg(long, conflicts_with_all = ["shard", "ledger", "dump", "report"], help_heading = "Output")]
    pub watch: bool,
    /// With --shard: the ledger of the rounds merged so far, which `kiln merge --ledger`
    /// writes (none: the first round)
    #[arg(long, value_name = "FILE", requires = "shard", help_heading = DISTRIBUTED)]
    pub ledger: Option<PathBuf>,
}

/// `--bounces`: `auto`, or exactly N.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bounces {
    /// 3 gathered, then the estimated tail.
    Auto,
    /// Exactly this many, no tail.
    Exactly(u32),
}

/// The bounces `--bounces auto` gathers before it adds the tail.
const AUTO_BOUNCES: u32 = 3;

fn parse_bounces(s: &str) -> Result<Bounces, String> {
    match s.trim() {
        "auto" => Ok(Bounces::Auto),
        n => match n.parse::<u32>() {
            Ok(n) if n <= 16 => Ok(Bounces::Exactly(n)),
            _ => Err(format!("{s:?}: expected auto or a whole number in 0..=16")),
        },
    }
}

impl BakeArgs {
    /// The --quality asked for, else the default: standard, and draft for a watch.
    pub fn quality(&self) -> QualityArg {
        self.quality.unwrap_or(if self.watch { QualityArg::Draft } else { QualityArg::Standard })
    }

    /// The quality's name as --quality spells it.
    pub fn quality_name(&self) -> &'static str {
        match self.quality() {
            QualityArg::Draft => "draft",
            QualityArg::Standard => "standard",
            QualityArg::Final => "final",
        }
    }

    pub fn options(&self) -> anyhow::Result<BakeOptions> {
        if let Some(t) = self.texels_per_unit {
            if !(t > 0.0 && t.is_finite()) {
                bail!("--texels-per-unit must be a positive number");
            }
        }
        if self.max_page < 16 || self.max_page > 16384 {
            bail!("--max-page must lie between 16 and 16384");
        }
        let q = self.quality().preset();
        let supersample = self.supersample.unwrap_or(q.supersample());
        if supersample == 0 || supersample > 8 {
            bail!("--supersample must lie between 1 and 8");
        }
        if let Some(e) = self.target_error {
            if !(e >= 0.0 && e.is_finite()) {
                bail!("--target-error must be a non-negative number (0.05: 5%)");
            }
        }
        // clap holds --samples and --max-samples to 1..=65536.
        let samples = self.samples.unwrap_or(q.min_samples());
        Ok(BakeOptions {
            texels_per_unit: self.texels_per_unit,
            max_page: self.max_page,
            padding: self.padding,
            supersample,
            bounces: match self.bounces {
                Bounces::Auto => AUTO_BOUNCES,
                Bounces::Exactly(n) => n,
            },
            bounce_tail: self.bounces == Bounces::Auto && !self.no_bounce_tail,
            indirect_samples: samples,
            max_indirect_samples: self.max_samples.unwrap_or(q.max_samples()).clamp(samples, 65536),
            target_error: self.target_error.unwrap_or(q.target_error()),
            guided: q.guided(),
            area_samples: self.area_samples.unwrap_or(q.area_samples()),
            seed: self.seed,
            light_mode: self.light_mode,
            indirect_filter: self.indirect_filter,
            world_map: (!self.no_world_maps).then_some((self.world_map_texels_per_unit.map(|t| t.max(1e-6)), self.world_map_height)),
            probes: self.probe_spacing.0,
            sky: match (self.sky, self.sky_gradient) {
                (Some(c), _) => Some(kiln_scene::Sky::uniform(c.into())),
                (None, Some((h, z))) => Some(kiln_scene::Sky { horizon: h.into(), zenith: z.into() }),
                (None, None) => None,
            },
            max_texels: self.max_texels,
            auto_texels: q.auto_texels(),
            directional: self.directional.mode(),
            reflections: kiln_bake::Reflections {
                mode: self.reflection_probes.mode(),
                size: self.reflection_size,
                points: self.reflection_probe.clone(),
            },
        })
    }
}

/// `--reflection-size`: a power of two the importer reads back.
fn parse_reflection_size(s: &str) -> Result<u32, String> {
    let max = kiln_scene::import::MAX_REFLECTION_SIZE;
    match s.parse::<u32>() {
        Ok(n) if n.is_power_of_two() && n <= max => Ok(n),
        _ => Err(format!("{s:?} is not a reflection probe size: give a power of two from 1 to {max}, e.g. 128")),
    }
}

/// `--probe-spacing` as [`kiln_bake::BakeOptions::probes`] takes it: `None` for "off",
/// `Some(None)` for "auto", `Some(Some(metres))`.
#[derive(Clone, Copy, Debug)]
pub struct ProbeSpacing(Option<Option<f32>>);

/// `--probe-spacing`: "auto", "off" or a positive number of metres.
fn parse_probe_spacing(s: &str) -> Result<ProbeSpacing, String> {
    match s {
        "auto" => return Ok(ProbeSpacing(Some(None))),
        "off" => return Ok(ProbeSpacing(None)),
        _ => {}
    }
    match s.parse::<f32>() {
        Ok(m) if m > 0.0 && m.is_finite() => Ok(ProbeSpacing(Some(Some(m)))),
        _ => Err(format!("{s:?} is not a spacing: give a positive number of metres, auto or off")),
    }
}

/// `kiln bake --help`'s headings and examples.
const LAYOUT: &str = "Lightmap layout";
const SAMPLING: &str = "Sampling";
const WORLD_MAPS: &str = "World-space maps (for dynamic geometry)";
const DISTRIBUTED: &str = "Distributed (shards)";
const EXAMPLES: &str = "\
Examples:
  kiln bake scene.glb -o baked.glb
  kiln bake scene.glb -o baked.glb --quality draft          (a quick look)
  kiln bake scene.glb -o baked.glb --sky 0.4,0.45,0.5       (add a uniform sky)
  kiln bake scene.glb -o baked.glb --quality final --report report/
Then: kiln view baked.glb, kiln render baked.glb -o out.png, kiln web baked.glb -o site";

/// `--quality`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum QualityArg {
    /// 16 to 64 rays at 10%, unguided, a quarter of the texels: a quick look
    Draft,
    /// 32 to 256 rays at 5%, guided (also spelt `default`)
    #[value(alias = "default")]
    Standard,
    /// 64 to 1024 rays at 2%, guided
    Final,
}

/// `--directional` and `--reflection-probes`.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum DirectionalArg {
    Auto,
    On,
    Off,
}

impl DirectionalArg {
    fn mode(self) -> kiln_bake::Directional {
        match self {
            DirectionalArg::Auto => kiln_bake::Directional::Auto,
            DirectionalArg::On => kiln_bake::Directional::On,
            DirectionalArg::Off => kiln_bake::Directional::Off,
        }
    }
}

#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum LightmapFormatArg {
    Rgbm,
    Ext,
    Both,
}

impl LightmapFormatArg {
    pub fn format(self) -> kiln_bake::output::LightmapFormat {
        match self {
            LightmapFormatArg::Rgbm => kiln_bake::output::LightmapFormat::Rgbm,
            LightmapFormatArg::Ext => kiln_bake::output::LightmapFormat::Ext,
            LightmapFormatArg::Both => kiln_bake::output::LightmapFormat::Both,
        }
    }
}

impl QualityArg {
    fn preset(self) -> kiln_bake::Quality {
        match self {
            QualityArg::Draft => kiln_bake::Quality::Draft,
            QualityArg::Standard => kiln_bake::Quality::Default,
            QualityArg::Final => kiln_bake::Quality::Final,
        }
    }
}

/// `R,G,B`: three finite non-negative numbers (linear radiance).
fn parse_rgb(s: &str) -> Result<[f32; 3], String> {
    let c: Vec<f32> =
        s.split(',').map(|x| x.trim().parse::<f32>().map_err(|_| format!("{x:?} is not a number"))).collect::<Result<_, _>>()?;
    match c[..] {
        [r, g, b] if c.iter().all(|x| x.is_finite() && *x >= 0.0) => Ok([r, g, b]),
        _ => Err(format!("{s:?}: expected R,G,B, three non-negative numbers")),
    }
}

/// `HORIZON_R,G,B:ZENITH_R,G,B`.
fn parse_sky_gradient(s: &str) -> Result<([f32; 3], [f32; 3]), String> {
    let (h, z) = s.split_once(':').ok_or_else(|| format!("{s:?}: expected HORIZON_R,G,B:ZENITH_R,G,B"))?;
    Ok((parse_rgb(h)?, parse_rgb(z)?))
}

/// A progress bar on a terminal, a line per stage and quarter otherwise; Ctrl-C cancels.
pub struct Reporter {
    bar: Option<indicatif::ProgressBar>,
    total: AtomicU64,
    done: AtomicU64,
    stage: Mutex<String>,
    last_quarter: AtomicU64,
    interrupted: &'static AtomicBool,
}

impl Reporter {
    /// Takes the progress bar off the terminal.
    pub fn clear(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }

    /// Whether Ctrl-C or SIGTERM stopped the bake.
    pub fn interrupted(&self) -> bool {
        self.interrupted.load(Ordering::Relaxed)
    }
}

impl Progress for Reporter {
    fn stage(&self, name: &str, total: u64) {
        self.total.store(total, Ordering::Relaxed);
        self.done.store(0, Ordering::Relaxed);
        self.last_quarter.store(0, Ordering::Relaxed);
        *self.stage.lock().unwrap() = name.to_string();
        match &self.bar {
            Some(bar) => {
                bar.set_length(total);
                bar.set_position(0);
                bar.set_message(name.to_string());
            }
            None => crate::say::info!("kiln: bake: {name} ({total} items)"),
        }
    }

    fn advance(&self, n: u64) {
        let done = self.done.fetch_add(n, Ordering::Relaxed) + n;
        match &self.bar {
            Some(bar) => bar.set_position(done),
            None => {
                let total = self.total.load(Ordering::Relaxed).max(1);
                let quarter = done * 4 / total;
                if quarter > self.last_quarter.fetch_max(quarter, Ordering::Relaxed) && quarter < 4 {
                    crate::say::info!("kiln: bake: {} {}%", self.stage.lock().unwrap(), quarter * 25);
                }
            }
        }
    }

    fn cancelled(&self) -> bool {
        self.interrupted.load(Ordering::Relaxed)
    }
}

static INTERRUPTED: AtomicBool = AtomicBool::new(false);

/// Whether Ctrl-C or SIGTERM came (after [`start`]).
pub fn interrupted() -> bool {
    INTERRUPTED.load(Ordering::Relaxed)
}

pub fn run(a: BakeArgs) -> anyhow::Result<()> {
    if a.watch {
        return crate::watch::run(&a);
    }
    let options = a.options()?;
    output::check_output_folder(&a.output)?;
    match (a.shard.is_some(), output::is_part(&a.output)) {
        (true, false) => bail!("{}: a shard's output is a shard file: name it FILE.part", a.output.display()),
        (false, true) => bail!("{}: a .part file is what a shard writes: give --shard I/N, or name it FILE.glb", a.output.display()),
        _ => {}
    }
    start(&a);
    let scene = say::timed("import", || crate::render::load_scene(&a.input, &a.files.import_options()))?;
    warn_if_unlit(&scene, &options, &a.input);
    if let Some(shard) = a.shard {
        return crate::shard::bake_shard(&a, shard, &scene, &options, &reporter());
    }
    let reporter = reporter();
    let baked =
        say::timed("bake", || kiln_bake::bake(&scene, &options, &reporter)).map_err(|e| anyhow::anyhow!("{}: {e}", a.input.display()))?;
    finish(&a, &baked, &reporter)
}

/// Before a bake: the thread count, and Ctrl-C or SIGTERM to stop it between texels (nothing
/// is written then).
pub fn start(a: &BakeArgs) {
    if let Some(threads) = a.threads {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build_global().ok();
    }
    let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::Relaxed));
}

/// Where a bake reports: a progress bar on a terminal (none with --quiet), lines otherwise.
pub fn reporter() -> Reporter {
    let bar = (std::io::stderr().is_terminal() && !crate::say::quiet()).then(|| {
        let bar = indicatif::ProgressBar::new(0);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{msg:>16} [{bar:40}] {pos}/{len} {elapsed}/{duration}")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        bar
    });
    Reporter {
        bar,
        total: AtomicU64::new(0),
        done: AtomicU64::new(0),
        stage: Mutex::new(String::new()),
        last_quarter: AtomicU64::new(0),
        interrupted: &INTERRUPTED,
    }
}

/// After a bake (whole, or merged from shards): the baked file, the dump and report asked
/// for, and the summary.
pub fn finish(a: &BakeArgs, baked: &kiln_bake::Baked, reporter: &Reporter) -> anyhow::Result<()> {
    reporter.clear();
    if INTERRUPTED.load(Ordering::Relaxed) {
        bail!("{}: interrupted; no output written", a.input.display());
    }
    let format = a.lightmap_format.format();
    let bytes = kiln_bake::output::write_baked_glb_as(&a.input, &baked.output, &a.files.import_options(), format)
        .map_err(|e| anyhow::anyhow!("{}: {e}", a.input.display()))?;
    if let Some(dir) = &a.dump {
        dump_layers(dir, &baked.output)?;
    }
    if let Some(dir) = &a.report {
        crate::bake_report::write_report(dir, baked)?;
    }
    say::timed("write", || output::write_gltf(&a.output, &bytes))?;
    let s = &baked.stats;
    crate::say::info!(
        "kiln: baked {} texels ({} surface points) on {} page(s), {} rays in {:.2} s ({:.1} M rays/s, {}); wrote {}",
        s.texels,
        s.surface_points,
        s.pages,
        s.rays,
        s.seconds,
        s.rays as f64 / s.seconds.max(1e-9) / 1e6,
        if s.caster == "embree" { "Embree" } else { "kiln's BVH" },
        a.output.display()
    );
    if let Some(p) = &s.probes {
        eprintln!(
            "kiln: light probes: {} ({} dropped inside solids), {} tetrahedra ({} cut by walls), {:.2} s, {} bytes",
            p.probes, p.dropped, p.tetrahedra, p.cut, p.seconds, p.bytes
        );
    }
    if let Some(r) = &s.reflections {
        crate::say::info!(
            "kiln: reflection probes: {} of {r2}x{r2} texels a face, {} bytes, {:.2} s",
            r.probes,
            r.bytes,
            r.seconds,
            r2 = r.size
        );
    }
    if baked.output.direction.is_some() {
        crate::say::info!("kiln: direction pages for normal maps; bytes per texel {}", crate::bake_report::texel_bytes(&baked.output));
    }
    if !s.soft_samples.is_empty() && s.texels > 0 {
        let passes: Vec<String> = s.soft_samples.iter().map(|(name, n)| format!("{name} {n:.0}")).collect();
        crate::say::info!("kiln: soft-light rays per texel: {}", passes.join(", "));
    }
    for (stage, secs) in &s.stage_seconds {
        say::detail_line(format_args!("kiln: time: bake stage {stage} {secs:.3} s"));
    }
    crate::say::info!("kiln: bounces: {}", bounces_done(a, s.bounce_tail));
    let out = shell_word(&a.output.display().to_string());
    crate::say::info!("kiln: next: kiln view {out} (a window), kiln render {out} -o out.png, or kiln web {out} -o site");
    Ok(())
}

/// What the bake did about bounces, for the summary: how many it gathered and whether it
/// added the estimated tail (`tail`: its share of the baked light).
fn bounces_done(a: &BakeArgs, tail: Option<f64>) -> String {
    match (a.bounces, tail) {
        (Bounces::Exactly(n), _) => format!("exactly {n} gathered, no tail"),
        (Bounces::Auto, Some(t)) => {
            format!("auto: {AUTO_BOUNCES} gathered, plus the rest estimated as a series ({:.1}% of the baked light)", 100.0 * t)
        }
        (Bounces::Auto, None) if a.no_bounce_tail => format!("auto: {AUTO_BOUNCES} gathered, no tail (--no-bounce-tail)"),
        (Bounces::Auto, None) => format!("auto: {AUTO_BOUNCES} gathered, no tail (no light came back to estimate one from)"),
    }
}

/// Says, before the work, that a bake has nothing to bake: no punctual light, no emissive
/// material and no sky (its lightmaps would come out black), and how to add one.
fn warn_if_unlit(scene: &kiln_scene::Scene, options: &BakeOptions, input: &Path) {
    let lights = !scene.light_instances().is_empty();
    let emitters = scene.materials.iter().any(|m| m.emissive.max_element() > 0.0);
    let sky = options.sky.is_some_and(|s| !s.is_black()) || crate::args::baked_sky(scene).is_some();
    if !(lights || emitters || sky) {
        eprintln!(
            "kiln: warning: {}: no light, emissive material or sky to bake, so the lightmaps will be black; \
             add a light to the file (from Blender: tick Include > Punctual Lights in the glTF exporter) \
             or give the bake a sky (--sky 0.5,0.5,0.5)",
            input.display()
        );
    }
}

/// `s` as one word for a shell: as it is when it holds nothing a shell reads, else quoted.
fn shell_word(s: &str) -> String {
    if !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "._/-+=:,@".contains(c)) {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

fn dump_layers(dir: &Path, out: &kiln_bake::output::BakeOutput) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("{}: cannot create the folder", dir.display()))?;
    for (kind, pages) in &out.layers {
        let name = match kind {
            kiln_scene::LayerKind::Baked => "baked".to_string(),
            kiln_scene::LayerKind::Light { light } => format!("light{light}"),
        };
        for (p, texels) in pages.iter().enumerate() {
            let (w, h) = out.page_sizes[p];
            output::write_atomically(&dir.join(format!("{name}-page{p}.pfm")), &kiln_scene::pfm::encode(w, h, texels))?;
        }
    }
    for m in &out.world_maps {
        let name = m.light.map_or("world-all".to_string(), |l| format!("world-light{l}"));
        output::write_atomically(&dir.join(format!("{name}.pfm")), &kiln_scene::pfm::encode(m.width, m.height, &m.texels))?;
    }
    crate::say::info!("kiln: wrote the layers as linear float PFM images into {}", dir.display());
    Ok(())
}
