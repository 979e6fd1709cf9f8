//! glTF, GLB and textured OBJ: small files made here (a textured quad with a known
//! checkerboard, node transforms, every index type, strips and fans, and each kind of bad
//! file), and the real models in `../shared/models/textured` when they are there.

use std::path::{Path, PathBuf};

use base64::Engine;
use glam::Vec3;
use tty3d::{
    Camera, Framebuffer, Light, Lighting, Mesh, RenderOptions, Renderer, Rgb, Shading, Textures,
};

use crate::common::{maybe_png, png_image, shared_models};

/// A file in this test's own temporary folder.
fn file(test: &str, name: &str, bytes: &[u8]) -> PathBuf {
    let dir = crate::common::scratch().join(format!("tty3d-tex-{test}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

fn b64(bytes: &[u8]) -> String {
    base64::engine::general_purpose::STANDARD.encode(bytes)
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A square from (−1, −1, 0) to (1, 1, 0) facing +Z, its texture's top-left corner at
/// the top-left vertex.
const QUAD_POSITIONS: [f32; 12] = [
    -1.0, -1.0, 0.0, 1.0, -1.0, 0.0, 1.0, 1.0, 0.0, -1.0, 1.0, 0.0,
];
const QUAD_UVS: [f32; 8] = [0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0];

/// A glTF of the quad (two triangles, u16 indices) whose material has `material`'s JSON
/// (`baseColorTexture` refers to texture 0, an embedded PNG `png`), `extra` top-level members.
fn quad_gltf(png: &[u8], material: &str, extra: &str) -> String {
    let mut bin = f32s(&QUAD_POSITIONS);
    bin.extend(f32s(&QUAD_UVS));
    for i in [0u16, 1, 2, 0, 2, 3] {
        bin.extend(i.to_le_bytes());
    }
    format!(
        r#"{{
  "asset": {{"version": "2.0"}}, {extra}
  "scene": 0, "scenes": [{{"nodes": [0]}}], "nodes": [{{"mesh": 0}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "TEXCOORD_0": 1}}, "indices": 2, "material": 0}}]}}],
  "materials": [{material}],
  "textures": [{{"source": 0, "sampler": 0}}], "samplers": [{{}}],
  "images": [{{"uri": "data:image/png;base64,{png}"}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{bin}"}}],
  "bufferViews": [{{"buffer": 0, "byteOffset": 0, "byteLength": 48}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 32}}, {{"buffer": 0, "byteOffset": 80, "byteLength": 12}}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-1,-1,0], "max": [1,1,0]}},
    {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"}},
    {{"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}}
  ]
}}"#,
        png = b64(png),
        len = bin.len(),
        bin = b64(&bin),
    )
}

const TEXTURED: &str = r#"{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}"#;

/// 4 × 4 texels, a checkerboard of white and black with the top-left texel red.
fn checker_png() -> Vec<u8> {
    let mut rgb = Vec::new();
    for y in 0..4 {
        for x in 0..4 {
            rgb.extend(match (x, y) {
                (0, 0) => [255, 0, 0],
                _ if (x + y) % 2 == 0 => [255, 255, 255],
                _ => [0, 0, 0],
            });
        }
    }
    png_image(4, 4, &rgb)
}

fn load(path: &Path) -> tty3d::Loaded {
    tty3d::load(path).unwrap_or_else(|e| panic!("{e}"))
}

fn error(path: &Path) -> String {
    crate::common::load_error(path)
}

/// The quad seen face-on from +Z at `distance`, on `w × h` pixels, as it is (not fitted).
fn face_on(mesh: &Mesh, w: u32, h: u32, distance: f32, options: &RenderOptions) -> Framebuffer {
    let camera = Camera {
        distance,
        yaw: 0.0,
        pitch: 0.0,
        ..Camera::default()
    };
    let mut fb = Framebuffer::new(w, h);
    Renderer::new().render(mesh, &camera, options, &mut fb);
    fb
}

/// The pixel over world point (x, y, 0) of the face-on view.
fn pixel_at(fb: &Framebuffer, distance: f32, x: f32, y: f32) -> Rgb {
    let camera = Camera {
        distance,
        yaw: 0.0,
        pitch: 0.0,
        ..Camera::default()
    };
    let proj = tty3d::Projection::new(&camera, fb.width(), fb.height());
    let p = proj.project(Vec3::new(x, y, -distance));
    fb.pixel(p.x as u32, p.y as u32)
        .unwrap_or_else(|| panic!("nothing drawn at ({x}, {y})\n{fb}"))
}

#[test]
fn a_textured_quad_shows_its_checkerboard_the_right_way_round() {
    let path = file(
        "quad",
        "quad.gltf",
        quad_gltf(&checker_png(), TEXTURED, "").as_bytes(),
    );
    let loaded = load(&path);
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    let fb = face_on(&loaded.mesh, 64, 64, 3.0, &RenderOptions::default());
    maybe_png(&fb, "gltf-checker-quad");
    // Texel (i, j) is centred on x = −1 + (2i + 1)/4, y = 1 − (2j + 1)/4; face-on, the
    // headlight gives full brightness, and a pixel centre is within half a pixel (a
    // sixteenth of a texel here) of the texel's centre.
    for j in 0..4 {
        for i in 0..4 {
            let c = pixel_at(
                &fb,
                3.0,
                -1.0 + (2 * i + 1) as f32 / 4.0,
                1.0 - (2 * j + 1) as f32 / 4.0,
            );
            let expected = match (i, j) {
                (0, 0) => Rgb::new(255, 0, 0),
                _ if (i + j) % 2 == 0 => Rgb::new(255, 255, 255),
                _ => Rgb::new(0, 0, 0),
            };
            // Within a tenth of white in light (a pixel centre mixes in a little of the next texel).
            let near = |a: u8, b: u8| (tty3d_linear(a) - tty3d_linear(b)).abs() <= 0.1;
            assert!(
                near(c.r, expected.r) && near(c.g, expected.g) && near(c.b, expected.b),
                "texel ({i}, {j}): {c:?}, expected about {expected:?}\n{fb}"
            );
        }
    }
    // Textures off: the material's colour, white (glTF's default base colour).
    let off = face_on(
        &loaded.mesh,
        64,
        64,
        3.0,
        &RenderOptions::default().with_textures(Textures::Off),
    );
    assert_eq!(pixel_at(&off, 3.0, -0.75, 0.75), Rgb::new(255, 255, 255));
}

/// One terminal pixel over dozens of texels must show their mean, not one of them: the
/// mipmap level is chosen from the footprint. Point sampling gives black or white here.
#[test]
fn a_fine_checkerboard_far_away_is_its_mean_grey_not_noise() {
    let n = 256;
    let mut rgb = Vec::new();
    for y in 0..n {
        for x in 0..n {
            let v = if (x + y) % 2 == 0 { 255 } else { 0 };
            rgb.extend([v, v, v]);
        }
    }
    let path = file(
        "fine",
        "fine.gltf",
        quad_gltf(&png_image(n, n, &rgb), TEXTURED, "").as_bytes(),
    );
    let mesh = load(&path).mesh;
    let fb = face_on(&mesh, 40, 40, 3.0, &RenderOptions::default());
    let mut drawn = 0;
    for y in 0..40 {
        for x in 0..40 {
            if let Some(c) = fb.pixel(x, y) {
                drawn += 1;
                // Half the light of white is sRGB 188.
                assert!(
                    c.r.abs_diff(188) <= 12 && c.r == c.g && c.g == c.b,
                    "({x}, {y}): {c:?}\n{fb}"
                );
            }
        }
    }
    assert!(drawn > 400, "{drawn}");
}

/// A texture of one colour times a white material is that colour: the same frame as the
/// untextured material, under the frame contract's headlight and under lighting.
#[test]
fn a_uniform_texture_draws_as_its_colour_would() {
    let colour = [200u8, 100, 50];
    let rgb: Vec<u8> = colour.iter().copied().cycle().take(3 * 9).collect();
    let textured = load(&file(
        "uniform",
        "t.gltf",
        quad_gltf(&png_image(3, 3, &rgb), TEXTURED, "").as_bytes(),
    ))
    .mesh;
    let factor = colour.map(tty3d_linear);
    let plain_material = format!(
        r#"{{"pbrMetallicRoughness": {{"baseColorFactor": [{}, {}, {}, 1]}}}}"#,
        factor[0], factor[1], factor[2]
    );
    let plain = load(&file(
        "uniform",
        "p.gltf",
        quad_gltf(&png_image(3, 3, &rgb), &plain_material, "").as_bytes(),
    ))
    .mesh;
    assert_eq!(plain.materials()[1].diffuse, Rgb::new(200, 100, 50));
    let lit = RenderOptions::default().with_lighting(
        Lighting::default()
            .with_shading(Shading::Smooth)
            .with_light(Light::Direction(Vec3::new(1.0, 2.0, 3.0)))
            .with_specular(Some(0.3)),
    );
    for options in [RenderOptions::default(), lit] {
        for yaw in [0.0, 40.0] {
            let camera = Camera {
                distance: 3.0,
                yaw,
                pitch: 20.0,
                ..Camera::default()
            };
            let (mut a, mut b) = (Framebuffer::new(48, 48), Framebuffer::new(48, 48));
            Renderer::new().render(&textured, &camera, &options, &mut a);
            Renderer::new().render(&plain, &camera, &options, &mut b);
            assert_eq!(a.to_string(), b.to_string());
            assert_eq!(tty3d::to_ansi(&a), tty3d::to_ansi(&b));
        }
    }
}

/// The linear light of an sRGB byte, as a glTF factor would give it.
fn tty3d_linear(c: u8) -> f64 {
    let v = c as f64 / 255.0;
    if v <= 0.04045 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// A glTF of triangles from `positions` with `indices` of component type `ty`, mode `mode`,
/// on a node with `node` JSON members (a transform) and a child node.
fn geometry_gltf(positions: &[f32], indices: &[u32], ty: u32, mode: u32, node: &str) -> String {
    let mut bin = f32s(positions);
    let at = bin.len();
    for &i in indices {
        match ty {
            5121 => bin.push(i as u8),
            5123 => bin.extend((i as u16).to_le_bytes()),
            _ => bin.extend(i.to_le_bytes()),
        }
    }
    let index_bytes = bin.len() - at;
    format!(
        r#"{{"asset": {{"version": "2.0"}}, "scene": 0, "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"children": [1] {node}}}, {{"mesh": 0, "translation": [0, 0, 1]}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0}}, "indices": 1, "mode": {mode}}}]}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{bin}"}}],
  "bufferViews": [{{"buffer": 0, "byteLength": {at}}}, {{"buffer": 0, "byteOffset": {at}, "byteLength": {index_bytes}}}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": {n}, "type": "VEC3"}},
    {{"bufferView": 1, "componentType": {ty}, "count": {ni}, "type": "SCALAR"}}
  ]}}"#,
        len = bin.len(),
        bin = b64(&bin),
        n = positions.len() / 3,
        ni = indices.len(),
    )
}

fn triangles(mesh: &Mesh) -> Vec<[Vec3; 3]> {
    let p = mesh.positions();
    mesh.faces()
        .map(|f| [p[f[0] as usize], p[f[1] as usize], p[f[2] as usize]])
        .collect()
}

#[test]
fn every_index_type_strips_fans_and_node_transforms() {
    let grid: Vec<f32> = (0..4)
        .flat_map(|k| [k as f32, (k % 2) as f32, 0.0])
        .collect();
    // A strip of 4 vertices is 2 triangles, the second turned back to the first's winding.
    let list = [0, 1, 2, 2, 1, 3];
    let reference = triangles(
        &load(&file(
            "ix",
            "list.gltf",
            geometry_gltf(&grid, &list, 5125, 4, "").as_bytes(),
        ))
        .mesh,
    );
    assert_eq!(reference.len(), 2);
    for ty in [5121, 5123, 5125] {
        let strip = geometry_gltf(&grid, &[0, 1, 2, 3], ty, 5, "");
        let got = triangles(&load(&file("ix", &format!("strip-{ty}.gltf"), strip.as_bytes())).mesh);
        assert_eq!(got, reference, "strip with component type {ty}");
        let list = geometry_gltf(&grid, &list, ty, 4, "");
        let got = triangles(&load(&file("ix", &format!("list-{ty}.gltf"), list.as_bytes())).mesh);
        assert_eq!(got, reference, "list with component type {ty}");
    }
    // Lines, a line strip and a line loop are segments.
    for (mode, segments) in [(1, 2), (3, 3), (2, 4)] {
        let lines = geometry_gltf(&grid, &[0, 1, 2, 3], 5123, mode, "");
        let mesh = load(&file("ix", &format!("lines-{mode}.gltf"), lines.as_bytes())).mesh;
        assert_eq!(
            (mesh.face_count(), mesh.segments().len()),
            (0, segments),
            "mode {mode}"
        );
    }
    // Points are not drawn: a file of points alone has nothing to draw.
    let points = geometry_gltf(&grid, &[0, 1, 2, 3], 5123, 0, "");
    assert!(error(&file("ix", "points.gltf", points.as_bytes())).contains("no faces"));
    // A fan around vertex 0.
    let fan = load(&file(
        "ix",
        "fan.gltf",
        geometry_gltf(&grid, &[0, 1, 2, 3], 5123, 6, "").as_bytes(),
    ))
    .mesh;
    assert_eq!(fan.face_count(), 2);
    assert_eq!(fan.face(1), &[0, 2, 3]);
    // The child moves the mesh 1 along z; its parent scales by 2 and turns a quarter
    // about +Y (x → −z): vertex (1, 1, 0) + (0, 0, 1) → scaled (2, 2, 2) → (2, 2, −2).
    let node =
        r#", "scale": [2, 2, 2], "rotation": [0, 0.7071067811865476, 0, 0.7071067811865476]"#;
    let placed = load(&file(
        "ix",
        "placed.gltf",
        geometry_gltf(&grid, &[0, 1, 2], 5123, 4, node).as_bytes(),
    ))
    .mesh;
    let v = placed.positions()[1];
    assert!((v - Vec3::new(2.0, 2.0, -2.0)).length() < 1e-5, "{v}");
    // The same with a column-major matrix.
    let node = r#", "matrix": [0,0,-2,0, 0,2,0,0, 2,0,0,0, 0,0,0,1]"#;
    let placed = load(&file(
        "ix",
        "matrix.gltf",
        geometry_gltf(&grid, &[0, 1, 2], 5123, 4, node).as_bytes(),
    ))
    .mesh;
    let v = placed.positions()[1];
    assert!((v - Vec3::new(2.0, 2.0, -2.0)).length() < 1e-5, "{v}");
}

/// A GLB of `json` and `bin`, padded as the specification says.
fn glb(json: &str, bin: &[u8]) -> Vec<u8> {
    let mut j = json.as_bytes().to_vec();
    while !j.len().is_multiple_of(4) {
        j.push(b' ');
    }
    let mut b = bin.to_vec();
    while !b.len().is_multiple_of(4) {
        b.push(0);
    }
    let total = 12 + 8 + j.len() + 8 + b.len();
    let mut out = b"glTF".to_vec();
    out.extend(2u32.to_le_bytes());
    out.extend((total as u32).to_le_bytes());
    out.extend((j.len() as u32).to_le_bytes());
    out.extend(0x4E4F_534Au32.to_le_bytes());
    out.extend(j);
    out.extend((b.len() as u32).to_le_bytes());
    out.extend(0x004E_4942u32.to_le_bytes());
    out.extend(b);
    out
}

const TRIANGLE_GLB_JSON: &str = r#"{"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
  "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
  "buffers": [{"byteLength": 36}], "bufferViews": [{"buffer": 0, "byteLength": 36}],
  "accessors": [{"bufferView": 0, "componentType": 5126, "count": COUNT, "type": "VEC3"}]}"#;

#[test]
fn a_glb_reads_its_bin_chunk() {
    let bin = f32s(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    let path = file(
        "glb",
        "t.glb",
        &glb(&TRIANGLE_GLB_JSON.replace("COUNT", "3"), &bin),
    );
    let mesh = load(&path).mesh;
    assert_eq!((mesh.positions().len(), mesh.face_count()), (3, 1));
}

/// Each bad file is one line naming the file and what is wrong, and nothing is allocated
/// for what a file only claims.
#[test]
fn bad_gltf_files_are_one_line_each() {
    let bin = f32s(&[0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]);
    let good = glb(&TRIANGLE_GLB_JSON.replace("COUNT", "3"), &bin);
    let quad = quad_gltf(&checker_png(), TEXTURED, "");
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("truncated.glb", good[..good.len() - 10].to_vec(), "GLB byte 8: the header gives a length of"),
        ("short.glb", good[..10].to_vec(), "GLB byte 0: a 12-byte header was expected"),
        ("v1.glb", [&b"glTF\x01\0\0\0"[..], &good[8..]].concat(), "GLB byte 4: version 1, expected 2"),
        (
            "huge-count.glb",
            glb(&TRIANGLE_GLB_JSON.replace("COUNT", "4000000000"), &bin),
            "accessor 0: 4000000000 elements of 12 bytes",
        ),
        (
            "past.glb",
            glb(&TRIANGLE_GLB_JSON.replace("COUNT", "4"), &bin),
            "run past its bufferView of 36 bytes",
        ),
        ("not.gltf", b"{ \"asset\": [1, 2".to_vec(), "not.gltf:1: expected glTF JSON"),
        (
            "missing-buffer.gltf",
            with_buffer_uri(&quad, "gone.bin").into_bytes(),
            "buffer 0: cannot read",
        ),
        (
            "draco.gltf",
            quad_gltf(&checker_png(), TEXTURED, r#""extensionsUsed": ["KHR_draco_mesh_compression"], "extensionsRequired": ["KHR_draco_mesh_compression"],"#).into_bytes(),
            "compressed with KHR_draco_mesh_compression, which is not read",
        ),
        // The `gltf` crate's own validation indexed the accessors with this and panicked.
        (
            "bad-position.gltf",
            quad.replace(r#""POSITION": 0"#, r#""POSITION": 9"#).into_bytes(),
            "accessor 9 does not exist",
        ),
        // And its `Image::source` unwrapped a missing mimeType: now a warning, see below.
        (
            "bad-index.gltf",
            quad.replace(r#""indices": 2"#, r#""indices": 7"#).into_bytes(),
            "not valid glTF",
        ),
    ];
    for (name, bytes, expected) in cases {
        let path = file("bad", name, &bytes);
        let e = error(&path);
        assert!(
            e.contains(expected),
            "{name}: expected {expected:?} in\n{e}"
        );
        assert!(e.starts_with(&path.display().to_string()), "{name}: {e}");
        assert!(!e.contains('\n'), "{name}: {e}");
    }
}

/// `gltf` with its buffer's URI replaced by `uri`.
fn with_buffer_uri(gltf: &str, uri: &str) -> String {
    let key = "\"uri\": \"data:application/octet-stream;base64,";
    let start = gltf.find(key).unwrap() + "\"uri\": \"".len();
    let end = start + gltf[start..].find('"').unwrap();
    format!("{}{uri}{}", &gltf[..start], &gltf[end..])
}

/// `KHR_mesh_quantization` (gltfpack's output): positions as 16-bit integers scaled by
/// the node, texture coordinates as normalized 16-bit ones: the same quad as in floats.
#[test]
fn a_quantized_mesh_is_the_float_one() {
    // Positions: VEC3 of i16 is 6 bytes, padded to a stride of 8.
    let mut data: Vec<u8> = Vec::new();
    for k in 0..4 {
        for v in &QUAD_POSITIONS[3 * k..3 * k + 3] {
            data.extend(((v * 1000.0) as i16).to_le_bytes());
        }
        data.extend([0, 0]);
    }
    for v in QUAD_UVS {
        data.extend(((v * 65535.0) as u16).to_le_bytes());
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        data.extend(i.to_le_bytes());
    }
    let gltf = format!(
        r#"{{"asset": {{"version": "2.0"}}, "extensionsUsed": ["KHR_mesh_quantization"],
  "extensionsRequired": ["KHR_mesh_quantization"], "scenes": [{{"nodes": [0]}}],
  "nodes": [{{"mesh": 0, "scale": [0.001, 0.001, 0.001]}}],
  "meshes": [{{"primitives": [{{"attributes": {{"POSITION": 0, "TEXCOORD_0": 1}}, "indices": 2, "material": 0}}]}}],
  "materials": [{TEXTURED}], "textures": [{{"source": 0}}],
  "images": [{{"uri": "data:image/png;base64,{png}"}}],
  "buffers": [{{"byteLength": {len}, "uri": "data:application/octet-stream;base64,{bin}"}}],
  "bufferViews": [{{"buffer": 0, "byteLength": 32, "byteStride": 8}}, {{"buffer": 0, "byteOffset": 32, "byteLength": 16}}, {{"buffer": 0, "byteOffset": 48, "byteLength": 12}}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5122, "count": 4, "type": "VEC3", "min": [-1000,-1000,0], "max": [1000,1000,0]}},
    {{"bufferView": 1, "componentType": 5123, "normalized": true, "count": 4, "type": "VEC2"}},
    {{"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}}
  ]}}"#,
        png = b64(&checker_png()),
        len = data.len(),
        bin = b64(&data),
    );
    let loaded = load(&file("quantized", "q.gltf", gltf.as_bytes()));
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    let float = load(&file(
        "quantized",
        "f.gltf",
        quad_gltf(&checker_png(), TEXTURED, "").as_bytes(),
    ))
    .mesh;
    for (q, f) in loaded.mesh.positions().iter().zip(float.positions()) {
        assert!((*q - *f).length() < 1e-5, "{q} {f}");
    }
    for (q, f) in loaded.mesh.texcoords().iter().zip(float.texcoords()) {
        assert!((*q - *f).length() < 1e-4, "{q} {f}");
    }
    let a = face_on(&loaded.mesh, 64, 64, 3.0, &RenderOptions::default());
    let b = face_on(&float, 64, 64, 3.0, &RenderOptions::default());
    assert_eq!(tty3d::to_text(&a), tty3d::to_text(&b));
}

#[test]
fn an_unknown_required_extension_and_a_bad_image_are_warnings() {
    let quad = quad_gltf(
        &checker_png(),
        TEXTURED,
        r#""extensionsUsed": ["KHR_lights_punctual"], "extensionsRequired": ["KHR_lights_punctual"],"#,
    );
    let loaded = load(&file("warn", "q.gltf", quad.as_bytes()));
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    assert!(
        loaded.warnings[0].contains("requires the extension KHR_lights_punctual"),
        "{:?}",
        loaded.warnings
    );
    // An image that is not an image: one warning, and the faces keep their colour.
    let broken = quad_gltf(b"not a png at all", TEXTURED, "");
    let loaded = load(&file("warn", "b.gltf", broken.as_bytes()));
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    assert!(
        loaded.warnings[0].contains("image 0: not a PNG or JPEG image"),
        "{:?}",
        loaded.warnings
    );
    assert!(loaded.mesh.materials().iter().all(|m| m.texture.is_none()));
    // An image in a bufferView without a mimeType, or with neither uri nor bufferView.
    for (image, problem) in [
        (r#"{"bufferView": 0}"#, "image 0: "),
        (
            r#"{"name": "nothing"}"#,
            "image 0: neither a uri nor a bufferView",
        ),
    ] {
        let start = quad.find(r#"{"uri": "data:image/png"#).unwrap();
        let end = start + quad[start..].find('}').unwrap() + 1;
        let odd = format!("{}{image}{}", &quad[..start], &quad[end..]);
        let loaded = load(&file("warn", "odd.gltf", odd.as_bytes()));
        assert!(
            loaded.warnings.iter().any(|w| w.contains(problem)),
            "{image}: {:?}",
            loaded.warnings
        );
    }
}

/// The same quad as OBJ + MTL + PNG gives the same picture as the glTF.
#[test]
fn a_textured_obj_matches_the_gltf() {
    let png = checker_png();
    let gltf = load(&file(
        "obj",
        "q.gltf",
        quad_gltf(&png, TEXTURED, "").as_bytes(),
    ))
    .mesh;
    file("obj", "checker.png", &png);
    file(
        "obj",
        "q.mtl",
        b"newmtl m\nKd 1 1 1\nmap_Kd -s 1 1 1 checker.png\n",
    );
    // OBJ's v runs up from the bottom: 1 − v of the glTF's.
    let obj = "mtllib q.mtl\nv -1 -1 0\nv 1 -1 0\nv 1 1 0\nv -1 1 0\n\
               vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl m\nf 1/1 2/2 3/3\nf 1/1 3/3 4/4\n";
    let loaded = load(&file("obj", "q.obj", obj.as_bytes()));
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    assert!(
        loaded.warnings[0].contains("map_Kd option -s is not read"),
        "{:?}",
        loaded.warnings
    );
    for yaw in [0.0, 30.0] {
        let camera = Camera {
            distance: 3.0,
            yaw,
            ..Camera::default()
        };
        let (mut a, mut b) = (Framebuffer::new(40, 40), Framebuffer::new(40, 40));
        Renderer::new().render(&gltf, &camera, &RenderOptions::default(), &mut a);
        Renderer::new().render(&loaded.mesh, &camera, &RenderOptions::default(), &mut b);
        assert_eq!(tty3d::to_ansi(&a), tty3d::to_ansi(&b));
    }
    // A texture that is not there: one warning, and the face keeps its Kd.
    file(
        "obj",
        "gone.mtl",
        b"newmtl m\nKd 1 0 0\nmap_Kd nowhere.png\n",
    );
    let loaded = load(&file(
        "obj",
        "gone.obj",
        obj.replace("q.mtl", "gone.mtl").as_bytes(),
    ));
    assert_eq!(loaded.warnings.len(), 1, "{:?}", loaded.warnings);
    assert!(
        loaded.warnings[0].contains("gone.mtl:3: cannot use texture"),
        "{:?}",
        loaded.warnings
    );
    assert_eq!(loaded.mesh.materials()[1].diffuse, Rgb::new(255, 0, 0));
}

fn textured_dir() -> Option<PathBuf> {
    let dir = shared_models()?.join("textured");
    if !dir.is_dir() {
        eprintln!("skipped: {} is not here", dir.display());
        return None;
    }
    Some(dir)
}

fn one_frame(mesh: &Mesh, yaw: f32) -> String {
    let mut mesh = mesh.clone();
    mesh.fit_to_unit_sphere();
    let camera = Camera {
        distance: Camera::framing_distance(1.0, Camera::DEFAULT_FOV, 80, 48),
        yaw,
        ..Camera::default()
    };
    let mut fb = Framebuffer::new(80, 48);
    Renderer::new().render(&mesh, &camera, &RenderOptions::default(), &mut fb);
    maybe_png(&fb, &format!("duck-{yaw}"));
    tty3d::to_ansi(&fb)
}

/// The Duck as embedded glTF, as GLB and as OBJ + MTL + PNG is one picture.
#[test]
fn the_duck_is_the_same_in_all_three_formats() {
    let Some(dir) = textured_dir() else {
        return;
    };
    let meshes: Vec<Mesh> = ["Duck.gltf", "Duck.glb", "duck.obj"]
        .iter()
        .map(|f| {
            let loaded = load(&dir.join(f));
            assert!(loaded.warnings.is_empty(), "{f}: {:?}", loaded.warnings);
            assert_eq!(loaded.mesh.triangle_count(), 4212, "{f}");
            loaded.mesh
        })
        .collect();
    for yaw in [35.0, 160.0, -90.0] {
        let frames: Vec<String> = meshes.iter().map(|m| one_frame(m, yaw)).collect();
        assert_eq!(frames[0], frames[1], "gltf and glb at yaw {yaw}");
        assert_eq!(frames[0], frames[2], "gltf and obj at yaw {yaw}");
        // The duck is yellow: most drawn pixels are far more red and green than blue.
        let fb_text = &frames[0];
        assert!(fb_text.contains("38;2;2"), "{fb_text}");
    }
    // Its texture is held once, with its mipmaps, within 4/3 of the image.
    let t = meshes[0]
        .materials()
        .iter()
        .find_map(|m| m.texture.as_ref())
        .unwrap();
    assert_eq!((t.texture.width(), t.texture.height()), (512, 512));
    assert!(t.texture.byte_size() * 3 <= 512 * 512 * 3 * 4);
}

/// Every arrow of OrientationTest points at the target of its colour: a transposed
/// rotation or a mixed-up matrix order turns an arrow away from its target.
#[test]
fn orientation_test_arrows_point_at_their_targets() {
    let Some(dir) = textured_dir() else {
        return;
    };
    let mesh = load(&dir.join("OrientationTest.gltf")).mesh;
    let mut checked = 0;
    for (m, material) in mesh.materials().iter().enumerate() {
        if !material.name.starts_with("Mat") {
            continue;
        }
        // This colour's faces in connected parts: the largest is the arrow.
        let faces: Vec<usize> = (0..mesh.face_count())
            .filter(|&i| mesh.face_material(i) as usize == m)
            .collect();
        let mut parent: Vec<usize> = (0..mesh.positions().len()).collect();
        fn root(parent: &mut [usize], mut v: usize) -> usize {
            while parent[v] != v {
                parent[v] = parent[parent[v]];
                v = parent[v];
            }
            v
        }
        for &i in &faces {
            let f = mesh.face(i);
            for w in f.windows(2) {
                let (a, b) = (
                    root(&mut parent, w[0] as usize),
                    root(&mut parent, w[1] as usize),
                );
                parent[a] = b;
            }
        }
        let mut parts: std::collections::BTreeMap<usize, Vec<Vec3>> = Default::default();
        for &i in &faces {
            for &v in mesh.face(i) {
                let r = root(&mut parent, v as usize);
                parts
                    .entry(r)
                    .or_default()
                    .push(mesh.positions()[v as usize]);
            }
        }
        let centre = |s: &[Vec3]| s.iter().copied().sum::<Vec3>() / s.len() as f32;
        let extent = |s: &[Vec3]| {
            let c = centre(s);
            s.iter().map(|v| v.distance(c)).fold(0.0f32, f32::max)
        };
        let mut parts: Vec<Vec<Vec3>> = parts.into_values().collect();
        parts.sort_by(|a, b| extent(b).total_cmp(&extent(a)));
        let arrow = &parts[0];
        let rest: Vec<Vec3> = parts[1..].concat();
        // The arrow's axis, its principal direction (power iteration on the covariance).
        let ac = centre(arrow);
        let mut axis = Vec3::ONE.normalize();
        for _ in 0..50 {
            let mut next = Vec3::ZERO;
            for &v in arrow {
                let d = v - ac;
                next += d * d.dot(axis);
            }
            axis = next.normalize();
        }
        let t = centre(&rest);
        let miss = (t - ac).reject_from(axis).length();
        assert!(
            miss < 0.6,
            "{}: the arrow misses its target by {miss}",
            material.name
        );
        checked += 1;
    }
    assert_eq!(checked, 6);
}

/// BoxTextured's U runs from 0 to 6: the REPEAT sampler must tile, not clamp.
#[test]
fn box_textured_repeats_and_vertex_colours_colour() {
    let Some(dir) = textured_dir() else {
        return;
    };
    let boxed = load(&dir.join("BoxTextured.gltf"));
    assert!(boxed.warnings.is_empty(), "{:?}", boxed.warnings);
    let t = boxed
        .mesh
        .materials()
        .iter()
        .find_map(|m| m.texture.as_ref())
        .unwrap();
    assert_eq!(t.wrap, [tty3d::Wrap::Repeat; 2]);
    assert!(boxed.mesh.texcoords().iter().any(|uv| uv.x > 1.5));
    let colours = load(&dir.join("BoxVertexColors.gltf")).mesh;
    let c = colours.vertex_colors();
    assert_eq!(c.len(), colours.positions().len());
    // Each vertex's colour is its position in the unit cube: (0,0,0) black, (1,1,1) white.
    for (p, c) in colours.positions().iter().zip(c) {
        let corner = p.to_array().map(|v| v > 0.0);
        let lit = [c.r, c.g, c.b].map(|v| v > 127);
        assert_eq!(corner, lit, "{p}: {c:?}");
    }
}

/// `KHR_texture_transform` moves the texture: an offset of −¼ in u puts the red texel
/// where the texel to its right was.
#[test]
fn a_texture_transform_moves_the_texture() {
    let material = r#"{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0,
        "extensions": {"KHR_texture_transform": {"offset": [-0.25, 0]}}}}}"#;
    let gltf = quad_gltf(
        &checker_png(),
        material,
        r#""extensionsUsed": ["KHR_texture_transform"],"#,
    );
    let mesh = load(&file("transform", "t.gltf", gltf.as_bytes())).mesh;
    let fb = face_on(&mesh, 64, 64, 3.0, &RenderOptions::default());
    let c = pixel_at(&fb, 3.0, -1.0 + 3.0 / 4.0, 1.0 - 1.0 / 4.0);
    assert!(c.r > 200 && c.g < 60 && c.b < 60, "{c:?}\n{fb}");
}

/// Materials that name the same image share one decoded texture.
#[test]
fn a_texture_is_decoded_once_for_every_material_that_uses_it() {
    file("shared", "checker.png", &checker_png());
    file(
        "shared",
        "m.mtl",
        b"newmtl a\nmap_Kd checker.png\nnewmtl b\nKd 1 0 0\nmap_Kd ./checker.png\n",
    );
    let obj = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n\
               usemtl a\nf 1/1 2/2 3/3\nusemtl b\nf 1/1 2/2 3/3\n";
    let loaded = load(&file("shared", "m.obj", obj.as_bytes()));
    let maps: Vec<_> = loaded
        .mesh
        .materials()
        .iter()
        .filter_map(|m| m.texture.as_ref())
        .collect();
    assert_eq!(maps.len(), 2);
    assert!(std::sync::Arc::ptr_eq(&maps[0].texture, &maps[1].texture));
}

/// `KHR_materials_unlit`: the texture's own colours, however the face is turned.
#[test]
fn an_unlit_material_keeps_its_colours_at_any_angle() {
    let material = r#"{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}},
        "extensions": {"KHR_materials_unlit": {}}}"#;
    let gltf = quad_gltf(
        &checker_png(),
        material,
        r#""extensionsUsed": ["KHR_materials_unlit"],"#,
    );
    let loaded = load(&file("unlit", "u.gltf", gltf.as_bytes()));
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    let lit = load(&file(
        "unlit",
        "l.gltf",
        quad_gltf(&checker_png(), TEXTURED, "").as_bytes(),
    ))
    .mesh;
    let camera = Camera {
        distance: 3.0,
        yaw: 60.0,
        ..Camera::default()
    };
    let brightest = |mesh: &Mesh| {
        let mut fb = Framebuffer::new(64, 64);
        Renderer::new().render(mesh, &camera, &RenderOptions::default(), &mut fb);
        (0..64)
            .flat_map(|y| (0..64).map(move |x| (x, y)))
            .filter_map(|(x, y)| fb.pixel(x, y))
            .map(|c| c.g)
            .max()
            .unwrap()
    };
    // Turned 60° away, a lit white texel is 0.3 + 0.7·½ = 65% of white; an unlit one is white.
    assert!(
        brightest(&loaded.mesh) >= 245,
        "{}",
        brightest(&loaded.mesh)
    );
    assert!(brightest(&lit) < 180, "{}", brightest(&lit));
}

/// Lit shading blends vertex colours across a face (glTF's COLOR_0 and OBJ's and PLY's
/// vertex colours alike); the one-frame headlight keeps one colour a face, their mean.
#[test]
fn vertex_colours_blend_across_a_lit_face() {
    let mut mesh = Mesh::from_faces(
        [
            Vec3::new(-1.0, -1.0, 0.0),
            Vec3::new(1.0, -1.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
        ],
        [[0, 1, 2]],
    )
    .unwrap();
    let colours = [
        Rgb::new(255, 0, 0),
        Rgb::new(0, 255, 0),
        Rgb::new(0, 0, 255),
    ];
    for (v, c) in colours.iter().enumerate() {
        mesh.set_vertex_color(v as u32, *c).unwrap();
    }
    let lit = RenderOptions::default().with_lighting(
        Lighting::default()
            .with_shading(Shading::Smooth)
            .with_specular(Some(0.0)),
    );
    let fb = face_on(&mesh, 64, 64, 3.0, &lit);
    // Near each corner, that corner's colour leads; face-on the headlight takes nothing.
    for (corner, (x, y)) in [(0, (-0.8, -0.85)), (1, (0.8, -0.85)), (2, (0.0, 0.8))] {
        let c = pixel_at(&fb, 3.0, x, y);
        let channels = [c.r, c.g, c.b];
        let lead = (0..3).max_by_key(|&k| channels[k]).unwrap();
        assert_eq!(lead, corner, "near corner {corner}: {c:?}");
        assert!(channels[corner] > 200, "near corner {corner}: {c:?}");
    }
    let flat = face_on(&mesh, 64, 64, 3.0, &RenderOptions::default());
    let one = pixel_at(&flat, 3.0, 0.0, -0.3);
    assert_eq!(one, mesh.face_color(0));
    assert_eq!(pixel_at(&flat, 3.0, -0.8, -0.85), one);
}
