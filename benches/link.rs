//! The viewer over a slow link, end to end: the real binary in a pseudo-terminal behind
//! a relay that holds the link to a rate, as an SSH connection does.
//!
//! The relay reads everything the viewer writes at once into a deep buffer (as sshd
//! takes it into its channel window), carries it to a terminal at RATE bytes a second
//! with a 10 ms delay each way, and the terminal (the `vt100` parser) answers status
//! reports as a real one does, after it has read everything before them. Keys go the
//! same way back. For each model and rate it reports:
//!
//! - spinning (the defaults, 20°/s): frames a second that reach the screen, bytes a
//!   second, and the per-channel colour error of each frame as shown against the exact
//!   frame of its view (mean and worst), the view read from the viewer's
//!   `TTY3D_TRACE`;
//! - `q` while spinning: until the terminal is given back (the restore sequence has
//!   reached the screen) and until the viewer has exited;
//! - an arrow key held for 2 s (30 repeats a second, `--spin 0`): from the release to
//!   the final view on screen, and to the last frame (the picture made exact), and
//!   whether the still picture is then exactly the exact frame;
//! - unthrottled: the same, and the bytes written in a second of a still scene.
//!
//! These are whole-process timings over wall-clock seconds, not iterations, so the
//! harness is a plain main rather than criterion. `cargo bench --bench link`;
//! `TTY3D_BIN=path/to/tty3d` measures another build the same way (one without
//! `TTY3D_TRACE` gives no colour error).

use std::collections::VecDeque;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, Sender};
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use portable_pty::{Child, CommandBuilder, PtySize, native_pty_system};
use tty3d::{Camera, Framebuffer, Lighting, Mesh, PixelAspect, RenderOptions, Renderer, Rgb};

const COLS: u16 = 160;
const ROWS: u16 = 48;
/// One way, each direction.
const DELAY: Duration = Duration::from_millis(10);
/// The most the link carries at once after a pause: about one packet.
const BURST: f64 = 1500.0;

const QUESTION: &[u8] = b"\x1b[5n";
const FRAME_END: &[u8] = b"\x1b[?2026l";
const LEAVE: &[u8] = b"\x1b[?1049l";

/// What the terminal saw, with when.
#[derive(Default)]
struct Seen {
    /// Each frame's end and the picture then on screen, as pixels (`None`: background).
    frames: Vec<(Instant, Vec<Option<Rgb>>)>,
    /// When the restore sequence arrived.
    left: Option<Instant>,
    /// Bytes that reached the terminal.
    bytes: usize,
}

/// Bytes on their way up (keys and answers), each delivered at its time.
type Uplink = Sender<(Instant, Vec<u8>)>;

struct Session {
    child: Box<dyn Child + Send + Sync>,
    up: Uplink,
    seen: Arc<Mutex<Seen>>,
    trace: PathBuf,
}

/// Starts `tty3d args` in a pseudo-terminal behind a link of `rate` bytes a second
/// (`None`: as fast as it goes).
fn start(args: &[&str], rate: Option<f64>) -> Session {
    let pair = native_pty_system()
        .openpty(PtySize {
            rows: ROWS,
            cols: COLS,
            pixel_width: 0,
            pixel_height: 0,
        })
        .expect("a pty");
    let trace = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "tty3d-link-{}-{}.trace",
        std::process::id(),
        args.join("_").replace('/', "_")
    ));
    let mut cmd = CommandBuilder::new(binary());
    cmd.args(args);
    cmd.env("TERM", "xterm-256color");
    cmd.env("COLORTERM", "truecolor");
    cmd.env("TTY3D_TRACE", &trace);
    let child = pair.slave.spawn_command(cmd).expect("spawn tty3d");
    drop(pair.slave);
    let mut reader = pair.master.try_clone_reader().expect("reader");
    let mut writer = pair.master.take_writer().expect("writer");
    // The deep buffer: whatever the viewer writes is taken at once.
    let buffer = Arc::new((Mutex::new(VecDeque::<u8>::new()), Condvar::new()));
    let b = buffer.clone();
    std::thread::spawn(move || {
        let mut chunk = [0u8; 16384];
        while let Ok(n) = reader.read(&mut chunk) {
            if n == 0 {
                break;
            }
            b.0.lock().unwrap().extend(&chunk[..n]);
            b.1.notify_one();
        }
    });
    // The bottleneck: a token bucket of `rate`, then the delay down.
    let (down, arrive) = mpsc::channel::<(Instant, Vec<u8>)>();
    std::thread::spawn(move || {
        let mut tokens = BURST;
        let mut last = Instant::now();
        loop {
            let mut queue = buffer.0.lock().unwrap();
            while queue.is_empty() {
                queue = buffer.1.wait(queue).unwrap();
            }
            let now = Instant::now();
            let n = match rate {
                None => queue.len(),
                Some(rate) => {
                    tokens = (tokens + now.duration_since(last).as_secs_f64() * rate).min(BURST);
                    last = now;
                    if tokens < 1.0 {
                        drop(queue);
                        std::thread::sleep(Duration::from_secs_f64((1.0 - tokens) / rate));
                        continue;
                    }
                    (tokens as usize).min(queue.len())
                }
            };
            tokens -= n as f64;
            let bytes: Vec<u8> = queue.drain(..n).collect();
            drop(queue);
            if down.send((now + DELAY, bytes)).is_err() {
                return;
            }
        }
    });
    // The way up: keys and answers, each after the delay.
    let (up, leave) = mpsc::channel::<(Instant, Vec<u8>)>();
    std::thread::spawn(move || {
        for (at, bytes) in leave {
            sleep_until(at);
            if writer
                .write_all(&bytes)
                .and_then(|()| writer.flush())
                .is_err()
            {
                return;
            }
        }
    });
    let seen = Arc::new(Mutex::new(Seen::default()));
    let (s, answers) = (seen.clone(), up.clone());
    std::thread::spawn(move || terminal(arrive, answers, s));
    Session {
        child,
        up,
        seen,
        trace,
    }
}

/// The binary measured: this build's, or `TTY3D_BIN` (another build, to compare).
fn binary() -> std::ffi::OsString {
    std::env::var_os("TTY3D_BIN").unwrap_or_else(|| env!("CARGO_BIN_EXE_tty3d").into())
}

fn sleep_until(at: Instant) {
    let now = Instant::now();
    if at > now {
        std::thread::sleep(at - now);
    }
}

/// The far end: parses what arrives, answers status reports, notes frames.
fn terminal(arrive: Receiver<(Instant, Vec<u8>)>, up: Uplink, seen: Arc<Mutex<Seen>>) {
    let size = |n: u16| std::num::NonZeroU16::new(n).unwrap();
    let mut parser = vt100::Parser::new(size(ROWS), size(COLS), 0);
    // The last bytes of the previous chunk, to find a marker cut in two.
    let mut tail: Vec<u8> = Vec::new();
    for (at, bytes) in arrive {
        sleep_until(at);
        let mut from = 0;
        let joined: Vec<u8> = tail.iter().chain(&bytes).copied().collect();
        let offset = tail.len();
        for end in offset + 1..=joined.len() {
            let upto = &joined[..end];
            let marker = [QUESTION, FRAME_END, LEAVE]
                .into_iter()
                .find(|m| upto.ends_with(m));
            let Some(marker) = marker else { continue };
            parser.process(&joined[offset + from..end]);
            from = end - offset;
            let now = Instant::now();
            let mut seen = seen.lock().unwrap();
            if marker == QUESTION {
                let _ = up.send((now + DELAY, b"\x1b[0n".to_vec()));
            } else if marker == FRAME_END {
                seen.frames.push((now, picture(parser.screen())));
            } else {
                seen.left.get_or_insert(now);
            }
        }
        parser.process(&joined[offset + from..]);
        seen.lock().unwrap().bytes += bytes.len();
        tail = joined[joined.len().saturating_sub(8)..].to_vec();
    }
}

/// The picture rows of the screen (all but the status line) as pixels, two a cell.
fn picture(screen: &vt100::Screen) -> Vec<Option<Rgb>> {
    let colour = |c: vt100::Color| match c {
        vt100::Color::Rgb(r, g, b) => Some(Rgb::new(r, g, b)),
        _ => None,
    };
    let mut pixels = Vec::with_capacity(COLS as usize * (ROWS as usize - 1) * 2);
    for r in 0..ROWS - 1 {
        let mut bottoms = Vec::with_capacity(COLS as usize);
        for c in 0..COLS {
            let cell = screen.cell(r, c).unwrap();
            let (fg, bg) = (colour(cell.fgcolor()), colour(cell.bgcolor()));
            let (top, bottom) = match cell.contents() {
                "▀" => (fg, bg),
                "▄" => (bg, fg),
                _ => (bg, bg),
            };
            pixels.push(top);
            bottoms.push(bottom);
        }
        pixels.extend_from_slice(&bottoms);
    }
    pixels
}

impl Session {
    /// Presses keys now (they reach the viewer after the delay).
    fn press(&self, keys: &[u8]) {
        let _ = self.up.send((Instant::now() + DELAY, keys.to_vec()));
    }

    /// Waits for the viewer to exit; when it did.
    fn exited(&mut self) -> Instant {
        let start = Instant::now();
        loop {
            if self.child.try_wait().unwrap().is_some() {
                return Instant::now();
            }
            assert!(
                start.elapsed() < Duration::from_secs(30),
                "tty3d did not exit"
            );
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// Waits until nothing has arrived for `quiet`.
    fn settle(&self, quiet: Duration) {
        let mut last = self.seen.lock().unwrap().bytes;
        let mut since = Instant::now();
        while since.elapsed() < quiet {
            std::thread::sleep(Duration::from_millis(10));
            let now = self.seen.lock().unwrap().bytes;
            if now != last {
                last = now;
                since = Instant::now();
            }
        }
    }

    /// The cameras of the frames written, in order, from the viewer's trace.
    fn cameras(&self) -> Vec<Camera> {
        let text = std::fs::read_to_string(&self.trace).unwrap_or_default();
        text.lines()
            .map(|line| {
                let field = |k: &str| -> f32 {
                    line.split(' ')
                        .find_map(|kv| kv.strip_prefix(k).and_then(|v| v.strip_prefix('=')))
                        .and_then(|v| v.parse().ok())
                        .unwrap_or(0.0)
                };
                Camera {
                    yaw: field("yaw"),
                    pitch: field("pitch"),
                    distance: field("distance"),
                    fov: field("fov"),
                    ..Camera::default()
                }
            })
            .collect()
    }
}

impl Drop for Session {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = std::fs::remove_file(&self.trace);
    }
}

/// Exact frames of a model as the viewer renders them by default.
struct Exact {
    mesh: Mesh,
    renderer: Renderer,
    fb: Framebuffer,
}

impl Exact {
    fn new(mut mesh: Mesh) -> Self {
        mesh.fit_to_unit_sphere();
        mesh.compute_smooth_normals(40.0);
        Exact {
            mesh,
            renderer: Renderer::new(),
            fb: Framebuffer::new(COLS as u32, 2 * (ROWS as u32 - 1)),
        }
    }

    /// Per-channel differences between `shown` and the exact frame of `camera`:
    /// (sum, channels, worst, pixels drawn in one and not the other).
    fn error(&mut self, camera: &Camera, shown: &[Option<Rgb>]) -> (u64, u64, u8, usize) {
        let options = RenderOptions::default()
            .with_pixel_aspect(PixelAspect(1.0))
            .with_lighting(Lighting::default().with_shading(tty3d::Shading::Smooth));
        self.renderer
            .render(&self.mesh, camera, &options, &mut self.fb);
        let (mut sum, mut n, mut worst, mut coverage) = (0u64, 0u64, 0u8, 0usize);
        let w = self.fb.width();
        for (i, s) in shown.iter().enumerate() {
            let e = self.fb.pixel(i as u32 % w, i as u32 / w);
            match (s, e) {
                (Some(a), Some(b)) => {
                    for d in [a.r.abs_diff(b.r), a.g.abs_diff(b.g), a.b.abs_diff(b.b)] {
                        sum += d as u64;
                        worst = worst.max(d);
                    }
                    n += 3;
                }
                (None, None) => {}
                _ => coverage += 1,
            }
        }
        (sum, n, worst, coverage)
    }
}

fn ms(d: Duration) -> String {
    if d == Duration::MAX {
        "never".to_string()
    } else {
        format!("{:.0} ms", d.as_secs_f64() * 1000.0)
    }
}

/// Spinning for a while, then `q`.
fn spin_then_quit(model: &str, mesh: &Mesh, rate: Option<f64>) -> String {
    let mut s = start(&[model], rate);
    std::thread::sleep(Duration::from_secs(2));
    let (f0, b0) = {
        let seen = s.seen.lock().unwrap();
        (seen.frames.len(), seen.bytes)
    };
    let window = Duration::from_secs(5);
    std::thread::sleep(window);
    let (f1, b1) = {
        let seen = s.seen.lock().unwrap();
        (seen.frames.len(), seen.bytes)
    };
    let pressed = Instant::now();
    s.press(b"q");
    let exited = s.exited();
    s.settle(Duration::from_millis(300));
    let seen = s.seen.lock().unwrap();
    let restored = seen
        .left
        .map_or(Duration::MAX, |t| t.duration_since(pressed));
    // The error of every frame of the window against the exact frame of its view.
    let cameras = s.cameras();
    let mut exact = Exact::new(mesh.clone());
    let (mut sum, mut n, mut worst, mut coverage) = (0u64, 0u64, 0u8, 0usize);
    for (k, (_, shown)) in seen.frames.iter().enumerate().take(f1).skip(f0) {
        let Some(camera) = cameras.get(k) else { break };
        let (s, c, w, m) = exact.error(camera, shown);
        sum += s;
        n += c;
        worst = worst.max(w);
        coverage += m;
    }
    let secs = window.as_secs_f64();
    let error = if n == 0 {
        "error    n/a".to_string()
    } else {
        format!("error {:>5.2} / {:>3}", sum as f64 / n as f64, worst)
    };
    format!(
        "{:>5.1} fps {:>7.0} B/s {:>6.0} B/frame  {error}{}  q: restored {:>6}, exited {:>6}",
        (f1 - f0) as f64 / secs,
        (b1 - b0) as f64 / secs,
        (b1 - b0) as f64 / (f1 - f0).max(1) as f64,
        if coverage > 0 {
            format!(" ({coverage} px of other shape)")
        } else {
            String::new()
        },
        ms(restored),
        ms(exited.duration_since(pressed)),
    )
}

/// An arrow key held for two seconds, then released.
fn held_key(model: &str, mesh: &Mesh, rate: Option<f64>) -> String {
    let mut s = start(&[model, "--spin", "0"], rate);
    std::thread::sleep(Duration::from_millis(500));
    s.settle(Duration::from_millis(500));
    let repeats = 60;
    let mut released = Instant::now();
    for _ in 0..repeats {
        s.press(b"\x1b[C");
        released = Instant::now();
        std::thread::sleep(Duration::from_secs_f64(1.0 / 30.0));
    }
    s.settle(Duration::from_millis(1500));
    let cameras = s.cameras();
    let seen = s.seen.lock().unwrap();
    let final_yaw = cameras.last().map_or(f32::NAN, |c| c.yaw);
    let view = cameras
        .iter()
        .position(|c| c.yaw == final_yaw)
        .and_then(|k| seen.frames.get(k))
        .map_or(Duration::MAX, |(t, _)| {
            t.saturating_duration_since(released)
        });
    let last = seen.frames.last().map_or(Duration::MAX, |(t, _)| {
        t.saturating_duration_since(released)
    });
    let exact = match (cameras.last(), seen.frames.last()) {
        (Some(c), Some((_, shown))) => {
            let (sum, _, _, coverage) = Exact::new(mesh.clone()).error(c, shown);
            if sum == 0 && coverage == 0 {
                "exact"
            } else {
                "NOT exact"
            }
        }
        _ => "no trace",
    };
    drop(seen);
    s.press(b"q");
    s.exited();
    format!(
        "held key: final view after {:>6}, last frame after {:>6} ({exact})",
        ms(view),
        ms(last)
    )
}

/// Bytes written in a second of a still scene, unthrottled.
fn idle_bytes(model: &str) -> usize {
    let mut s = start(&[model, "--spin", "0"], None);
    std::thread::sleep(Duration::from_millis(500));
    s.settle(Duration::from_millis(500));
    let before = s.seen.lock().unwrap().bytes;
    std::thread::sleep(Duration::from_secs(1));
    let after = s.seen.lock().unwrap().bytes;
    s.press(b"q");
    s.exited();
    after - before
}

fn main() {
    let shared = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models/teapot.obj");
    let mut models = vec![(
        "cube".to_string(),
        tty3d::builtin("cube").expect("a built-in"),
    )];
    match tty3d::load(&shared) {
        Ok(l) => models.push((shared.to_string_lossy().into_owned(), l.mesh)),
        Err(e) => eprintln!("skipped the teapot: {e}"),
    }
    println!(
        "the viewer in {COLS}x{ROWS} cells behind a relay: delay {} each way, answers from a vt100 parser",
        ms(DELAY)
    );
    for (model, mesh) in &models {
        let name = Path::new(model).file_name().unwrap().to_string_lossy();
        for rate in [Some(64e3), Some(256e3), None] {
            let label = rate.map_or("unthrottled".to_string(), |r| {
                format!("{:.0} KB/s", r / 1e3)
            });
            println!(
                "{name:<10} {label:<12} {}",
                spin_then_quit(model, mesh, rate)
            );
            println!("{:<23} {}", "", held_key(model, mesh, rate));
        }
        println!(
            "{:<23} still scene: {} B in a second",
            "",
            idle_bytes(model)
        );
    }
}
