//! What the viewer's loop needs from outside it: a terminal to write to, and a clock to
//! wait in for the next message. The real ones are the tty and the system clock
//! ([`Tty`]); a test gives a simulated terminal whose time passes only when the loop
//! waits, so the loop's pacing is tested without a pseudo-terminal or sleeps.

use std::io;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::time::Instant;

use super::input::Msg;
use super::terminal;

/// The terminal, as the loop writes to it.
pub trait Terminal {
    /// Writes all of `bytes` to the terminal.
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()>;
    /// Bytes written that the terminal has not taken yet, or 0 where it cannot be told.
    fn backlog(&self) -> usize;
    /// The terminal's size in cells: (columns, rows).
    fn size(&self) -> io::Result<(u16, u16)>;
    /// Gives the screen back (main screen, cursor, colours, mouse off), staying in raw
    /// mode so that the answers still owed are read, not echoed.
    fn leave_screen(&mut self);
    /// Gives the terminal back, stops the process when `stop` (Ctrl-Z; otherwise it was
    /// stopped from outside and goes on), and takes the viewer's modes up again.
    fn suspend(&mut self, stop: bool) -> io::Result<()>;
}

/// The time, and waiting in it for the next message.
pub trait Clock {
    /// Now.
    fn now(&self) -> Instant;
    /// The next message, waiting for it until `until` (for ever when `None`): `Ok(None)`
    /// when that time came first, `Err(Closed)` when no message can come any more.
    fn recv(&mut self, until: Option<Instant>) -> Result<Option<Msg>, Closed>;
    /// A message that is already waiting, without waiting.
    fn try_recv(&mut self) -> Option<Msg>;
}

/// No message can come any more.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Closed;

/// The real terminal (standard output, in the viewer's modes while this lives) and the
/// system clock, with the channel the input and signal threads send on.
pub struct Tty {
    rx: Receiver<Msg>,
    guard: terminal::Guard,
}

impl Tty {
    /// The terminal in the viewer's modes, `guard` giving them back, messages from `rx`.
    pub fn new(rx: Receiver<Msg>, guard: terminal::Guard) -> Self {
        Tty { rx, guard }
    }
}

impl Terminal for Tty {
    fn write_all(&mut self, bytes: &[u8]) -> io::Result<()> {
        terminal::write_all(bytes)
    }

    fn backlog(&self) -> usize {
        terminal::output_backlog()
    }

    fn size(&self) -> io::Result<(u16, u16)> {
        crossterm::terminal::size()
    }

    fn leave_screen(&mut self) {
        terminal::leave_screen();
    }

    fn suspend(&mut self, stop: bool) -> io::Result<()> {
        self.guard.suspend_and_resume(|| {
            if stop {
                let _ = signal_hook::low_level::raise(signal_hook::consts::SIGSTOP);
            }
        })
    }
}

impl Clock for Tty {
    fn now(&self) -> Instant {
        Instant::now()
    }

    fn recv(&mut self, until: Option<Instant>) -> Result<Option<Msg>, Closed> {
        match until {
            Some(t) => match self
                .rx
                .recv_timeout(t.saturating_duration_since(Instant::now()))
            {
                Ok(m) => Ok(Some(m)),
                Err(RecvTimeoutError::Timeout) => Ok(None),
                Err(RecvTimeoutError::Disconnected) => Err(Closed),
            },
            None => self.rx.recv().map(Some).map_err(|_| Closed),
        }
    }

    fn try_recv(&mut self) -> Option<Msg> {
        self.rx.try_recv().ok()
    }
}
