//! Everything the main loop waits for, in one channel: key and mouse events, resizes
//! and signals. The loop blocks on the channel, so a still scene uses no CPU.

use std::sync::mpsc::Sender;
use std::time::Duration;

use signal_hook::consts::{SIGCONT, SIGHUP, SIGINT, SIGTERM, SIGTSTP};

use super::terminal;

/// One thing that happened.
#[derive(Debug)]
pub enum Msg {
    /// A key, the mouse, a resize, from the terminal.
    Event(crossterm::event::Event),
    /// The terminal cannot be read any more (the connection is gone).
    InputClosed,
    /// SIGTERM, SIGHUP or SIGINT: leave now.
    Terminate(i32),
    /// SIGTSTP from outside (`kill -TSTP`): suspend as Ctrl-Z does.
    Suspend,
    /// SIGCONT: we were stopped and go on; the terminal may have been changed meanwhile.
    Continued,
}

/// Reads terminal events on a thread of their own and sends them on.
pub fn spawn_input(tx: Sender<Msg>) {
    std::thread::spawn(move || {
        loop {
            let msg = match crossterm::event::read() {
                Ok(event) => Msg::Event(event),
                Err(_) => Msg::InputClosed,
            };
            let closed = matches!(msg, Msg::InputClosed);
            if tx.send(msg).is_err() || closed {
                return;
            }
        }
    });
}

/// Turns signals into messages. If the main loop has not given the terminal back within
/// a second of a terminating signal (stuck writing to a dead link), this thread does, and
/// exits with 128 + the signal number.
pub fn spawn_signals(tx: Sender<Msg>) -> std::io::Result<()> {
    let mut signals =
        signal_hook::iterator::Signals::new([SIGTERM, SIGHUP, SIGINT, SIGTSTP, SIGCONT])?;
    std::thread::spawn(move || {
        for sig in signals.forever() {
            let msg = match sig {
                SIGTSTP => Msg::Suspend,
                SIGCONT => Msg::Continued,
                other => Msg::Terminate(other),
            };
            let terminate = matches!(msg, Msg::Terminate(_));
            let _ = tx.send(msg);
            if terminate {
                std::thread::sleep(Duration::from_secs(1));
                terminal::restore();
                std::process::exit(128 + sig);
            }
        }
    });
    Ok(())
}
