//! Fuzzing every parser from a committed seed corpus (`tests/corpus/`): mutated and random
//! inputs must give a model or an error, never a panic or a hang. More cases:
//! `PROPTEST_CASES=100000 cargo test --release fuzz`.

use std::path::{Path, PathBuf};

use proptest::prelude::*;

/// The seed files of `tests/corpus/` and their bytes, by name.
pub fn corpus() -> Vec<(PathBuf, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let mut seeds: Vec<(PathBuf, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .map(|p| {
            let bytes = std::fs::read(&p).unwrap();
            (p, bytes)
        })
        .collect();
    seeds.sort();
    seeds
}

/// A PNG and a JPEG of 16 × 16 pixels, the seeds of the image fuzzing.
fn image_seeds() -> [Vec<u8>; 2] {
    let rgb: Vec<u8> = (0..16 * 16 * 3).map(|i| (i * 7 % 256) as u8).collect();
    let mut jpeg = Vec::new();
    jpeg_encoder::Encoder::new(&mut jpeg, 80)
        .encode(&rgb, 16, 16, jpeg_encoder::ColorType::Rgb)
        .unwrap();
    [crate::common::png_image(16, 16, &rgb), jpeg]
}

/// Bytes spliced into the seeds: numbers at and past the limits, separators, keywords.
pub const TOKENS: &[&[u8]] = &[
    b"-1",
    b"0",
    b"4294967295",
    b"99999999999999999999",
    b"nan",
    b"inf",
    b"1e39",
    b"-0",
    b"/",
    b"//",
    b"\\\n",
    b"\n",
    b"\r\n",
    b"\0",
    b" ",
    b"f ",
    b"v ",
    b"vn ",
    b"l ",
    b"usemtl ",
    b"element vertex 1000000\n",
    b"property list uint int vertex_indices\n",
    b"facet normal 0 0 0\n",
    b"outer loop\n",
    b"endloop\n",
    b"vertex 1 2 3\n",
    b"\xff\xff\xff\xff",
    // The classes of input that once misbehaved: a byte-order mark, lone CRs,
    // upper-case keywords, numbers past f32, PLY faces of two, lines without end.
    b"\xef\xbb\xbf",
    b"\r",
    b"SOLID ",
    b"OUTER LOOP\n",
    b"1e308",
    b"3.5e38",
    b"2 0 1\n",
    b"property float w\n",
    b"mtllib x.mtl\n",
    // glTF: numbers that overflow counts and offsets, and the JSON's own punctuation.
    b"\"count\": 4294967295",
    b"\"byteOffset\": 4294967290,",
    b"{",
    b"}",
    b"[",
    b"\"",
    b"glTF",
    b"\x02\0\0\0",
    // Text forms the loaders read in their own ways: a tab, a comment, number syntax.
    b"\t",
    b"vt ",
    b"#",
    b"1.5e-3",
    b"+2",
    b".5",
    b"5.",
    b"1e",
    b"element vertex 3\n",
    b"end_header\n",
];

/// One edit of a seed.
#[derive(Clone, Debug)]
pub enum Edit {
    Set(usize, u8),
    Insert(usize, Vec<u8>),
    Remove(usize, usize),
    Truncate(usize),
    Repeat(usize, usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let tokens = prop::sample::select(TOKENS.to_vec());
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(i, b)| Edit::Set(i, b)),
        (any::<usize>(), tokens.prop_map(<[u8]>::to_vec)).prop_map(|(i, t)| Edit::Insert(i, t)),
        (any::<usize>(), 0usize..40).prop_map(|(i, n)| Edit::Remove(i, n)),
        any::<usize>().prop_map(Edit::Truncate),
        (any::<usize>(), 1usize..60, 1usize..30).prop_map(|(i, n, k)| Edit::Repeat(i, n, k)),
    ]
}

/// `b` with `edits` made in turn (positions taken modulo its length).
pub fn apply(mut b: Vec<u8>, edits: &[Edit]) -> Vec<u8> {
    for e in edits {
        let at = |i: usize, len: usize| if len == 0 { 0 } else { i % (len + 1) };
        match e {
            Edit::Set(i, v) if !b.is_empty() => {
                let n = b.len();
                b[i % n] = *v;
            }
            Edit::Set(..) => {}
            Edit::Insert(i, t) => {
                let i = at(*i, b.len());
                b.splice(i..i, t.iter().copied());
            }
            Edit::Remove(i, n) => {
                let i = at(*i, b.len());
                let end = (i + n).min(b.len());
                b.drain(i..end);
            }
            Edit::Truncate(i) => {
                let i = at(*i, b.len());
                b.truncate(i);
            }
            Edit::Repeat(i, n, k) => {
                let i = at(*i, b.len());
                let end = (i + n).min(b.len());
                let chunk = b[i..end].to_vec();
                for _ in 0..*k {
                    b.splice(end..end, chunk.iter().copied());
                }
            }
        }
    }
    b
}

/// Parses as each format would be chosen: by content, under the seed's own name, and
/// under each other extension. Any result is fine; a panic fails the test.
fn parse_every_way(bytes: &[u8], seed: &Path) {
    for name in [
        seed.file_name().unwrap().to_str().unwrap(),
        "x.obj",
        "x.stl",
        "x.ply",
        "x.gltf",
        "x.glb",
        "noext",
    ] {
        let path = seed.with_file_name(name);
        if let Ok(loaded) = tty3d::parse_model(bytes, &path) {
            // What loads must also be drawable.
            let mut mesh = loaded.mesh;
            mesh.fit_to_unit_sphere();
            let _ = tty3d::render(
                &mesh,
                &tty3d::Camera::default(),
                &tty3d::RenderOptions::default(),
                24,
                16,
            );
        }
    }
}

proptest! {
    // 200 cases in `cargo test`; PROPTEST_CASES asks for more.
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(200)
    ))]

    #[test]
    fn mutated_seeds_never_panic(seed in 0usize..64, edits in prop::collection::vec(edit(), 1..8)) {
        let seeds = corpus();
        let (path, bytes) = &seeds[seed % seeds.len()];
        parse_every_way(&apply(bytes.clone(), &edits), path);
    }

    /// Texture images (PNG and JPEG, made here), mutated: an image or an error.
    #[test]
    fn mutated_images_never_panic(which in 0usize..2, edits in prop::collection::vec(edit(), 1..8)) {
        let seed = &image_seeds()[which];
        let _ = tty3d::Texture::decode(&apply(seed.clone(), &edits));
    }

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600), head in prop::sample::select(vec![&b""[..], b"ply\n", b"solid ", b"v ", b"f "])) {
        let mut b = head.to_vec();
        b.extend_from_slice(&bytes);
        parse_every_way(&b, Path::new("random.bin"));
    }
}

#[test]
fn every_seed_loads() {
    for (path, bytes) in corpus() {
        let loaded = tty3d::parse_model(&bytes, &path).unwrap_or_else(|e| panic!("{e}"));
        assert!(loaded.mesh.face_count() >= 4, "{}", path.display());
    }
}

/// Every text seed loads the same written as other programs write it: behind a
/// byte-order mark, with old Mac line ends, and (STL) in upper case.
#[test]
fn every_text_seed_loads_as_other_programs_write_it() {
    for (path, bytes) in corpus() {
        let Ok(text) = std::str::from_utf8(&bytes) else {
            continue; // binary
        };
        let faces = tty3d::parse_model(&bytes, &path).unwrap().mesh.face_count();
        let mut variants = vec![
            format!("\u{feff}{text}"),
            text.replace("\r\n", "\n").replace('\n', "\r"),
        ];
        if path.extension().is_some_and(|e| e == "stl") {
            variants.push(text.to_uppercase());
        }
        for v in variants {
            let loaded = tty3d::parse_model(v.as_bytes(), &path)
                .unwrap_or_else(|e| panic!("{}: {e}\n{v:?}", path.display()));
            assert_eq!(loaded.mesh.face_count(), faces, "{}: {v:?}", path.display());
        }
    }
}
