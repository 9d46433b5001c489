//! Shared helpers for the CLI integration tests: run `kiln`, scratch folders, the glTF builder.
//! Test assets come from `kiln_testkit::asset`, which fails the test when one is missing.
#![allow(dead_code)]

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc::Receiver;
use std::thread::JoinHandle;

/// The `kiln` binary, with `glGetError` checked after every frame step: a GL fault fails
/// the test instead of passing silently.
pub fn kiln() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_kiln"));
    c.env("KILN_GL_DEBUG", "1");
    c
}

/// A running `kiln` whose standard error arrives line by line on `lines` as it is written;
/// `all` gives the whole of it once the process has ended.
pub struct Streaming {
    pub child: Child,
    pub lines: Receiver<String>,
    pub all: JoinHandle<String>,
}

/// Starts `command` with no standard input or output, reading its standard error on a thread.
pub fn spawn_streaming(mut command: Command) -> Streaming {
    let mut child = command.stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::piped()).spawn().expect("start kiln");
    let (tx, lines) = std::sync::mpsc::channel::<String>();
    let stderr = child.stderr.take().unwrap();
    let all = std::thread::spawn(move || {
        let mut all = String::new();
        for line in std::io::BufReader::new(stderr).lines().map_while(Result::ok) {
            let _ = tx.send(line.clone());
            all.push_str(&line);
            all.push('\n');
        }
        all
    });
    Streaming { child, lines, all }
}

/// Flags that hold `kiln render`'s final view to its linear contract: exposure 0 (not auto)
/// and no tone curve, so pixels are the linear radiance clamped at 1 and sRGB-encoded, which
/// is what the oracles compute.
pub const LINEAR_FINAL: [&str; 4] = ["--exposure", "0", "--tonemap", "none"];

/// A fresh, empty folder for one test's files.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("kiln-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Refusing bad input must not start the work: well under this.
pub const FAIL_FAST: std::time::Duration = std::time::Duration::from_secs(10);
/// Address-space cap (KiB) for runs that must refuse their input: refusing needs nowhere near this.
pub const MEMORY_CAP_KIB: u64 = 1 << 20;

/// The `kiln` binary, under [`MEMORY_CAP_KIB`] where `ulimit -v` works (best effort: a huge
/// allocation then aborts instead of swapping), else as it is.
pub fn kiln_capped(cap_memory: bool) -> Command {
    let kiln = env!("CARGO_BIN_EXE_kiln");
    if cap_memory && cfg!(unix) {
        let mut c = Command::new("sh");
        c.arg("-c").arg(format!("ulimit -v {MEMORY_CAP_KIB} 2>/dev/null; exec \"$0\" \"$@\"")).arg(kiln);
        c
    } else {
        Command::new(kiln)
    }
}

/// A fresh folder per test with an empty `out/` in it, removed afterwards unless the test
/// failed (then it is kept to look at).
pub struct Scratch(pub PathBuf);

impl Scratch {
    /// `kind` names the test file, `test` the test.
    pub fn new(kind: &str, test: &str) -> Scratch {
        let dir = std::env::temp_dir().join(format!("kiln-{kind}-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("out")).unwrap();
        Scratch(dir)
    }
    /// The output folder, which a refused run must leave empty.
    pub fn out(&self) -> PathBuf {
        self.0.join("out")
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// Runs kiln with `args` and the extra environment; panics with stderr if it fails.
pub fn run_ok(args: &[&str], env: &[(&str, &str)]) -> Output {
    KilnRun { args: args.iter().map(Into::into).collect(), env: Vec::new(), out: PathBuf::new() }.env(env).run_ok()
}

/// A `kiln render` or `kiln bake` command line, built up and then run: the one place the tests
/// spell out an input, an output and the common options.
///
/// ```ignore
/// let rgba = KilnRun::render(&file, &png).linear().size(80, 60).args(["--view", "albedo"]).rgba();
/// let out = KilnRun::bake(&file, &glb).args(["--samples", "1"]).run_ok();
/// ```
pub struct KilnRun {
    args: Vec<std::ffi::OsString>,
    env: Vec<(String, String)>,
    out: PathBuf,
}

impl KilnRun {
    fn command(verb: &str, input: &Path, out: &Path) -> Self {
        let args = vec![verb.into(), input.into(), "-o".into(), out.into()];
        KilnRun { args, env: Vec::new(), out: out.to_path_buf() }
    }

    /// `kiln render INPUT -o OUT`.
    pub fn render(input: &Path, out: &Path) -> Self {
        Self::command("render", input, out)
    }

    /// `kiln bake INPUT -o OUT`.
    pub fn bake(input: &Path, out: &Path) -> Self {
        Self::command("bake", input, out)
    }

    /// Appends arguments.
    pub fn args<S: AsRef<std::ffi::OsStr>>(mut self, args: impl IntoIterator<Item = S>) -> Self {
        self.args.extend(args.into_iter().map(|a| a.as_ref().to_os_string()));
        self
    }

    /// Adds environment variables for the run.
    pub fn env(mut self, env: &[(&str, &str)]) -> Self {
        self.env.extend(env.iter().map(|(k, v)| (k.to_string(), v.to_string())));
        self
    }

    /// The final view held to its linear contract ([`LINEAR_FINAL`]).
    pub fn linear(self) -> Self {
        self.args(LINEAR_FINAL)
    }

    /// `--size WxH`.
    pub fn size(self, width: u32, height: u32) -> Self {
        self.args(["--size".to_string(), format!("{width}x{height}")])
    }

    /// `--eye`, `--target` (as `x,y,z`) and `--fov-y` (degrees).
    pub fn camera(self, eye: glam::Vec3, target: glam::Vec3, fov_y_degrees: f32) -> Self {
        let xyz = |v: glam::Vec3| format!("{},{},{}", v.x, v.y, v.z);
        self.args(["--eye".to_string(), xyz(eye), "--target".to_string(), xyz(target), "--fov-y".to_string(), fov_y_degrees.to_string()])
    }

    /// Runs it (with [`kiln`]'s GL checks); panics with stderr unless it succeeds.
    pub fn run_ok(self) -> Output {
        let mut cmd = kiln();
        cmd.args(&self.args).envs(self.env.iter().map(|(k, v)| (k, v)));
        let out = cmd.output().expect("kiln runs");
        let line = self.args.iter().map(|a| a.to_string_lossy()).collect::<Vec<_>>().join(" ");
        assert!(out.status.success(), "kiln {line} failed:\n{}", String::from_utf8_lossy(&out.stderr));
        out
    }

    /// [`run_ok`](Self::run_ok), then the rendered PNG: (width, height, RGBA8).
    pub fn image(self) -> (u32, u32, Vec<u8>) {
        let out = self.out.clone();
        self.run_ok();
        kiln_testkit::load_png_rgba(&out)
    }

    /// [`image`](Self::image)'s pixels.
    pub fn rgba(self) -> Vec<u8> {
        self.image().2
    }

    /// Runs it as [`kiln_capped`] does (no GL checks, the address space capped if asked),
    /// whatever its exit; returns what it did and how long it took.
    pub fn timed(self, cap_memory: bool) -> (Output, std::time::Duration) {
        let start = std::time::Instant::now();
        let mut cmd = kiln_capped(cap_memory);
        cmd.args(&self.args).envs(self.env.iter().map(|(k, v)| (k, v)));
        let out = cmd.output().expect("cannot run kiln");
        (out, start.elapsed())
    }
}

/// The three GL configurations every GPU test runs under: as queried, an honest ES 2.0
/// context, and the GLES2 minimums forced.
pub const GL_CONFIGS: &[(&str, &[(&str, &str)])] = &[
    ("default", &[]),
    ("es2.0", &[("MESA_GLES_VERSION_OVERRIDE", "2.0")]),
    ("minimums", &[("KILN_GLES2_MINIMUMS", "1"), ("MESA_GLES_VERSION_OVERRIDE", "2.0")]),
];

/// The tests' one glTF builder (typed accessors into one buffer, JSON arrays appended to by
/// name), from kiln-testkit.
pub use kiln_testkit::GltfBuilder;

/// The shadow oracle: for each pixel's first hit seen from `cam`, is the segment to `light`
/// blocked? (`None` where the camera sees nothing.) Pixels near silhouettes, creases and
/// shadow boundaries are marked `excluded`: "edge pixels aside".
pub struct ShadowOracle {
    pub lit: Vec<Option<bool>>,
    pub excluded: Vec<bool>,
}

impl ShadowOracle {
    pub fn new(
        rays: &kiln_testkit::RayScene,
        image: &kiln_testkit::OracleImage,
        cam: &kiln_testkit::OracleCamera,
        light: glam::Vec3,
        scale: f32,
    ) -> Self {
        let (w, h) = (cam.width, cam.height);
        let lit: Vec<Option<bool>> = image
            .hits
            .iter()
            .enumerate()
            .map(|(i, hit)| {
                hit.as_ref().map(|hit| {
                    let view = cam.ray(i as u32 % w, i as u32 / w).dir;
                    // Step off the surface on the side the camera sees, against
                    // self-intersection: the back of a thin wall lit from the front is dark,
                    // because the wall itself is in the way.
                    let n = if hit.geometric_normal.dot(view) <= 0.0 { hit.geometric_normal } else { -hit.geometric_normal };
                    let origin = hit.position + n * (1e-4 * scale);
                    let to = light - origin;
                    let dist = to.length();
                    !rays.occluded(origin, to / dist, dist)
                })
            })
            .collect();
        // Shadow boundaries are edges too: where the answer changes within a pixel.
        let boundary: Vec<bool> = (0..lit.len())
            .map(|i| {
                let (x, y) = ((i as u32 % w) as i32, (i as u32 / w) as i32);
                (-1..=1).any(|dy| {
                    (-1..=1).any(|dx| {
                        let (nx, ny) = (x + dx, y + dy);
                        nx >= 0 && ny >= 0 && nx < w as i32 && ny < h as i32 && lit[(ny as u32 * w + nx as u32) as usize] != lit[i]
                    })
                })
            })
            .collect();
        let boundary = kiln_testkit::dilate(&boundary, w, h, 1);
        let edges = kiln_testkit::dilate(&image.edge_mask(), w, h, 1);
        let excluded = boundary.iter().zip(&edges).map(|(a, b)| *a || *b).collect();
        Self { lit, excluded }
    }

    /// (pixels compared, pixels agreeing, per-pixel disagreement) for a shadow-mask view.
    pub fn agreement(&self, rgba: &[u8]) -> (usize, usize, Vec<bool>) {
        let (mut compared, mut agreeing) = (0, 0);
        let mut wrong = vec![false; self.lit.len()];
        for (i, px) in rgba.chunks_exact(4).enumerate() {
            let Some(want) = self.lit[i] else { continue };
            if self.excluded[i] || px[3] == 0 {
                continue;
            }
            compared += 1;
            if (px[0] > 127) == want {
                agreeing += 1;
            } else {
                wrong[i] = true;
            }
        }
        (compared, agreeing, wrong)
    }
}

/// The sRGB encoding of a linear value (clamped to 0..1), as the final image holds it.
pub fn srgb(c: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if c <= 0.0031308 {
        c * 12.92
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// How long one headless Chromium run may take in wall time before it counts as hung (the
/// pages' heaviest run takes about 35 s on a loaded 2-core machine).
pub const BROWSER_HANG: std::time::Duration = std::time::Duration::from_secs(240);

/// Opens `url` in headless Chromium (SwiftShader's WebGL1) at `window` (W, H) with `extra`
/// flags, writing a screenshot to `shot` if given; returns (document.title, the DOM).
///
/// Chromium's virtual time may advance while the page waits on work that is no network fetch
/// (its images decoding), so on a loaded machine the budget can run out before the first
/// frame: a page still titled `kiln: loading` is opened again (twice at most, with a larger
/// budget). Any other title, an error included, is returned as it is. Headless Chromium
/// now and then hangs at start on a loaded machine, idle: a run past [`BROWSER_HANG`] of
/// wall time is killed and tried again (twice at most).
pub fn headless_page(browser: &str, url: &str, window: (u32, u32), extra: &[&str], shot: Option<&Path>) -> (String, String) {
    let mut last = (String::new(), String::new());
    let mut hangs = 0;
    for budget in [10_000, 30_000, 60_000] {
        let mut c = Command::new("timeout");
        c.args(["--kill-after=10", &BROWSER_HANG.as_secs().to_string(), browser]);
        c.args(["--headless=new", "--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--disable-gpu-sandbox"])
            .args(extra)
            .args(["--hide-scrollbars", "--force-device-scale-factor=1"])
            .arg(format!("--virtual-time-budget={budget}"))
            .arg(format!("--window-size={},{}", window.0, window.1));
        if let Some(shot) = shot {
            c.arg(format!("--screenshot={}", shot.display()));
        }
        let out = c.args(["--dump-dom", url]).output().expect("chromium runs");
        if matches!(out.status.code(), Some(124 | 137)) && hangs < 2 {
            hangs += 1;
            eprintln!("{url}: chromium ran past {BROWSER_HANG:?} (hung); opening it again");
            continue;
        }
        let dom = String::from_utf8_lossy(&out.stdout).into_owned();
        assert!(out.status.success(), "chromium failed:\n{dom}\n{}", String::from_utf8_lossy(&out.stderr));
        let title = dom.split("<title>").nth(1).and_then(|t| t.split("</title>").next()).unwrap_or("(no title)").to_string();
        if title != "kiln: loading" {
            return (title, dom);
        }
        eprintln!("{url}: still loading after {budget} ms of virtual time; opening it again");
        last = (title, dom);
    }
    last
}
