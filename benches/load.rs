//! Loading and rendering a model of 1,000,000 triangles, generated here (a finely cut
//! sphere) and written once as OBJ and as binary STL to a temporary folder.
//! Also prints the peak memory of the binary rendering each file, next to the size of
//! the model's vertex and index data, and times that one-frame run as a whole process.

use std::hint::black_box;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use tty3d::{Camera, Framebuffer, Mesh, RenderOptions, Renderer};

#[path = "shared/process.rs"]
mod process;

/// 2 · 1000 · 500 = 1,000,000 triangles.
fn big_sphere() -> Mesh {
    let quads = tty3d::uv_sphere(1000, 501);
    let mut m = Mesh::new();
    for &p in quads.positions() {
        m.add_vertex(p).unwrap();
    }
    for f in quads.faces() {
        for k in 1..f.len() - 1 {
            m.add_face(&[f[0], f[k], f[k + 1]]).unwrap();
        }
    }
    assert_eq!(m.triangle_count(), 1_000_000);
    m
}

fn write_files(mesh: &Mesh) -> (PathBuf, PathBuf) {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("tty3d-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let obj = dir.join("sphere-1m.obj");
    let mut w = std::io::BufWriter::new(std::fs::File::create(&obj).unwrap());
    for p in mesh.positions() {
        writeln!(w, "v {} {} {}", p.x, p.y, p.z).unwrap();
    }
    for f in mesh.faces() {
        writeln!(w, "f {} {} {}", f[0] + 1, f[1] + 1, f[2] + 1).unwrap();
    }
    drop(w);
    let stl = dir.join("sphere-1m.stl");
    let mut w = std::io::BufWriter::new(std::fs::File::create(&stl).unwrap());
    w.write_all(&[0u8; 80]).unwrap();
    w.write_all(&(mesh.face_count() as u32).to_le_bytes())
        .unwrap();
    for f in mesh.faces() {
        w.write_all(&[0u8; 12]).unwrap();
        for &i in f {
            for c in mesh.positions()[i as usize].to_array() {
                w.write_all(&c.to_le_bytes()).unwrap();
            }
        }
        w.write_all(&[0, 0]).unwrap();
    }
    drop(w);
    (obj, stl)
}

/// `tty3d FILE --frame --size 200x60`, its frame thrown away, started as a user's shell
/// would start it ([`process::as_a_shell_runs`]).
fn one_frame_of(file: &Path) -> std::process::Command {
    let mut command = process::as_a_shell_runs(env!("CARGO_BIN_EXE_tty3d"));
    command
        .arg(file)
        .args(["--frame", "--size", "200x60"])
        .stdout(std::process::Stdio::null());
    command
}

/// Peak resident memory of [`one_frame_of`] `file`, in MiB.
#[allow(clippy::zombie_processes)] // reaped by wait4 below, which also gives its rusage
fn peak_memory_of_binary(file: &Path) -> f64 {
    let child = one_frame_of(file).spawn().unwrap();
    let mut status = 0;
    // SAFETY: wait4 on our own child fills `status` and the rusage struct it is given.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let pid = unsafe { libc::wait4(child.id() as i32, &mut status, 0, &mut usage) };
    assert_eq!(pid, child.id() as i32);
    assert_eq!(status, 0);
    usage.ru_maxrss as f64 / 1024.0
}

fn load_and_render(c: &mut Criterion) {
    let mesh = big_sphere();
    let (obj, stl) = write_files(&mesh);
    let data_mib =
        (mesh.positions().len() * 12 + mesh.triangle_count() * 12) as f64 / (1 << 20) as f64;
    let stl_peak = peak_memory_of_binary(&stl);
    let obj_peak = peak_memory_of_binary(&obj);
    println!(
        "1M triangles: vertex + index data {data_mib:.1} MiB; peak memory of a one-frame run: OBJ {obj_peak:.1} MiB ({:.2}x), binary STL {stl_peak:.1} MiB ({:.2}x)",
        obj_peak / data_mib,
        stl_peak / data_mib
    );

    let mut group = c.benchmark_group("1m-triangles");
    group.sample_size(10);
    group.bench_function("load/obj", |b| {
        b.iter(|| black_box(tty3d::load(&obj).unwrap().mesh.face_count()))
    });
    group.bench_function("load/stl-binary", |b| {
        b.iter(|| black_box(tty3d::load(&stl).unwrap().mesh.face_count()))
    });
    let mut fitted = mesh.clone();
    fitted.fit_to_unit_sphere();
    let camera = Camera {
        distance: Camera::framing_distance(1.0, Camera::DEFAULT_FOV, 200, 120),
        ..Camera::default()
    };
    let mut renderer = Renderer::new();
    let mut fb = Framebuffer::new(200, 120);
    let mut out = Vec::new();
    group.bench_function("render+encode/200x60", |b| {
        b.iter(|| {
            renderer.render(&fitted, &camera, &RenderOptions::default(), &mut fb);
            out.clear();
            tty3d::write_ansi(&fb, &mut out);
            black_box(out.len())
        })
    });
    let two = RenderOptions::default().with_threads(tty3d::Threads::new(2).expect("2 threads"));
    group.bench_function("render+encode/200x60/2-threads", |b| {
        b.iter(|| {
            renderer.render(&fitted, &camera, &two, &mut fb);
            out.clear();
            tty3d::write_ansi(&fb, &mut out);
            black_box(out.len())
        })
    });
    // A one-frame run as a whole process: its load is a first one, whose touches of fresh
    // memory the loops above do not pay.
    for (name, file) in [("obj", &obj), ("stl-binary", &stl)] {
        group.bench_function(format!("process/{name}-200x60"), |b| {
            b.iter(|| {
                assert!(one_frame_of(file).status().unwrap().success());
            })
        });
    }
    group.finish();
    let _ = std::fs::remove_dir_all(obj.parent().unwrap());
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(8)).warm_up_time(Duration::from_secs(1));
    targets = load_and_render
}
criterion_main!(benches);
