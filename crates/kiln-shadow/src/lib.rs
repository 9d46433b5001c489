//! Stencil shadow volumes, the CPU half: which triangles face a light, which edges are
//! silhouettes, and the index list of the volume. The GPU half (extrusion to infinity with
//! w = 0 in the vertex shader, two-sided stencil counting) lives in kiln-render's
//! `shadow_volume` pass.
//!
//! A caster's volume vertex buffer holds every welded vertex twice: index `i` is the vertex
//! itself (w = 1), index `n + i` the same vertex to be extruded away from the light (w <= 0:
//! minus the longest edge of the triangles it is on, which bounds how wide the cone of shadow
//! rays at that vertex is, so the shader can end it where those rays leave the scene).
//! Only the index list changes per light and frame, so skinned casters re-upload positions
//! and everything else re-uploads indices only.
//!
//! Closed meshes (every edge's uses pair up in opposite directions: two triangles with
//! opposite winding, or a pair per closed part where parts meet along an edge, as limbs
//! whose end caps share welded points do) use the classic construction: the light-facing triangles are the front cap, their copies at
//! infinity the back cap, and a side quad stands on every edge between a facing and a
//! non-facing triangle. Meshes that are not closed — holes, single planes, non-manifold
//! edges — are handled as double-sided: every triangle casts, turned to face the light, and
//! each edge gets as many side quads as its turned triangles fail to cancel (the net count
//! of its directed uses). The result is the union of the triangles' own volumes, so a point
//! is in shadow exactly when the segment to the light crosses some triangle, whatever the
//! topology; closed meshes take the cheaper construction because their back faces add
//! nothing.
//!
//! Characters cast from shadow proxies ([`CasterMesh::proxy`]): the mesh simplified by
//! meshoptimizer to a quarter of its triangles within a small surface error, on the mesh's
//! own vertices, so skinning poses it unchanged. A volume costs per silhouette edge (each is
//! a long, thin side quad to rasterise); the proxy has about half as many.

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

mod caster;
mod extent;
mod footprint;
pub mod frame;
mod scissor;
mod zfail;

pub use caster::{CasterMesh, VolumeParts};
pub use extent::caster_extent;
pub use footprint::{shadow_footprint, FootprintCaster};
pub use scissor::{intersect, light_cutoff_distance, light_scissor, shadow_scissor, ScissorRect};
pub use zfail::{eye_may_be_in_box_shadow, eye_may_be_in_shadow, Sphere};
