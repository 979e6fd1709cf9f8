//! The usual command lines, read without clap.
//!
//! Building clap's parser for tty3d's arguments (each [`Args`] field an `Arg` with its
//! help, its default parsed again, every argument matched by id) costs a one-frame run
//! 0.12–0.16 ms of CPU: a sixth of the cube's whole process, paid by every preview a
//! file manager or fzf starts. [`parse`] reads the forms people and scripts write (a model,
//! long options with their values after a space or `=`, `-o FILE`) with the same value
//! parsers clap is given, and gives up on anything else: `--help`, `--version`, an error
//! of any kind, `--`, short options but `-o`, an option given twice, and the few options
//! that other options require or exclude ([`LEFT_TO_CLAP`]). clap then parses the whole
//! command line, so it stays the one definition of the arguments, their help, their
//! errors, the completions and the manual page; the tests hold this reader to clap's
//! result on every command line it accepts (see the tests below).

use std::ffi::OsString;
use std::path::PathBuf;

use clap::ValueEnum;

use super::{Args, ColorArg, DEFAULT_CREASE, DEFAULT_SPIN, GlyphArg, ModeArg, QualityArg, UpArg};
use tty3d::{Camera, Light};

/// The long options [`parse`] leaves to clap: help and version, and those tied to others
/// by `requires`, `conflicts_with` or `exclusive`.
const LEFT_TO_CLAP: &[&str] = &[
    "help",
    "version",
    "record",
    "duration",
    "completions",
    "man",
];

/// The arguments `args` (the program's name not among them) as clap would parse them,
/// or `None` where the command line is not one of the usual forms (see the module's
/// note), clap's to parse.
pub fn parse(args: impl IntoIterator<Item = OsString>) -> Option<Args> {
    let args: Vec<OsString> = args.into_iter().collect();
    let mut parsed = defaults();
    let mut positional = 0;
    let mut seen: Vec<&str> = Vec::new();
    let mut k = 0;
    while k < args.len() {
        let token = &args[k];
        k += 1;
        let bytes = token.as_encoded_bytes();
        if bytes == b"-" || !bytes.starts_with(b"-") {
            // A positional argument: the model, then more models.
            if positional == 0 {
                parsed.model = token.clone();
            } else {
                parsed.more.push(token.clone());
            }
            positional += 1;
            continue;
        }
        let text = token.to_str()?;
        let (name, inline) = match text.strip_prefix("--") {
            Some(long) => match long.split_once('=') {
                Some((name, value)) => (name, Some(OsString::from(value))),
                None => (long, None),
            },
            None if text == "-o" => ("output", None),
            None => return None,
        };
        if name.is_empty() || seen.contains(&name) || LEFT_TO_CLAP.contains(&name) {
            return None; // `--`, an option given twice, or one for clap
        }
        seen.push(name);
        if let Some(flag) = flag(&mut parsed, name) {
            if inline.is_some() {
                return None; // `--frame=…`: clap's error
            }
            *flag = true;
            continue;
        }
        // The option's value: after `=`, else the next argument. That one may not start
        // with a hyphen (clap would take it for an option) unless it is a negative number
        // or `--up`'s, which takes hyphens.
        let value = match inline {
            Some(value) => value,
            None => {
                let next = args.get(k)?;
                let hyphen = next.as_encoded_bytes().starts_with(b"-");
                if hyphen && name != "up" && !negative_number(next.to_str()?) {
                    return None;
                }
                k += 1;
                next.clone()
            }
        };
        set(&mut parsed, name, value)?;
    }
    Some(parsed)
}

/// The boolean flag `--name` of `args`, if it is one.
fn flag<'a>(args: &'a mut Args, name: &str) -> Option<&'a mut bool> {
    Some(match name {
        "frame" => &mut args.frame,
        "no-fit" => &mut args.no_fit,
        "no-textures" => &mut args.no_textures,
        "dither" => &mut args.dither,
        "fog" => &mut args.fog,
        _ => return None,
    })
}

/// Sets the option `--name` of `args` to `value` by the option's own parser; `None` for
/// an option left to clap or a value it would refuse.
fn set(args: &mut Args, name: &str, value: OsString) -> Option<()> {
    if name == "output" {
        if value.is_empty() {
            return None; // clap's path parser refuses an empty path
        }
        args.output = Some(PathBuf::from(value));
        return Some(());
    }
    let v = value.to_str()?;
    match name {
        "size" => args.size = Some(v.parse().ok()?),
        "yaw" => args.yaw = super::finite(v).ok()?,
        "pitch" => args.pitch = super::finite(v).ok()?,
        "distance" => args.distance = Some(super::positive(v).ok()?),
        "fov" => args.fov = super::field_of_view(v).ok()?,
        "up" => args.up = choice(v)?,
        "mode" => args.mode = choice(v)?,
        "color" => args.color = choice(v)?,
        "glyphs" => args.glyphs = choice(v)?,
        "cell-aspect" => args.cell_aspect = Some(super::positive_ratio(v).ok()?),
        "shading" => args.shading = Some(choice(v)?),
        "crease" => args.crease = super::angle(v).ok()?,
        "light" => args.light = super::parse_light(v).ok()?,
        "specular" => args.specular = Some(super::unit(v).ok()?),
        "shininess" => args.shininess = Some(super::exponent(v).ok()?),
        "aa" => args.aa = super::parse_aa(v).ok()?,
        "threads" => args.threads = Some(super::parse_threads(v).ok()?),
        "background" => args.background = Some(super::parse_colour(v).ok()?),
        "spin" => args.spin = super::finite(v).ok()?,
        "fps" => args.fps = v.parse().ok().filter(|n| (1..=240).contains(n))?,
        "tolerance" => args.tolerance = v.parse().ok()?,
        "max-rate" => args.max_rate = Some(super::parse_rate(v).ok()?),
        "quality" => args.quality = choice(v)?,
        _ => return None,
    }
    Some(())
}

/// A value of one of the arguments' enums, spelt exactly as clap accepts it.
fn choice<T: ValueEnum>(v: &str) -> Option<T> {
    T::from_str(v, false).ok()
}

/// Whether `s` is a negative number that clap takes as a value rather than an option
/// (the command allows negative numbers): a hyphen, digits, and a decimal part or none.
fn negative_number(s: &str) -> bool {
    let Some(rest) = s.strip_prefix('-') else {
        return false;
    };
    let (whole, fraction) = rest.split_once('.').unwrap_or((rest, "0"));
    let digits = |d: &str| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit());
    digits(whole) && digits(fraction)
}

/// The arguments when none is given: the defaults clap's definition gives each field.
fn defaults() -> Args {
    Args {
        model: OsString::from("cube"),
        more: Vec::new(),
        frame: false,
        output: None,
        record: None,
        duration: None,
        size: None,
        yaw: Camera::DEFAULT_YAW,
        pitch: Camera::DEFAULT_PITCH,
        distance: None,
        fov: Camera::DEFAULT_FOV,
        no_fit: false,
        up: UpArg::Y,
        no_textures: false,
        mode: ModeArg::Solid,
        color: ColorArg::Auto,
        glyphs: GlyphArg::Half,
        dither: false,
        cell_aspect: None,
        shading: None,
        crease: DEFAULT_CREASE,
        light: Light::Headlight,
        specular: None,
        shininess: None,
        fog: false,
        aa: 1,
        threads: None,
        background: None,
        spin: DEFAULT_SPIN,
        fps: 30,
        tolerance: 0,
        max_rate: None,
        quality: QualityArg::Auto,
        completions: None,
        man: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::{CommandFactory, Parser};
    use proptest::prelude::*;

    /// clap's reading of `args`, as `Debug` text (every field), or `None` for its error.
    fn by_clap(args: &[OsString]) -> Option<String> {
        let argv = std::iter::once(OsString::from("tty3d")).chain(args.iter().cloned());
        Args::try_parse_from(argv).ok().map(|a| format!("{a:?}"))
    }

    fn words(line: &str) -> Vec<OsString> {
        line.split_whitespace().map(OsString::from).collect()
    }

    /// A value each option this reader takes accepts (`None` for a flag).
    const SAMPLES: &[(&str, Option<&str>)] = &[
        ("frame", None),
        ("output", Some("f.txt")),
        ("size", Some("80x24")),
        ("yaw", Some("-45")),
        ("pitch", Some("12.5")),
        ("distance", Some("3")),
        ("fov", Some("60")),
        ("no-fit", None),
        ("up", Some("-z")),
        ("no-textures", None),
        ("mode", Some("wireframe")),
        ("color", Some("256")),
        ("glyphs", Some("braille")),
        ("dither", None),
        ("cell-aspect", Some("2.2")),
        ("shading", Some("smooth")),
        ("crease", Some("30")),
        ("light", Some("1,2,1")),
        ("specular", Some("0.5")),
        ("shininess", Some("16")),
        ("fog", None),
        ("aa", Some("2")),
        ("threads", Some("3")),
        ("background", Some("#203040")),
        ("spin", Some("-10")),
        ("fps", Some("24")),
        ("tolerance", Some("4")),
        ("max-rate", Some("65536")),
        ("quality", Some("exact")),
    ];

    #[test]
    fn every_option_of_clap_is_read_here_or_left_to_it() {
        let command = Args::command();
        for arg in command.get_arguments() {
            let Some(long) = arg.get_long() else {
                continue; // the positional models
            };
            if LEFT_TO_CLAP.contains(&long) {
                continue;
            }
            let Some(&(_, sample)) = SAMPLES.iter().find(|(name, _)| *name == long) else {
                panic!("--{long} is neither read by `quick::parse` nor left to clap");
            };
            let mut line = vec![OsString::from(format!("--{long}"))];
            line.extend(sample.map(OsString::from));
            let parsed = parse(line.clone()).map(|a| format!("{a:?}"));
            assert!(parsed.is_some(), "--{long} {sample:?} was left to clap");
            assert_eq!(parsed, by_clap(&line), "--{long} {sample:?}");
            // And after `=`, for an option with a value.
            if let Some(value) = sample {
                let line = vec![OsString::from(format!("--{long}={value}"))];
                assert_eq!(
                    parse(line.clone()).map(|a| format!("{a:?}")),
                    by_clap(&line)
                );
            }
        }
    }

    #[test]
    fn the_usual_command_lines_are_read_as_clap_reads_them() {
        for line in [
            "",
            "teapot.obj",
            "cube --frame --size 160x48",
            "Duck.glb --frame --size 80x24",
            "part.stl --up z --shading smooth",
            "cube --frame --color none",
            "scan.ply --max-rate 20000 --quality auto",
            "a.obj b.stl c.ply --frame --size 40x12",
            "--frame bunny.obj -o out.png --yaw -30 --pitch=-10.5 --up -y",
            "- --frame",
            "cube --glyphs sextant --dither --color 16 --aa 4 --threads 1",
            "sphere --light=0,1,0 --specular 0.4 --shininess 32 --fog --background 102030",
        ] {
            let args = words(line);
            let parsed = parse(args.clone()).map(|a| format!("{a:?}"));
            assert!(parsed.is_some(), "`{line}` was left to clap");
            assert_eq!(parsed, by_clap(&args), "`{line}`");
        }
    }

    #[test]
    fn help_the_version_errors_and_the_rarer_forms_are_left_to_clap() {
        for line in [
            "--help",
            "-h",
            "-V",
            "--version",
            "cube --frame --frame",
            "--size 0x0",
            "--size",
            "--frobnicate",
            "-x",
            "-- cube",
            "--frame=true",
            "--record a.cast --duration 3",
            "--completions bash",
            "--man",
            "--yaw --frame",
            "--yaw nan",
            "--color TRUECOLOR",
            "-ofile.txt",
        ] {
            assert!(parse(words(line)).is_none(), "`{line}` was read here");
        }
        assert!(parse([OsString::from("--output="), OsString::from("cube")]).is_none());
    }

    #[cfg(unix)]
    #[test]
    fn a_model_named_by_bytes_that_are_not_utf8_is_read_as_clap_reads_it() {
        use std::os::unix::ffi::OsStringExt;
        let args = vec![OsString::from_vec(b"m\xff.obj".to_vec()), "--frame".into()];
        let parsed = parse(args.clone()).map(|a| format!("{a:?}"));
        assert!(parsed.is_some());
        assert_eq!(parsed, by_clap(&args));
    }

    /// Words of command lines: options (clap's, a few it does not have, short ones), and
    /// values that each parser accepts or refuses.
    fn word() -> impl Strategy<Value = String> {
        let names: Vec<String> = Args::command()
            .get_arguments()
            .filter_map(|a| a.get_long().map(str::to_string))
            .chain(["help", "version", "bogus", "no", ""].map(String::from))
            .collect();
        let values = [
            "80x24",
            "0x0",
            "4097x2",
            "30",
            "-30",
            "-2.5",
            "+5",
            "-0",
            "0",
            "1",
            "2",
            "3",
            "4",
            "180",
            "240",
            "241",
            "1e3",
            "nan",
            "inf",
            "",
            "z",
            "-z",
            "-y",
            "x",
            "solid",
            "wireframe",
            "truecolor",
            "256",
            "none",
            "half",
            "braille",
            "flat",
            "smooth",
            "headlight",
            "1,2,1",
            "0,0,0",
            "#ff8000",
            "ff8000",
            "65536",
            "99",
            "exact",
            "auto",
            "bash",
            "f.txt",
            "a.obj",
            "-",
            "--",
            "-o",
            "-h",
            "-V",
            "-x",
            "x=y",
            "0.05",
            "20",
        ]
        .map(String::from);
        let name = proptest::sample::select(names);
        let value = proptest::sample::select(values.to_vec());
        prop_oneof![
            name.clone().prop_map(|n| format!("--{n}")),
            (name, value.clone()).prop_map(|(n, v)| format!("--{n}={v}")),
            value,
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(2_000))]

        /// Whatever this reader accepts, clap accepts and reads the same, field by field.
        #[test]
        fn what_is_read_here_clap_reads_the_same(line in prop::collection::vec(word(), 0..7)) {
            let args: Vec<OsString> = line.iter().map(OsString::from).collect();
            if let Some(parsed) = parse(args.clone()) {
                prop_assert_eq!(Some(format!("{parsed:?}")), by_clap(&args), "{:?}", line);
            }
        }
    }
}
