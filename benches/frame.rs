//! Render + encode of one frame, as the one-frame path does it, with buffers reused
//! across iterations (as the viewer reuses them across frames).

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::measurement::WallTime;
use criterion::{BenchmarkGroup, BenchmarkId, Criterion, criterion_group, criterion_main};
use tty3d::{Camera, Framebuffer, Mesh, RenderOptions, Renderer, Threads};

#[path = "shared/process.rs"]
mod process;

fn fitted(mut mesh: Mesh) -> Mesh {
    mesh.fit_to_unit_sphere();
    mesh
}

/// The teapot of `../shared/models`, fitted; `None` (said on stderr) when it is not there.
fn teapot() -> Option<Mesh> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models/teapot.obj");
    match tty3d::load(&path) {
        Ok(loaded) => Some(fitted(loaded.mesh)),
        Err(e) => {
            eprintln!("skipped the teapot: {e}");
            None
        }
    }
}

/// Benchmarks `id` in `group`: `mesh` rendered with `options` at `cols × rows` cells
/// (framed as the unit sphere) and encoded, buffers reused across iterations.
fn render_and_encode(
    group: &mut BenchmarkGroup<'_, WallTime>,
    id: BenchmarkId,
    mesh: &Mesh,
    options: &RenderOptions,
    (cols, rows): (u32, u32),
) {
    let camera = Camera {
        distance: Camera::framing_distance(1.0, Camera::DEFAULT_FOV, cols, 2 * rows),
        ..Camera::default()
    };
    let mut renderer = Renderer::new();
    let mut fb = Framebuffer::new(cols, 2 * rows);
    let mut out = Vec::new();
    group.bench_function(id, |b| {
        b.iter(|| {
            renderer.render(mesh, &camera, options, &mut fb);
            out.clear();
            tty3d::write_ansi(&fb, &mut out);
            black_box(out.len())
        })
    });
}

fn bench_model(c: &mut Criterion, name: &str, mesh: &Mesh, sizes: &[(u32, u32)]) {
    let mut group = c.benchmark_group(format!("render+encode/{name}"));
    for &(cols, rows) in sizes {
        let id = BenchmarkId::from_parameter(format!("{cols}x{rows}"));
        render_and_encode(
            &mut group,
            id,
            mesh,
            &RenderOptions::default(),
            (cols, rows),
        );
    }
    group.finish();
}

fn frames(c: &mut Criterion) {
    let sizes = [(80, 24), (200, 60), (400, 120)];
    bench_model(
        c,
        "cube",
        &fitted(tty3d::builtin("cube").expect("a built-in")),
        &sizes,
    );
    // 2 · 250 · 200 = 100,000 triangles.
    let sphere = tty3d::uv_sphere(250, 201);
    assert!(sphere.triangle_count() >= 100_000);
    bench_model(c, "sphere-100k", &sphere, &sizes);
    if let Some(teapot) = teapot() {
        bench_model(c, "teapot", &teapot, &[(160, 48)]);
    }
}

/// The 100,000-triangle sphere at 200x60 drawn by 1, 2 and 3 threads, and the teapot
/// (6,320 faces) at 160x48 by 1 and 2 (the same frames).
fn threads(c: &mut Criterion) {
    let sphere = tty3d::uv_sphere(250, 201);
    let teapot = teapot();
    let scenes = [
        ("sphere-100k/200x60", Some(sphere), (200, 60), 3),
        ("teapot/160x48", teapot, (160, 48), 2),
    ];
    for (name, mesh, size, most) in scenes {
        let Some(mesh) = mesh else { continue };
        let mut group = c.benchmark_group(format!("threads/{name}"));
        for n in 1..=most {
            let options = RenderOptions::default().with_threads(Threads::new(n).expect("1 to 3"));
            let id = BenchmarkId::from_parameter(n);
            render_and_encode(&mut group, id, &mesh, &options, size);
        }
        group.finish();
    }
}

/// The viewer's case: frames 5 ms apart (only the frame timed), so that the workers
/// sleep between them; the teapot at 160x48 and the 100,000-triangle sphere at 200x60,
/// by 1 and 2 threads.
fn paced(c: &mut Criterion) {
    let teapot = teapot();
    let sphere = Some(tty3d::uv_sphere(250, 201));
    for (name, mesh, (cols, rows)) in [
        ("teapot/160x48", teapot, (160, 48)),
        ("sphere-100k/200x60", sphere, (200, 60)),
    ] {
        let Some(mesh) = mesh else { continue };
        let mut group = c.benchmark_group(format!("paced/{name}"));
        group
            .sample_size(10)
            .warm_up_time(Duration::from_millis(20))
            .measurement_time(Duration::from_millis(500));
        let camera = Camera {
            distance: Camera::framing_distance(1.0, Camera::DEFAULT_FOV, cols, 2 * rows),
            ..Camera::default()
        };
        for n in [1, 2] {
            let options = RenderOptions::default().with_threads(Threads::new(n).expect("1 or 2"));
            let mut renderer = Renderer::new();
            let mut fb = Framebuffer::new(cols, 2 * rows);
            let mut out = Vec::new();
            group.bench_function(BenchmarkId::from_parameter(n), |b| {
                b.iter_custom(|iters| {
                    let mut busy = Duration::ZERO;
                    for _ in 0..iters {
                        std::thread::sleep(Duration::from_millis(5));
                        let start = std::time::Instant::now();
                        renderer.render(&mesh, &camera, &options, &mut fb);
                        out.clear();
                        tty3d::write_ansi(&fb, &mut out);
                        black_box(out.len());
                        busy += start.elapsed();
                    }
                    busy
                })
            });
        }
        group.finish();
    }
}

/// The whole binary, process start to exit, printing one cube frame at 160x48 to a pipe.
fn one_frame_process(c: &mut Criterion) {
    c.bench_function("process/cube-160x48", |b| {
        b.iter(|| {
            let out = tty3d_command()
                .args(["cube", "--frame", "--size", "160x48"])
                .output()
                .expect("run tty3d");
            assert!(out.status.success());
            black_box(out.stdout.len())
        })
    });
}

/// A file-manager preview: one frame of a real scan at 70x30, process start to exit.
fn preview_process(c: &mut Criterion) {
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models");
    for name in ["stanford-bunny.obj", "igea.ply"] {
        let path = models.join(name);
        if !path.is_file() {
            eprintln!("skipped {name}: {} is not here", models.display());
            continue;
        }
        c.bench_function(&format!("process/preview-70x30/{name}"), |b| {
            b.iter(|| {
                let out = tty3d_command()
                    .arg(&path)
                    .args(["--frame", "--size", "70x30"])
                    .output()
                    .expect("run tty3d");
                assert!(out.status.success());
                black_box(out.stdout.len())
            })
        });
    }
}

/// A command to run the binary as a user's shell would ([`process::as_a_shell_runs`]):
/// this build's, or the one `TTY3D_BIN` names (an older build, to time both by the same
/// launcher in one sitting).
fn tty3d_command() -> std::process::Command {
    let exe = std::env::var_os("TTY3D_BIN").unwrap_or_else(|| env!("CARGO_BIN_EXE_tty3d").into());
    process::as_a_shell_runs(exe)
}

/// One frame at 160x48 as a whole process, by the CPU time it takes (user + system, as
/// the kernel counts it for the process from its exec to its exit), for the issue's
/// one-frame targets: criterion's "time" here is CPU time a run. Started as Rust starts
/// a command (posix_spawn, a vfork): a launcher that forks a big process instead, such
/// as Python's `os.fork`, has its child tear down a copy of that process's memory at
/// exec, which is counted as the child's, about 1.5 ms more a run on the AMD VM.
#[cfg(unix)]
fn one_frame_cpu(c: &mut Criterion) {
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models");
    let mut group = c.benchmark_group("process-cpu/160x48");
    for name in ["cube", "stanford-bunny.obj", "igea.ply"] {
        let model = if name == "cube" {
            name.into()
        } else {
            models.join(name)
        };
        if name != "cube" && !model.is_file() {
            eprintln!("skipped {name}: {} is not here", models.display());
            continue;
        }
        group.bench_function(name, |b| {
            b.iter_custom(|runs| {
                let before = process::children_cpu();
                for _ in 0..runs {
                    let status = tty3d_command()
                        .arg(&model)
                        .args(["--frame", "--size", "160x48"])
                        .stdout(std::process::Stdio::null())
                        .status()
                        .expect("run tty3d");
                    assert!(status.success());
                }
                process::children_cpu() - before
            })
        });
    }
    group.finish();
}

#[cfg(not(unix))]
fn one_frame_cpu(_: &mut Criterion) {}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = frames, threads, paced, one_frame_process, preview_process, one_frame_cpu
}
criterion_main!(benches);
