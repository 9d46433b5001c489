//! kiln's scene model and its glTF 2.0 importer.
//!
//! The importer treats every file as hostile: it validates the document, checks every
//! accessor and buffer range before it allocates, and turns each problem into an
//! [`ImportError`] whose message names the file and the cause on one line. What it
//! produces is a [`Scene`]: flat, index-based, with triangle lists only, ready for the
//! renderer and the baker.
//!
//! It also keeps a file to its own folder: external URIs must resolve inside the glTF file's
//! folder (or a folder in [`ImportOptions::allowed_dirs`]); see [`import`].

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

pub mod bounds;
pub mod camera;
mod export;
pub use export::to_glb;
mod append;
pub mod directional;
mod error;
pub mod import;
mod lightmaps;
mod morph;
pub mod pfm;
pub mod procedural;
pub mod reflection;
pub mod rgbm;
mod scene;
pub mod showcase;
pub mod tangents;

pub use append::AppendOffsets;
pub use bounds::Aabb;
pub use camera::{Camera, Projection};
pub use error::ImportError;
pub use import::{load, load_from_bytes, ImportOptions};
pub use lightmaps::*;
pub use morph::{morph_static_meshes, node_weights, static_morph_conflicts, MorphTarget, Morphed};
pub use scene::*;
