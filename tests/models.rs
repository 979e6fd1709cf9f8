//! The shipped models match their generator; the real-world models load and render.

use std::path::PathBuf;

use tty3d::Mode;

use crate::common::{frame, maybe_png, shared_models};

/// `models/NAME.obj` is exactly what the generator writes. Run with `TTY3D_WRITE_MODELS=1`
/// to rewrite the files after changing a generator.
#[test]
fn shipped_models_match_the_generator() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models");
    for name in tty3d::BUILTIN_NAMES {
        let path = dir.join(format!("{name}.obj"));
        let expected = tty3d::to_obj(
            &tty3d::builtin(name).unwrap(),
            &format!("tty3d built-in `{name}`"),
        );
        if std::env::var_os("TTY3D_WRITE_MODELS").is_some() {
            std::fs::create_dir_all(&dir).unwrap();
            std::fs::write(&path, &expected).unwrap();
        }
        let shipped = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            shipped == expected,
            "{} differs from the generator; run TTY3D_WRITE_MODELS=1 cargo test",
            path.display()
        );
        // And the shipped file loads back into the very same mesh.
        let loaded = tty3d::load(&path).unwrap().mesh;
        assert_eq!(
            loaded.positions(),
            tty3d::builtin(name).unwrap().positions()
        );
    }
}

/// Every real-world model in ../shared/models loads and draws a picture.
#[test]
fn real_world_models_load_and_render() {
    let Some(dir) = shared_models() else {
        return;
    };
    let mut seen = 0;
    for path in crate::common::shared_model_files(&dir) {
        let loaded = tty3d::load(&path).unwrap_or_else(|e| panic!("{e}"));
        assert!(loaded.mesh.face_count() > 100, "{}", path.display());
        let fb = frame(&loaded.mesh, 80, 24, 30.0, 20.0, Mode::Solid);
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        maybe_png(&fb, &name);
        let drawn = (0..48)
            .flat_map(|y| (0..80).map(move |x| (x, y)))
            .filter(|&(x, y)| fb.pixel(x, y).is_some())
            .count();
        assert!(drawn > 100, "{name}: only {drawn} pixels drawn\n{fb}");
        seen += 1;
    }
    assert!(seen >= 14, "only {seen} models read");
}

/// beetle.obj names a material library that is not there: a warning, and still a picture.
#[test]
fn a_missing_mtl_is_a_warning() {
    let Some(dir) = shared_models() else {
        return;
    };
    let loaded = tty3d::load(&dir.join("beetle.obj")).unwrap();
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    assert!(
        loaded.warnings[0].contains("cannot read material library"),
        "{}",
        loaded.warnings[0]
    );
}
