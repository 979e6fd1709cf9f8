//! The viewer run as a user runs it: the real binary in a pseudo-terminal, its screen
//! read by a real terminal parser.

use std::io::{Read, Write};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use portable_pty::{Child, CommandBuilder, MasterPty, PtySize, native_pty_system};

use crate::common::{decode_frame, decode_screen};

const PATIENCE: Duration = Duration::from_secs(15);

struct Viewer {
    master: Box<dyn MasterPty + Send>,
    writer: Box<dyn Write + Send>,
    child: Box<dyn Child + Send + Sync>,
    parser: Arc<Mutex<vt100::Parser>>,
    bytes: Arc<AtomicUsize>,
    /// Everything tty3d wrote, as written.
    raw: Arc<Mutex<Vec<u8>>>,
    /// While set, nothing is read from the terminal: a link that has stalled.
    stalled: Arc<std::sync::atomic::AtomicBool>,
}

fn size(cols: u16, rows: u16) -> PtySize {
    PtySize {
        rows,
        cols,
        pixel_width: 0,
        pixel_height: 0,
    }
}

impl Viewer {
    fn spawn(args: &[&str], cols: u16, rows: u16) -> Viewer {
        Viewer::spawn_sized(args, size(cols, rows))
    }

    /// [`Viewer::spawn`] in a terminal that may also tell its size in pixels.
    fn spawn_sized(args: &[&str], size: PtySize) -> Viewer {
        let (cols, rows) = (size.cols, size.rows);
        let pair = native_pty_system().openpty(size).expect("a pty");
        let mut cmd = CommandBuilder::new(env!("CARGO_BIN_EXE_tty3d"));
        cmd.args(args);
        cmd.env("TERM", "xterm-256color");
        let child = pair.slave.spawn_command(cmd).expect("spawn tty3d");
        drop(pair.slave); // so that the reader sees the end when tty3d exits
        let nz = |n: u16| std::num::NonZeroU16::new(n).unwrap();
        let parser = Arc::new(Mutex::new(vt100::Parser::new(nz(rows), nz(cols), 0)));
        let bytes = Arc::new(AtomicUsize::new(0));
        let raw = Arc::new(Mutex::new(Vec::new()));
        let stalled = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let mut reader = pair.master.try_clone_reader().unwrap();
        let (p, b, w, st) = (parser.clone(), bytes.clone(), raw.clone(), stalled.clone());
        std::thread::spawn(move || {
            let mut buf = [0u8; 8192];
            loop {
                while st.load(Ordering::SeqCst) {
                    std::thread::sleep(Duration::from_millis(5));
                }
                let Ok(n) = reader.read(&mut buf) else {
                    break;
                };
                if n == 0 {
                    break;
                }
                b.fetch_add(n, Ordering::SeqCst);
                w.lock().unwrap().extend_from_slice(&buf[..n]);
                p.lock().unwrap().process(&buf[..n]);
            }
        });
        let writer = pair.master.take_writer().unwrap();
        Viewer {
            master: pair.master,
            writer,
            child,
            parser,
            bytes,
            raw,
            stalled,
        }
    }

    fn send(&mut self, keys: &[u8]) {
        self.writer.write_all(keys).unwrap();
        self.writer.flush().unwrap();
    }

    fn screen<T>(&self, f: impl FnOnce(&vt100::Screen) -> T) -> T {
        f(self.parser.lock().unwrap().screen())
    }

    /// Waits until `pred` holds for the screen; panics with the screen after [`PATIENCE`].
    fn wait_for(&self, what: &str, pred: impl Fn(&vt100::Screen) -> bool) {
        let start = Instant::now();
        while start.elapsed() < PATIENCE {
            if self.screen(&pred) {
                return;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        panic!(
            "timed out waiting for {what}; screen:\n{}",
            self.screen(|s| s.contents())
        );
    }

    fn pid(&self) -> i32 {
        self.child.process_id().unwrap() as i32
    }

    fn signal(&self, sig: i32) {
        // SAFETY: kill(2) on our own child's pid.
        assert_eq!(unsafe { libc::kill(self.pid(), sig) }, 0);
    }

    /// Waits for tty3d to exit, then for its last output to reach the parser.
    fn wait_exit(&mut self) -> portable_pty::ExitStatus {
        let start = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                std::thread::sleep(Duration::from_millis(200));
                return status;
            }
            assert!(start.elapsed() < PATIENCE, "tty3d did not exit");
            std::thread::sleep(Duration::from_millis(20));
        }
    }

    /// Presses `p` then `q`, waits for a clean exit and returns the command printed.
    fn print_command_and_quit(&mut self) -> String {
        self.send(b"pq");
        assert!(self.wait_exit().success());
        let printed = self.screen(|s| s.contents());
        printed
            .lines()
            .find(|l| l.starts_with("tty3d "))
            .unwrap_or_else(|| panic!("no command in\n{printed}"))
            .to_string()
    }

    fn resize(&mut self, cols: u16, rows: u16) {
        self.parser.lock().unwrap().screen_mut().set_size(
            std::num::NonZeroU16::new(rows).unwrap(),
            std::num::NonZeroU16::new(cols).unwrap(),
        );
        self.master.resize(size(cols, rows)).unwrap();
    }
}

/// Something of the model is drawn: a half block, or a cell with a background colour.
fn shows_a_model(s: &vt100::Screen) -> bool {
    let (rows, cols) = (s.size().0.get(), s.size().1.get());
    (0..rows.saturating_sub(1)).any(|r| {
        (0..cols).any(|c| {
            let cell = s.cell(r, c).unwrap();
            matches!(cell.contents(), "▀" | "▄") || cell.bgcolor() != vt100::Color::Default
        })
    })
}

/// The picture's cells and colours (the status line left out), to tell frames apart.
fn picture(s: &vt100::Screen) -> Vec<String> {
    let (rows, cols) = (s.size().0.get(), s.size().1.get());
    (0..rows - 1)
        .map(|r| {
            (0..cols)
                .map(|c| format!("{:?}", s.cell(r, c).unwrap()))
                .collect()
        })
        .collect()
}

fn restored(s: &vt100::Screen) -> bool {
    !s.alternate_screen() && !s.hide_cursor()
}

#[test]
fn the_first_frame_shows_the_model_on_the_alternate_screen() {
    let mut v = Viewer::spawn(&["cube", "--spin", "0"], 80, 24);
    v.wait_for("the cube", shows_a_model);
    v.screen(|s| {
        assert!(s.alternate_screen());
        assert!(s.hide_cursor());
        assert!(
            s.contents().contains("cube │ 12 triangles │ solid"),
            "{}",
            s.contents()
        );
    });
    v.send(b"q");
    assert!(v.wait_exit().success());
}

#[test]
fn an_arrow_key_turns_the_model_and_q_gives_the_terminal_back() {
    let mut v = Viewer::spawn(&["cube", "--spin", "0"], 80, 24);
    v.wait_for("the cube", shows_a_model);
    let before = v.screen(picture);
    v.send(b"\x1b[D");
    v.wait_for("a turned cube", |s| picture(s) != before);
    assert!(v.screen(|s| s.contents().contains("yaw 30°")));
    v.send(b"q");
    let status = v.wait_exit();
    assert!(status.success(), "{status:?}");
    v.screen(|s| assert!(restored(s), "alternate screen or hidden cursor left behind"));
}

#[test]
fn esc_and_ctrl_c_quit_too() {
    for key in [&b"\x1b"[..], &b"\x03"[..]] {
        let mut v = Viewer::spawn(&["tetrahedron", "--spin", "0"], 60, 20);
        v.wait_for("the tetrahedron", shows_a_model);
        v.send(key);
        assert!(v.wait_exit().success(), "{key:?}");
        v.screen(|s| assert!(restored(s)));
    }
}

#[test]
fn sigterm_and_sighup_give_the_terminal_back() {
    for (sig, code) in [(libc::SIGTERM, 143), (libc::SIGHUP, 129)] {
        let mut v = Viewer::spawn(&["torus"], 80, 24);
        v.wait_for("the torus", shows_a_model);
        v.signal(sig);
        let status = v.wait_exit();
        assert_eq!(status.exit_code(), code, "{status:?}");
        v.screen(|s| {
            assert!(
                restored(s),
                "signal {sig} left the terminal in the viewer's modes"
            )
        });
    }
}

#[test]
fn a_resize_gives_a_frame_of_the_new_size() {
    let mut v = Viewer::spawn(&["sphere", "--spin", "0"], 60, 20);
    v.wait_for("the sphere", shows_a_model);
    v.resize(100, 30);
    v.wait_for("the status line on the new last row", |s| {
        s.contents_between(29, 0, 29, 100).contains("sphere │")
    });
    // The sphere is centred in the new picture: drawn around column 50, not 30.
    v.wait_for("a re-centred sphere", |s| {
        let row = 14;
        let drawn: Vec<u16> = (0..100)
            .filter(|&c| s.cell(row, c).unwrap().bgcolor() != vt100::Color::Default)
            .collect();
        drawn.first().is_some_and(|&a| {
            drawn
                .last()
                .is_some_and(|&b| (a + b) / 2 >= 45 && (a + b) / 2 <= 55)
        })
    });
    // Shrinking to one cell shows nothing and does not panic.
    v.resize(1, 1);
    std::thread::sleep(Duration::from_millis(300));
    v.resize(40, 12);
    v.wait_for("the sphere again", shows_a_model);
    v.send(b"q");
    assert!(v.wait_exit().success());
}

#[test]
fn a_still_scene_writes_nothing() {
    let mut v = Viewer::spawn(&["cube", "--spin", "0"], 80, 24);
    v.wait_for("the cube", shows_a_model);
    std::thread::sleep(Duration::from_millis(300));
    let before = v.bytes.load(Ordering::SeqCst);
    std::thread::sleep(Duration::from_secs(1));
    assert_eq!(
        v.bytes.load(Ordering::SeqCst),
        before,
        "bytes written while nothing moved"
    );
    v.send(b"q");
    assert!(v.wait_exit().success());
}

#[test]
fn a_spinning_scene_keeps_drawing() {
    let mut v = Viewer::spawn(&["cube", "--spin", "90"], 80, 24);
    v.wait_for("the cube", shows_a_model);
    let first = v.screen(picture);
    v.wait_for("the cube to turn by itself", |s| picture(s) != first);
    v.send(b" "); // stop
    v.send(b"q");
    assert!(v.wait_exit().success());
}

/// `p` prints, on exit, a one-frame command that draws exactly the picture on screen.
#[test]
fn p_prints_the_command_of_the_view_on_exit() {
    let (cols, rows) = (60u16, 20u16);
    let mut v = Viewer::spawn(&["cube", "--spin", "0", "--yaw", "10"], cols, rows);
    v.wait_for("the cube", shows_a_model);
    v.send(b"\x1b[C\x1b[C\x1b[A]");
    v.wait_for("the turned view", |s| {
        s.contents().contains("yaw 20°") && s.contents().contains("pitch 30°")
    });
    std::thread::sleep(Duration::from_millis(200));
    let shown = v.screen(|s| decode_screen(s, cols, rows - 1, 0));
    let line = v.print_command_and_quit();
    assert!(
        line.contains(&format!("--size {cols}x{}", rows - 1)),
        "{line}"
    );
    let args: Vec<&str> = line.split_whitespace().skip(1).collect();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tty3d"))
        .args(&args)
        .output()
        .unwrap();
    assert!(out.status.success());
    let frame = decode_frame(&String::from_utf8(out.stdout).unwrap(), cols, rows - 1);
    assert!(
        frame == shown,
        "the printed command draws another picture: {line}"
    );
}

/// The viewer takes the shape of a cell from the terminal's size in pixels, and
/// `--cell-aspect` when given wins over it (the `p` command shows which was used).
#[test]
fn the_cell_shape_comes_from_the_terminal_unless_given() {
    // 60x20 cells in 600x200 pixels: square cells.
    let square = PtySize {
        rows: 20,
        cols: 60,
        pixel_width: 600,
        pixel_height: 200,
    };
    let cases: [(&[&str], Option<&str>); 4] = [
        (&[], Some("--cell-aspect 1 ")),
        (&["--cell-aspect", "2.5"], Some("--cell-aspect 2.5 ")),
        (&["--cell-aspect", "2"], None),
        (&["--cell-aspect", "1"], Some("--cell-aspect 1 ")),
    ];
    for (extra, expected) in cases {
        let mut args = vec!["cube", "--spin", "0"];
        args.extend_from_slice(extra);
        let mut v = Viewer::spawn_sized(&args, square);
        v.wait_for("the cube", shows_a_model);
        let line = format!("{} ", v.print_command_and_quit());
        match expected {
            Some(flag) => assert!(line.contains(flag), "{extra:?}: {line}"),
            None => assert!(!line.contains("--cell-aspect"), "{extra:?}: {line}"),
        }
    }
}

/// Ctrl-Z gives the terminal back and stops; SIGCONT (what `fg` sends) takes it up again.
#[test]
fn ctrl_z_suspends_and_fg_resumes() {
    let mut v = Viewer::spawn(&["cube", "--spin", "0"], 80, 24);
    v.wait_for("the cube", shows_a_model);
    v.send(b"\x1a");
    v.wait_for("the main screen while suspended", restored);
    v.signal(libc::SIGCONT);
    v.wait_for("the viewer again", |s| {
        s.alternate_screen() && shows_a_model(s)
    });
    v.send(b"q");
    assert!(v.wait_exit().success());
    v.screen(|s| assert!(restored(s)));
}

/// Regression: a key pressed right after a resize was lost (crossterm's reader returned
/// the resize and, edge-triggered, missed the input that came with it), so `q` hung.
#[test]
fn a_key_right_after_a_resize_is_not_lost() {
    for _ in 0..5 {
        let mut v = Viewer::spawn(&["sphere", "--spin", "0"], 60, 20);
        v.wait_for("the sphere", shows_a_model);
        v.resize(100, 30);
        v.resize(1, 1);
        v.resize(40, 12);
        v.send(b"q");
        assert!(v.wait_exit().success());
    }
}

/// The viewer draws in the glyph set and colour depth it is given.
#[test]
fn the_viewer_draws_in_every_glyph_set() {
    for (set, color) in [
        ("quadrant", "256"),
        ("sextant", "16"),
        ("braille", "truecolor"),
        ("ascii", "none"),
    ] {
        let mut v = Viewer::spawn(
            &["torus", "--spin", "0", "--glyphs", set, "--color", color],
            60,
            20,
        );
        v.wait_for(set, |s| {
            (0..19).any(|r| s.contents_between(r, 0, r, 60).trim().len() > 5)
        });
        // The status line says what is drawn with, `auto` or not.
        v.wait_for("the status line", |s| {
            s.contents_between(19, 0, 19, 60)
                .contains(&format!("{set} {color}"))
        });
        v.screen(|s| {
            let indexed = (0..19).any(|r| {
                (0..60).any(|c| matches!(s.cell(r, c).unwrap().fgcolor(), vt100::Color::Idx(_)))
            });
            assert_eq!(indexed, color == "256" || color == "16", "{set} {color}");
        });
        v.send(b"q");
        assert!(v.wait_exit().success(), "{set}");
    }
}

/// Loading that takes longer than half a second shows its progress on a terminal's
/// stderr, and clears the line when done. Regression: a line longer than the terminal
/// (a long path) wrapped, and clearing it left its start on the screen.
#[test]
fn a_slow_load_shows_progress_on_a_terminal() {
    if !cfg!(debug_assertions) {
        // An optimised build loads any file a test can afford to write in under half a
        // second, so no progress would be shown: this test runs in `cargo test`'s build.
        eprintln!("a_slow_load_shows_progress_on_a_terminal: needs a debug build, skipped");
        return;
    }
    // A sphere of about 600,000 triangles as OBJ text: slow enough to load in a test build.
    let dir = std::env::temp_dir().join(format!("tty3d-progress-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("big.obj");
    let mut text = String::new();
    let sphere = tty3d::uv_sphere(600, 501);
    for p in sphere.positions() {
        text += &format!("v {} {} {}\n", p.x, p.y, p.z);
    }
    for f in sphere.faces() {
        text += "f";
        for i in f {
            text += &format!(" {}", i + 1);
        }
        text.push('\n');
    }
    std::fs::write(&path, text).unwrap();
    let started = std::time::Instant::now();
    let mut v = Viewer::spawn(
        &[
            path.to_str().unwrap(),
            "--frame",
            "--size",
            "20x6",
            "--color",
            "none",
        ],
        40,
        10,
    );
    assert!(v.wait_exit().success());
    assert!(
        started.elapsed().as_millis() > 700,
        "the load was too quick to test progress"
    );
    let raw = String::from_utf8_lossy(&v.raw.lock().unwrap()).into_owned();
    let shown = raw
        .find("tty3d: loading")
        .unwrap_or_else(|| panic!("no progress in {raw:?}"));
    assert!(raw[shown..].contains('%'));
    assert!(raw.contains("\r\x1b[K"), "the progress line is cleared");
    assert!(
        !v.screen(|s| s.contents()).contains("loading"),
        "and gone from the screen"
    );
    // When stderr is not a terminal, nothing is said.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tty3d"))
        .arg(&path)
        .args(["--frame", "--size", "20x6"])
        .output()
        .unwrap();
    assert!(out.status.success() && out.stderr.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A link that stops taking output: tty3d's writes wait instead of piling frames up, so
/// when the link comes back there is at most a buffer's worth to catch up, and a key is
/// still answered at once.
#[test]
fn a_stalled_link_does_not_pile_up_frames() {
    let mut v = Viewer::spawn(&["torus", "--spin", "180", "--fps", "60"], 120, 40);
    v.wait_for("the torus", shows_a_model);
    v.stalled.store(true, Ordering::SeqCst);
    std::thread::sleep(Duration::from_millis(1500));
    let before = v.bytes.load(Ordering::SeqCst);
    v.stalled.store(false, Ordering::SeqCst);
    std::thread::sleep(Duration::from_millis(150));
    let caught_up = v.bytes.load(Ordering::SeqCst) - before;
    // 1.5 s at 60 fps would be about 90 frames of this size (roughly 1.5 MB) if they queued.
    assert!(
        caught_up < 256 * 1024,
        "{caught_up} bytes came at once after the stall"
    );
    v.send(b"q");
    let asked = Instant::now();
    assert!(v.wait_exit().success());
    assert!(
        asked.elapsed() < Duration::from_secs(3),
        "q took {:?}",
        asked.elapsed()
    );
}
