//! A BVH ray caster over kiln scenes: the world-space triangles of every mesh instance,
//! nearest hits with barycentrics and the triangle they belong to, and occlusion queries.
//! The baker casts its light rays with it; the render tests use it as an oracle that shares
//! nothing with the GPU path.

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

mod embree;

use glam::{Mat3, Vec3};
use kiln_scene::{AlphaMode, Material, Scene};
use std::cell::Cell;

/// A ray/triangle intersection.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// Ray parameter: `position = origin + t * dir` (a distance when `dir` has unit length).
    pub t: f32,
    /// Global triangle id, see [`RayScene`].
    pub triangle: u32,
    /// World-space point hit.
    pub position: Vec3,
    /// Unit normal of the triangle's front face (never flipped; see `back_face`).
    pub geometric_normal: Vec3,
    /// Barycentric interpolation of the world-space vertex normals, normalised; turned to
    /// face the ray when the material is double-sided and the hit is on a back face.
    pub shading_normal: Vec3,
    /// The ray arrived from behind the front face.
    pub back_face: bool,
    /// Distance along the camera's forward axis. [`RayScene::intersect`] knows no camera and
    /// fills in `t * |dir|`; the `cast_*` functions replace it with the real view depth.
    pub view_depth: f32,
    /// Weights of the triangle's three vertices at `position`.
    pub barycentric: Vec3,
}

/// One triangle of the flattened scene and where it came from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriangleInfo {
    /// Index into `Scene::mesh_instances()`.
    pub instance: usize,
    /// The instance's node.
    pub node: usize,
    /// Index into `Scene::meshes`.
    pub mesh: usize,
    /// Primitive within the mesh.
    pub primitive: usize,
    /// Triangle number inside the primitive.
    pub index: usize,
    /// Index into `Scene::materials`; `None` for glTF's default material.
    pub material: Option<usize>,
    /// The material's `doubleSided`: back faces are never culled and their shading normal
    /// is turned towards the ray.
    pub double_sided: bool,
    /// The material's alpha mode, for callers that treat blended or masked surfaces apart.
    pub alpha_mode: AlphaMode,
    /// World-space vertex positions, in index order.
    pub positions: [Vec3; 3],
    /// World-space unit vertex normals (normal matrix = inverse transpose of `world`).
    pub normals: [Vec3; 3],
    /// Unit normal of the front face. glTF makes the winding clockwise when the world
    /// transform mirrors (negative determinant), so this is then the reversed cross product.
    pub front_normal: Vec3,
    /// False when the material filter of [`RayScene::with_material_filter`] left it out.
    pub included: bool,
}

/// What the intersection loop reads, packed tight and stored in BVH leaf order.
#[derive(Clone, Copy, Debug)]
struct PackedTri {
    v0: Vec3,
    e1: Vec3,
    e2: Vec3,
    /// +1 when `e1 x e2` is the front normal, -1 for mirrored instances.
    front_sign: f32,
    single_sided: bool,
    id: u32,
}

#[derive(Clone, Copy, Debug)]
struct BvhNode {
    min: Vec3,
    max: Vec3,
    /// Leaf: first packed triangle. Inner: index of the second child (the first is next).
    offset: u32,
    /// Triangles in a leaf; 0 marks an inner node.
    count: u32,
}

/// Deepest the build may go before it falls back to median splits, which halve the count
/// and so bound the depth; the traversal stack is sized from it.
const SAH_DEPTH_LIMIT: usize = 64;
const STACK_SIZE: usize = SAH_DEPTH_LIMIT + 40;
const BINS: usize = 16;
const MAX_LEAF: usize = 8;

/// The scene's triangles in world space with a BVH over them.
///
/// Triangle ids are global over the flattened scene: instances in `Scene::mesh_instances()`
/// order, then primitives in mesh order, then triangles in index order.
pub struct RayScene {
    /// Skip back faces of single-sided materials in [`RayScene::intersect`], as the GPU's
    /// back-face culling does. Default `true`.
    pub cull_single_sided_back_faces: bool,
    triangles: Vec<TriangleInfo>,
    /// Embree's scene when Embree casts the rays (see `embree.rs`); kiln's own BVH otherwise.
    embree: Option<embree::Scene>,
    packed: Vec<PackedTri>,
    nodes: Vec<BvhNode>,
}

/// Which ray caster a [`RayScene`] uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Caster {
    /// Intel Embree 3 when the system has it and `KILN_RAYS` is not `native`, else kiln's BVH.
    Auto,
    /// kiln's own BVH, whatever the system has: the same bits on every machine.
    Native,
}

impl RayScene {
    /// Every triangle of every mesh instance, whatever its material (blended ones included).
    pub fn new(scene: &Scene) -> Self {
        Self::with_material_filter(scene, |_| true)
    }

    /// Like [`RayScene::new`], but rays only see primitives whose material passes `keep`
    /// (the triangles that fail keep their ids, so ids match [`RayScene::new`]'s).
    pub fn with_material_filter(scene: &Scene, keep: impl Fn(&Material) -> bool) -> Self {
        Self::with_caster(scene, keep, Caster::Auto)
    }

    /// Like [`RayScene::new`], on kiln's own BVH whatever the system has.
    pub fn native(scene: &Scene) -> Self {
        Self::with_caster(scene, |_| true, Caster::Native)
    }

    /// Like [`RayScene::with_material_filter`], on the caster `caster` picks.
    pub fn with_caster(scene: &Scene, keep: impl Fn(&Material) -> bool, caster: Caster) -> Self {
        let mut triangles = Vec::with_capacity(scene.triangle_count());
        for (instance, inst) in scene.mesh_instances().iter().enumerate() {
            let m3 = Mat3::from_mat4(inst.world);
            let det = m3.determinant();
            let front_sign = if det < 0.0 { -1.0 } else { 1.0 };
            // A singular transform squashes the mesh flat; its triangles are never hit, so
            // any normal matrix will do as long as it makes no NaNs.
            let normal_matrix = if det.abs() > f32::MIN_POSITIVE { m3.inverse().transpose() } else { m3 };
            for (pi, prim) in scene.meshes[inst.mesh].primitives.iter().enumerate() {
                let material = scene.material_of(prim);
                let included = keep(&material);
                let world_pos: Vec<Vec3> = prim.positions.iter().map(|&p| inst.world.transform_point3(p)).collect();
                let world_nrm: Vec<Vec3> = prim.normals.iter().map(|&n| (normal_matrix * n).normalize_or_zero()).collect();
                for (ti, tri) in prim.indices.chunks_exact(3).enumerate() {
                    let idx = [tri[0] as usize, tri[1] as usize, tri[2] as usize];
                    let positions = idx.map(|i| world_pos[i]);
                    // The importer always provides normals; be lenient with hand-built scenes.
                    let normals = idx.map(|i| world_nrm.get(i).copied().unwrap_or(Vec3::ZERO));
                    let front_normal = ((positions[1] - positions[0]).cross(positions[2] - positions[0]) * front_sign).normalize_or_zero();
                    triangles.push(TriangleInfo {
                        instance,
                        node: inst.node,
                        mesh: inst.mesh,
                        primitive: pi,
                        index: ti,
                        material: prim.material,
                        double_sided: material.double_sided,
                        alpha_mode: material.alpha_mode,
                        positions,
                        normals,
                        front_normal,
                        included,
                    });
                }
            }
        }
        Self::from_triangles(triangles, caster)
    }

    fn from_triangles(triangles: Vec<TriangleInfo>, caster: Caster) -> Self {
        let embree = match caster {
            Caster::Auto => embree::Scene::new(&triangles),
            Caster::Native => None,
        };
        if embree.is_some() {
            return Self { cull_single_sided_back_faces: true, triangles, embree, packed: Vec::new(), nodes: Vec::new() };
        }
        let mut prims: Vec<BuildPrim> = triangles
            .iter()
            .enumerate()
            .filter(|(_, t)| t.included)
            .map(|(id, t)| {
                let [a, b, c] = t.positions;
                let (min, max) = (a.min(b).min(c), a.max(b).max(c));
                BuildPrim { min, max, centroid: (min + max) * 0.5, id: id as u32 }
            })
            // NaN or infinite vertices would poison the bounds of everything around them.
            .filter(|p| p.min.is_finite() && p.max.is_finite())
            .collect();
        let mut nodes = Vec::new();
        if !prims.is_empty() {
            nodes.reserve(2 * prims.len());
            let n = prims.len();
            build(&mut prims, 0, n, 0, &mut nodes);
        }
        let packed = prims
            .iter()
            .map(|p| {
                let t = &triangles[p.id as usize];
                let [a, b, c] = t.positions;
                let front_sign = if (b - a).cross(c - a).dot(t.front_normal) < 0.0 { -1.0 } else { 1.0 };
                PackedTri { v0: a, e1: b - a, e2: c - a, front_sign, single_sided: !t.double_sided, id: p.id }
            })
            .collect();
        Self { cull_single_sided_back_faces: true, triangles, embree: None, packed, nodes }
    }

    /// The caster answering this scene's rays: `"embree"` or `"kiln"`.
    pub fn caster_name(&self) -> &'static str {
        if self.embree.is_some() {
            "embree"
        } else {
            "kiln"
        }
    }

    /// Number of triangles, included or not; ids run from 0 to this.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// The triangle with global id `id`.
    pub fn triangle(&self, id: u32) -> &TriangleInfo {
        &self.triangles[id as usize]
    }

    /// Every triangle, indexed by global id.
    pub fn triangles(&self) -> &[TriangleInfo] {
        &self.triangles
    }

    /// The nearest hit with `t` in `[t_min, t_max]`, back faces of single-sided materials
    /// skipped when `cull_single_sided_back_faces` is set. `dir` need not be unit length.
    pub fn intersect(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<Hit> {
        self.nearest_hit(origin, dir, t_min, t_max, None).map(|h| self.make_hit(origin, dir, h))
    }

    /// [`RayScene::intersect`] with an any-hit filter: a triangle hit that
    /// `accept(triangle id, barycentric weights)` refuses is passed through as if it were not
    /// there (an alpha-tested cut-out, say), and the ray goes on to what lies behind it.
    pub fn intersect_where(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32, accept: impl Fn(u32, Vec3) -> bool) -> Option<Hit> {
        self.nearest_hit(origin, dir, t_min, t_max, Some(&accept)).map(|h| self.make_hit(origin, dir, h))
    }

    /// [`RayScene::intersect`] without the shading: the triangle, distance, weights and side
    /// only, read without touching the triangle's [`TriangleInfo`]. For callers that keep
    /// their own compact per-triangle data (the bake's bounces look up a lightmap where rays
    /// land), whose rays are then one cache miss cheaper.
    pub fn nearest(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> Option<NearHit> {
        self.nearest_hit(origin, dir, t_min, t_max, None)
    }

    /// [`RayScene::nearest`] with [`RayScene::intersect_where`]'s any-hit filter.
    pub fn nearest_where(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32, accept: impl Fn(u32, Vec3) -> bool) -> Option<NearHit> {
        self.nearest_hit(origin, dir, t_min, t_max, Some(&accept))
    }

    /// The nearest hit, with kiln's culling rule and `accept` (when given) run on each
    /// candidate: through Embree when it casts the rays, else kiln's BVH.
    fn nearest_hit(&self, origin: Vec3, dir: Vec3, t_min: f32, t_max: f32, accept: Option<&dyn Fn(u32, Vec3) -> bool>) -> Option<NearHit> {
        let cull = self.cull_single_sided_back_faces;
        if let Some(e) = &self.embree {
            if !(origin.is_finite() && dir.is_finite()) || dir == Vec3::ZERO {
                return None;
            }
            let test = |id: u32, u: f32, v: f32| accept.is_none_or(|a| a(id, Vec3::new(1.0 - u - v, u, v)));
            let test = accept.is_some().then_some(&test as &dyn Fn(u32, f32, f32) -> bool);
            return e.intersect(origin, dir, (t_min, t_max), cull, test);
        }
        let mut best: Option<(usize, TriHit)> = None;
        // Shared by the box test and the triangle test: each hit shortens the ray.
        let t_far = Cell::new(t_max);
        self.traverse(
            origin,
            dir,
            t_min,
            || t_far.get(),
            |slot, tri| {
                if let Some(h) = intersect_triangle(tri, origin, dir, t_min, t_far.get(), cull) {
                    if accept.is_none_or(|a| a(tri.id, h.barycentric())) {
                        t_far.set(h.t);
                        best = Some((slot, h));
                    }
                }
                false
            },
        );
        best.map(|(slot, h)| NearHit { triangle: self.packed[slot].id, t: h.t, barycentric: h.barycentric(), back_face: h.back_face })
    }

    /// Whether anything lies on the ray with `t` in `(0, t_max)`; no face is culled, as a
    /// shadow needs no particular side. Offset `origin` off the surface it starts on.
    pub fn occluded(&self, origin: Vec3, dir: Vec3, t_max: f32) -> bool {
        match &self.embree {
            Some(e) => self.embree_occluded(e, origin, dir, t_max, None),
            None => self.occluded_where(origin, dir, t_max, |_, _| true),
        }
    }

    fn embree_occluded(&self, e: &embree::Scene, origin: Vec3, dir: Vec3, t_max: f32, accept: Option<&dyn Fn(u32, Vec3) -> bool>) -> bool {
        if !(origin.is_finite() && dir.is_finite()) || dir == Vec3::ZERO || t_max.is_nan() || t_max <= 0.0 {
            return false;
        }
        let test = |id: u32, u: f32, v: f32| accept.is_none_or(|a| a(id, Vec3::new(1.0 - u - v, u, v)));
        // kiln's rule: hits strictly inside (0, t_max); Embree's segment is closed.
        let t_max = t_max * (1.0 - f32::EPSILON);
        e.occluded(origin, dir, f32::MIN_POSITIVE, t_max, accept.is_some().then_some(&test as &dyn Fn(u32, f32, f32) -> bool))
    }

    /// [`RayScene::occluded`] counting only the hits that `accept(triangle id, barycentric
    /// weights)` accepts (light passes through the others).
    pub fn occluded_where(&self, origin: Vec3, dir: Vec3, t_max: f32, accept: impl Fn(u32, Vec3) -> bool) -> bool {
        if let Some(e) = &self.embree {
            return self.embree_occluded(e, origin, dir, t_max, Some(&accept));
        }
        let mut found = false;
        self.traverse(
            origin,
            dir,
            0.0,
            || t_max,
            |_, tri| {
                found = intersect_triangle(tri, origin, dir, 0.0, t_max, false)
                    .is_some_and(|h| h.t > 0.0 && h.t < t_max && accept(tri.id, h.barycentric()));
                found
            },
        );
        found
    }

    /// Walks the BVH front to back, calling `leaf_tri(slot, tri)` for each triangle of each
    /// leaf the ray enters before `t_far()`; stops when it returns true.
    ///
    /// Both children's boxes are tested before descending: the nearer by entry distance is
    /// visited first and the farther waits on the stack with its entry distance, so once a hit
    /// has shortened the ray, waiting subtrees behind it are dropped without another box test.
    fn traverse(&self, origin: Vec3, dir: Vec3, t_min: f32, t_far: impl Fn() -> f32, mut leaf_tri: impl FnMut(usize, &PackedTri) -> bool) {
        let Some(root) = self.nodes.first() else { return };
        let inv = safe_inverse(dir);
        if ray_box(root.min, root.max, origin, inv, t_min, t_far()).is_none() {
            return;
        }
        let mut stack = [(0u32, 0f32); STACK_SIZE];
        let mut sp = 0;
        let mut ni = 0usize;
        loop {
            let node = &self.nodes[ni];
            if node.count > 0 {
                let start = node.offset as usize;
                for slot in start..start + node.count as usize {
                    if leaf_tri(slot, &self.packed[slot]) {
                        return;
                    }
                }
            } else {
                let (a, b) = (ni + 1, node.offset as usize);
                let (na, nb) = (&self.nodes[a], &self.nodes[b]);
                let far = t_far();
                match (ray_box(na.min, na.max, origin, inv, t_min, far), ray_box(nb.min, nb.max, origin, inv, t_min, far)) {
                    (Some(ta), Some(tb)) => {
                        let ((near, _), (later, t_later)) = if ta <= tb { ((a, ta), (b, tb)) } else { ((b, tb), (a, ta)) };
                        stack[sp] = (later as u32, t_later);
                        sp += 1;
                        ni = near;
                        continue;
                    }
                    (Some(_), None) => {
                        ni = a;
                        continue;
                    }
                    (None, Some(_)) => {
                        ni = b;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Next waiting subtree the ray still reaches.
            loop {
                if sp == 0 {
                    return;
                }
                sp -= 1;
                let (next, t_enter) = stack[sp];
                if t_enter <= t_far() {
                    ni = next as usize;
                    break;
                }
            }
        }
    }

    fn make_hit(&self, origin: Vec3, dir: Vec3, h: NearHit) -> Hit {
        let tri = &self.triangles[h.triangle as usize];
        let w = h.barycentric;
        let mut n = (tri.normals[0] * w.x + tri.normals[1] * w.y + tri.normals[2] * w.z).normalize_or_zero();
        if n == Vec3::ZERO {
            n = tri.front_normal; // no usable vertex normals: shade flat
        }
        if h.back_face && tri.double_sided {
            n = -n;
        }
        Hit {
            t: h.t,
            triangle: h.triangle,
            position: origin + dir * h.t,
            geometric_normal: tri.front_normal,
            shading_normal: n,
            back_face: h.back_face,
            view_depth: h.t * dir.length(),
            barycentric: w,
        }
    }
}

/// A nearest hit without shading ([`RayScene::nearest`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NearHit {
    /// Global triangle id, see [`RayScene`].
    pub triangle: u32,
    /// Ray parameter: the point hit is `origin + t * dir`.
    pub t: f32,
    /// Weights of the triangle's three vertices at the point hit.
    pub barycentric: Vec3,
    /// The ray arrived from behind the triangle's front face.
    pub back_face: bool,
}

#[derive(Clone, Copy, Debug)]
struct TriHit {
    t: f32,
    u: f32,
    v: f32,
    back_face: bool,
}

impl TriHit {
    /// Weights of the triangle's three vertices at the hit.
    fn barycentric(&self) -> Vec3 {
        Vec3::new(1.0 - self.u - self.v, self.u, self.v)
    }
}

/// Möller–Trumbore. Edges count as inside, so a ray through a shared edge is not lost.
#[inline]
fn intersect_triangle(tri: &PackedTri, o: Vec3, d: Vec3, t_min: f32, t_max: f32, cull: bool) -> Option<TriHit> {
    let p = d.cross(tri.e2);
    let det = tri.e1.dot(p);
    // det = -d . (e1 x e2): zero for rays in the triangle's plane and for degenerate triangles.
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let back_face = det * tri.front_sign < 0.0;
    if cull && back_face && tri.single_sided {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - tri.v0;
    let u = s.dot(p) * inv;
    if !(0.0..=1.0).contains(&u) {
        return None;
    }
    let q = s.cross(tri.e1);
    let v = d.dot(q) * inv;
    if !(v >= 0.0 && u + v <= 1.0) {
        return None;
    }
    let t = tri.e2.dot(q) * inv;
    if !(t >= t_min && t <= t_max) {
        return None;
    }
    Some(TriHit { t, u, v, back_face })
}

/// 1/dir with zero components replaced by tiny ones, so slab tests make no NaNs.
fn safe_inverse(d: Vec3) -> Vec3 {
    let f = |c: f32| 1.0 / if c.abs() < 1e-20 { 1e-20f32.copysign(c) } else { c };
    Vec3::new(f(d.x), f(d.y), f(d.z))
}

/// Slab test of the ray against a box, over `[t_min, t_max]`: the entry distance (clamped to
/// `t_min`) when the ray meets it. The far distances are widened by a few ulps (as pbrt does)
/// so rounding can't reject a flat box a triangle lies in.
#[inline]
fn ray_box(min: Vec3, max: Vec3, o: Vec3, inv: Vec3, t_min: f32, t_max: f32) -> Option<f32> {
    const WIDEN: f32 = 1.0 + 4.0 * f32::EPSILON;
    let a = (min - o) * inv;
    let b = (max - o) * inv;
    let near = a.min(b);
    let far = a.max(b);
    let t0 = near.x.max(near.y).max(near.z).max(t_min);
    let far = far.x.min(far.y).min(far.z);
    let t1 = (far + far.abs() * (WIDEN - 1.0)).min(t_max);
    (t0 <= t1).then_some(t0)
}

#[derive(Clone, Copy, Debug)]
struct BuildPrim {
    min: Vec3,
    max: Vec3,
    centroid: Vec3,
    id: u32,
}

fn half_area(min: Vec3, max: Vec3) -> f32 {
    let e = (max - min).max(Vec3::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

/// Builds the subtree over `prims[start..end]` with a binned SAH, appending nodes in depth-
/// first order; returns the subtree root's index.
fn build(prims: &mut [BuildPrim], start: usize, end: usize, depth: usize, nodes: &mut Vec<BvhNode>) -> u32 {
    let range = &prims[start..end];
    let (mut min, mut max) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    let (mut cmin, mut cmax) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
    for p in range {
        min = min.min(p.min);
        max = max.max(p.max);
        cmin = cmin.min(p.centroid);
        cmax = cmax.max(p.centroid);
    }
    let index = nodes.len();
    let leaf = BvhNode { min, max, offset: start as u32, count: (end - start) as u32 };
    nodes.push(leaf);
    let n = end - start;
    if n <= 2 {
        return index as u32;
    }
    let extent = cmax - cmin;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    if extent[axis].is_nan() || extent[axis] <= 0.0 {
        // All centroids coincide: no split can separate them.
        return index as u32;
    }

    let mut mid = start;
    if depth < SAH_DEPTH_LIMIT {
        // Bin centroids along the axis and sweep for the cheapest split.
        let scale = BINS as f32 / extent[axis];
        let bin_of = |p: &BuildPrim| (((p.centroid[axis] - cmin[axis]) * scale) as usize).min(BINS - 1);
        let mut counts = [0usize; BINS];
        let mut bmin = [Vec3::INFINITY; BINS];
        let mut bmax = [Vec3::NEG_INFINITY; BINS];
        for p in range {
            let b = bin_of(p);
            counts[b] += 1;
            bmin[b] = bmin[b].min(p.min);
            bmax[b] = bmax[b].max(p.max);
        }
        // right_cost[i]: area * count of bins i.. (the right side of a split before bin i).
        let mut right_cost = [0.0f32; BINS];
        let (mut rmin, mut rmax, mut rcount) = (Vec3::INFINITY, Vec3::NEG_INFINITY, 0);
        for i in (1..BINS).rev() {
            rmin = rmin.min(bmin[i]);
            rmax = rmax.max(bmax[i]);
            rcount += counts[i];
            right_cost[i] = if rcount > 0 { half_area(rmin, rmax) * rcount as f32 } else { 0.0 };
        }
        let (mut lmin, mut lmax, mut lcount) = (Vec3::INFINITY, Vec3::NEG_INFINITY, 0);
        let (mut best_cost, mut best_split) = (f32::INFINITY, 0);
        for i in 1..BINS {
            lmin = lmin.min(bmin[i - 1]);
            lmax = lmax.max(bmax[i - 1]);
            lcount += counts[i - 1];
            if lcount == 0 || lcount == n {
                continue;
            }
            let cost = half_area(lmin, lmax) * lcount as f32 + right_cost[i];
            if cost < best_cost {
                best_cost = cost;
                best_split = i;
            }
        }
        // SAH in units of one triangle test, with one box test as traversal cost.
        let parent_area = half_area(min, max).max(f32::MIN_POSITIVE);
        let split_cost = 1.0 + best_cost / parent_area;
        // A small node stays a leaf when no split pays; a big one is split regardless.
        if n <= MAX_LEAF && (best_split == 0 || split_cost >= n as f32) {
            return index as u32;
        }
        if best_split > 0 {
            // Partition in place: bins before best_split go left.
            let slice = &mut prims[start..end];
            let mut i = 0;
            for j in 0..slice.len() {
                if bin_of(&slice[j]) < best_split {
                    slice.swap(i, j);
                    i += 1;
                }
            }
            mid = start + i;
        }
    }
    if mid == start || mid == end {
        // Too deep, or the bins could not split it: fall back to a median split.
        mid = start + n / 2;
        prims[start..end].select_nth_unstable_by(n / 2, |a, b| a.centroid[axis].total_cmp(&b.centroid[axis]));
    }
    let first = build(prims, start, mid, depth + 1, nodes);
    debug_assert_eq!(first as usize, index + 1);
    let second = build(prims, mid, end, depth + 1, nodes);
    nodes[index] = BvhNode { min, max, offset: second, count: 0 };
    index as u32
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Mat4;
    use kiln_scene::procedural::{plane_primitive, SceneBuilder};

    #[test]
    fn the_any_hit_filter_lets_rays_through_refused_triangles() {
        // Two floors, at y = 1 and y = 0, each two triangles; rays come from above.
        let mut b = SceneBuilder::default();
        let plane = b.mesh("plane", vec![plane_primitive(2.0, 1, None)]);
        b.node("upper", Mat4::from_translation(Vec3::Y), Some(plane));
        b.node("lower", Mat4::IDENTITY, Some(plane));
        let rs = RayScene::new(&b.build());
        let (o, d) = (Vec3::new(0.2, 3.0, 0.3), Vec3::NEG_Y);
        let upper = |id: u32| rs.triangle(id).node == 0;
        assert_eq!(rs.intersect(o, d, 0.0, f32::MAX).map(|h| h.t), Some(2.0));
        let through = rs.intersect_where(o, d, 0.0, f32::MAX, |id, w| {
            assert!((w.element_sum() - 1.0).abs() < 1e-5 && w.min_element() >= 0.0);
            !upper(id)
        });
        assert_eq!(through.map(|h| (h.t, rs.triangle(h.triangle).node)), Some((3.0, 1)));
        assert!(rs.occluded(o, d, 2.5));
        assert!(!rs.occluded_where(o, d, 2.5, |id, _| !upper(id)));
        assert!(rs.occluded_where(o, d, 3.5, |id, _| !upper(id)));
        assert!(rs.intersect_where(o, d, 0.0, f32::MAX, |_, _| false).is_none());
    }
}
