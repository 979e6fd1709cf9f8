//! Back-face culling changes no pixel: for every built-in, every shared model and random
//! closed, open and mis-wound meshes, the culled frame equals the frame with every face
//! drawn, colour and depth, pixel for pixel.

use glam::{Mat4, Vec3};
use proptest::prelude::*;
use tty3d::{
    Antialias, Camera, Culling, Framebuffer, Lighting, Mesh, Mode, RenderOptions, Renderer, Shading,
};

use crate::common::shared_models;

/// The views every model is checked at: (yaw, pitch) and a distance factor (1 frames the
/// unit sphere, below 1 the model overflows the image or crosses the near plane).
const VIEWS: &[(f32, f32, f32)] = &[
    (0.0, 0.0, 1.0),
    (30.0, 20.0, 1.0),
    (135.0, -40.0, 1.0),
    (-100.0, 75.0, 1.0),
    (200.0, 10.0, 0.55),
    (60.0, -15.0, 0.25),
];

fn lit() -> RenderOptions {
    RenderOptions::default().with_lighting(Lighting::default().with_shading(Shading::Smooth))
}

/// Frames `scene` culled and unculled with `options`, asserts they are equal, and returns
/// how many faces the culled frame skipped.
fn same_either_way(
    scene: &[(&Mesh, Mat4)],
    camera: &Camera,
    options: RenderOptions,
    cols: u32,
    rows: u32,
    what: &str,
) -> usize {
    let mut renderer = Renderer::new();
    let mut culled = Framebuffer::new(cols, 2 * rows);
    renderer.render_scene(
        scene,
        camera,
        &options.with_culling(Culling::Closed),
        &mut culled,
    );
    let skipped = renderer.culled_faces();
    let mut all = Framebuffer::new(cols, 2 * rows);
    renderer.render_scene(scene, camera, &options.with_culling(Culling::Off), &mut all);
    assert_eq!(
        renderer.culled_faces(),
        0,
        "{what}: Culling::Off skipped faces"
    );
    let depths_equal = (0..2 * rows)
        .all(|y| (0..cols).all(|x| culled.depth(x, y).to_bits() == all.depth(x, y).to_bits()));
    assert!(
        culled == all && depths_equal,
        "{what}: culling changed the picture\nculled:\n{culled}\nall faces:\n{all}"
    );
    skipped
}

fn camera_for(yaw: f32, pitch: f32, factor: f32, cols: u32, rows: u32) -> Camera {
    Camera {
        distance: factor * Camera::framing_distance(1.0, Camera::DEFAULT_FOV, cols, 2 * rows),
        yaw,
        pitch,
        ..Camera::default()
    }
}

/// Every view of `mesh` (fitted) at two sizes, flat and lit; returns the faces skipped.
fn check_model(mesh: &Mesh, name: &str) -> usize {
    let mut mesh = mesh.clone();
    mesh.fit_to_unit_sphere();
    let mut skipped = 0;
    for &(cols, rows) in &[(80, 24), (37, 13)] {
        for &(yaw, pitch, factor) in VIEWS {
            let camera = camera_for(yaw, pitch, factor, cols, rows);
            for (options, how) in [(RenderOptions::default(), "flat"), (lit(), "lit")] {
                let what = format!("{name} {cols}x{rows} yaw {yaw} pitch {pitch} ×{factor} {how}");
                skipped += same_either_way(
                    &[(&mesh, Mat4::IDENTITY)],
                    &camera,
                    options,
                    cols,
                    rows,
                    &what,
                );
            }
        }
    }
    skipped
}

#[test]
fn culling_changes_no_pixel_of_a_builtin() {
    for &name in tty3d::BUILTIN_NAMES {
        let mesh = tty3d::builtin(name).unwrap();
        let skipped = check_model(&mesh, name);
        // The sphere and the torus have back faces away from their silhouettes: culling
        // must really happen there. (Every back face of the tetrahedron touches a front
        // face, so it is always drawn.)
        if name == "sphere" || name == "torus" {
            assert!(
                skipped > 0,
                "{name}: no face was culled, so the test proves nothing"
            );
        }
    }
}

#[test]
fn culling_changes_no_pixel_of_a_shared_model() {
    let Some(dir) = shared_models() else {
        return;
    };
    let mut files = crate::common::shared_model_files(&dir);
    files.extend(crate::common::shared_model_files(&dir.join("textured")));
    let (mut models, mut culled_models) = (0, 0);
    for path in files {
        let loaded = tty3d::load(&path).unwrap_or_else(|e| panic!("{e}"));
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if check_model(&loaded.mesh, &name) > 0 {
            culled_models += 1;
        }
        models += 1;
    }
    assert!(models >= 20, "only {models} models read");
    // Some scans are closed (the bunny is not, igea is not; spot, cow and others are).
    assert!(
        culled_models >= 3,
        "only {culled_models} models had faces culled"
    );
}

#[test]
fn culling_changes_no_pixel_with_antialiasing_or_in_a_mirrored_scene() {
    let torus = tty3d::builtin("torus").unwrap();
    let cube = tty3d::builtin("cube").unwrap();
    let mirror = Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0));
    let beside =
        Mat4::from_translation(Vec3::new(1.6, 0.0, 0.0)) * Mat4::from_scale(Vec3::splat(0.5));
    let flat = Mat4::from_scale(Vec3::new(1.0, 0.0, 1.0));
    let scene = [(&torus, mirror), (&cube, beside), (&cube, flat)];
    for &(yaw, pitch, _) in VIEWS {
        let camera = Camera {
            distance: 5.0,
            yaw,
            pitch,
            ..Camera::default()
        };
        let aa = RenderOptions::default().with_antialias(Antialias::new(2).unwrap());
        let what = format!("mirrored scene yaw {yaw} pitch {pitch}");
        let skipped = same_either_way(&scene, &camera, aa, 60, 20, &what);
        assert!(skipped > 0, "{what}: nothing culled");
        same_either_way(&scene, &camera, lit(), 60, 20, &what);
    }
}

#[test]
fn open_and_mis_wound_meshes_are_not_culled() {
    let cube = tty3d::builtin("cube").unwrap();
    // One face left out: open.
    let mut open = Mesh::new();
    let mut flipped = Mesh::new();
    for &p in cube.positions() {
        open.add_vertex(p).unwrap();
        flipped.add_vertex(p).unwrap();
    }
    for (i, f) in cube.faces().enumerate() {
        if i != 0 {
            open.add_face(f).unwrap();
        }
        let mut f = f.to_vec();
        if i == 0 {
            f.reverse();
        }
        flipped.add_face(&f).unwrap();
    }
    for (mesh, name) in [
        (&open, "open cube"),
        (&flipped, "cube with a face wound back"),
    ] {
        for &(yaw, pitch, factor) in VIEWS {
            let camera = camera_for(yaw, pitch, factor * 2.0, 40, 12);
            let what = format!("{name} yaw {yaw} pitch {pitch}");
            let skipped = same_either_way(
                &[(mesh, Mat4::IDENTITY)],
                &camera,
                RenderOptions::default(),
                40,
                12,
                &what,
            );
            assert_eq!(skipped, 0, "{what}");
        }
    }
}

/// A closed, consistently wound blob: a UV sphere whose radius is jittered per vertex
/// (poles included), so that it has concavities, folds seen edge-on and thin parts.
fn blob(slices: u32, stacks: u32, radii: &[f32]) -> Mesh {
    let mut m = Mesh::new();
    let ring = |j: u32, i: u32| 1 + (j - 1) * slices + i % slices;
    let mut k = 0;
    let mut radius = || {
        k += 1;
        radii[k % radii.len()]
    };
    m.add_vertex(Vec3::Y * radius()).unwrap();
    for j in 1..stacks {
        let theta = std::f32::consts::PI * j as f32 / stacks as f32;
        for i in 0..slices {
            let phi = std::f32::consts::TAU * i as f32 / slices as f32;
            let dir = Vec3::new(
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            );
            m.add_vertex(dir * radius()).unwrap();
        }
    }
    let south = m.add_vertex(-Vec3::Y * radius()).unwrap();
    for i in 0..slices {
        m.add_face(&[0, ring(1, i + 1), ring(1, i)]).unwrap();
        for j in 1..stacks - 1 {
            m.add_face(&[
                ring(j, i),
                ring(j, i + 1),
                ring(j + 1, i + 1),
                ring(j + 1, i),
            ])
            .unwrap();
        }
        m.add_face(&[south, ring(stacks - 1, i), ring(stacks - 1, i + 1)])
            .unwrap();
    }
    m
}

/// `mesh` with the faces at `drop` left out and those at `flip` wound the other way.
fn edited(mesh: &Mesh, drop: &[usize], flip: &[usize]) -> Mesh {
    let mut m = Mesh::new();
    for &p in mesh.positions() {
        m.add_vertex(p).unwrap();
    }
    for (i, f) in mesh.faces().enumerate() {
        if drop.contains(&i) {
            continue;
        }
        let mut f = f.to_vec();
        if flip.contains(&i) {
            f.reverse();
        }
        m.add_face(&f).unwrap();
    }
    m
}

#[test]
fn a_detailed_closed_blob_seen_from_outside_is_culled() {
    let radii: Vec<f32> = (0..97)
        .map(|k| 0.7 + 0.3 * ((k * 37 % 97) as f32 / 97.0))
        .collect();
    let mesh = blob(40, 20, &radii);
    let camera = Camera {
        distance: 3.0,
        yaw: 20.0,
        pitch: 10.0,
        ..Camera::default()
    };
    let skipped = same_either_way(
        &[(&mesh, Mat4::IDENTITY)],
        &camera,
        RenderOptions::default(),
        60,
        20,
        "blob",
    );
    // Only faces over a pixel centre are counted (the others cost nothing anyway).
    assert!(
        skipped >= 40,
        "only {skipped} of {} faces culled",
        mesh.face_count()
    );
    let open = edited(&mesh, &[5], &[]);
    let skipped = same_either_way(
        &[(&open, Mat4::IDENTITY)],
        &camera,
        RenderOptions::default(),
        60,
        20,
        "open blob",
    );
    assert_eq!(skipped, 0, "an open blob was culled");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn culling_never_changes_a_random_mesh(
        radii in prop::collection::vec(0.3f32..1.0, 1..40),
        slices in 3u32..12,
        stacks in 2u32..9,
        drop in prop::collection::vec(0usize..100, 0..3),
        flip in prop::collection::vec(0usize..100, 0..3),
        yaw in -180f32..180.0,
        pitch in -89f32..89.0,
        distance in 0.4f32..5.0,
        lit_shading in any::<bool>(),
    ) {
        let closed = blob(slices, stacks, &radii);
        let mesh = edited(&closed, &drop, &flip);
        let camera = Camera { distance, yaw, pitch, ..Camera::default() };
        let options = if lit_shading { lit() } else { RenderOptions::default() };
        let what = format!("blob {slices}×{stacks}, dropped {drop:?}, flipped {flip:?}");
        same_either_way(&[(&mesh, Mat4::IDENTITY)], &camera, options, 30, 10, &what);
        let wire = same_either_way(
            &[(&mesh, Mat4::IDENTITY)], &camera, options.with_mode(Mode::Wireframe), 30, 10, &what,
        );
        prop_assert_eq!(wire, 0);
    }
}
