//! Each format, each OBJ feature and each kind of bad input, with small files made here.

use std::path::{Path, PathBuf};

use glam::Vec3;
use tty3d::{Mode, Rgb};

use crate::common::frame;

/// A file in this test's own temporary folder.
fn file(test: &str, name: &str, bytes: &[u8]) -> PathBuf {
    let dir = crate::common::scratch().join(format!("tty3d-load-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

fn error(path: &Path) -> String {
    crate::common::load_error(path)
}

/// The 12 triangles of the cube, as triples of corners.
fn cube_triangles() -> Vec<[Vec3; 3]> {
    let cube = tty3d::builtin("cube").expect("a built-in");
    let p = cube.positions();
    cube.faces()
        .flat_map(|f| {
            [
                [p[f[0] as usize], p[f[1] as usize], p[f[2] as usize]],
                [p[f[0] as usize], p[f[2] as usize], p[f[3] as usize]],
            ]
        })
        .collect()
}

/// A binary STL: 80-byte header, count, 50 bytes per triangle.
fn binary_stl(header_start: &[u8], triangles: &[[Vec3; 3]], claimed: Option<u32>) -> Vec<u8> {
    let mut b = vec![0u8; 80];
    b[..header_start.len()].copy_from_slice(header_start);
    b.extend_from_slice(&claimed.unwrap_or(triangles.len() as u32).to_le_bytes());
    for t in triangles {
        b.extend_from_slice(&[0u8; 12]);
        for v in t {
            for c in v.to_array() {
                b.extend_from_slice(&c.to_le_bytes());
            }
        }
        b.extend_from_slice(&[0, 0]);
    }
    b
}

fn ascii_stl(triangles: &[[Vec3; 3]]) -> String {
    let mut s = String::from("solid cube\n");
    for t in triangles {
        s.push_str("  facet normal 0 0 0\n    outer loop\n");
        for v in t {
            s.push_str(&format!("      vertex {} {} {}\n", v.x, v.y, v.z));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s + "endsolid cube\n"
}

#[test]
fn binary_stl_loads_and_merges_shared_corners() {
    let path = file(
        "stl",
        "cube.stl",
        &binary_stl(b"made by a test", &cube_triangles(), None),
    );
    let m = tty3d::load(&path).unwrap().mesh;
    assert_eq!(m.face_count(), 12);
    assert_eq!(m.positions().len(), 8, "equal corners are one vertex");
    // The same picture as the built-in cube (depth may differ in the last bit: triangles, not quads).
    let colours = |fb: &tty3d::Framebuffer| {
        (0..24)
            .flat_map(|y| (0..40).map(move |x| (x, y)))
            .map(|(x, y)| fb.pixel(x, y))
            .collect::<Vec<_>>()
    };
    let (a, b) = (
        frame(&m, 40, 12, 30.0, 20.0, Mode::Solid),
        frame(
            &tty3d::builtin("cube").expect("a built-in"),
            40,
            12,
            30.0,
            20.0,
            Mode::Solid,
        ),
    );
    assert!(colours(&a) == colours(&b), "\n{a}\n{b}");
}

#[test]
fn a_binary_stl_that_starts_with_solid_is_still_binary() {
    let path = file(
        "stl",
        "solid.stl",
        &binary_stl(b"solid but binary", &cube_triangles(), None),
    );
    assert_eq!(tty3d::load(&path).unwrap().mesh.face_count(), 12);
    // Also whatever the extension says.
    let path = file(
        "stl",
        "misnamed.obj",
        &binary_stl(b"solid", &cube_triangles(), None),
    );
    assert_eq!(tty3d::load(&path).unwrap().mesh.face_count(), 12);
}

#[test]
fn ascii_stl_loads() {
    let path = file(
        "stl",
        "cube-ascii.stl",
        ascii_stl(&cube_triangles()).as_bytes(),
    );
    let m = tty3d::load(&path).unwrap().mesh;
    assert_eq!((m.face_count(), m.positions().len()), (12, 8));
}

#[test]
fn a_binary_stl_claiming_4_billion_triangles_but_holding_3_is_refused_at_once() {
    let three = &cube_triangles()[..3];
    let path = file("stl", "liar.stl", &binary_stl(b"", three, Some(u32::MAX)));
    let e = error(&path);
    assert!(
        e.contains("the header announces 4294967295 triangles"),
        "{e}"
    );
    assert!(e.contains("but the file has 234"), "{e}");
}

#[test]
fn stl_errors_name_the_line() {
    let path = file(
        "stl",
        "broken.stl",
        b"solid x\nfacet normal 0 0 0\nouter loop\nvertex 0 0 zero\n",
    );
    assert_eq!(
        error(&path),
        format!(
            "{}:4: expected a number for the z coordinate, found `zero`",
            path.display()
        )
    );
    let path = file("stl", "empty.stl", b"solid nothing\nendsolid nothing\n");
    assert!(error(&path).contains("no faces"));
}

#[test]
fn stl_with_nan_triangles_skips_them_with_a_warning() {
    let mut tris = cube_triangles();
    tris[0][1] = Vec3::new(f32::NAN, 0.0, 0.0);
    tris[1][2] = Vec3::new(0.0, f32::INFINITY, 0.0);
    let path = file("stl", "nan.stl", &binary_stl(b"", &tris, None));
    let loaded = tty3d::load(&path).unwrap();
    assert_eq!(loaded.mesh.face_count(), 10);
    assert_eq!(loaded.warnings.len(), 1);
    assert!(
        loaded.warnings[0].contains("skipped 2 triangles"),
        "{:?}",
        loaded.warnings
    );
}

const PLY_HEADER_CUBE: &str = "ply\nformat ascii 1.0\ncomment a cube\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n";

fn ply_cube_body() -> String {
    let cube = tty3d::builtin("cube").expect("a built-in");
    let mut s = String::new();
    for p in cube.positions() {
        s.push_str(&format!("{} {} {} 200 40 10\n", p.x, p.y, p.z));
    }
    for f in cube.faces() {
        s.push_str(&format!(
            "{} {}\n",
            f.len(),
            f.iter()
                .map(|i| i.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        ));
    }
    s
}

#[test]
fn ascii_ply_with_quads_and_vertex_colours() {
    let path = file(
        "ply",
        "cube.ply",
        (PLY_HEADER_CUBE.to_string() + &ply_cube_body()).as_bytes(),
    );
    let m = tty3d::load(&path).unwrap().mesh;
    assert_eq!((m.face_count(), m.triangle_count()), (6, 12));
    assert_eq!(m.face_color(0), Rgb::new(200, 40, 10));
}

fn binary_ply(big_endian: bool) -> Vec<u8> {
    let cube = tty3d::builtin("cube").expect("a built-in");
    let format = if big_endian {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    };
    let mut b = format!(
        "ply\nformat {format} 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\nelement face 6\nproperty list uchar uint vertex_indices\nelement extra 2\nproperty double ignored\nend_header\n"
    )
    .into_bytes();
    let f32b = |v: f32| {
        if big_endian {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    let u32b = |v: u32| {
        if big_endian {
            v.to_be_bytes()
        } else {
            v.to_le_bytes()
        }
    };
    for p in cube.positions() {
        for c in p.to_array() {
            b.extend_from_slice(&f32b(c));
        }
    }
    for f in cube.faces() {
        b.push(f.len() as u8);
        for &i in f {
            b.extend_from_slice(&u32b(i));
        }
    }
    b.extend_from_slice(&[0u8; 16]);
    b
}

#[test]
fn binary_ply_both_byte_orders() {
    for be in [false, true] {
        let path = file("ply", &format!("cube-{be}.ply"), &binary_ply(be));
        let m = tty3d::load(&path).unwrap().mesh;
        assert_eq!(m.face_count(), 6, "big endian: {be}");
        assert_eq!(
            m.positions(),
            tty3d::builtin("cube").expect("a built-in").positions()
        );
    }
}

#[test]
fn ply_triangle_strips_with_restarts() {
    let text = "ply\nformat ascii 1.0\nelement vertex 6\nproperty float x\nproperty float y\nproperty float z\nelement tristrips 1\nproperty list int int vertex_indices\nend_header\n\
                0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 2 0\n1 2 0\n7 0 1 2 3 -1 2 3\n";
    let path = file("ply", "strips.ply", text.as_bytes());
    let m = tty3d::load(&path).unwrap().mesh;
    // 0 1 2 3 → (0 1 2), (2 1 3); after −1, 2 3 alone makes none.
    assert_eq!(
        m.faces().collect::<Vec<_>>(),
        [&[0, 1, 2][..], &[2, 1, 3][..]]
    );
}

#[test]
fn ply_errors_name_the_line_or_byte() {
    let bad_index =
        PLY_HEADER_CUBE.to_string() + &ply_cube_body().replace("4 0 4 6 2", "4 0 4 6 99");
    let path = file("ply", "index.ply", bad_index.as_bytes());
    assert_eq!(
        error(&path),
        format!(
            "{}:22: face 0: vertex index 99 is out of range: 8 vertices come before it",
            path.display()
        )
    );
    let mut truncated = binary_ply(false);
    truncated.truncate(truncated.len() - 60);
    let path = file("ply", "short.ply", &truncated);
    let e = error(&path);
    assert!(
        e.contains("byte ") && e.contains("found the end of the file"),
        "{e}"
    );
    let path = file(
        "ply",
        "huge.ply",
        b"ply\nformat ascii 1.0\nelement vertex 99999999999\nend_header\n",
    );
    assert!(error(&path).contains(":3: element count 99999999999 is larger than the file"));
    let huge_list = "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uint int vertex_indices\nend_header\n\u{ff}\u{ff}\u{ff}\u{7f}";
    let path = file("ply", "list.ply", huge_list.as_bytes());
    assert!(
        error(&path).contains("does not fit in the file"),
        "{}",
        error(&path)
    );
    let path = file(
        "ply",
        "noformat.ply",
        b"ply\nelement vertex 0\nend_header\n",
    );
    assert!(error(&path).contains("expected a `format` line"));
}

#[test]
fn obj_vertex_colours_normals_points_and_tabs() {
    let text =
        "v 0 0 0 1 0 0\nv\t1\t0\t0  0 0 1\nv 0 1 0 255 255 255\nvn 0 0 1\np 1\nf 1//1 2//1 3//1\n";
    let path = file("obj", "features.obj", text.as_bytes());
    let m = tty3d::load(&path).unwrap().mesh;
    assert_eq!(
        m.vertex_colors(),
        &[
            Rgb::new(255, 0, 0),
            Rgb::new(0, 0, 255),
            Rgb::new(255, 255, 255)
        ]
    );
    assert_eq!(m.face_color(0), Rgb::new(170, 85, 170));
    assert_eq!(m.normals(), &[Vec3::Z]);
    assert_eq!(m.face_normals(0), Some(&[0, 0, 0][..]));
    let path = file(
        "obj",
        "badnormal.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//2 3//1\n",
    );
    assert_eq!(
        error(&path),
        format!(
            "{}:5: normal index 2 is out of range: 1 normals are defined before this line",
            path.display()
        )
    );
}

#[test]
fn a_model_is_recognised_by_its_content_and_an_unknown_one_is_refused() {
    let path = file(
        "fmt",
        "model.txt",
        b"# exported\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    assert_eq!(tty3d::load(&path).unwrap().mesh.face_count(), 1);
    let path = file("fmt", "model.dat", b"\x00\x01garbage");
    assert_eq!(
        error(&path),
        format!(
            "{}: unknown model format (supported: .obj, .stl, .ply, .gltf, .glb)",
            path.display()
        )
    );
}

/// Degenerate faces, repeated vertices, huge and tiny coordinates, a point, a plane:
/// each renders (or draws nothing) without a panic.
#[test]
fn odd_geometry_renders_or_is_refused_cleanly() {
    let cases: &[(&str, &str, bool)] = &[
        (
            "degenerate",
            "v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\nf 1 1 1\nv 0 1 0\nf 1 2 4\n",
            true,
        ),
        (
            "repeats",
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 2 3 3 1\n",
            true,
        ),
        ("huge", "v 0 0 0\nv 1e30 0 0\nv 0 1e30 0\nf 1 2 3\n", true),
        ("tiny", "v 0 0 0\nv 1e-30 0 0\nv 0 1e-30 0\nf 1 2 3\n", true),
        ("point", "v 3 3 3\nv 3 3 3\nv 3 3 3\nf 1 2 3\n", false),
        (
            "plane",
            "v 0 0 0\nv 1 0 0\nv 1 0 1\nv 0 0 1\nf 1 2 3 4\n",
            true,
        ),
    ];
    for &(name, text, drawn) in cases {
        let path = file("odd", &format!("{name}.obj"), text.as_bytes());
        let m = tty3d::load(&path).unwrap().mesh;
        let fb = frame(&m, 30, 10, 30.0, 20.0, Mode::Solid);
        let any = (0..20).any(|y| (0..30).any(|x| fb.pixel(x, y).is_some()));
        assert_eq!(any, drawn, "{name}:\n{fb}");
        frame(&m, 30, 10, 30.0, 20.0, Mode::Wireframe);
    }
    let path = file("odd", "inf.obj", b"v 0 0 inf\n");
    assert!(error(&path).contains(":1: expected a finite number for the z coordinate"));
}

/// Input that other programs read, and that tty3d refused or misread. Regressions: a
/// byte-order mark, CR-only line ends, an upper-case ASCII STL, coordinates beyond f32,
/// a PLY without `z`, PLY faces of two indices, an empty STL, an ASCII STL cut off.
#[test]
fn text_that_other_programs_read_is_read() {
    let cube_obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
    // A UTF-8 byte-order mark, with or without the extension.
    for name in ["bom.obj", "bom"] {
        let mut bytes = b"\xef\xbb\xbf".to_vec();
        bytes.extend_from_slice(cube_obj.as_bytes());
        let m = tty3d::load(&file("bom", name, &bytes)).unwrap().mesh;
        assert_eq!((m.positions().len(), m.face_count()), (4, 1), "{name}");
    }
    // Old Mac line ends: every vertex counted.
    let m = tty3d::load(&file(
        "cr",
        "mac.obj",
        cube_obj.replace('\n', "\r").as_bytes(),
    ))
    .unwrap()
    .mesh;
    assert_eq!((m.positions().len(), m.face_count()), (4, 1));
    // Upper-case ASCII STL, behind a BOM.
    let upper = format!("\u{feff}{}", ascii_stl(&cube_triangles()).to_uppercase());
    let m = tty3d::load(&file("upper", "UPPER.STL", upper.as_bytes()))
        .unwrap()
        .mesh;
    assert_eq!(m.face_count(), 12);
}

#[test]
fn odd_input_gets_a_message_that_says_what_is_wrong() {
    let p = file(
        "f32",
        "huge.obj",
        b"v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    assert_eq!(
        error(&p),
        format!(
            "{}:2: expected a number within ±3.4e38 (a 32-bit float) for the x coordinate, found `1e39`",
            p.display()
        )
    );
    let p = file(
        "f32",
        "huge.stl",
        ascii_stl(&cube_triangles())
            .replacen("vertex ", "vertex 1e308 ", 1)
            .as_bytes(),
    );
    assert!(
        error(&p).contains(
            "expected a number within ±3.4e38 (a 32-bit float) for the x coordinate, found `1e308`"
        ),
        "{}",
        error(&p)
    );
    let no_z = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n0 0\n1 0\n0 1\n3 0 1 2\n";
    let p = file("noz", "flat.ply", no_z.as_bytes());
    assert_eq!(
        error(&p),
        format!(
            "{}:3: expected properties x, y and z in the vertex element, found no `z`",
            p.display()
        )
    );
    let pairs = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n2 1 2\n";
    let p = file("pairs", "pairs.ply", pairs.as_bytes());
    assert_eq!(
        error(&p),
        format!(
            "{}: no faces: all 2 faces have fewer than 3 vertices",
            p.display()
        )
    );
    // An empty or short STL says what a binary STL needs, once.
    let p = file("short", "empty.stl", b"");
    assert_eq!(
        error(&p),
        format!(
            "{}: binary STL: expected an 84-byte header (80 bytes, then the triangle count), found 0 bytes",
            p.display()
        )
    );
    let p = file("short", "none.stl", &binary_stl(b"", &[], None));
    assert_eq!(
        error(&p),
        format!(
            "{}: no faces: the header announces 0 triangles",
            p.display()
        )
    );
    // An ASCII STL cut off inside a facet: the line it began on; what came before loads.
    let whole = ascii_stl(&cube_triangles());
    let cut = &whole[..whole.find("endloop").unwrap()];
    let p = file("cut", "cut.stl", cut.as_bytes());
    assert_eq!(
        error(&p),
        format!(
            "{}: no faces: the file ends inside the facet that begins on line 3 (expected `endloop`)",
            p.display()
        )
    );
    let two = whole.match_indices("endloop").nth(1).unwrap().0;
    let p = file("cut", "cut2.stl", &whole.as_bytes()[..two]);
    let loaded = tty3d::load(&p).unwrap();
    assert_eq!(loaded.mesh.face_count(), 1);
    assert_eq!(
        loaded.warnings,
        [format!(
            "{}: the file ends inside the facet that begins on line 10 (expected `endloop`); that facet is left out",
            p.display()
        )]
    );
    // A folder.
    let dir = crate::common::scratch();
    assert_eq!(
        error(&dir),
        format!("{}: is a folder, not a model file", dir.display())
    );
}

/// PLY and binary STL from a pipe. Regression: sizes were checked against the length of
/// a file that a pipe does not have ("element count 134345 is larger than the file (0
/// bytes)"; a binary STL was an "unknown model format").
#[test]
fn models_are_read_from_a_pipe_as_a_stream() {
    let ply = format!(
        "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\nproperty uchar green\nproperty uchar blue\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n{}",
        ply_cube_body()
    );
    let stl = binary_stl(b"solid binary", &cube_triangles(), None);
    let mut truncated = stl.clone();
    truncated.truncate(84 + 50 * 4);
    for (bytes, expected) in [
        (ply.as_bytes().to_vec(), Ok(6)),
        (stl.clone(), Ok(12)),
        (
            truncated,
            Err("binary STL: the header announces 12 triangles, but the file ends after 4"),
        ),
    ] {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_tty3d"))
            .args(["/dev/stdin", "--frame", "--size", "20x6", "--color", "none"])
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let mut stdin = child.stdin.take().unwrap();
        let writer = std::thread::spawn(move || {
            use std::io::Write;
            let _ = stdin.write_all(&bytes);
        });
        let out = child.wait_with_output().unwrap();
        writer.join().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        match expected {
            Ok(_) => {
                assert!(out.status.success(), "{err}");
                assert!(
                    String::from_utf8_lossy(&out.stdout).contains('@') || !out.stdout.is_empty()
                );
            }
            Err(message) => {
                assert_eq!(out.status.code(), Some(1));
                assert_eq!(err, format!("tty3d: error: /dev/stdin: {message}\n"));
            }
        }
    }
}
