//! A frame as a snapshot test, the way a library user writes one (`cargo test --example
//! snapshot`), and as a program that prints the frame (`cargo run --example snapshot`).
//!
//! The picture is one character a pixel inside a border, so a diff shows every pixel and
//! no blank row is trimmed; the escaped form shows the exact bytes, `ESC` as `␛`.

use tty3d::{Camera, Frame, Output, RenderOptions};

/// The built-in cube at 40 × 12 cells, framed as it is.
fn cube_frame() -> Frame {
    let mesh = tty3d::builtin("cube").expect("a built-in");
    let output = Output::default(); // half blocks, truecolor, 1:2 cells
    let camera = Camera::framing(&mesh, &output, 40, 12);
    Frame::render(&mesh, &camera, &RenderOptions::default(), &output, 40, 12)
}

#[test]
fn the_cube_looks_as_reviewed() {
    let frame = cube_frame();
    insta::assert_snapshot!("cube_picture", frame.picture());
    insta::assert_snapshot!("cube_escaped", frame.escaped());
}

fn main() {
    print!("{}", cube_frame().ansi());
}

/// The README shows this file's code as it is: the example a user copies is the one that
/// is tested.
#[test]
fn the_readme_shows_this_example_verbatim() {
    let this = include_str!("snapshot.rs");
    let code = &this[this.find("use tty3d::").unwrap()..this.find("/// The README shows").unwrap()];
    assert!(include_str!("../README.md").contains(code.trim_end()));
}
