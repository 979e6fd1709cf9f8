//! The `tty3d` binary: parse the arguments, load the model, print a frame. Errors are
//! handled here, at the edge; a closed pipe is a quiet success.

mod cli;

use std::io::{self, IsTerminal, Write};
use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;

use cli::Args;

fn main() -> ExitCode {
    let args = match Args::try_parse() {
        Ok(args) => args,
        Err(e) if !e.use_stderr() => {
            // --help and --version: print them as clap does, and succeed.
            let _ = e.print();
            return ExitCode::SUCCESS;
        }
        Err(e) => {
            // One line, like every other error: clap's first line without its "error: ".
            let text = e.to_string();
            let first = text.lines().next().unwrap_or_default();
            let first = first.strip_prefix("error: ").unwrap_or(first);
            eprintln!("tty3d: error: {first} (see tty3d --help)");
            return ExitCode::from(2);
        }
    };
    match run(&args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) if is_broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("tty3d: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain()
        .filter_map(|c| c.downcast_ref::<io::Error>())
        .any(|io| io.kind() == io::ErrorKind::BrokenPipe)
}

fn run(args: &Args) -> anyhow::Result<()> {
    let loaded = tty3d::open_model(&args.model)?;
    for w in &loaded.warnings {
        eprintln!("tty3d: warning: {w}");
    }
    let mut mesh = loaded.mesh;
    if !args.no_fit {
        mesh.fit_to_unit_sphere();
    }
    let stdout = io::stdout();
    let terminal = if stdout.is_terminal() {
        crossterm::terminal::size().ok()
    } else {
        None
    };
    let size = cli::resolve_size(args.size, terminal, |k| std::env::var(k).ok());
    let camera = cli::camera_for(args, &mesh, size);
    let options = tty3d::RenderOptions {
        mode: args.mode.into(),
    };
    let mut fb = tty3d::Framebuffer::new(size.cols, 2 * size.rows);
    tty3d::Renderer::new().render(&mesh, &camera, &options, &mut fb);
    let mut out = Vec::new();
    tty3d::write_ansi(&fb, &mut out);
    let mut lock = stdout.lock();
    lock.write_all(&out)
        .and_then(|()| lock.flush())
        .context("cannot write the frame to stdout")?;
    Ok(())
}
