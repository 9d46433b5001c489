//! The per-object probe lookup: an object moving a little each frame through a room's grid
//! of probes (the walk from last frame's tetrahedron, the weights, the blended SH).

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use glam::Vec3;
use kiln_probes::{mesh, place, Cursor, ProbeField, Sh9};

fn lookup(c: &mut Criterion) {
    let pts = place::grid(Vec3::ZERO, Vec3::new(16.0, 4.0, 12.0), 0.5);
    let sh = pts.iter().map(|p| Sh9([*p; 9])).collect();
    let (tets, neighbors, cuts) = mesh(&pts, |_, _| None);
    let field = ProbeField::new(pts, sh, tets, neighbors, cuts).unwrap();
    let mut cursor = Cursor::default();
    let mut frame = 0u32;
    c.bench_function("probe lookup per object per frame", |b| {
        b.iter(|| {
            frame = frame.wrapping_add(1);
            let t = frame as f32 * 0.01;
            let q = Vec3::new(8.0 + 6.0 * t.sin(), 1.0 + 0.5 * (t * 0.7).sin(), 6.0 + 5.0 * t.cos());
            black_box(field.sh_at(black_box(q), &mut cursor))
        })
    });
}

criterion_group!(benches, lookup);
criterion_main!(benches);
