//! The `tty3d` binary: parse the arguments, load the model, then print one frame or run
//! the viewer. Errors are handled here, at the edge; a closed pipe is a quiet success.

// On Linux with glibc the process starts at the C `main` below rather than by the Rust
// runtime's start-up (see `start`); a build of the unit tests keeps its harness's `main`.
#![cfg_attr(all(target_os = "linux", target_env = "gnu", not(test)), no_main)]

mod cli;
#[cfg(target_os = "linux")]
mod huge;
mod output;
mod record;
mod sheet;
#[cfg(all(target_os = "linux", target_env = "gnu", not(test)))]
mod start;
mod viewer;

use std::io::{self, IsTerminal};

use anyhow::Context;
use clap::Parser;

use cli::Args;
use tty3d::Camera;

/// Large blocks on transparent huge pages (see `huge`): a one-frame run of a scan
/// otherwise spends a tenth to a fifth of its time in page faults.
#[cfg(target_os = "linux")]
#[global_allocator]
static ALLOCATOR: huge::HugePages = huge::HugePages::new();

/// The process's start (see `start`): what the runtime's start-up did that the binary
/// needs, then [`tty3d_main`], whose panic ends the process with status 101 after the
/// panic hook has reported it, as under the runtime; then standard output flushed, as the
/// runtime flushes it at exit (clap's `--help` goes through it).
#[cfg(all(target_os = "linux", target_env = "gnu", not(test)))]
#[unsafe(no_mangle)]
extern "C" fn main(_argc: libc::c_int, _argv: *const *const libc::c_char) -> libc::c_int {
    start::begin();
    let code = std::panic::catch_unwind(tty3d_main).unwrap_or(101);
    let _ = io::Write::flush(&mut io::stdout());
    code.into()
}

#[cfg(any(not(all(target_os = "linux", target_env = "gnu")), test))]
fn main() -> std::process::ExitCode {
    tty3d_main().into()
}

/// The whole run, to its exit status: 0, 1 for an error, 2 for a usage error.
fn tty3d_main() -> u8 {
    // The usual command lines without building clap's parser (a sixth of a one-frame
    // run of the cube); anything else, help and errors among it, by clap.
    let args = match cli::quick::parse(std::env::args_os().skip(1)) {
        Some(args) => args,
        None => match parse_by_clap() {
            Ok(args) => args,
            Err(code) => return code,
        },
    };
    match run(&args) {
        Ok(()) => 0,
        Err(e) if is_broken_pipe(&e) => 0,
        Err(e) => {
            output::diagnostic(format_args!("tty3d: error: {e:#}\n"));
            // A command line that asks for too much is a usage error, as a malformed one is.
            if e.downcast_ref::<cli::TooLarge>().is_some() {
                2
            } else {
                1
            }
        }
    }
}

/// The arguments as clap parses them, or the exit status once it has printed help, the
/// version or a usage error.
fn parse_by_clap() -> Result<Args, u8> {
    match Args::try_parse() {
        Ok(args) => Ok(args),
        Err(e) if !e.use_stderr() => {
            // --help and --version: print them as clap does, and succeed.
            let _ = e.print();
            Err(0)
        }
        Err(e) => {
            // One line, like every other error: clap's first line without its "error: ".
            // (with the indented lines under it: the arguments a "not provided" names).
            let text = e.to_string();
            let mut lines = text.lines().take_while(|l| !l.trim().is_empty());
            let first = lines.next().unwrap_or_default();
            let first = first.strip_prefix("error: ").unwrap_or(first);
            let more: Vec<&str> = lines
                .filter(|l| l.starts_with(' '))
                .map(str::trim)
                .collect();
            let message = if more.is_empty() {
                first.to_string()
            } else {
                format!("{first} {}", more.join(", "))
            };
            output::diagnostic(format_args!("tty3d: error: {message} (see tty3d --help)\n"));
            Err(2)
        }
    }
}

fn is_broken_pipe(e: &anyhow::Error) -> bool {
    e.chain()
        .filter_map(|c| c.downcast_ref::<io::Error>())
        .any(|io| io.kind() == io::ErrorKind::BrokenPipe)
}

/// Loads the model; when that takes longer than half a second and stderr is a terminal,
/// shows how far it has got on one stderr line, cleared when done.
fn load_showing_progress(spec: &std::ffi::OsStr) -> Result<tty3d::Loaded, tty3d::LoadError> {
    let start = std::time::Instant::now();
    let show = io::stderr().is_terminal();
    let mut shown = false;
    // What the line calls the file, cut so that the line does not wrap (clearing it would
    // leave its start behind); found when first shown, since asking a terminal's width
    // costs a system call, and off a terminal crossterm would run `tput` twice.
    let mut label: Option<String> = None;
    let result = tty3d::open_model_with_progress(spec, &mut |done, total| {
        if show && total > 0 && start.elapsed().as_millis() >= 500 {
            let name = label.get_or_insert_with(|| {
                let width = crossterm::terminal::size()
                    .map_or(80, |(c, _)| c as usize)
                    .max(20);
                let name = std::path::Path::new(spec).file_name().map_or_else(
                    || spec.to_string_lossy().into_owned(),
                    |n| n.to_string_lossy().into_owned(),
                );
                let room = width.saturating_sub("tty3d: loading : 100%".len() + 1);
                name.chars().take(room).collect()
            });
            output::diagnostic(format_args!(
                "\rtty3d: loading {name}: {:3}%",
                done * 100 / total
            ));
            shown = true;
        }
    });
    if shown {
        output::diagnostic(format_args!("\r\x1b[K"));
    }
    result
}

/// The terminal's cell height over width from its size in pixels, where it reports one.
fn terminal_cell_aspect() -> Option<f32> {
    let w = crossterm::terminal::window_size().ok()?;
    (w.width > 0 && w.height > 0 && w.columns > 0 && w.rows > 0)
        .then(|| (w.height as f32 / w.rows as f32) / (w.width as f32 / w.columns as f32))
}

fn run(args: &Args) -> anyhow::Result<()> {
    if args.completions.is_some() || args.man {
        let mut out = Vec::new();
        cli::write_generated(args.completions, args.man, &mut out)?;
        return output::write_stdout(&out).context("cannot write to stdout");
    }
    let stdout = io::stdout().is_terminal();
    let viewer_wanted = !args.frame && stdout && io::stdin().is_terminal();
    let terminal = cli::TerminalInfo {
        stdin: io::stdin().is_terminal(),
        stdout,
        // Asked only of a terminal: off one, crossterm would run `tput`.
        size: stdout.then(|| crossterm::terminal::size().ok()).flatten(),
        cell_aspect: viewer_wanted.then(terminal_cell_aspect).flatten(),
    };
    let settings = cli::Settings::resolve(args, &terminal, |k| std::env::var(k).ok());
    // Before anything is read or allocated: the pixel buffers these flags ask for fit.
    settings.check_buffers()?;
    // And before anything is rendered: the output file can be written.
    let target = output::OutputFile::open(args.output.as_deref().or(args.record.as_deref()))?;
    let result = render(args, &settings, &target);
    if result.is_err() {
        target.abandon();
    }
    result
}

/// Loads the model, then runs the viewer or writes one frame to `target`.
fn render(
    args: &Args,
    settings: &cli::Settings,
    target: &output::OutputFile,
) -> anyhow::Result<()> {
    if !args.more.is_empty() && !settings.interactive {
        return contact_sheet(args, settings, target);
    }
    let mesh = prepare(load_warning(&args.model)?, args, settings);
    let mut encoding = settings.encoding();
    let size = settings.size;
    if settings.interactive {
        // The first frame keeps one row for the status line.
        let picture = encoding.pixels_for(size.cols, size.rows.saturating_sub(1).max(1));
        let camera = settings.camera(&mesh, picture, cli::Motion::Turning);
        // n and N load the other models as they are shown, fitted as the first was.
        let load = |spec: &std::ffi::OsStr| -> Result<tty3d::Mesh, String> {
            let loaded =
                tty3d::open_model(spec).map_err(|e| format!("{:#}", anyhow::Error::new(e)))?;
            Ok(prepare(loaded.mesh, args, settings))
        };
        let outcome = viewer::run(mesh, settings, camera, &load)?;
        if let Some(command) = outcome.command {
            output::write_stdout(format!("{command}\n").as_bytes())
                .context("cannot write the command to stdout")?;
        }
        if let Some(sig) = outcome.signal {
            // Ended by a signal: end as it would have, now that the terminal is back.
            viewer::end_by_signal(sig);
        }
        return Ok(());
    }
    let pixels = encoding.pixels_for(size.cols, size.rows);
    if let Some(duration) = args.duration {
        let camera = settings.camera(&mesh, pixels, cli::Motion::Turning);
        let title = format!("tty3d {}", args.model.to_string_lossy());
        let last = Camera {
            yaw: record::yaw_at(camera.yaw, args.spin, duration as f64),
            ..camera
        };
        let command = settings.command_line(&cli::Shown {
            camera: last,
            mode: args.mode.into(),
            up: tty3d::UpAxis::from(args.up),
            cols: size.cols as u16,
            rows: size.rows as u16,
        });
        let turntable = record::Turntable {
            camera,
            spin: args.spin,
            duration,
            fps: args.fps,
            transform: tty3d::UpAxis::from(args.up).to_world(),
            options: settings.render_options(),
            size: (size.cols as u16, size.rows as u16),
            title: &title,
            last_frame_command: &command,
        };
        let mut presenter = tty3d::Presenter::new(encoding);
        let cast = record::record(&mesh, &turntable, &mut presenter);
        return target.write(cast.as_bytes());
    }
    let camera = settings.camera(&mesh, pixels, cli::Motion::Still);
    let mut fb = tty3d::Framebuffer::new(pixels.0, pixels.1);
    let up = tty3d::UpAxis::from(args.up).to_world();
    // One frame: finding the closed parts to cull would cost more than it saves, and
    // threads (unless asked for) cost a preview CPU time for little.
    let options = settings
        .one_frame_options()
        .with_culling(tty3d::Culling::Off);
    let mut renderer = tty3d::Renderer::new();
    renderer.render_scene(&[(&mesh, up)], &camera, &options, &mut fb);
    // The process ends after this frame: the model and the renderer's per-vertex buffers
    // are left for the system to take back at exit rather than freed one by one (for a
    // scan of 134,000 vertices, a tenth of a millisecond or more of a preview).
    std::mem::forget(renderer);
    std::mem::forget(mesh);
    let mut out = Vec::new();
    if target.is_png() {
        let block = tty3d::png_block(PNG_BLOCK_WIDTH, settings.pixel_aspect());
        tty3d::write_png(&fb, block, &mut out).context("cannot encode the PNG")?;
    } else if target.is_html() {
        let mut grid = tty3d::CellGrid::new(size.cols as u16, size.rows as u16);
        grid.put_frame(&fb, 0, &mut encoding);
        out =
            tty3d::to_html(&grid, &format!("tty3d {}", args.model.to_string_lossy())).into_bytes();
    } else {
        encoding.encode_into(&fb, &mut out);
    }
    target.write(&out)
}

/// Loads a model (showing progress), its warnings on stderr.
fn load_warning(spec: &std::ffi::OsStr) -> Result<tty3d::Mesh, tty3d::LoadError> {
    let loaded = load_showing_progress(spec)?;
    for w in &loaded.warnings {
        output::diagnostic(format_args!("tty3d: warning: {w}\n"));
    }
    Ok(loaded.mesh)
}

/// A loaded mesh made ready to draw: fitted to the unit sphere (unless `--no-fit`), and
/// its smooth normals made when shading is smooth.
fn prepare(mut mesh: tty3d::Mesh, args: &Args, settings: &cli::Settings) -> tty3d::Mesh {
    if !args.no_fit {
        mesh.fit_to_unit_sphere();
    }
    if settings.shading == cli::ShadingArg::Smooth {
        mesh.compute_smooth_normals(args.crease);
    }
    mesh
}

/// Several models in one frame: a grid of tiles; the exit status says whether any failed.
fn contact_sheet(
    args: &Args,
    settings: &cli::Settings,
    target: &output::OutputFile,
) -> anyhow::Result<()> {
    let models = args.models();
    if target.is_png() || args.record.is_some() {
        anyhow::bail!(
            "a contact sheet of {} models is text: --output FILE.png and --record take one model",
            models.len()
        );
    }
    let size = settings.size;
    let layout = sheet::Layout::new(
        models.len() as u32,
        size.cols,
        size.rows,
        settings.cell_aspect,
    )
    .ok_or_else(|| {
        anyhow::anyhow!(
            "{} models do not fit in {}x{} cells (at least 4x2 each): give a larger --size",
            models.len(),
            size.cols,
            size.rows
        )
    })?;
    let mut encoding = settings.encoding();
    let mut grid = tty3d::CellGrid::new(size.cols as u16, size.rows as u16);
    let mut load = |spec: &std::ffi::OsStr| Ok(prepare(load_warning(spec)?, args, settings));
    let errors = sheet::draw(
        &models,
        settings,
        layout,
        &mut grid,
        &mut encoding,
        &mut load,
    );
    let mut out = Vec::new();
    if target.is_html() {
        out = tty3d::to_html(&grid, "tty3d").into_bytes();
    } else {
        encoding.encode_grid_into(&grid, &mut out);
    }
    target.write(&out)?;
    for e in &errors {
        output::diagnostic(format_args!("tty3d: error: {e}\n"));
    }
    if errors.is_empty() {
        Ok(())
    } else {
        Err(anyhow::Error::new(SheetFailed(errors.len(), models.len())))
    }
}

/// Some models of a contact sheet could not be read (each was reported on its own).
#[derive(Debug, thiserror::Error)]
#[error("{0} of the {1} models could not be read")]
struct SheetFailed(usize, usize);

/// Image pixels across one frame pixel in a PNG (its height follows the pixel's shape).
const PNG_BLOCK_WIDTH: u32 = 8;
