//! Encoding one 200x60 frame in every glyph set and colour depth (the rendered sphere,
//! buffers reused), and the bytes each frame takes; then the smooth-shaded sphere,
//! dithered, in 256 colours: the frame with the most distinct colours to map.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use tty3d::{
    Camera, ColorDepth, Encoding, Framebuffer, GlyphSet, PixelAspect, RenderOptions, Renderer,
};

const COLS: u32 = 200;
const ROWS: u32 = 60;

fn frame_for(set: GlyphSet) -> Framebuffer {
    frame_shaded(set, tty3d::Shading::Flat)
}

fn frame_shaded(set: GlyphSet, shading: tty3d::Shading) -> Framebuffer {
    let mut mesh = tty3d::uv_sphere(64, 32);
    if shading == tty3d::Shading::Smooth {
        mesh.compute_smooth_normals(40.0);
    }
    let (w, h) = set.cell_size();
    let aspect = set.pixel_aspect(2.0);
    let camera = Camera {
        distance: Camera::framing_distance_for_aspect(
            1.0,
            Camera::DEFAULT_FOV,
            COLS * w,
            ROWS * h,
            aspect,
        ),
        ..Camera::default()
    };
    let mut fb = Framebuffer::new(COLS * w, ROWS * h);
    let options = RenderOptions::default()
        .with_pixel_aspect(PixelAspect(aspect))
        .with_lighting(tty3d::Lighting::default().with_shading(shading));
    Renderer::new().render(&mesh, &camera, &options, &mut fb);
    fb
}

/// How many cells of `fb` hold one, two, and three or more distinct pixel colours.
fn colours_per_cell(fb: &Framebuffer, set: GlyphSet) -> [usize; 3] {
    let (w, h) = set.cell_size();
    let mut counts = [0; 3];
    let mut seen = Vec::with_capacity(8);
    for row in 0..fb.height().div_ceil(h) {
        for col in 0..fb.width().div_ceil(w) {
            seen.clear();
            for dy in 0..h {
                for dx in 0..w {
                    let p = fb.pixel(col * w + dx, row * h + dy);
                    if !seen.contains(&p) {
                        seen.push(p);
                    }
                }
            }
            counts[seen.len().min(3) - 1] += 1;
        }
    }
    counts
}

fn encode(c: &mut Criterion) {
    let mut group = c.benchmark_group("encode-200x60");
    let sets = [
        GlyphSet::Half,
        GlyphSet::Quadrant,
        GlyphSet::Sextant,
        GlyphSet::Braille,
        GlyphSet::Ascii,
    ];
    let depths = [
        ("truecolor", ColorDepth::TrueColor),
        ("256", ColorDepth::Ansi256),
        ("16", ColorDepth::Ansi16),
        ("none", ColorDepth::None),
    ];
    for set in sets {
        let fb = frame_for(set);
        if matches!(set, GlyphSet::Quadrant | GlyphSet::Sextant) {
            let [one, two, more] = colours_per_cell(&fb, set);
            let all = (one + two + more) as f64 / 100.0;
            println!(
                "{set:?} cells of one / two / three or more colours: {:.1}% / {:.1}% / {:.1}%",
                one as f64 / all,
                two as f64 / all,
                more as f64 / all
            );
        }
        for (name, depth) in depths {
            if depth == ColorDepth::None && set != GlyphSet::Ascii {
                continue; // without colour every set is the ASCII ramp
            }
            let bytes = bench_encoding(&mut group, &fb, Encoding::new(set, depth, false), name);
            println!("bytes per frame, {set:?} {name}: {bytes}");
        }
    }
    for set in [GlyphSet::Half, GlyphSet::Sextant] {
        let fb = frame_shaded(set, tty3d::Shading::Smooth);
        let enc = Encoding::new(set, ColorDepth::Ansi256, true);
        bench_encoding(&mut group, &fb, enc, "256 dithered smooth");
    }
    group.finish();
}

/// Times `Encoding::encode_into` of `fb` with `enc` (buffers reused) as `SET/name`; returns the
/// bytes of one frame.
fn bench_encoding(
    group: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    fb: &Framebuffer,
    mut enc: Encoding,
    name: &str,
) -> usize {
    let mut out = Vec::new();
    enc.encode_into(fb, &mut out);
    let bytes = out.len();
    let id = BenchmarkId::new(format!("{:?}", enc.glyphs()), name);
    group.bench_function(id, |b| {
        b.iter(|| {
            out.clear();
            enc.encode_into(fb, &mut out);
            black_box(out.len())
        })
    });
    bytes
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(2)).warm_up_time(Duration::from_millis(500));
    targets = encode
}
criterion_main!(benches);
