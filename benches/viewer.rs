//! The viewer's frames: a cube spinning at 90°/s drawn at 30 fps on 160x48 cells.
//! Prints the bytes per frame of full repaints and of diffs, then times render + diff,
//! in half blocks and in sextants (three times the pixels, more colours per cell).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use tty3d::{
    Camera, ColorDepth, Encoding, GlyphSet, Mesh, PixelAspect, Presenter, Quality, RenderOptions,
};

const COLS: u16 = 160;
const ROWS: u16 = 48;
/// 90°/s at 30 fps.
const DEG_PER_FRAME: f32 = 90.0 / 30.0;

struct Spinner {
    mesh: Mesh,
    camera: Camera,
    /// What the viewer draws through.
    presenter: Presenter,
    options: RenderOptions,
    out: Vec<u8>,
}

impl Spinner {
    fn new() -> Self {
        Spinner::in_set(GlyphSet::Half)
    }

    fn in_set(set: GlyphSet) -> Self {
        let mut mesh = tty3d::builtin("cube").expect("a built-in");
        mesh.fit_to_unit_sphere();
        let encoding = Encoding::new(set, ColorDepth::TrueColor, false);
        let (w, h) = encoding.pixels_for(COLS as u32, ROWS as u32);
        let aspect = set.pixel_aspect(2.0);
        Spinner {
            mesh,
            camera: Camera {
                distance: Camera::framing_distance_for_aspect(
                    1.0,
                    Camera::DEFAULT_FOV,
                    w,
                    h,
                    aspect,
                ),
                ..Camera::default()
            },
            presenter: Presenter::new(encoding),
            options: RenderOptions::default().with_pixel_aspect(PixelAspect(aspect)),
            out: Vec::new(),
        }
    }

    /// One frame of the spin; returns the bytes it wrote.
    fn frame(&mut self, full: bool) -> usize {
        self.frame_within(full, 0)
    }

    fn frame_within(&mut self, full: bool, tolerance: u8) -> usize {
        self.camera.yaw += DEG_PER_FRAME;
        let p = &mut self.presenter;
        p.render(&self.mesh, &self.camera, &self.options, (COLS, ROWS), ROWS);
        if full {
            p.invalidate();
        }
        self.out.clear();
        let n = p.plan(Quality::within(tolerance), &mut self.out);
        p.commit();
        n
    }
}

fn bytes_per_frame() {
    let frames = 120; // four turns of the clock at 30 fps
    let mut full = Spinner::new();
    let full_total: usize = (0..frames).map(|_| full.frame(true)).sum();
    let mut diff = Spinner::new();
    diff.frame(false); // the first frame is always whole
    let diff_total: usize = (0..frames).map(|_| diff.frame(false)).sum();
    let still = {
        let mut s = Spinner::new();
        s.frame(false);
        s.camera.yaw -= DEG_PER_FRAME; // the same view again
        s.frame(false)
    };
    let (f, d) = (full_total / frames, diff_total / frames);
    println!(
        "viewer bytes/frame, cube at 90°/s, 30 fps, {COLS}x{ROWS}: full repaint {f} B, diff {d} B ({:.1}% of full), still scene {still} B",
        100.0 * d as f64 / f as f64
    );
    for tolerance in [4, 8, 16] {
        let mut s = Spinner::new();
        s.frame(false);
        let total: usize = (0..frames).map(|_| s.frame_within(false, tolerance)).sum();
        let t = total / frames;
        println!(
            "  with --tolerance {tolerance}: {t} B ({:.1}% of full)",
            100.0 * t as f64 / f as f64
        );
    }
}

fn render_and_diff(c: &mut Criterion) {
    bytes_per_frame();
    let mut s = Spinner::new();
    s.frame(false);
    c.bench_function("viewer/cube-spin-160x48/render+diff", |b| {
        b.iter(|| black_box(s.frame(false)))
    });
    let mut s = Spinner::new();
    c.bench_function("viewer/cube-spin-160x48/render+full", |b| {
        b.iter(|| black_box(s.frame(true)))
    });
    let mut s = Spinner::in_set(GlyphSet::Sextant);
    let full = s.frame(true);
    let diff: usize = (0..30).map(|_| s.frame(false)).sum::<usize>() / 30;
    println!("viewer bytes/frame in sextants: full repaint {full} B, diff {diff} B");
    c.bench_function("viewer/cube-spin-160x48/sextant render+diff", |b| {
        b.iter(|| black_box(s.frame(false)))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3)).warm_up_time(Duration::from_secs(1));
    targets = render_and_diff
}
criterion_main!(benches);
