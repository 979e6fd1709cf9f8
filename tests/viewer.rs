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
    writer: Shared,
    child: Box<dyn Child + Send + Sync>,
    parser: Arc<Mutex<vt100::Parser>>,
    bytes: Arc<AtomicUsize>,
    /// Everything tty3d wrote, as written.
    raw: Arc<Mutex<Vec<u8>>>,
    /// While set, nothing is read from the terminal: a link that has stalled.
    stalled: Arc<std::sync::atomic::AtomicBool>,
    /// How the terminal answers status reports, and what it has seen of them.
    answers: Arc<Mutex<Answering>>,
}

/// How the terminal answers a status report (`ESC [ 5 n`).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Answers {
    /// At once, as a local terminal does.
    AtOnce,
    /// Never: a terminal without status reports.
    Never,
    /// After this long, each.
    After(Duration),
    /// In two writes this far apart, cut after this many bytes (as a slow link may).
    Split(usize, Duration),
}

/// The terminal's side of the questions and answers.
#[derive(Debug)]
struct Answering {
    how: Answers,
    /// Questions seen, and answers written back.
    asked: usize,
    answered: usize,
    /// Of the questions seen, those that ended a frame (the one right after a frame).
    frame_ends: Vec<usize>,
    /// The most frames seen unanswered when a new frame began.
    most_unanswered: usize,
}

const QUESTION: &[u8] = b"\x1b[5n";
const ANSWER: &[u8] = b"\x1b[0n";
const FRAME_START: &[u8] = b"\x1b[?2026h";
const FRAME_END: &[u8] = b"\x1b[?2026l";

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
        Viewer::spawn_with(args, size, Answers::AtOnce, &[])
    }

    /// [`Viewer::spawn_sized`] with a terminal that answers status reports `how`, and
    /// more environment.
    fn spawn_with(args: &[&str], size: PtySize, how: Answers, env: &[(&str, &str)]) -> Viewer {
        let (cols, rows) = (size.cols, size.rows);
        let pair = native_pty_system().openpty(size).expect("a pty");
        let mut cmd = CommandBuilder::new(env!("CARGO_BIN_EXE_tty3d"));
        cmd.args(args);
        cmd.env("TERM", "xterm-256color");
        for (k, v) in env {
            cmd.env(k, v);
        }
        let child = pair.slave.spawn_command(cmd).expect("spawn tty3d");
        drop(pair.slave); // so that the reader sees the end when tty3d exits
        let nz = |n: u16| std::num::NonZeroU16::new(n).unwrap();
        let parser = Arc::new(Mutex::new(vt100::Parser::new(nz(rows), nz(cols), 0)));
        let bytes = Arc::new(AtomicUsize::new(0));
        let raw = Arc::new(Mutex::new(Vec::new()));
        let stalled = Arc::new(std::sync::atomic::AtomicBool::new(false));
        let writer = Arc::new(Mutex::new(pair.master.take_writer().unwrap()));
        let answers = Arc::new(Mutex::new(Answering {
            how,
            asked: 0,
            answered: 0,
            frame_ends: Vec::new(),
            most_unanswered: 0,
        }));
        let mut reader = pair.master.try_clone_reader().unwrap();
        let (p, b, w, st) = (parser.clone(), bytes.clone(), raw.clone(), stalled.clone());
        let a = answers.clone();
        // Answers go back one after another, as a terminal writes them.
        let (questions, asked) = std::sync::mpsc::channel::<Instant>();
        let (to, counts) = (writer.clone(), answers.clone());
        std::thread::spawn(move || {
            for at in asked {
                let how = counts.lock().unwrap().how;
                answer(&to, &counts, how, at);
            }
        });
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
                let mut raw = w.lock().unwrap();
                let from = raw.len();
                raw.extend_from_slice(&buf[..n]);
                p.lock().unwrap().process(&buf[..n]);
                // The markers that end in what just came (a marker may straddle reads).
                for end in from + 1..=raw.len() {
                    let seen = &raw[..end];
                    let mut answering = a.lock().unwrap();
                    if seen.ends_with(FRAME_START) {
                        let unanswered = answering
                            .frame_ends
                            .iter()
                            .filter(|&&q| q >= answering.answered)
                            .count();
                        answering.most_unanswered = answering.most_unanswered.max(unanswered);
                    } else if seen.ends_with(QUESTION) {
                        let q = answering.asked;
                        answering.asked += 1;
                        if seen[..end - QUESTION.len()].ends_with(FRAME_END) {
                            answering.frame_ends.push(q);
                        }
                        drop(answering);
                        let _ = questions.send(Instant::now());
                    }
                }
            }
        });
        Viewer {
            master: pair.master,
            writer,
            child,
            parser,
            bytes,
            raw,
            stalled,
            answers,
        }
    }

    fn send(&mut self, keys: &[u8]) {
        let mut w = self.writer.lock().unwrap();
        w.write_all(keys).unwrap();
        w.flush().unwrap();
    }

    /// Sends `parts` with `gap` between them, as a link that cuts one key's bytes
    /// does: the terminal wrote them whole, so no answer to a status report can come
    /// between them (the answers wait on the same writer). Returns how long the cut
    /// took, which a busy machine may stretch past `gap`.
    fn send_cut(&mut self, parts: &[&[u8]], gap: Duration) -> Duration {
        let mut w = self.writer.lock().unwrap();
        let start = Instant::now();
        for (i, part) in parts.iter().enumerate() {
            if i > 0 {
                std::thread::sleep(gap);
            }
            w.write_all(part).unwrap();
            w.flush().unwrap();
        }
        start.elapsed()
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

    /// Whether the terminal is in cooked mode (lines, echo, signals from keys).
    fn cooked(&self) -> bool {
        let fd = self.master.as_raw_fd().expect("a pty on unix");
        // SAFETY: a zeroed termios is filled in by tcgetattr on a valid descriptor.
        let mut t: libc::termios = unsafe { std::mem::zeroed() };
        assert_eq!(unsafe { libc::tcgetattr(fd, &mut t) }, 0);
        let want = libc::ICANON | libc::ECHO | libc::ISIG;
        t.c_lflag & want == want
    }

    /// Everything written so far, as text.
    fn raw_text(&self) -> String {
        String::from_utf8_lossy(&self.raw.lock().unwrap()).into_owned()
    }

    /// Waits until nothing has been written for half a second.
    fn wait_quiet(&self) {
        let start = Instant::now();
        let mut last = self.bytes.load(Ordering::SeqCst);
        let mut since = Instant::now();
        while since.elapsed() < Duration::from_millis(500) {
            assert!(start.elapsed() < PATIENCE, "the viewer never went quiet");
            std::thread::sleep(Duration::from_millis(20));
            let now = self.bytes.load(Ordering::SeqCst);
            if now != last {
                (last, since) = (now, Instant::now());
            }
        }
    }

    fn resize(&mut self, cols: u16, rows: u16) {
        self.parser.lock().unwrap().screen_mut().set_size(
            std::num::NonZeroU16::new(rows).unwrap(),
            std::num::NonZeroU16::new(cols).unwrap(),
        );
        self.master.resize(size(cols, rows)).unwrap();
    }
}

/// The writing end of the pseudo-terminal, shared by keys and answers.
type Shared = Arc<Mutex<Box<dyn Write + Send>>>;

/// Writes the answer to a question seen `at` as `how` says, and counts it as it is
/// written: under the lock that the frame check takes, so that no frame can be seen
/// between an answer's last byte and its count.
fn answer(to: &Shared, counts: &Arc<Mutex<Answering>>, how: Answers, at: Instant) {
    fn write(w: &mut Box<dyn Write + Send>, bytes: &[u8]) {
        let _ = w.write_all(bytes).and_then(|()| w.flush());
    }
    let rest = match how {
        Answers::Never => return,
        Answers::AtOnce => ANSWER,
        Answers::After(wait) => {
            std::thread::sleep((at + wait).saturating_duration_since(Instant::now()));
            ANSWER
        }
        Answers::Split(cut, _) => &ANSWER[cut..],
    };
    let mut w = to.lock().unwrap();
    if let Answers::Split(cut, wait) = how {
        // Cut by the link, but whole in the stream: keys typed meanwhile wait on the
        // lock and come after the answer, as they would from a real terminal.
        write(&mut w, &ANSWER[..cut]);
        std::thread::sleep(wait);
    }
    let mut c = counts.lock().unwrap();
    write(&mut w, rest);
    c.answered += 1;
}

/// The frame that a command printed by `p` draws, decoded cell by cell.
fn printed_frame(line: &str, cols: u16, rows: u16) -> Vec<Vec<crate::common::DecodedCell>> {
    let args: Vec<&str> = line.split_whitespace().skip(1).collect();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tty3d"))
        .args(&args)
        .output()
        .unwrap();
    assert!(out.status.success(), "{line}");
    decode_frame(&String::from_utf8(out.stdout).unwrap(), cols, rows)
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

/// Every signal whose default action ends the process gives the terminal back first
/// (main screen, cursor, cooked mode), then ends the process as that signal would: the
/// parent sees the death by the signal. Regression: SIGQUIT, SIGUSR1 and SIGALRM left
/// the alternate screen on and the cursor hidden.
#[test]
fn every_terminating_signal_gives_the_terminal_back_then_ends_as_it_would() {
    let signals = [
        libc::SIGTERM,
        libc::SIGHUP,
        libc::SIGINT,
        libc::SIGQUIT,
        libc::SIGUSR1,
        libc::SIGUSR2,
        libc::SIGALRM,
        libc::SIGPROF,
    ];
    for sig in signals {
        // SAFETY: strsignal returns a static, NUL-terminated description.
        let name = unsafe { std::ffi::CStr::from_ptr(libc::strsignal(sig)) }
            .to_string_lossy()
            .into_owned();
        let mut v = Viewer::spawn(&["torus"], 80, 24);
        v.wait_for("the torus", shows_a_model);
        assert!(!v.cooked(), "the viewer runs in raw mode");
        v.signal(sig);
        let status = v.wait_exit();
        assert_eq!(status.signal(), Some(name.as_str()), "{sig}: {status:?}");
        v.screen(|s| {
            assert!(
                restored(s),
                "{name} left the terminal in the viewer's modes"
            )
        });
        assert!(v.cooked(), "{name} left the terminal in raw mode");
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
    assert!(
        printed_frame(&line, cols, rows - 1) == shown,
        "the printed command draws another picture: {line}"
    );
}

/// `p` repeats the link flags, which the viewer opened with: `--quality exact` and
/// `--max-rate` (here without a slow link: every frame exact, nothing else changes).
#[test]
fn p_repeats_the_link_flags() {
    let mut v = Viewer::spawn(
        &[
            "cube",
            "--spin",
            "0",
            "--quality",
            "exact",
            "--max-rate",
            "1000000",
        ],
        60,
        20,
    );
    v.wait_for("the cube", shows_a_model);
    let line = v.print_command_and_quit();
    assert!(
        line.ends_with(" --max-rate 1000000 --quality exact"),
        "{line}"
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
    // A sphere of about 1,100,000 triangles as OBJ text: slow enough to load in a test
    // build, with room to spare (600,000 took 0.87 s once the OBJ reader got faster, near
    // the 0.7 s this test needs to be a test).
    let dir = crate::common::scratch().join(format!("tty3d-progress-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("big.obj");
    let mut text = String::new();
    let sphere = tty3d::uv_sphere(800, 701);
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

/// The status line, the last row.
fn status(s: &vt100::Screen) -> String {
    let (rows, cols) = (s.size().0.get(), s.size().1.get());
    s.contents_between(rows - 1, 0, rows - 1, cols)
}

/// The terminal's answers to status reports are never keys: not when they come whole,
/// not cut in two by the link (`ESC` alone, `ESC [`, `ESC [ 0`), and not when they
/// come late, after the viewer stopped waiting for them. Were they keys, `ESC` would
/// quit and `[` would narrow the field of view.
#[test]
fn status_answers_are_never_taken_for_keys() {
    let cases = [
        Answers::Split(1, Duration::from_millis(40)),
        Answers::Split(2, Duration::from_millis(200)),
        Answers::Split(3, Duration::from_millis(200)),
        Answers::After(Duration::from_millis(1500)),
    ];
    for how in cases {
        let mut v = Viewer::spawn_with(&["cube", "--spin", "90"], size(160, 24), how, &[]);
        v.wait_for("the cube", shows_a_model);
        let asked = || v.answers.lock().unwrap().answered;
        let start = Instant::now();
        while asked() < 4 && start.elapsed() < PATIENCE {
            std::thread::sleep(Duration::from_millis(20));
        }
        assert!(asked() >= 4, "{how:?}: too few answers to tell");
        std::thread::sleep(Duration::from_millis(300));
        assert!(
            v.child.try_wait().unwrap().is_none(),
            "{how:?}: an answer quit the viewer"
        );
        v.wait_for("the status line", |s| status(s).contains("fov 50°"));
        if let Answers::After(_) = how {
            // Late: the viewer stopped waiting at first, and answers turned it back.
            assert!(v.raw_text().contains("no answer, local pacing"), "{how:?}");
        }
        v.wait_for("a measured link", |s| {
            status(s).contains(" rtt ") && !status(s).contains("no answer")
        });
        v.send(b"q");
        assert!(v.wait_exit().success(), "{how:?}");
        v.screen(|s| assert!(restored(s)));
    }
}

/// A frame is written only while at most one is unanswered: never more than two on
/// the way, however slow the answers.
#[test]
fn never_more_than_two_frames_are_unanswered() {
    for wait in [5, 120] {
        let how = Answers::After(Duration::from_millis(wait));
        let mut v = Viewer::spawn_with(
            &["torus", "--spin", "180", "--fps", "120"],
            size(80, 24),
            how,
            &[],
        );
        v.wait_for("the torus", shows_a_model);
        std::thread::sleep(Duration::from_millis(1500));
        v.send(b"q");
        assert!(v.wait_exit().success());
        let a = v.answers.lock().unwrap();
        assert!(
            a.frame_ends.len() >= 8,
            "{wait} ms: only {} frames",
            a.frame_ends.len()
        );
        assert!(
            a.most_unanswered <= 1,
            "{wait} ms: a frame began with {} unanswered",
            a.most_unanswered
        );
    }
}

/// A terminal that does not answer: after a second the viewer paces frames as before,
/// says so on the status line, keeps drawing, and still quits at once.
#[test]
fn a_terminal_that_never_answers_gets_local_pacing_and_quits_at_once() {
    let mut v = Viewer::spawn_with(
        &["cube", "--spin", "90"],
        size(160, 24),
        Answers::Never,
        &[],
    );
    v.wait_for("the fallback on the status line", |s| {
        status(s).contains("link: no answer, local pacing")
    });
    let first = v.screen(picture);
    v.wait_for("the cube to keep turning", |s| picture(s) != first);
    v.send(b"q");
    assert!(v.wait_exit().success());
    v.screen(|s| assert!(restored(s)));
}

/// `q` is answered while answers are owed: the viewer gives the terminal back and
/// exits although the answers it waits for never come.
#[test]
fn q_quits_while_answers_are_owed() {
    let mut v = Viewer::spawn_with(
        &["cube", "--spin", "90"],
        size(80, 24),
        Answers::AtOnce,
        &[],
    );
    v.wait_for("the cube", shows_a_model);
    v.answers.lock().unwrap().how = Answers::Never;
    // Two frames go out, then the viewer waits for answers that do not come.
    std::thread::sleep(Duration::from_millis(400));
    let owed = {
        let a = v.answers.lock().unwrap();
        a.asked - a.answered
    };
    assert!(owed >= 2, "only {owed} questions owed");
    v.send(b"q");
    assert!(v.wait_exit().success());
    v.screen(|s| assert!(restored(s)));
    let a = v.answers.lock().unwrap();
    assert_eq!(a.asked - a.answered, owed, "answers were given meanwhile");
}

/// On a link too slow for exact frames, the picture moves in reused colours; once it
/// is still, it is exactly what `--frame` prints for the view, and Ctrl-L (a repaint
/// of every cell) changes nothing.
#[test]
fn the_still_picture_after_turning_is_the_exact_frame() {
    let (cols, rows) = (160u16, 20u16);
    let trace = crate::common::scratch().join(format!("tty3d-still-{}.txt", std::process::id()));
    let mut v = Viewer::spawn_with(
        &["torus", "--spin", "0", "--max-rate", "20000"],
        size(cols, rows),
        Answers::AtOnce,
        &[("TTY3D_TRACE", trace.to_str().unwrap())],
    );
    v.wait_for("the torus", shows_a_model);
    for _ in 0..6 {
        v.send(b"\x1b[C\x1b[A");
        std::thread::sleep(Duration::from_millis(30));
    }
    v.wait_for("the turned view", |s| s.contents().contains("yaw 65°"));
    v.wait_quiet();
    let noted = std::fs::read_to_string(&trace).unwrap();
    let _ = std::fs::remove_file(&trace);
    assert!(
        noted.lines().any(|l| !l.contains(" reuse=0 ")),
        "the link never made the viewer reuse colours:\n{noted}"
    );
    assert!(
        noted.lines().last().unwrap().contains(" reuse=0 "),
        "{noted}"
    );
    // The status line says so too: reused colours while moving, none once still.
    assert!(v.raw_text().contains(" colours ±"));
    v.screen(|s| assert!(!status(s).contains("colours ±"), "{}", status(s)));
    let shown = v.screen(|s| decode_screen(s, cols, rows - 1, 0));
    v.send(b"\x0c");
    v.wait_quiet();
    assert!(
        v.screen(|s| decode_screen(s, cols, rows - 1, 0)) == shown,
        "Ctrl-L changed the still picture"
    );
    let line = v.print_command_and_quit();
    assert!(line.contains(" --max-rate 20000"), "{line}");
    assert!(
        printed_frame(&line, cols, rows - 1) == shown,
        "the still picture is not the exact frame: {line}"
    );
}

/// `--max-rate` holds what the viewer writes to the cap over 3 s of spinning: exact
/// frames, far larger than the cap allows at 30 a second, and moving frames that adapt.
/// The cap is an upper bound that a slow or busy machine cannot break (it only writes
/// less), so that is what is held here, with room for the tenth of a second of credit
/// and one frame straddling the window's end; that frames are spaced to use the whole
/// cap is timing, held with a made-up clock by the link's unit tests.
#[test]
fn max_rate_holds_the_bytes_a_second_to_the_cap() {
    let check = |args: &[&str], cap: f64| {
        let mut v = Viewer::spawn(args, 100, 30);
        v.wait_for("the torus", shows_a_model);
        std::thread::sleep(Duration::from_secs(2)); // past the first, whole frame
        let before = v.raw.lock().unwrap().len();
        let start = Instant::now();
        std::thread::sleep(Duration::from_secs(3));
        let (window, elapsed) = (v.raw.lock().unwrap()[before..].to_vec(), start.elapsed());
        v.send(b"q");
        assert!(v.wait_exit().success());
        // The frames that began in the window, and the largest of them.
        let starts: Vec<usize> = (0..window.len())
            .filter(|&i| window[i..].starts_with(FRAME_START))
            .collect();
        let largest = starts
            .iter()
            .zip(starts.iter().skip(1).chain([&window.len()]))
            .map(|(a, b)| b - a)
            .max()
            .unwrap_or(0);
        let allowed = cap * (elapsed.as_secs_f64() + 0.1) + largest as f64;
        let what = args.join(" ");
        assert!(
            window.len() as f64 <= allowed,
            "{what}: {} bytes in {elapsed:?}, more than the cap's {allowed:.0}",
            window.len()
        );
        assert!(
            starts.len() >= 2,
            "{what}: the spin stopped under the cap ({} frames in {elapsed:?})",
            starts.len()
        );
    };
    let spin = [
        "torus",
        "--spin",
        "90",
        "--color",
        "truecolor",
        "--max-rate",
    ];
    check(
        &[&spin[..], &["80000", "--quality", "exact"]].concat(),
        80_000.0,
    );
    check(&[&spin[..], &["12000"]].concat(), 12_000.0);
}

/// `TTY3D_TRACE` notes every frame written, with its camera.
#[test]
fn the_trace_notes_each_frame_and_its_view() {
    let path = crate::common::scratch().join(format!("tty3d-trace-{}.txt", std::process::id()));
    let p = path.to_str().unwrap();
    let mut v = Viewer::spawn_with(
        &["cube", "--spin", "0"],
        size(60, 20),
        Answers::AtOnce,
        &[("TTY3D_TRACE", p)],
    );
    v.wait_for("the cube", shows_a_model);
    v.send(b"\x1b[C");
    v.wait_for("the turned view", |s| s.contents().contains("yaw 40°"));
    v.send(b"q");
    assert!(v.wait_exit().success());
    let trace = std::fs::read_to_string(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    // Each frame ends its synchronized update and asks (the restore sequence only ends one).
    let frames = v.raw_text().matches("\x1b[?2026l\x1b[5n").count();
    assert_eq!(trace.lines().count(), frames, "{trace}");
    assert!(
        trace.lines().next().unwrap().contains(" yaw=35 pitch=25 "),
        "{trace}"
    );
    assert!(
        trace.lines().last().unwrap().contains(" yaw=40 pitch=25 "),
        "{trace}"
    );
}

/// Regression: an arrow key cut by the link (`ESC`, then `[D` 50 ms later) quit the
/// viewer as a lone Escape.
///
/// The cut must be shorter than the viewer's wait for the rest (150 ms) to mean
/// anything, and a busy machine may hold this thread asleep for longer than asked. So
/// the cut is measured, and a run whose cut came out longer than 100 ms is tried
/// again. (This test once failed on a loaded CI machine for another reason: the
/// harness wrote the answer to the first frame's status report between the `ESC` and
/// the `[D`, which a real terminal never does; [`Viewer::send_cut`] keeps them whole.)
#[test]
fn an_arrow_key_cut_by_the_link_turns_and_does_not_quit() {
    const MEANT: Duration = Duration::from_millis(100);
    for _ in 0..8 {
        let mut v = Viewer::spawn(&["cube", "--spin", "0"], 160, 24);
        v.wait_for("the cube", shows_a_model);
        let cut = v.send_cut(&[b"\x1b", b"[D"], Duration::from_millis(50));
        if cut > MEANT {
            let _ = v.child.kill();
            let _ = v.wait_exit();
            continue;
        }
        v.wait_for("the turned view", |s| status(s).contains("yaw 30°"));
        assert!(v.child.try_wait().unwrap().is_none(), "the viewer quit");
        v.send(b"q");
        assert!(v.wait_exit().success());
        return;
    }
    panic!("the machine never let the two writes come within {MEANT:?} of each other");
}

/// Regression: the body of a control string (a terminal's answer to a colour query,
/// `ESC ] 11 ; rgb:… ESC \`) was read as keys: `r` reset the view, `]` changed the
/// field of view, `b`… Whole strings are skipped now, however they come.
#[test]
fn a_control_string_from_the_terminal_is_never_keys() {
    let mut v = Viewer::spawn(&["cube", "--spin", "0"], 160, 24);
    v.wait_for("the cube", shows_a_model);
    v.send(b"\x1b[C");
    v.wait_for("the turned view", |s| status(s).contains("yaw 40°"));
    v.send(b"\x1b]11;rgb:ffff/0000/0000\x1b\\");
    v.send_cut(
        &[b"\x1bP1$r0;1m\x1b\\\x1b]10;rgb:00", b"00/0000/0000\x07"],
        Duration::from_millis(30),
    );
    // Then a key, to know the strings have been read.
    v.send(b"s");
    v.wait_for("the status line gone", |s| !status(s).contains("yaw"));
    v.send(b"s");
    v.wait_for("the status line back", |s| status(s).contains("yaw"));
    v.screen(|s| {
        let line = status(s);
        assert!(
            line.contains("yaw 40°") && line.contains("fov 50°"),
            "{line}"
        );
        assert!(line.contains("solid"), "{line}");
    });
    v.send(b"q");
    assert!(v.wait_exit().success());
}

/// The command `p` prints is one a shell runs as it was meant. Regressions: `p` dropped
/// `--crease`, and printed `--background #102030` unquoted, so the shell took `#` for a
/// comment and lost that flag and those after it.
#[test]
fn p_prints_a_command_that_a_shell_runs_as_meant() {
    let (cols, rows) = (60u16, 20u16);
    let mut v = Viewer::spawn(
        &[
            "torus",
            "--spin",
            "0",
            "--crease",
            "20",
            "--background",
            "#102030",
            "--aa",
            "2",
        ],
        cols,
        rows,
    );
    v.wait_for("the torus", shows_a_model);
    std::thread::sleep(Duration::from_millis(200));
    let shown = v.screen(|s| decode_screen(s, cols, rows - 1, 0));
    let line = v.print_command_and_quit();
    assert!(line.contains(" --crease 20 "), "{line}");
    assert!(line.contains(" --background '#102030'"), "{line}");
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg(line.replacen("tty3d", env!("CARGO_BIN_EXE_tty3d"), 1))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let frame = decode_frame(&String::from_utf8(out.stdout).unwrap(), cols, rows - 1);
    assert!(frame == shown, "the shell ran another picture: {line}");
}
