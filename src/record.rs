//! `--record FILE.cast`: a turntable as an asciicast v2 recording (the format asciinema
//! plays and embeds in web pages), made without a terminal by the viewer's own diff
//! encoder, so that each frame is only the cells that changed.
//!
//! The file is a JSON header line, then one line per frame: `[time, "o", text]`, times
//! in seconds from the start. The last frame is the exact picture of the last angle: the
//! header's `command` is the `--frame` command that draws it.

use std::fmt::Write as _;

use glam::Mat4;
use tty3d::{Camera, Mesh, Presenter, Quality, RenderOptions};

/// The frames of a turntable: the camera turning by `spin` degrees a second from `camera`
/// for `duration` seconds at `fps` frames a second, the last at `duration` itself.
pub fn frame_times(duration: f32, fps: u32) -> Vec<f64> {
    let duration = duration as f64;
    let step = 1.0 / fps.max(1) as f64;
    let n = (duration / step).floor() as u64;
    let mut times: Vec<f64> = (0..=n).map(|k| k as f64 * step).collect();
    // The last whole step may fall on the end, or a rounding error short of it.
    times.retain(|&t| t < duration - step * 1e-3);
    times.push(duration);
    times
}

/// What a recording needs besides the mesh.
pub struct Turntable<'a> {
    /// The camera at time 0.
    pub camera: Camera,
    /// Degrees of yaw a second.
    pub spin: f32,
    /// Seconds.
    pub duration: f32,
    /// Frames a second.
    pub fps: u32,
    /// The model's placement (its up axis).
    pub transform: Mat4,
    /// How it is drawn.
    pub options: RenderOptions,
    /// The picture's size in cells.
    pub size: (u16, u16),
    /// The recording's title.
    pub title: &'a str,
    /// The one-frame command that draws the last frame, for the header's `command`.
    pub last_frame_command: &'a str,
}

/// The recording of `mesh` on `turntable`, drawn by `presenter`.
pub fn record(mesh: &Mesh, turntable: &Turntable, presenter: &mut Presenter) -> String {
    let (cols, rows) = turntable.size;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{{\"version\": 2, \"width\": {cols}, \"height\": {rows}, \"title\": {}, \"command\": {}, \"env\": {{\"TERM\": \"xterm-256color\"}}}}",
        json_string(turntable.title),
        json_string(turntable.last_frame_command)
    );
    let mut bytes = Vec::new();
    let times = frame_times(turntable.duration, turntable.fps);
    let last = times.len() - 1;
    for (k, &t) in times.iter().enumerate() {
        let mut camera = turntable.camera;
        camera.yaw = yaw_at(turntable.camera.yaw, turntable.spin, t);
        presenter.render_scene(
            &[(mesh, turntable.transform)],
            &camera,
            &turntable.options,
            (cols, rows),
            rows,
        );
        bytes.clear();
        presenter.plan(Quality::EXACT, &mut bytes);
        presenter.commit();
        if k == last {
            bytes.extend_from_slice(b"\x1b[?25h"); // the cursor back, for what follows
        }
        let text = String::from_utf8_lossy(&bytes);
        let _ = writeln!(out, "[{t:.6}, \"o\", {}]", json_string(&text));
    }
    out
}

/// The yaw `t` seconds into a turn from `yaw0` at `spin` degrees a second, in (−180, 180].
pub fn yaw_at(yaw0: f32, spin: f32, t: f64) -> f32 {
    let y = (yaw0 as f64 + spin as f64 * t).rem_euclid(360.0);
    (if y > 180.0 { y - 360.0 } else { y }) as f32
}

/// `s` as a JSON string: quotes, backslashes and control characters escaped.
fn json_string(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 || c == '\u{7f}' => {
                let _ = write!(out, "\\u{:04x}", c as u32);
            }
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_run_from_zero_to_the_end_at_the_frame_rate() {
        assert_eq!(frame_times(1.0, 4), [0.0, 0.25, 0.5, 0.75, 1.0]);
        assert_eq!(frame_times(0.3, 10).len(), 4);
        assert_eq!(*frame_times(0.3, 10).last().unwrap(), 0.30000001192092896);
        assert_eq!(frame_times(0.0, 30), [0.0]);
    }

    #[test]
    fn json_strings_escape_what_json_asks() {
        assert_eq!(
            json_string("a\"b\\c\x1b[0m\n▀"),
            "\"a\\\"b\\\\c\\u001b[0m\\n▀\""
        );
    }

    #[test]
    fn the_yaw_wraps_like_the_viewers() {
        assert_eq!(yaw_at(170.0, 20.0, 1.0), -170.0);
        assert_eq!(yaw_at(35.0, 20.0, 0.0), 35.0);
    }
}
