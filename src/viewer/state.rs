//! What the viewer shows and how keys and the mouse change it: pure logic, no terminal.

use crossterm::event::{
    Event, KeyCode, KeyEvent, KeyEventKind, KeyModifiers, MouseButton, MouseEventKind,
};
use tty3d::{Camera, Mode};

/// Degrees per arrow key press.
pub(super) const TURN_STEP: f32 = 5.0;
/// Distance factor per zoom step.
const ZOOM_STEP: f32 = 1.1;
/// Field-of-view change per `[` or `]`, and its limits.
const FOV_STEP: f32 = 5.0;
const FOV_RANGE: (f32, f32) = (5.0, 170.0);
/// Degrees of yaw per column dragged; pitch per row is twice that (cells are two pixels tall).
const DRAG_DEG_PER_CELL: f32 = 2.0;

/// What the main loop must do after an input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Action {
    /// Nothing visible changed.
    None,
    /// Draw a new frame.
    Redraw,
    /// Forget what is on screen and repaint every cell (Ctrl-L).
    Repaint,
    /// Leave the viewer.
    Quit,
    /// Give the terminal back and stop until resumed (Ctrl-Z).
    Suspend,
    /// Show the next model of the command line (`n`), or the one before (`N`).
    Browse(i8),
}

/// The viewer's state: camera, mode, what is shown over the picture.
#[derive(Clone, Debug)]
pub struct ViewState {
    /// The camera now.
    pub camera: Camera,
    /// The camera that `r` returns to.
    pub home: Camera,
    /// Solid or wireframe.
    pub mode: Mode,
    /// The model's axis that points up (`u` steps through them).
    pub up: tty3d::UpAxis,
    /// Auto-spin speed in degrees of yaw per second (kept while spin is off).
    pub spin_rate: f32,
    /// Whether auto-spin is on.
    pub spinning: bool,
    /// Whether the status line is shown.
    pub status: bool,
    /// Whether the help box is shown.
    pub help: bool,
    /// Whether to print the command line of the current view on exit (`p`).
    pub print_on_exit: bool,
    /// Where a left-button drag was last seen, in cells.
    drag_from: Option<(u16, u16)>,
}

impl ViewState {
    /// The state the viewer opens with.
    pub fn new(camera: Camera, mode: Mode, spin_rate: f32) -> Self {
        ViewState {
            camera,
            home: camera,
            mode,
            up: tty3d::UpAxis::Y,
            spin_rate,
            spinning: spin_rate != 0.0,
            status: true,
            help: false,
            print_on_exit: false,
            drag_from: None,
        }
    }

    /// This state with the model's up axis `up`.
    pub fn with_up(mut self, up: tty3d::UpAxis) -> Self {
        self.up = up;
        self
    }

    /// Turns the camera: yaw is kept in (−180, 180], pitch just under ±90°.
    pub fn turn(&mut self, dyaw: f32, dpitch: f32) {
        let yaw = (self.camera.yaw + dyaw) % 360.0;
        self.camera.yaw = if yaw > 180.0 {
            yaw - 360.0
        } else if yaw <= -180.0 {
            yaw + 360.0
        } else {
            yaw
        };
        self.camera.pitch =
            (self.camera.pitch + dpitch).clamp(-Camera::PITCH_LIMIT, Camera::PITCH_LIMIT);
    }

    fn zoom(&mut self, steps: i32) {
        // Positive steps move closer. The distance stays positive and finite. The factor
        // is multiplied out here rather than left to `powi`, whose expansion is the
        // compiler's and its runtime's to choose.
        let factor = (0..steps.unsigned_abs().min(1000)).fold(1.0f32, |f, _| f * ZOOM_STEP);
        let d = if steps >= 0 {
            self.camera.distance / factor
        } else {
            self.camera.distance * factor
        };
        if d.is_finite() && d > 1e-4 && d < 1e7 {
            self.camera.distance = d;
        }
    }

    /// Applies one input event.
    pub fn on_event(&mut self, event: &Event) -> Action {
        match event {
            Event::Key(key) => self.on_key(key),
            Event::Mouse(m) => match m.kind {
                MouseEventKind::ScrollUp => {
                    self.zoom(1);
                    Action::Redraw
                }
                MouseEventKind::ScrollDown => {
                    self.zoom(-1);
                    Action::Redraw
                }
                MouseEventKind::Down(MouseButton::Left) => {
                    self.drag_from = Some((m.column, m.row));
                    Action::None
                }
                MouseEventKind::Drag(MouseButton::Left) => {
                    let (c0, r0) = self.drag_from.unwrap_or((m.column, m.row));
                    self.drag_from = Some((m.column, m.row));
                    let (dc, dr) = (m.column as f32 - c0 as f32, m.row as f32 - r0 as f32);
                    if dc == 0.0 && dr == 0.0 {
                        return Action::None;
                    }
                    // Dragging right turns the model right (the camera left); dragging up looks from below.
                    self.turn(-dc * DRAG_DEG_PER_CELL, dr * 2.0 * DRAG_DEG_PER_CELL);
                    Action::Redraw
                }
                MouseEventKind::Up(_) => {
                    self.drag_from = None;
                    Action::None
                }
                _ => Action::None,
            },
            _ => Action::None,
        }
    }

    fn on_key(&mut self, key: &KeyEvent) -> Action {
        if key.kind == KeyEventKind::Release {
            return Action::None;
        }
        let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
        match key.code {
            KeyCode::Char('c') if ctrl => Action::Quit,
            KeyCode::Char('z') if ctrl => Action::Suspend,
            KeyCode::Char('l') if ctrl => Action::Repaint,
            _ if ctrl => Action::None,
            KeyCode::Char('q') | KeyCode::Esc => Action::Quit,
            KeyCode::Left | KeyCode::Char('h') => self.turned(-TURN_STEP, 0.0),
            KeyCode::Right | KeyCode::Char('l') => self.turned(TURN_STEP, 0.0),
            KeyCode::Up | KeyCode::Char('k') => self.turned(0.0, TURN_STEP),
            KeyCode::Down | KeyCode::Char('j') => self.turned(0.0, -TURN_STEP),
            KeyCode::Char('+') | KeyCode::Char('=') | KeyCode::PageUp => {
                self.zoom(1);
                Action::Redraw
            }
            KeyCode::Char('-') | KeyCode::Char('_') | KeyCode::PageDown => {
                self.zoom(-1);
                Action::Redraw
            }
            KeyCode::Char('[') => self.fov_by(-FOV_STEP),
            KeyCode::Char(']') => self.fov_by(FOV_STEP),
            KeyCode::Char('w') => {
                self.mode = match self.mode {
                    Mode::Solid => Mode::Wireframe,
                    Mode::Wireframe => Mode::Solid,
                };
                Action::Redraw
            }
            KeyCode::Char('n') => Action::Browse(1),
            KeyCode::Char('N') => Action::Browse(-1),
            KeyCode::Char('u') => {
                self.up = self.up.next();
                Action::Redraw
            }
            KeyCode::Char(' ') => {
                self.spinning = !self.spinning && self.spin_rate != 0.0;
                if self.spin_rate == 0.0 {
                    // --spin 0: space starts a gentle spin rather than doing nothing.
                    self.spin_rate = crate::cli::DEFAULT_SPIN;
                    self.spinning = true;
                }
                Action::Redraw
            }
            KeyCode::Char('r') => {
                self.camera = self.home;
                Action::Redraw
            }
            KeyCode::Char('s') => {
                self.status = !self.status;
                Action::Redraw
            }
            KeyCode::Char('?') => {
                self.help = !self.help;
                Action::Redraw
            }
            KeyCode::Char('p') => {
                self.print_on_exit = true;
                Action::None
            }
            _ => Action::None,
        }
    }

    fn turned(&mut self, dyaw: f32, dpitch: f32) -> Action {
        self.turn(dyaw, dpitch);
        Action::Redraw
    }

    fn fov_by(&mut self, d: f32) -> Action {
        self.camera.fov = (self.camera.fov + d).clamp(FOV_RANGE.0, FOV_RANGE.1);
        Action::Redraw
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crossterm::event::{MouseEvent, MouseEventKind};

    fn key(code: KeyCode) -> Event {
        Event::Key(KeyEvent::new(code, KeyModifiers::NONE))
    }

    fn ctrl(c: char) -> Event {
        Event::Key(KeyEvent::new(KeyCode::Char(c), KeyModifiers::CONTROL))
    }

    fn state() -> ViewState {
        ViewState::new(Camera::default(), Mode::Solid, 20.0)
    }

    #[test]
    fn arrows_and_vim_keys_turn_the_camera() {
        let mut s = state();
        let (yaw, pitch) = (s.camera.yaw, s.camera.pitch);
        assert_eq!(s.on_event(&key(KeyCode::Left)), Action::Redraw);
        assert_eq!(s.camera.yaw, yaw - 5.0);
        s.on_event(&key(KeyCode::Char('l')));
        s.on_event(&key(KeyCode::Char('l')));
        assert_eq!(s.camera.yaw, yaw + 5.0);
        s.on_event(&key(KeyCode::Up));
        s.on_event(&key(KeyCode::Char('j')));
        s.on_event(&key(KeyCode::Char('j')));
        assert_eq!(s.camera.pitch, pitch - 5.0);
    }

    #[test]
    fn pitch_is_clamped_and_yaw_wraps() {
        let mut s = state();
        for _ in 0..100 {
            s.on_event(&key(KeyCode::Up));
        }
        assert_eq!(s.camera.pitch, Camera::PITCH_LIMIT);
        s.turn(400.0, 0.0);
        assert!(s.camera.yaw > -180.0 && s.camera.yaw <= 180.0);
    }

    #[test]
    fn zoom_fov_mode_spin_status_help_and_reset() {
        let mut s = state();
        let d = s.camera.distance;
        s.on_event(&key(KeyCode::Char('+')));
        assert!(s.camera.distance < d);
        s.on_event(&key(KeyCode::PageDown));
        s.on_event(&key(KeyCode::PageDown));
        assert!(s.camera.distance > d);
        s.on_event(&key(KeyCode::Char(']')));
        assert_eq!(s.camera.fov, Camera::DEFAULT_FOV + 5.0);
        for _ in 0..100 {
            s.on_event(&key(KeyCode::Char('[')));
        }
        assert_eq!(s.camera.fov, 5.0);
        s.on_event(&key(KeyCode::Char('w')));
        assert_eq!(s.mode, Mode::Wireframe);
        assert!(s.spinning);
        s.on_event(&key(KeyCode::Char(' ')));
        assert!(!s.spinning);
        s.on_event(&key(KeyCode::Char('s')));
        assert!(!s.status);
        s.on_event(&key(KeyCode::Char('?')));
        assert!(s.help);
        s.on_event(&key(KeyCode::Char('r')));
        assert_eq!(s.camera, s.home);
        assert_eq!(s.on_event(&key(KeyCode::Char('p'))), Action::None);
        assert!(s.print_on_exit);
    }

    #[test]
    fn space_starts_a_spin_even_from_spin_zero() {
        let mut s = ViewState::new(Camera::default(), Mode::Solid, 0.0);
        assert!(!s.spinning);
        s.on_event(&key(KeyCode::Char(' ')));
        assert!(s.spinning && s.spin_rate > 0.0);
    }

    #[test]
    fn quitting_suspending_and_repainting() {
        let mut s = state();
        assert_eq!(s.on_event(&key(KeyCode::Char('q'))), Action::Quit);
        assert_eq!(s.on_event(&key(KeyCode::Esc)), Action::Quit);
        assert_eq!(s.on_event(&ctrl('c')), Action::Quit);
        assert_eq!(s.on_event(&ctrl('z')), Action::Suspend);
        assert_eq!(s.on_event(&ctrl('l')), Action::Repaint);
        assert_eq!(s.on_event(&key(KeyCode::Char('x'))), Action::None);
    }

    #[test]
    fn the_mouse_drags_and_zooms() {
        let mut s = state();
        let mouse = |kind, column, row| {
            Event::Mouse(MouseEvent {
                kind,
                column,
                row,
                modifiers: KeyModifiers::NONE,
            })
        };
        let yaw = s.camera.yaw;
        s.on_event(&mouse(MouseEventKind::Down(MouseButton::Left), 10, 5));
        assert_eq!(
            s.on_event(&mouse(MouseEventKind::Drag(MouseButton::Left), 13, 5)),
            Action::Redraw
        );
        assert_eq!(s.camera.yaw, yaw - 3.0 * DRAG_DEG_PER_CELL);
        s.on_event(&mouse(MouseEventKind::Up(MouseButton::Left), 13, 5));
        let d = s.camera.distance;
        s.on_event(&mouse(MouseEventKind::ScrollUp, 0, 0));
        assert!(s.camera.distance < d);
    }
}
