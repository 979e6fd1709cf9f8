//! The interactive viewer: the same renderer and encoder as one frame, drawn again as the
//! camera moves, writing only the cells that changed.
//!
//! The loop waits on one channel for keys, mouse, resizes, signals and the terminal's
//! answers, so a still scene costs no CPU and writes no bytes. A frame is drawn when
//! something changed (or the model spins), the frame interval has passed and the link
//! allows it (see [`link`]: at most two frames unanswered by the terminal); inputs that
//! arrived meanwhile are all applied first, so key repeats coalesce into one frame. A
//! moving frame is written at the best rung of the quality ladder that the link carries
//! within the frame interval; once the scene is still, the picture is brought to the
//! exact frame. A terminal that does not answer is paced as before: frames are dropped
//! while the tty's output queue is not empty, and the interval grows while writes block.
//!
//! The loop reaches the terminal and the time only through [`host`]'s two traits, so its
//! tests (in `tests.rs`) run it against a simulated link, with no pseudo-terminal or sleep.

mod host;
mod input;
mod keys;
mod link;
mod state;
mod terminal;
#[cfg(test)]
mod tests;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use anyhow::Context;

use tty3d::{Camera, Cell, CellGrid, Mesh, Mode, PixelAspect, Presenter, Quality, RenderOptions};

use crate::cli::{ModeArg, QualityArg, Settings, Shown, value_name};

use host::{Clock, Terminal, Tty};
use input::Msg;
use link::{Gate, LADDER, Link, Pacing};
use state::{Action, ViewState};

/// Frames are held back while the terminal's output queue holds more than this.
const BACKLOG_LIMIT: usize = 1024;

/// The scene must have been still this long (or two frame intervals, if longer) before
/// the picture is brought to exact: longer than a held key's repeat, so that a turn
/// with the keys is not interrupted by exact frames between its steps.
const SETTLE: Duration = Duration::from_millis(60);

pub use terminal::end_by_signal;

/// How the viewer ended.
#[derive(Clone, Debug, Default)]
pub struct Outcome {
    /// The one-frame command line of the last view, when `p` was pressed.
    pub command: Option<String>,
    /// The signal that ended it (SIGTERM, SIGHUP, SIGQUIT, …), if one did.
    pub signal: Option<i32>,
}

/// Runs the viewer until the user quits, a signal ends it or the terminal goes away;
/// it opens at `camera`.
pub fn run(
    mesh: Mesh,
    settings: &Settings,
    camera: Camera,
    load: &LoadModel<'_>,
) -> anyhow::Result<Outcome> {
    let trace = match std::env::var_os("TTY3D_TRACE") {
        Some(path) => Some((
            std::fs::File::create(&path).with_context(|| {
                format!("cannot write the trace file {}", path.to_string_lossy())
            })?,
            Instant::now(),
        )),
        None => None,
    };
    terminal::install_panic_hook();
    let (tx, rx) = mpsc::channel();
    input::spawn_signals(tx.clone())?;
    let guard = terminal::enter()?;
    let answering = Arc::new(AtomicBool::new(false));
    input::spawn_input(tx, answering.clone());
    let tty = Tty::new(rx, guard);
    let size = tty.size()?;
    let mut viewer = Viewer::new(tty, mesh, settings, camera, size, answering);
    viewer.trace = trace;
    viewer.load = Some(load);
    let outcome = viewer.run();
    terminal::restore();
    outcome?;
    Ok(Outcome {
        command: viewer.state.print_on_exit.then(|| viewer.command_line()),
        signal: viewer.signal,
    })
}

/// Loads and fits a model named on the command line; the error is one line.
pub type LoadModel<'a> = dyn Fn(&std::ffi::OsStr) -> Result<Mesh, String> + 'a;

/// What the loop should do after a message.
enum Flow {
    Continue,
    Draw,
    Quit,
}

struct Viewer<'a, T: Terminal + Clock> {
    /// The terminal and the clock.
    io: T,
    /// The model shown (empty while the one browsed to could not be read).
    mesh: Mesh,
    /// Which of the command line's models it is.
    shown: usize,
    /// Why the model browsed to could not be read.
    load_error: Option<String>,
    /// Loads (and fits) another model of the command line, for `n` and `N`.
    load: Option<&'a LoadModel<'a>>,
    settings: &'a Settings,
    /// Lighting, anti-aliasing and background from the settings (the mode and pixel
    /// aspect are set for each frame).
    options: RenderOptions,
    state: ViewState,
    size: (u16, u16),
    /// Renderer, buffers, the screen's cells: the picture as drawn.
    presenter: Presenter,
    out: Vec<u8>,
    /// The time between frames now: 1/fps, longer while the link is behind.
    interval: Duration,
    /// When frames may be written, and the link's rate.
    link: Link,
    /// Told to the input thread: whether answers are owed.
    answering: Arc<AtomicBool>,
    /// The rung of the quality ladder that moving frames are written at.
    rung: usize,
    /// Whether the screen may differ from the exact frame of the view (a moving frame
    /// was written below full quality), so that a still scene still has a frame to draw.
    rough: bool,
    /// When auto-spin last advanced the yaw.
    spun_at: Instant,
    /// When the last frame was drawn, and the frame rate and size measured so far.
    drawn_at: Option<Instant>,
    fps: f32,
    bytes: usize,
    /// The signal that ended the viewer.
    signal: Option<i32>,
    /// Whether the terminal can no longer be read.
    input_closed: bool,
    /// `TTY3D_TRACE`: where each frame is noted, and when the viewer started.
    trace: Option<(std::fs::File, Instant)>,
}

impl<'a, T: Terminal + Clock> Viewer<'a, T> {
    fn new(
        io: T,
        mesh: Mesh,
        settings: &'a Settings,
        camera: Camera,
        size: (u16, u16),
        answering: Arc<AtomicBool>,
    ) -> Self {
        let args = &settings.args;
        let now = io.now();
        Viewer {
            io,
            mesh,
            shown: 0,
            load_error: None,
            load: None,
            settings,
            options: settings.render_options(),
            state: ViewState::new(camera, args.mode.into(), args.spin).with_up(args.up.into()),
            size,
            presenter: Presenter::new(settings.encoding()),
            out: Vec::new(),
            interval: Duration::from_secs_f64(1.0 / args.fps.max(1) as f64),
            link: Link::new(args.max_rate),
            answering,
            rung: 0,
            rough: false,
            spun_at: now,
            drawn_at: None,
            fps: 0.0,
            bytes: 0,
            signal: None,
            input_closed: false,
            trace: None,
        }
    }

    /// The time between frames at `--fps`.
    fn base_interval(&self) -> Duration {
        Duration::from_secs_f64(1.0 / self.settings.args.fps.max(1) as f64)
    }

    fn run(&mut self) -> anyhow::Result<()> {
        // The first question goes before any frame, so that its answer comes at once
        // however large the first frame is.
        self.ask_alone()?;
        let mut dirty = true;
        let mut earliest = self.io.now();
        let mut still_from = earliest;
        let mut was_spinning = self.state.spinning;
        loop {
            let now = self.io.now();
            self.link.tick(now);
            self.answering
                .store(self.link.owed() > 0, Ordering::Relaxed);
            let moving = dirty || self.state.spinning;
            let settle = SETTLE.max(self.base_interval() * 2);
            // Wait: for input only when there is nothing to draw, else at most until the
            // next frame is due and the link allows it.
            let due = if moving {
                Some(earliest)
            } else if self.rough {
                Some(earliest.max(still_from + settle))
            } else {
                None
            };
            let wake = due.and_then(|due| match self.link.gate(now) {
                Gate::Open => Some(due),
                Gate::Until(t) => Some(due.max(t)),
                Gate::Answer(deadline) => deadline,
            });
            let Ok(first) = self.io.recv(wake) else {
                return Ok(());
            };
            // Apply everything that is waiting before drawing once.
            let mut next = first;
            while let Some(msg) = next {
                match self.handle(msg)? {
                    Flow::Quit => return self.quit(),
                    Flow::Draw => dirty = true,
                    Flow::Continue => {}
                }
                next = self.io.try_recv();
            }
            let now = self.io.now();
            self.link.tick(now);
            if self.state.spinning && !was_spinning {
                self.spun_at = now; // start from here, without a jump
            }
            was_spinning = self.state.spinning;
            let moving = dirty || self.state.spinning;
            if moving {
                still_from = now;
            }
            let refine = !moving && self.rough && now >= still_from + settle;
            if !(moving || refine) || now < earliest || self.link.gate(now) != Gate::Open {
                continue;
            }
            if self.io.backlog() > BACKLOG_LIMIT {
                // The terminal has not taken the last frame: skip this one.
                earliest = now + self.interval;
                continue;
            }
            if self.state.spinning {
                let dt = now.duration_since(self.spun_at).as_secs_f32();
                self.state.turn(self.state.spin_rate * dt, 0.0);
                self.spun_at = now;
            }
            let took = self.draw(moving)?;
            self.pace(took);
            earliest = now + self.interval;
            dirty = false;
        }
    }

    /// Writes the question alone (at the start, and after a suspend).
    fn ask_alone(&mut self) -> anyhow::Result<()> {
        if self.link.asking() {
            // Before the answer can come: its `ESC` must not be taken for the key.
            self.answering.store(true, Ordering::Relaxed);
            self.io.write_all(link::QUESTION)?;
            self.link.wrote(self.io.now(), link::QUESTION.len(), false);
        }
        Ok(())
    }

    /// Leaves the viewer: gives the screen back at once, then waits a little for the
    /// answers still owed, so that they do not reach the shell as typed text.
    fn quit(&mut self) -> anyhow::Result<()> {
        self.io.leave_screen();
        self.settle_answers();
        Ok(())
    }

    /// Reads the answers owed, for at most the time they should take to come.
    fn settle_answers(&mut self) {
        // No answers come from a terminal that does not answer, or that has gone; one
        // still being probed may answer yet (a regression left the first answers of a
        // slow link to the shell when the viewer quit before they came).
        let gone = self.input_closed || self.signal == Some(signal_hook::consts::SIGHUP);
        if self.link.pacing() == Pacing::Local || gone {
            return;
        }
        let start = self.io.now();
        let latest = start + link::QUIT_WAIT;
        let mut until = start + self.link.answers_due(start);
        while self.link.owed() > 0 {
            match self.io.recv(Some(until)) {
                Ok(Some(Msg::Answer(t))) => {
                    // The first answer says the terminal answers; each one, how much is
                    // still on the way.
                    self.link.answer(t);
                    let now = self.io.now();
                    until = (now + self.link.answers_due(now)).min(latest);
                }
                Ok(Some(Msg::Terminate(sig))) => {
                    self.signal = Some(sig);
                    break;
                }
                Ok(Some(Msg::InputClosed)) | Err(_) => {
                    self.input_closed = true;
                    break;
                }
                Ok(Some(_)) => {}
                Ok(None) => break,
            }
        }
    }

    fn handle(&mut self, msg: Msg) -> anyhow::Result<Flow> {
        let action = match msg {
            Msg::Answer(at) => {
                self.link.answer(at);
                Action::None
            }
            Msg::Resize => {
                if let Ok(size) = self.io.size() {
                    self.size = size;
                }
                Action::Repaint
            }
            Msg::Event(event) => self.state.on_event(&event),
            Msg::InputClosed => {
                self.input_closed = true;
                Action::Quit
            }
            Msg::Terminate(sig) => {
                self.signal = Some(sig);
                Action::Quit
            }
            Msg::Suspend => Action::Suspend,
            Msg::Continued => {
                // Stopped from outside: the shell may have reset the terminal meanwhile,
                // and read the answers owed.
                self.io.suspend(false)?;
                self.link.forget();
                self.ask_alone()?;
                Action::Repaint
            }
        };
        Ok(match action {
            Action::None => Flow::Continue,
            Action::Redraw => Flow::Draw,
            Action::Repaint => {
                self.presenter.invalidate();
                Flow::Draw
            }
            Action::Quit => Flow::Quit,
            Action::Browse(step) => {
                self.browse(step);
                Flow::Draw
            }
            Action::Suspend => {
                self.io.leave_screen();
                self.settle_answers();
                self.io.suspend(true)?;
                self.link.forget();
                self.ask_alone()?;
                if let Ok(size) = self.io.size() {
                    self.size = size;
                }
                self.presenter.invalidate();
                Flow::Draw
            }
        })
    }

    /// Shows the model `step` places on in the command line's list (wrapping around), at
    /// the current view, refitted: the turntable distance for it at this pitch.
    fn browse(&mut self, step: i8) {
        let models = self.settings.args.models();
        let Some(load) = self.load.filter(|_| models.len() > 1) else {
            return;
        };
        let n = models.len() as i64;
        self.shown = (self.shown as i64 + step as i64).rem_euclid(n) as usize;
        match load(models[self.shown]) {
            Ok(mesh) => {
                self.mesh = mesh;
                self.load_error = None;
            }
            Err(e) => {
                self.mesh = Mesh::new();
                self.load_error = Some(e);
            }
        }
        let pixels = self
            .presenter
            .encoding()
            .pixels_for(self.size.0 as u32, self.frame_rows() as u32);
        let camera = self.settings.camera_from(
            self.state.camera,
            &self.mesh,
            pixels,
            crate::cli::Motion::Turning,
        );
        self.state.camera = camera;
        self.state.home = camera;
    }

    /// The rows the picture takes: all but the status line, when it is shown.
    fn frame_rows(&self) -> u16 {
        let rows = self.size.1;
        if self.state.status && rows >= 2 {
            rows - 1
        } else {
            rows
        }
    }

    /// Renders, composes and writes one frame (a moving one at the rung of the ladder
    /// that fits the link, a still one exact); returns how long the write took.
    fn draw(&mut self, moving: bool) -> anyhow::Result<Duration> {
        let (cols, rows) = self.size;
        let frame_rows = self.frame_rows();
        let options = self
            .options
            .with_mode(self.state.mode)
            .with_pixel_aspect(PixelAspect(self.settings.pixel_aspect()));
        // Composed before the grid is borrowed for drawing over.
        let status = (frame_rows < rows).then(|| self.status_line(moving));
        let grid = self.presenter.render_scene(
            &[(&self.mesh, self.state.up.to_world())],
            &self.state.camera,
            &options,
            (cols, rows),
            frame_rows,
        );
        if let Some(status) = status {
            for c in 0..cols {
                grid.set(c, frame_rows, Cell::BLANK);
            }
            grid.put_text(0, frame_rows, &status);
        }
        if let Some(e) = &self.load_error {
            put_centred(grid, frame_rows, e);
        }
        if self.state.help {
            put_help(grid);
        }
        let tolerance = self.settings.args.tolerance;
        let budget = self.link.budget(self.base_interval());
        let quality = |rung: usize| Quality {
            tolerance,
            reuse: LADDER[rung],
        };
        // Each frame between two questions: their answers time it on the link.
        let asking = self.link.asking();
        let lead: &[u8] = if asking { link::QUESTION } else { b"" };
        let (presenter, out) = (&mut self.presenter, &mut self.out);
        let mut plan = |q: Quality| {
            out.clear();
            out.extend_from_slice(lead);
            presenter.plan(q, out)
        };
        let n = if !moving {
            self.rough = false;
            plan(Quality::EXACT)
        } else if self.settings.args.quality == QualityArg::Exact {
            self.rough = tolerance > 0;
            plan(quality(0))
        } else {
            self.rung = link::choose_rung(self.rung, budget, |r| plan(quality(r)));
            self.rough = self.rung > 0 || tolerance > 0;
            self.out.len() - lead.len()
        };
        self.presenter.commit();
        let start = self.io.now();
        if n > 0 {
            if asking {
                self.answering.store(true, Ordering::Relaxed);
                self.out.extend_from_slice(link::QUESTION);
            }
            self.io.write_all(&self.out)?;
            self.bytes = self.out.len();
            self.link.wrote(start, self.bytes, asking);
            self.trace_frame(start);
        }
        let now = self.io.now();
        if let Some(prev) = self.drawn_at {
            let rate = 1.0 / now.duration_since(prev).as_secs_f32().max(1e-3);
            self.fps = if self.fps == 0.0 {
                rate
            } else {
                0.8 * self.fps + 0.2 * rate
            };
        }
        self.drawn_at = Some(now);
        Ok(now - start)
    }

    /// With `TTY3D_TRACE`, one line for the frame just written: when, its bytes, the
    /// reuse it was written with, the camera, and the link as measured.
    fn trace_frame(&mut self, at: Instant) {
        let Some((out, started)) = &mut self.trace else {
            return;
        };
        let c = &self.state.camera;
        let line = format!(
            "t={:.4} bytes={} reuse={} yaw={} pitch={} distance={} fov={} rate={:.0} rtt={:.4}\n",
            at.duration_since(*started).as_secs_f64(),
            self.bytes,
            if self.rough { LADDER[self.rung] } else { 0 },
            c.yaw,
            c.pitch,
            c.distance,
            c.fov,
            self.link.rate().unwrap_or(0.0),
            self.link.rtt().unwrap_or(0.0),
        );
        // A diagnostic: a trace that cannot be written is not worth stopping the viewer.
        let _ = std::io::Write::write_all(out, line.as_bytes());
    }

    /// Lengthens the frame interval while writes block (the link is behind), and brings
    /// it back to 1/fps when they do not.
    fn pace(&mut self, took: Duration) {
        let base = self.base_interval();
        self.interval = if took > base / 2 {
            (took * 2).clamp(base, Duration::from_secs(1))
        } else {
            self.interval.mul_f32(0.9).max(base)
        };
    }

    /// The status line of a frame; a moving one tells the colour reuse of the frame
    /// before (this one's is chosen once the line is part of it), a still one is exact.
    fn status_line(&self, moving: bool) -> String {
        let c = &self.state.camera;
        let fps = if self.state.spinning {
            format!("{:.0} fps", self.fps)
        } else {
            "still".to_string()
        };
        format!(
            " {} │ {} triangles │ {}{} │ {} {} │ yaw {:.0}° pitch {:.0}° distance {:.2} fov {:.0}° │ {fps} │ {} B/frame │ {}{} │ ? keys",
            self.model_name(),
            self.mesh.triangle_count(),
            self.mode_name(),
            match self.state.up {
                tty3d::UpAxis::Y => String::new(),
                up => format!(" │ up {}", up.name()),
            } + &self.textures_shown(),
            value_name(self.settings.args.glyphs),
            value_name(self.settings.color()),
            c.yaw,
            c.pitch,
            c.distance,
            c.fov,
            self.bytes,
            self.link.describe(),
            match LADDER[self.rung] {
                r if r > 0 && moving && self.rough => format!(" colours ±{r}"),
                _ => String::new(),
            }
        )
    }

    /// The model shown, for the status line: its name, and which of several it is.
    fn model_name(&self) -> String {
        let models = self.settings.args.models();
        let name = models[self.shown].to_string_lossy();
        if models.len() > 1 {
            format!("[{}/{}] {name}", self.shown + 1, models.len())
        } else {
            name.into_owned()
        }
    }

    /// The model's textures, for the status line: how many, or that they are off.
    fn textures_shown(&self) -> String {
        let mut seen: Vec<*const tty3d::Texture> = Vec::new();
        for m in self.mesh.materials() {
            if let Some(t) = &m.texture {
                let p = std::sync::Arc::as_ptr(&t.texture);
                if !seen.contains(&p) {
                    seen.push(p);
                }
            }
        }
        match (seen.len(), self.settings.args.no_textures) {
            (0, _) => String::new(),
            (_, true) => " │ textures off".into(),
            (1, false) => " │ 1 texture".into(),
            (n, false) => format!(" │ {n} textures"),
        }
    }

    /// The drawing mode as `--mode` spells it.
    fn mode_name(&self) -> String {
        value_name(match self.state.mode {
            Mode::Solid => ModeArg::Solid,
            Mode::Wireframe => ModeArg::Wireframe,
        })
    }

    /// The command that renders the current view as one frame, at the picture's size.
    fn command_line(&self) -> String {
        self.settings.command_line_for(
            self.settings.args.models()[self.shown],
            &Shown {
                camera: self.state.camera,
                mode: self.state.mode,
                up: self.state.up,
                cols: self.size.0,
                rows: self.frame_rows(),
            },
        )
    }
}

const HELP: &[&str] = &[
    "tty3d keys",
    "",
    "← → h l         turn (yaw)",
    "↑ ↓ k j         tilt (pitch)",
    "+ - PgUp PgDn   zoom (and the wheel)",
    "[ ]             field of view",
    "drag            orbit with the mouse",
    "w               solid / wireframe",
    "n N             next / previous model",
    "u               which axis is up (y z -y -z x -x)",
    "space           spin on / off",
    "r               reset the view",
    "s               status line",
    "p               print this view's command on exit",
    "Ctrl-L          repaint",
    "Ctrl-Z          suspend",
    "q Esc Ctrl-C    quit",
    "?               close this help",
];

/// Writes `text` in the middle of the top `rows` rows of the grid, cut to its width.
fn put_centred(grid: &mut CellGrid, rows: u16, text: &str) {
    let width = grid.cols() as usize;
    let shown: String = text.chars().take(width).collect();
    let col = (width - shown.chars().count()) / 2;
    grid.put_text(col as u16, rows / 2, &shown);
}

/// Draws the key list in a box in the middle of the grid (clipped when it does not fit).
fn put_help(grid: &mut CellGrid) {
    let inner = HELP.iter().map(|l| l.chars().count()).max().unwrap_or(0) as u16 + 2;
    let (w, h) = (inner + 2, HELP.len() as u16 + 2);
    let (x0, y0) = (
        grid.cols().saturating_sub(w) / 2,
        grid.rows().saturating_sub(h) / 2,
    );
    let bar = "─".repeat(inner as usize);
    grid.put_text(x0, y0, &format!("┌{bar}┐"));
    for (k, line) in HELP.iter().enumerate() {
        let pad = inner as usize - 1 - line.chars().count();
        grid.put_text(
            x0,
            y0 + 1 + k as u16,
            &format!("│ {line}{}│", " ".repeat(pad)),
        );
    }
    grid.put_text(x0, y0 + h - 1, &format!("└{bar}┘"));
}
