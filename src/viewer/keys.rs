//! Terminal input bytes → key and mouse events.
//!
//! The viewer reads its terminal itself (level-triggered `poll` on stdin) instead of
//! through crossterm's event reader: that reader stops at a resize signal that arrives
//! together with input and, being edge-triggered, then misses the input until the next
//! byte comes, so a key pressed right after a resize was lost. The events are crossterm's
//! types, so the key handling does not care where they came from.
//!
//! | bytes | event |
//! |---|---|
//! | printable UTF-8 | `Char` |
//! | `0x01`–`0x1a` | Ctrl + letter (`0x03` Ctrl-C, `0x0c` Ctrl-L, `0x1a` Ctrl-Z) |
//! | `ESC` alone | `Esc` |
//! | `ESC [ A`…`D`, `ESC O A`…`D`, `ESC [ 1 ; m A`… | arrows |
//! | `ESC [ 5 ~`, `ESC [ 6 ~` | PageUp, PageDown |
//! | `ESC [ < b ; x ; y M` / `m` | SGR mouse: press, drag, release, wheel |
//!
//! Other escape sequences are consumed whole and ignored.

use crossterm::event::{
    Event, KeyCode, KeyEvent, KeyModifiers, MouseButton, MouseEvent, MouseEventKind,
};

/// Splits input bytes into events; keeps an unfinished sequence until more bytes come.
#[derive(Debug, Default)]
pub struct InputParser {
    pending: Vec<u8>,
}

/// What the start of the buffer holds.
enum Parsed {
    /// An event (or nothing, for an ignored sequence) taking this many bytes.
    Done(Option<Event>, usize),
    /// The start of a sequence whose end has not arrived.
    Incomplete,
}

impl InputParser {
    /// A parser with nothing pending.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `bytes` and appends every complete event to `out`.
    pub fn feed(&mut self, bytes: &[u8], out: &mut Vec<Event>) {
        self.pending.extend_from_slice(bytes);
        let mut at = 0;
        while at < self.pending.len() {
            match parse(&self.pending[at..]) {
                Parsed::Done(event, used) => {
                    out.extend(event);
                    at += used;
                }
                Parsed::Incomplete => break,
            }
        }
        self.pending.drain(..at);
    }

    /// Whether an unfinished sequence is waiting for more bytes.
    pub fn has_pending(&self) -> bool {
        !self.pending.is_empty()
    }

    /// No more bytes came in time: a waiting `ESC` was the Escape key, and whatever
    /// followed it is read as keys of its own.
    pub fn flush(&mut self, out: &mut Vec<Event>) {
        let rest = std::mem::take(&mut self.pending);
        let Some((&first, tail)) = rest.split_first() else {
            return;
        };
        if first == 0x1b {
            out.push(key(KeyCode::Esc, KeyModifiers::NONE));
            // The rest of a cut-off sequence (`[`, `O` and what follows) is dropped, not read as keys.
            if !matches!(tail.first(), Some(b'[' | b'O')) {
                self.feed(tail, out);
                self.pending.clear();
            }
        }
    }
}

fn key(code: KeyCode, modifiers: KeyModifiers) -> Event {
    Event::Key(KeyEvent::new(code, modifiers))
}

fn parse(b: &[u8]) -> Parsed {
    match b[0] {
        0x1b => parse_escape(b),
        0x0d => Parsed::Done(Some(key(KeyCode::Enter, KeyModifiers::NONE)), 1),
        0x09 => Parsed::Done(Some(key(KeyCode::Tab, KeyModifiers::NONE)), 1),
        0x7f | 0x08 => Parsed::Done(Some(key(KeyCode::Backspace, KeyModifiers::NONE)), 1),
        c @ 0x01..=0x1a => {
            let letter = (b'a' + c - 1) as char;
            Parsed::Done(Some(key(KeyCode::Char(letter), KeyModifiers::CONTROL)), 1)
        }
        0x00..=0x1f => Parsed::Done(None, 1),
        0x20..=0x7e => Parsed::Done(
            Some(key(KeyCode::Char(b[0] as char), KeyModifiers::NONE)),
            1,
        ),
        lead => {
            // UTF-8: the lead byte gives the length.
            let len = match lead {
                0xc0..=0xdf => 2,
                0xe0..=0xef => 3,
                0xf0..=0xf7 => 4,
                _ => return Parsed::Done(None, 1),
            };
            if b.len() < len {
                return Parsed::Incomplete;
            }
            match std::str::from_utf8(&b[..len])
                .ok()
                .and_then(|s| s.chars().next())
            {
                Some(ch) => Parsed::Done(Some(key(KeyCode::Char(ch), KeyModifiers::NONE)), len),
                None => Parsed::Done(None, 1),
            }
        }
    }
}

fn parse_escape(b: &[u8]) -> Parsed {
    match b.get(1) {
        None => Parsed::Incomplete,
        Some(b'[') => parse_csi(b),
        Some(b'O') => match b.get(2) {
            None => Parsed::Incomplete,
            Some(&f) => Parsed::Done(arrow(f).map(|c| key(c, KeyModifiers::NONE)), 3),
        },
        // ESC ESC: the first is a lone Escape.
        Some(0x1b) => Parsed::Done(Some(key(KeyCode::Esc, KeyModifiers::NONE)), 1),
        // Alt + key: read as the key itself.
        Some(_) => match parse(&b[1..]) {
            Parsed::Done(event, used) => Parsed::Done(event, used + 1),
            Parsed::Incomplete => Parsed::Incomplete,
        },
    }
}

fn arrow(f: u8) -> Option<KeyCode> {
    match f {
        b'A' => Some(KeyCode::Up),
        b'B' => Some(KeyCode::Down),
        b'C' => Some(KeyCode::Right),
        b'D' => Some(KeyCode::Left),
        _ => None,
    }
}

/// `ESC [` parameters (0x30–0x3f), intermediates (0x20–0x2f), one final byte (0x40–0x7e).
fn parse_csi(b: &[u8]) -> Parsed {
    let Some(end) = b[2..]
        .iter()
        .position(|&c| (0x40..=0x7e).contains(&c) || c < 0x20)
        .map(|p| p + 2)
    else {
        // Give up on a runaway sequence rather than waiting for ever.
        return if b.len() > 64 {
            Parsed::Done(None, b.len())
        } else {
            Parsed::Incomplete
        };
    };
    if b[end] < 0x20 {
        // A control byte (a new ESC) cuts the sequence off: drop what came before it.
        return Parsed::Done(None, end);
    }
    let params = &b[2..end];
    let event = match (params.first(), b[end]) {
        (Some(b'<'), f @ (b'M' | b'm')) => sgr_mouse(&params[1..], f == b'M'),
        (_, f @ b'A'..=b'D') => arrow(f).map(|c| key(c, KeyModifiers::NONE)),
        (_, b'~') => match params {
            b"5" => Some(key(KeyCode::PageUp, KeyModifiers::NONE)),
            b"6" => Some(key(KeyCode::PageDown, KeyModifiers::NONE)),
            _ => None,
        },
        _ => None,
    };
    Parsed::Done(event, end + 1)
}

/// `b;x;y` of an SGR mouse report (1-based cells) as a crossterm mouse event.
fn sgr_mouse(params: &[u8], press: bool) -> Option<Event> {
    let text = std::str::from_utf8(params).ok()?;
    let mut it = text.split(';').map(|n| n.parse::<u16>().ok());
    let (b, x, y) = (it.next()??, it.next()??, it.next()??);
    let button = match b & 0b11 {
        0 => MouseButton::Left,
        1 => MouseButton::Middle,
        _ => MouseButton::Right,
    };
    let kind = if b & 64 != 0 {
        if b & 1 == 0 {
            MouseEventKind::ScrollUp
        } else {
            MouseEventKind::ScrollDown
        }
    } else if b & 32 != 0 {
        MouseEventKind::Drag(button)
    } else if press {
        MouseEventKind::Down(button)
    } else {
        MouseEventKind::Up(button)
    };
    Some(Event::Mouse(MouseEvent {
        kind,
        column: x.saturating_sub(1),
        row: y.saturating_sub(1),
        modifiers: KeyModifiers::NONE,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn events(chunks: &[&[u8]]) -> Vec<Event> {
        let mut p = InputParser::new();
        let mut out = Vec::new();
        for c in chunks {
            p.feed(c, &mut out);
        }
        p.flush(&mut out);
        out
    }

    fn k(code: KeyCode) -> Event {
        key(code, KeyModifiers::NONE)
    }

    #[test]
    fn plain_keys_control_keys_and_utf8() {
        assert_eq!(
            events(&[b"q+[\x03\x1a\x0c", "é".as_bytes()]),
            [
                k(KeyCode::Char('q')),
                k(KeyCode::Char('+')),
                k(KeyCode::Char('[')),
                key(KeyCode::Char('c'), KeyModifiers::CONTROL),
                key(KeyCode::Char('z'), KeyModifiers::CONTROL),
                key(KeyCode::Char('l'), KeyModifiers::CONTROL),
                k(KeyCode::Char('é')),
            ]
        );
    }

    #[test]
    fn arrows_in_every_form_and_page_keys() {
        assert_eq!(
            events(&[b"\x1b[A\x1bOB\x1b[1;5C\x1b[D\x1b[5~\x1b[6~\x1b[3~"]),
            [
                k(KeyCode::Up),
                k(KeyCode::Down),
                k(KeyCode::Right),
                k(KeyCode::Left),
                k(KeyCode::PageUp),
                k(KeyCode::PageDown),
            ]
        );
    }

    #[test]
    fn a_sequence_split_across_reads_is_joined() {
        let mut p = InputParser::new();
        let mut out = Vec::new();
        p.feed(b"\x1b", &mut out);
        assert!(out.is_empty() && p.has_pending());
        p.feed(b"[", &mut out);
        p.feed(b"Dq", &mut out);
        assert_eq!(out, [k(KeyCode::Left), k(KeyCode::Char('q'))]);
        assert!(!p.has_pending());
    }

    #[test]
    fn a_lone_escape_is_the_escape_key() {
        assert_eq!(events(&[b"\x1b"]), [k(KeyCode::Esc)]);
        assert_eq!(events(&[b"\x1b\x1b[A"]), [k(KeyCode::Esc), k(KeyCode::Up)]);
        // ESC then [ with nothing after: Escape, and the unfinished rest is dropped.
        assert_eq!(events(&[b"\x1b["]), [k(KeyCode::Esc)]);
    }

    #[test]
    fn sgr_mouse_reports() {
        let m = |kind, column, row| {
            Event::Mouse(MouseEvent {
                kind,
                column,
                row,
                modifiers: KeyModifiers::NONE,
            })
        };
        assert_eq!(
            events(&[b"\x1b[<0;10;5M\x1b[<32;12;5M\x1b[<0;12;5m\x1b[<64;1;1M\x1b[<65;1;1M"]),
            [
                m(MouseEventKind::Down(MouseButton::Left), 9, 4),
                m(MouseEventKind::Drag(MouseButton::Left), 11, 4),
                m(MouseEventKind::Up(MouseButton::Left), 11, 4),
                m(MouseEventKind::ScrollUp, 0, 0),
                m(MouseEventKind::ScrollDown, 0, 0),
            ]
        );
        // Malformed reports are consumed and ignored.
        assert_eq!(
            events(&[b"\x1b[<0;;M\x1b[<99999999;1;1Mq"]),
            [k(KeyCode::Char('q'))]
        );
    }

    #[test]
    fn garbage_never_panics_or_stalls() {
        let mut p = InputParser::new();
        let mut out = Vec::new();
        let junk: Vec<u8> = (0..=255u8).cycle().take(4000).collect();
        p.feed(&junk, &mut out);
        p.flush(&mut out);
        p.feed(&[0x1b, b'['].repeat(100), &mut out);
        assert!(!p.has_pending() || p.pending.len() <= 64);
        p.flush(&mut out);
        p.feed(b"q", &mut out);
        assert_eq!(out.last(), Some(&k(KeyCode::Char('q'))));
    }
}
