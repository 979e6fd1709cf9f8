//! Frames drawn by several threads are the frames drawn by one, byte for byte: random
//! scenes of more than [`tty3d::PARALLEL_FACES`] faces, solid and wireframe, lit, fogged
//! and anti-aliased, crossing the near plane, drawn with 1, 2, 3 and 7 threads.

use glam::{Mat4, Vec3};
use proptest::prelude::*;
use tty3d::{
    Antialias, Camera, Culling, Framebuffer, Lighting, Mesh, Mode, RenderOptions, Renderer,
    Shading, Threads,
};

/// A UV sphere of `slices × stacks` quads with every vertex pushed in or out by `bumps`,
/// so that faces overlap in depth and some are seen edge-on.
fn bumpy_sphere(slices: u32, stacks: u32, bumps: &[f32]) -> Mesh {
    let sphere = tty3d::uv_sphere(slices, stacks);
    let mut m = Mesh::new();
    for (i, &p) in sphere.positions().iter().enumerate() {
        m.add_vertex(p * (1.0 + bumps[i % bumps.len()])).unwrap();
    }
    for f in sphere.faces() {
        m.add_face(f).unwrap();
    }
    for v in (0..m.positions().len() as u32)
        .step_by(97)
        .collect::<Vec<_>>()
        .windows(2)
    {
        m.add_segment(v[0], v[1]).unwrap();
    }
    m
}

/// The frame of `scene` with `threads` threads, and its ANSI text.
fn frame(
    scene: &[(&Mesh, Mat4)],
    camera: &Camera,
    options: RenderOptions,
    threads: u32,
) -> (Framebuffer, String) {
    let mut fb = Framebuffer::new(72, 40);
    let options = options.with_threads(Threads::new(threads).unwrap());
    Renderer::new().render_scene(scene, camera, &options, &mut fb);
    let ansi = tty3d::to_ansi(&fb);
    (fb, ansi)
}

fn same_with_any_threads(scene: &[(&Mesh, Mat4)], camera: &Camera, options: RenderOptions) {
    let faces: usize = scene.iter().map(|(m, _)| m.face_count()).sum();
    assert!(
        faces >= tty3d::PARALLEL_FACES,
        "{faces} faces would be drawn by one thread"
    );
    let (one, one_ansi) = frame(scene, camera, options, 1);
    for threads in [2, 3, 7] {
        let (many, many_ansi) = frame(scene, camera, options, threads);
        assert!(
            many == one && many_ansi == one_ansi,
            "{threads} threads drew another frame\none:\n{one}\n{threads}:\n{many}"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn any_number_of_threads_draws_the_same_frame(
        bumps in prop::collection::vec(-0.2f32..0.2, 1..50),
        yaw in -180f32..180.0,
        pitch in -89f32..89.0,
        distance in 0.6f32..6.0,
        offset in (-1.5f32..1.5, -1.5f32..1.5, -1.5f32..1.5),
        style in 0usize..6,
    ) {
        let sphere = bumpy_sphere(120, 70, &bumps);
        let cube = tty3d::builtin("cube").unwrap();
        let beside = Mat4::from_translation(Vec3::new(offset.0, offset.1, offset.2))
            * Mat4::from_scale(Vec3::splat(0.6));
        let mirrored = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
        let scene = [(&sphere, Mat4::IDENTITY), (&cube, beside), (&sphere, beside * mirrored)];
        let camera = Camera { distance, yaw, pitch, ..Camera::default() };
        let base = RenderOptions::default();
        let lit = Lighting::default().with_shading(Shading::Smooth).with_fog(0.6);
        let options = match style {
            0 => base,
            1 => base.with_mode(Mode::Wireframe),
            2 => base.with_lighting(lit),
            3 => base.with_antialias(Antialias::new(2).unwrap()),
            4 => base.with_antialias(Antialias::new(2).unwrap()).with_mode(Mode::Wireframe),
            _ => base.with_culling(Culling::Off).with_background(Some(tty3d::Rgb::new(10, 20, 30))),
        };
        same_with_any_threads(&scene, &camera, options);
    }
}

/// A shared scan, drawn by one thread and by several, at a few views.
#[test]
fn a_shared_scan_is_the_same_with_any_number_of_threads() {
    let Some(dir) = crate::common::shared_models() else {
        return;
    };
    let mut mesh = tty3d::load(&dir.join("stanford-bunny.obj")).unwrap().mesh;
    mesh.fit_to_unit_sphere();
    for (yaw, pitch) in [(0.0, 0.0), (40.0, 25.0), (200.0, -60.0)] {
        let camera = Camera {
            distance: 2.6,
            yaw,
            pitch,
            ..Camera::default()
        };
        same_with_any_threads(
            &[(&mesh, Mat4::IDENTITY)],
            &camera,
            RenderOptions::default(),
        );
    }
}
