//! The command line: arguments, their validation, and the scene they describe.

use std::fmt;
use std::str::FromStr;

use clap::{Parser, ValueEnum};
use tty3d::{
    Antialias, Camera, ColorDepth, GlyphSet, Light, Lighting, Mesh, Mode, PixelAspect,
    RenderOptions, Rgb, Shading, Textures, UpAxis,
};

pub mod quick;

/// A character cell's height over its width when neither `--cell-aspect` nor the
/// terminal says otherwise: the common 1:2 font.
pub const DEFAULT_CELL_ASPECT: f32 = 2.0;

/// The auto-spin speed when `--spin` is not given, in degrees per second.
pub const DEFAULT_SPIN: f32 = 20.0;

/// `--crease` when not given: edges sharper than this stay sharp in smooth shading.
pub const DEFAULT_CREASE: f32 = 40.0;

/// Largest accepted columns or rows: beyond this a frame is no longer a terminal picture.
const MAX_CELLS: u32 = 4096;

/// Render a 3D model in the terminal: half blocks or finer glyphs, in truecolor, 256, 16 or
/// no colours; interactive on a terminal, one frame to a pipe.
#[derive(Clone, Debug, Parser)]
#[command(name = "tty3d", version, allow_negative_numbers = true, after_help = EXAMPLES)]
pub struct Args {
    /// A model file (.obj, .stl, .ply, .gltf, .glb), or a built-in: cube, tetrahedron,
    /// sphere, torus.
    #[arg(default_value = "cube")]
    pub model: std::ffi::OsString,

    /// More models: one frame shows them all as a contact sheet (a grid of tiles, each
    /// named beneath); the viewer shows one at a time (n and N step through them).
    #[arg(value_name = "MORE")]
    pub more: Vec<std::ffi::OsString>,

    /// Print one frame to stdout and exit (always so when stdout is not a terminal).
    #[arg(long)]
    pub frame: bool,

    /// Write the frame to FILE instead of stdout: a PNG image when FILE ends in .png (each
    /// pixel a block shaped as the terminal shows it, the background transparent unless
    /// --background is given), an HTML page for .html, else the text; `-` is stdout.
    /// Implies --frame.
    #[arg(long, short = 'o', value_name = "FILE")]
    pub output: Option<std::path::PathBuf>,

    /// Record a turntable to FILE as an asciicast v2 recording (asciinema's format): the
    /// model turning at --spin degrees a second for --duration seconds at --fps frames a
    /// second, each frame only the cells that changed. Needs no terminal.
    #[arg(
        long,
        value_name = "FILE.cast",
        requires = "duration",
        conflicts_with = "output"
    )]
    pub record: Option<std::path::PathBuf>,

    /// The length of a --record recording, in seconds (0 to 3600).
    #[arg(long, value_name = "S", requires = "record", value_parser = duration)]
    pub duration: Option<f32>,

    /// Frame size in character cells, COLSxROWS [default: the terminal's, else fzf's
    /// preview window ($FZF_PREVIEW_COLUMNS/$FZF_PREVIEW_LINES), else $COLUMNS/$LINES,
    /// else 80x24].
    #[arg(long, value_name = "COLSxROWS")]
    pub size: Option<Size>,

    /// Camera yaw in degrees, about +Y (0 looks from +Z).
    #[arg(long, default_value_t = Camera::DEFAULT_YAW, value_parser = finite, value_name = "DEG")]
    pub yaw: f32,

    /// Camera pitch in degrees, positive from above; kept just under ±90.
    #[arg(long, default_value_t = Camera::DEFAULT_PITCH, value_parser = finite, value_name = "DEG")]
    pub pitch: f32,

    /// Distance from the camera to the model's centre [default: frames the whole model].
    #[arg(long, value_parser = positive, value_name = "D")]
    pub distance: Option<f32>,

    /// Vertical field of view in degrees, between 0 and 180.
    #[arg(long, default_value_t = Camera::DEFAULT_FOV, value_parser = field_of_view, value_name = "DEG")]
    pub fov: f32,

    /// Use the model's coordinates as they are and look at the origin, instead of
    /// centring the model and scaling it to the unit sphere.
    #[arg(long)]
    pub no_fit: bool,

    /// The model's up axis, turned to point up on screen (z for most STL and CAD files).
    #[arg(long, value_enum, default_value_t = UpArg::Y, allow_hyphen_values = true, value_name = "AXIS")]
    pub up: UpArg,

    /// Draw materials in their colours only, without their textures.
    #[arg(long)]
    pub no_textures: bool,

    /// How faces are drawn.
    #[arg(long, value_enum, default_value_t = ModeArg::Solid)]
    pub mode: ModeArg,

    /// Colours: auto (from NO_COLOR, COLORTERM, TERM), truecolor, 256, 16, or none
    /// (plain ASCII, no escape at all).
    #[arg(long, value_enum, default_value_t = ColorArg::Auto, value_name = "DEPTH")]
    pub color: ColorArg,

    /// Characters that draw the pixels: half (2 per cell), quadrant (2x2), sextant (2x3),
    /// braille (2x4 dots, for wireframes), ascii (a luminance ramp).
    #[arg(long, value_enum, default_value_t = GlyphArg::Half, value_name = "SET")]
    pub glyphs: GlyphArg,

    /// Ordered (Bayer) dithering for 256 and 16 colours, against banding.
    #[arg(long)]
    pub dither: bool,

    /// How many times taller than wide a character cell is [default: 2; the viewer asks
    /// the terminal when this is not given].
    #[arg(long, value_parser = positive_ratio, value_name = "R")]
    pub cell_aspect: Option<f32>,

    /// Shading: flat (one colour a face) or smooth (vertex normals: from the file's `vn`,
    /// else averaged over faces within --crease) [default: flat for --frame, smooth in the viewer].
    #[arg(long, value_enum, value_name = "MODE")]
    pub shading: Option<ShadingArg>,

    /// Angle in degrees above which an edge stays sharp in smooth shading.
    #[arg(long, default_value_t = DEFAULT_CREASE, value_parser = angle, value_name = "DEG")]
    pub crease: f32,

    /// Light: headlight (from the eye), or a fixed world direction toward the light, x,y,z.
    #[arg(long, default_value = "headlight", value_parser = parse_light, value_name = "LIGHT")]
    pub light: Light,

    /// Specular highlight strength, 0 to 1 [default: the material's Ks, else 0].
    #[arg(long, value_parser = unit, value_name = "S")]
    pub specular: Option<f32>,

    /// Specular exponent: larger is a smaller, sharper highlight [default: the material's Ns, else 32].
    #[arg(long, value_parser = exponent, value_name = "N")]
    pub shininess: Option<f32>,

    /// Depth cue: darken with distance across the model (toward --background when given).
    #[arg(long)]
    pub fog: bool,

    /// Anti-aliasing: 1, 2 or 4 samples per pixel along each axis.
    #[arg(long, default_value_t = 1, value_parser = parse_aa, value_name = "N")]
    pub aa: u32,

    /// Threads to draw a big model with (4,096 faces or more), 1 to 256; the picture is
    /// the same with any number [default: as many as the machine runs at once in the
    /// viewer and recordings, 1 for one frame].
    #[arg(long, value_parser = parse_threads, value_name = "N")]
    pub threads: Option<u32>,

    /// A background colour, #rrggbb: painted behind the model, blended into smoothed edges.
    #[arg(long, value_parser = parse_colour, value_name = "#RRGGBB")]
    pub background: Option<Rgb>,

    /// Viewer: auto-spin speed in degrees per second; 0 starts still.
    #[arg(long, default_value_t = DEFAULT_SPIN, value_parser = finite, value_name = "DEG_PER_S")]
    pub spin: f32,

    /// Viewer: the most frames per second, 1 to 240.
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=240), value_name = "N")]
    pub fps: u32,

    /// Viewer: while moving, leave a cell alone while its colours are within N (0 to 255)
    /// per channel of what the screen shows (the still picture is always exact).
    #[arg(long, default_value_t = 0, value_name = "N")]
    pub tolerance: u8,

    /// Viewer: write at most this many bytes a second, for links the viewer cannot
    /// measure (a shared uplink) [default: as fast as the terminal answers].
    #[arg(long, value_parser = parse_rate, value_name = "BYTES_PER_S")]
    pub max_rate: Option<u64>,

    /// Viewer: auto gives up colour accuracy while moving when the link is slow (the
    /// still picture is always exact); exact never does, and lowers the frame rate instead.
    #[arg(long, value_enum, default_value_t = QualityArg::Auto, value_name = "MODE")]
    pub quality: QualityArg,

    /// Print the completion script for SHELL (bash, zsh, fish, elvish, powershell) and exit.
    #[arg(long, value_enum, value_name = "SHELL", exclusive = true)]
    pub completions: Option<clap_complete::Shell>,

    /// Print the manual page (roff, for `man -l -`) and exit.
    #[arg(long, exclusive = true)]
    pub man: bool,
}

/// The examples at the end of `--help`.
const EXAMPLES: &str = "Examples:
  tty3d teapot.obj                          spin a model (arrow keys turn it, ? lists the keys)
  tty3d Duck.glb --frame --size 80x24       one frame of a glTF model, to stdout
  tty3d part.stl --up z --shading smooth    a Z-up CAD part, standing, smooth-shaded
  tty3d cube --frame --color none > f.txt   a plain ASCII picture in a file
  ssh host tty3d scan.ply                   over SSH: the viewer fits its frames to the link
  tty3d --completions bash > ~/.local/share/bash-completion/completions/tty3d";

/// Writes the completion script for `shell` or the manual page, generated from the
/// arguments' definition, to `out`.
pub fn write_generated(
    shell: Option<clap_complete::Shell>,
    man: bool,
    out: &mut dyn std::io::Write,
) -> std::io::Result<()> {
    use clap::CommandFactory;
    let mut command = Args::command();
    if let Some(shell) = shell {
        clap_complete::generate(shell, &mut command, "tty3d", out);
    } else if man {
        clap_mangen::Man::new(command).render(out)?;
    }
    Ok(())
}

/// Whether a picture stays still (one frame) or turns (the viewer, a recording), for
/// [`Settings::camera`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// One frame: the view fills it.
    Still,
    /// A turn about the vertical axis: one distance all the way round.
    Turning,
}

/// `--up` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum UpArg {
    /// +Y up (the default; glTF's, and most OBJ files').
    Y,
    /// +Z up (most STL and CAD files).
    Z,
    /// −Y up.
    #[value(name = "-y")]
    NegY,
    /// −Z up.
    #[value(name = "-z")]
    NegZ,
    /// +X up.
    X,
    /// −X up.
    #[value(name = "-x")]
    NegX,
}

impl From<UpArg> for UpAxis {
    fn from(u: UpArg) -> UpAxis {
        match u {
            UpArg::Y => UpAxis::Y,
            UpArg::Z => UpAxis::Z,
            UpArg::NegY => UpAxis::NegY,
            UpArg::NegZ => UpAxis::NegZ,
            UpArg::X => UpAxis::X,
            UpArg::NegX => UpAxis::NegX,
        }
    }
}

/// `--quality` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum QualityArg {
    /// Fit moving frames to the link.
    Auto,
    /// Every frame exact.
    Exact,
}

/// The lowest `--max-rate`: below this not even the answer to a status report gets through
/// in a reasonable time.
const MIN_RATE: u64 = 100;

fn parse_rate(s: &str) -> Result<u64, String> {
    let bad =
        || format!("expected bytes a second, a whole number of at least {MIN_RATE}, found `{s}`");
    let v: u64 = s.parse().map_err(|_| bad())?;
    if v >= MIN_RATE { Ok(v) } else { Err(bad()) }
}

/// `--color` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ColorArg {
    /// From the environment and whether stdout is a terminal.
    Auto,
    /// 24-bit colour.
    Truecolor,
    /// The xterm 256-colour palette.
    #[value(name = "256")]
    C256,
    /// The 16 standard colours.
    #[value(name = "16")]
    C16,
    /// No colour, no escape sequence: an ASCII picture.
    None,
}

/// `--glyphs` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum GlyphArg {
    /// Half blocks.
    Half,
    /// Quadrant blocks.
    Quadrant,
    /// Sextants.
    Sextant,
    /// Braille dots.
    Braille,
    /// An ASCII ramp.
    Ascii,
}

impl From<GlyphArg> for GlyphSet {
    fn from(g: GlyphArg) -> GlyphSet {
        match g {
            GlyphArg::Half => GlyphSet::Half,
            GlyphArg::Quadrant => GlyphSet::Quadrant,
            GlyphArg::Sextant => GlyphSet::Sextant,
            GlyphArg::Braille => GlyphSet::Braille,
            GlyphArg::Ascii => GlyphSet::Ascii,
        }
    }
}

/// `--shading` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ShadingArg {
    /// One colour a face.
    Flat,
    /// Normals interpolated across faces.
    Smooth,
}

fn duration(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(v) if (0.0..=3600.0).contains(&v) => Ok(v),
        _ => Err(format!("expected seconds from 0 to 3600, found `{s}`")),
    }
}

fn angle(s: &str) -> Result<f32, String> {
    let v = number(s)?;
    if (0.0..=180.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("expected degrees from 0 to 180, found `{s}`"))
    }
}

fn unit(s: &str) -> Result<f32, String> {
    let v = number(s)?;
    if (0.0..=1.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("expected a number from 0 to 1, found `{s}`"))
    }
}

fn parse_aa(s: &str) -> Result<u32, String> {
    match s {
        "1" | "2" | "4" => Ok(s.parse().unwrap_or(1)),
        _ => Err(format!("expected 1, 2 or 4, found `{s}`")),
    }
}

fn parse_threads(s: &str) -> Result<u32, String> {
    s.parse::<u32>()
        .ok()
        .filter(|&n| tty3d::Threads::new(n).is_some())
        .ok_or_else(|| {
            format!(
                "expected a whole number of threads from 1 to {}, found `{s}`",
                tty3d::Threads::MAX
            )
        })
}

fn parse_light(s: &str) -> Result<Light, String> {
    if s == "headlight" {
        return Ok(Light::Headlight);
    }
    let bad = || format!("expected `headlight` or a direction x,y,z such as 1,2,1, found `{s}`");
    let v: Vec<f32> = s
        .split(',')
        .map(|p| number(p.trim()))
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    match v.as_slice() {
        &[x, y, z] if (x, y, z) != (0.0, 0.0, 0.0) => {
            Ok(Light::Direction(glam::Vec3::new(x, y, z).normalize()))
        }
        _ => Err(bad()),
    }
}

fn parse_colour(s: &str) -> Result<Rgb, String> {
    let hex = s.strip_prefix('#').unwrap_or(s);
    let bad = || format!("expected a colour as #rrggbb, found `{s}`");
    if hex.len() != 6 || !hex.chars().all(|c| c.is_ascii_hexdigit()) {
        return Err(bad());
    }
    let byte = |i: usize| u8::from_str_radix(&hex[i..i + 2], 16).map_err(|_| bad());
    Ok(Rgb::new(byte(0)?, byte(2)?, byte(4)?))
}

/// `--mode` values.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ModeArg {
    /// Filled faces, hidden surfaces removed.
    Solid,
    /// Edges only.
    Wireframe,
}

impl From<ModeArg> for Mode {
    fn from(m: ModeArg) -> Mode {
        match m {
            ModeArg::Solid => Mode::Solid,
            ModeArg::Wireframe => Mode::Wireframe,
        }
    }
}

/// A frame size in character cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Size {
    /// Columns: the image is this many pixels wide.
    pub cols: u32,
    /// Rows: the image is twice this many pixels tall.
    pub rows: u32,
}

impl Size {
    /// 80 × 24, when nothing else says.
    pub const DEFAULT: Size = Size { cols: 80, rows: 24 };
}

impl fmt::Display for Size {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}x{}", self.cols, self.rows)
    }
}

impl FromStr for Size {
    type Err = String;

    fn from_str(s: &str) -> Result<Size, String> {
        let bad =
            || format!("expected COLSxROWS such as 80x24, each from 1 to {MAX_CELLS}; found `{s}`");
        let (c, r) = s.split_once(['x', 'X']).ok_or_else(bad)?;
        let (cols, rows) = (
            c.parse::<u32>().map_err(|_| bad())?,
            r.parse::<u32>().map_err(|_| bad())?,
        );
        if !(1..=MAX_CELLS).contains(&cols) || !(1..=MAX_CELLS).contains(&rows) {
            return Err(bad());
        }
        Ok(Size { cols, rows })
    }
}

fn number(s: &str) -> Result<f32, String> {
    s.parse::<f32>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| format!("expected a finite number, found `{s}`"))
}

fn finite(s: &str) -> Result<f32, String> {
    number(s)
}

fn positive(s: &str) -> Result<f32, String> {
    let v = number(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("expected a distance greater than 0, found `{s}`"))
    }
}

fn exponent(s: &str) -> Result<f32, String> {
    let v = number(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("expected an exponent greater than 0, found `{s}`"))
    }
}

fn positive_ratio(s: &str) -> Result<f32, String> {
    let v = number(s)?;
    if v > 0.05 && v < 20.0 {
        Ok(v)
    } else {
        Err(format!("expected a ratio between 0.05 and 20, found `{s}`"))
    }
}

fn field_of_view(s: &str) -> Result<f32, String> {
    let v = number(s)?;
    if v > 0.0 && v < 180.0 {
        Ok(v)
    } else {
        Err(format!(
            "expected degrees strictly between 0 and 180, found `{s}`"
        ))
    }
}

/// The frame size: `--size`, else the terminal's when stdout is one, else `$COLUMNS` and
/// `$LINES` (each where set and valid), else 80x24.
pub fn resolve_size(
    given: Option<Size>,
    terminal: Option<(u16, u16)>,
    env: &impl Fn(&str) -> Option<String>,
) -> Size {
    if let Some(s) = given {
        return s;
    }
    if let Some((c, r)) = terminal.filter(|&(c, r)| c > 0 && r > 0) {
        return Size {
            cols: (c as u32).min(MAX_CELLS),
            rows: (r as u32).min(MAX_CELLS),
        };
    }
    let var = |name: &str| {
        env(name)
            .and_then(|v| v.trim().parse::<u32>().ok())
            .filter(|v| (1..=MAX_CELLS).contains(v))
    };
    // fzf tells its preview command the preview window's size.
    if let (Some(cols), Some(rows)) = (var("FZF_PREVIEW_COLUMNS"), var("FZF_PREVIEW_LINES")) {
        return Size { cols, rows };
    }
    Size {
        cols: var("COLUMNS").unwrap_or(Size::DEFAULT.cols),
        rows: var("LINES").unwrap_or(Size::DEFAULT.rows),
    }
}

/// The most the pixel buffers of a frame may take (framebuffer and supersampled samples;
/// the frame's text adds up to about 40 bytes a cell).
pub const MAX_BUFFER_BYTES: u64 = 1 << 30;

/// Flags that ask for more pixel buffers than [`MAX_BUFFER_BYTES`].
#[derive(Debug, thiserror::Error)]
#[error(
    "{cols}x{rows} cells in {glyphs} are {width}x{height} pixels{samples}: {need:.1} GiB of pixel buffers, more than the 1 GiB tty3d allows; lower --size{aa}{finer}"
)]
pub struct TooLarge {
    cols: u32,
    rows: u32,
    glyphs: &'static str,
    width: u32,
    height: u32,
    samples: String,
    need: f64,
    aa: &'static str,
    finer: &'static str,
}

/// What the terminal says of itself, as the binary finds it (a test gives its own).
#[derive(Clone, Copy, Debug, Default)]
pub struct TerminalInfo {
    /// Whether standard input is a terminal.
    pub stdin: bool,
    /// Whether standard output is a terminal.
    pub stdout: bool,
    /// Its size in cells, when stdout is one.
    pub size: Option<(u16, u16)>,
    /// A cell's height over its width, when it tells its size in pixels.
    pub cell_aspect: Option<f32>,
}

/// Everything the arguments, the environment and the terminal decide, resolved once;
/// the binary and the viewer read nothing else. Its inverse, [`Settings::command_line`],
/// is the one-frame command that draws a view as these settings would.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The arguments as given.
    pub args: Args,
    /// The viewer (stdin and stdout a terminal, no `--frame`), or one frame.
    pub interactive: bool,
    /// The frame's size in cells (the viewer's whole terminal, its status line included).
    pub size: Size,
    /// The colour depth, `auto` decided.
    pub depth: ColorDepth,
    /// Flat or smooth: given, else flat for one frame and smooth in the viewer.
    pub shading: ShadingArg,
    /// A cell's height over its width: given, else the viewer's terminal's, else 2.
    pub cell_aspect: f32,
}

impl Args {
    /// Every model named on the command line, in order.
    pub fn models(&self) -> Vec<&std::ffi::OsStr> {
        std::iter::once(self.model.as_os_str())
            .chain(self.more.iter().map(|m| m.as_os_str()))
            .collect()
    }
}

impl Settings {
    /// Resolves `args` with the environment (`env` reads a variable) and the terminal.
    pub fn resolve(
        args: &Args,
        terminal: &TerminalInfo,
        env: impl Fn(&str) -> Option<String>,
    ) -> Settings {
        let interactive = !args.frame && args.output.is_none() && terminal.stdout && terminal.stdin;
        let size = resolve_size(args.size, terminal.size.filter(|_| terminal.stdout), &env);
        let depth = match args.color {
            // A recording is played elsewhere: this terminal's colours do not decide it.
            ColorArg::Auto => ColorDepth::detect(&env, terminal.stdout && args.record.is_none()),
            ColorArg::Truecolor => ColorDepth::TrueColor,
            ColorArg::C256 => ColorDepth::Ansi256,
            ColorArg::C16 => ColorDepth::Ansi16,
            ColorArg::None => ColorDepth::None,
        };
        // Flat is the one-frame contract; the viewer looks better smooth.
        let shading = args
            .shading
            .unwrap_or(if interactive || args.record.is_some() {
                ShadingArg::Smooth
            } else {
                ShadingArg::Flat
            });
        // The shape given, else (in the viewer) the terminal's own.
        let measured = terminal.cell_aspect.filter(|_| interactive);
        let cell_aspect = args.cell_aspect.or(measured).unwrap_or(DEFAULT_CELL_ASPECT);
        Settings {
            args: args.clone(),
            interactive,
            size,
            depth,
            shading,
            cell_aspect,
        }
    }

    /// The colour depth as `--color` spells it (what `auto` chose, when it was `auto`).
    pub fn color(&self) -> ColorArg {
        match self.depth {
            ColorDepth::TrueColor => ColorArg::Truecolor,
            ColorDepth::Ansi256 => ColorArg::C256,
            ColorDepth::Ansi16 => ColorArg::C16,
            ColorDepth::None => ColorArg::None,
        }
    }

    /// How cells are made from pixels.
    pub fn encoding(&self) -> tty3d::Encoding {
        tty3d::Encoding::new(self.args.glyphs.into(), self.depth, self.args.dither)
    }

    /// A pixel's height over its width on screen.
    pub fn pixel_aspect(&self) -> f32 {
        GlyphSet::from(self.args.glyphs).pixel_aspect(self.cell_aspect)
    }

    /// The render options the settings ask for.
    pub fn render_options(&self) -> RenderOptions {
        let threads = self.args.threads.and_then(tty3d::Threads::new);
        self.options_but_threads()
            .with_threads(threads.unwrap_or_else(tty3d::Threads::available))
    }

    /// [`Settings::render_options`] for a single frame: one thread unless `--threads`
    /// asks for more (a frame is mostly its model's loading, and a preview pays for the
    /// CPU time of every file it shows). The machine's threads are not even asked for:
    /// on Linux that reads the process's cgroup files.
    pub fn one_frame_options(&self) -> RenderOptions {
        let threads = self.args.threads.and_then(tty3d::Threads::new);
        self.options_but_threads()
            .with_threads(threads.unwrap_or_default())
    }

    /// The render options but for their threads.
    fn options_but_threads(&self) -> RenderOptions {
        let a = &self.args;
        let shading = match self.shading {
            ShadingArg::Flat => Shading::Flat,
            ShadingArg::Smooth => Shading::Smooth,
        };
        let lighting = Lighting::default()
            .with_shading(shading)
            .with_light(a.light)
            .with_specular(a.specular)
            .with_shininess(a.shininess)
            .with_fog(if a.fog { 0.6 } else { 0.0 });
        RenderOptions::default()
            .with_mode(a.mode.into())
            .with_pixel_aspect(PixelAspect(self.pixel_aspect()))
            .with_lighting(lighting)
            .with_antialias(Antialias::new(a.aa).unwrap_or_default())
            .with_background(a.background)
            .with_textures(if a.no_textures {
                Textures::Off
            } else {
                Textures::On
            })
    }

    /// The camera for `mesh` (already fitted unless `--no-fit`) on an image of `pixels`
    /// (width, height): for one frame, the view that fills the image
    /// ([`Camera::filling`]); for a picture that turns (the viewer, a recording), the
    /// model's centre at the one distance that keeps it inside the image all the way
    /// round ([`Camera::turntable_distance`]). `--distance` wins, looking at the centre;
    /// `--no-fit` frames the sphere about the origin that holds the model.
    pub fn camera(&self, mesh: &Mesh, pixels: (u32, u32), motion: Motion) -> Camera {
        let a = &self.args;
        let base = Camera {
            target: glam::Vec3::ZERO,
            distance: 1.0,
            yaw: a.yaw,
            pitch: a.pitch,
            fov: a.fov,
        };
        self.camera_from(base, mesh, pixels, motion)
    }

    /// [`Settings::camera`] looking as `view` does (its yaw, pitch and field of view).
    pub fn camera_from(
        &self,
        view: Camera,
        mesh: &Mesh,
        pixels: (u32, u32),
        motion: Motion,
    ) -> Camera {
        let a = &self.args;
        let base = Camera {
            target: glam::Vec3::ZERO,
            distance: 1.0,
            ..view
        };
        let sphere = |radius: f32| {
            Camera::framing_distance_for_aspect(
                radius,
                base.fov,
                pixels.0,
                pixels.1,
                self.pixel_aspect(),
            )
        };
        if let Some(distance) = a.distance {
            return Camera { distance, ..base };
        }
        if a.no_fit {
            let distance = sphere(mesh.radius_about(glam::Vec3::ZERO));
            return Camera { distance, ..base };
        }
        let up = UpAxis::from(a.up).to_world();
        let aspect = self.pixel_aspect();
        match motion {
            Motion::Still => base.filling(mesh.positions(), up, pixels, aspect),
            Motion::Turning => base
                .turntable_distance(mesh.positions(), up, pixels, aspect)
                .map(|distance| Camera { distance, ..base }),
        }
        .unwrap_or(Camera {
            distance: sphere(1.0),
            ..base
        })
    }

    /// Refuses, before anything is allocated, a frame whose pixel buffers would take more
    /// than [`MAX_BUFFER_BYTES`] (`--size 4096x4096 --glyphs braille --aa 4` would take 17 GiB).
    pub fn check_buffers(&self) -> Result<(), TooLarge> {
        let (args, size) = (&self.args, self.size);
        let encoding = self.encoding();
        let (width, height) = encoding.pixels_for(size.cols, size.rows);
        let aa = Antialias::new(args.aa).unwrap_or_default();
        let need = tty3d::Renderer::buffer_bytes(width, height, aa);
        if need <= MAX_BUFFER_BYTES {
            return Ok(());
        }
        let k = aa.get();
        Err(TooLarge {
            cols: size.cols,
            rows: size.rows,
            glyphs: match args.glyphs {
                GlyphArg::Half => "half blocks",
                GlyphArg::Quadrant => "quadrants",
                GlyphArg::Sextant => "sextants",
                GlyphArg::Braille => "braille",
                GlyphArg::Ascii => "ascii",
            },
            width,
            height,
            samples: if k > 1 {
                format!(", {} samples each (--aa {k})", k * k)
            } else {
                String::new()
            },
            need: need as f64 / (1u64 << 30) as f64,
            aa: if k > 1 { ", --aa" } else { "" },
            finer: if encoding.glyphs() != GlyphSet::Half {
                " or choose coarser --glyphs"
            } else {
                ""
            },
        })
    }

    /// The one-frame command that draws `view` as these settings do, every word quoted
    /// for a shell (`#` would start a comment, a space split a name), the flags' values
    /// spelled as the command line takes them.
    pub fn command_line(&self, view: &Shown) -> String {
        self.command_line_for(&self.args.model, view)
    }

    /// [`Settings::command_line`] for `model`, one of the command line's models.
    pub fn command_line_for(&self, model: &std::ffi::OsStr, view: &Shown) -> String {
        let (a, c) = (&self.args, &view.camera);
        let mut words: Vec<String> = vec!["tty3d".into(), model.to_string_lossy().into_owned()];
        let mut flag = |name: &str, value: Option<String>| {
            words.push(format!("--{name}"));
            words.extend(value);
        };
        let mode = match view.mode {
            Mode::Solid => ModeArg::Solid,
            Mode::Wireframe => ModeArg::Wireframe,
        };
        flag("frame", None);
        flag(
            "size",
            Some(format!("{}x{}", view.cols.max(1), view.rows.max(1))),
        );
        flag("yaw", Some(c.yaw.to_string()));
        flag("pitch", Some(c.pitch.to_string()));
        flag("distance", Some(c.distance.to_string()));
        flag("fov", Some(c.fov.to_string()));
        flag("mode", Some(value_name(mode)));
        flag("glyphs", Some(value_name(a.glyphs)));
        flag("color", Some(value_name(self.color())));
        flag("shading", Some(value_name(self.shading)));
        if self.shading == ShadingArg::Smooth && a.crease != DEFAULT_CREASE {
            flag("crease", Some(a.crease.to_string()));
        }
        if let Light::Direction(d) = a.light {
            flag("light", Some(format!("{},{},{}", d.x, d.y, d.z)));
        }
        if let Some(s) = a.specular {
            flag("specular", Some(s.to_string()));
        }
        if let Some(n) = a.shininess {
            flag("shininess", Some(n.to_string()));
        }
        if a.fog {
            flag("fog", None);
        }
        if a.aa > 1 {
            flag("aa", Some(a.aa.to_string()));
        }
        if let Some(bg) = a.background {
            flag("background", Some(bg.to_string()));
        }
        if self.cell_aspect != DEFAULT_CELL_ASPECT {
            flag("cell-aspect", Some(self.cell_aspect.to_string()));
        }
        if a.dither {
            flag("dither", None);
        }
        if a.no_fit {
            flag("no-fit", None);
        }
        if view.up != UpAxis::Y {
            flag("up", Some(view.up.name().to_string()));
        }
        if a.no_textures {
            flag("no-textures", None);
        }
        if let Some(rate) = a.max_rate {
            flag("max-rate", Some(rate.to_string()));
        }
        if a.quality == QualityArg::Exact {
            flag("quality", Some(value_name(QualityArg::Exact)));
        }
        words
            .iter()
            .map(|w| shell_quote(w))
            .collect::<Vec<_>>()
            .join(" ")
    }
}

/// A view on screen, for [`Settings::command_line`]: the camera, the mode (`w` changes
/// it), and the picture's size in cells.
#[derive(Clone, Copy, Debug)]
pub struct Shown {
    /// The camera.
    pub camera: Camera,
    /// Solid or wireframe.
    pub mode: Mode,
    /// The model's up axis (`u` changes it).
    pub up: UpAxis,
    /// Columns of the picture.
    pub cols: u16,
    /// Rows of the picture (the status line not counted).
    pub rows: u16,
}

/// A value as the command line spells it.
pub fn value_name(v: impl ValueEnum) -> String {
    v.to_possible_value()
        .map(|p| p.get_name().to_string())
        .unwrap_or_default()
}

/// `s` as one shell word: as it is when plain, else in single quotes.
pub fn shell_quote(s: &str) -> String {
    let plain = !s.is_empty()
        && s.chars()
            .all(|c| c.is_ascii_alphanumeric() || "_./-+:@%,".contains(c));
    if plain {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shell_words_are_quoted_only_when_needed() {
        assert_eq!(shell_quote("models/cube.obj"), "models/cube.obj");
        assert_eq!(shell_quote("#102030"), "'#102030'");
        assert_eq!(shell_quote("-0.5,1,2"), "-0.5,1,2");
        assert_eq!(shell_quote("my model.obj"), "'my model.obj'");
        assert_eq!(shell_quote("it's.obj"), "'it'\\''s.obj'");
    }

    #[test]
    fn sizes_parse_and_bad_ones_say_what_is_expected() {
        assert_eq!("80x24".parse::<Size>(), Ok(Size { cols: 80, rows: 24 }));
        assert_eq!("7X3".parse::<Size>(), Ok(Size { cols: 7, rows: 3 }));
        for bad in ["0x24", "80x0", "80", "x", "80x24x1", "-1x5", "9999x10", ""] {
            let e = bad.parse::<Size>().unwrap_err();
            assert!(e.starts_with("expected COLSxROWS"), "{bad}: {e}");
        }
    }

    #[test]
    fn lights_colours_and_sample_counts_parse() {
        assert_eq!(parse_light("headlight"), Ok(Light::Headlight));
        assert_eq!(parse_light("0,2,0"), Ok(Light::Direction(glam::Vec3::Y)));
        assert!(parse_light("0,0,0").is_err());
        assert!(parse_light("1,2").is_err());
        assert_eq!(parse_colour("#10ff0a"), Ok(Rgb::new(16, 255, 10)));
        assert!(parse_colour("#10ff0").is_err());
        assert!(parse_colour("red").is_err());
        assert_eq!(parse_aa("4"), Ok(4));
        assert!(parse_aa("3").is_err());
        assert!(unit("1.5").is_err());
        assert_eq!(parse_rate("65536"), Ok(65536));
        for bad in ["0", "99", "-5", "1e5", "64k", ""] {
            assert!(
                parse_rate(bad)
                    .unwrap_err()
                    .starts_with("expected bytes a second"),
                "{bad}"
            );
        }
    }

    #[test]
    fn numbers_are_validated() {
        assert_eq!(field_of_view("60"), Ok(60.0));
        assert!(field_of_view("0").is_err());
        assert!(field_of_view("180").is_err());
        assert!(field_of_view("nan").is_err());
        assert!(positive("0").is_err());
        assert!(positive("-2").is_err());
        assert!(positive("inf").is_err());
        assert_eq!(finite("-30"), Ok(-30.0));
        // Regression: `--shininess 0` said "expected a distance".
        assert_eq!(
            exponent("0"),
            Err("expected an exponent greater than 0, found `0`".into())
        );
    }

    #[test]
    fn size_comes_from_the_flag_then_the_terminal_then_the_environment() {
        let env = |k: &str| match k {
            "COLUMNS" => Some("100".to_string()),
            "LINES" => Some("junk".to_string()),
            _ => None,
        };
        let given = Some(Size { cols: 5, rows: 6 });
        assert_eq!(
            resolve_size(given, Some((90, 30)), &env),
            Size { cols: 5, rows: 6 }
        );
        assert_eq!(
            resolve_size(None, Some((90, 30)), &env),
            Size { cols: 90, rows: 30 }
        );
        assert_eq!(
            resolve_size(None, None, &env),
            Size {
                cols: 100,
                rows: 24
            }
        );
        assert_eq!(resolve_size(None, None, &|_| None), Size::DEFAULT);
        // In fzf's preview window: its size, before $COLUMNS and $LINES.
        let fzf = |k: &str| match k {
            "FZF_PREVIEW_COLUMNS" => Some("57".to_string()),
            "FZF_PREVIEW_LINES" => Some("20".to_string()),
            _ => env(k),
        };
        assert_eq!(resolve_size(None, None, &fzf), Size { cols: 57, rows: 20 });
    }
    fn settings(argv: &[&str], terminal: TerminalInfo, env: &[(&str, &str)]) -> Settings {
        let args =
            Args::try_parse_from(std::iter::once("tty3d").chain(argv.iter().copied())).unwrap();
        Settings::resolve(&args, &terminal, |k| {
            env.iter()
                .find(|(name, _)| *name == k)
                .map(|(_, v)| v.to_string())
        })
    }

    const TTY: TerminalInfo = TerminalInfo {
        stdin: true,
        stdout: true,
        size: Some((120, 40)),
        cell_aspect: Some(2.5),
    };

    /// Regression: one frame took the machine's thread count (main asked for the
    /// viewer's options), costing a preview CPU time for nothing.
    #[test]
    fn one_frame_takes_one_thread_unless_asked() {
        let one = tty3d::Threads::default();
        let s = settings(&["--frame"], TTY, &[]);
        assert_eq!(s.one_frame_options().threads, one);
        assert_eq!(s.render_options().threads, tty3d::Threads::available());
        let s = settings(&["--frame", "--threads", "3"], TTY, &[]);
        assert_eq!(
            s.one_frame_options().threads,
            tty3d::Threads::new(3).unwrap()
        );
    }

    #[test]
    fn settings_are_resolved_from_arguments_environment_and_terminal() {
        let s = settings(&[], TTY, &[("COLORTERM", "truecolor")]);
        assert!(s.interactive);
        assert_eq!(
            (s.size, s.depth, s.shading, s.cell_aspect),
            (
                Size {
                    cols: 120,
                    rows: 40
                },
                ColorDepth::TrueColor,
                ShadingArg::Smooth,
                2.5
            )
        );
        // One frame: flat, the default cell shape whatever the terminal measures.
        let s = settings(&["--frame"], TTY, &[("TERM", "xterm-256color")]);
        assert!(!s.interactive);
        assert_eq!(
            (s.depth, s.shading, s.cell_aspect),
            (ColorDepth::Ansi256, ShadingArg::Flat, 2.0)
        );
        // Off a terminal: its size is not asked, truecolor into a file.
        let pipe = TerminalInfo {
            stdout: false,
            ..TTY
        };
        let s = settings(&[], pipe, &[("COLUMNS", "30")]);
        assert_eq!(
            (s.interactive, s.size.cols, s.depth),
            (false, 30, ColorDepth::TrueColor)
        );
    }

    /// The command a view prints is read back as the same settings for that view: the
    /// inverse of resolving, every value spelled as the command line takes it.
    #[test]
    fn the_command_line_is_the_inverse_of_resolving() {
        for argv in [
            &["cube"][..],
            &[
                "my model.obj",
                "--glyphs",
                "sextant",
                "--color",
                "256",
                "--dither",
                "--crease",
                "12",
            ],
            &[
                "torus",
                "--background",
                "#102030",
                "--aa",
                "4",
                "--light",
                "0,1,0",
                "--specular",
                "0.5",
                "--shininess",
                "9",
                "--fog",
            ],
            &[
                "sphere",
                "--no-fit",
                "--cell-aspect",
                "1.5",
                "--max-rate",
                "20000",
                "--quality",
                "exact",
                "--shading",
                "flat",
                "--no-textures",
            ],
        ] {
            let s = settings(argv, TTY, &[]);
            let shown = Shown {
                camera: Camera {
                    yaw: -12.5,
                    pitch: 33.0,
                    distance: 3.25,
                    fov: 40.0,
                    ..Camera::default()
                },
                mode: Mode::Wireframe,
                up: UpAxis::NegZ,
                cols: 70,
                rows: 21,
            };
            let line = s.command_line(&shown);
            let words = shell_words(&line);
            let back = settings(
                &words.iter().skip(1).map(String::as_str).collect::<Vec<_>>(),
                TTY,
                &[],
            );
            assert!(!back.interactive, "{line}");
            assert_eq!(back.size, Size { cols: 70, rows: 21 });
            assert_eq!(
                (back.depth, back.shading, back.cell_aspect),
                (s.depth, s.shading, s.cell_aspect),
                "{line}"
            );
            assert_eq!(
                back.render_options(),
                s.render_options().with_mode(Mode::Wireframe),
                "{line}"
            );
            let (a, b) = (&back.args, &s.args);
            assert_eq!(
                (a.yaw, a.pitch, a.distance, a.fov, a.up),
                (-12.5, 33.0, Some(3.25), 40.0, UpArg::NegZ)
            );
            assert_eq!(
                (
                    &a.model, a.glyphs, a.dither, a.no_fit, a.max_rate, a.quality
                ),
                (
                    &b.model, b.glyphs, b.dither, b.no_fit, b.max_rate, b.quality
                ),
                "{line}"
            );
        }
    }

    /// A shell's reading of a line of plain and single-quoted words.
    fn shell_words(line: &str) -> Vec<String> {
        let (mut words, mut word, mut quoted, mut any) = (Vec::new(), String::new(), false, false);
        for ch in line.chars() {
            match ch {
                '\'' => {
                    quoted = !quoted;
                    any = true;
                }
                ' ' if !quoted => {
                    if any {
                        words.push(std::mem::take(&mut word));
                    }
                    any = false;
                }
                c => {
                    word.push(c);
                    any = true;
                }
            }
        }
        if any {
            words.push(word);
        }
        words
    }
}
