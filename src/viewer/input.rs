//! Everything the main loop waits for, in one channel: key and mouse events, resizes
//! and signals. The loop blocks on the channel, so a still scene uses no CPU; the input
//! thread blocks in `poll`, the signal thread on signal-hook's pipe.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::Sender;
use std::time::{Duration, Instant};

use signal_hook::consts::{
    SIGABRT, SIGALRM, SIGCONT, SIGHUP, SIGINT, SIGPROF, SIGQUIT, SIGSYS, SIGTERM, SIGTSTP, SIGUSR1,
    SIGUSR2, SIGVTALRM, SIGWINCH, SIGXCPU, SIGXFSZ,
};

use super::keys::{Input, InputParser, Pending};
use super::terminal;

/// One thing that happened.
#[derive(Debug)]
pub enum Msg {
    /// A key or the mouse.
    Event(crossterm::event::Event),
    /// The terminal answered a status report; when its bytes were read.
    Answer(Instant),
    /// SIGWINCH: the terminal has a new size.
    Resize,
    /// The terminal cannot be read any more (the connection is gone).
    InputClosed,
    /// A signal whose default action ends the process (SIGTERM, SIGHUP, SIGQUIT, …): leave now.
    Terminate(i32),
    /// SIGTSTP from outside (`kill -TSTP`): suspend as Ctrl-Z does.
    Suspend,
    /// SIGCONT: we were stopped and go on; the terminal may have been changed meanwhile.
    Continued,
}

/// How long the rest of an escape sequence may take to arrive before a lone `ESC` is
/// taken for the Escape key: long enough for a link that cuts `ESC` from `[A` (a
/// regression quit the viewer on an arrow key cut by 50 ms), short enough that Escape
/// still quits at once to the eye.
const ESCAPE_WAIT_MS: i32 = 150;
/// The same while the terminal owes answers to status reports, whose `ESC` a slow
/// link may deliver before the rest.
const ESCAPE_WAIT_ANSWERING_MS: i32 = 250;
/// How long the rest of a longer unfinished sequence (`ESC [`, part of a character)
/// may take before its start is dropped; it is never read as keys.
const SEQUENCE_WAIT_MS: i32 = 1000;

/// Reads the terminal (stdin) on a thread of its own and sends its key and mouse
/// events and its answers on. `answering` says whether answers are owed now.
pub fn spawn_input(tx: Sender<Msg>, answering: Arc<AtomicBool>) {
    std::thread::spawn(move || {
        let mut parser = InputParser::new();
        let mut events = Vec::new();
        let mut buf = [0u8; 1024];
        loop {
            // While a sequence is unfinished, wait only so long for the rest of it.
            let timeout = match parser.pending() {
                Pending::Nothing => -1,
                Pending::Escape if answering.load(Ordering::Relaxed) => ESCAPE_WAIT_ANSWERING_MS,
                Pending::Escape => ESCAPE_WAIT_MS,
                Pending::Sequence => SEQUENCE_WAIT_MS,
            };
            match wait_readable(timeout) {
                Ok(true) => match read_stdin(&mut buf) {
                    Ok(0) | Err(_) => {
                        let _ = tx.send(Msg::InputClosed);
                        return;
                    }
                    Ok(n) => parser.feed(&buf[..n], &mut events),
                },
                Ok(false) => parser.flush(&mut events),
                Err(_) => {
                    let _ = tx.send(Msg::InputClosed);
                    return;
                }
            }
            let now = Instant::now();
            for input in events.drain(..) {
                let msg = match input {
                    Input::Event(event) => Msg::Event(event),
                    Input::Answer => Msg::Answer(now),
                };
                if tx.send(msg).is_err() {
                    return;
                }
            }
        }
    });
}

/// Waits until stdin can be read (level-triggered `poll`), at most `timeout_ms` (−1: for ever).
fn wait_readable(timeout_ms: i32) -> std::io::Result<bool> {
    let mut fd = libc::pollfd {
        fd: libc::STDIN_FILENO,
        events: libc::POLLIN,
        revents: 0,
    };
    loop {
        // SAFETY: one valid pollfd, and the count says one.
        let rc = unsafe { libc::poll(&mut fd, 1, timeout_ms) };
        if rc >= 0 {
            // POLLHUP / POLLERR also make the next read report the end.
            return Ok(rc > 0);
        }
        let e = std::io::Error::last_os_error();
        if e.kind() != std::io::ErrorKind::Interrupted {
            return Err(e);
        }
    }
}

fn read_stdin(buf: &mut [u8]) -> std::io::Result<usize> {
    loop {
        // SAFETY: the pointer and length describe `buf`, which outlives the call.
        let n = unsafe { libc::read(libc::STDIN_FILENO, buf.as_mut_ptr().cast(), buf.len()) };
        if n >= 0 {
            return Ok(n as usize);
        }
        let e = std::io::Error::last_os_error();
        if e.kind() != std::io::ErrorKind::Interrupted {
            return Err(e);
        }
    }
}

/// The signals whose default action ends the process, and that can be caught: each
/// must give the terminal back before the process ends. (SIGPIPE is left out: the Rust
/// runtime ignores it, and a broken pipe is an error from `write` instead; SIGBUS,
/// SIGSEGV, SIGILL and SIGFPE come from a fault in the process itself, where returning
/// from a handler would fault again; SIGTRAP belongs to debuggers.)
const TERMINATING: &[i32] = &[
    SIGTERM,
    SIGHUP,
    SIGINT,
    SIGQUIT,
    SIGABRT,
    SIGALRM,
    SIGUSR1,
    SIGUSR2,
    SIGVTALRM,
    SIGPROF,
    SIGXCPU,
    SIGXFSZ,
    SIGSYS,
    #[cfg(any(target_os = "linux", target_os = "android"))]
    libc::SIGPOLL,
    #[cfg(any(target_os = "linux", target_os = "android"))]
    libc::SIGPWR,
    #[cfg(any(target_os = "linux", target_os = "android"))]
    libc::SIGSTKFLT,
];

/// Turns signals into messages. If the main loop has not given the terminal back within
/// a second of a terminating signal (stuck writing to a dead link), this thread does,
/// and ends the process as the signal would have.
pub fn spawn_signals(tx: Sender<Msg>) -> std::io::Result<()> {
    let mut signals = signal_hook::iterator::Signals::new(
        TERMINATING
            .iter()
            .copied()
            .chain([SIGTSTP, SIGCONT, SIGWINCH]),
    )?;
    std::thread::spawn(move || {
        for sig in signals.forever() {
            let msg = match sig {
                SIGTSTP => Msg::Suspend,
                SIGCONT => Msg::Continued,
                SIGWINCH => Msg::Resize,
                other => Msg::Terminate(other),
            };
            let terminate = matches!(msg, Msg::Terminate(_));
            let _ = tx.send(msg);
            if terminate {
                std::thread::sleep(Duration::from_secs(1));
                terminal::end_by_signal(sig);
            }
        }
    });
    Ok(())
}
