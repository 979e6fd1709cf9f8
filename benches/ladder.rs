//! What each way of giving up colour accuracy saves on a spinning model: the measurement
//! behind the viewer's quality ladder (README, "The viewer over a slow link").
//!
//! The viewer's defaults (smooth shading, half blocks, truecolor) on 160x47 picture cells,
//! spinning at 20°/s and drawn at 15 frames a second (what a 64 KB/s link must carry);
//! for each candidate step: bytes a frame, and the per-channel error of what the screen
//! then shows against the exact frame (mean over the model's pixels, and the worst).
//! The figures are exact counts, the same on every machine; the timed part is the cost of
//! planning one frame at each rung, which the viewer pays for every rung it tries.

use std::hint::black_box;
use std::path::Path;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use tty3d::{
    Camera, Cell, CellGrid, ColorDepth, Encoding, Framebuffer, Lighting, Mesh, PixelAspect,
    Quality, Quantizer, RenderOptions, Renderer, Rgb, Screen, Shading,
};

const COLS: u16 = 160;
const ROWS: u16 = 47;

/// A model turning in front of the viewer's default camera, frame after frame.
struct Turntable {
    mesh: Mesh,
    camera: Camera,
    options: RenderOptions,
    renderer: Renderer,
    fb: Framebuffer,
    grid: CellGrid,
    encoding: Encoding,
}

impl Turntable {
    fn new(mut mesh: Mesh) -> Self {
        mesh.fit_to_unit_sphere();
        mesh.compute_smooth_normals(40.0);
        let encoding = Encoding::default();
        let (w, h) = encoding.pixels_for(COLS as u32, ROWS as u32);
        Turntable {
            mesh,
            camera: Camera {
                distance: Camera::framing_distance_for_aspect(1.0, Camera::DEFAULT_FOV, w, h, 1.0),
                ..Camera::default()
            },
            options: RenderOptions::default()
                .with_pixel_aspect(PixelAspect(1.0))
                .with_lighting(Lighting::default().with_shading(Shading::Smooth)),
            renderer: Renderer::new(),
            fb: Framebuffer::new(w, h),
            grid: CellGrid::new(COLS, ROWS),
            encoding,
        }
    }

    /// The exact frame last rendered.
    fn grid_now(&self) -> &CellGrid {
        &self.grid
    }

    /// Turns by `degrees` and renders the exact frame into the grid.
    fn turn(&mut self, degrees: f32) -> &CellGrid {
        self.camera.yaw += degrees;
        self.renderer
            .render(&self.mesh, &self.camera, &self.options, &mut self.fb);
        self.grid.put_frame(&self.fb, 0, &mut self.encoding);
        &self.grid
    }
}

/// Sums of per-channel differences between what is shown and the exact frame.
#[derive(Default)]
struct Error {
    sum: u64,
    channels: u64,
    worst: u8,
}

impl Error {
    fn add(&mut self, shown: &CellGrid, exact: &CellGrid) {
        for r in 0..exact.rows() {
            for c in 0..exact.cols() {
                let (s, e) = (shown.get(c, r), exact.get(c, r));
                for dy in 0..2 {
                    let (Some(a), Some(b)) = (s.pixel(0, dy), e.pixel(0, dy)) else {
                        continue;
                    };
                    for d in [a.r.abs_diff(b.r), a.g.abs_diff(b.g), a.b.abs_diff(b.b)] {
                        self.sum += d as u64;
                        self.worst = self.worst.max(d);
                    }
                    self.channels += 3;
                }
            }
        }
    }

    fn mean(&self) -> f64 {
        self.sum as f64 / self.channels.max(1) as f64
    }
}

/// Coarser colours, the other way to make neighbouring cells share their SGR: the
/// grid's colours are mapped before the screen sees them.
#[derive(Clone, Copy)]
enum Coarse {
    /// The frame's own colours.
    Exact,
    /// Each channel rounded to a multiple of this step.
    Levels(u8),
    /// The nearest xterm 256-colour palette entry, written as `38;5;n`.
    Palette,
}

/// `grid` with every colour mapped by `f`.
fn map_colours(grid: &CellGrid, into: &mut CellGrid, mut f: impl FnMut(Rgb) -> Rgb) {
    if into.cols() != grid.cols() || into.rows() != grid.rows() {
        into.resize(grid.cols(), grid.rows());
    }
    for r in 0..grid.rows() {
        for c in 0..grid.cols() {
            let cell = match grid.get(c, r) {
                Cell::Glyph {
                    set,
                    pattern,
                    fg,
                    bg,
                } => Cell::glyph(set, pattern, fg.map(&mut f), bg.map(&mut f)),
                Cell::Char { ch, fg } => Cell::Char {
                    ch,
                    fg: fg.map(&mut f),
                },
            };
            into.set(c, r, cell);
        }
    }
}

/// Bytes a frame and the error of a step over `frames` frames of a turn at `fps`.
fn measure(
    mesh: &Mesh,
    quality: Quality,
    coarse: Coarse,
    fps: f32,
    frames: usize,
) -> (usize, Error) {
    let mut t = Turntable::new(mesh.clone());
    let depth = match coarse {
        Coarse::Palette => ColorDepth::Ansi256,
        _ => ColorDepth::TrueColor,
    };
    let mut screen = Screen::with_depth(depth);
    let mut q = Quantizer::new(ColorDepth::Ansi256);
    let mut written = CellGrid::new(0, 0);
    let mut out = Vec::new();
    let (mut bytes, mut error) = (0, Error::default());
    for k in 0..=frames {
        out.clear();
        let exact = t.turn(if k == 0 { 0.0 } else { 20.0 / fps });
        match coarse {
            Coarse::Exact => written.clone_from(exact),
            Coarse::Levels(step) => {
                let step = step as u32;
                let round = |v: u8| ((v as u32 + step / 2) / step * step).min(255) as u8;
                map_colours(exact, &mut written, |c| {
                    Rgb::new(round(c.r), round(c.g), round(c.b))
                })
            }
            Coarse::Palette => map_colours(exact, &mut written, |c| q.nearest(c)),
        }
        // The first frame is a full repaint, as the viewer's is: exact.
        let n = screen.draw(
            &written,
            if k == 0 { Quality::EXACT } else { quality },
            &mut out,
        );
        if k > 0 {
            bytes += n;
            error.add(screen.shown(), t.grid_now());
        }
    }
    (bytes / frames, error)
}

/// The steps measured: each alone, then together.
fn candidates() -> Vec<(&'static str, Quality, Coarse)> {
    let q = |tolerance, reuse| Quality { tolerance, reuse };
    let e = Coarse::Exact;
    vec![
        ("exact", Quality::EXACT, e),
        ("tolerance 4", q(4, 0), e),
        ("tolerance 8", q(8, 0), e),
        ("tolerance 16", q(16, 0), e),
        ("tolerance 32", q(32, 0), e),
        ("reuse 1", q(0, 1), e),
        ("reuse 2", q(0, 2), e),
        ("reuse 3", q(0, 3), e),
        ("reuse 4", q(0, 4), e),
        ("reuse 6", q(0, 6), e),
        ("reuse 8", q(0, 8), e),
        ("reuse 12", q(0, 12), e),
        ("reuse 16", q(0, 16), e),
        ("reuse 24", q(0, 24), e),
        ("reuse 32", q(0, 32), e),
        ("reuse 48", q(0, 48), e),
        ("levels 8", Quality::EXACT, Coarse::Levels(8)),
        ("levels 16", Quality::EXACT, Coarse::Levels(16)),
        ("levels 32", Quality::EXACT, Coarse::Levels(32)),
        ("palette (256 colours)", Quality::EXACT, Coarse::Palette),
        ("tolerance 8 + reuse 4", q(8, 4), e),
        ("tolerance 16 + reuse 8", q(16, 8), e),
        ("levels 8 + reuse 4", q(0, 4), Coarse::Levels(8)),
        ("levels 16 + reuse 8", q(0, 8), Coarse::Levels(16)),
        ("levels 16 + reuse 16", q(0, 16), Coarse::Levels(16)),
        ("palette + reuse 16", q(0, 16), Coarse::Palette),
    ]
}

fn models() -> Vec<(String, Mesh)> {
    let mut models = vec![(
        "cube".to_string(),
        tty3d::builtin("cube").expect("a built-in"),
    )];
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models");
    for name in ["teapot.obj", "spot.obj"] {
        match tty3d::load(&shared.join(name)) {
            Ok(loaded) => models.push((name.to_string(), loaded.mesh)),
            Err(e) => eprintln!("skipped {name}: {e}"),
        }
    }
    models
}

fn table() {
    let fps = 15.0;
    let frames = 60;
    println!(
        "bytes a frame and per-channel error (mean / worst) against the exact frame, \
         smooth shading, {COLS}x{ROWS} cells, 20°/s at {fps} fps, {frames} frames"
    );
    let models = models();
    for (label, quality, coarse) in candidates() {
        let mut line = format!("{label:<24}");
        for (name, mesh) in &models {
            let (bytes, e) = measure(mesh, quality, coarse, fps, frames);
            line += &format!(" | {name} {bytes:>6} B {:>5.2} / {:>3}", e.mean(), e.worst);
        }
        println!("{line}");
    }
}

fn planning(c: &mut Criterion) {
    table();
    let mut t = Turntable::new(tty3d::builtin("cube").expect("a built-in"));
    let mut screen = Screen::new();
    let mut out = Vec::new();
    screen.draw(t.turn(0.0), Quality::EXACT, &mut out);
    let exact = t.turn(20.0 / 15.0).clone();
    for (label, quality) in [
        ("exact", Quality::EXACT),
        (
            "reuse 8",
            Quality {
                tolerance: 0,
                reuse: 8,
            },
        ),
    ] {
        c.bench_function(&format!("ladder/plan cube 160x47/{label}"), |b| {
            b.iter(|| {
                out.clear();
                black_box(screen.plan(&exact, quality, &mut out))
            })
        });
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = planning
}
criterion_main!(benches);
