//! Scene assembly: a world file, the characters placed into it, the clips that pose them and
//! the lights added to it, put together into the one [`Scene`] a command draws, bakes or
//! exports. Every `kiln` command that reads a scene builds it here, so `kiln render`, `kiln
//! web`, `kiln view`, `kiln info` and `kiln demo` see the same scene for the same request.
//!
//! ```no_run
//! use kiln_anim::{Character, Clock, SceneAssembly};
//! let posed = SceneAssembly::new("world.glb")
//!     .clock(Clock { time: Some(0.5), looping: true, ..Default::default() })
//!     .character(Character::file("fox.glb", glam::Vec3::new(1.0, 0.0, 2.0)))
//!     .build(&mut |warning| eprintln!("{warning:?}"))?;
//! # Ok::<(), kiln_anim::AssemblyError>(())
//! ```

use crate::{apply_animation, find_animation, skinned_bounds, FindAnimationError, TimeMode};
use glam::{Mat4, Vec3};
use kiln_scene::{AppendOffsets, ImportError, ImportOptions, Scene};
use std::path::{Path, PathBuf};

/// Which clip of the world plays, at what time, and how times past a clip's end are taken.
#[derive(Clone, Debug, Default)]
pub struct Clock {
    /// The world's clip, by name or index (`None`: its first, when a time is given).
    pub animation: Option<String>,
    /// The time every clip plays at, in the files' own units (`None`: each clip's start).
    pub time: Option<f32>,
    /// Wrap times past a clip's end back to its start (else hold the first or last pose).
    pub looping: bool,
}

/// Where a character's scene comes from.
#[derive(Clone, Debug)]
pub enum Source {
    /// A glTF file, imported with the assembly's import options.
    File(PathBuf),
    /// A scene built in code, appended under `name`.
    Scene {
        /// The character.
        scene: Box<Scene>,
        /// The name of the node that places it.
        name: String,
    },
}

/// The clip a character plays.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Clip {
    /// Its first clip, if it has any.
    #[default]
    First,
    /// The clip of this name or index.
    Named(String),
    /// None: the character is left as it was authored, for the caller to pose.
    Still,
}

/// A character placed into the world: translated to `position`, turned `yaw_degrees` about
/// +Y and scaled by `scale`, playing `clip` at the clock's time plus `time_offset`.
#[derive(Clone, Debug)]
pub struct Character {
    /// Where its scene comes from.
    pub source: Source,
    /// Where its origin stands in the world.
    pub position: Vec3,
    /// Its turn about +Y, in degrees.
    pub yaw_degrees: f32,
    /// Uniform scale (1: as authored).
    pub scale: f32,
    /// The clip it plays.
    pub clip: Clip,
    /// Added to the clock's time (or the clip's start) for this character.
    pub time_offset: f32,
}

impl Character {
    /// The character in glTF file `path`, standing at `position` as authored, playing its
    /// first clip.
    pub fn file(path: impl Into<PathBuf>, position: Vec3) -> Self {
        Self::from_source(Source::File(path.into()), position)
    }

    /// A character built in code, appended under `name` at `position`, playing its first clip.
    pub fn scene(scene: Scene, name: &str, position: Vec3) -> Self {
        Self::from_source(Source::Scene { scene: Box::new(scene), name: name.into() }, position)
    }

    fn from_source(source: Source, position: Vec3) -> Self {
        Self { source, position, yaw_degrees: 0.0, scale: 1.0, clip: Clip::First, time_offset: 0.0 }
    }

    /// The placement of its root in the world.
    pub fn placement(&self) -> Mat4 {
        Mat4::from_translation(self.position)
            * Mat4::from_rotation_y(self.yaw_degrees.to_radians())
            * Mat4::from_scale(Vec3::splat(self.scale))
    }
}

/// A point light added to the world.
#[derive(Clone, Debug)]
pub struct PointLight {
    /// Its name in the scene.
    pub name: String,
    /// Where it is.
    pub position: Vec3,
    /// Its colour (linear RGB).
    pub color: Vec3,
    /// Its intensity, in candela.
    pub intensity: f32,
}

/// What an assembly noticed on the way; nothing stopped it.
#[derive(Clone, Debug, PartialEq)]
pub enum AssemblyWarning {
    /// The importer's warning about a file.
    Import {
        /// The file.
        path: PathBuf,
        /// What the importer said.
        message: String,
    },
    /// A character far from the world's scale (a model in centimetres in a world in metres
    /// is 100 times too tall): its height is under 0.002 or over 2 of the world's size.
    OutOfScale {
        /// The character, counting the assembly's characters from 0.
        character: usize,
        /// Its height as placed, in world units.
        height: f32,
        /// The world's largest side.
        world_size: f32,
    },
}

/// Why a scene could not be assembled.
#[derive(Debug, thiserror::Error)]
pub enum AssemblyError {
    /// A file could not be imported.
    #[error(transparent)]
    Import(#[from] ImportError),
    /// The clock names a time or a clip, but the world has no animations.
    #[error("{}: a time or clip was asked for, but the file has no animations", path.display())]
    NoAnimations {
        /// The world file.
        path: PathBuf,
    },
    /// A clip asked for is not in the file.
    #[error("{}: {error}", path.display())]
    Animation {
        /// The file.
        path: PathBuf,
        /// Why.
        error: FindAnimationError,
    },
}

/// The assembled scene, posed.
#[derive(Clone, Debug)]
pub struct PosedScene {
    /// The world with its characters and lights, posed by every clip that plays.
    pub scene: Scene,
    /// The clips that posed it, (animation, time), in the order they were applied (a page or
    /// a window plays them on from there).
    pub playing: Vec<(usize, f32)>,
    /// Where each character went, in the order they were given.
    pub characters: Vec<AppendOffsets>,
}

/// A world file and what goes into it; [`SceneAssembly::build`] loads and poses it.
#[derive(Clone, Debug)]
pub struct SceneAssembly {
    world: PathBuf,
    options: ImportOptions,
    clock: Clock,
    characters: Vec<Character>,
    lights: Vec<PointLight>,
}

impl SceneAssembly {
    /// The world in glTF file `world`, imported with the default options, nothing playing.
    pub fn new(world: impl Into<PathBuf>) -> Self {
        Self { world: world.into(), options: ImportOptions::default(), clock: Clock::default(), characters: Vec::new(), lights: Vec::new() }
    }

    /// Imports every file with `options` (which files they may read).
    pub fn import_options(mut self, options: ImportOptions) -> Self {
        self.options = options;
        self
    }

    /// Plays the clips by `clock`.
    pub fn clock(mut self, clock: Clock) -> Self {
        self.clock = clock;
        self
    }

    /// Places a character (after those placed before it).
    pub fn character(mut self, character: Character) -> Self {
        self.characters.push(character);
        self
    }

    /// Adds a point light (numbered after the scene's own and those added before it).
    pub fn point_light(mut self, light: PointLight) -> Self {
        self.lights.push(light);
        self
    }

    /// Loads the world and the characters, places the characters, poses every clip that plays
    /// and adds the lights. `warn` hears each warning as it arises.
    ///
    /// The world's clip plays when the clock names one, or gives a time and either the world
    /// has animations or no character is placed (a time alone may drive only the characters).
    pub fn build(&self, warn: &mut dyn FnMut(AssemblyWarning)) -> Result<PosedScene, AssemblyError> {
        let mut scene = load(&self.world, &self.options, warn)?;
        let clock = &self.clock;
        let mode = if clock.looping { TimeMode::Loop } else { TimeMode::Clamp };
        let mut playing: Vec<(usize, f32)> = Vec::new();
        if clock.animation.is_some() || (clock.time.is_some() && (self.characters.is_empty() || !scene.animations.is_empty())) {
            if scene.animations.is_empty() {
                return Err(AssemblyError::NoAnimations { path: self.world.clone() });
            }
            let anim = match &clock.animation {
                Some(sel) => find(&scene, sel, &self.world)?,
                None => 0,
            };
            playing.push((anim, clock.time.unwrap_or(scene.animations[anim].start)));
        }
        let mut characters = Vec::new();
        for (k, c) in self.characters.iter().enumerate() {
            let (character, name) = match &c.source {
                Source::File(path) => (load(path, &self.options, warn)?, path.display().to_string()),
                Source::Scene { scene, name } => (scene.as_ref().clone(), name.clone()),
            };
            let anim = match &c.clip {
                Clip::Named(sel) => Some(find(&character, sel, &source_path(&c.source))?),
                Clip::First if !character.animations.is_empty() => Some(0),
                Clip::First | Clip::Still => None,
            };
            if let Some(w) = out_of_scale(&scene, &character, c.scale, k) {
                warn(w);
            }
            let start = anim.map(|i| character.animations[i].start).unwrap_or(0.0);
            let offsets = scene.append(character, c.placement(), &name);
            if let Some(i) = anim {
                playing.push((offsets.animations + i, clock.time.unwrap_or(start) + c.time_offset));
            }
            characters.push(offsets);
        }
        for &(anim, t) in &playing {
            apply_animation(&mut scene, anim, t, mode);
        }
        for l in &self.lights {
            scene.add_point_light(&l.name, l.position, l.color, l.intensity);
        }
        Ok(PosedScene { scene, playing, characters })
    }
}

fn source_path(source: &Source) -> PathBuf {
    match source {
        Source::File(path) => path.clone(),
        Source::Scene { name, .. } => PathBuf::from(name),
    }
}

fn find(scene: &Scene, selector: &str, path: &Path) -> Result<usize, AssemblyError> {
    find_animation(scene, selector).map_err(|error| AssemblyError::Animation { path: path.to_path_buf(), error })
}

fn load(path: &Path, options: &ImportOptions, warn: &mut dyn FnMut(AssemblyWarning)) -> Result<Scene, AssemblyError> {
    let scene = kiln_scene::load(path, options)?;
    for w in &scene.warnings {
        warn(AssemblyWarning::Import { path: path.to_path_buf(), message: w.to_string() });
    }
    Ok(scene)
}

/// The warning for a character far from the world's scale (a person is 0.3 to 3 m in a world
/// of metres; the test is relative to the world's size, so it holds for any unit).
fn out_of_scale(world: &Scene, character: &Scene, scale: f32, index: usize) -> Option<AssemblyWarning> {
    let (w, c) = (world.bounds(), skinned_bounds(character));
    if w.is_empty() || c.is_empty() {
        return None;
    }
    let height = (c.max.y - c.min.y) * scale;
    let world_size = (w.max - w.min).max_element();
    let ratio = height / world_size;
    (!(0.002..=2.0).contains(&ratio)).then_some(AssemblyWarning::OutOfScale { character: index, height, world_size })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn world_file(dir: &Path) -> PathBuf {
        let path = dir.join("world.glb");
        std::fs::write(&path, kiln_scene::to_glb(&kiln_scene::procedural::shadow_room())).unwrap();
        path
    }

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("kiln-anim-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn characters_are_placed_posed_and_reported() {
        let dir = scratch("assembly");
        let world = world_file(&dir);
        let walker = kiln_scene::procedural::humanoid(glam::Vec4::ONE);
        let clips = walker.animations.len();
        let mut giant = Character::scene(walker.clone(), "giant", Vec3::ZERO);
        giant.scale = 100.0;
        let mut still = Character::scene(walker, "still", Vec3::new(1.0, 0.0, 0.0));
        still.clip = Clip::Still;
        let mut warnings = Vec::new();
        let posed = SceneAssembly::new(&world)
            .clock(Clock { time: Some(0.25), ..Default::default() })
            .character(giant)
            .character(still)
            .point_light(PointLight { name: "added".into(), position: Vec3::Y, color: Vec3::ONE, intensity: 2.0 })
            .build(&mut |w| warnings.push(w))
            .unwrap();
        // The room has no clips of its own: the time drives the characters only.
        assert_eq!(posed.playing, vec![(0, 0.25)]);
        assert_eq!(posed.characters.len(), 2);
        assert_eq!(posed.characters[1].animations, clips);
        assert_eq!(posed.scene.nodes[posed.characters[1].root].name.as_deref(), Some("still"));
        assert!(matches!(warnings.as_slice(), [AssemblyWarning::OutOfScale { character: 0, .. }]), "{warnings:?}");
        assert_eq!(posed.scene.lights.last().and_then(|l| l.name.as_deref()), Some("added"));
        // A clip asked of a world without any is refused.
        let e = SceneAssembly::new(&world).clock(Clock { animation: Some("0".into()), ..Default::default() }).build(&mut |_| {});
        assert!(matches!(e, Err(AssemblyError::NoAnimations { .. })));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
