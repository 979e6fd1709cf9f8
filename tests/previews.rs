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
    let pair = native_pty_system()
        .openpty(PtySize {
            rows,
            cols,
            pixel_width: 0,
            pixel_height: 0,
        })
        .expect("a pty");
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
    let mut child = pair.slave.spawn_command(cmd).expect("spawn fzf");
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
    // The columns of the cells that show model pixels: a truecolor background, or a half
    // block in a truecolor foreground.
    let drawn = |screen: &vt100::Screen| -> Vec<u16> {
        (0..rows)
            .flat_map(|r| (0..cols).map(move |c| (r, c)))
            .filter(|&(r, c)| {
                let cell = screen.cell(r, c).unwrap();
                matches!(cell.bgcolor(), vt100::Color::Rgb(..))
                    || (matches!(cell.contents(), "▀" | "▄")
                        && matches!(cell.fgcolor(), vt100::Color::Rgb(..)))
            })
            .map(|(_, c)| c)
            .collect()
    };
    let wait = |what: &str, pred: &dyn Fn(&vt100::Screen) -> bool| {
        let start = Instant::now();
        while start.elapsed() < Duration::from_secs(20) {
            if pred(parser.lock().unwrap().screen()) {
                return;
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        panic!(
            "{what}; screen:\n{}",
            parser.lock().unwrap().screen().contents()
        );
    };
    wait("the torus in the preview", &|s| drawn(s).len() > 100);
    let torus = parser.lock().unwrap().screen().contents();
    {
        let screen = parser.lock().unwrap();
        let cells = drawn(screen.screen());
        // All of it right of fzf's list, which keeps the left 40%.
        let left = *cells.iter().min().unwrap();
        assert!(left >= cols * 2 / 5, "drawn from column {left}:\n{torus}");
    }
    // Up to the next entry (fzf lists from the bottom): the cube replaces the torus.
    let mut writer = pair.master.take_writer().unwrap();
    writer.write_all(b"\x1b[A").unwrap();
    writer.flush().unwrap();
    wait("the cube in the preview", &|s| {
        s.contents() != torus && drawn(s).len() > 100
    });
    // It fills fzf's preview window (FZF_PREVIEW_COLUMNS wide, less the border): the
    // framing spans nearly all of its height.
    let screen = parser.lock().unwrap().screen().clone();
    let used_rows = (0..rows)
        .filter(|&r| {
            (0..cols).any(|c| matches!(screen.cell(r, c).unwrap().bgcolor(), vt100::Color::Rgb(..)))
        })
        .count();
    assert!(used_rows >= 24, "{used_rows} rows:\n{}", screen.contents());
    writer.write_all(b"\x1b").unwrap();
    writer.flush().unwrap();
    let start = Instant::now();
    while child.try_wait().unwrap().is_none() {
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "fzf did not exit"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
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
    let dir = std::env::temp_dir().join(format!("tty3d-lf-{}", std::process::id()));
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
        frame.contains("\x1b[38;5;") && frame.contains('▀') || frame.contains('▄'),
        "{frame}"
    );
    assert_eq!(run(&notes), "just text\n");
}
