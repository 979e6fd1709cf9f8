//! A tty3d frame inside a ratatui layout: `cargo run --example ratatui --features ratatui`.
//!
//! The frame is a widget (`impl Widget for &Frame`) and goes wherever a layout puts it,
//! here 2 cells in from the left and 1 down, next to some text. The example draws into
//! ratatui's test backend and prints what the buffer holds, so it runs anywhere; in an
//! application the same `render_widget` call draws to the real terminal.

use ratatui_core::backend::TestBackend;
use ratatui_core::layout::Rect;
use ratatui_core::terminal::Terminal;
use ratatui_core::widgets::Widget;
use tty3d::{Camera, Frame, Output, RenderOptions};

fn main() {
    let mut terminal = Terminal::new(TestBackend::new(50, 14)).expect("a test terminal");
    let mesh = tty3d::builtin("torus").expect("a built-in");
    let output = Output::default();
    let frame = Frame::render(
        &mesh,
        &Camera::framing(&mesh, &output, 30, 12),
        &RenderOptions::default(),
        &output,
        30,
        12,
    );
    terminal
        .draw(|f| {
            "a torus".render(Rect::new(34, 1, 16, 1), f.buffer_mut());
            f.render_widget(&frame, Rect::new(2, 1, 30, 12));
        })
        .expect("drawn");
    for row in buffer_rows(terminal.backend().buffer()) {
        println!("{row}");
    }
}

/// The buffer's symbols, row by row.
fn buffer_rows(buf: &ratatui_core::buffer::Buffer) -> Vec<String> {
    (0..buf.area.height)
        .map(|y| {
            (0..buf.area.width)
                .map(|x| buf.cell((x, y)).map_or(" ", |c| c.symbol()).to_string())
                .collect()
        })
        .collect()
}

/// The widget puts every cell of the frame where the area says, with its colours, and
/// leaves the rest of the buffer alone.
#[test]
fn the_frame_lands_at_its_offset_with_its_colours() {
    use ratatui_core::buffer::Buffer;
    use ratatui_core::style::Color;
    let mesh = tty3d::builtin("cube").expect("a built-in");
    let output = Output::default();
    let frame = Frame::render(
        &mesh,
        &Camera::framing(&mesh, &output, 20, 8),
        &RenderOptions::default(),
        &output,
        20,
        8,
    );
    let mut buf = Buffer::empty(Rect::new(0, 0, 30, 12));
    (&frame).render(Rect::new(3, 2, 20, 8), &mut buf);
    let mut drawn = 0;
    for c in frame.cells() {
        let cell = buf.cell((3 + c.col, 2 + c.row)).expect("inside");
        assert_eq!(cell.symbol().chars().next(), Some(c.ch));
        let colour = |v: Option<tty3d::Rgb>| v.map_or(Color::Reset, |v| Color::Rgb(v.r, v.g, v.b));
        assert_eq!((cell.fg, cell.bg), (colour(c.fg), colour(c.bg)), "{c:?}");
        drawn += (c.ch != ' ' || c.bg.is_some()) as usize;
    }
    assert!(drawn > 20, "{drawn} cells drawn");
    // Outside the area: untouched.
    assert_eq!(buf.cell((0, 0)).unwrap().symbol(), " ");
    assert_eq!(buf.cell((25, 11)).unwrap().symbol(), " ");
    // A smaller area clips the frame.
    let mut small = Buffer::empty(Rect::new(0, 0, 30, 12));
    (&frame).render(Rect::new(0, 0, 5, 3), &mut small);
    assert!((0..30).all(|x| small.cell((x, 5)).unwrap().symbol() == " "));
}
