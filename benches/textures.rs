//! Textures: render + encode of a textured 100,000-triangle sphere against the same
//! sphere untextured, and the Duck as a whole process, textured (glTF, GLB, OBJ + PNG)
//! against the same mesh as a plain OBJ.

use std::hint::black_box;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::{Vec2, Vec3};
use tty3d::{
    Camera, Framebuffer, Material, Mesh, RenderOptions, Renderer, Rgb, Texture, TextureMap,
    Textures,
};

#[path = "shared/process.rs"]
mod process;

/// A unit sphere of `slices` × `stacks` quads (2·slices·stacks triangles' worth), each
/// vertex with longitude and latitude as its texture coordinates, wearing a 1024 × 512
/// texture of coloured squares.
fn textured_sphere(slices: u32, stacks: u32) -> Mesh {
    let (w, h) = (1024u32, 512u32);
    let pixels: Vec<u8> = (0..w * h)
        .flat_map(|i| {
            let (x, y) = (i % w, i / w);
            let on = ((x / 16) + (y / 16)) % 2 == 0;
            if on { [230, 180, 40] } else { [30, 90, 200] }
        })
        .collect();
    let texture = Arc::new(Texture::from_pixels(w, h, 3, &pixels).expect("a texture"));
    let mut mesh = Mesh::new();
    let material = mesh.add_material(
        Material::new("checks", Rgb::new(255, 255, 255)).with_texture(TextureMap::new(texture)),
    );
    for j in 0..=stacks {
        let polar = std::f32::consts::PI * j as f32 / stacks as f32;
        for i in 0..=slices {
            let az = std::f32::consts::TAU * i as f32 / slices as f32;
            let p = Vec3::new(polar.sin() * az.sin(), polar.cos(), polar.sin() * az.cos());
            mesh.add_vertex(p).expect("finite");
            mesh.add_texcoord(Vec2::new(
                i as f32 / slices as f32,
                j as f32 / stacks as f32,
            ))
            .expect("finite");
        }
    }
    let at = |i: u32, j: u32| j * (slices + 1) + i;
    for j in 0..stacks {
        for i in 0..slices {
            let quad = [at(i, j), at(i, j + 1), at(i + 1, j + 1), at(i + 1, j)];
            for tri in [[quad[0], quad[1], quad[2]], [quad[0], quad[2], quad[3]]] {
                mesh.add_face_with_corners(&tri, &[], &tri, material)
                    .expect("a face");
            }
        }
    }
    mesh
}

fn sphere(c: &mut Criterion) {
    let mesh = textured_sphere(250, 200);
    assert!(mesh.triangle_count() >= 100_000);
    let (cols, rows) = (200, 60);
    let camera = Camera {
        distance: Camera::framing_distance(1.0, Camera::DEFAULT_FOV, cols, 2 * rows),
        ..Camera::default()
    };
    let mut group = c.benchmark_group("render+encode/sphere-100k-200x60");
    for (name, textures) in [("untextured", Textures::Off), ("textured", Textures::On)] {
        let options = RenderOptions::default().with_textures(textures);
        let mut renderer = Renderer::new();
        let mut fb = Framebuffer::new(cols, 2 * rows);
        let mut out = Vec::new();
        group.bench_function(name, |b| {
            b.iter(|| {
                renderer.render(&mesh, &camera, &options, &mut fb);
                out.clear();
                tty3d::write_ansi(&fb, &mut out);
                black_box(out.len())
            })
        });
    }
    group.finish();
}

/// One frame at 160x48 of each form of the Duck, process start to exit.
fn duck_process(c: &mut Criterion) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models/textured");
    let Ok(obj) = std::fs::read_to_string(dir.join("duck.obj")) else {
        eprintln!("skipped the Duck: {} is not here", dir.display());
        return;
    };
    // The same mesh without its material library: the untextured reference.
    let plain = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("tty3d-bench-duck-{}.obj", std::process::id()));
    let stripped: String = obj
        .lines()
        .filter(|l| !l.starts_with("mtllib") && !l.starts_with("usemtl"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&plain, stripped).expect("write the plain duck");
    let exe = env!("CARGO_BIN_EXE_tty3d");
    let mut group = c.benchmark_group("process/duck-160x48");
    for (name, path) in [
        ("plain-obj", plain.clone()),
        ("textured-obj", dir.join("duck.obj")),
        ("gltf", dir.join("Duck.gltf")),
        ("glb", dir.join("Duck.glb")),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let out = process::as_a_shell_runs(exe)
                    .arg(&path)
                    .args(["--frame", "--size", "160x48", "--color", "truecolor"])
                    .output()
                    .expect("run tty3d");
                assert!(out.status.success());
                black_box(out.stdout.len())
            })
        });
    }
    group.finish();
    let _ = std::fs::remove_file(plain);
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = sphere, duck_process
}
criterion_main!(benches);
