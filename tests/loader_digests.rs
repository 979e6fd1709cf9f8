//! The loaders read the same meshes and say the same errors as the build before their
//! fast paths: every seed of the fuzz corpus, a fixed set of mutations of each, and (when
//! they are here) the shared models, each reduced to one line (a digest of every vertex
//! bit for bit, every face, normal, texture coordinate, colour and material, or the
//! error's message with its line number). The snapshots were made with the loaders
//! before the fast paths; a change of a loader that changes a line must be looked at.

use std::fmt::Write as _;
use std::path::Path;

use tty3d::{LoadError, Loaded, Mesh};

/// FNV-1a over 64 bits: a stable digest, the same on every machine.
struct Digest(u64);

impl Digest {
    fn new() -> Self {
        Digest(0xcbf2_9ce4_8422_2325)
    }

    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    fn u32(&mut self, v: u32) {
        self.bytes(&v.to_le_bytes());
    }

    fn f32(&mut self, v: f32) {
        self.u32(v.to_bits());
    }
}

fn mesh_digest(mesh: &Mesh) -> u64 {
    let mut d = Digest::new();
    for p in mesh.positions() {
        p.to_array().into_iter().for_each(|c| d.f32(c));
    }
    d.bytes(b"|");
    for n in mesh.normals() {
        n.to_array().into_iter().for_each(|c| d.f32(c));
    }
    d.bytes(b"|");
    for t in mesh.texcoords() {
        t.to_array().into_iter().for_each(|c| d.f32(c));
    }
    d.bytes(b"|");
    for c in mesh.vertex_colors() {
        d.bytes(&[c.r, c.g, c.b]);
    }
    d.bytes(b"|");
    for i in 0..mesh.face_count() {
        d.u32(mesh.face(i).len() as u32);
        mesh.face(i).iter().for_each(|&v| d.u32(v));
        d.u32(mesh.face_material(i));
        for corners in [mesh.face_normals(i), mesh.face_texcoords(i)] {
            match corners {
                Some(c) => c.iter().for_each(|&v| d.u32(v)),
                None => d.bytes(b"-"),
            }
        }
    }
    d.bytes(b"|");
    for s in mesh.segments() {
        s.iter().for_each(|&v| d.u32(v));
    }
    for m in mesh.materials() {
        d.bytes(m.name.as_bytes());
        d.bytes(&[
            m.diffuse.r,
            m.diffuse.g,
            m.diffuse.b,
            m.unlit as u8,
            m.texture.is_some() as u8,
        ]);
    }
    d.0
}

fn line(name: &str, result: Result<Loaded, LoadError>) -> String {
    match result {
        Ok(loaded) => format!(
            "{name}: {} vertices, {} faces, {} warnings, {:016x}",
            loaded.mesh.positions().len(),
            loaded.mesh.face_count(),
            loaded.warnings.len(),
            mesh_digest(&loaded.mesh)
        ),
        Err(e) => format!("{name}: {e}"),
    }
}

/// A fixed sequence of pseudo-random numbers (xorshift64).
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// One to four of the fuzz tests' edits, drawn from `rng`.
fn mutate(bytes: &[u8], rng: &mut Rng) -> Vec<u8> {
    use crate::fuzz::{Edit, TOKENS};
    let edits: Vec<Edit> = (0..1 + rng.below(4))
        .map(|_| {
            let at = rng.next() as usize;
            match rng.below(4) {
                0 => Edit::Set(at, rng.next() as u8),
                1 => Edit::Insert(at, TOKENS[rng.below(TOKENS.len())].to_vec()),
                2 => Edit::Remove(at, 1 + rng.below(12)),
                _ => Edit::Truncate(bytes.len() * 3 / 4 + rng.below(bytes.len() / 4 + 1)),
            }
        })
        .collect();
    crate::fuzz::apply(bytes.to_vec(), &edits)
}

#[test]
fn the_corpus_and_its_mutations_load_as_before() {
    let mut out = String::new();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for (path, bytes) in crate::fuzz::corpus() {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let as_named = Path::new(&name);
        writeln!(out, "{}", line(&name, tty3d::parse_model(&bytes, as_named))).unwrap();
        for k in 0..100 {
            let mutant = mutate(&bytes, &mut rng);
            let label = format!("{name} #{k}");
            writeln!(
                out,
                "{}",
                line(&label, tty3d::parse_model(&mutant, as_named))
            )
            .unwrap();
        }
    }
    insta::assert_snapshot!("corpus_digests", out);
}

#[test]
fn the_shared_models_load_as_before() {
    let Some(dir) = crate::common::shared_models() else {
        return;
    };
    let mut files = crate::common::shared_model_files(&dir);
    files.extend(crate::common::shared_model_files(&dir.join("textured")));
    let mut out = String::new();
    for path in files {
        let name = path.strip_prefix(&dir).unwrap().display().to_string();
        let result = tty3d::load(&path);
        writeln!(out, "{}", line(&name, result)).unwrap();
    }
    insta::assert_snapshot!("shared_model_digests", out);
}
