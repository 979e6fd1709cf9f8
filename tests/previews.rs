//! tty3d as other programs' previewer, tested with the programs themselves: fzf's
//! `--preview` (from the system's packages; skipped, saying so, where it is missing).

use std::io::{Read, Write};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use portable_pty::{CommandBuilder, PtySize, native_pty_system};

fn find(program: &str) -> Option<std::path::PathBuf> {
    std::env::var_os("PATH")?
        .to_str()?
        .split(':')
        .map(|d| std::path::Path::new(d).join(program))
        .find(|p| p.is_file())
}

/// A program in a pseudo-terminal, its screen kept by the vt100 parser.
struct Pty {
    child: Box<dyn portable_pty::Child + Send + Sync>,
    writer: Box<dyn Write + Send>,
    parser: Arc<Mutex<vt100::Parser>>,
}

impl Pty {
    fn spawn(cmd: CommandBuilder, (cols, rows): (u16, u16)) -> Pty {
        let pair = native_pty_system()
            .openpty(PtySize {
                rows,
                cols,
                pixel_width: 0,
                pixel_height: 0,
            })
            .expect("a pty");
        let child = pair.slave.spawn_command(cmd).expect("spawn");
        drop(pair.slave);
        let nz = |n: u16| std::num::NonZeroU16::new(n).unwrap();
        let parser = Arc::new(Mutex::new(vt100::Parser::new(nz(rows), nz(cols), 0)));
        let mut reader = pair.master.try_clone_reader().unwrap();
        let p = parser.clone();
        std::thread::spawn(move || {
            let mut buf = [0u8; 8192];
            while let Ok(n) = reader.read(&mut buf) {
                if n == 0 {
                    break;
                }
                p.lock().unwrap().process(&buf[..n]);
            }
        });
        let writer = pair.master.take_writer().unwrap();
        // The master must outlive the child's use of the terminal.
        std::mem::forget(pair.master);
        Pty {
            child,
            writer,
            parser,
        }
    }

    fn screen(&self) -> vt100::Screen {
        self.parser.lock().unwrap().screen().clone()
    }

    fn wait(&self, what: &str, pred: &dyn Fn(&vt100::Screen) -> bool) -> vt100::Screen {
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(20) {
            let screen = self.screen();
            if pred(&screen) {
                return screen;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        panic!("{what}; screen:\n{}", self.screen().contents());
    }

    fn send(&mut self, bytes: &[u8]) {
        self.writer.write_all(bytes).unwrap();
        self.writer.flush().unwrap();
    }

    fn wait_exit(&mut self) {
        let start = Instant::now();
        while self.child.try_wait().unwrap().is_none() {
            assert!(start.elapsed() < Duration::from_secs(10), "it did not exit");
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

/// The columns of the cells that show model pixels: a colour behind them, or a half
/// block in a colour; `truecolor` counts only 24-bit colours (fzf's own are indexed).
fn drawn_in(screen: &vt100::Screen, truecolor: bool) -> Vec<u16> {
    let (rows, cols) = (screen.size().0.get(), screen.size().1.get());
    let coloured = |c: vt100::Color| match c {
        vt100::Color::Default => false,
        vt100::Color::Idx(_) => !truecolor,
        vt100::Color::Rgb(..) => true,
    };
    (0..rows)
        .flat_map(|r| (0..cols).map(move |c| (r, c)))
        .filter(|&(r, c)| {
            let cell = screen.cell(r, c).unwrap();
            coloured(cell.bgcolor())
                || (matches!(cell.contents(), "▀" | "▄") && coloured(cell.fgcolor()))
        })
        .map(|(_, c)| c)
        .collect()
}

fn drawn(screen: &vt100::Screen) -> Vec<u16> {
    drawn_in(screen, true)
}

/// fzf with `--preview 'tty3d {}'` in a 120 × 30 terminal: the model under fzf's cursor
/// is drawn in the preview window, sized by fzf's FZF_PREVIEW_COLUMNS and _LINES, and
/// moving the cursor draws the next one.
#[test]
fn fzf_previews_a_model_in_its_preview_window() {
    let Some(fzf) = find("fzf") else {
        eprintln!("skipped: fzf is not installed (apt-get install fzf)");
        return;
    };
    let (cols, rows) = (120u16, 30u16);
    let mut cmd = CommandBuilder::new(fzf);
    let tty3d = env!("CARGO_BIN_EXE_tty3d");
    cmd.args([
        "--preview",
        &format!("{tty3d} {{}}"),
        "--preview-window",
        "right:60%",
    ]);
    cmd.env("FZF_DEFAULT_COMMAND", "printf 'torus\\ncube\\n'");
    cmd.env("TERM", "xterm-256color");
    cmd.env("COLORTERM", "truecolor");
    let mut pty = Pty::spawn(cmd, (cols, rows));
    let torus = pty.wait("the torus in the preview", &|s| drawn(s).len() > 100);
    // All of it right of fzf's list, which keeps the left 40%, in truecolor.
    let left = *drawn(&torus).iter().min().unwrap();
    assert!(
        left >= cols * 2 / 5,
        "drawn from column {left}:\n{}",
        torus.contents()
    );
    assert!(
        (0..rows).any(|r| (0..cols)
            .any(|c| matches!(torus.cell(r, c).unwrap().bgcolor(), vt100::Color::Rgb(..)))),
        "truecolor"
    );
    // Up to the next entry (fzf lists from the bottom): the cube replaces the torus, and
    // fills fzf's preview window (FZF_PREVIEW_COLUMNS wide, less the border): the framing
    // spans nearly all of its height. (Waited for whole: fzf draws a preview in pieces.)
    pty.send(b"\x1b[A");
    let used_rows = |s: &vt100::Screen| {
        (0..rows)
            .filter(|&r| {
                (0..cols).any(|c| matches!(s.cell(r, c).unwrap().bgcolor(), vt100::Color::Rgb(..)))
            })
            .count()
    };
    pty.wait("the cube filling the preview's height", &|s| {
        s.contents() != torus.contents() && used_rows(s) >= 24
    });
    pty.send(b"\x1b");
    pty.wait_exit();
}

/// lf with `set previewer contrib/lf/preview-tty3d`: the selected model is drawn in lf's
/// preview column, in 256 colours.
#[test]
fn lf_previews_a_model_with_the_contrib_script() {
    let Some(lf) = find("lf") else {
        eprintln!("skipped: lf is not installed (apt-get install lf)");
        return;
    };
    let dir = crate::common::scratch().join(format!("tty3d-lf-real-{}", std::process::id()));
    let config = dir.join("config/lf");
    let models = dir.join("models");
    std::fs::create_dir_all(&config).unwrap();
    std::fs::create_dir_all(&models).unwrap();
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/contrib/lf/preview-tty3d");
    std::fs::write(config.join("lfrc"), format!("set previewer {script}\n")).unwrap();
    std::fs::write(
        models.join("torus.obj"),
        tty3d::to_obj(&tty3d::builtin("torus").unwrap(), "torus"),
    )
    .unwrap();
    let bin_dir = std::path::Path::new(env!("CARGO_BIN_EXE_tty3d"))
        .parent()
        .unwrap();
    let mut cmd = CommandBuilder::new(lf);
    cmd.cwd(&models);
    cmd.env("XDG_CONFIG_HOME", dir.join("config"));
    cmd.env("HOME", &dir);
    cmd.env(
        "PATH",
        format!(
            "{}:{}",
            bin_dir.display(),
            std::env::var("PATH").unwrap_or_default()
        ),
    );
    cmd.env("TERM", "xterm-256color");
    let (cols, rows) = (120u16, 30u16);
    let mut pty = Pty::spawn(cmd, (cols, rows));
    let shown = pty.wait("the torus in lf's preview", &|s| {
        drawn_in(s, false).len() > 100
    });
    let left = *drawn_in(&shown, false).iter().min().unwrap();
    assert!(
        left >= cols / 3,
        "drawn from column {left}:\n{}",
        shown.contents()
    );
    pty.send(b"q");
    pty.wait_exit();
}

/// The lf previewer script, called as lf calls it (file, width, height, x, y): a model is
/// a frame of that size, anything else its text.
#[test]
fn the_lf_previewer_draws_models_and_passes_other_files_through() {
    let script = concat!(env!("CARGO_MANIFEST_DIR"), "/contrib/lf/preview-tty3d");
    let bin_dir = std::path::Path::new(env!("CARGO_BIN_EXE_tty3d"))
        .parent()
        .unwrap()
        .to_path_buf();
    let path = format!(
        "{}:{}",
        bin_dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let dir = crate::common::scratch().join(format!("tty3d-lf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let model = dir.join("Tri.OBJ");
    std::fs::write(&model, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let notes = dir.join("notes.txt");
    std::fs::write(&notes, "just text\n").unwrap();
    let run = |file: &std::path::Path| {
        let out = std::process::Command::new("sh")
            .arg(script)
            .args([file.to_str().unwrap(), "33", "9", "0", "0"])
            .env("PATH", &path)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let frame = run(&model);
    assert_eq!(frame.lines().count(), 9, "{frame}");
    assert!(
        frame.contains("\x1b[38;5;") && (frame.contains('▀') || frame.contains('▄')),
        "{frame}"
    );
    assert_eq!(run(&notes), "just text\n");
}
