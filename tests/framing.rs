//! Framing that fills the box: one frame's view makes the model span at least 90% of the
//! frame's width or height, whichever limits, centred; a turntable keeps one distance.
//! Measured on the rendered frame, not trusted from the camera's maths.

use glam::Mat4;
use tty3d::{Camera, Framebuffer, Mesh, RenderOptions, Renderer};

use crate::common::shared_models;

/// The drawn pixels' bounds (left, top, right, bottom), inclusive.
fn drawn_bounds(fb: &Framebuffer) -> Option<(u32, u32, u32, u32)> {
    let mut b: Option<(u32, u32, u32, u32)> = None;
    for y in 0..fb.height() {
        for x in 0..fb.width() {
            if fb.pixel(x, y).is_some() {
                b = Some(match b {
                    None => (x, y, x, y),
                    Some((l, t, r, bt)) => (l.min(x), t.min(y), r.max(x), bt.max(y)),
                });
            }
        }
    }
    b
}

fn check_fills(name: &str, mesh: &Mesh, (w, h): (u32, u32)) {
    let mut blank = 0;
    for (yaw, pitch) in [
        (35.0, 25.0),
        (0.0, 0.0),
        (90.0, 10.0),
        (200.0, -40.0),
        (-60.0, 70.0),
    ] {
        let camera = Camera {
            yaw,
            pitch,
            ..Camera::default()
        }
        .filling(mesh.positions(), Mat4::IDENTITY, (w, h), 1.0)
        .unwrap_or_else(|| panic!("{name}: no view"));
        let mut fb = Framebuffer::new(w, h);
        Renderer::new().render(mesh, &camera, &RenderOptions::default(), &mut fb);
        let Some((l, t, r, b)) = drawn_bounds(&fb) else {
            // A flat model (alligator.obj is one) seen edge-on draws nothing: once at most.
            blank += 1;
            assert!(
                blank <= 1,
                "{name}: nothing drawn at yaw {yaw} pitch {pitch}"
            );
            continue;
        };
        let (span_x, span_y) = ((r - l + 1) as f32 / w as f32, (b - t + 1) as f32 / h as f32);
        assert!(
            span_x.max(span_y) >= 0.90,
            "{name} at yaw {yaw} pitch {pitch}: spans {span_x:.3} × {span_y:.3}\n{fb}"
        );
        assert!(
            span_x <= 1.0 && l > 0 && t > 0 && r + 1 < w && b + 1 < h,
            "{name}: clipped\n{fb}"
        );
        // Centred: the margins either side differ by a few pixels at most.
        let (ml, mr, mt, mb) = (l, w - 1 - r, t, h - 1 - b);
        assert!(
            ml.abs_diff(mr) <= 3 && mt.abs_diff(mb) <= 3,
            "{name} at yaw {yaw} pitch {pitch}: margins {ml} {mr} {mt} {mb}\n{fb}"
        );
    }
}

#[test]
fn one_frame_fills_the_limiting_dimension_for_every_built_in_and_model() {
    for name in tty3d::BUILTIN_NAMES {
        let mut mesh = tty3d::builtin(name).unwrap();
        mesh.fit_to_unit_sphere();
        check_fills(name, &mesh, (160, 96));
        check_fills(name, &mesh, (60, 80));
    }
    let Some(dir) = shared_models() else {
        return;
    };
    let mut seen = 0;
    for path in crate::common::shared_model_files(&dir) {
        let mut mesh = tty3d::load(&path).unwrap().mesh;
        mesh.fit_to_unit_sphere();
        check_fills(&path.display().to_string(), &mesh, (160, 96));
        seen += 1;
    }
    assert!(seen >= 14);
}

/// The turntable distance keeps the model inside the frame at every angle of the turn.
#[test]
fn a_turntable_never_clips_and_keeps_one_distance() {
    let Some(dir) = shared_models() else {
        return;
    };
    let mut mesh = tty3d::load(&dir.join("teapot.obj")).unwrap().mesh;
    mesh.fit_to_unit_sphere();
    let (w, h) = (120, 60);
    let start = Camera {
        pitch: 20.0,
        ..Camera::default()
    };
    let distance = start
        .turntable_distance(mesh.positions(), Mat4::IDENTITY, (w, h), 1.0)
        .unwrap();
    let mut closest = u32::MAX;
    for k in 0..73 {
        let camera = Camera {
            distance,
            yaw: k as f32 * 5.0 + 2.5,
            ..start
        };
        let mut fb = Framebuffer::new(w, h);
        Renderer::new().render(&mesh, &camera, &RenderOptions::default(), &mut fb);
        let (l, t, r, b) = drawn_bounds(&fb).unwrap();
        assert!(
            l > 0 && t > 0 && r + 1 < w && b + 1 < h,
            "clipped at yaw {}\n{fb}",
            camera.yaw
        );
        closest = closest.min(l).min(t).min(w - 1 - r).min(h - 1 - b);
    }
    // Tight: somewhere in the turn the model comes within the margin (2.5%) and a pixel
    // or two of an edge.
    assert!(closest <= (0.025 * h as f32) as u32 + 2, "{closest}");
}
