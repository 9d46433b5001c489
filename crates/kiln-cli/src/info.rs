//! `kiln info`: what a glTF file holds.

use clap::Args;
use kiln_scene::{AlphaMode, ImportOptions, LightKind};
use std::path::PathBuf;

#[derive(Args)]
pub struct InfoArgs {
    /// The glTF 2.0 file (.gltf or .glb)
    pub file: Option<PathBuf>,
    /// Also open a headless GLES2 context and print its version, renderer and limits
    #[arg(long)]
    pub gl: bool,
    #[command(flatten)]
    pub files: crate::args::FileAccess,
}

pub fn run(a: InfoArgs) -> anyhow::Result<()> {
    if let Some(file) = &a.file {
        print_scene(file, &a.files.import_options())?;
    }
    if a.gl {
        let (_ctx, mut renderer) = kiln_render::Renderer::headless()?;
        println!("{}", renderer.caps.report());
        if let Some(file) = &a.file {
            print_auto_exposure(&mut renderer, file, &a.files)?;
        }
    }
    if a.file.is_none() && !a.gl {
        anyhow::bail!("give a glTF file, or --gl for the GPU's capabilities");
    }
    Ok(())
}

fn name(n: &Option<String>) -> &str {
    n.as_deref().unwrap_or("(unnamed)")
}

fn print_scene(file: &std::path::Path, options: &ImportOptions) -> anyhow::Result<()> {
    let scene = kiln_scene::load(file, options)?;
    println!("file: {}", file.display());
    let b = scene.bounds();
    if b.is_empty() {
        println!("bounds: empty");
    } else {
        println!("bounds: min {:?} max {:?} (size {:?})", b.min.to_array(), b.max.to_array(), b.extent().to_array());
    }
    println!("meshes: {} ({} triangles, {} instances)", scene.meshes.len(), scene.triangle_count(), scene.mesh_instances().len());
    for (i, m) in scene.meshes.iter().enumerate() {
        let tris: usize = m.primitives.iter().map(|p| p.triangle_count()).sum();
        println!("  mesh {i} {:?}: {} primitive(s), {tris} triangles", name(&m.name), m.primitives.len());
    }
    println!("materials: {}", scene.materials.len());
    for (i, m) in scene.materials.iter().enumerate() {
        let alpha = match m.alpha_mode {
            AlphaMode::Opaque => "opaque".to_string(),
            AlphaMode::Mask(c) => format!("mask {c}"),
            AlphaMode::Blend => "blend".to_string(),
        };
        println!(
            "  material {i} {:?}: base colour {:?}{}, emissive {:?}, {alpha}{}",
            name(&m.name),
            m.base_color.to_array(),
            m.base_color_texture.map(|t| format!(" x texture {} (TEXCOORD_{})", t.texture, t.tex_coord)).unwrap_or_default(),
            m.emissive.to_array(),
            if m.double_sided { ", double-sided" } else { "" }
        );
        let texture = |t: Option<kiln_scene::TextureRef>| t.map(|t| format!(" x texture {}", t.texture)).unwrap_or_default();
        println!(
            "    metallic {}, roughness {}{}{}",
            m.metallic,
            m.roughness,
            texture(m.metallic_roughness_texture),
            m.occlusion_texture
                .map(|t| format!(", occlusion texture {} (strength {})", t.texture, m.occlusion_strength))
                .unwrap_or_default()
        );
    }
    println!("textures: {} ({} images)", scene.textures.len(), scene.images.len());
    for (i, t) in scene.textures.iter().enumerate() {
        let img = &scene.images[t.image];
        println!("  texture {i}: {:?} {}x{}, wrap {:?}/{:?}", img.name, img.width, img.height, t.sampler.wrap_s, t.sampler.wrap_t);
    }
    let lights = scene.light_instances();
    println!("lights: {} (numbered as --light N)", lights.len());
    let level = kiln_render::light_level(&scene);
    if level > kiln_render::PHOTOMETRIC_LEVEL {
        println!(
            "  the lights look photometric (light level {level:.0}, hundreds of times unit examples: candela and lux as Blender exports them); kiln render's --exposure auto exposes for them"
        );
    }
    for (n, li) in lights.iter().enumerate() {
        let l = &scene.lights[li.light];
        let kind = match l.kind {
            LightKind::Directional => "directional".to_string(),
            LightKind::Point => "point".to_string(),
            LightKind::Spot { inner_cone, outer_cone } => {
                format!("spot {:.1}..{:.1} deg", inner_cone.to_degrees(), outer_cone.to_degrees())
            }
        };
        println!(
            "  light {n} {:?}: {kind}, colour {:?}, intensity {}, at {:?}, {:?}",
            name(&l.name),
            l.color.to_array(),
            l.intensity,
            li.position.to_array(),
            l.mode
        );
    }
    println!("cameras: {}", scene.cameras.len());
    for (i, c) in scene.cameras.iter().enumerate() {
        println!("  camera {i} {:?}: {:?}", name(&c.name), c.projection);
    }
    println!("skins: {}", scene.skins.len());
    for (i, s) in scene.skins.iter().enumerate() {
        let joints: Vec<&str> = s.joints.iter().map(|&j| scene.nodes[j].name.as_deref().unwrap_or("?")).collect();
        println!("  skin {i} {:?}: {} joints: {}", name(&s.name), s.joints.len(), joints.join(", "));
        // Influences actually used, per skinned primitive bound to this skin.
        for (ni, node) in scene.nodes.iter().enumerate().filter(|(_, n)| n.skin == Some(i)) {
            let Some(mesh) = node.mesh else { continue };
            for (pi, p) in scene.meshes[mesh].primitives.iter().enumerate() {
                if let Some(inf) = &p.influences {
                    println!(
                        "    node {ni} mesh {mesh} primitive {pi}: up to {} influences per vertex used ({} in the file), {} vertices",
                        inf.max_used,
                        inf.max_in_file,
                        p.positions.len()
                    );
                }
            }
        }
    }
    println!("animations: {} (time in the file's own units)", scene.animations.len());
    for (i, a) in scene.animations.iter().enumerate() {
        let weights = a.channels.iter().filter(|c| c.path == kiln_scene::AnimatedPath::Weights).count();
        let weights = if weights > 0 { format!(" ({weights} of morph weights)") } else { String::new() };
        println!("  animation {i} {:?}: {} channels{weights}, time {} .. {}", name(&a.name), a.channels.len(), a.start, a.end);
    }
    print_lightmaps(&scene);
    println!("extensions used: {}", if scene.extensions_used.is_empty() { "none".into() } else { scene.extensions_used.join(", ") });
    println!(
        "extensions required: {}",
        if scene.extensions_required.is_empty() { "none".into() } else { scene.extensions_required.join(", ") }
    );
    println!("not drawn: {}", if scene.not_drawn.is_empty() { "nothing".to_string() } else { scene.not_drawn.len().to_string() });
    for line in &scene.not_drawn {
        println!("  {}", line.strip_prefix("not drawn: ").unwrap_or(line));
    }
    // Warnings go to stderr in the form every command uses.
    for w in &scene.warnings {
        eprintln!("kiln: warning: {}: {w}", file.display());
    }
    Ok(())
}

/// The `KILN_lightmaps` bake of a file `kiln bake` wrote: pages, layers, lightmapped nodes and
/// world maps.
fn print_lightmaps(scene: &kiln_scene::Scene) {
    let Some(b) = &scene.baked else {
        println!("lightmaps: none");
        return;
    };
    let sizes: Vec<String> = b.page_sizes.iter().map(|(w, h)| format!("{w}x{h}")).collect();
    println!("lightmaps: {} page(s) {}, RGBM range {}", b.page_sizes.len(), sizes.join(", "), b.rgbm_range);
    let layers: Vec<String> = b
        .layers
        .iter()
        .map(|l| match l.kind {
            kiln_scene::LayerKind::Baked => "baked".to_string(),
            kiln_scene::LayerKind::Light { light } => format!("light {light}"),
        })
        .collect();
    println!("  layers: {}", if layers.is_empty() { "none".to_string() } else { layers.join(", ") });
    if !b.directional.is_empty() {
        println!("  direction pages: {} (normal maps show under the baked layer)", b.directional.len());
    }
    println!("  instances: {} lightmapped node(s)", b.instances.len());
    for i in &b.instances {
        let so = i.scale_offset;
        println!(
            "    node {} {:?}: page {}, scale {:?} offset {:?}",
            i.node,
            name(&scene.nodes[i.node].name),
            i.page,
            [so.x, so.y],
            [so.z, so.w]
        );
    }
    if let Some(p) = &b.probes {
        println!(
            "  light probes: {} probes, {} tetrahedra ({} cut by walls)",
            p.positions.len(),
            p.tet_count(),
            p.cuts.iter().flatten().count()
        );
    }
    if !b.reflection_probes.is_empty() {
        let bytes: usize = b.reflection_probes.iter().flat_map(|p| p.levels.iter().flatten()).map(|&i| scene.images[i].rgba8.len()).sum();
        println!("  reflection probes: {} ({} bytes of RGBA8 faces)", b.reflection_probes.len(), bytes);
        for p in &b.reflection_probes {
            println!(
                "    at {:?}: {}x{} texels a face, {} levels, range {}",
                p.position.to_array(),
                p.size,
                p.size,
                p.levels.len(),
                p.range
            );
        }
    }
    println!("  world maps: {}", b.world_maps.len());
    for m in &b.world_maps {
        let img = &scene.images[m.image];
        let light = m.light.map_or("all lights".to_string(), |l| format!("light {l}"));
        println!("    {light}: {}x{} texels, {} above the floor", img.width, img.height, m.height);
    }
}

/// The exposure `kiln render FILE` would pick with no flags (its default camera and view).
fn print_auto_exposure(
    renderer: &mut kiln_render::Renderer,
    file: &std::path::Path,
    files: &crate::args::FileAccess,
) -> anyhow::Result<()> {
    let mut args = crate::render::RenderArgs::of_file(file, files);
    args.frame.cam.size = (320, 240);
    let scene = crate::render::build_scene(&args)?;
    let camera = crate::render::choose_camera(&args, &scene)?;
    let frame = crate::render::frame_settings(&args, &scene, camera);
    let gpu = renderer.upload(&scene)?;
    match renderer.auto_exposure(&scene, &gpu, &frame)? {
        Some(ev) => println!("exposure: kiln render's --exposure auto picks EV {ev:+.2} for its default view"),
        None => println!("exposure: the default view draws nothing to meter"),
    }
    Ok(())
}
