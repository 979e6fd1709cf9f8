//! The whole pipeline for one frame, top to bottom. Each stage lives in its own module;
//! this one runs them in order:
//!
//! mesh (world) → camera space (`camera`) → near clip (`clip`) → projection →
//! guard-band clip → fixed point → polygon spans and lines with their depth (`raster`)
//! → colour, flat or per pixel (`shade`) → framebuffer; with anti-aliasing, at aa × the
//! size and resolved down.

use glam::{Mat4, Vec2, Vec3};

use crate::camera::{Camera, Projection, View};
use crate::clip::{
    Rect, clip_polygon_near, clip_polygon_rect, clip_segment_near, clip_segment_rect, guard_band,
};
use crate::framebuffer::{Framebuffer, Rgb};
use crate::memory::resize_filled_in;
use crate::mesh::Mesh;
use crate::pool::Pool;
use crate::raster::{DepthPlane, Fixed, PolygonFiller, SMALL_TRIANGLE, SmallCover, line_pixels};
use crate::shade::{
    FaceShading, FlatShader, LightSetup, Lighting, LitShader, SpanShader, UvPlane, face_colour,
    flat_color, needs_pixels, newell_normal,
};

/// How faces are drawn.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Mode {
    /// Filled polygons with hidden surfaces removed, shaded as [`crate::Shading`] says.
    #[default]
    Solid,
    /// The edges of every face, depth-tested against each other.
    Wireframe,
}

/// What to draw, beyond where the camera is.
///
/// It will grow, so it is built from [`RenderOptions::default`] and the `with_` methods,
/// or changed field by field:
///
/// ```
/// use tty3d::{Lighting, Mode, RenderOptions, Shading};
///
/// let mut options = RenderOptions::default()
///     .with_mode(Mode::Wireframe)
///     .with_lighting(Lighting::default().with_shading(Shading::Smooth));
/// options.mode = Mode::Solid;
/// assert_eq!(options.lighting.shading, Shading::Smooth);
/// ```
///
/// A struct literal is refused outside the crate, so a new field breaks no one:
///
/// ```compile_fail
/// let options = tty3d::RenderOptions { mode: tty3d::Mode::Solid, ..Default::default() };
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[non_exhaustive]
pub struct RenderOptions {
    /// Solid or wireframe.
    pub mode: Mode,
    /// Height over width of one pixel on screen (1 for half blocks on a 1:2 font; 2 for
    /// quadrants). The horizontal focal length is scaled by it, so a sphere stays round.
    pub pixel_aspect: PixelAspect,
    /// Shading, light, specular highlights and depth cue.
    pub lighting: Lighting,
    /// Supersampling: each pixel is the average of aa × aa samples (1: none, exact).
    pub antialias: Antialias,
    /// A colour painted behind the model, and blended into its anti-aliased edges;
    /// `None` leaves the terminal's own background (edges keep hard coverage).
    pub background: Option<Rgb>,
    /// Whether materials' textures are drawn, or their diffuse colours only.
    pub textures: Textures,
    /// Whether faces turned away on closed parts are skipped (the picture is the same).
    pub culling: Culling,
    /// How many threads a frame of a big scene may use (the picture is the same).
    pub threads: Threads,
}

/// How many threads a frame may use: 1 (the default) draws on the calling thread alone.
///
/// Scenes of at least [`PARALLEL_FACES`] faces are then drawn by that many threads, each
/// a share of the faces; smaller ones on the calling thread, where starting threads would
/// not pay. Each thread past the first draws into a frame of its own (8 bytes a pixel),
/// so a huge image is drawn by fewer (those frames are held to 256 MiB in all). The
/// frame is the same, byte for byte, whatever the number.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Threads(u32);

impl Default for Threads {
    fn default() -> Self {
        Threads(1)
    }
}

impl Threads {
    /// The most threads a frame may be split into.
    pub const MAX: u32 = 256;

    /// Up to `n` threads; `None` unless 1 ≤ n ≤ [`Threads::MAX`].
    pub fn new(n: u32) -> Option<Threads> {
        (1..=Self::MAX).contains(&n).then_some(Threads(n))
    }

    /// As many threads as the machine runs at once (1 when it cannot be told).
    pub fn available() -> Threads {
        let n = std::thread::available_parallelism().map_or(1, |n| n.get());
        Threads(n.clamp(1, Self::MAX as usize) as u32)
    }

    /// The number of threads.
    pub fn get(self) -> u32 {
        self.0
    }
}

/// Whether faces turned away from the eye are skipped.
///
/// Either way the picture is the same, pixel for pixel: only faces that cannot be seen
/// are skipped. Finding the closed parts of a mesh is done once per mesh (O(E log E) for
/// E edges) and kept with it, so it pays when a mesh is drawn many times (the viewer, a
/// recording, a test drawing many views) and not for a single frame of a big mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Culling {
    /// On each part of a mesh that is closed and consistently wound (every edge shared by
    /// two faces, once in each direction) and wholly in front of the eye, the faces whose
    /// screen winding is the back one are skipped, except those beside a front face.
    /// Open or inconsistent parts (a teapot's lid, a scan with holes) draw every face,
    /// and so does a mesh of more than 8 faces a pixel, where most faces cover no pixel
    /// centre and culling would cost more than it saves.
    #[default]
    Closed,
    /// Every face is drawn.
    Off,
}

/// Whether textured materials show their textures.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Textures {
    /// Sampled through the faces' texture coordinates, mipmapped and filtered.
    #[default]
    On,
    /// Ignored: every face takes its material's (or its vertices') colour.
    Off,
}

impl RenderOptions {
    /// These options drawing faces as `mode` says.
    pub fn with_mode(mut self, mode: Mode) -> Self {
        self.mode = mode;
        self
    }

    /// These options for pixels of shape `pixel_aspect` (height over width).
    pub fn with_pixel_aspect(mut self, pixel_aspect: PixelAspect) -> Self {
        self.pixel_aspect = pixel_aspect;
        self
    }

    /// These options lit as `lighting` says.
    pub fn with_lighting(mut self, lighting: Lighting) -> Self {
        self.lighting = lighting;
        self
    }

    /// These options with `antialias` × `antialias` samples a pixel.
    pub fn with_antialias(mut self, antialias: Antialias) -> Self {
        self.antialias = antialias;
        self
    }

    /// These options painting `background` behind the model (`None`: the terminal's own).
    pub fn with_background(mut self, background: Option<Rgb>) -> Self {
        self.background = background;
        self
    }

    /// These options with textures on or off.
    pub fn with_textures(mut self, textures: Textures) -> Self {
        self.textures = textures;
        self
    }

    /// These options using up to `threads` threads for a frame of a big scene.
    pub fn with_threads(mut self, threads: Threads) -> Self {
        self.threads = threads;
        self
    }

    /// These options culling as `culling` says.
    pub fn with_culling(mut self, culling: Culling) -> Self {
        self.culling = culling;
        self
    }
}

/// Samples per pixel along each axis: 1 (off), 2 or 4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Antialias(u32);

impl Default for Antialias {
    fn default() -> Self {
        Antialias(1)
    }
}

impl Antialias {
    /// `n` × `n` samples per pixel; `None` unless n is 1, 2 or 4.
    pub fn new(n: u32) -> Option<Antialias> {
        matches!(n, 1 | 2 | 4).then_some(Antialias(n))
    }

    /// Samples along each axis.
    pub fn get(self) -> u32 {
        self.0
    }
}

/// A pixel's height over its width on screen; 1 when pixels are square.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelAspect(pub f32);

impl Default for PixelAspect {
    fn default() -> Self {
        PixelAspect(1.0)
    }
}

/// Renders meshes into framebuffers; keeps its working buffers between frames, so that
/// a frame allocates nothing once the buffers have grown to the model's size.
#[derive(Clone, Debug, Default)]
pub struct Renderer {
    /// The vertices of the mesh being drawn, as every thread sees them.
    vertices: Vertices,
    /// The working buffers of each thread.
    scratch: Vec<Scratch>,
    /// The image rendered at a higher resolution when anti-aliasing.
    supersampled: Framebuffer,
    /// The frames of the threads beyond the first, merged into the frame when drawn.
    private: Vec<Framebuffer>,
    /// Faces skipped as turned away in the last frame.
    culled: usize,
    /// The threads past the first that draw a frame split across them, kept between frames.
    pool: Pool,
    /// Where each thread's share of the faces starts, and the last share ends.
    bounds: Vec<usize>,
    /// Whether a frame has been drawn: its buffers' pages have then been touched.
    warm: bool,
    /// The box test as a test asks for it, whatever the mesh's faces a pixel.
    #[cfg(test)]
    box_test: Option<BoxTest>,
    /// Whether a test asks for every face to go the general way ([`Pass::fill_face`]).
    #[cfg(test)]
    general_faces: bool,
}

/// A vertex's [`Fixed`] point in 32 bits, as the renderer keeps it.
type Snapped = [i32; 2];

/// The [`Fixed`] point of a [`Snapped`] one.
#[inline]
fn unsnap([x, y]: Snapped) -> Fixed {
    Fixed {
        x: x as i64,
        y: y as i64,
    }
}

/// The vertices of the mesh being drawn, transformed once a frame and read by every thread.
#[derive(Clone, Debug, Default)]
struct Vertices {
    /// Each vertex in camera space; empty for a dense mesh (see [`Vertices::transform`])
    /// and in a renderer's first frame of a detailed one, whose faces that cover a pixel
    /// take their corners' from the positions again.
    camera_space: Vec<Vec3>,
    /// Each vertex in fixed-point pixels where it is simple, [`NOT_SIMPLE`] for the
    /// others: a vertex is simple when it is in front of the near plane and inside the
    /// guard band, so usable without clipping. In 32 bits, as the guard band keeps them
    /// (half the memory of a [`Fixed`]). The box test takes their first pixel centres
    /// from these as it goes, rather than from a table of its own: one array read a
    /// corner, and fewer pages for a big model's one frame.
    fixed: Vec<Snapped>,
    /// Per part of the mesh: ±1 when its faces turned away are skipped this frame (its
    /// winding, outward or inward, as placed), 0 when all are drawn; empty when nothing
    /// is culled.
    facing: Vec<i8>,
    /// Per vertex: whether a face of it is not clearly turned away (see [`turned_away`]).
    near_front: Vec<bool>,
    /// A face's fixed-point corners while culling is prepared.
    poly_fixed: Vec<Fixed>,
    /// Per run of [`FACE_BLOCK`] faces, how many are not turned away (so drawn, not
    /// skipped): the weights by which the faces are shared among threads. Empty when
    /// nothing is culled.
    drawn: Vec<u32>,
}

/// Faces per weight in [`Vertices::drawn`].
const FACE_BLOCK: usize = 256;
/// What a face that is drawn costs, next to one skipped as turned away, when the faces
/// are shared among threads. (The 100,000-triangle sphere at 200x60 with two threads, by
/// weight: 1, as many faces a share, 1.50-1.63 ms a frame; 2, 1.37-1.45; 3, 1.43-1.55;
/// 4, 1.43-1.51; 8, 1.59-1.66.)
const DRAWN_COST: u64 = 2;

/// The working buffers of one thread: what one face needs on its way to pixels. Aligned
/// to two cache lines, so that threads writing their own never share a line.
#[derive(Clone, Debug, Default)]
#[repr(align(128))]
struct Scratch {
    poly: Vec<Vec3>,
    clipped: Vec<Vec3>,
    screen: Vec<Vec2>,
    screen_scratch: Vec<Vec2>,
    screen_clipped: Vec<Vec2>,
    poly_fixed: Vec<Fixed>,
    /// The corner normals of the face being drawn, in camera space (smooth shading).
    corner_normals: Vec<Vec3>,
    /// The corner texture coordinates of the face being drawn (textured).
    corner_uvs: Vec<Vec2>,
    /// The vertex colours of the face being drawn, in linear light (lit).
    corner_colours: Vec<[f32; 3]>,
    /// The covered spans (row, first, end) of the face being drawn.
    spans: Vec<(u32, u32, u32)>,
    filler: PolygonFiller,
    /// Faces skipped as turned away by this thread.
    culled: usize,
    /// Its marks of the vertices of faces not turned away (see [`Vertices::near_front`]).
    near_front: Vec<bool>,
    /// Its counts of faces not turned away (see [`Vertices::drawn`]).
    drawn: Vec<u32>,
}

/// Everything a thread needs to draw one mesh of the frame: shared, read-only.
struct Pass<'a> {
    mesh: &'a Mesh,
    placed: &'a Placement,
    view: &'a View,
    proj: &'a Projection,
    light: &'a LightSetup,
    vertices: &'a Vertices,
    mode: Mode,
    /// Whether the mesh has a material that is textured or unlit, so that its faces must
    /// be asked whether they need the per-pixel shader.
    pixel_materials: bool,
    /// The image's size in pixels.
    size: (u32, u32),
    /// How a mesh of triangles meets the box test.
    box_test: BoxTest,
    /// Whether this frame culls nothing and draws every face flat, so that a triangle may
    /// take [`Pass::fill_flat_triangle`].
    lean: bool,
    /// The colour of every face of the mesh, when it is one (see [`Mesh::one_face_color`]).
    one_colour: Option<Rgb>,
}

/// Where a mesh of triangles has its faces' box test (does the box of the corners hold a
/// pixel centre?): in the face filler, or for runs of faces ahead of it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum BoxTest {
    /// In [`Pass::fill_face`], face by face.
    InFiller,
    /// For a run of faces at once, with no branch, and only those that pass go on to
    /// the filler: for a mesh of many faces a pixel, most of which fail it in an order
    /// the branch predictor cannot follow (a scan's), and each missed guess would
    /// discard the corners read ahead for the faces after it.
    Ahead,
}

/// From this many faces a pixel, a mesh of triangles has its box test ahead of the
/// filler ([`BoxTest::Ahead`]). Below, most faces pass it, and testing them twice costs
/// more than it saves (the teapot at 160x48, 0.4 faces a pixel: 4% slower).
const BOX_TEST_AHEAD_FACES_PER_PIXEL: u64 = 2;

/// The [`Vertices::fixed`] point of a vertex that needs clipping. No simple vertex is
/// there: the guard band keeps them at most 16,384 pixels (2²² fixed-point units) left
/// of and above the image, and this is −2³¹ units.
const NOT_SIMPLE: Snapped = [i32::MIN, i32::MIN];

/// Above this many faces a pixel, a mesh is drawn without culling, which would not pay.
const CULL_FACES_PER_PIXEL: u64 = 8;

/// The most bytes the frames of the threads past the first may take together (8 a pixel
/// each): a huge image is drawn by fewer threads rather than by many copies of it.
const PRIVATE_FRAME_BYTES: u64 = 256 << 20;

/// The fewest faces a frame must have to be drawn by several threads:
/// below it, starting the threads costs more than they save (see the README's figures).
pub const PARALLEL_FACES: usize = 4_096;

impl Renderer {
    /// A renderer with empty working buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// The bytes of the pixel buffers a frame of `width` × `height` pixels takes: the
    /// framebuffer's colour and depth (8 bytes a pixel), and with anti-aliasing the
    /// supersampled one as well (8 bytes a sample, aa² samples a pixel). For checking a
    /// size before allocating it.
    pub fn buffer_bytes(width: u32, height: u32, antialias: Antialias) -> u64 {
        let pixels = width as u64 * height as u64;
        let k = antialias.get() as u64;
        let samples = if k > 1 { pixels * k * k } else { 0 };
        8 * (pixels + samples)
    }

    /// How many faces the last frame skipped as turned away ([`Culling::Closed`]); they
    /// would have been hidden.
    pub fn culled_faces(&self) -> usize {
        self.culled
    }

    /// Clears `fb` and draws `mesh` as seen by `camera` into it, at `fb`'s size.
    pub fn render(
        &mut self,
        mesh: &Mesh,
        camera: &Camera,
        options: &RenderOptions,
        fb: &mut Framebuffer,
    ) {
        self.render_scene(&[(mesh, Mat4::IDENTITY)], camera, options, fb);
    }

    /// Clears `fb` and draws every mesh of `scene`, each placed in the world by its
    /// transform (model → world), into one frame: the nearest surface wins across them
    /// as within one, and the depth cue spans them all.
    ///
    /// With [`RenderOptions::threads`] above 1 and a scene of at least [`PARALLEL_FACES`]
    /// faces, the vertices are transformed in parallel, and each thread draws a share of
    /// each mesh's faces into a frame of its own; those frames are merged pixel by pixel
    /// by the same depth test. The test keeps the nearest sample and settles a tie by the
    /// larger colour, whatever the order (it is a maximum), so the frame is the same,
    /// byte for byte, with any number of threads.
    pub fn render_scene(
        &mut self,
        scene: &[(&Mesh, Mat4)],
        camera: &Camera,
        options: &RenderOptions,
        fb: &mut Framebuffer,
    ) {
        let k = options.antialias.get();
        if k > 1 {
            return self.render_supersampled(scene, camera, options, fb, k);
        }
        fb.clear();
        self.culled = 0;
        if fb.width() == 0 || fb.height() == 0 {
            return;
        }
        let view = camera.view();
        let proj =
            Projection::new(camera, fb.width(), fb.height()).with_aspect(options.pixel_aspect.0);
        let depth_range = if options.lighting.fog > 0.0 {
            depth_range(scene, &view)
        } else {
            (0.0, 0.0)
        };
        let mut light = LightSetup::new(&options.lighting, &view, depth_range, options.background);
        light.textures = options.textures == Textures::On;
        let scene_faces: usize = scene.iter().map(|(m, _)| m.face_count()).sum();
        let threads = thread_count(options.threads, scene_faces, fb.width(), fb.height());
        for &(mesh, transform) in scene {
            let placed = Placement::of(transform);
            // With many faces a pixel, most cover no pixel centre and are skipped before
            // culling would look at them: then its pass over the faces costs more than it
            // saves (the 1M-triangle sphere at 200x60: 17.7 → 24.9 ms). Nor is camera
            // space kept for every vertex (see `Vertices::transform`).
            let dense = mesh.face_count() as u64
                > CULL_FACES_PER_PIXEL * fb.width() as u64 * fb.height() as u64;
            // A renderer's first frame of a mesh with more faces than pixels keeps no
            // camera space either: the pages it would write for the first time cost
            // more (1.4 µs each here) than making the corners of the few faces that
            // cover a pixel again (the bunny's one frame at 160x48: 0.1 ms less). From
            // the second frame (the viewer's) those pages are there and it is kept.
            let first_detailed =
                !self.warm && mesh.face_count() as u64 > fb.width() as u64 * fb.height() as u64;
            let pool = &mut self.pool;
            // (Edges are drawn for every face: their corners are kept.)
            let solid_dense = (dense || first_detailed) && options.mode == Mode::Solid;
            self.vertices
                .transform(mesh, &placed, &view, &proj, threads, solid_dense, pool);
            if self.scratch.len() < threads {
                self.scratch.resize_with(threads, Scratch::default);
            }
            if options.mode == Mode::Solid {
                let culling = if dense { Culling::Off } else { options.culling };
                let scratch = &mut self.scratch;
                let pool = &mut self.pool;
                self.vertices
                    .prepare_culling(mesh, &placed, culling, threads, scratch, pool);
            }
            let pixel_materials = mesh
                .materials()
                .iter()
                .any(|m| m.unlit || (light.textures && m.texture.is_some()));
            let lean = self.vertices.facing.is_empty() && light.classic && !pixel_materials;
            #[cfg(test)]
            let lean = lean && !self.general_faces;
            let pass = Pass {
                mesh,
                placed: &placed,
                view: &view,
                proj: &proj,
                light: &light,
                vertices: &self.vertices,
                mode: options.mode,
                pixel_materials,
                size: (fb.width(), fb.height()),
                box_test: self.box_test_for(mesh, fb),
                lean,
                one_colour: mesh.one_face_color(),
            };
            let (faces, segments) = (mesh.face_count(), mesh.segments().len());
            if threads <= 1 {
                pass.draw(&mut self.scratch[0], fb, 0..faces, 0..segments);
                continue;
            }
            // Each thread draws its share of the faces into a frame of its own; the frames
            // are then merged pixel by pixel with the same depth test.
            self.private.resize_with(threads - 1, Framebuffer::default);
            let size = (fb.width(), fb.height());
            let share = |k: usize, n: usize| k * n / threads..(k + 1) * n / threads;
            self.vertices.shares(faces, threads, &mut self.bounds);
            let bounds = &self.bounds;
            let faces_of = |k: usize| bounds[k]..bounds[k + 1];
            self.pool.scope(threads - 1, |s| {
                let mut scratch = self.scratch.iter_mut();
                let own = scratch.next();
                for (k, (private, scratch)) in self.private.iter_mut().zip(scratch).enumerate() {
                    let pass = &pass;
                    s.spawn(move || {
                        // Sized and cleared by the thread that draws it, not one after
                        // another first (a resize to the same size only clears).
                        private.resize(size.0, size.1);
                        pass.draw(scratch, private, faces_of(k + 1), share(k + 1, segments))
                    });
                }
                if let Some(scratch) = own {
                    pass.draw(scratch, fb, faces_of(0), share(0, segments));
                }
            });
            for private in &self.private {
                fb.merge(private);
            }
        }
        self.culled = self
            .scratch
            .iter_mut()
            .map(|s| std::mem::take(&mut s.culled))
            .sum();
        self.warm = true;
        if let Some(bg) = options.background {
            fb.fill_background(bg);
        }
    }

    /// Where `mesh`'s faces have their box test in a frame of `fb`'s size (see
    /// [`BOX_TEST_AHEAD_FACES_PER_PIXEL`]).
    fn box_test_for(&self, mesh: &Mesh, fb: &Framebuffer) -> BoxTest {
        #[cfg(test)]
        if let Some(asked) = self.box_test {
            return asked;
        }
        let pixels = fb.width() as u64 * fb.height() as u64;
        if mesh.face_count() as u64 >= BOX_TEST_AHEAD_FACES_PER_PIXEL * pixels {
            BoxTest::Ahead
        } else {
            BoxTest::InFiller
        }
    }

    /// Renders at aa × the resolution, then resolves each aa × aa block to one pixel
    /// ([`Framebuffer::resolve`]): drawn when most of its samples are (any, for wireframe
    /// lines) unless a background colour blends every edge.
    fn render_supersampled(
        &mut self,
        scene: &[(&Mesh, Mat4)],
        camera: &Camera,
        options: &RenderOptions,
        fb: &mut Framebuffer,
        k: u32,
    ) {
        let mut hi = std::mem::take(&mut self.supersampled);
        let (w, h) = (fb.width() * k, fb.height() * k);
        if hi.width() != w || hi.height() != h {
            hi.resize(w, h);
        }
        let inner = RenderOptions {
            antialias: Antialias(1),
            background: None,
            ..*options
        };
        self.render_scene(scene, camera, &inner, &mut hi);
        // Wireframe lines are thin: a pixel any of whose samples they touch is drawn.
        let need = if options.mode == Mode::Wireframe {
            1
        } else {
            (k * k).div_ceil(2)
        };
        fb.resolve(&hi, k, need, options.background);
        self.supersampled = hi;
    }
}

impl Vertices {
    /// Fixed-point pixels for every vertex that needs no clipping, and camera space for
    /// every vertex unless `dense`; in `threads` runs of vertices at once when more than
    /// one. A dense mesh (many faces a pixel) has few faces that cover a pixel, so their
    /// corners are taken to camera space again rather than kept for all: the pages of a
    /// big model's one frame that are not written (igea, 134,345 vertices: 1.6 MB).
    #[allow(clippy::too_many_arguments)]
    fn transform(
        &mut self,
        mesh: &Mesh,
        placed: &Placement,
        view: &View,
        proj: &Projection,
        threads: usize,
        dense: bool,
        pool: &mut Pool,
    ) {
        let n = mesh.positions().len();
        // (Their room filled in at once as they first grow: a one-frame run's are new.)
        if dense {
            self.camera_space.clear();
        } else {
            resize_filled_in(&mut self.camera_space, n, Vec3::ZERO);
        }
        resize_filled_in(&mut self.fixed, n, NOT_SIMPLE);
        // `camera` is empty, or as long as `positions`.
        let one = |positions: &[Vec3], camera: &mut [Vec3], fixed: &mut [Snapped]| {
            let near = view.near();
            let guard = guard_band(proj);
            let mut run = [Vec3::ZERO; 256];
            // A run at a time: the first loop (camera space, which the compiler does four
            // vertices at a time) and then the second, which reads what the first wrote
            // while it is in the cache.
            for (k, (positions, fixed)) in
                positions.chunks(256).zip(fixed.chunks_mut(256)).enumerate()
            {
                let camera = match camera.get_mut(256 * k..256 * k + positions.len()) {
                    Some(kept) => kept,
                    None => &mut run[..positions.len()],
                };
                // Four at a time, then the rest one by one.
                let mut fours = camera.chunks_exact_mut(4).zip(positions.chunks_exact(4));
                for (c, p) in &mut fours {
                    let p = [p[0], p[1], p[2], p[3]].map(|p| placed.point(p));
                    c.copy_from_slice(&view.four_to_camera(p));
                }
                let done = positions.len() / 4 * 4;
                for (c, &p) in camera[done..].iter_mut().zip(&positions[done..]) {
                    *c = view.to_camera(placed.point(p));
                }
                // Projected either way, and kept only when in front of the near plane: one
                // way through for every vertex, with no branch, so that the compiler does
                // this loop several vertices at a time too.
                for (c, f) in camera.iter().zip(fixed.iter_mut()) {
                    let at = proj.project(*c);
                    // Inside the guard band (false for NaN).
                    let inside = (c.z <= -near) & guard.contains(at);
                    // Strictly between the ends of an i32, the saturating snap is the point.
                    let [x, y] = Fixed::from_pixels_saturating(at);
                    let exact = |v: i32| v != i32::MIN && v != i32::MAX;
                    *f = if inside & exact(x) & exact(y) {
                        [x, y]
                    } else {
                        NOT_SIMPLE
                    };
                }
                // Those left out that may be simple after all (at an end of an i32: only in
                // an image millions of pixels wide), by the exact test: in front, inside
                // the guard band, and in 32 bits.
                for (c, f) in camera.iter().zip(fixed.iter_mut()) {
                    if *f == NOT_SIMPLE {
                        *f = snapped(*c, proj, near, guard);
                    }
                }
            }
        };
        if threads <= 1 {
            return one(mesh.positions(), &mut self.camera_space, &mut self.fixed);
        }
        let chunk = n.div_ceil(threads).max(1);
        pool.scope(threads - 1, |s| {
            // Empty slices of camera space for a dense mesh, which keeps none.
            let camera = self.camera_space.chunks_mut(chunk);
            let camera = camera.chain(std::iter::repeat_with(|| &mut [][..]));
            let mut runs = mesh
                .positions()
                .chunks(chunk)
                .zip(camera)
                .zip(self.fixed.chunks_mut(chunk));
            let first = runs.next();
            for ((p, c), f) in runs {
                let one = &one;
                s.spawn(move || one(p, c, f));
            }
            if let Some(((p, c), f)) = first {
                one(p, c, f);
            }
        });
    }

    /// Decides, for each closed part of `mesh` (see [`Culling::Closed`]), whether its
    /// faces turned away may be skipped this frame: when the part is wholly in front of the
    /// eye and inside the guard band (so the eye is outside it and every vertex is snapped
    /// as the filler sees it). Marks the vertices of the faces that are not turned away,
    /// so that a back face beside a front face (on the silhouette, where rounding could let
    /// it win a pixel) is still drawn and the picture stays exactly the unculled one.
    /// With `threads` above 1 the faces are looked at by that many threads, each with
    /// one of `scratch`'s buffers (it has at least that many).
    fn prepare_culling(
        &mut self,
        mesh: &Mesh,
        placed: &Placement,
        culling: Culling,
        threads: usize,
        scratch: &mut [Scratch],
        pool: &mut Pool,
    ) {
        self.facing.clear();
        self.drawn.clear();
        if culling == Culling::Off || mesh.face_count() == 0 {
            return;
        }
        // A mirroring placement turns an outward winding inward.
        let Some(sign) = placed.orientation() else {
            return;
        };
        let parts = mesh.closed_parts();
        if !parts.any_closed() {
            return;
        }
        self.facing
            .extend((0..parts.parts()).map(|p| parts.facing(p) * sign));
        for (v, &p) in self.fixed.iter().enumerate() {
            if p == NOT_SIMPLE {
                self.facing[parts.part_of(v as u32)] = 0;
            }
        }
        let n = mesh.positions().len();
        self.near_front.clear();
        self.near_front.resize(n, false);
        let faces = mesh.face_count();
        let blocks = faces.div_ceil(FACE_BLOCK);
        self.drawn.resize(blocks, 0);
        let (facing, fixed) = (&self.facing, &self.fixed);
        if threads <= 1 {
            let (poly, marks) = (&mut self.poly_fixed, &mut self.near_front);
            return mark_front(mesh, 0..faces, facing, fixed, poly, marks, &mut self.drawn);
        }
        // Each thread marks from a share of the faces; the marks are then joined.
        let share = |k: usize| k * faces / threads..(k + 1) * faces / threads;
        let others = &mut scratch[1..threads];
        pool.scope(threads - 1, |s| {
            for (k, other) in others.iter_mut().enumerate() {
                s.spawn(move || {
                    other.near_front.clear();
                    other.near_front.resize(n, false);
                    other.drawn.clear();
                    other.drawn.resize(blocks, 0);
                    let (poly, marks) = (&mut other.poly_fixed, &mut other.near_front);
                    mark_front(
                        mesh,
                        share(k + 1),
                        facing,
                        fixed,
                        poly,
                        marks,
                        &mut other.drawn,
                    );
                });
            }
            let (poly, marks) = (&mut self.poly_fixed, &mut self.near_front);
            mark_front(mesh, share(0), facing, fixed, poly, marks, &mut self.drawn);
        });
        for other in others.iter() {
            for (mark, &theirs) in self.near_front.iter_mut().zip(&other.near_front) {
                *mark |= theirs;
            }
            for (count, &theirs) in self.drawn.iter_mut().zip(&other.drawn) {
                *count += theirs;
            }
        }
    }

    /// The first face of each of `threads` shares of the mesh's `faces`, and `faces` last:
    /// shares of about equal cost by [`Vertices::drawn`] (a face skipped as turned away
    /// costs little), or of equal counts when nothing is culled. Any split draws the same
    /// frame: the shares are drawn in order and merged with the earlier one winning ties.
    fn shares(&self, faces: usize, threads: usize, bounds: &mut Vec<usize>) {
        bounds.clear();
        if self.drawn.is_empty() {
            bounds.extend((0..=threads).map(|k| k * faces / threads));
            return;
        }
        let cost = |b: usize, drawn: u32| {
            let len = FACE_BLOCK.min(faces - b * FACE_BLOCK) as u64;
            len + (DRAWN_COST - 1) * drawn as u64
        };
        let total: u64 = self
            .drawn
            .iter()
            .enumerate()
            .map(|(b, &d)| cost(b, d))
            .sum();
        bounds.push(0);
        let mut so_far = 0;
        for (b, &d) in self.drawn.iter().enumerate() {
            // Block b starts the next share once the blocks before it reach its part.
            while bounds.len() < threads && so_far * threads as u64 >= total * bounds.len() as u64 {
                bounds.push(b * FACE_BLOCK);
            }
            so_far += cost(b, d);
        }
        bounds.resize(threads, faces);
        bounds.push(faces);
    }
}

/// The [`Vertices::fixed`] point of a vertex at `c` in camera space, by the rule itself:
/// its pixel in fixed point when it is in front of the near plane, inside the guard band
/// (false for NaN) and in 32 bits (which it is but in an image millions of pixels wide),
/// else [`NOT_SIMPLE`]. [`Vertices::transform`] does the common case faster and this for
/// the rest.
fn snapped(c: Vec3, proj: &Projection, near: f32, guard: Rect) -> Snapped {
    let at = proj.project(c);
    let p = Fixed::from_pixels(at);
    match (
        c.z <= -near && guard.contains(at),
        [p.x, p.y].map(i32::try_from),
    ) {
        (true, [Ok(x), Ok(y)]) => [x, y],
        _ => NOT_SIMPLE,
    }
}

/// Marks in `marks` the vertices of those faces `faces` of `mesh` that are on a part being
/// culled (`facing`, per part) and not turned away, as their corners `fixed` say; counts
/// in `drawn`, per [`FACE_BLOCK`] faces, those that are not turned away or not culled.
fn mark_front(
    mesh: &Mesh,
    faces: std::ops::Range<usize>,
    facing: &[i8],
    fixed: &[Snapped],
    poly: &mut Vec<Fixed>,
    marks: &mut [bool],
    drawn: &mut [u32],
) {
    let parts = mesh.closed_parts();
    for i in faces {
        let f = mesh.face(i);
        let facing = facing[parts.part_of(f[0])];
        if facing == 0 {
            drawn[i / FACE_BLOCK] += 1;
            continue;
        }
        poly.clear();
        poly.extend(f.iter().map(|&v| unsnap(fixed[v as usize])));
        if !turned_away(poly, facing) {
            drawn[i / FACE_BLOCK] += 1;
            for &v in f {
                marks[v as usize] = true;
            }
        }
    }
}

impl Pass<'_> {
    /// Draws the mesh's faces `faces` (filled or as edges) and segments `segments` into
    /// `fb`.
    fn draw(
        &self,
        scratch: &mut Scratch,
        fb: &mut Framebuffer,
        faces: std::ops::Range<usize>,
        segments: std::ops::Range<usize>,
    ) {
        let mesh = self.mesh;
        match self.mode {
            // A mesh of triangles alone (most models) is drawn by a copy of the face
            // filler that knows every face has three corners.
            Mode::Solid => match mesh.triangles() {
                Some(triangles) if self.box_test == BoxTest::InFiller => {
                    if self.lean {
                        for (i, f) in faces.clone().zip(&triangles[faces]) {
                            self.fill_flat_triangle(scratch, i, f, fb);
                        }
                    } else {
                        for (i, f) in faces.clone().zip(&triangles[faces]) {
                            self.fill_face(scratch, i, f, fb);
                        }
                    }
                }
                Some(triangles) => {
                    // The faces of a run that pass the box test (their places in the run,
                    // each written and counted only if it passes), then those filled.
                    const RUN: usize = 256;
                    let mut kept = [0u16; RUN];
                    let first = faces.start;
                    for (r, run) in triangles[faces].chunks(RUN).enumerate() {
                        let mut n = 0;
                        for (k, f) in run.iter().enumerate() {
                            kept[n] = k as u16;
                            n += self.may_draw(f, fb) as usize;
                        }
                        for &k in &kept[..n] {
                            let (k, i) = (k as usize, first + RUN * r + k as usize);
                            if self.lean {
                                self.fill_flat_triangle(scratch, i, &run[k], fb);
                            } else {
                                self.fill_face(scratch, i, &run[k], fb);
                            }
                        }
                    }
                }
                None => {
                    for i in faces {
                        self.fill_face(scratch, i, mesh.face(i), fb);
                    }
                }
            },
            Mode::Wireframe => {
                for i in faces {
                    let f = mesh.face(i);
                    self.gather(scratch, f);
                    let base = face_colour(mesh, i, self.light.textures);
                    let colour = flat_color(base, newell_normal(&scratch.poly));
                    for k in 0..f.len() {
                        let (a, b) = (f[k], f[(k + 1) % f.len()]);
                        self.segment(a, b, colour, fb);
                    }
                }
            }
        }
        let segment_colour = mesh.materials()[0].diffuse;
        for &[a, b] in &mesh.segments()[segments] {
            self.segment(a, b, segment_colour, fb);
        }
    }

    /// Whether [`Pass::fill_face`] may draw the triangle `f`: not when all its corners
    /// are simple and its box holds no pixel centre of the image (the face filler's own
    /// first test, with no branch).
    #[inline(always)]
    fn may_draw(&self, f: &[u32; 3], fb: &Framebuffer) -> bool {
        let fixed = &self.vertices.fixed;
        let [a, b, c] = f.map(|v| fixed[v as usize]);
        let simple = (a != NOT_SIMPLE) & (b != NOT_SIMPLE) & (c != NOT_SIMPLE);
        let lo = [a[0].min(b[0]).min(c[0]), a[1].min(b[1]).min(c[1])];
        let hi = [a[0].max(b[0]).max(c[0]), a[1].max(b[1]).max(c[1])];
        let (lo, hi) = (unsnap(lo).first_centres(), unsnap(hi).first_centres());
        !simple | PolygonFiller::may_cover_centres(lo, hi, fb.width(), 0..fb.height())
    }

    /// Copies face `f`'s camera-space vertices into `scratch.poly`.
    fn gather(&self, scratch: &mut Scratch, f: &[u32]) {
        scratch.poly.clear();
        scratch.poly.extend(f.iter().map(|&i| self.camera_point(i)));
    }

    /// Vertex `v` in camera space: kept by the vertex stage, or for a dense mesh made
    /// again the same way (so the same, bit for bit).
    #[inline]
    fn camera_point(&self, v: u32) -> Vec3 {
        match self.vertices.camera_space.get(v as usize) {
            Some(&c) => c,
            None => self
                .view
                .to_camera(self.placed.point(self.mesh.positions()[v as usize])),
        }
    }

    /// Fills face `i` (its vertices `f`) with a perspective-correct depth test: coverage by
    /// the filler, then colour span by span from the flat or the lit [`SpanShader`].
    #[inline(always)]
    fn fill_face(&self, s: &mut Scratch, i: usize, f: &[u32], fb: &mut Framebuffer) {
        let (mesh, vertices, light) = (self.mesh, self.vertices, self.light);
        s.poly_fixed.clear();
        // A simple vertex's fixed point (see `Vertices::fixed`).
        let fixed_point = |v: u32| unsnap(vertices.fixed[v as usize]);
        // The corners' bounding box, for the box test.
        let (mut lo, mut hi) = ([i32::MAX; 2], [i32::MIN; 2]);
        let mut all_simple = true;
        let mut corner = |v: u32| {
            let p = vertices.fixed[v as usize];
            all_simple &= p != NOT_SIMPLE;
            lo = [lo[0].min(p[0]), lo[1].min(p[1])];
            hi = [hi[0].max(p[0]), hi[1].max(p[1])];
        };
        match *f {
            // Most faces: straight-line code, no loop.
            [a, b, c] => {
                corner(a);
                corner(b);
                corner(c);
            }
            _ => f.iter().for_each(|&v| corner(v)),
        }
        // The box of pixel centres, cut to the image, of a triangle small enough for
        // the filler's centre-by-centre test (most faces of a detailed model that pass
        // the box test): its corners are then taken straight from the vertices.
        let mut small = None;
        if all_simple {
            // First pixel centres grow with the point (a ceiling), so the least and the
            // greatest corner give the least and the greatest corner's centres.
            let (lo, hi) = (unsnap(lo).first_centres(), unsnap(hi).first_centres());
            if !PolygonFiller::may_cover_centres(lo, hi, fb.width(), 0..fb.height()) {
                return; // between pixel centres or off the image
            }
            if f.len() == 3 {
                small = small_box(lo, hi, fb);
            }
            // The common case: shared vertices snap to the same fixed point in every face.
            // (Not needed by a small face unless culling looks at it.)
            if small.is_none() || !vertices.facing.is_empty() {
                s.poly_fixed.extend(f.iter().map(|&v| fixed_point(v)));
            }
            // (Culling::Off leaves `facing` empty, and the closed parts are never asked for.)
            if !vertices.facing.is_empty()
                && let facing = vertices.facing[mesh.closed_parts().part_of(f[0])]
                && facing != 0
                && turned_away(&s.poly_fixed, facing)
                && !f.iter().any(|&v| vertices.near_front[v as usize])
            {
                s.culled += 1;
                return; // hidden behind its part's own front faces
            }
        }
        if !all_simple {
            self.clip(s, f);
        }
        // Coverage first: most faces of a detailed model cover no pixel centre at terminal
        // resolution, and those need no shading at all.
        s.spans.clear();
        let spans = &mut s.spans;
        match (small, f) {
            // (The corners are read from the vertices again rather than from
            // `poly_fixed`: its 8-byte stores, read back as 16-byte words, stall.)
            (Some((cols, rows)), &[a, b, c]) => {
                let corners = [a, b, c].map(|v| vertices.fixed[v as usize]);
                SmallCover::of(corners, cols, rows).spans(|y, x0, x1| spans.push((y, x0, x1)));
            }
            _ => {
                s.filler
                    .fill(&s.poly_fixed, fb.width(), 0..fb.height(), |y, x0, x1| {
                        spans.push((y, x0, x1))
                    });
            }
        }
        if s.spans.is_empty() {
            return;
        }
        let flat =
            light.classic && !(self.pixel_materials && needs_pixels(mesh, i, light.textures));
        // A flat triangle wholly in front (most faces): its corners from the vertices
        // straight into the sums, with no copy of them kept.
        if let (true, true, &[a, b, c]) = (flat, all_simple, f) {
            // (Not by `map`, which the compiler made a call that stores the corners and
            // reads them back in other widths: store-forwarding stalls.)
            let poly = [
                self.camera_point(a),
                self.camera_point(b),
                self.camera_point(c),
            ];
            if let Some((_, colour, plane)) = self.face_plane(i, &poly, &poly) {
                shade_spans(&s.spans, &plane, &FlatShader(colour), fb);
            }
            return;
        }
        if all_simple {
            self.gather(s, f); // only now: most faces stop at the coverage
        }
        let drawn = if all_simple { &s.poly } else { &s.clipped };
        let Some((normal, colour, plane)) = self.face_plane(i, &s.poly, drawn) else {
            return;
        };
        if flat {
            return shade_spans(&s.spans, &plane, &FlatShader(colour), fb);
        }
        self.shade_lit(s, i, normal, &plane, all_simple, fb);
    }

    /// [`Pass::fill_face`] of triangle `i` (its vertices `f`) where nothing is culled and
    /// every face is drawn flat (see `Pass::lean`): the same pixels, with fewer steps
    /// for a small triangle wholly in front, and the others handed on.
    #[inline(always)]
    fn fill_flat_triangle(&self, s: &mut Scratch, i: usize, f: &[u32; 3], fb: &mut Framebuffer) {
        let fixed = &self.vertices.fixed;
        let [a, b, c] = *f;
        let corners = [fixed[a as usize], fixed[b as usize], fixed[c as usize]];
        if corners.contains(&NOT_SIMPLE) {
            return self.fill_face_apart(s, i, f, fb);
        }
        let [pa, pb, pc] = corners;
        let lo = [0, 1].map(|k| pa[k].min(pb[k]).min(pc[k]));
        let hi = [0, 1].map(|k| pa[k].max(pb[k]).max(pc[k]));
        let (lo, hi) = (unsnap(lo).first_centres(), unsnap(hi).first_centres());
        if !PolygonFiller::may_cover_centres(lo, hi, fb.width(), 0..fb.height()) {
            return; // between pixel centres or off the image
        }
        let Some((cols, rows)) = small_box(lo, hi, fb) else {
            return self.fill_face_apart(s, i, f, fb);
        };
        let cover = SmallCover::of(corners, cols, rows);
        if cover.is_empty() {
            return;
        }
        let poly = [
            self.camera_point(a),
            self.camera_point(b),
            self.camera_point(c),
        ];
        if let Some((_, colour, plane)) = self.face_plane(i, &poly, &poly) {
            let shader = FlatShader(colour);
            cover.spans(|y, x0, x1| {
                let (inv, step) = plane.span(x0, x1, y);
                shader.shade_span(fb, y, x0, x1, inv, step);
            });
        }
    }

    /// [`Pass::fill_face`] out of line, for the faces [`Pass::fill_flat_triangle`] hands
    /// on: inlined there too, it made the other face loops slower (the sphere of 100,000
    /// triangles at 200x60, 4%).
    #[inline(never)]
    fn fill_face_apart(&self, s: &mut Scratch, i: usize, f: &[u32], fb: &mut Framebuffer) {
        self.fill_face(s, i, f, fb);
    }

    /// Face `i`'s normal, flat colour and depth plane, from its corners `poly` in camera
    /// space (`drawn`: as drawn, after clipping); `None` when it has no area there.
    #[inline(always)]
    fn face_plane(
        &self,
        i: usize,
        poly: &[Vec3],
        drawn: &[Vec3],
    ) -> Option<(Vec3, Rgb, DepthPlane)> {
        let normal = newell_normal(poly);
        if normal == Vec3::ZERO || !normal.is_finite() {
            return None; // zero area in camera space
        }
        let base = self.one_colour.unwrap_or_else(|| self.mesh.face_color(i));
        let colour = flat_color(base, normal);
        let centroid = poly.iter().copied().sum::<Vec3>() / poly.len() as f32;
        // The face's depth range, from its nearest and farthest vertex as drawn.
        let (near_z, far_z) = drawn
            .iter()
            .fold((f32::NEG_INFINITY, f32::INFINITY), |(hi, lo), p| {
                (hi.max(p.z), lo.min(p.z))
            });
        let plane = DepthPlane::new(normal, centroid, self.proj, (1.0 / -far_z, 1.0 / -near_z));
        Some((normal, colour, plane))
    }

    /// The fixed-point polygon (into `s.poly_fixed`) of face `f`, some of whose vertices
    /// are behind the near plane or outside the guard band: clipped to both. Out of
    /// [`Pass::fill_face`], as few faces need it.
    #[cold]
    #[inline(never)]
    fn clip(&self, s: &mut Scratch, f: &[u32]) {
        let (proj, view) = (self.proj, self.view);
        self.gather(s, f);
        clip_polygon_near(&s.poly, view.near(), &mut s.clipped);
        s.screen.clear();
        s.screen.extend(s.clipped.iter().map(|&c| proj.project(c)));
        let guard = guard_band(proj);
        let pts = if s.screen.iter().all(|&p| guard.contains(p)) {
            &s.screen
        } else {
            clip_polygon_rect(
                &s.screen,
                guard,
                &mut s.screen_scratch,
                &mut s.screen_clipped,
            );
            &s.screen_clipped
        };
        s.poly_fixed
            .extend(pts.iter().map(|&p| Fixed::from_pixels(p)));
    }

    /// Shades the spans of face `i` (in `s`, with its normal and depth plane) by the lit
    /// shader: out of [`Pass::fill_face`], so that the flat path stays small.
    #[inline(never)]
    fn shade_lit(
        &self,
        s: &mut Scratch,
        i: usize,
        normal: Vec3,
        plane: &DepthPlane,
        all_simple: bool,
        fb: &mut Framebuffer,
    ) {
        let (mesh, proj, view, light) = (self.mesh, self.proj, self.view, self.light);
        let placed = self.placed;
        let face = FaceShading::new(
            mesh,
            i,
            &s.poly,
            normal,
            &|n| view.direction_to_camera(placed.normal(n)),
            light,
            &mut s.corner_normals,
            &mut s.corner_uvs,
            &mut s.corner_colours,
        );
        // A textured triangle wholly in front takes its coordinates from the pixel.
        let uv_plane = match (all_simple, &s.poly[..], &s.corner_uvs[..]) {
            (true, &[a, b, c], &[ta, tb, tc]) => UvPlane::new(
                [a, b, c].map(|p| proj.project(p)),
                [a, b, c].map(|p| -p.z),
                [ta, tb, tc],
            ),
            _ => None,
        };
        let shader = LitShader {
            face,
            poly: &s.poly,
            corner_normals: &s.corner_normals,
            corner_uvs: &s.corner_uvs,
            corner_colours: &s.corner_colours,
            row_step: plane.row_step(),
            uv_plane,
            light,
            proj,
        };
        shade_spans(&s.spans, plane, &shader, fb);
    }

    /// Draws the edge from vertex `a` to vertex `b`: near-clipped, depth-tested, exact
    /// endpoints.
    fn segment(&self, a: u32, b: u32, colour: Rgb, fb: &mut Framebuffer) {
        let (view, proj) = (self.view, self.proj);
        let (ca, cb) = (self.camera_point(a), self.camera_point(b));
        let Some((ca, cb)) = clip_segment_near(ca, cb, view.near()) else {
            return;
        };
        let (sa, sb) = (proj.project(ca), proj.project(cb));
        let (ia, ib) = (1.0 / -ca.z, 1.0 / -cb.z);
        // Only the part over the image (and one pixel around it) is walked.
        let rect = Rect {
            min: Vec2::splat(-1.0),
            max: Vec2::new(self.size.0 as f32 + 1.0, self.size.1 as f32 + 1.0),
        };
        let Some((t0, t1)) = clip_segment_rect(sa, sb, rect) else {
            return;
        };
        let d = sb - sa;
        let (pa, pb) = (sa + d * t0, sa + d * t1);
        // 1/z is linear in screen space, so it is interpolated by the screen-space parameter.
        let (za, zb) = (ia + (ib - ia) * t0, ia + (ib - ia) * t1);
        let pixel = |p: Vec2| (p.x.floor() as i32, p.y.floor() as i32);
        line_pixels(pixel(pa), pixel(pb), |x, y, t| {
            if x >= 0 && y >= 0 {
                fb.plot(x as u32, y as u32, za + (zb - za) * t, colour);
            }
        });
    }
}

/// Where a mesh of a scene is: its model-to-world transform, and the matrix that turns
/// its normals (the inverse transpose), both skipped for the identity so that a mesh on
/// its own draws exactly as it always has.
pub(crate) struct Placement {
    transform: Option<Mat4>,
    normals: Option<glam::Mat3>,
}

impl Placement {
    fn of(transform: Mat4) -> Placement {
        if transform == Mat4::IDENTITY {
            return Placement {
                transform: None,
                normals: None,
            };
        }
        let normals = glam::Mat3::from_mat4(transform).inverse().transpose();
        Placement {
            transform: Some(transform),
            normals: normals.is_finite().then_some(normals),
        }
    }

    /// +1 when the placement keeps the winding of faces, −1 when it mirrors them, `None`
    /// when it flattens them (or is not finite): the sign of its linear part's determinant.
    fn orientation(&self) -> Option<i8> {
        let Some(t) = self.transform else {
            return Some(1);
        };
        let det = glam::Mat3::from_mat4(t).determinant();
        if det > 0.0 && det.is_finite() {
            Some(1)
        } else if det < 0.0 && det.is_finite() {
            Some(-1)
        } else {
            None
        }
    }

    /// A model-space point in the world.
    #[inline]
    fn point(&self, p: Vec3) -> Vec3 {
        self.transform.map_or(p, |t| t.transform_point3(p))
    }

    /// A model-space normal in the world (not unit).
    #[inline]
    pub(crate) fn normal(&self, n: Vec3) -> Vec3 {
        self.normals.map_or(n, |m| m * n)
    }
}

/// The box of pixel centres of a triangle whose corners' first centres are `lo` and
/// `hi` (see [`Fixed::first_centres`]), cut to `fb`, when before it is cut it spans at
/// most [`SMALL_TRIANGLE`] of each (a face for [`SmallCover`]); `None` when it is larger.
#[inline(always)]
fn small_box(lo: [i32; 2], hi: [i32; 2], fb: &Framebuffer) -> Option<((i32, i32), (i32, i32))> {
    let fits = |k: usize| hi[k] - lo[k] <= SMALL_TRIANGLE as i32;
    // Within the image, as the filler takes them.
    let (x0, y0) = (lo[0].max(0), lo[1].max(0));
    let x1 = (hi[0] as i64).min(fb.width() as i64) as i32;
    let y1 = (hi[1] as i64).min(fb.height() as i64) as i32;
    (fits(0) && fits(1)).then_some(((x0, x1), (y0, y1)))
}

/// Whether a face of a closed part wound outward (`facing` = 1) or inward (−1) is turned
/// away from the eye, as its snapped screen polygon says: every fan triangle wound the
/// back way. A triangle counter-clockwise seen from outside is clockwise on screen once
/// y points down, so its cross product (b − a) × (c − a) < 0 when it faces the eye. Exact
/// integer arithmetic on the same points the filler uses: the coverage of the part's
/// front faces is then exactly that of all its faces (a closed surface covers every point
/// of its image as often front as back), so only hidden pixels are skipped.
fn turned_away(poly: &[Fixed], facing: i8) -> bool {
    let a = poly[0];
    poly.windows(2).skip(1).all(|bc| {
        let (b, c) = (bc[0], bc[1]);
        let cross = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
        cross * facing as i64 > 0
    })
}

/// How many threads draw a frame of `width × height` pixels of a scene of `faces` faces
/// when `threads` are allowed: 1 below [`PARALLEL_FACES`]; else as many as allowed, held
/// so that the frames of the threads past the first fit in [`PRIVATE_FRAME_BYTES`]. A
/// platform without threads (wasm32-unknown-unknown) says so here, rather than by a panic
/// when one is started.
fn thread_count(threads: Threads, faces: usize, width: u32, height: u32) -> usize {
    // Asked once: on Linux the answer is read from files (the process's cgroup).
    static HAS_THREADS: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let has_threads = || *HAS_THREADS.get_or_init(|| std::thread::available_parallelism().is_ok());
    if faces < PARALLEL_FACES || threads.get() == 1 || !has_threads() {
        return 1;
    }
    let frame = 8 * width as u64 * height as u64;
    let by_memory = 1 + PRIVATE_FRAME_BYTES / frame.max(1);
    (threads.get() as u64).min(by_memory) as usize
}

/// Hands each covered span `(y, x0, x1)` of a face to `shader`, with the face's inverse
/// depth along it from `plane`.
fn shade_spans(
    spans: &[(u32, u32, u32)],
    plane: &DepthPlane,
    shader: &impl SpanShader,
    fb: &mut Framebuffer,
) {
    for &(y, x0, x1) in spans {
        let (inv, step) = plane.span(x0, x1, y);
        shader.shade_span(fb, y, x0, x1, inv, step);
    }
}

/// The nearest and farthest distance (s = −z) of the vertices of `scene` in front of the
/// camera, for the depth cue.
fn depth_range(scene: &[(&Mesh, Mat4)], view: &View) -> (f32, f32) {
    let near = view.near();
    scene
        .iter()
        .flat_map(|&(mesh, transform)| {
            let placed = Placement::of(transform);
            mesh.positions()
                .iter()
                .map(move |&p| view.to_camera(placed.point(p)))
        })
        .filter(|c| c.z <= -near)
        .fold((f32::INFINITY, 0.0f32), |(lo, hi), c| {
            (lo.min(-c.z), hi.max(-c.z))
        })
}

/// Renders `mesh` into a new `width × height` pixel framebuffer (a convenience for one frame).
pub fn render(
    mesh: &Mesh,
    camera: &Camera,
    options: &RenderOptions,
    width: u32,
    height: u32,
) -> Framebuffer {
    let mut fb = Framebuffer::new(width, height);
    Renderer::new().render(mesh, camera, options, &mut fb);
    fb
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes;

    /// The shares of the faces are whole and in order, and weighed by what is drawn: a
    /// drawn face counts twice one turned away.
    #[test]
    fn faces_are_shared_among_threads_in_order_by_their_cost() {
        let mut v = Vertices::default();
        let mut bounds = Vec::new();
        // Nothing culled: as many faces a share.
        v.shares(1000, 3, &mut bounds);
        assert_eq!(bounds, [0, 333, 666, 1000]);
        // The first half drawn, the second turned away: 3,840 in all, 1,920 a share,
        // reached within the fourth block; a share starts at a block.
        v.drawn = vec![256, 256, 256, 256, 256, 0, 0, 0, 0, 0];
        v.shares(2560, 2, &mut bounds);
        assert_eq!(bounds, [0, 1024, 2560]);
        v.shares(2500, 3, &mut bounds);
        assert!(bounds.windows(2).all(|w| w[0] <= w[1]), "{bounds:?}");
        assert_eq!((bounds[0], bounds[3]), (0, 2500));
        // More threads than blocks: the last shares are empty.
        v.drawn = vec![3];
        v.shares(3, 4, &mut bounds);
        assert_eq!(bounds, [0, 3, 3, 3, 3]);
    }

    #[test]
    fn threads_are_used_for_big_scenes_and_held_to_the_memory_of_their_frames() {
        let four = Threads::new(4).unwrap();
        assert_eq!(thread_count(four, PARALLEL_FACES - 1, 200, 120), 1);
        assert_eq!(thread_count(Threads::default(), 1 << 20, 200, 120), 1);
        assert_eq!(thread_count(four, PARALLEL_FACES, 200, 120), 4);
        // 4096 × 4096 pixels are 128 MiB a frame: two more fit in 256 MiB.
        assert_eq!(thread_count(four, 1 << 20, 4096, 4096), 3);
        // A frame past the limit on its own is drawn by one thread.
        assert_eq!(thread_count(four, 1 << 20, 8192, 8192), 1);
    }

    /// A first frame of a mesh with more faces than pixels keeps no camera space, and
    /// the frames after it do; every one is the same, byte for byte, flat or lit, culled
    /// or not.
    #[test]
    fn a_first_frame_without_camera_space_is_the_frame_with_it() {
        let mut sphere = shapes::uv_sphere(48, 24);
        sphere.fit_to_unit_sphere();
        let camera = Camera {
            yaw: 30.0,
            pitch: 20.0,
            ..Camera::default()
        }
        .filling(sphere.positions(), Mat4::IDENTITY, (40, 24), 1.0)
        .unwrap();
        assert!(sphere.face_count() > 40 * 24);
        let smooth = Lighting::default()
            .with_shading(crate::Shading::Smooth)
            .with_specular(Some(0.5))
            .with_fog(0.8);
        for options in [
            RenderOptions::default(),
            RenderOptions::default().with_culling(Culling::Off),
            RenderOptions::default().with_lighting(smooth),
        ] {
            let mut r = Renderer::new();
            let frames: Vec<String> = (0..3)
                .map(|k| {
                    let mut fb = Framebuffer::new(40, 24);
                    r.render(&sphere, &camera, &options, &mut fb);
                    let kept = r.vertices.camera_space.len();
                    assert_eq!(kept, if k == 0 { 0 } else { sphere.positions().len() });
                    crate::encode::to_ansi(&fb)
                })
                .collect();
            assert!(frames[0].contains('▀'));
            assert!(frames.iter().all(|f| *f == frames[0]), "{options:?}");
        }
    }

    /// Regression: a frame with culling off still found the mesh's closed parts (the
    /// lookup ran before the check), a quarter of a one-frame run of the bunny.
    #[test]
    fn a_frame_without_culling_never_finds_the_closed_parts() {
        let mut cube = shapes::builtin("cube").unwrap();
        cube.fit_to_unit_sphere();
        let camera = Camera {
            distance: 3.0,
            yaw: 30.0,
            pitch: 20.0,
            ..Camera::default()
        };
        let mut fb = Framebuffer::new(40, 24);
        let off = RenderOptions::default().with_culling(Culling::Off);
        Renderer::new().render(&cube, &camera, &off, &mut fb);
        assert!(!cube.closed_parts_found());
        Renderer::new().render(&cube, &camera, &RenderOptions::default(), &mut fb);
        assert!(cube.closed_parts_found());
    }

    proptest::proptest! {
        /// The vertex stage's fast snap (saturating, several vertices at a time) and its
        /// fix-up give every vertex the point the rule itself gives: in images up to
        /// 2²⁵ pixels wide, where many vertices inside the guard band do not fit 32 bits;
        /// with camera space kept or not (a dense mesh), by one thread or several.
        #[test]
        fn the_vertex_stage_snaps_every_vertex_as_the_rule_says(
            points in proptest::collection::vec(
                (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0, -4i32..5),
                1..700,
            ),
            width in proptest::prop_oneof![1u32..300, (1u32 << 22)..(1 << 25)],
            height in 1u32..200,
            (yaw, pitch, distance) in (-180.0f32..180.0, -89.0f32..89.0, 0.01f32..4.0),
            (dense, threads) in (proptest::bool::ANY, 1usize..4),
        ) {
            let mut mesh = Mesh::new();
            for &(x, y, z, e) in &points {
                // Scaled by powers of ten: some far off, some at the eye.
                let k = 10f32.powi(e);
                mesh.add_vertex(Vec3::new(x, y, z) * k).unwrap();
            }
            let camera = Camera { yaw, pitch, distance, ..Camera::default() };
            let (view, proj) = (camera.view(), Projection::new(&camera, width, height));
            let placed = Placement::of(Mat4::IDENTITY);
            let mut vertices = Vertices::default();
            let mut pool = Pool::default();
            vertices.transform(&mesh, &placed, &view, &proj, threads, dense, &mut pool);
            let guard = guard_band(&proj);
            let kept = if dense { 0 } else { mesh.positions().len() };
            proptest::prop_assert_eq!(vertices.camera_space.len(), kept);
            for (i, &p) in mesh.positions().iter().enumerate() {
                let c = view.to_camera(p);
                if !dense {
                    proptest::prop_assert_eq!(vertices.camera_space[i], c);
                }
                proptest::prop_assert_eq!(
                    vertices.fixed[i],
                    snapped(c, &proj, view.near(), guard),
                    "vertex {} at {:?}, pixel {:?}", i, p, proj.project(c)
                );
            }
        }
    }

    /// A triangle soup of `corners` (x, y, z and a power of ten each, times `scale`: most
    /// faces small, some far larger than the view), every face in a colour of its own so
    /// that a face drawn under another's number shows.
    fn soup(corners: &[(f32, f32, f32, i32)], scale: f32) -> Mesh {
        let mut mesh = Mesh::new();
        for &(x, y, z, e) in corners {
            mesh.add_vertex(Vec3::new(x, y, z) * 10f32.powi(e) * scale)
                .unwrap();
        }
        for k in 0..corners.len() / 3 {
            let colour = Rgb::new((k * 37 % 256) as u8, (k * 91 % 256) as u8, (k / 256) as u8);
            let material = mesh.add_material(crate::Material::new("face", colour));
            let k = 3 * k as u32;
            mesh.add_face_with_material(&[k, k + 1, k + 2], material)
                .unwrap();
        }
        mesh
    }

    proptest::proptest! {
        /// The box test ahead of the filler, for runs of faces, draws the frame the test
        /// in the filler draws, byte for byte: triangle soups in any order, some faces
        /// through the eye or far outside the image (clipped, which the test ahead must
        /// pass on), by one thread or several, across runs of faces.
        #[test]
        fn the_box_test_ahead_draws_the_frame_of_the_test_in_the_filler(
            corners in proptest::collection::vec(
                (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0, -2i32..2),
                3..1_500,
            ),
            (width, height) in (1u32..40, 1u32..30),
            (yaw, pitch, distance) in (-180.0f32..180.0, -89.0f32..89.0, 0.3f32..4.0),
            threads in 1u32..4,
        ) {
            let mesh = soup(&corners, 0.1);
            let camera = Camera { yaw, pitch, distance, ..Camera::default() };
            let options = RenderOptions::default()
                .with_threads(Threads::new(threads).unwrap())
                .with_culling(Culling::Off);
            let frame = |box_test| {
                let mut renderer = Renderer { box_test: Some(box_test), ..Renderer::new() };
                let mut fb = Framebuffer::new(width, height);
                renderer.render(&mesh, &camera, &options, &mut fb);
                crate::encode::to_ansi(&fb)
            };
            proptest::prop_assert_eq!(frame(BoxTest::Ahead), frame(BoxTest::InFiller));
        }

        /// A frame drawn by a renderer and into a buffer that drew another frame before (the
        /// viewer's and a recording's way: its kept camera space, culling and buffers) is
        /// the frame a new renderer draws into a new buffer: scenes of any size, from any
        /// camera, by 1 to 3 threads, with and without anti-aliasing and a background.
        #[test]
        fn a_frame_over_another_is_the_frame_in_a_new_buffer(
            first in proptest::collection::vec(
                (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0, -2i32..2),
                3..300,
            ),
            second in proptest::collection::vec(
                (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0, -2i32..2),
                0..300,
            ),
            (width, height) in (1u32..50, 1u32..40),
            cameras in proptest::collection::vec(
                (-180.0f32..180.0, -89.0f32..89.0, 0.3f32..4.0),
                2,
            ),
            threads in 1u32..4,
            aa in 1u32..3,
            background in proptest::bool::ANY,
        ) {
            let camera = |k: usize| {
                let (yaw, pitch, distance) = cameras[k];
                Camera { yaw, pitch, distance, ..Camera::default() }
            };
            let options = RenderOptions::default()
                .with_threads(Threads::new(threads).unwrap())
                .with_antialias(Antialias::new(aa).unwrap())
                .with_background(background.then_some(Rgb::new(10, 20, 30)));
            let (first, second) = (soup(&first, 0.3), soup(&second, 0.3));
            let mut renderer = Renderer::new();
            let mut fb = Framebuffer::new(width, height);
            renderer.render(&first, &camera(0), &options, &mut fb);
            renderer.render(&second, &camera(1), &options, &mut fb);
            let mut fresh = Framebuffer::new(width, height);
            Renderer::new().render(&second, &camera(1), &options, &mut fresh);
            proptest::prop_assert_eq!(fb, fresh);
        }

        /// Flat triangles where nothing is culled, small ones wholly in front drawn the
        /// lean way, give the frame of every face drawn the general way: faces of every
        /// size, some through the eye or far past the view, overlapping, by 1 to 3 threads,
        /// with the box test in the filler or ahead of it.
        #[test]
        fn flat_triangles_drawn_lean_are_the_frame_drawn_the_general_way(
            corners in proptest::collection::vec(
                (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0, -3i32..2),
                3..1_500,
            ),
            (width, height) in (1u32..60, 1u32..40),
            (yaw, pitch, distance) in (-180.0f32..180.0, -89.0f32..89.0, 0.3f32..4.0),
            threads in 1u32..4,
            ahead in proptest::bool::ANY,
        ) {
            let mesh = soup(&corners, 0.3);
            let camera = Camera { yaw, pitch, distance, ..Camera::default() };
            let options = RenderOptions::default().with_threads(Threads::new(threads).unwrap());
            let frame = |general_faces| {
                let box_test = if ahead { BoxTest::Ahead } else { BoxTest::InFiller };
                let mut renderer = Renderer {
                    box_test: Some(box_test),
                    general_faces,
                    ..Renderer::new()
                };
                let mut fb = Framebuffer::new(width, height);
                renderer.render(&mesh, &camera, &options, &mut fb);
                crate::encode::to_ansi(&fb)
            };
            proptest::prop_assert_eq!(frame(false), frame(true));
        }
    }

    fn square_at(z: f32, half: f32) -> Mesh {
        let mut m = Mesh::new();
        for (x, y) in [(-half, -half), (half, -half), (half, half), (-half, half)] {
            m.add_vertex(Vec3::new(x, y, z)).unwrap();
        }
        m.add_face(&[0, 1, 2, 3]).unwrap();
        m
    }

    fn front_camera(distance: f32) -> Camera {
        Camera {
            target: Vec3::ZERO,
            distance,
            yaw: 0.0,
            pitch: 0.0,
            fov: 90.0,
        }
    }

    #[test]
    fn a_square_facing_the_camera_covers_the_projected_pixels_at_full_brightness() {
        // fov 90°, H = 8 → f = 4. The square ±1 at distance 2 projects to ±2 px around (4, 4).
        let fb = render(
            &square_at(0.0, 1.0),
            &front_camera(2.0),
            &RenderOptions::default(),
            8,
            8,
        );
        let c = crate::mesh::DEFAULT_COLOR;
        for y in 0..8 {
            for x in 0..8 {
                let inside = (2..6).contains(&x) && (2..6).contains(&y);
                assert_eq!(fb.pixel(x, y), inside.then_some(c), "pixel ({x}, {y})");
            }
        }
        // 1/s = 1/2 everywhere on a plane facing the camera.
        assert_eq!(fb.depth(3, 3), 0.5);
    }

    #[test]
    fn the_nearer_surface_wins_whatever_the_order() {
        let mut m = Mesh::new();
        let red = m.add_material(crate::mesh::Material::new("red", Rgb::new(255, 0, 0)));
        for (z, half) in [(0.0, 1.0), (0.5, 0.5)] {
            let base = m.positions().len() as u32;
            for (x, y) in [(-half, -half), (half, -half), (half, half), (-half, half)] {
                m.add_vertex(Vec3::new(x, y, z)).unwrap();
            }
            let mat = if z == 0.0 { 0 } else { red };
            m.add_face_with_material(&[base, base + 1, base + 2, base + 3], mat)
                .unwrap();
        }
        let fb = render(&m, &front_camera(2.0), &RenderOptions::default(), 8, 8);
        assert_eq!(fb.pixel(4, 4), Some(Rgb::new(255, 0, 0)));
        assert_eq!(fb.pixel(2, 2), Some(crate::mesh::DEFAULT_COLOR));
        assert_eq!(fb.depth(4, 4), 1.0 / 1.5);
    }

    #[test]
    fn depth_is_perspective_correct_on_a_slanted_face() {
        // A floor-like plane tilted away: every stored depth must equal 1/s of the true
        // intersection of the eye ray with the plane.
        let mut m = Mesh::new();
        for p in [
            [-1.0, -1.0, 1.0],
            [1.0, -1.0, 1.0],
            [1.0, 1.0, -1.0],
            [-1.0, 1.0, -1.0],
        ] {
            m.add_vertex(Vec3::from(p)).unwrap();
        }
        m.add_face(&[0, 1, 2, 3]).unwrap();
        let cam = front_camera(3.0);
        let fb = render(&m, &cam, &RenderOptions::default(), 32, 32);
        let f = cam.focal_length(32);
        let mut checked = 0;
        for y in 0..32 {
            for x in 0..32 {
                if fb.pixel(x, y).is_none() {
                    continue;
                }
                // Ray (X, Y, −1)·s from the eye at z = 3; plane y = −z (world) → Y·s = −(3 − s).
                let yy = -(y as f32 + 0.5 - 16.0) / f;
                let s = 3.0 / (1.0 - yy);
                assert!((fb.depth(x, y) - 1.0 / s).abs() < 1e-5, "({x}, {y})");
                checked += 1;
            }
        }
        assert!(checked > 100);
    }

    /// The renderer keeps a vertex's fixed point in 32 bits, which the guard band allows
    /// up to 8,388,608 pixels from the left edge: past that (an image millions of pixels
    /// wide) its faces take the clipping path, and are drawn where they cover all the same.
    #[test]
    fn faces_past_32_bit_fixed_points_are_drawn_where_they_cover() {
        let (w, h) = (8_500_000u32, 2u32);
        let cam = Camera {
            distance: 2.0,
            yaw: 0.0,
            pitch: 0.0,
            ..Camera::default()
        };
        let proj = Projection::new(&cam, w, h);
        // Corners at these pixels, one unit in front of the eye.
        let at = |px: f32, py: f32| {
            let f = proj.focal;
            Vec3::new((px - w as f32 * 0.5) / f, (h as f32 * 0.5 - py) / f, -1.0)
        };
        let camera_space = [
            at(8_450_000.0, -0.5),
            at(8_450_100.0, -0.5),
            at(8_450_000.0, 2.5),
        ];
        let mut m = Mesh::new();
        for c in camera_space {
            m.add_vertex(c + Vec3::new(0.0, 0.0, 2.0)).unwrap();
        }
        m.add_face(&[0, 1, 2]).unwrap();
        let fb = render(&m, &cam, &RenderOptions::default(), w, h);
        let fixed: Vec<Fixed> = camera_space
            .iter()
            .map(|&c| Fixed::from_pixels(proj.project(c)))
            .collect();
        assert!(fixed.iter().all(|p| i32::try_from(p.x).is_err()));
        let mut covered = std::collections::HashSet::new();
        PolygonFiller::default().fill(&fixed, w, 0..h, |y, x0, x1| {
            covered.extend((x0..x1).map(|x| (x, y)));
        });
        assert!(covered.len() > 50, "{}", covered.len());
        for y in 0..h {
            for x in 8_449_990..8_450_110 {
                let drawn = fb.pixel(x, y).is_some();
                assert_eq!(drawn, covered.contains(&(x, y)), "({x}, {y})");
            }
        }
    }

    /// Regression: the plane fitted to this folded (non-planar) quad put one of its covered
    /// pixels at 1/s = 0, behind everything, so the pixel stayed background: a crack.
    #[test]
    fn a_folded_quad_is_drawn_wherever_it_covers() {
        let camera_space = [
            Vec3::new(0.37536678, 0.02401632, -1.7286088),
            Vec3::new(0.547948, -0.3026414, -1.5116335),
            Vec3::new(0.5350359, -0.13951379, -1.4083056),
            Vec3::new(0.25658864, -0.10167065, -1.3843268),
        ];
        let cam = Camera {
            distance: 2.0,
            yaw: 0.0,
            pitch: 0.0,
            ..Camera::default()
        };
        let mut m = Mesh::new();
        for c in camera_space {
            m.add_vertex(c + Vec3::new(0.0, 0.0, 2.0)).unwrap();
        }
        m.add_face(&[0, 1, 2, 3]).unwrap();
        let fb = render(&m, &cam, &RenderOptions::default(), 60, 40);
        let proj = Projection::new(&cam, 60, 40);
        let fixed: Vec<Fixed> = camera_space
            .iter()
            .map(|&c| Fixed::from_pixels(proj.project(c)))
            .collect();
        let mut covered = 0;
        PolygonFiller::default().fill(&fixed, 60, 0..40, |y, x0, x1| {
            for x in x0..x1 {
                covered += 1;
                assert!(fb.pixel(x, y).is_some(), "({x}, {y}) covered but not drawn");
                let inv = fb.depth(x, y);
                let (lo, hi) = (1.0 / 1.7286088f32, 1.0 / 1.3843268f32);
                assert!(
                    inv >= lo * 0.9999 && inv <= hi * 1.0001,
                    "({x}, {y}): 1/s = {inv}"
                );
            }
        });
        assert!(covered > 10);
    }

    #[test]
    fn a_face_through_the_camera_is_clipped_not_divided_by_zero() {
        // The camera sits inside the big square's plane span: z from +5 to −5 passes the eye.
        let mut m = Mesh::new();
        for p in [
            [-1.0, -0.5, 5.0],
            [1.0, -0.5, 5.0],
            [1.0, -0.5, -5.0],
            [-1.0, -0.5, -5.0],
        ] {
            m.add_vertex(Vec3::from(p)).unwrap();
        }
        m.add_face(&[0, 1, 2, 3]).unwrap();
        let fb = render(&m, &front_camera(2.0), &RenderOptions::default(), 40, 20);
        // The floor fills the bottom half up to its horizon and nothing above it.
        assert!(fb.pixel(20, 19).is_some());
        assert!(fb.pixel(20, 5).is_none());
        assert!((0..20).all(|y| (0..40).all(|x| fb.depth(x, y) <= 1.0 / front_camera(2.0).near())));
        assert!((0..20).all(|y| (0..40).all(|x| fb.pixel(x, y).is_none() || fb.depth(x, y) > 0.0)));
    }

    #[test]
    fn wireframe_draws_edges_with_exact_corners() {
        let opts = RenderOptions {
            mode: Mode::Wireframe,
            ..RenderOptions::default()
        };
        let fb = render(&square_at(0.0, 1.0), &front_camera(2.0), &opts, 8, 8);
        // Corners at pixels (2,2)..(6,6) in pixel space: floor of 2.0 and 6.0.
        for (x, y) in [(2, 2), (6, 2), (6, 6), (2, 6), (4, 2), (2, 4)] {
            assert!(fb.pixel(x, y).is_some(), "({x}, {y})");
        }
        assert!(fb.pixel(4, 4).is_none());
    }

    #[test]
    fn an_empty_image_is_fine() {
        let fb = render(
            &shapes::cube(),
            &Camera::default(),
            &RenderOptions::default(),
            0,
            0,
        );
        assert_eq!(fb.width(), 0);
    }
    /// Two placed copies of a mesh draw exactly as one mesh holding both copies' moved
    /// vertices; one at the identity as the mesh on its own.
    #[test]
    fn a_scene_draws_as_its_meshes_merged() {
        let cube = shapes::cube();
        let camera = Camera {
            distance: 9.0,
            ..Camera::default()
        };
        let options = RenderOptions::default();
        let draw_scene = |scene: &[(&Mesh, Mat4)]| {
            let mut fb = Framebuffer::new(60, 40);
            Renderer::new().render_scene(scene, &camera, &options, &mut fb);
            fb
        };
        let draw = |m: &Mesh| render(m, &camera, &options, 60, 40);
        assert_eq!(draw_scene(&[(&cube, Mat4::IDENTITY)]), draw(&cube));
        let (left, right) = (Vec3::new(-1.5, 0.25, 0.0), Vec3::new(1.5, -0.5, 0.0));
        let scene = [
            (&cube, Mat4::from_translation(left)),
            (&cube, Mat4::from_translation(right)),
        ];
        let n = cube.positions().len() as u32;
        let positions = cube
            .positions()
            .iter()
            .map(|&p| p + left)
            .chain(cube.positions().iter().map(|&p| p + right));
        let faces = cube
            .faces()
            .map(<[u32]>::to_vec)
            .chain(cube.faces().map(|f| f.iter().map(|i| i + n).collect()))
            .collect::<Vec<Vec<u32>>>();
        let merged = Mesh::from_faces(positions, faces).unwrap();
        let (a, b) = (draw_scene(&scene), draw(&merged));
        assert_eq!(a, b);
        assert!(a.to_string().matches(|c| c != ' ' && c != '\n').count() > 200);
    }

    /// A rotated mesh in smooth shading: its normals turn with it, so it looks as the
    /// same mesh rotated by hand (within a level or two of rounding).
    #[test]
    fn a_placed_mesh_turns_its_normals_with_it() {
        let mut sphere = shapes::uv_sphere(24, 16);
        sphere.compute_smooth_normals(40.0);
        let turn = Mat4::from_rotation_y(0.7) * Mat4::from_rotation_x(-0.4);
        let options = RenderOptions {
            lighting: crate::shade::Lighting {
                shading: crate::shade::Shading::Smooth,
                light: crate::shade::Light::Direction(Vec3::new(1.0, 2.0, 0.5)),
                ..Default::default()
            },
            ..RenderOptions::default()
        };
        let camera = Camera {
            distance: 3.5,
            ..Camera::default()
        };
        let mut placed = Framebuffer::new(50, 40);
        Renderer::new().render_scene(&[(&sphere, turn)], &camera, &options, &mut placed);
        // The sphere turned by hand, its normals worked out again from the turned faces.
        let mut turned = Mesh::from_faces(
            sphere.positions().iter().map(|&p| turn.transform_point3(p)),
            sphere.faces().map(<[u32]>::to_vec).collect::<Vec<_>>(),
        )
        .unwrap();
        turned.compute_smooth_normals(40.0);
        let by_hand = render(&turned, &camera, &options, 50, 40);
        let (mut compared, mut off) = (0, 0);
        for y in 0..40 {
            for x in 0..50 {
                if let (Some(a), Some(b)) = (placed.pixel(x, y), by_hand.pixel(x, y)) {
                    compared += 1;
                    let d =
                        a.r.abs_diff(b.r)
                            .max(a.g.abs_diff(b.g))
                            .max(a.b.abs_diff(b.b));
                    off += (d > 2) as usize;
                }
            }
        }
        assert!(
            compared > 500 && off == 0,
            "{off} of {compared} pixels differ"
        );
    }
}
