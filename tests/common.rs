//! Helpers shared by the integration tests.

use std::path::PathBuf;

use tty3d::{Camera, Framebuffer, Mesh, Mode, RenderOptions, Renderer};

/// Where the tests write their files: a folder in the target directory that Cargo gives
/// integration tests, so that a run leaves nothing in the system's temporary folder.
pub fn scratch() -> PathBuf {
    PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
}

/// Renders `mesh` (fitted to the unit sphere) at `cols × rows` cells from (yaw, pitch),
/// framed as the binary frames it by default.
pub fn frame(mesh: &Mesh, cols: u32, rows: u32, yaw: f32, pitch: f32, mode: Mode) -> Framebuffer {
    let mut mesh = mesh.clone();
    mesh.fit_to_unit_sphere();
    let camera = Camera {
        distance: Camera::framing_distance(1.0, Camera::DEFAULT_FOV, cols, 2 * rows),
        yaw,
        pitch,
        ..Camera::default()
    };
    render_with(&mesh, &camera, cols, rows, mode)
}

/// Renders `mesh` as it is with `camera` at `cols × rows` cells.
pub fn render_with(mesh: &Mesh, camera: &Camera, cols: u32, rows: u32, mode: Mode) -> Framebuffer {
    let mut fb = Framebuffer::new(cols, 2 * rows);
    let options = RenderOptions::default().with_mode(mode);
    Renderer::new().render(mesh, camera, &options, &mut fb);
    fb
}

/// The ANSI form with the escape character shown as `\x1b`, one frame line per text line.
pub fn visible_ansi(fb: &Framebuffer) -> String {
    tty3d::to_ansi(fb).replace('\x1b', "\\x1b")
}

/// The shared real-world models folder, or `None` (with a note on stderr) when it is absent.
///
/// With `TTY3D_REQUIRE_SHARED_MODELS` set (as CI sets it where `../shared` is there), a
/// missing folder fails the test instead: a checkout whose models have moved must not
/// pass by testing nothing.
pub fn shared_models() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/models");
    if dir.is_dir() {
        Some(dir)
    } else if std::env::var_os("TTY3D_REQUIRE_SHARED_MODELS").is_some() {
        panic!(
            "{} is not here, and TTY3D_REQUIRE_SHARED_MODELS asks for it",
            dir.display()
        );
    } else {
        eprintln!("skipped: {} is not here", dir.display());
        None
    }
}

/// The model files of the shared folder that tty3d reads (by extension), sorted.
pub fn shared_model_files(dir: &std::path::Path) -> Vec<PathBuf> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| {
            let ext = p.extension().and_then(|e| e.to_str()).unwrap_or_default();
            tty3d::SUPPORTED_FORMATS.contains(&ext)
        })
        .collect();
    entries.sort();
    entries
}

/// The message of loading `path`, which must fail.
pub fn load_error(path: &std::path::Path) -> String {
    match tty3d::load(path) {
        Ok(l) => panic!(
            "{} loaded with {} faces",
            path.display(),
            l.mesh.face_count()
        ),
        Err(e) => e.to_string(),
    }
}

/// Writes `fb` as a PNG (each pixel 4×4, background dark grey) when `TTY3D_PNG_DIR` is set,
/// so that a person can look at what a test rendered.
pub fn maybe_png(fb: &Framebuffer, name: &str) {
    let Some(dir) = std::env::var_os("TTY3D_PNG_DIR") else {
        return;
    };
    let scale = 4;
    let (w, h) = (fb.width() * scale, fb.height() * scale);
    let mut raw = Vec::with_capacity(((w * 3 + 1) * h) as usize);
    for y in 0..h {
        raw.push(0); // filter: none
        for x in 0..w {
            let c = fb
                .pixel(x / scale, y / scale)
                .unwrap_or(tty3d::Rgb::new(24, 24, 24));
            raw.extend_from_slice(&[c.r, c.g, c.b]);
        }
    }
    let path = PathBuf::from(dir).join(format!("{name}.png"));
    std::fs::write(&path, png(w, h, &raw)).expect("write png");
}

/// A PNG of `w × h` RGB pixels (`rgb`, row by row), for textures made by tests.
pub fn png_image(w: u32, h: u32, rgb: &[u8]) -> Vec<u8> {
    let raw: Vec<u8> = rgb
        .chunks(3 * w as usize)
        .flat_map(|row| std::iter::once(0).chain(row.iter().copied()))
        .collect();
    png(w, h, &raw)
}

/// A minimal PNG: 8-bit RGB, zlib with stored (uncompressed) blocks.
fn png(w: u32, h: u32, raw: &[u8]) -> Vec<u8> {
    fn crc32(data: &[u8]) -> u32 {
        let mut c = !0u32;
        for &b in data {
            c ^= b as u32;
            for _ in 0..8 {
                c = if c & 1 != 0 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
        }
        !c
    }
    fn chunk(out: &mut Vec<u8>, kind: &[u8], data: &[u8]) {
        out.extend_from_slice(&(data.len() as u32).to_be_bytes());
        let start = out.len();
        out.extend_from_slice(kind);
        out.extend_from_slice(data);
        let crc = crc32(&out[start..]);
        out.extend_from_slice(&crc.to_be_bytes());
    }
    let mut ihdr = Vec::new();
    ihdr.extend_from_slice(&w.to_be_bytes());
    ihdr.extend_from_slice(&h.to_be_bytes());
    ihdr.extend_from_slice(&[8, 2, 0, 0, 0]);
    let mut z = vec![0x78, 0x01];
    let blocks: Vec<&[u8]> = raw.chunks(65535).collect();
    for (i, b) in blocks.iter().enumerate() {
        z.push((i + 1 == blocks.len()) as u8);
        z.extend_from_slice(&(b.len() as u16).to_le_bytes());
        z.extend_from_slice(&(!(b.len() as u16)).to_le_bytes());
        z.extend_from_slice(b);
    }
    let (mut a, mut b) = (1u32, 0u32);
    for &x in raw {
        a = (a + x as u32) % 65521;
        b = (b + a) % 65521;
    }
    z.extend_from_slice(&((b << 16) | a).to_be_bytes());
    let mut out = b"\x89PNG\r\n\x1a\n".to_vec();
    chunk(&mut out, b"IHDR", &ihdr);
    chunk(&mut out, b"IDAT", &z);
    chunk(&mut out, b"IEND", &[]);
    out
}

/// What a terminal shows in one cell, decoded back into its (top, bottom) pixels.
pub type DecodedCell = (Option<tty3d::Rgb>, Option<tty3d::Rgb>);

/// Feeds one-frame text to a real terminal parser (with the tty's `\n` → `\r\n`) and reads
/// every cell back as the two pixels its glyph and colours show.
pub fn decode_frame(ansi: &str, cols: u16, rows: u16) -> Vec<Vec<DecodedCell>> {
    let size = |n: u16| std::num::NonZeroU16::new(n).expect("non-zero size");
    // One spare row: the last newline moves the cursor below the frame without scrolling it away.
    let mut parser = vt100::Parser::new(size(rows + 1), size(cols), 0);
    parser.process(ansi.replace('\n', "\r\n").as_bytes());
    decode_screen(parser.screen(), cols, rows, 0)
}

/// Reads `rows` rows of `cols` cells, starting at screen row `first`, as pixel pairs.
pub fn decode_screen(
    screen: &vt100::Screen,
    cols: u16,
    rows: u16,
    first: u16,
) -> Vec<Vec<DecodedCell>> {
    let colour = parsed_colour;
    (first..first + rows)
        .map(|r| {
            (0..cols)
                .map(|c| {
                    let cell = screen.cell(r, c).expect("cell inside the screen");
                    let (fg, bg) = (colour(cell.fgcolor()), colour(cell.bgcolor()));
                    match cell.contents() {
                        "" | " " => (bg, bg),
                        "▀" => (fg, bg),
                        "▄" => (bg, fg),
                        other => panic!("unexpected glyph {other:?} at ({c}, {r})"),
                    }
                })
                .collect()
        })
        .collect()
}

/// The framebuffer's pixels as cells, for comparing with [`decode_frame`].
pub fn cells_of(fb: &Framebuffer) -> Vec<Vec<DecodedCell>> {
    (0..fb.height().div_ceil(2))
        .map(|r| {
            (0..fb.width())
                .map(|c| (fb.pixel(c, 2 * r), fb.pixel(c, 2 * r + 1)))
                .collect()
        })
        .collect()
}

/// The plain picture of `fb` inside a border, so that no editor or snapshot tool can trim
/// the spaces at the ends of lines or the blank rows at the bottom.
pub fn picture(fb: &Framebuffer) -> String {
    let bar = format!("+{}+\n", "-".repeat(fb.width() as usize));
    let mut s = bar.clone();
    for line in fb.to_string().lines() {
        s.push('|');
        s.push_str(line);
        s.push_str("|\n");
    }
    s + &bar
}

/// A colour as the parser holds it, back in RGB (palette entries as xterm shows them).
pub fn parsed_colour(c: vt100::Color) -> Option<tty3d::Rgb> {
    match c {
        vt100::Color::Default => None,
        vt100::Color::Rgb(r, g, b) => Some(tty3d::Rgb::new(r, g, b)),
        vt100::Color::Idx(i) => Some(tty3d::Rgb::from_xterm256(i)),
    }
}

/// One parsed cell as a [`tty3d::Cell`] of `set` (its canonical form, so that a glyph
/// and its inverse with swapped colours read the same).
pub fn parsed_cell(cell: &vt100::Cell, set: tty3d::GlyphSet) -> tty3d::Cell {
    let (fg, bg) = (parsed_colour(cell.fgcolor()), parsed_colour(cell.bgcolor()));
    let ch = cell.contents().chars().next().unwrap_or(' ');
    if ch == ' ' {
        return tty3d::Cell::glyph(tty3d::GlyphSet::Half, 0, None, bg);
    }
    match set.pattern_of(ch).filter(|_| set != tty3d::GlyphSet::Ascii) {
        Some(pattern) => tty3d::Cell::glyph(set, pattern, fg, bg),
        None => {
            assert_eq!(bg, None, "a character cell on a coloured background");
            tty3d::Cell::Char { ch, fg }
        }
    }
}

/// The whole screen (or its first `rows` rows) as cells of `set`.
pub fn parsed_grid(
    screen: &vt100::Screen,
    cols: u16,
    rows: u16,
    set: tty3d::GlyphSet,
) -> tty3d::CellGrid {
    let mut g = tty3d::CellGrid::new(cols, rows);
    for r in 0..rows {
        for c in 0..cols {
            g.set(
                c,
                r,
                parsed_cell(screen.cell(r, c).expect("cell inside the screen"), set),
            );
        }
    }
    g
}
