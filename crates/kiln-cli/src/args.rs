//! Parsers for the comma-separated values the CLI takes.

use glam::Vec3;
use std::path::PathBuf;

/// How an imported glTF file is read: which files it may make kiln read (`--allow-path`) and
/// whose light units it follows (`--units`), shared by every
/// subcommand that imports a file the user names.
#[derive(clap::Args, Clone, Debug, Default)]
pub struct FileAccess {
    /// Also let the glTF file's buffer and image URIs name files inside DIR (repeatable).
    /// Without it kiln reads only files inside the glTF file's own folder
    #[arg(long = "allow-path", value_name = "DIR", value_parser = folder, help_heading = "Input")]
    pub allow_path: Vec<PathBuf>,
    /// Whose light units the file follows: blender (emission in watts, times 683 to meet the
    /// lights; Blender's spot cone) or gltf (as written). Default: what the file shows
    #[arg(long, value_name = "blender|gltf", value_parser = units, help_heading = "Input")]
    pub units: Option<kiln_scene::import::Units>,
}

impl FileAccess {
    /// The importer's options for this access rule.
    pub fn import_options(&self) -> kiln_scene::ImportOptions {
        kiln_scene::ImportOptions { allowed_dirs: self.allow_path.clone(), units: self.units.unwrap_or_default(), ..Default::default() }
    }
}

fn units(s: &str) -> Result<kiln_scene::import::Units, String> {
    match s {
        "blender" => Ok(kiln_scene::import::Units::Blender),
        "gltf" => Ok(kiln_scene::import::Units::Gltf),
        _ => Err(format!("{s:?}: expected blender or gltf")),
    }
}

/// The help heading of the flags kept for comparison and profiling, not for pictures.
pub const DIAGNOSTICS: &str = "Diagnostics (comparison and profiling)";

/// A value as the command line spells it (`shadow-mask`, `world-directional`).
pub fn value_name(v: impl clap::ValueEnum) -> String {
    v.to_possible_value().map_or_else(String::new, |p| p.get_name().to_string())
}

/// An existing folder.
pub fn folder(s: &str) -> Result<PathBuf, String> {
    let p = PathBuf::from(s);
    if p.is_dir() {
        Ok(p)
    } else {
        Err(format!("{s:?} is not a folder"))
    }
}

pub fn floats(s: &str, n: &[usize]) -> Result<Vec<f32>, String> {
    let v: Vec<f32> =
        s.split(',').map(|p| p.trim().parse::<f32>().map_err(|_| format!("{p:?} is not a number"))).collect::<Result<_, _>>()?;
    if !n.contains(&v.len()) {
        let counts: Vec<String> = n.iter().map(|x| x.to_string()).collect();
        let counts = match counts.split_last() {
            Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
            _ => counts.join(""),
        };
        return Err(format!("expected {counts} comma-separated numbers, got {}", v.len()));
    }
    if v.iter().any(|x| !x.is_finite()) {
        return Err("numbers must be finite".into());
    }
    Ok(v)
}

pub fn vec3(s: &str) -> Result<Vec3, String> {
    let v = floats(s, &[3])?;
    Ok(Vec3::new(v[0], v[1], v[2]))
}

/// `WxH`, each side 1..=16384.
pub fn size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once(['x', 'X']).ok_or("expected WIDTHxHEIGHT, e.g. 640x480")?;
    let parse = |v: &str| v.trim().parse::<u32>().ok().filter(|&n| (1..=16384).contains(&n));
    match (parse(w), parse(h)) {
        (Some(w), Some(h)) => Ok((w, h)),
        _ => Err("width and height must be whole numbers from 1 to 16384".into()),
    }
}

/// `--exposure`: automatic, or stops.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Exposure {
    /// Metered from the frame.
    Auto,
    /// Light times 2^EV.
    Ev(f32),
}

/// What a frame shows and how: the camera, the exposure, the clock and what moves; the flags
/// `kiln render`, `kiln view` and `kiln web` share, with one name, default and meaning.
#[derive(clap::Args, Clone, Debug)]
pub struct FrameArgs {
    #[command(flatten)]
    pub cam: CameraArgs,
    #[command(flatten)]
    pub look: ExposureArgs,
    #[command(flatten)]
    pub clock: TimeArgs,
    #[command(flatten)]
    pub dynamic: DynamicArgs,
}

/// The camera, frame size and background (part of [`FrameArgs`]).
#[derive(clap::Args, Clone, Debug)]
pub struct CameraArgs {
    /// Image size in pixels, width x height
    #[arg(long, value_name = "WxH", default_value = "640x480", value_parser = size, help_heading = "Camera")]
    pub size: (u32, u32),
    /// Camera position in world units. Without it (and without --camera) the file's first
    /// camera is used; a file with none is framed whole, from in front, right and above
    #[arg(long, value_name = "X,Y,Z", value_parser = vec3, allow_hyphen_values = true, help_heading = "Camera")]
    pub eye: Option<Vec3>,
    /// Point the camera looks at, with --eye (default: the centre of the scene's bounds)
    #[arg(long, value_name = "X,Y,Z", value_parser = vec3, allow_hyphen_values = true, help_heading = "Camera")]
    pub target: Option<Vec3>,
    /// Up direction of an --eye camera
    #[arg(long, value_name = "X,Y,Z", default_value = "0,1,0", value_parser = vec3, allow_hyphen_values = true, help_heading = "Camera")]
    pub up: Vec3,
    /// Vertical field of view in degrees (the horizontal one follows the aspect W/H); a
    /// file's camera keeps its own
    #[arg(long, value_name = "DEGREES", default_value_t = 50.0, help_heading = "Camera")]
    pub fov_y: f32,
    /// Near plane distance (default: 1/1000 of the scene's bounding radius, or a file
    /// camera's own); the far plane is at infinity
    #[arg(long, value_name = "DISTANCE", help_heading = "Camera")]
    pub near: Option<f32>,
    /// Use a camera from the file, by name or index (see `kiln info`); its aspect is
    /// replaced by W/H
    #[arg(long, value_name = "NAME|INDEX", conflicts_with = "eye", help_heading = "Camera")]
    pub camera: Option<String>,
    /// Colour where nothing is drawn, in 0..1 (written as is), or "transparent". Default:
    /// the final view of a file baked with a sky shows that sky; else 0.05,0.05,0.06
    #[arg(long, value_name = "R,G,B[,A]", value_parser = background, help_heading = "Camera")]
    pub background: Option<[f32; 4]>,
}

/// Where nothing is drawn and no sky is shown: a near-black grey.
pub const DEFAULT_BACKGROUND: [f32; 4] = [0.05, 0.05, 0.06, 1.0];

/// The sky a baked file was lit by (none when it was black), for the final view's background.
pub fn baked_sky(scene: &kiln_scene::Scene) -> Option<kiln_scene::Sky> {
    scene.baked.as_ref().and_then(|b| b.sky).filter(|s| !s.is_black())
}

/// Which clips pose the scene, at what time (part of [`FrameArgs`]).
#[derive(clap::Args, Clone, Debug, Default)]
pub struct TimeArgs {
    /// Animation time in the file's own time units (the samplers' input values): a clip whose
    /// first keyframe is at 0.0417 shows it at --time 0.0417. Poses the scene's first clip
    /// unless --animation names another
    #[arg(long, value_name = "TIME", allow_hyphen_values = true, help_heading = "Animation")]
    pub time: Option<f32>,
    /// The clip to play, by name or index (see `kiln info`); without --time, at the clip's
    /// start
    #[arg(long, value_name = "NAME|INDEX", help_heading = "Animation")]
    pub animation: Option<String>,
    /// Wrap times past a clip's end back to its start (default: hold the first/last pose)
    #[arg(long = "loop", help_heading = "Animation")]
    pub looping: bool,
}

/// What moves and casts in the frame: the characters placed into the scene, their shadows and
/// how dynamic geometry takes the baked light (part of [`FrameArgs`]).
#[derive(clap::Args, Clone, Debug)]
pub struct DynamicArgs {
    /// Place a character (a .gltf or .glb) into the scene, repeatable. It plays ANIMATION
    /// (name or index; default its first clip) at --time plus TIME_OFFSET (default 0), e.g.
    /// --add fox.glb@1,0,2,90:Walk:0.5
    #[arg(long = "add", value_name = "PATH@X,Y,Z[,YAW[,SCALE]][:ANIMATION[:TIME_OFFSET]]", help_heading = "Animation")]
    pub add: Vec<String>,
    /// Shadows of dynamic lights and dynamic casters: `volumes` (stencil shadow volumes) or
    /// `off`
    #[arg(long, default_value = "volumes", value_parser = ["volumes", "off"], help_heading = "Lighting and shadows")]
    pub shadows: String,
    /// Count every shadow volume with z-fail (default: z-pass where the eye cannot be
    /// inside; for comparison)
    #[arg(long, help_heading = DIAGNOSTICS)]
    pub zfail: bool,
    /// How a baked file lights dynamic geometry (characters, animated nodes); default: probes
    /// where the file has them, else world-directional
    #[arg(long, value_enum, help_heading = "Lighting and shadows")]
    pub dynamic_lighting: Option<kiln_render::DynamicLighting>,
}

/// How the final view is exposed and tone mapped (part of [`FrameArgs`]).
#[derive(clap::Args, Clone, Copy, Debug)]
pub struct ExposureArgs {
    /// Exposure: `auto` meters the frame, its median luminance to 18% grey (the final,
    /// shadow-volumes, lightmap and light views; the data views take 0), or a number of
    /// stops EV: linear colour times 2^EV before the tone curve and sRGB encoding
    #[arg(long, value_name = "auto|EV", default_value = "auto", value_parser = exposure, allow_hyphen_values = true, help_heading = "Exposure")]
    pub exposure: Exposure,
    /// Physical camera exposure instead: light times 1 / (1.2 * 2^EV100) (for scenes
    /// authored in real units: about 15 for sunlight, 7 indoors)
    #[arg(long, value_name = "EV100", conflicts_with = "exposure", allow_hyphen_values = true, help_heading = "Exposure")]
    pub ev100: Option<f32>,
    /// The tone curve of the picture (the final and shadow-volumes views; the other views
    /// are never tone mapped)
    #[arg(long, value_enum, default_value_t = kiln_render::ToneMap::Neutral, help_heading = "Exposure")]
    pub tonemap: kiln_render::ToneMap,
}

impl ExposureArgs {
    /// The EV the flags fix, or `None` when the exposure is to be metered.
    pub fn fixed_ev(&self) -> Option<f32> {
        match (self.ev100, self.exposure) {
            (Some(ev100), _) => Some(ev100_to_ev(ev100)),
            (None, Exposure::Ev(ev)) => Some(ev),
            (None, Exposure::Auto) => None,
        }
    }
}

/// `auto` or a finite number of stops.
pub fn exposure(s: &str) -> Result<Exposure, String> {
    if s == "auto" {
        return Ok(Exposure::Auto);
    }
    match s.trim().parse::<f32>() {
        Ok(ev) if ev.is_finite() && ev.abs() <= 64.0 => Ok(Exposure::Ev(ev)),
        _ => Err(format!("{s:?} is neither auto nor a number of stops between -64 and 64")),
    }
}

/// A physical camera's EV100 as kiln's exposure: light times 1 / (1.2 * 2^EV100), so
/// EV = -EV100 - log2(1.2) (the saturation-based sensitivity of Filament's camera).
pub fn ev100_to_ev(ev100: f32) -> f32 {
    -ev100 - 1.2f32.log2()
}

/// `R,G,B[,A]` in 0..1, or `transparent`.
pub fn background(s: &str) -> Result<[f32; 4], String> {
    if s == "transparent" {
        return Ok([0.0; 4]);
    }
    let v = floats(s, &[3, 4])?;
    if v.iter().any(|x| !(0.0..=1.0).contains(x)) {
        return Err("background components must lie in 0..1".into());
    }
    Ok([v[0], v[1], v[2], v.get(3).copied().unwrap_or(1.0)])
}

/// `NEAR,FAR` with NEAR < FAR.
pub fn range(s: &str) -> Result<(f32, f32), String> {
    let v = floats(s, &[2])?;
    if v[0] >= v[1] {
        return Err("the first value must be smaller than the second".into());
    }
    Ok((v[0], v[1]))
}

/// `linear:START:END[:R,G,B]` or `exp:DENSITY[:R,G,B]` (colour linear, default 0.6,0.65,0.7).
pub fn fog(s: &str) -> Result<kiln_render::Fog, String> {
    let parts: Vec<&str> = s.split(':').collect();
    let color = |p: Option<&&str>| p.map(|c| vec3(c)).transpose().map(|c| c.unwrap_or(Vec3::new(0.6, 0.65, 0.7)));
    let num = |p: &str| p.parse::<f32>().ok().filter(|v| v.is_finite() && *v >= 0.0).ok_or(format!("{p:?} is not a non-negative number"));
    match parts.as_slice() {
        ["linear", start, end, rest @ ..] if rest.len() <= 1 => {
            let (start, end) = (num(start)?, num(end)?);
            if start >= end {
                return Err("linear fog needs START < END".into());
            }
            Ok(kiln_render::Fog::Linear { start, end, color: color(rest.first())? })
        }
        ["exp", density, rest @ ..] if rest.len() <= 1 => {
            Ok(kiln_render::Fog::Exponential { density: num(density)?, color: color(rest.first())? })
        }
        _ => Err("expected linear:START:END[:R,G,B] or exp:DENSITY[:R,G,B]".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_the_documented_forms() {
        assert_eq!(size("640x480"), Ok((640, 480)));
        assert!(size("0x10").is_err());
        assert_eq!(background("transparent"), Ok([0.0; 4]));
        assert_eq!(background("1,0.5,0"), Ok([1.0, 0.5, 0.0, 1.0]));
        assert!(background("2,0,0").is_err());
        assert_eq!(vec3("1, 2,3"), Ok(Vec3::new(1.0, 2.0, 3.0)));
        assert!(vec3("1,2").is_err());
        assert!(vec3("1,nan,2").is_err());
        assert!(matches!(fog("linear:1:10"), Ok(kiln_render::Fog::Linear { .. })));
        assert!(matches!(fog("exp:0.2:1,1,1"), Ok(kiln_render::Fog::Exponential { .. })));
        assert!(fog("linear:5:1").is_err());
        assert_eq!(exposure("auto"), Ok(Exposure::Auto));
        assert_eq!(exposure("-3.5"), Ok(Exposure::Ev(-3.5)));
        assert!(exposure("bright").is_err());
        // EV100 0 is 1 / 1.2.
        assert!((2f32.powf(ev100_to_ev(0.0)) - 1.0 / 1.2).abs() < 1e-6);
    }
}
