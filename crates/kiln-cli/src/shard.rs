//! `kiln bake --shard I/N` and `kiln merge`: one bake split over processes or machines, in
//! rounds (docs/distributed.md). A shard file carries the bake's key (the input's bytes and
//! scene, the settings and N) and, as its meta, the bake's own command line and folder, so that
//! `kiln merge` needs only the shard files: it parses that command line with `kiln bake`'s own
//! flags and finishes the bake as `kiln bake` does.

use crate::bake::{finish, reporter, start, BakeArgs};
use crate::output;
use anyhow::{bail, Context};
use clap::{Args, Parser};
use kiln_bake::shard::{bake_key, scene_digest, Ledger, ShardPart, MAX_SHARDS};
use kiln_bake::{bake_share, BakeOptions, Role, Share};
use std::path::{Path, PathBuf};

#[derive(Args)]
#[command(after_help = MERGE_EXAMPLES)]
pub struct MergeArgs {
    /// Every shard file of the round (`kiln bake --shard I/N -o PART`), in any order
    #[arg(required = true, value_name = "PART")]
    pub parts: Vec<PathBuf>,
    /// The baked .glb to write once the last round is merged (temporary file, then renamed):
    /// the same bytes as `kiln bake` with the shards' flags
    #[arg(short, long, value_name = "FILE")]
    pub output: PathBuf,
    /// The ledger of the rounds merged so far: read when it exists, and rewritten with this
    /// round when the bake needs another (needed for bakes of more than one round: any with
    /// bounces, a sky or emissive surfaces)
    #[arg(long, value_name = "FILE")]
    pub ledger: Option<PathBuf>,
    /// Read the scene here instead of where the shards' command line named it (its bytes
    /// must be the same)
    #[arg(long, value_name = "FILE")]
    pub input: Option<PathBuf>,
}

const MERGE_EXAMPLES: &str = "\
Examples (a bake of one round, direct light only, in 2 shards):
  kiln bake scene.glb -o a.part --shard 1/2 --bounces 0
  kiln bake scene.glb -o b.part --shard 2/2 --bounces 0
  kiln merge a.part b.part -o baked.glb
Bakes with soft light take rounds: bake every shard with --ledger L, merge them with
--ledger L, and repeat until the merge writes the .glb (tools/ray/kiln_ray.py does this)";

/// `I/N`, 1 <= I <= N <= [`MAX_SHARDS`].
pub fn parse_shard(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("{s:?}: expected I/N, shard I of N, 1 <= I <= N <= {MAX_SHARDS} (e.g. 2/3)");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    match (i.trim().parse::<u32>(), n.trim().parse::<u32>()) {
        (Ok(i), Ok(n)) if (1..=n).contains(&i) && n <= MAX_SHARDS => Ok((i, n)),
        _ => Err(bad()),
    }
}

/// What a shard file's meta holds: the folder and command line of `kiln bake`.
fn meta() -> anyhow::Result<Vec<u8>> {
    let cwd = std::env::current_dir().context("cannot read the current folder")?;
    let args: Vec<String> = std::env::args_os()
        .skip_while(|a| a != "bake")
        .skip(1)
        .map(|a| a.into_string().map_err(|a| anyhow::anyhow!("{}: a sharded bake's arguments must be UTF-8", a.to_string_lossy())))
        .collect::<anyhow::Result<_>>()?;
    let cwd = cwd.to_str().context("a sharded bake's folder must have a UTF-8 path")?;
    Ok(serde_json::to_vec(&serde_json::json!({ "cwd": cwd, "args": args }))?)
}

/// The bake's key: the input file's bytes and the scene kiln read from it, the settings
/// (every flag but where files go and the thread count) and the shard count.
fn key(a: &BakeArgs, scene: &kiln_scene::Scene, count: u32) -> anyhow::Result<[u8; 32]> {
    let mut input = std::fs::read(&a.input).with_context(|| format!("{}: cannot read", a.input.display()))?;
    input.extend_from_slice(&scene_digest(scene));
    let settings = BakeArgs {
        input: PathBuf::new(),
        output: PathBuf::new(),
        dump: None,
        report: None,
        threads: None,
        shard: None,
        ledger: None,
        files: crate::args::FileAccess::default(),
        ..a.clone()
    };
    Ok(bake_key(&input, &format!("{} {settings:?}", env!("CARGO_PKG_VERSION")), count))
}

/// `kiln bake IN -o PART --shard I/N [--ledger L]`: shard I's share of the round after the
/// ledger's, written to PART.
pub fn bake_shard(
    a: &BakeArgs,
    (i, n): (u32, u32),
    scene: &kiln_scene::Scene,
    o: &BakeOptions,
    progress: &crate::bake::Reporter,
) -> anyhow::Result<()> {
    let key = key(a, scene, n)?;
    let ledger = match &a.ledger {
        Some(path) => {
            let l = read_ledger(path)?;
            if l.count != n {
                bail!("{}: the ledger of a bake in {} shards, not {n}", path.display(), l.count);
            }
            if l.key != key {
                bail!("{}: the ledger of another bake (its input or settings differ from these)", path.display());
            }
            l
        }
        None => Ledger::new(key, n, meta()?),
    };
    let part = match bake_share(scene, o, progress, &ledger, Role::Shard { index: i - 1 }) {
        Ok(Share::Part(p)) => p,
        Ok(_) => bail!("{}: the bake did not stop at a round (a bug)", a.input.display()),
        Err(e) => bail!("{}: {e}", a.ledger.as_deref().unwrap_or(&a.input).display()),
    };
    progress.clear();
    if progress.interrupted() {
        bail!("{}: interrupted; no output written", a.input.display());
    }
    output::write_atomically(&a.output, &part.encode())?;
    crate::say::info!(
        "kiln: shard {i}/{n}, round {}: {}, texels {}..{} of {}; wrote {}",
        part.round + 1,
        part.name,
        part.start,
        part.end,
        part.jobs,
        a.output.display()
    );
    Ok(())
}

fn read_ledger(path: &Path) -> anyhow::Result<Ledger> {
    let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read the ledger", path.display()))?;
    Ledger::decode(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))
}

/// The bake's own flags, as a shard's meta recorded them.
#[derive(Parser)]
#[command(name = "kiln bake")]
struct Stored {
    #[command(flatten)]
    bake: BakeArgs,
}

/// `kiln merge PART... -o OUT.glb [--ledger L]`.
pub fn run(m: MergeArgs) -> anyhow::Result<()> {
    output::check_output_folder(&m.output)?;
    let mut parts = Vec::new();
    for path in &m.parts {
        let bytes = std::fs::read(path).with_context(|| format!("{}: cannot read the shard", path.display()))?;
        let part = ShardPart::decode(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        parts.push((path.display().to_string(), part));
    }
    let first = &parts[0].1;
    let ledger = match &m.ledger {
        Some(path) if path.exists() => read_ledger(path)?,
        _ => Ledger::new(first.key, first.count, first.meta.clone()),
    };
    let merged = ledger.append(&parts).map_err(anyhow::Error::msg)?;
    let mut a = stored_args(&merged.meta)?;
    if let Some(input) = &m.input {
        a.input = input.clone();
    }
    a.output = m.output.clone();
    let options = a.options()?;
    start(&a);
    let scene = crate::render::load_scene(&a.input, &a.files.import_options())?;
    if key(&a, &scene, merged.count)? != merged.key {
        bail!("{}: not the input the shards baked (its bytes or the scene read from it differ)", a.input.display());
    }
    let progress = reporter();
    let round = merged.rounds.len();
    match bake_share(&scene, &options, &progress, &merged, Role::Merge).map_err(|e| anyhow::anyhow!("{}: {e}", a.input.display()))? {
        Share::Done(baked) => {
            finish(&a, &baked, &progress)?;
            // The ledger holds every round now: no shard of this bake is left to bake.
            if let Some(path) = &m.ledger {
                output::write_atomically(path, &merged.encode())?;
            }
            crate::say::info!("kiln: merged {} shards over {round} round(s)", merged.count);
            println!("done {}", m.output.display());
        }
        Share::NeedsRound { round } => {
            progress.clear();
            let Some(path) = &m.ledger else {
                bail!(
                    "{}: this bake takes more than one round (it has soft light: bounces, a sky or emitters); \
                     give --ledger FILE to keep the rounds merged",
                    m.parts[0].display()
                );
            };
            output::write_atomically(path, &merged.encode())?;
            crate::say::info!(
                "kiln: merged round {round} of {} shards; wrote the ledger {}; next: bake round {} (--shard I/{} --ledger {})",
                merged.count,
                path.display(),
                round + 1,
                merged.count,
                path.display()
            );
            println!("round {}", round + 1);
        }
        Share::Part(_) => bail!("the merge gathered a shard (a bug)"),
    }
    Ok(())
}

/// The bake's flags from a shard's meta, with its input and allowed folders taken relative to
/// the folder the shard ran in.
fn stored_args(meta: &[u8]) -> anyhow::Result<BakeArgs> {
    let v: serde_json::Value = serde_json::from_slice(meta).context("the shards' command line cannot be read")?;
    let cwd = PathBuf::from(v["cwd"].as_str().unwrap_or("."));
    let args: Vec<String> =
        v["args"].as_array().map(|a| a.iter().filter_map(|s| s.as_str().map(String::from)).collect()).unwrap_or_default();
    let stored = Stored::try_parse_from(std::iter::once("kiln bake".to_string()).chain(args))
        .map_err(|e| anyhow::anyhow!("the shards' command line does not parse: {}", e.to_string().lines().next().unwrap_or("")))?;
    let mut a = stored.bake;
    a.input = cwd.join(&a.input);
    a.files.allow_path = a.files.allow_path.iter().map(|p| cwd.join(p)).collect();
    // Where the shards ran is not where the merge runs: their dump, report and threads stay
    // there.
    (a.shard, a.ledger, a.dump, a.report, a.threads) = (None, None, None, None, None);
    Ok(a)
}
