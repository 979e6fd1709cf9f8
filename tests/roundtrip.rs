//! The ANSI text, decoded by a real terminal parser, gives back exactly the framebuffer's pixels.

use proptest::prelude::*;
use tty3d::{Framebuffer, Mode, Rgb};

use crate::common::{cells_of, decode_frame, frame};

fn assert_round_trip(fb: &Framebuffer) {
    let ansi = tty3d::to_ansi(fb);
    let (cols, rows) = (fb.width() as u16, fb.height().div_ceil(2) as u16);
    assert_eq!(decode_frame(&ansi, cols, rows), cells_of(fb), "{fb}");
}

#[test]
fn every_builtin_in_both_modes_decodes_to_its_pixels() {
    for name in tty3d::BUILTIN_NAMES {
        for mode in [Mode::Solid, Mode::Wireframe] {
            let fb = frame(&tty3d::builtin(name).unwrap(), 60, 20, 40.0, 30.0, mode);
            assert_round_trip(&fb);
        }
    }
}

proptest! {
    /// Random pixels from a small palette, so that neighbouring cells share colours often
    /// and every branch of the minimal-SGR choice is taken.
    #[test]
    fn random_frames_decode_to_their_pixels(
        (w, h, pixels) in (1u32..12, 1u32..9).prop_flat_map(|(w, h)| {
            (Just(w), Just(h), prop::collection::vec(prop::option::of(0u8..4), (w * h) as usize))
        })
    ) {
        let palette = [Rgb::new(0, 0, 0), Rgb::new(255, 255, 255), Rgb::new(10, 200, 30), Rgb::new(7, 8, 9)];
        let mut fb = Framebuffer::new(w, h);
        for (i, p) in pixels.iter().enumerate() {
            fb.set_pixel(i as u32 % w, i as u32 / w, p.map(|k| palette[k as usize]));
        }
        assert_round_trip(&fb);
    }
}
