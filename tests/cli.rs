//! The binary as a user runs it: one frame to a pipe, its text contract, and bad input.

use std::io::Read;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

fn tty3d(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tty3d"))
        .args(args)
        .env_remove("COLUMNS")
        .env_remove("LINES")
        .stdin(Stdio::null())
        .output()
        .expect("run tty3d")
}

fn stdout(o: &Output) -> String {
    String::from_utf8(o.stdout.clone()).expect("utf-8 output")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A file in a fresh temporary folder for this test.
fn temp_file(test: &str, name: &str, contents: &str) -> PathBuf {
    let dir = crate::common::scratch().join(format!("tty3d-cli-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

/// Strips SGR sequences, checking on the way that nothing else is ever escaped.
fn without_sgr(text: &str) -> String {
    let mut out = String::new();
    let mut chars = text.chars();
    while let Some(c) = chars.next() {
        if c == '\x1b' {
            assert_eq!(chars.next(), Some('['), "only CSI sequences");
            let body: String = chars.by_ref().take_while(|&c| c != 'm').collect();
            assert!(
                body.chars().all(|c| c.is_ascii_digit() || c == ';'),
                "only SGR, found {body:?}"
            );
        } else {
            out.push(c);
        }
    }
    out
}

#[test]
fn one_frame_has_rows_lines_of_cols_cells_and_nothing_but_sgr() {
    let o = tty3d(&["cube", "--frame", "--size", "80x24"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stderr(&o), "");
    let text = stdout(&o);
    assert!(text.ends_with("\x1b[0m\n"));
    let lines: Vec<&str> = text.split_terminator('\n').collect();
    assert_eq!(lines.len(), 24);
    for line in &lines {
        assert!(
            line.ends_with("\x1b[0m"),
            "every line ends with a reset: {line:?}"
        );
        let plain = without_sgr(line);
        assert_eq!(plain.chars().count(), 80, "{plain:?}");
        assert!(
            plain.chars().all(|c| matches!(c, ' ' | '▀' | '▄')),
            "{plain:?}"
        );
    }
    assert!(text.contains('▀') || text.contains('▄'));
}

#[test]
fn the_same_arguments_give_the_same_bytes() {
    let args = [
        "torus", "--size", "120x40", "--yaw", "-17.5", "--pitch", "33",
    ];
    let a = tty3d(&args);
    let b = tty3d(&args);
    assert!(a.status.success());
    assert_eq!(a.stdout, b.stdout);
    let different = tty3d(&["torus", "--size", "120x40", "--yaw", "-17"]);
    assert_ne!(a.stdout, different.stdout);
}

#[test]
fn a_pipe_gets_one_frame_without_frame_flag_sized_by_the_environment() {
    let o = Command::new(env!("CARGO_BIN_EXE_tty3d"))
        .args(["sphere"])
        .env("COLUMNS", "50")
        .env("LINES", "10")
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = stdout(&o);
    assert_eq!(text.lines().count(), 10);
    assert_eq!(
        without_sgr(text.lines().next().unwrap()).chars().count(),
        50
    );
    // Without them: 80x24.
    assert_eq!(stdout(&tty3d(&["sphere"])).lines().count(), 24);
}

#[test]
fn every_flag_is_accepted() {
    let o = tty3d(&[
        "tetrahedron",
        "--frame",
        "--size",
        "30x10",
        "--yaw",
        "10",
        "--pitch",
        "-95",
        "--distance",
        "4",
        "--fov",
        "70",
        "--mode",
        "wireframe",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o).lines().count(), 10);
    let path = temp_file(
        "nofit",
        "far.obj",
        "v 100 100 100\nv 101 100 100\nv 100 101 100\nf 1 2 3\n",
    );
    // --no-fit looks at the origin: a triangle far away and off to the side is not in view...
    let o = tty3d(&[
        path.to_str().unwrap(),
        "--no-fit",
        "--size",
        "20x5",
        "--distance",
        "3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(!stdout(&o).contains('▀') && !stdout(&o).contains('▄'));
    // ...while the default centres it.
    let o = tty3d(&[path.to_str().unwrap(), "--size", "20x5"]);
    assert!(stdout(&o).contains("38;2"));
}

#[test]
fn help_and_version() {
    let o = tty3d(&["--help"]);
    assert!(o.status.success());
    for flag in [
        "--frame",
        "--size",
        "--yaw",
        "--pitch",
        "--distance",
        "--fov",
        "--no-fit",
        "--mode",
        "--up",
        "--no-textures",
        ".gltf, .glb",
    ] {
        assert!(stdout(&o).contains(flag), "{flag} missing from --help");
    }
    assert!(stdout(&tty3d(&["--version"])).starts_with("tty3d "));
}

/// Each bad input: a one-line message on stderr naming what is wrong, a non-zero exit, no panic.
#[test]
fn bad_input_is_one_clear_line_and_a_failure() {
    let malformed = temp_file(
        "bad",
        "malformed.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nvx 1 2\n",
    );
    let out_of_range = temp_file("bad", "range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n\nf 1 2 4\n");
    let no_faces = temp_file("bad", "empty.obj", "# nothing here\nv 1 2 3\n");
    let nan = temp_file("bad", "nan.obj", "v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n");
    let not_obj = temp_file("bad", "picture.png", "\u{89}PNG\r\n");
    let s = |p: &PathBuf| p.to_str().unwrap().to_owned();
    let cases: Vec<(Vec<String>, String)> = vec![
        (
            vec!["/no/such/model.obj".into()],
            "/no/such/model.obj: cannot read the file: No such file or directory (os error 2)"
                .into(),
        ),
        (vec!["/".into()], "/: is a folder, not a model file".into()),
        (
            vec![s(&malformed)],
            format!("{}:5: expected an OBJ statement", s(&malformed)),
        ),
        (
            vec![s(&out_of_range)],
            format!("{}:5: vertex index 4 is out of range", s(&out_of_range)),
        ),
        (vec![s(&no_faces)], format!("{}: no faces", s(&no_faces))),
        (
            vec![s(&nan)],
            format!(
                "{}:2: expected a finite number for the z coordinate",
                s(&nan)
            ),
        ),
        (
            vec![s(&not_obj)],
            format!(
                "{}: unknown model format (supported: .obj, .stl, .ply, .gltf, .glb)",
                s(&not_obj)
            ),
        ),
        (
            vec!["dodecahedron".into()],
            "not a built-in model (built-ins: cube, tetrahedron, sphere, torus)".into(),
        ),
        (
            vec!["--size".into(), "0x24".into()],
            "expected COLSxROWS".into(),
        ),
        (
            vec!["--size".into(), "80by24".into()],
            "expected COLSxROWS".into(),
        ),
        (
            vec!["--fov".into(), "180".into()],
            "strictly between 0 and 180".into(),
        ),
        (
            vec!["--fov".into(), "0".into()],
            "strictly between 0 and 180".into(),
        ),
        (
            vec!["--distance".into(), "0".into()],
            "greater than 0".into(),
        ),
        (
            vec!["--distance".into(), "-1".into()],
            "greater than 0".into(),
        ),
        (vec!["--yaw".into(), "nan".into()], "finite number".into()),
        (
            vec!["--mode".into(), "dots".into()],
            "invalid value 'dots'".into(),
        ),
    ];
    for (args, expected) in cases {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let o = tty3d(&args);
        let err = stderr(&o);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(
            err.contains(&expected),
            "{args:?}: expected {expected:?} in\n{err}"
        );
        assert!(!err.contains("panicked"), "{args:?} panicked:\n{err}");
        assert!(o.stdout.is_empty(), "{args:?} printed a frame");
        assert_eq!(err.lines().count(), 1, "{args:?}: one line, got\n{err}");
        assert!(err.starts_with("tty3d: error: "), "{err}");
        // Regression: the system's reason was said twice.
        assert!(err.matches("os error").count() <= 1, "{err}");
        // 2 for a malformed command line, 1 for a model that cannot be drawn.
        let code = if args[0].starts_with("--") { 2 } else { 1 };
        assert_eq!(o.status.code(), Some(code), "{args:?}");
    }
}

#[test]
fn a_missing_material_library_warns_and_still_renders() {
    let path = temp_file(
        "mtl",
        "lonely.obj",
        "mtllib nowhere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl shiny\nf 1 2 3\n",
    );
    let o = tty3d(&[path.to_str().unwrap(), "--size", "20x6"]);
    assert!(o.status.success());
    let err = stderr(&o);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("tty3d: warning: ") && err.contains("nowhere.mtl"),
        "{err}"
    );
    assert!(stdout(&o).contains("38;2"));
}

/// `tty3d --frame | head -c 10`: the reader goes away, tty3d ends quietly with success.
#[test]
fn a_closed_pipe_ends_quietly() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_tty3d"))
        .args(["sphere", "--frame", "--size", "400x200"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut head = [0u8; 10];
    child.stdout.take().unwrap().read_exact(&mut head).unwrap(); // then the pipe closes
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "exit {:?}", o.status);
    assert_eq!(stderr(&o), "");
}

/// A stdout that cannot be written is an error, as `cat` says it is: opened for reading
/// only, or closed when tty3d starts. Regression: both exited 0 with no message (the
/// standard library takes EBADF on stdout as success, and the runtime puts /dev/null on
/// a closed descriptor).
#[test]
fn an_unwritable_stdout_is_one_line_and_a_failure() {
    let read_only = std::fs::File::open("/dev/null").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_tty3d"))
        .args(["cube", "--frame", "--size", "20x5"])
        .stdout(read_only)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).starts_with("tty3d: error: cannot write the frame to stdout: "),
        "{}",
        stderr(&o)
    );
    if cfg!(target_os = "linux") {
        let o = Command::new("sh")
            .arg("-c")
            .arg(format!(
                "exec '{}' cube --frame --size 20x5 >&-",
                env!("CARGO_BIN_EXE_tty3d")
            ))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1));
        assert_eq!(
            stderr(&o),
            "tty3d: error: cannot write the frame to stdout: standard output is closed\n"
        );
    }
}

/// A closed stderr or stdin is not taken by a file tty3d opens: a warning written to a
/// closed stderr went into the `--output` file, which then held the warning's bytes
/// (written over by the frame, past its end NULs) before the frame (a start-up that
/// left the standard descriptors as it found them).
#[test]
fn a_closed_stderr_or_stdin_is_not_a_file_opened_later() {
    if !cfg!(target_os = "linux") {
        return;
    }
    let model = temp_file(
        "closed-stderr",
        "lonely.obj",
        "mtllib nothere.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    let model = model.to_str().unwrap();
    let expected = tty3d(&[model, "--frame", "--size", "20x6"]);
    assert!(
        stderr(&expected).contains("nothere.mtl"),
        "{}",
        stderr(&expected)
    );
    for closed in ["2>&-", "<&-", "<&- 2>&-"] {
        let out = std::path::Path::new(model).with_extension("txt");
        let o = Command::new("sh")
            .arg("-c")
            .arg(format!(
                "exec '{}' '{model}' --frame --size 20x6 --output '{}' {closed}",
                env!("CARGO_BIN_EXE_tty3d"),
                out.display()
            ))
            .output()
            .unwrap();
        assert!(o.status.success(), "{closed}: {o:?}");
        let written = std::fs::read(&out).unwrap();
        assert!(written == expected.stdout, "{closed}: {written:?}");
    }
}

/// On Linux with glibc the binary carries its own unwinder rather than asking the dynamic
/// loader for `libgcc_s.so.1` at every start (the name would be in its table of the
/// shared objects it needs), and it still runs.
#[test]
fn the_binary_does_not_load_libgcc_s_at_start() {
    if !cfg!(all(target_os = "linux", target_env = "gnu")) {
        return;
    }
    let binary = std::fs::read(env!("CARGO_BIN_EXE_tty3d")).unwrap();
    let needle = b"libgcc_s.so";
    assert!(!binary.windows(needle.len()).any(|w| w == needle));
    assert!(
        tty3d(&["cube", "--frame", "--size", "8x4"])
            .status
            .success()
    );
}

/// A full stderr costs neither the frame nor the exit status. Regression: a warning
/// written into `/dev/full` panicked (status 101) and the frame was lost.
#[test]
fn a_full_stderr_loses_nothing() {
    let full = || {
        std::fs::OpenOptions::new()
            .write(true)
            .open("/dev/full")
            .unwrap()
    };
    let path = temp_file(
        "full-stderr",
        "warns.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl nowhere\nf 1 2 3\n",
    );
    let o = Command::new(env!("CARGO_BIN_EXE_tty3d"))
        .args([path.to_str().unwrap(), "--frame", "--size", "20x5"])
        .stderr(full())
        .output()
        .unwrap();
    assert!(o.status.success(), "{:?}", o.status);
    assert_eq!(stdout(&o).lines().count(), 5);
    let o = Command::new(env!("CARGO_BIN_EXE_tty3d"))
        .args(["no-such-model.obj", "--frame"])
        .stderr(full())
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
}

/// tty3d under a memory cap of 768 MiB (`setrlimit`), as a hostile input would meet it.
fn capped(args: &[&str]) -> Output {
    use std::os::unix::process::CommandExt;
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_tty3d"));
    cmd.args(args);
    // SAFETY: setrlimit is async-signal-safe, and the closure touches nothing else.
    unsafe {
        cmd.pre_exec(|| {
            let cap = libc::rlimit {
                rlim_cur: 768 << 20,
                rlim_max: 768 << 20,
            };
            if libc::setrlimit(libc::RLIMIT_AS, &cap) != 0 {
                return Err(std::io::Error::last_os_error());
            }
            Ok(())
        });
    }
    cmd.output().unwrap()
}

/// Endless or enormous input gets one line and a failure, under a memory cap, instead of
/// growing until the machine gives out. Regressions: a model that is a symlink to
/// /dev/zero grew to gigabytes; `mtllib /dev/zero` grew to 5 GB; `--size 4096x4096
/// --glyphs braille --aa 4` aborted on an 8 GiB allocation.
#[test]
fn endless_input_and_huge_frames_stay_within_a_memory_cap() {
    if !std::path::Path::new("/dev/zero").exists() {
        eprintln!("endless_input_and_huge_frames_stay_within_a_memory_cap: no /dev/zero, skipped");
        return;
    }
    let dir = crate::common::scratch().join(format!("tty3d-capped-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let zero = dir.join("zero.obj");
    let _ = std::fs::remove_file(&zero);
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    let o = capped(&[zero.to_str().unwrap(), "--frame"]);
    assert_eq!(o.status.code(), Some(1), "{:?}: {}", o.status, stderr(&o));
    assert_eq!(
        stderr(&o),
        format!(
            "tty3d: error: {}:1: the line is longer than 1 MiB, the most a line of a model may be (is this a model file?)\n",
            zero.display()
        )
    );
    let obj = dir.join("zero-mtl.obj");
    std::fs::write(
        &obj,
        "mtllib /dev/zero\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl a\nf 1 2 3\n",
    )
    .unwrap();
    let o = capped(&[obj.to_str().unwrap(), "--frame", "--size", "20x5"]);
    assert!(o.status.success(), "{:?}: {}", o.status, stderr(&o));
    assert!(
        stderr(&o).contains("cannot read material library /dev/zero"),
        "{}",
        stderr(&o)
    );
    let o = capped(&[
        "cube",
        "--frame",
        "--size",
        "4096x4096",
        "--glyphs",
        "braille",
        "--aa",
        "4",
    ]);
    assert_eq!(o.status.code(), Some(2), "{:?}: {}", o.status, stderr(&o));
    assert_eq!(
        stderr(&o),
        "tty3d: error: 4096x4096 cells in braille are 8192x16384 pixels, 16 samples each (--aa 4): 17.0 GiB of pixel buffers, more than the 1 GiB tty3d allows; lower --size, --aa or choose coarser --glyphs\n"
    );
    let o = capped(&[
        "cube",
        "--frame",
        "--size",
        "4096x4096",
        "--mode",
        "wireframe",
        "--glyphs",
        "braille",
        "--aa",
        "4",
    ]);
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Regression: a file name that is not UTF-8 was refused by the argument parser
/// ("invalid UTF-8 was detected in one or more arguments", not saying which).
#[test]
fn a_file_name_that_is_not_utf8_loads_and_is_named_in_messages() {
    use std::os::unix::ffi::OsStrExt;
    let good = temp_file(
        "not-utf8",
        "plain.obj",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    let dir = good.parent().unwrap();
    let odd = dir.join(std::ffi::OsStr::from_bytes(b"c\xffbe.obj"));
    std::fs::copy(&good, &odd).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_tty3d"))
        .arg(&odd)
        .args(["--frame", "--size", "20x5"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o).lines().count(), 5);
    let missing = dir.join(std::ffi::OsStr::from_bytes(b"n\xffo.obj"));
    let o = Command::new(env!("CARGO_BIN_EXE_tty3d"))
        .arg(&missing)
        .arg("--frame")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("n\u{fffd}o.obj: cannot read the file"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn colour_depths_and_glyph_sets_from_the_command_line() {
    // --color none: no escape at all, one ramp character per cell.
    let o = tty3d(&["sphere", "--size", "30x8", "--color", "none"]);
    assert!(o.status.success());
    let text = stdout(&o);
    assert!(
        !text.contains('\x1b') && text.lines().count() == 8,
        "{text}"
    );
    assert!(text.lines().all(|l| l.chars().count() == 30));
    assert!(text.contains('@') || text.contains('%') || text.contains('#'));
    // NO_COLOR with auto, even into a pipe.
    let o = Command::new(env!("CARGO_BIN_EXE_tty3d"))
        .args(["cube", "--size", "20x6"])
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    assert!(!stdout(&o).contains('\x1b'));
    // Into a pipe, auto keeps truecolor whatever TERM says.
    let o = Command::new(env!("CARGO_BIN_EXE_tty3d"))
        .args(["cube", "--size", "20x6"])
        .env("TERM", "linux")
        .env_remove("NO_COLOR")
        .output()
        .unwrap();
    assert!(stdout(&o).contains("38;2;"));
    // 256 and 16 colours.
    assert!(
        stdout(&tty3d(&[
            "cube", "--size", "20x6", "--color", "256", "--dither"
        ]))
        .contains(";5;")
    );
    let sixteen = stdout(&tty3d(&["cube", "--size", "20x6", "--color", "16"]));
    assert!(!sixteen.contains(";2;") && !sixteen.contains(";5;") && sixteen.contains("\x1b["));
    // Each glyph set draws with its own characters.
    for (set, probe) in [
        ("quadrant", '▘'..='▟'),
        ("sextant", '\u{1FB00}'..='\u{1FB3B}'),
        ("braille", '\u{2801}'..='\u{28FF}'),
    ] {
        let o = tty3d(&[
            "torus",
            "--size",
            "40x12",
            "--glyphs",
            set,
            "--mode",
            "wireframe",
        ]);
        assert!(o.status.success(), "{set}");
        let text = stdout(&o);
        assert!(
            text.chars().any(|c| probe.contains(&c)),
            "{set}: no glyph of its own in\n{text}"
        );
        assert_eq!(text.lines().count(), 12);
    }
    let ascii = stdout(&tty3d(&["cube", "--size", "20x6", "--glyphs", "ascii"]));
    assert!(ascii.contains("38;2;") && !ascii.contains('▀'), "{ascii}");
    // A wider cell aspect squeezes the picture horizontally.
    let o = tty3d(&[
        "sphere",
        "--size",
        "40x10",
        "--color",
        "none",
        "--cell-aspect",
        "1",
    ]);
    assert!(o.status.success());
    for (args, expected) in [
        (&["--color", "many"][..], "invalid value 'many'"),
        (&["--glyphs", "emoji"][..], "invalid value 'emoji'"),
        (&["--cell-aspect", "0"][..], "expected a ratio"),
        (&["--tolerance", "300"][..], "300"),
        (&["--fps", "0"][..], "0"),
        (
            &["--max-rate", "50"][..],
            "expected bytes a second, a whole number of at least 100",
        ),
        (&["--max-rate", "64k"][..], "found `64k`"),
        (&["--quality", "fast"][..], "invalid value 'fast'"),
        (
            &["--shininess", "0"][..],
            "expected an exponent greater than 0",
        ),
    ] {
        let o = tty3d(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(expected), "{args:?}: {}", stderr(&o));
        assert_eq!(stderr(&o).lines().count(), 1);
    }
}

#[test]
fn lighting_flags() {
    let base = stdout(&tty3d(&["sphere", "--size", "30x10"]));
    for args in [
        &["--shading", "smooth"][..],
        &[
            "--shading",
            "smooth",
            "--specular",
            "0.5",
            "--shininess",
            "12",
        ],
        &["--light", "0,1,0"],
        &["--fog"],
        &["--aa", "2"],
        &["--crease", "10", "--shading", "smooth"],
    ] {
        let mut all = vec!["sphere", "--size", "30x10"];
        all.extend_from_slice(args);
        let o = tty3d(&all);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
        assert_ne!(stdout(&o), base, "{args:?} changed nothing");
        assert_eq!(stdout(&o).lines().count(), 10);
    }
    // A background colour is painted in every cell.
    let text = stdout(&tty3d(&[
        "cube",
        "--size",
        "20x6",
        "--background",
        "#102030",
    ]));
    assert!(
        text.lines()
            .all(|l| !without_sgr(l).starts_with(' ') || l.contains("48;2;16;32;48")),
        "{text}"
    );
    for (args, expected) in [
        (&["--aa", "3"][..], "expected 1, 2 or 4"),
        (
            &["--light", "up"][..],
            "expected `headlight` or a direction",
        ),
        (
            &["--background", "blue"][..],
            "expected a colour as #rrggbb",
        ),
        (&["--specular", "2"][..], "from 0 to 1"),
        (&["--shading", "gouraud"][..], "invalid value 'gouraud'"),
    ] {
        let o = tty3d(args);
        assert_eq!(o.status.code(), Some(2), "{args:?}");
        assert!(stderr(&o).contains(expected), "{args:?}: {}", stderr(&o));
    }
}

/// One frame to a pipe runs no other program. Regression: asking for the terminal's
/// width for a progress line that was never shown made crossterm run `tput` twice,
/// which took the binary from 1.3 ms to 3.4 ms.
#[test]
fn one_frame_runs_no_other_program() {
    use std::os::unix::fs::PermissionsExt;
    let marker =
        crate::common::scratch().join(format!("tty3d-cli-tput-ran-{}", std::process::id()));
    let _ = std::fs::remove_file(&marker);
    let fake = temp_file(
        "tput",
        "tput",
        &format!(
            "#!/bin/sh\necho \"$@\" >> '{}'\necho 80\n",
            marker.display()
        ),
    );
    std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    let dir = fake.parent().unwrap();
    let path = format!(
        "{}:{}",
        dir.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    // The fake is found first on PATH and leaves a mark when it runs.
    let probe = Command::new("sh")
        .args(["-c", "tput cols"])
        .env("PATH", &path)
        .output()
        .unwrap();
    assert_eq!(String::from_utf8_lossy(&probe.stdout).trim(), "80");
    assert!(marker.exists(), "the fake tput works");
    std::fs::remove_file(&marker).unwrap();
    for args in [
        &["cube", "--frame", "--size", "20x6"][..],
        &["cube", "--frame"][..],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_tty3d"))
            .args(args)
            .env("PATH", &path)
            .env_remove("COLUMNS")
            .env_remove("LINES")
            .stdin(Stdio::null())
            .stderr(Stdio::null())
            .output()
            .expect("run tty3d");
        assert!(out.status.success());
        assert!(!marker.exists(), "{args:?} ran tput");
    }
}

/// A Z-up model drawn with `--up z` is the Y-up model: the same frame, byte for byte.
#[test]
fn up_turns_a_z_up_model_upright() {
    // An L of two boxes' worth of faces, written once Y-up and once Z-up ((x, y, z) of the
    // Y-up model is (x, −z, y) in the Z-up file).
    let y_up: Vec<[f32; 3]> = vec![
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 2.0, 0.0],
        [0.0, 2.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
    ];
    let faces = "f 1 2 3 4\nf 1 5 6 2\nf 2 6 3\n";
    let obj = |f: &dyn Fn([f32; 3]) -> [f32; 3]| {
        let mut s: String = y_up
            .iter()
            .map(|&p| {
                let [x, y, z] = f(p);
                format!("v {x} {y} {z}\n")
            })
            .collect();
        s.push_str(faces);
        s
    };
    let a = temp_file("up", "y.obj", &obj(&|p| p));
    let b = temp_file("up", "z.obj", &obj(&|[x, y, z]| [x, -z, y]));
    let frame = |path: &PathBuf, extra: &[&str]| {
        let mut args = vec![
            path.to_str().unwrap(),
            "--size",
            "40x12",
            "--color",
            "truecolor",
        ];
        args.extend(extra);
        let o = tty3d(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        stdout(&o)
    };
    let upright = frame(&a, &[]);
    assert_eq!(frame(&b, &["--up", "z"]), upright);
    assert_eq!(frame(&b, &["--up=z", "--no-textures"]), upright);
    assert_ne!(frame(&b, &[]), upright, "lying on its side without --up");
    for axis in ["x", "-x", "y", "-y", "-z"] {
        let o = tty3d(&[b.to_str().unwrap(), "--size", "20x6", "--up", axis]);
        assert!(o.status.success(), "--up {axis}: {}", stderr(&o));
    }
    let o = tty3d(&["cube", "--up", "w"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("invalid value 'w' for '--up <AXIS>'"),
        "{}",
        stderr(&o)
    );
}

/// A textured model goes through every glyph set, colour depth, --aa and shading like any
/// other, and --no-textures changes its picture.
#[test]
fn a_textured_model_takes_every_output_option() {
    let dir = crate::common::scratch().join(format!("tty3d-cli-tex-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // A 2x1 PNG, red and blue, written by hand: 8-bit RGB, stored deflate blocks.
    let png = crate::common::png_image(2, 1, &[255, 0, 0, 0, 0, 255]);
    std::fs::write(dir.join("rb.png"), png).unwrap();
    std::fs::write(
        dir.join("m.mtl"),
        "newmtl m\nKd 1 1 1\nmap_Kd -clamp on rb.png\n",
    )
    .unwrap();
    let obj = dir.join("quad.obj");
    std::fs::write(
        &obj,
        "mtllib m.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n\
         usemtl m\nf 1/1 2/2 3/3 4/4\n",
    )
    .unwrap();
    let path = obj.to_str().unwrap();
    let run = |extra: &[&str]| {
        let mut args = vec![path, "--size", "30x10", "--yaw", "0", "--pitch", "0"];
        args.extend(extra);
        let o = tty3d(&args);
        assert!(o.status.success(), "{extra:?}: {}", stderr(&o));
        assert!(stderr(&o).is_empty(), "{extra:?}: {}", stderr(&o));
        stdout(&o)
    };
    let textured = run(&["--color", "truecolor"]);
    // Red on the left, blue on the right, clamped at the edges (a quad: the n-gon path).
    assert!(
        textured.contains("38;2;255;0;0") || textured.contains("48;2;255;0;0"),
        "{textured}"
    );
    assert!(
        textured.contains("38;2;0;0;255") || textured.contains("48;2;0;0;255"),
        "{textured}"
    );
    assert_ne!(run(&["--color", "truecolor", "--no-textures"]), textured);
    for extra in [
        &["--color", "256"][..],
        &["--color", "16", "--dither"],
        &["--color", "none"],
        &["--glyphs", "quadrant"],
        &["--glyphs", "sextant"],
        &["--glyphs", "braille", "--mode", "wireframe"],
        &["--glyphs", "ascii"],
        &["--aa", "4", "--background", "#203040"],
        &[
            "--shading",
            "smooth",
            "--light",
            "1,1,1",
            "--specular",
            "0.5",
            "--fog",
        ],
    ] {
        assert_eq!(run(extra).lines().count(), 10, "{extra:?}");
    }
}

/// The completion script, run by bash itself: it completes a flag and a flag's values.
/// The manual page, read by `man` where it is installed.
#[test]
fn completions_and_the_manual_page() {
    let o = tty3d(&["--completions", "bash"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let script = temp_file("completions", "tty3d.bash", &stdout(&o));
    // As bash calls it: COMP_WORDS and COMP_CWORD set, and the command, the word being
    // completed and the word before it as arguments.
    let complete = |words: &str, cword: usize| {
        let program = format!(
            "source {}; COMP_WORDS=({words}); COMP_CWORD={cword}; \
             _tty3d tty3d \"${{COMP_WORDS[COMP_CWORD]}}\" \"${{COMP_WORDS[COMP_CWORD-1]}}\"; \
             printf '%s\\n' \"${{COMPREPLY[@]}}\"",
            script.display()
        );
        let out = Command::new("bash")
            .args(["--norc", "--noprofile", "-c", &program])
            .output()
            .expect("run bash");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let flags = complete("tty3d --gly", 1);
    assert!(flags.lines().any(|l| l == "--glyphs"), "{flags}");
    let values = complete("tty3d --glyphs ''", 2);
    for v in ["half", "quadrant", "sextant", "braille", "ascii"] {
        assert!(values.lines().any(|l| l == v), "{v} missing: {values}");
    }
    for shell in ["zsh", "fish", "elvish", "powershell"] {
        let o = tty3d(&["--completions", shell]);
        assert!(o.status.success() && !o.stdout.is_empty(), "{shell}");
    }
    let o = tty3d(&["--completions", "tcsh"]);
    assert_eq!(o.status.code(), Some(2));

    let o = tty3d(&["--man"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let page = stdout(&o);
    assert!(page.contains(".TH tty3d 1"), "{page}");
    let path = temp_file("man", "tty3d.1", &page);
    match Command::new("man")
        .arg("-l")
        .arg(&path)
        .env("MANWIDTH", "80")
        .env("MANPAGER", "cat")
        .output()
    {
        Ok(out) if out.status.success() => {
            let text = String::from_utf8_lossy(&out.stdout);
            assert!(
                text.contains("SYNOPSIS") && text.contains("--no-textures"),
                "{text}"
            );
        }
        _ => eprintln!("skipped: man cannot read pages here"),
    }
    // The help ends with examples.
    assert!(stdout(&tty3d(&["--help"])).contains("Examples:\n  tty3d teapot.obj"));
}

/// A PNG decoded with the `png` crate: its size, and its RGBA pixels row by row.
fn decode_png(path: &std::path::Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgba);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// `--output FILE.png` is the frame the terminal would show, pixel for pixel, each pixel
/// a block of image pixels shaped like it, the background transparent.
#[test]
fn output_png_is_the_frame_scaled_by_its_block() {
    let dir = crate::common::scratch().join(format!("tty3d-cli-png-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("torus.png");
    let args = ["torus", "--size", "30x10", "--yaw", "20"];
    let o = tty3d(&[&args[..], &["-o", png.to_str().unwrap()]].concat());
    assert!(o.status.success() && o.stdout.is_empty(), "{}", stderr(&o));
    let (w, h, rgba) = decode_png(&png);
    // Half blocks on 1:2 cells: square pixels, 8 × 8 image pixels each.
    assert_eq!((w, h), (30 * 8, 20 * 8));
    let text = stdout(&tty3d(&[&args[..], &["--color", "truecolor"]].concat()));
    let cells = crate::common::decode_frame(&text, 30, 10);
    let mut drawn = 0;
    for (row, line) in cells.iter().enumerate() {
        for (col, &(top, bottom)) in line.iter().enumerate() {
            for (half, colour) in [(0, top), (1, bottom)] {
                let py = 2 * row + half;
                for (dy, dx) in [(0, 0), (7, 7), (3, 5)] {
                    let (x, y) = (col * 8 + dx, py * 8 + dy);
                    let at = (y * w as usize + x) * 4;
                    let got = &rgba[at..at + 4];
                    match colour {
                        Some(c) => {
                            assert_eq!(got, [c.r, c.g, c.b, 255], "pixel ({col}, {py})");
                            drawn += 1;
                        }
                        None => assert_eq!(got[3], 0, "pixel ({col}, {py}) is background"),
                    }
                }
            }
        }
    }
    assert!(drawn > 300, "{drawn}");
    // A background makes every pixel opaque; quadrants are twice as tall as wide.
    let o = tty3d(&[
        "cube",
        "--size",
        "10x4",
        "--glyphs",
        "quadrant",
        "--background",
        "#102030",
        "-o",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (w, h, rgba) = decode_png(&png);
    assert_eq!((w, h), (20 * 8, 8 * 16));
    assert!(rgba.chunks(4).all(|p| p[3] == 255));
    assert!(rgba.chunks(4).any(|p| p == [16, 32, 48, 255]));
    // Any other name is the text, and `-` is stdout.
    let txt = dir.join("torus.txt");
    let o = tty3d(
        &[
            &args[..],
            &["--color", "truecolor", "--output", txt.to_str().unwrap()],
        ]
        .concat(),
    );
    assert!(o.status.success() && o.stdout.is_empty(), "{}", stderr(&o));
    assert_eq!(std::fs::read_to_string(&txt).unwrap(), text);
    let o = tty3d(&[&args[..], &["--color", "truecolor", "--output", "-"]].concat());
    assert_eq!(stdout(&o), text);
}

/// An unwritable --output is one line and status 1 before anything is loaded; a model
/// that fails leaves no empty file behind.
#[test]
fn an_unwritable_output_fails_before_rendering() {
    let o = tty3d(&["/no/such/model.obj", "--output", "/no/such/dir/f.png"]);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        stderr(&o),
        "tty3d: error: cannot write /no/such/dir/f.png: No such file or directory (os error 2)\n"
    );
    let dir = crate::common::scratch().join(format!("tty3d-cli-out-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("never.png");
    let o = tty3d(&["/no/such/model.obj", "--output", png.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("model.obj"), "{}", stderr(&o));
    assert!(!png.exists());
}

/// `--record`: JSON lines, a header then frames at rising times, each only what changed,
/// and the last the exact frame `--frame` draws at the last angle. Played back by the
/// real asciinema client where it is installed (`pip install asciinema`).
#[test]
fn a_recording_is_an_asciicast_that_ends_on_the_exact_frame() {
    let dir = crate::common::scratch().join(format!("tty3d-cli-cast-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cast = dir.join("spin.cast");
    let size = ["--size", "40x12"];
    let o = tty3d(
        &[
            &[
                "torus",
                "--record",
                cast.to_str().unwrap(),
                "--duration",
                "1.5",
                "--fps",
                "8",
                "--spin",
                "60",
                "--pitch",
                "30",
            ][..],
            &size,
        ]
        .concat(),
    );
    assert!(o.status.success() && o.stdout.is_empty(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&cast).unwrap();
    let mut lines = text.lines();
    let header: serde_json::Value = serde_json::from_str(lines.next().unwrap()).unwrap();
    assert_eq!(
        (
            header["version"].as_u64(),
            header["width"].as_u64(),
            header["height"].as_u64()
        ),
        (Some(2), Some(40), Some(12))
    );
    let events: Vec<(f64, String)> = lines
        .map(|l| {
            let v: serde_json::Value =
                serde_json::from_str(l).unwrap_or_else(|e| panic!("{e}: {l}"));
            assert_eq!(v[1], "o");
            (v[0].as_f64().unwrap(), v[2].as_str().unwrap().to_string())
        })
        .collect();
    // 0, 1/8, …, 1.5: 13 frames, the last at the end.
    assert_eq!(events.len(), 13);
    assert!(events.windows(2).all(|w| w[1].0 > w[0].0));
    assert_eq!(events.last().unwrap().0, 1.5);
    // After the first, frames carry the changes only.
    let first = events[0].1.len();
    assert!(events[1..].iter().all(|(_, e)| e.len() < first), "{first}");
    // The screen at the end is the frame of yaw 35 + 60·1.5 = 125.
    let played: String = events.iter().map(|(_, e)| e.as_str()).collect();
    let mut parser = vt100::Parser::new(
        std::num::NonZeroU16::new(12).unwrap(),
        std::num::NonZeroU16::new(40).unwrap(),
        0,
    );
    parser.process(played.as_bytes());
    let shown = crate::common::decode_screen(parser.screen(), 40, 12, 0);
    // The header names the one-frame command of the last view (the turn keeps one
    // distance, which --frame's own framing would not choose).
    let command = header["command"].as_str().unwrap();
    let words: Vec<&str> = command.split(' ').collect();
    assert_eq!(
        &words[..4],
        ["tty3d", "torus", "--frame", "--size"],
        "{command}"
    );
    assert!(command.contains("--yaw 125 --pitch 30"), "{command}");
    let frame = stdout(&tty3d(&words[1..]));
    assert_eq!(shown, crate::common::decode_frame(&frame, 40, 12));
    // The same bytes every time.
    let again = dir.join("again.cast");
    tty3d(
        &[
            &[
                "torus",
                "--record",
                again.to_str().unwrap(),
                "--duration",
                "1.5",
                "--fps",
                "8",
                "--spin",
                "60",
                "--pitch",
                "30",
            ][..],
            &size,
        ]
        .concat(),
    );
    assert_eq!(std::fs::read(&again).unwrap(), text.as_bytes());
    // The real player.
    match Command::new("asciinema")
        .arg("cat")
        .arg(&cast)
        .stdin(Stdio::null())
        .output()
    {
        Ok(out) if out.status.success() => {
            assert_eq!(String::from_utf8(out.stdout).unwrap(), played)
        }
        Ok(out) => panic!(
            "asciinema cat failed: {}",
            String::from_utf8_lossy(&out.stderr)
        ),
        Err(_) => eprintln!("skipped: asciinema is not installed (pip install asciinema)"),
    }
    // --record without --duration is a usage error; an unwritable file is one line.
    let o = tty3d(&["cube", "--record", cast.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--duration"), "{}", stderr(&o));
    let o = tty3d(&["cube", "--record", "/no/such/dir/x.cast", "--duration", "1"]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).starts_with("tty3d: error: cannot write /no/such/dir/x.cast"),
        "{}",
        stderr(&o)
    );
}

/// Several models in one frame: a contact sheet whose tiles and names are where its
/// layout puts them; a file that cannot be read shows its error in its tile, the others
/// still render, and the exit status says that one failed.
#[test]
fn a_contact_sheet_tiles_models_and_names_them() {
    let o = tty3d(&[
        "cube",
        "torus",
        "/no/such/model.obj",
        "sphere",
        "--size",
        "80x20",
        "--color",
        "truecolor",
    ]);
    assert_eq!(o.status.code(), Some(1));
    let err = stderr(&o);
    assert!(
        err.contains(
            "tty3d: error: /no/such/model.obj: cannot read the file: No such file or directory"
        ),
        "{err}"
    );
    assert!(
        err.ends_with("tty3d: error: 1 of the 4 models could not be read\n"),
        "{err}"
    );
    let text = stdout(&o);
    assert_eq!(text.lines().count(), 20);
    // Four tiles of 20 × 20 cells across (the squarest pictures 80x20 allows): each
    // picture 19 × 19 over its name, a column's gap to its right.
    let mut parser = vt100::Parser::new(
        std::num::NonZeroU16::new(21).unwrap(),
        std::num::NonZeroU16::new(80).unwrap(),
        0,
    );
    parser.process(text.replace('\n', "\r\n").as_bytes());
    // Whether cell (row, col) shows model pixels (a colour), not text or nothing.
    let coloured = |r: usize, c: usize| {
        let cell = parser.screen().cell(r as u16, c as u16).unwrap();
        matches!(cell.bgcolor(), vt100::Color::Rgb(..))
            || (matches!(cell.contents(), "▀" | "▄" | "█")
                && matches!(cell.fgcolor(), vt100::Color::Rgb(..)))
    };
    let plain = without_sgr(&text);
    let rows: Vec<Vec<char>> = plain.lines().map(|l| l.chars().collect()).collect();
    let name_row: String = rows[19].iter().collect();
    for (k, name) in ["cube", "torus", "model.obj", "sphere"].iter().enumerate() {
        let at = name_row
            .find(name)
            .unwrap_or_else(|| panic!("{name} not in {name_row:?}"));
        let col = name_row[..at].chars().count();
        assert!(
            (k * 20..k * 20 + 19).contains(&col),
            "{name} at column {col}"
        );
        let drawn = (0..19)
            .flat_map(|r| (k * 20..k * 20 + 20).map(move |c| (r, c)))
            .filter(|&(r, c)| coloured(r, c))
            .count();
        if k == 2 {
            // The broken one: its error, in its own tile, and no picture.
            let tile: String = (0..19)
                .map(|r| rows[r][40..60].iter().collect::<String>())
                .collect();
            assert!(tile.contains("/no/such/model.obj:"), "{tile}");
            assert_eq!(drawn, 0);
        } else {
            assert!(drawn > 60, "{name}: {drawn} cells drawn");
            // Nothing of it spills into the next tile's gap column.
            assert!((0..19).all(|r| !coloured(r, k * 20 + 19)), "{name}");
        }
    }
    // All good: status 0.
    let o = tty3d(&["cube", "torus", "--size", "40x10"]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Too many for the size: one line, status 1.
    let many: Vec<&str> = std::iter::repeat_n("cube", 30)
        .chain(["--size", "20x6"])
        .collect();
    let o = tty3d(&many);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        stderr(&o).contains("30 models do not fit in 20x6 cells"),
        "{}",
        stderr(&o)
    );
}

/// `--output FILE.html`: the frame's characters in a `<pre>`, in their colours: the same
/// cells as the text, and only colours the text uses.
#[test]
fn output_html_is_the_frame_as_a_page() {
    let dir = crate::common::scratch().join(format!("tty3d-cli-html-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let page = dir.join("torus.html");
    let args = ["torus", "--size", "40x12", "--color", "truecolor"];
    let o = tty3d(&[&args[..], &["-o", page.to_str().unwrap()]].concat());
    assert!(o.status.success(), "{}", stderr(&o));
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>") && html.contains("<title>tty3d torus</title>"));
    let start = html.find("<pre class=\"tty3d\">").unwrap() + "<pre class=\"tty3d\">".len();
    let body = &html[start..html.find("</pre>").unwrap()];
    // Each cell's (top, bottom) pixels, read from the spans' colours and the glyphs.
    let hex = |h: &str| {
        let v = |k: usize| u8::from_str_radix(&h[k..k + 2], 16).unwrap();
        tty3d::Rgb::new(v(0), v(2), v(4))
    };
    let mut rows: Vec<Vec<crate::common::DecodedCell>> = vec![Vec::new()];
    let (mut fg, mut bg) = (None, None);
    let mut rest = body;
    while let Some(ch) = rest.chars().next() {
        if let Some(tag) = rest.strip_prefix("<span style=\"") {
            let end = tag.find("\">").unwrap();
            let style = &tag[..end];
            fg = style
                .find("color:#")
                .filter(|&i| i == 0 || !style[..i].ends_with("background:"))
                .map(|i| hex(&style[i + 7..i + 13]));
            bg = style
                .find("background:#")
                .map(|i| hex(&style[i + 12..i + 18]));
            rest = &tag[end + 2..];
            continue;
        }
        if let Some(after) = rest.strip_prefix("</span>") {
            (fg, bg) = (None, None);
            rest = after;
            continue;
        }
        let cell = match ch {
            '\n' => {
                rows.push(Vec::new());
                None
            }
            '▀' => Some((fg, bg)),
            '▄' => Some((bg, fg)),
            '█' => Some((fg, fg)),
            ' ' => Some((bg, bg)),
            other => panic!("{other:?} in the page"),
        };
        rows.last_mut().unwrap().extend(cell);
        rest = &rest[ch.len_utf8()..];
    }
    let text = stdout(&tty3d(&args));
    assert_eq!(rows, crate::common::decode_frame(&text, 40, 12));
    for style in html.split("color:#").skip(1) {
        let hex = &style[..6];
        let v = |k: usize| u8::from_str_radix(&hex[k..k + 2], 16).unwrap();
        let sgr = format!("2;{};{};{}m", v(0), v(2), v(4));
        assert!(text.contains(&sgr), "#{hex} is not a colour of the frame");
    }
}

/// `--threads N` draws the same frame as one thread; a bad count is a usage error.
#[test]
fn threads_give_the_same_frame_and_a_bad_count_is_a_usage_error() {
    // The 100,000 faces of a fine sphere, written as OBJ: over the size where threads are used.
    let mesh = tty3d::uv_sphere(250, 201);
    assert!(mesh.face_count() >= tty3d::PARALLEL_FACES);
    let path = temp_file("threads", "sphere.obj", &tty3d::to_obj(&mesh, "sphere"));
    let p = path.to_str().unwrap();
    let one = tty3d(&[
        p,
        "--frame",
        "--size",
        "60x20",
        "--threads",
        "1",
        "--yaw",
        "33",
    ]);
    assert!(one.status.success(), "{}", stderr(&one));
    for n in ["2", "3", "7"] {
        let many = tty3d(&[
            p,
            "--frame",
            "--size",
            "60x20",
            "--threads",
            n,
            "--yaw",
            "33",
        ]);
        assert!(many.status.success(), "{}", stderr(&many));
        assert_eq!(many.stdout, one.stdout, "--threads {n}");
    }
    for bad in ["0", "257", "two", "-1"] {
        let o = tty3d(&["cube", "--frame", "--threads", bad]);
        assert_eq!(o.status.code(), Some(2), "--threads {bad}");
        assert!(
            stderr(&o).contains("expected a whole number of threads from 1 to 256"),
            "{}",
            stderr(&o)
        );
    }
}
