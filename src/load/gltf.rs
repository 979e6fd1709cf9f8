//! glTF 2.0, as `.gltf` (JSON, with `data:` or external buffers and images) and `.glb`.
//!
//! The JSON is read and validated by the `gltf` crate; the GLB container, the buffers and
//! every accessor are read here, each bound checked before anything is allocated, so a
//! count of four billion in a 1 KB file is an error, not an allocation.
//!
//! Read: the default scene's nodes (each node's `matrix` or translation, rotation and
//! scale applied down the hierarchy), every primitive (triangles, strips and fans as
//! triangles; lines, loops and line strips as segments; points skipped with a warning),
//! `POSITION`, `NORMAL`, `TEXCOORD_n`, `COLOR_0`, indices of every type, and materials'
//! `baseColorFactor` and `baseColorTexture` (with its sampler's wrap modes and
//! `KHR_texture_transform`) and `KHR_materials_unlit`. Animations, skins and morph
//! targets are not read: models draw in their rest pose. Draco and meshopt compression
//! are refused; any other required extension is named in a warning.

use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

use glam::{Mat3, Mat4, Quat, Vec2, Vec3};
use gltf::json;

use super::{LoadError, Loaded};
use crate::framebuffer::Rgb;
use crate::mesh::{Material, Mesh};
use crate::shade::linear_to_srgb;
use crate::texture::{Texture, TextureMap, Wrap};

/// Extensions read here (`KHR_materials_unlit`, `KHR_texture_transform`, and
/// `KHR_mesh_quantization`: integer positions, normals and texture coordinates, which
/// every accessor is read as), and those that compress geometry, which are refused
/// rather than drawn wrong.
const READ: &[&str] = &[
    "KHR_materials_unlit",
    "KHR_texture_transform",
    "KHR_mesh_quantization",
];
const COMPRESSION: &[&str] = &[
    "KHR_draco_mesh_compression",
    "EXT_meshopt_compression",
    "KHR_meshopt_compression",
];

/// The most face corners a file may expand to, its nodes' instances included.
const MAX_CORNERS: usize = 1 << 28;
/// The most bytes an external buffer or image file may have (1 GiB).
const MAX_EXTERNAL: u64 = 1 << 30;

/// GLB chunk types.
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// Whether the first bytes are a GLB header.
pub(super) fn is_glb(head: &[u8]) -> bool {
    head.starts_with(b"glTF")
}

/// Reads a glTF or GLB file held in memory; `path` names it and locates external files.
pub(super) fn read_gltf(bytes: &[u8], path: &Path) -> Result<Loaded, LoadError> {
    let invalid = |message: String| LoadError::Invalid {
        path: path.to_path_buf(),
        message,
    };
    let glb = is_glb(bytes)
        || path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("glb"));
    let (json_bytes, bin) = if glb {
        split_glb(bytes).map_err(invalid)?
    } else {
        // A byte-order mark is not JSON, but some programs write one.
        (bytes.strip_prefix(b"\xef\xbb\xbf").unwrap_or(bytes), None)
    };
    let mut root: json::Root = json::deserialize::from_slice(json_bytes).map_err(|e| {
        let what = format!("expected glTF JSON: {}", e.to_string().replace('\n', " "));
        if glb {
            invalid(format!("GLB byte 20 (the JSON chunk): {what}"))
        } else {
            LoadError::Syntax {
                path: path.to_path_buf(),
                line: e.line().max(1),
                message: what,
            }
        }
    })?;
    let mut warnings = Vec::new();
    for ext in &root.extensions_required {
        if COMPRESSION.contains(&ext.as_str()) {
            return Err(invalid(format!(
                "compressed with {ext}, which is not read; export the model without mesh compression"
            )));
        }
        if !READ.contains(&ext.as_str()) {
            warnings.push(format!(
                "{}: requires the extension {ext}, which is not read; the picture may be wrong",
                path.display()
            ));
        }
    }
    // Those are warned about; the crate's validation would refuse them.
    root.extensions_required.clear();
    validate(&root).map_err(invalid)?;
    let document = gltf::Document::from_json_without_validation(root);
    let folder = path.parent().unwrap_or_else(|| Path::new(""));
    let buffers = document
        .buffers()
        .map(|b| buffer_data(&b, bin, folder))
        .collect::<Result<Vec<_>, _>>()
        .map_err(invalid)?;
    let mut reader = Reader {
        path,
        folder,
        buffers,
        mesh: Mesh::new(),
        warnings,
        materials: HashMap::new(),
        images: HashMap::new(),
        colours: Vec::new(),
        any_colour: false,
        corners: 0,
        warned_points: false,
        warned_sparse: false,
    };
    reader.scene(&document).map_err(invalid)?;
    if reader.any_colour {
        for (v, &c) in reader.colours.iter().enumerate() {
            reader
                .mesh
                .set_vertex_color(v as u32, c)
                .map_err(|e| invalid(e.to_string()))?;
        }
    }
    if reader.mesh.face_count() == 0 && reader.mesh.segments().is_empty() {
        return Err(invalid(
            "no faces: the default scene draws no triangles or lines".into(),
        ));
    }
    reader.mesh.shrink_to_fit();
    Ok(Loaded {
        mesh: reader.mesh,
        warnings: reader.warnings,
    })
}

/// The JSON chunk and the BIN chunk (if any) of a GLB; errors name the byte offset.
fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    if !is_glb(bytes) {
        return Err(format!(
            "GLB byte 0: expected the magic `glTF`, found `{}`",
            super::shown(&bytes[..bytes.len().min(4)])
        ));
    }
    let word = |at: usize| -> Option<u32> {
        bytes
            .get(at..at + 4)
            .map(|w| u32::from_le_bytes([w[0], w[1], w[2], w[3]]))
    };
    let (Some(version), Some(length)) = (word(4), word(8)) else {
        return Err(format!(
            "GLB byte 0: a 12-byte header was expected, the file has {} bytes",
            bytes.len()
        ));
    };
    if version != 2 {
        return Err(format!("GLB byte 4: version {version}, expected 2"));
    }
    if length as usize > bytes.len() || length < 12 {
        return Err(format!(
            "GLB byte 8: the header gives a length of {length} bytes, the file has {}",
            bytes.len()
        ));
    }
    let bytes = &bytes[..length as usize];
    let mut at = 12usize;
    let mut chunks = Vec::new();
    while at < bytes.len() {
        let (Some(len), Some(kind)) = (word(at), word(at + 4)) else {
            return Err(format!(
                "GLB byte {at}: a chunk header of 8 bytes was expected, {} remain",
                bytes.len() - at
            ));
        };
        let start = at + 8;
        let end = start
            .checked_add(len as usize)
            .filter(|&e| e <= bytes.len())
            .ok_or_else(|| {
                format!(
                    "GLB byte {at}: a chunk of {len} bytes runs past the end of the file ({} bytes)",
                    bytes.len()
                )
            })?;
        chunks.push((at, kind, &bytes[start..end]));
        at = end.next_multiple_of(4);
    }
    let Some(&(_, CHUNK_JSON, json)) = chunks.first() else {
        return Err("GLB byte 12: the first chunk must be the JSON chunk".into());
    };
    let bin = match chunks.get(1) {
        Some(&(_, CHUNK_BIN, bin)) => Some(bin),
        Some(&(at, kind, _)) => {
            return Err(format!(
                "GLB byte {at}: chunk type {kind:#010x}, expected BIN (0x004e4942)"
            ));
        }
        None => None,
    };
    Ok((json, bin))
}

/// The `gltf` crate's validation (indices in range, required fields, valid enums), its
/// first problem as one line.
fn validate(root: &json::Root) -> Result<(), String> {
    use json::validation::Validate;
    // The crate's check of POSITION indexes the accessors without a bound: checked first.
    for (m, mesh) in root.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            for (name, index) in &primitive.attributes {
                if index.value() >= root.accessors.len() {
                    let name = match name {
                        json::validation::Checked::Valid(s) => s.to_string(),
                        json::validation::Checked::Invalid => "an attribute".into(),
                    };
                    return Err(format!(
                        "not valid glTF: meshes[{m}].primitives[{p}].attributes[\"{name}\"]: accessor {} does not exist",
                        index.value()
                    ));
                }
            }
        }
    }
    let mut first = None;
    root.validate(root, json::Path::new, &mut |path, error| {
        let path = path().to_string();
        // POSITION's min and max are required, but many exporters leave them out, and
        // nothing here needs them.
        let bounds = path.ends_with(".min") || path.ends_with(".max");
        if first.is_none() && !bounds {
            first = Some(format!("{path}: {error}"));
        }
    });
    match first {
        Some(problem) => Err(format!("not valid glTF: {problem}")),
        None => Ok(()),
    }
}

/// The bytes of buffer `b`: the GLB's BIN chunk, a `data:` URI or a file beside the model.
fn buffer_data(b: &gltf::Buffer, bin: Option<&[u8]>, folder: &Path) -> Result<Vec<u8>, String> {
    let i = b.index();
    let data = match b.source() {
        gltf::buffer::Source::Bin => bin
            .ok_or_else(|| format!("buffer {i} has no uri and the file has no BIN chunk"))?
            .to_vec(),
        gltf::buffer::Source::Uri(uri) => {
            uri_data(uri, folder).map_err(|e| format!("buffer {i}: {e}"))?
        }
    };
    if data.len() < b.length() {
        return Err(format!(
            "buffer {i}: byteLength is {}, but its data has {} bytes",
            b.length(),
            data.len()
        ));
    }
    Ok(data)
}

/// The bytes a URI names: base64 `data:` or a file relative to `folder`.
fn uri_data(uri: &str, folder: &Path) -> Result<Vec<u8>, String> {
    use base64::Engine;
    if let Some(rest) = uri.strip_prefix("data:") {
        let (head, data) = rest.split_once(',').ok_or("a data: URI without a comma")?;
        if !head.ends_with(";base64") {
            return Err("a data: URI that is not base64".into());
        }
        return base64::engine::general_purpose::STANDARD
            .decode(data)
            .map_err(|e| format!("a data: URI that is not valid base64 ({e})"));
    }
    if let Some((scheme, _)) = uri.split_once("://") {
        return Err(format!(
            "{scheme}:// URIs are not fetched: {}",
            shorten(uri)
        ));
    }
    let file = folder.join(percent_decode(uri));
    let opened =
        std::fs::File::open(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))?;
    let mut bytes = Vec::new();
    std::io::Read::read_to_end(
        &mut std::io::Read::take(opened, MAX_EXTERNAL + 1),
        &mut bytes,
    )
    .map_err(|e| format!("cannot read {}: {e}", file.display()))?;
    if bytes.len() as u64 > MAX_EXTERNAL {
        return Err(format!("{} is larger than 1 GiB", file.display()));
    }
    Ok(bytes)
}

/// `%20` and friends in a relative URI, as the file name they stand for.
fn percent_decode(uri: &str) -> String {
    let b = uri.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| (c as char).to_digit(16);
        if b[i] == b'%'
            && i + 2 < b.len()
            && let (Some(h), Some(l)) = (hex(b[i + 1]), hex(b[i + 2]))
        {
            out.push((h * 16 + l) as u8);
            i += 3;
            continue;
        }
        out.push(b[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

fn shorten(s: &str) -> String {
    super::shown(s.as_bytes())
}

struct Reader<'a> {
    path: &'a Path,
    folder: &'a Path,
    buffers: Vec<Vec<u8>>,
    mesh: Mesh,
    warnings: Vec<String>,
    /// Our material for each glTF material (`None`: the default material).
    materials: HashMap<Option<usize>, u32>,
    /// Each image, decoded once (`None`: it could not be, and that was said).
    images: HashMap<usize, Option<Arc<Texture>>>,
    /// Each vertex's colour: `COLOR_0` × base colour, else the base colour.
    colours: Vec<Rgb>,
    any_colour: bool,
    corners: usize,
    warned_points: bool,
    warned_sparse: bool,
}

impl Reader<'_> {
    /// The default scene (else the first; else every node that is no node's child).
    fn scene(&mut self, document: &gltf::Document) -> Result<(), String> {
        let roots: Vec<gltf::Node> = match document
            .default_scene()
            .or_else(|| document.scenes().next())
        {
            Some(scene) => scene.nodes().collect(),
            None => {
                let mut child = vec![false; document.nodes().len()];
                for n in document.nodes() {
                    for c in n.children() {
                        child[c.index()] = true;
                    }
                }
                document.nodes().filter(|n| !child[n.index()]).collect()
            }
        };
        let mut visited = vec![false; document.nodes().len()];
        let mut stack: Vec<(gltf::Node, Mat4)> =
            roots.into_iter().map(|n| (n, Mat4::IDENTITY)).collect();
        stack.reverse();
        while let Some((node, parent)) = stack.pop() {
            // A node is drawn once: a hierarchy that is not a tree (a cycle, or a node
            // with two parents) would otherwise loop or multiply.
            if std::mem::replace(&mut visited[node.index()], true) {
                self.warnings.push(format!(
                    "{}: node {} appears more than once in the hierarchy; drawn once",
                    self.path.display(),
                    node.index()
                ));
                continue;
            }
            let world = parent * local_matrix(&node);
            if let Some(mesh) = node.mesh() {
                for primitive in mesh.primitives() {
                    self.primitive(document, &primitive, world).map_err(|e| {
                        format!("mesh {} primitive {}: {e}", mesh.index(), primitive.index())
                    })?;
                }
            }
            let children: Vec<gltf::Node> = node.children().collect();
            for c in children.into_iter().rev() {
                stack.push((c, world));
            }
        }
        Ok(())
    }

    fn primitive(
        &mut self,
        document: &gltf::Document,
        p: &gltf::Primitive,
        world: Mat4,
    ) -> Result<(), String> {
        use gltf::mesh::Mode;
        if p.mode() == Mode::Points {
            if !std::mem::replace(&mut self.warned_points, true) {
                self.warnings.push(format!(
                    "{}: point primitives are not drawn",
                    self.path.display()
                ));
            }
            return Ok(());
        }
        let Some(positions) = p.get(&gltf::Semantic::Positions) else {
            return Ok(()); // nothing to draw: allowed by the specification
        };
        if [Some(positions.clone()), p.indices()]
            .iter()
            .flatten()
            .any(|a| a.sparse().is_some())
        {
            if !std::mem::replace(&mut self.warned_sparse, true) {
                self.warnings.push(format!(
                    "{}: sparse accessors are not read; their primitives are skipped",
                    self.path.display()
                ));
            }
            return Ok(());
        }
        let pos = self.floats::<3>(&positions)?;
        let count = pos.len();
        let material = self.material(document, &p.material());
        let base = self.mesh.materials()[material as usize].diffuse;
        let info = p.material().pbr_metallic_roughness().base_color_texture();
        let set = info
            .as_ref()
            .map(|i| {
                i.texture_transform()
                    .and_then(|t| t.tex_coord())
                    .unwrap_or(i.tex_coord())
            })
            .unwrap_or(0);
        let uvs = match (
            self.mesh.materials()[material as usize].texture.is_some(),
            p.get(&gltf::Semantic::TexCoords(set)),
        ) {
            (true, Some(a)) => Some(self.floats::<2>(&a)?),
            _ => None,
        };
        let normals = match p.get(&gltf::Semantic::Normals) {
            Some(a) => Some(self.floats::<3>(&a)?),
            None => None,
        };
        let colours = match p.get(&gltf::Semantic::Colors(0)) {
            Some(a) if a.dimensions() == gltf::accessor::Dimensions::Vec4 => Some(
                self.floats::<4>(&a)?
                    .into_iter()
                    .map(|c| [c[0], c[1], c[2]])
                    .collect(),
            ),
            Some(a) => Some(self.floats::<3>(&a)?),
            None => None,
        };
        for (what, n) in [
            ("NORMAL", normals.as_ref().map(Vec::len)),
            ("TEXCOORD", uvs.as_ref().map(Vec::len)),
            ("COLOR_0", colours.as_ref().map(Vec::len)),
        ] {
            if n.is_some_and(|n| n != count) {
                return Err(format!(
                    "{what} has {} entries, POSITION {count}",
                    n.unwrap_or(0)
                ));
            }
        }
        let indices: Vec<u32> = match p.indices() {
            Some(a) => {
                let ix = self.indices(&a)?;
                if let Some(&bad) = ix.iter().find(|&&i| i as usize >= count) {
                    return Err(format!(
                        "index {bad} is out of range: POSITION has {count} entries"
                    ));
                }
                ix
            }
            None => (0..count as u32).collect(),
        };
        // Vertices: into the world by the node's matrix, normals by its inverse transpose.
        let first = self.mesh.positions().len() as u32;
        let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
        let transform = texture_transform(info.as_ref());
        for (k, &q) in pos.iter().enumerate() {
            let w = world.transform_point3(Vec3::from(q));
            self.mesh
                .add_vertex(w)
                .map_err(|_| format!("vertex {k} is not finite after the node transforms"))?;
            if let Some(n) = &normals {
                let n = normal_matrix * Vec3::from(n[k]);
                self.mesh
                    .add_normal(if n.is_finite() { n } else { Vec3::ZERO })
                    .map_err(|e| e.to_string())?;
            }
            if let Some(t) = &uvs {
                let uv = transform(Vec2::from(t[k]));
                self.mesh
                    .add_texcoord(uv)
                    .map_err(|e| format!("TEXCOORD {k}: {e}"))?;
            }
            let c = match &colours {
                Some(c) => {
                    self.any_colour = true;
                    let lin = [base.r, base.g, base.b].map(crate::shade::srgb_to_linear);
                    Rgb::new(
                        linear_to_srgb(c[k][0] * lin[0]),
                        linear_to_srgb(c[k][1] * lin[1]),
                        linear_to_srgb(c[k][2] * lin[2]),
                    )
                }
                None => base,
            };
            self.colours.push(c);
        }
        let normal_base =
            self.mesh.normals().len() as u32 - normals.as_ref().map_or(0, |_| count as u32);
        let uv_base = self.mesh.texcoords().len() as u32 - uvs.as_ref().map_or(0, |_| count as u32);
        let add = |r: &mut Self, tri: [u32; 3]| -> Result<(), String> {
            r.corners += 3;
            if r.corners > MAX_CORNERS {
                return Err(format!("more than {} triangles in all", MAX_CORNERS / 3));
            }
            let v = tri.map(|i| first + i);
            let n = tri.map(|i| normal_base + i);
            let t = tri.map(|i| uv_base + i);
            r.mesh
                .add_face_with_corners(
                    &v,
                    if normals.is_some() { &n } else { &[] },
                    if uvs.is_some() { &t } else { &[] },
                    material,
                )
                .map_err(|e| e.to_string())
        };
        let segment = |r: &mut Self, a: u32, b: u32| -> Result<(), String> {
            r.corners += 2;
            if r.corners > MAX_CORNERS {
                return Err(format!("more than {} segments in all", MAX_CORNERS / 2));
            }
            r.mesh
                .add_segment(first + a, first + b)
                .map_err(|e| e.to_string())
        };
        match p.mode() {
            Mode::Triangles => {
                for t in indices.chunks_exact(3) {
                    add(self, [t[0], t[1], t[2]])?;
                }
            }
            // Every other triangle of a strip turns the other way: its first two swap.
            Mode::TriangleStrip => {
                for (k, t) in indices.windows(3).enumerate() {
                    let tri = if k % 2 == 0 {
                        [t[0], t[1], t[2]]
                    } else {
                        [t[1], t[0], t[2]]
                    };
                    add(self, tri)?;
                }
            }
            Mode::TriangleFan => {
                for t in indices.windows(2).skip(1) {
                    add(self, [indices[0], t[0], t[1]])?;
                }
            }
            Mode::Lines => {
                for l in indices.chunks_exact(2) {
                    segment(self, l[0], l[1])?;
                }
            }
            Mode::LineStrip | Mode::LineLoop => {
                for l in indices.windows(2) {
                    segment(self, l[0], l[1])?;
                }
                if p.mode() == Mode::LineLoop && indices.len() > 2 {
                    segment(self, indices[indices.len() - 1], indices[0])?;
                }
            }
            Mode::Points => {}
        }
        Ok(())
    }

    /// Our material for a glTF one (made on first use).
    fn material(&mut self, document: &gltf::Document, m: &gltf::Material) -> u32 {
        if let Some(&id) = self.materials.get(&m.index()) {
            return id;
        }
        let pbr = m.pbr_metallic_roughness();
        let [r, g, b, _] = pbr.base_color_factor();
        let diffuse = Rgb::new(linear_to_srgb(r), linear_to_srgb(g), linear_to_srgb(b));
        let name = m.name().map(str::to_string).unwrap_or_else(|| {
            m.index()
                .map_or("default".into(), |i| format!("material {i}"))
        });
        let mut material = Material::new(name, diffuse).with_unlit(m.unlit());
        if let Some(info) = pbr.base_color_texture() {
            let texture = info.texture();
            let sampler = texture.sampler();
            let wrap = |w: gltf::texture::WrappingMode| match w {
                gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
                gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
                gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
            };
            if let Some(image) = self.image(document, &texture.source()) {
                material.texture = Some(
                    TextureMap::new(image)
                        .with_wrap([wrap(sampler.wrap_s()), wrap(sampler.wrap_t())]),
                );
            }
        }
        let id = self.mesh.add_material(material);
        self.materials.insert(m.index(), id);
        id
    }

    /// Image `image`, decoded on first use; `None` with one warning if it cannot be.
    fn image(&mut self, document: &gltf::Document, image: &gltf::Image) -> Option<Arc<Texture>> {
        if let Some(known) = self.images.get(&image.index()) {
            return known.clone();
        }
        // From the JSON: the crate's `Image::source` unwraps a missing `mimeType` or `uri`.
        let json = &document.as_json().images[image.index()];
        let bytes = match (&json.buffer_view, &json.uri) {
            (Some(view), _) => match document.views().nth(view.value()) {
                Some(view) => self.view_bytes(&view).map(<[u8]>::to_vec),
                None => Err(format!("bufferView {} does not exist", view.value())),
            },
            (None, Some(uri)) => uri_data(uri, self.folder),
            (None, None) => Err("neither a uri nor a bufferView".into()),
        };
        let decoded = bytes.and_then(|b| super::decode_image(&b));
        let texture = match decoded {
            Ok(t) => Some(Arc::new(t)),
            Err(problem) => {
                self.warnings.push(format!(
                    "{}: image {}: {problem}; its faces keep their colour",
                    self.path.display(),
                    image.index()
                ));
                None
            }
        };
        self.images.insert(image.index(), texture.clone());
        texture
    }

    /// The bytes of a buffer view, checked against its buffer.
    fn view_bytes(&self, view: &gltf::buffer::View) -> Result<&[u8], String> {
        let data = &self.buffers[view.buffer().index()];
        view.offset()
            .checked_add(view.length())
            .and_then(|end| data.get(view.offset()..end))
            .ok_or_else(|| {
                format!(
                    "bufferView {} (bytes {} to {}) runs past its buffer of {} bytes",
                    view.index(),
                    view.offset(),
                    view.offset().saturating_add(view.length()),
                    data.len()
                )
            })
    }

    /// The elements of an accessor, each its components as floats (normalized integers
    /// mapped to 0..1 or −1..1), after checking that they lie within their buffer view.
    fn floats<const N: usize>(&self, a: &gltf::Accessor) -> Result<Vec<[f32; N]>, String> {
        let (bytes, stride, size) = self.elements(a)?;
        let normalized = a.normalized();
        let ty = a.data_type();
        let have = a.dimensions().multiplicity();
        if have < N {
            return Err(format!(
                "accessor {} has {have} components, expected {N}",
                a.index()
            ));
        }
        let one = ty.size();
        let mut out = Vec::with_capacity(a.count());
        for k in 0..a.count() {
            let e = &bytes[k * stride..k * stride + size];
            let mut v = [0.0f32; N];
            for (c, slot) in v.iter_mut().enumerate() {
                *slot = component(&e[c * one..c * one + one], ty, normalized);
            }
            out.push(v);
        }
        Ok(out)
    }

    /// The indices of an index accessor (unsigned bytes, shorts or ints).
    fn indices(&self, a: &gltf::Accessor) -> Result<Vec<u32>, String> {
        use gltf::accessor::DataType;
        let (bytes, stride, _) = self.elements(a)?;
        let read = |e: &[u8]| -> u32 {
            match a.data_type() {
                DataType::U8 => e[0] as u32,
                DataType::U16 => u16::from_le_bytes([e[0], e[1]]) as u32,
                _ => u32::from_le_bytes([e[0], e[1], e[2], e[3]]),
            }
        };
        if !matches!(a.data_type(), DataType::U8 | DataType::U16 | DataType::U32)
            || a.dimensions() != gltf::accessor::Dimensions::Scalar
        {
            return Err(format!(
                "accessor {} holds indices as {:?} {:?}, expected unsigned integer scalars",
                a.index(),
                a.data_type(),
                a.dimensions()
            ));
        }
        Ok((0..a.count()).map(|k| read(&bytes[k * stride..])).collect())
    }

    /// An accessor's bytes from its first element on, its stride and its element size,
    /// after checking that `count` elements fit in its buffer view.
    fn elements<'b>(&'b self, a: &gltf::Accessor) -> Result<(&'b [u8], usize, usize), String> {
        let i = a.index();
        let view = a.view().ok_or_else(|| {
            format!("accessor {i} has no bufferView (and sparse ones are not read)")
        })?;
        let data = self.view_bytes(&view)?;
        let size = a.size();
        let stride = view.stride().unwrap_or(size).max(size);
        let count = a.count();
        // The last element ends at offset + (count − 1)·stride + size.
        let need = (count as u64)
            .checked_sub(1)
            .map_or(Some(0), |n| {
                n.checked_mul(stride as u64)?.checked_add(size as u64)
            })
            .and_then(|n| n.checked_add(a.offset() as u64));
        match need {
            Some(n) if n <= data.len() as u64 => Ok((&data[a.offset()..], stride, size)),
            _ => Err(format!(
                "accessor {i}: {count} elements of {size} bytes (stride {stride}) from byte {} run past its bufferView of {} bytes",
                a.offset(),
                data.len()
            )),
        }
    }
}

/// One component, little-endian, as a float; normalized integers to 0..1 (unsigned) or
/// −1..1 (signed), as the specification says.
fn component(b: &[u8], ty: gltf::accessor::DataType, normalized: bool) -> f32 {
    use gltf::accessor::DataType;
    match ty {
        DataType::F32 => f32::from_le_bytes([b[0], b[1], b[2], b[3]]),
        DataType::U8 => {
            let v = b[0] as f32;
            if normalized { v / 255.0 } else { v }
        }
        DataType::I8 => {
            let v = b[0] as i8 as f32;
            if normalized { (v / 127.0).max(-1.0) } else { v }
        }
        DataType::U16 => {
            let v = u16::from_le_bytes([b[0], b[1]]) as f32;
            if normalized { v / 65535.0 } else { v }
        }
        DataType::I16 => {
            let v = i16::from_le_bytes([b[0], b[1]]) as f32;
            if normalized {
                (v / 32767.0).max(-1.0)
            } else {
                v
            }
        }
        DataType::U32 => u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as f32,
    }
}

/// A node's own transform: its `matrix` (column-major), or T·R·S.
fn local_matrix(node: &gltf::Node) -> Mat4 {
    match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => Mat4::from_cols_array_2d(&matrix),
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => {
            let q = Quat::from_array(rotation);
            let q = if q.length_squared() > 0.0 && q.is_finite() {
                q.normalize()
            } else {
                Quat::IDENTITY
            };
            Mat4::from_scale_rotation_translation(Vec3::from(scale), q, Vec3::from(translation))
        }
    }
}

/// `KHR_texture_transform` as a function of the coordinates: uv′ = T·R·S·uv, with
/// R = [cos r, sin r; −sin r, cos r] as the extension defines it.
fn texture_transform(info: Option<&gltf::texture::Info>) -> impl Fn(Vec2) -> Vec2 + use<> {
    let t = info.and_then(|i| i.texture_transform());
    let (offset, rotation, scale) = t.map_or(([0.0; 2], 0.0, [1.0; 2]), |t| {
        (t.offset(), t.rotation(), t.scale())
    });
    let (sin, cos) = crate::fmath::sin_cos_deg(rotation as f64 * (180.0 / std::f64::consts::PI));
    let (sin, cos) = (sin as f32, cos as f32);
    move |uv: Vec2| {
        let s = Vec2::new(uv.x * scale[0], uv.y * scale[1]);
        Vec2::new(
            cos * s.x + sin * s.y + offset[0],
            -sin * s.x + cos * s.y + offset[1],
        )
    }
}
