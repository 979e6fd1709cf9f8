//! One frame at 160x48 as a whole process, timed the way the README's one-frame figures
//! are: each build copied out of `target/` first (a binary as the linker left it starts
//! slower than a copy of the same bytes), each run started by `posix_spawn` as Rust's
//! `Command` starts a program, the builds run in turn in each of several rounds (so that
//! a busy spell of the shared host falls on all of them), and the least and the median of
//! each build's runs reported, by CPU time (user + system, as the kernel counts it for
//! the child) and by wall time.
//!
//! `cargo bench --bench spawn` times this build; `TTY3D_BINS="old/tty3d new/tty3d" cargo
//! bench --bench spawn` times the builds named instead, in turn. A word on the command
//! line picks the scenes whose names hold it (`cube`, `stanford-bunny.obj`, `igea.ply`);
//! `TTY3D_ROUNDS` sets the rounds (5).

#![cfg_attr(not(unix), allow(unused))]

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

#[path = "shared/process.rs"]
mod process;

#[cfg(unix)]
fn main() {
    let filters: Vec<String> = std::env::args()
        .skip(1)
        .filter(|a| !a.starts_with("--"))
        .collect();
    let rounds: usize = std::env::var("TTY3D_ROUNDS")
        .ok()
        .and_then(|r| r.parse().ok())
        .unwrap_or(5);
    let builds = copies(&builds());
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/models");
    // (scene, model argument, runs a round): the cube's runs are short and noisier.
    let scenes = [
        ("cube", PathBuf::from("cube"), 40),
        ("stanford-bunny.obj", models.join("stanford-bunny.obj"), 20),
        ("igea.ply", models.join("igea.ply"), 20),
    ];
    for (name, model, runs) in scenes {
        if !filters.is_empty() && !filters.iter().any(|f| name.contains(f.as_str())) {
            continue;
        }
        if name != "cube" && !model.is_file() {
            eprintln!("skipped {name}: {} is not here", models.display());
            continue;
        }
        let mut times = vec![(Vec::new(), Vec::new()); builds.len()];
        for _ in 0..rounds {
            for (build, (cpu, wall)) in builds.iter().zip(&mut times) {
                for _ in 0..runs {
                    let (c, w) = run(build, &model);
                    cpu.push(c);
                    wall.push(w);
                }
            }
        }
        println!("one frame at 160x48, {name}: {rounds} rounds of {runs} runs");
        for (build, (cpu, wall)) in builds.iter().zip(&mut times) {
            let (cpu_least, cpu_median) = least_and_median(cpu);
            let (wall_least, wall_median) = least_and_median(wall);
            println!(
                "  {}: CPU least {cpu_least:.3} ms, median {cpu_median:.3} ms; wall least {wall_least:.3} ms, median {wall_median:.3} ms",
                build.display()
            );
        }
    }
}

#[cfg(not(unix))]
fn main() {
    eprintln!("the spawn benchmark reads the children's CPU time by getrusage: Unix only");
}

/// The builds to time: those `TTY3D_BINS` names (separated by spaces), else this one.
fn builds() -> Vec<PathBuf> {
    match std::env::var_os("TTY3D_BINS") {
        Some(list) => list
            .to_string_lossy()
            .split_whitespace()
            .map(PathBuf::from)
            .collect(),
        None => vec![PathBuf::from(env!("CARGO_BIN_EXE_tty3d"))],
    }
}

/// Each build copied into Cargo's scratch folder for benchmarks, as `cargo install`
/// copies a binary: the copies are what is timed.
fn copies(builds: &[PathBuf]) -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("spawn");
    std::fs::create_dir_all(&dir).expect("make the folder for the copies");
    builds
        .iter()
        .enumerate()
        .map(|(i, build)| {
            let name = build.file_name().map(|n| n.to_string_lossy().into_owned());
            let copy = dir.join(format!("{i}-{}", name.unwrap_or_default()));
            // A fresh file each time: a copy made hours before starts about as slowly as
            // the linker's output again.
            let _ = std::fs::remove_file(&copy);
            std::fs::copy(build, &copy).unwrap_or_else(|e| panic!("copy {}: {e}", build.display()));
            copy
        })
        .collect()
}

/// One run of `build` drawing `model`'s frame into /dev/null: its CPU and wall time, in
/// milliseconds, started as a user's shell would start it ([`process::as_a_shell_runs`]).
#[cfg(unix)]
fn run(build: &Path, model: &Path) -> (f64, f64) {
    let before = process::children_cpu();
    let start = Instant::now();
    let status = process::as_a_shell_runs(build)
        .arg(model)
        .args(["--frame", "--size", "160x48"])
        .stdout(Stdio::null())
        .status()
        .expect("run tty3d");
    let wall = start.elapsed();
    assert!(status.success(), "{} failed: {status}", build.display());
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    (ms(process::children_cpu() - before), ms(wall))
}

/// The least and the median (the upper middle of an even count) of `values`.
fn least_and_median(values: &mut [f64]) -> (f64, f64) {
    values.sort_by(f64::total_cmp);
    (values[0], values[values.len() / 2])
}
