//! `kiln`: bake and render worlds for OpenGL ES 2.0-class GPUs.

#![deny(unsafe_op_in_unsafe_fn)]

mod args;
mod bake;
mod bake_report;
mod bench;
mod demo;
mod info;
mod output;
mod render;
mod say;
mod shard;
mod view;
mod watch;
mod web;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "kiln", version, about = "Bake and render glTF worlds for OpenGL ES 2.0-class GPUs", long_about = None)]
// Help wraps to the terminal, and never wider than 100 columns (subcommands inherit it).
#[command(max_term_width = 100)]
#[command(after_help = "\
Start with `kiln demo` (no input needed). On your own file:
  kiln bake scene.glb -o baked.glb
  kiln view baked.glb
  kiln web baked.glb -o site")]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Say only warnings and errors: no progress, no lines saying what was chosen, written or
    /// comes next
    #[arg(short, long, global = true, conflicts_with = "verbose", help_heading = "Global")]
    quiet: bool,
    /// Say more: how long each step took (import, bake, upload, render, write)
    #[arg(short, long, global = true, action = clap::ArgAction::Count, help_heading = "Global")]
    verbose: u8,
}

#[derive(Subcommand)]
enum Command {
    /// Bake and render a procedural courtyard with a walking character: every technique, no
    /// input needed
    Demo(demo::DemoArgs),
    /// Bake a glTF scene's light into lightmaps (and world-space maps for characters), written
    /// as a .glb
    Bake(bake::BakeArgs),
    /// Join the shard files of a bake split with `kiln bake --shard I/N` (a round at a time):
    /// the same bytes as the whole bake
    Merge(shard::MergeArgs),
    /// Look around a scene in a window (orbit, fly, lighting modes, debug views, animation)
    View(view::ViewArgs),
    /// Render a glTF scene to a PNG, headless (EGL, no window needed)
    Render(Box<render::RenderArgs>),
    /// Write a folder with a WebGL1 page that draws the baked world as kiln render does
    /// (opens from file://)
    Web(web::WebArgs),
    /// List what a glTF file holds: meshes, materials, textures, lights, cameras, skins,
    /// animations
    Info(info::InfoArgs),
    /// The standard benchmarks (import, render modes, skinning, shadows, bake, prebaked, demo,
    /// scale), side by side
    Bench(bench::BenchArgs),
}

fn main() {
    restore_default_sigpipe();
    let cli = Cli::parse();
    say::set(cli.quiet, cli.verbose);
    let result = match cli.command {
        Command::Bake(a) => bake::run(a),
        Command::Merge(a) => shard::run(a),
        Command::Render(a) => render::run(*a),
        Command::Info(a) => info::run(a),
        Command::Demo(a) => demo::run(a),
        Command::View(a) => view::run(a),
        Command::Bench(a) => bench::run(a),
        Command::Web(a) => web::run(a),
    };
    if let Err(e) = result {
        // One line with the cause first; any detail (shader logs) follows on later lines.
        // A cause's own text may hold line breaks (the JPEG decoder's does): they would split
        // the one line.
        let mut chain = e.chain().map(|c| cli_spelling(c).replace(['\n', '\r'], " ").trim().to_string()).collect::<Vec<_>>();
        chain.dedup();
        eprintln!("kiln: error: {}", chain.join(": "));
        if let Some(details) = e.downcast_ref::<kiln_render::RenderError>().and_then(|r| match r {
            kiln_render::RenderError::Gl(g) => g.details(),
            _ => None,
        }) {
            eprintln!("{details}");
        }
        std::process::exit(1);
    }
}

/// An error's text with the values it names as the command line spells them (`--view
/// shadow-mask`, not the library's `ShadowMask`).
fn cli_spelling(e: &(dyn std::error::Error + 'static)) -> String {
    match e.downcast_ref::<kiln_render::RenderError>() {
        Some(kiln_render::RenderError::ViewNeedsLight(view)) => {
            format!("--view {} needs --light N (`kiln info` lists the lights)", args::value_name(*view))
        }
        _ => e.to_string(),
    }
}

/// `kiln info FILE | head` must end quietly, as other command-line tools do, not panic in
/// `println!`: Rust ignores SIGPIPE, so restore the default action (end the process).
fn restore_default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: setting a signal's disposition to SIG_DFL at start-up, before any thread exists,
    // has no preconditions.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}
