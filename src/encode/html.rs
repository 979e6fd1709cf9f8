//! A picture of cells as an HTML page: the characters in a `<pre>`, their colours as
//! inline styles, runs of one style in one `<span>`, for a web page or a README.

use std::fmt::Write as _;

use crate::encode::{Cell, CellGrid};
use crate::framebuffer::Rgb;

/// The cells of `grid` as a complete HTML page titled `title`: a `<pre>` of one line per
/// row, each run of cells in the same colours one `<span>` (no style where a cell shows
/// the terminal's own colours, so the page's background shows through).
pub fn to_html(grid: &CellGrid, title: &str) -> String {
    let mut out = String::new();
    out.push_str("<!DOCTYPE html>\n<html>\n<head>\n<meta charset=\"utf-8\">\n<title>");
    escape_into(&mut out, title);
    out.push_str(
        "</title>\n<style>\npre.tty3d { font-family: monospace; line-height: 1; letter-spacing: 0; }\n</style>\n</head>\n<body>\n<pre class=\"tty3d\">",
    );
    for r in 0..grid.rows() {
        if r > 0 {
            out.push('\n');
        }
        let mut open: Option<(Option<Rgb>, Option<Rgb>)> = None;
        for c in 0..grid.cols() {
            let (ch, fg, bg) = match grid.get(c, r) {
                Cell::Glyph { pattern: 0, bg, .. } => (' ', None, bg),
                Cell::Glyph {
                    set,
                    pattern,
                    fg,
                    bg,
                } => (set.glyph(pattern), fg, bg),
                Cell::Char { ch, fg } => (ch, fg, None),
            };
            // A space shows no foreground: it joins the run around it.
            let style = (
                if ch == ' ' {
                    open.and_then(|o| o.0)
                } else {
                    fg
                },
                bg,
            );
            if open != Some(style) {
                if open.is_some_and(|(f, b)| f.is_some() || b.is_some()) {
                    out.push_str("</span>");
                }
                if style.0.is_some() || style.1.is_some() {
                    out.push_str("<span style=\"");
                    if let Some(f) = style.0 {
                        let _ = write!(out, "color:#{:02x}{:02x}{:02x};", f.r, f.g, f.b);
                    }
                    if let Some(b) = style.1 {
                        let _ = write!(out, "background:#{:02x}{:02x}{:02x};", b.r, b.g, b.b);
                    }
                    out.push_str("\">");
                }
                open = Some(style);
            }
            escape_into(&mut out, ch.encode_utf8(&mut [0; 4]));
        }
        if open.is_some_and(|(f, b)| f.is_some() || b.is_some()) {
            out.push_str("</span>");
        }
    }
    out.push_str("</pre>\n</body>\n</html>\n");
    out
}

/// `text` with HTML's special characters escaped.
fn escape_into(out: &mut String, text: &str) {
    for ch in text.chars() {
        match ch {
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '&' => out.push_str("&amp;"),
            '"' => out.push_str("&quot;"),
            c => out.push(c),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_become_spans_of_their_colours() {
        let mut grid = CellGrid::new(4, 2);
        let (red, blue) = (Rgb::new(255, 0, 0), Rgb::new(0, 0, 255));
        grid.set(0, 0, Cell::pixels(Some(red), Some(blue)));
        grid.set(1, 0, Cell::pixels(Some(red), Some(blue)));
        grid.set(2, 0, Cell::pixels(Some(red), None));
        grid.put_text(0, 1, "<a&");
        let html = to_html(&grid, "t<1>");
        assert!(html.contains("<title>t&lt;1&gt;</title>"), "{html}");
        let body =
            &html[html.find("<pre class=\"tty3d\">").unwrap() + 19..html.find("</pre>").unwrap()];
        let lines: Vec<&str> = body.split('\n').collect();
        assert_eq!(lines.len(), 2);
        // Two equal cells in one span; the third in its own, over the page's background.
        assert_eq!(lines[0].matches("<span").count(), 2, "{}", lines[0]);
        assert!(lines[0].contains("▀▀"), "{}", lines[0]);
        assert!(
            lines[0].contains("color:#ff0000;\">▀ </span>")
                || lines[0].contains("color:#ff0000;\">▀</span>"),
            "{}",
            lines[0]
        );
        assert_eq!(lines[1], "&lt;a&amp; ");
    }
}
