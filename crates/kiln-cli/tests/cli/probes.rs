//! Light probes end to end: `kiln bake --probe-spacing` writes them, and `kiln render` lights a
//! dynamic white sphere from them (the default where a file has probes): each pixel of the
//! sphere shows the file's SH, blended at the sphere's centre by kiln-probes and evaluated on
//! the CPU for the analytic sphere's normal there, under every GL configuration (the GLES2
//! minimums included: the nine SH vectors ride in the vertex stage's budget).

use crate::common::{run_ok, scratch, srgb, KilnRun, GL_CONFIGS};
use glam::{Mat4, Vec3, Vec4};
use kiln_scene::procedural::{box_primitive, plane_primitive, uv_sphere, SceneBuilder};

const W: u32 = 96;
const H: u32 = 96;
const CENTRE: Vec3 = Vec3::new(0.0, 0.8, 0.0);
const RADIUS: f32 = 0.4;

#[test]
fn a_dynamic_sphere_shows_the_probes_sh() {
    let dir = scratch("probes-sphere");
    let mut b = SceneBuilder::default();
    let grey = b.material("grey", Vec4::new(0.5, 0.5, 0.5, 1.0));
    let red = b.material("red", Vec4::new(0.8, 0.1, 0.1, 1.0));
    let white = b.material("white", Vec4::ONE);
    let floor = b.mesh("floor", vec![plane_primitive(6.0, 1, Some(grey))]);
    b.node("floor", Mat4::IDENTITY, Some(floor));
    let wall = b.mesh("wall", vec![box_primitive(Vec3::new(0.1, 1.0, 2.0), Some(red))]);
    b.node("wall", Mat4::from_translation(Vec3::new(-1.2, 1.0, 0.0)), Some(wall));
    let ball = b.mesh("ball", vec![uv_sphere(RADIUS, 24, 48, Some(white))]);
    let sphere = b.node("ball", Mat4::from_translation(CENTRE), Some(ball));
    let mut scene = b.build();
    scene.nodes[sphere].marked_dynamic = true;
    let input = dir.join("in.glb");
    std::fs::write(&input, kiln_scene::to_glb(&scene)).unwrap();
    let baked = dir.join("baked.glb");
    let bake = [
        "bake",
        input.to_str().unwrap(),
        "-o",
        baked.to_str().unwrap(),
        "--probe-spacing",
        "0.8",
        "--texels-per-unit",
        "6",
        "--samples",
        "16",
        "--bounces",
        "1",
        "--no-world-maps",
        "--sky-gradient",
        "0.3,0.35,0.4:0.2,0.4,1.0",
    ];
    let out = run_ok(&bake, &[]);
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("light probes:") && said.contains("tetrahedra"), "{said}");

    let file = kiln_scene::load(&baked, &Default::default()).unwrap();
    let field = file.baked.as_ref().unwrap().probes.as_ref().expect("the file has probes");
    let sh = field.sh_at(CENTRE, &mut kiln_probes::Cursor::default());
    // Not vacuous: the light has direction (sky above, grey floor below, the red wall).
    let (up, down, west, east) = (sh.eval(Vec3::Y), sh.eval(Vec3::NEG_Y), sh.eval(Vec3::NEG_X), sh.eval(Vec3::X));
    assert!(up.z > 1.5 * down.z && west.x / west.z > 1.1 * east.x / east.z, "up {up}, down {down}, towards the wall {west}, away {east}");

    let eye = Vec3::new(0.3, 1.1, 2.2);
    let cam = kiln_testkit::OracleCamera { eye, target: CENTRE, up: Vec3::Y, fov_y: 40f32.to_radians(), near: 0.05, width: W, height: H };
    for (config, env) in GL_CONFIGS {
        let rgba = KilnRun::render(&baked, &dir.join(format!("{config}.png")))
            .linear()
            .size(W, H)
            .camera(eye, CENTRE, 40.0)
            .args(["--near", "0.05", "--background", "0,0,0"])
            .env(env)
            .rgba();
        let mut errors = Vec::new();
        for y in 0..H {
            for x in 0..W {
                let ray = cam.ray(x, y);
                // The analytic sphere; pixels near its silhouette (where the mesh's facets
                // and the sphere part) are left out.
                let oc = ray.origin - CENTRE;
                let bq = oc.dot(ray.dir);
                let disc = bq * bq - (oc.length_squared() - RADIUS * RADIUS);
                if disc <= 0.0 {
                    continue;
                }
                let t = -bq - disc.sqrt();
                let n = (ray.origin + ray.dir * t - CENTRE) / RADIUS;
                if n.dot(-ray.dir) < 0.35 {
                    continue;
                }
                let want = sh.eval(n).to_array().map(|c| srgb(c) * 255.0);
                let at = ((y * W + x) * 4) as usize;
                let e = (0..3).map(|c| (rgba[at + c] as f32 - want[c]).abs()).fold(0.0, f32::max);
                errors.push(e);
            }
        }
        errors.sort_by(f32::total_cmp);
        assert!(errors.len() > 1500, "[{config}] {} sphere pixels", errors.len());
        let p95 = errors[errors.len() * 95 / 100];
        let worst = *errors.last().unwrap();
        eprintln!("[{config}] {} sphere pixels: p95 {p95:.2}/255, worst {worst:.2}/255", errors.len());
        assert!(p95 <= 2.0 && worst <= 5.0, "[{config}] the sphere is off its SH: p95 {p95}/255, worst {worst}/255");
    }
}
