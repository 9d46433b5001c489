//! What can go wrong in a bake or while writing the baked file.

use kiln_scene::ImportError;
use std::path::PathBuf;

/// Why a bake or the baked file's writer failed. `Display` gives one line that names what
/// failed and carries its cause, so [`std::error::Error::source`] is `None`: reporters that
/// print the whole chain do not print a cause twice.
#[derive(Debug, thiserror::Error)]
pub enum BakeError {
    /// Every mesh instance is dynamic: there is nothing to lightmap.
    #[error("the scene has no static geometry to bake (every mesh is skinned, animated or marked dynamic)")]
    NoStaticGeometry,
    /// One mesh's lightmap layout does not fit a page even after lowering its density.
    #[error("a mesh does not fit a {max_page}x{max_page} lightmap page even at low density")]
    MeshTooLarge {
        /// The largest page side allowed.
        max_page: u32,
    },
    /// The instances' lightmaps do not pack into pages.
    #[error("lightmap atlas: {0} (lower --texels-per-unit or raise --max-page)")]
    Atlas(kiln_atlas::PackError),
    /// The bake would need more memory (texels, pages) than a limit allows
    /// ([`crate::BakeOptions::max_texels`]); refused before anything is allocated for it.
    #[error("{what}, more than {limit}: {lower}")]
    ExceedsLimit {
        /// What the bake would need, e.g. "the lightmaps hold 2000000 lit texels on 3 page(s)".
        what: String,
        /// The limit it passes, and the flag that sets it.
        limit: String,
        /// The flags that bring the bake down.
        lower: &'static str,
    },
    /// [`crate::Progress::cancelled`] asked the bake to stop.
    #[error("interrupted")]
    Cancelled,
    /// A sharded bake's shards or ledger do not fit it (the message says how).
    #[error("{0}")]
    Shard(String),
    /// A round of a sharded bake has ended (its shard gathered, or the merge reached a loop
    /// the ledger does not hold): `kiln_bake::bake_share` turns it into its result, and
    /// `kiln_bake::bake` never returns it.
    #[error("this round of the sharded bake has ended")]
    RoundDone,
    /// The input scene file cannot be read again for writing (the message names the file).
    #[error("{0}")]
    Input(ImportError),
    /// The input's glTF JSON is not an object.
    #[error("{}: the glTF JSON is not an object", path.display())]
    NotAnObject {
        /// The input file.
        path: PathBuf,
    },
    /// A bufferView of the input names bytes that are not there.
    #[error("bufferView {view} {problem}")]
    BufferView {
        /// The view's index.
        view: usize,
        /// What is wrong with it, e.g. "has no byteLength".
        problem: String,
    },
    /// An image of the input given by URI cannot be embedded.
    #[error("image {image}: {cause}")]
    Image {
        /// The image's index.
        image: usize,
        /// Why, e.g. the file cannot be read or its format is unknown.
        cause: String,
    },
    /// The bake output contradicts itself or the input file (a writer's precondition).
    #[error("{0}")]
    Inconsistent(String),
    /// A primitive handed to the writer for rewriting is not a consistent triangle list, or
    /// the input has no such primitive.
    #[error("rewritten mesh {mesh} primitive {primitive}: {cause}")]
    RewrittenPrimitive {
        /// Mesh index, as `kiln_scene::Scene::meshes` numbers them.
        mesh: usize,
        /// Primitive index, as `kiln_scene::Mesh::primitives` numbers them.
        primitive: usize,
        /// What is wrong with it.
        cause: String,
    },
    /// A lightmap page or world map could not be encoded as PNG.
    #[error("cannot encode a lightmap PNG: {0}")]
    Png(image::ImageError),
    /// The glTF JSON could not be serialised.
    #[error("cannot serialise the glTF JSON: {0}")]
    Json(serde_json::Error),
    /// The GLB would pass the 4 GiB its 32-bit length allows.
    #[error("the baked file would be {bytes} bytes, more than GLB allows")]
    TooLarge {
        /// Its size.
        bytes: usize,
    },
    /// The written file fails kiln's own importer: a bug, never handed to the caller as bytes.
    #[error("kiln bake wrote an invalid file: {0}")]
    WroteInvalid(ImportError),
}
