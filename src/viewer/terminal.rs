//! The terminal's modes: entering the viewer's (raw, alternate screen, hidden cursor,
//! mouse), and giving them back on every way out, exactly once.
//!
//! [`restore`] may run from the main loop, a drop guard, the panic hook or the signal
//! thread; it writes straight to the file descriptor so that it never waits on a lock
//! held by a thread that is stuck or panicking. Leaving takes two steps, so that the
//! screen is given back at once and raw mode a moment later, once the terminal's last
//! answers are in.

use std::io;
use std::sync::atomic::{AtomicBool, Ordering};

/// Whether the terminal shows the viewer's screen (alternate screen, hidden cursor, mouse) now.
static ACTIVE: AtomicBool = AtomicBool::new(false);
/// Whether the terminal is in raw mode now.
static RAW: AtomicBool = AtomicBool::new(false);

/// Alternate screen, hidden cursor, mouse buttons and drags in SGR encoding.
const ENTER: &[u8] = b"\x1b[?1049h\x1b[?25l\x1b[?1000h\x1b[?1002h\x1b[?1006h";

/// CAN ends any escape sequence a cut-off write left open; then: end a synchronized
/// frame, default colours, mouse off, cursor shown, main screen.
const LEAVE: &[u8] = b"\x18\x1b[?2026l\x1b[0m\x1b[?1006l\x1b[?1002l\x1b[?1000l\x1b[?25h\x1b[?1049l";

/// Puts the terminal into the viewer's modes; the guard gives them back when dropped.
pub fn enter() -> io::Result<Guard> {
    take_up()?;
    Ok(Guard(()))
}

/// Raw mode, then the viewer's screen.
fn take_up() -> io::Result<()> {
    crossterm::terminal::enable_raw_mode()?;
    RAW.store(true, Ordering::SeqCst);
    ACTIVE.store(true, Ordering::SeqCst);
    write_all(ENTER)
}

/// Gives the terminal back as it was: idempotent, safe from any thread.
pub fn restore() {
    leave_screen();
    if RAW.swap(false, Ordering::SeqCst) {
        let _ = crossterm::terminal::disable_raw_mode();
    }
}

/// Gives the screen back (main screen, cursor, colours, mouse off) but stays in raw
/// mode, so that what the terminal still sends (answers owed) is not echoed or read
/// by a shell; [`restore`] ends raw mode too.
pub fn leave_screen() {
    if ACTIVE.swap(false, Ordering::SeqCst) {
        let _ = write_all(LEAVE);
    }
}

/// Restores the terminal when dropped: on return, on `?`, and while unwinding.
pub struct Guard(());

impl Drop for Guard {
    fn drop(&mut self) {
        restore();
    }
}

impl Guard {
    /// Leaves the viewer's modes for a while (Ctrl-Z) and takes them up again after.
    pub fn suspend_and_resume(&self, stop: impl FnOnce()) -> io::Result<()> {
        restore();
        stop();
        take_up()
    }
}

/// Restores the terminal before the default panic message is printed, so that the
/// message lands on the main screen, readable, in cooked mode.
pub fn install_panic_hook() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        restore();
        previous(info);
    }));
}

/// Ends the process as signal `sig` would have, once the terminal is given back: the
/// signal's default action (terminate, with a core dump for some), so that the parent
/// sees a death by that signal; 128 + `sig` if that action does not end the process.
pub fn end_by_signal(sig: i32) -> ! {
    restore();
    // SAFETY: a zeroed sigaction with SIG_DFL is a valid request; the set is initialised
    // by sigemptyset before use; raise takes any signal number.
    unsafe {
        let mut action: libc::sigaction = std::mem::zeroed();
        action.sa_sigaction = libc::SIG_DFL;
        libc::sigaction(sig, &action, std::ptr::null_mut());
        let mut set: libc::sigset_t = std::mem::zeroed();
        libc::sigemptyset(&mut set);
        libc::sigaddset(&mut set, sig);
        libc::pthread_sigmask(libc::SIG_UNBLOCK, &set, std::ptr::null_mut());
        libc::raise(sig);
    }
    std::process::exit(128 + sig)
}

/// Writes all of `bytes` to the terminal (standard output) in as few `write` calls as
/// the kernel allows.
pub fn write_all(bytes: &[u8]) -> io::Result<()> {
    crate::output::write_fd(libc::STDOUT_FILENO, bytes)
}

/// Bytes written to the terminal that it has not taken yet (the tty's output queue),
/// or 0 where the system cannot tell.
pub fn output_backlog() -> usize {
    let mut n: libc::c_int = 0;
    // SAFETY: TIOCOUTQ writes one c_int through the pointer, which points at `n`.
    let rc = unsafe { libc::ioctl(libc::STDOUT_FILENO, libc::TIOCOUTQ, &mut n) };
    if rc == 0 { n.max(0) as usize } else { 0 }
}
