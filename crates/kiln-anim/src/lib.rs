//! Skeletal animation: sampling glTF keyframes (STEP, LINEAR with slerp for rotations,
//! CUBICSPLINE), posing a scene's nodes, joint matrices per the glTF spec, and CPU linear-blend
//! skinning — the reference the GPU skinning is tested against and the source of skinned
//! shadow-caster silhouettes.

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

mod pose;
mod sample;
mod skin;

pub use pose::{apply_animation, find_animation, joint_matrices, FindAnimationError, TimeMode};
pub use sample::{sample_channel, Sampled};
pub use skin::{skin_primitive, skinned_bounds, skinned_snapshot, BlendedMatrix};
