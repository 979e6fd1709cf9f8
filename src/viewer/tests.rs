//! The viewer's loop against a simulated terminal: a link of a given rate and round
//! trip that answers status reports as a real terminal does, and a clock that moves only
//! when the loop waits. What the loop wrote is read back by a terminal emulator.

use std::collections::VecDeque;
use std::io;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

use clap::Parser;
use crossterm::event::{Event, KeyCode, KeyEvent, KeyModifiers};

use super::host::{Clock, Closed, Terminal};
use super::input::Msg;
use super::*;
use crate::cli::{Args, Settings, TerminalInfo};

/// One write the loop made.
#[derive(Clone, Debug)]
struct Write {
    at: Instant,
    bytes: usize,
    /// Status reports in it.
    questions: usize,
    /// Status reports unanswered when it was written.
    unanswered: usize,
}

/// A terminal at the end of a link, and the time.
struct Sim {
    start: Instant,
    now: Instant,
    /// Messages to come, in the order of their times.
    inbox: VecDeque<(Instant, Msg)>,
    /// Whether the terminal answers status reports.
    answers: bool,
    /// Bytes a second the link carries, and its round trip.
    rate: f64,
    rtt: Duration,
    /// When the link will have carried everything written so far.
    link_free: Instant,
    size: (u16, u16),
    /// The tty's output queue is full until then.
    full_until: Option<Instant>,
    /// What the terminal shows.
    screen: vt100::Parser,
    writes: Vec<Write>,
    unanswered: usize,
    left_screen: bool,
    /// Waits in a row that ended at once, with no message and no time passing.
    spins: u32,
}

impl Sim {
    fn new(size: (u16, u16), rate: f64, rtt: Duration) -> Self {
        let now = Instant::now();
        Sim {
            start: now,
            now,
            inbox: VecDeque::new(),
            answers: true,
            rate,
            rtt,
            link_free: now,
            size,
            full_until: None,
            screen: parser(size),
            writes: Vec::new(),
            unanswered: 0,
            left_screen: false,
            spins: 0,
        }
    }

    /// The time `ms` milliseconds after the start.
    fn at(&self, ms: u64) -> Instant {
        self.start + Duration::from_millis(ms)
    }

    /// Queues `msg` to arrive at `at`, after the messages due no later.
    fn send(&mut self, at: Instant, msg: Msg) {
        let i = self.inbox.partition_point(|(t, _)| *t <= at);
        self.inbox.insert(i, (at, msg));
    }

    /// Queues key `code` to be pressed at `at`.
    fn key(&mut self, at: Instant, code: KeyCode) {
        self.send(
            at,
            Msg::Event(Event::Key(KeyEvent::new(code, KeyModifiers::NONE))),
        );
    }

    /// Takes the first message out of the inbox.
    fn take(&mut self) -> Option<Msg> {
        let (t, msg) = self.inbox.pop_front()?;
        self.now = self.now.max(t);
        if matches!(msg, Msg::Answer(_)) {
            self.unanswered -= 1;
        }
        Some(msg)
    }

    /// Frames written (writes other than a question alone).
    fn frames(&self) -> Vec<&Write> {
        self.writes
            .iter()
            .filter(|w| w.bytes > link::QUESTION.len())
            .collect()
    }
}

impl Terminal for Sim {
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        let questions = bytes
            .windows(link::QUESTION.len())
            .filter(|w| *w == link::QUESTION)
            .count();
        self.writes.push(Write {
            at: self.now,
            bytes: bytes.len(),
            questions,
            unanswered: self.unanswered,
        });
        // The bytes go down the link one after another; each question is answered once
        // the terminal has read up to it, half a round trip later back at the viewer.
        let start = self.link_free.max(self.now);
        let mut from = 0;
        while let Some(k) = bytes[from..]
            .windows(link::QUESTION.len())
            .position(|w| w == link::QUESTION)
        {
            let end = from + k + link::QUESTION.len();
            if self.answers {
                let read = start + Duration::from_secs_f64(end as f64 / self.rate) + self.rtt / 2;
                let back = read + self.rtt / 2;
                self.send(back, Msg::Answer(back));
                self.unanswered += 1;
            }
            from = end;
        }
        self.link_free = start + Duration::from_secs_f64(bytes.len() as f64 / self.rate);
        self.screen.process(bytes);
        Ok(())
    }

    fn backlog(&self) -> usize {
        match self.full_until {
            Some(t) if self.now < t => BACKLOG_LIMIT + 1,
            _ => 0,
        }
    }

    fn size(&self) -> io::Result<(u16, u16)> {
        Ok(self.size)
    }

    fn leave_screen(&mut self) {
        self.left_screen = true;
    }

    fn suspend(&mut self, _stop: bool) -> io::Result<()> {
        Ok(())
    }
}

impl Clock for Sim {
    fn now(&self) -> Instant {
        self.now
    }

    fn recv(&mut self, until: Option<Instant>) -> Result<Option<Msg>, Closed> {
        let timeout = |sim: &mut Sim, u: Instant| {
            if u <= sim.now {
                // A loop that waits for a time already past burns a core.
                sim.spins += 1;
                assert!(sim.spins < 1000, "the loop spins without waiting");
            } else {
                sim.spins = 0;
            }
            sim.now = sim.now.max(u);
            Ok(None)
        };
        match (self.inbox.front(), until) {
            (Some((t, _)), Some(u)) if *t > u => timeout(self, u),
            (Some(_), _) => {
                self.spins = 0;
                Ok(self.take())
            }
            (None, Some(u)) => timeout(self, u),
            // Nothing will ever come: the test forgot to quit.
            (None, None) => Err(Closed),
        }
    }

    fn try_recv(&mut self) -> Option<Msg> {
        match self.inbox.front() {
            Some((t, _)) if *t <= self.now => self.take(),
            _ => None,
        }
    }
}

/// A terminal emulator of `size` (columns, rows) without scrollback.
fn parser(size: (u16, u16)) -> vt100::Parser {
    let nonzero = |n: u16| std::num::NonZeroU16::new(n).expect("a size above zero");
    vt100::Parser::new(nonzero(size.1), nonzero(size.0), 0)
}

/// The settings of `tty3d ARGS` on a terminal of `size`.
fn settings(argv: &[&str], size: (u16, u16)) -> Settings {
    let args = Args::try_parse_from(std::iter::once("tty3d").chain(argv.iter().copied()))
        .expect("valid arguments");
    let terminal = TerminalInfo {
        stdin: true,
        stdout: true,
        size: Some(size),
        cell_aspect: None,
    };
    Settings::resolve(&args, &terminal, |k| {
        (k == "COLORTERM").then(|| "truecolor".into())
    })
}

/// The model, fitted, and the camera the viewer opens with.
fn scene(settings: &Settings, size: (u16, u16)) -> (Mesh, Camera) {
    let mut mesh = tty3d::builtin(&settings.args.model.to_string_lossy()).expect("a built-in");
    mesh.fit_to_unit_sphere();
    let pixels = settings
        .encoding()
        .pixels_for(size.0 as u32, size.1 as u32 - 1);
    let camera = settings.camera(&mesh, pixels, crate::cli::Motion::Turning);
    (mesh, camera)
}

/// Runs the viewer on `sim` until its script ends it; returns the terminal and the view.
fn run(sim: Sim, argv: &[&str]) -> (Sim, ViewState) {
    let size = sim.size;
    run_opened_at(sim, argv, size)
}

/// Runs the viewer opened at `size` cells on `sim` (whose terminal may have another size
/// by the time a resize message comes).
fn run_opened_at(sim: Sim, argv: &[&str], size: (u16, u16)) -> (Sim, ViewState) {
    let settings = settings(argv, size);
    let (mesh, camera) = scene(&settings, size);
    let answering = Arc::new(AtomicBool::new(false));
    let mut viewer = Viewer::new(sim, mesh, &settings, camera, size, answering);
    let load = |spec: &std::ffi::OsStr| -> Result<Mesh, String> {
        let mut mesh = tty3d::builtin(&spec.to_string_lossy())
            .ok_or_else(|| format!("{}: not a built-in", spec.to_string_lossy()))?;
        mesh.fit_to_unit_sphere();
        Ok(mesh)
    };
    viewer.load = Some(&load);
    viewer.run().expect("the loop ends without error");
    (viewer.io, viewer.state)
}

/// The pixels of the picture rows of what `screen` shows, in half blocks: each cell's top
/// and bottom colour (`Default`: the terminal's background). `▀` on two colours and `▄`
/// on the same two swapped are the same pixels, as the encoder may pick either.
fn picture(screen: &vt100::Screen, rows: u16) -> Picture {
    let cols = screen.size().1.get();
    (0..rows)
        .flat_map(|r| (0..cols).map(move |c| (r, c)))
        .map(|(r, c)| {
            let cell = screen.cell(r, c).expect("inside the screen");
            let (fg, bg) = (cell.fgcolor(), cell.bgcolor());
            match cell.contents() {
                "▀" => (fg, bg),
                "▄" => (bg, fg),
                "█" => (fg, fg),
                " " | "" => (bg, bg),
                other => panic!("{other:?} at ({c}, {r}) is not a half block"),
            }
        })
        .collect()
}

/// What the terminal shows of the exact frame of `camera` (all rows but the status line).
fn exact_picture(argv: &[&str], size: (u16, u16), camera: &Camera) -> Picture {
    let settings = settings(argv, size);
    let (mesh, _) = scene(&settings, size);
    let mut presenter = Presenter::new(settings.encoding());
    let options = settings.render_options();
    let up = tty3d::UpAxis::from(settings.args.up).to_world();
    presenter.render_scene(&[(&mesh, up)], camera, &options, size, size.1 - 1);
    let mut out = Vec::new();
    presenter.plan(Quality::EXACT, &mut out);
    let mut screen = parser(size);
    screen.process(&out);
    picture(screen.screen(), size.1 - 1)
}

type Picture = Vec<(vt100::Color, vt100::Color)>;

/// Fails with the cells that differ and the writes made, when `shown` is not `exact`.
fn assert_same_picture(shown: &Picture, exact: &Picture, writes: &[Write]) {
    let differ: Vec<usize> = (0..shown.len()).filter(|&i| shown[i] != exact[i]).collect();
    assert!(
        differ.is_empty() && shown.len() == exact.len(),
        "{} cells differ from the exact frame, the first {:?}: {:?} shown, {:?} exact; writes {writes:?}",
        differ.len(),
        differ.first(),
        differ.first().map(|&i| &shown[i]),
        differ.first().map(|&i| &exact[i]),
    );
}

const FAST: f64 = 10_000_000.0;

#[test]
fn a_still_view_is_drawn_once_then_writes_nothing() {
    let mut sim = Sim::new((60, 20), FAST, Duration::from_millis(2));
    let quit = sim.at(10_000);
    sim.key(quit, KeyCode::Char('q'));
    let (sim, _) = run(sim, &["cube", "--spin", "0"]);
    let frames = sim.frames();
    assert_eq!(frames.len(), 1, "{:?}", sim.writes);
    // Ten still seconds cost no frame and no question: the loop waited for the key.
    let last = sim.writes.last().expect("a write");
    assert!(last.at < sim.at(100), "{:?}", sim.writes);
    assert!(sim.left_screen);
    assert!(
        sim.screen.screen().contents().contains('▀'),
        "the cube is shown"
    );
}

/// `u` steps the model's up axis (y → z → −y → …): the picture is then the one frame
/// that `--up z` draws, and the status line says which axis is up.
#[test]
fn u_turns_the_models_up_axis() {
    let mut sim = Sim::new((60, 20), FAST, Duration::from_millis(2));
    sim.key(sim.at(500), KeyCode::Char('u'));
    sim.key(sim.at(5_000), KeyCode::Char('q'));
    let (sim, state) = run(sim, &["tetrahedron", "--spin", "0", "--pitch", "10"]);
    assert_eq!(state.up, tty3d::UpAxis::Z);
    let exact = exact_picture(
        &["tetrahedron", "--spin", "0", "--pitch", "10", "--up", "z"],
        (60, 20),
        &state.camera,
    );
    assert_same_picture(&picture(sim.screen.screen(), 19), &exact, &sim.writes);
    let status = sim.screen.screen().contents_between(19, 0, 19, 60);
    assert!(status.contains("│ up z │"), "{status}");
    let upright = exact_picture(
        &["tetrahedron", "--spin", "0", "--pitch", "10"],
        (60, 20),
        &state.camera,
    );
    assert!(
        exact != upright,
        "turned over, the tetrahedron looks different"
    );
}

/// `n` and `N` step through the models of the command line: the next one is drawn at the
/// view shown, refitted; one that cannot be read says so in the picture, and the status
/// line says which of them is shown.
#[test]
fn n_and_shift_n_browse_the_models() {
    let argv = ["cube", "torus", "no-such-model", "--spin", "0"];
    let mut sim = Sim::new((60, 20), FAST, Duration::from_millis(2));
    sim.key(sim.at(300), KeyCode::Left);
    sim.key(sim.at(600), KeyCode::Char('n'));
    sim.key(sim.at(5_000), KeyCode::Char('q'));
    let (sim, state) = run(sim, &argv);
    let status = sim.screen.screen().contents_between(19, 0, 19, 60);
    assert!(status.starts_with(" [2/3] torus │"), "{status}");
    // The torus at the view the cube was left at (turned 5° left), its own distance.
    assert_eq!(state.camera.yaw, 35.0 - state::TURN_STEP);
    let exact = exact_picture(&["torus", "--spin", "0"], (60, 20), &state.camera);
    assert_same_picture(&picture(sim.screen.screen(), 19), &exact, &sim.writes);

    let mut sim = Sim::new((60, 20), FAST, Duration::from_millis(2));
    sim.key(sim.at(300), KeyCode::Char('N'));
    sim.key(sim.at(5_000), KeyCode::Char('q'));
    let (sim, _) = run(sim, &argv);
    let contents = sim.screen.screen().contents();
    assert!(
        contents.contains("no-such-model: not a built-in"),
        "{contents}"
    );
    assert!(contents.contains("[3/3] no-such-model"), "{contents}");
}

/// While it spins, the viewer keeps the distance it opened at (the turntable's, which
/// keeps the whole turn inside the picture): the picture does not pulse.
#[test]
fn spinning_keeps_one_distance() {
    let size = (60, 20);
    let mut sim = Sim::new(size, FAST, Duration::from_millis(2));
    sim.key(sim.at(3_000), KeyCode::Char('q'));
    let settings = settings(&["torus", "--spin", "90"], size);
    let (_, opened) = scene(&settings, size);
    let (sim, state) = run(sim, &["torus", "--spin", "90"]);
    assert!(sim.frames().len() > 20, "it spun");
    assert!(state.camera.yaw != opened.yaw);
    assert_eq!(state.camera.distance, opened.distance);
    assert_eq!(state.camera.target, opened.target);
}

#[test]
fn keys_that_arrive_together_are_drawn_as_one_frame() {
    let mut sim = Sim::new((60, 20), FAST, Duration::from_millis(2));
    let t = sim.at(500);
    for _ in 0..12 {
        sim.key(t, KeyCode::Left);
    }
    sim.key(sim.at(5_000), KeyCode::Char('q'));
    let (sim, state) = run(sim, &["cube", "--spin", "0"]);
    let after: Vec<_> = sim.frames().into_iter().filter(|w| w.at >= t).collect();
    // One frame for the twelve turns (and, on a fast link, it is already exact).
    assert_eq!(after.len(), 1, "{:?}", sim.writes);
    let opened = settings(&["cube"], (60, 20)).args.yaw;
    assert!((state.camera.yaw - (opened - 12.0 * state::TURN_STEP)).abs() < 1e-3);
}

/// Over a slow link the moving frames are cheaper than exact ones, no more than two
/// frames are ever unanswered, and once the keys stop the picture becomes the exact
/// frame of the last view.
#[test]
fn a_slow_link_gets_cheaper_moving_frames_and_an_exact_last_one() {
    let size = (100, 30);
    let argv = ["torus", "--spin", "0", "--shading", "smooth"];
    let mut sim = Sim::new(size, 24_000.0, Duration::from_millis(40));
    for k in 0..40 {
        sim.key(sim.at(200 + 30 * k), KeyCode::Left);
    }
    sim.key(sim.at(8_000), KeyCode::Char('q'));
    let (sim, state) = run(sim, &argv);
    let frames = sim.frames();
    assert!(frames.len() >= 5, "{:?}", sim.writes);
    for w in &sim.writes {
        assert!(
            w.unanswered <= 2,
            "written with {} unanswered: {w:?}",
            w.unanswered
        );
    }
    // Each frame between two questions, whose answers time it on the link.
    assert!(frames.iter().all(|w| w.questions == 2), "{:?}", sim.writes);
    // On the same turn of the keys, an exact repaint costs more than the moving frames.
    let first = frames[0].bytes;
    let moving: Vec<usize> = frames[1..frames.len() - 1]
        .iter()
        .map(|w| w.bytes)
        .collect();
    let mean = moving.iter().sum::<usize>() / moving.len().max(1);
    assert!(mean < first / 2, "moving {moving:?}, first {first}");
    // The link is never asked for more than it carries: the last frame is on screen
    // within a second of the last key, and is the exact frame of the view.
    let last_key = sim.at(200 + 30 * 39);
    let last = frames.last().expect("a frame");
    assert!(
        last.at < last_key + Duration::from_secs(2),
        "{:?}",
        sim.writes
    );
    assert_same_picture(
        &picture(sim.screen.screen(), size.1 - 1),
        &exact_picture(&argv, size, &state.camera),
        &sim.writes,
    );
}

/// A terminal that never answers is paced by its output queue: while the queue is full
/// no frame is written, and quitting does not wait for answers that will not come.
#[test]
fn a_terminal_that_does_not_answer_is_paced_by_its_queue() {
    let mut sim = Sim::new((60, 20), FAST, Duration::from_millis(2));
    sim.answers = false;
    let drained = sim.at(2_000);
    sim.full_until = Some(drained);
    for k in 0..20 {
        sim.key(sim.at(1_000 + 100 * k), KeyCode::Left);
    }
    let quit = sim.at(4_000);
    sim.key(quit, KeyCode::Char('q'));
    let (sim, _) = run(sim, &["cube", "--spin", "0"]);
    let frames = sim.frames();
    assert!(
        frames.iter().all(|w| w.at >= drained),
        "written into a full queue: {:?}",
        sim.writes
    );
    assert!(frames.len() >= 5, "{:?}", sim.writes);
    assert_eq!(sim.now, quit, "quitting waited for answers");
}

/// Quitting gives the screen back at once, then reads the answers still owed, so that
/// they do not reach the shell.
#[test]
fn quitting_reads_the_answers_owed() {
    let mut sim = Sim::new((60, 20), 20_000.0, Duration::from_millis(100));
    sim.key(sim.at(50), KeyCode::Left);
    sim.key(sim.at(60), KeyCode::Char('q'));
    let (sim, _) = run(sim, &["cube", "--spin", "0"]);
    assert!(sim.left_screen);
    assert_eq!(sim.unanswered, 0, "answers left for the shell");
    assert!(sim.inbox.is_empty());
}

/// A resize repaints the whole picture at the new size.
#[test]
fn a_resize_repaints_at_the_new_size() {
    let argv = ["cube", "--spin", "0"];
    // The viewer opens at 60 × 20; the terminal is 80 × 24 when SIGWINCH comes.
    let mut sim = Sim::new((80, 24), FAST, Duration::from_millis(2));
    sim.send(sim.at(300), Msg::Resize);
    sim.key(sim.at(1_000), KeyCode::Char('q'));
    let (sim, state) = run_opened_at(sim, &argv, (60, 20));
    assert!(sim.frames().len() >= 2, "{:?}", sim.writes);
    assert_same_picture(
        &picture(sim.screen.screen(), 23),
        &exact_picture(&argv, (80, 24), &state.camera),
        &sim.writes,
    );
}

#[test]
fn the_help_box_fits_and_is_clipped_without_panic() {
    let mut g = CellGrid::new(80, 24);
    put_help(&mut g);
    assert_ne!(g.get(40, 12), Cell::BLANK);
    for (c, r) in [(3, 3), (1, 1), (0, 0)] {
        put_help(&mut CellGrid::new(c, r));
    }
}
