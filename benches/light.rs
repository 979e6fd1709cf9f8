//! Frame time at 200x60 cells on a 100,000-triangle sphere for each lighting mode and
//! anti-aliasing level (render + encode, buffers reused).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use tty3d::{
    Antialias, Camera, Framebuffer, Light, Lighting, RenderOptions, Renderer, Rgb, Shading,
};

fn modes(c: &mut Criterion) {
    let mut sphere = tty3d::uv_sphere(250, 201);
    sphere.compute_smooth_normals(40.0);
    let camera = Camera {
        distance: Camera::framing_distance(1.0, Camera::DEFAULT_FOV, 200, 120),
        ..Camera::default()
    };
    let smooth = Lighting::default().with_shading(Shading::Smooth);
    let cases = [
        ("flat", RenderOptions::default()),
        ("smooth", RenderOptions::default().with_lighting(smooth)),
        (
            "smooth+specular",
            RenderOptions::default()
                .with_lighting(smooth.with_specular(Some(0.5)).with_light(Light::Headlight)),
        ),
        (
            "flat aa2",
            RenderOptions::default().with_antialias(Antialias::new(2).unwrap()),
        ),
        (
            "flat aa4",
            RenderOptions::default().with_antialias(Antialias::new(4).unwrap()),
        ),
        (
            "smooth aa2 background",
            RenderOptions::default()
                .with_lighting(smooth)
                .with_antialias(Antialias::new(2).unwrap())
                .with_background(Some(Rgb::new(16, 16, 32))),
        ),
    ];
    let mut group = c.benchmark_group("sphere-100k-200x60");
    group.sample_size(20);
    for (name, options) in cases {
        let mut renderer = Renderer::new();
        let mut fb = Framebuffer::new(200, 120);
        let mut out = Vec::new();
        group.bench_function(name, |b| {
            b.iter(|| {
                renderer.render(&sphere, &camera, &options, &mut fb);
                out.clear();
                tty3d::write_ansi(&fb, &mut out);
                black_box(out.len())
            })
        });
    }
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(4)).warm_up_time(Duration::from_secs(1));
    targets = modes
}
criterion_main!(benches);
