//! Skeletal and morph animation: sampling glTF keyframes (STEP, LINEAR with slerp for
//! rotations, CUBICSPLINE; morph weights component by component), posing a scene's nodes and
//! weights, joint matrices per the glTF spec, and CPU morphing then linear-blend skinning — the reference the GPU skinning is tested against and the source of skinned
//! shadow-caster silhouettes. And scene assembly ([`SceneAssembly`]): a world file, the
//! characters placed into it and the clips that pose them, as every `kiln` command builds it.

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

mod assembly;
mod pose;
mod sample;
mod skin;

pub use assembly::{AssemblyError, AssemblyWarning, Character, Clip, Clock, PointLight, PosedScene, SceneAssembly, Source};
pub use pose::{apply_animation, find_animation, joint_matrices, FindAnimationError, TimeMode};
pub use sample::{sample_channel, Sampled};
pub use skin::{is_morphed, pose_primitive, skin_primitive, skinned_bounds, skinned_snapshot, BlendedMatrix};
