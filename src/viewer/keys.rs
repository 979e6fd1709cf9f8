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
//! | `ESC [ 0 n`, `ESC [ 3 n` | the terminal's answer to a status report: [`Input::Answer`], never a key |
//! | `ESC ]`, `ESC P`, `ESC _`, `ESC ^`, `ESC X` … BEL or `ESC \` | a control string (a terminal's answer to a query): consumed whole |
//!
//! Other escape sequences are consumed whole and ignored. A sequence cut in two by the
//! link is joined when its rest comes; only a lone `ESC` with nothing after it is the
//! Escape key.

use crossterm::event::{
    Event, KeyCode, KeyEvent, KeyModifiers, MouseButton, MouseEvent, MouseEventKind,
};

/// What the terminal sent.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Input {
    /// A key or the mouse.
    Event(Event),
    /// The answer to a device status report (`ESC [ 5 n`): the terminal has shown
    /// everything written before the question.
    Answer,
}

/// Splits input bytes into events; keeps an unfinished sequence until more bytes come.
#[derive(Debug, Default)]
pub struct InputParser {
    pending: Vec<u8>,
    /// Inside a control string too long to hold: its bytes are dropped up to its end.
    skipping: bool,
}

/// What the start of the buffer holds.
enum Parsed {
    /// An input (or nothing, for an ignored sequence) taking this many bytes.
    Done(Option<Input>, usize),
    /// The start of a sequence whose end has not arrived.
    Incomplete,
    /// The start of a control string longer than is held: this many bytes dropped, and
    /// the rest up to its end.
    Overlong(usize),
}

impl InputParser {
    /// A parser with nothing pending.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds `bytes` and appends every complete input to `out`.
    pub fn feed(&mut self, bytes: &[u8], out: &mut Vec<Input>) {
        self.pending.extend_from_slice(bytes);
        let mut at = 0;
        while at < self.pending.len() {
            if self.skipping {
                // The rest of an overlong string: up to BEL or ST, keeping an `ESC` that
                // may be the start of ST.
                let rest = &self.pending[at..];
                match rest.iter().position(|&b| b == 0x07 || b == 0x1b) {
                    Some(i) if rest[i] == 0x07 => {
                        at += i + 1;
                        self.skipping = false;
                    }
                    Some(i) if i + 1 < rest.len() => {
                        at += i + if rest[i + 1] == b'\\' { 2 } else { 0 };
                        self.skipping = false;
                    }
                    Some(i) => {
                        at += i;
                        break;
                    }
                    None => at = self.pending.len(),
                }
                continue;
            }
            match parse(&self.pending[at..]) {
                Parsed::Done(event, used) => {
                    out.extend(event);
                    at += used;
                }
                Parsed::Overlong(used) => {
                    at += used;
                    self.skipping = true;
                }
                Parsed::Incomplete => break,
            }
        }
        self.pending.drain(..at);
    }

    /// What is waiting for more bytes.
    pub fn pending(&self) -> Pending {
        match self.pending.as_slice() {
            [] => Pending::Nothing,
            // Inside an overlong string, an `ESC` is the start of its terminator.
            [0x1b] if !self.skipping => Pending::Escape,
            _ => Pending::Sequence,
        }
    }

    /// No more bytes came in time: a lone `ESC` was the Escape key; the start of a
    /// longer sequence (`ESC [`, `ESC O`, part of a character) is dropped, never read
    /// as keys.
    pub fn flush(&mut self, out: &mut Vec<Input>) {
        if self.pending() == Pending::Escape {
            out.push(key(KeyCode::Esc, KeyModifiers::NONE));
        }
        self.pending.clear();
        self.skipping = false;
    }
}

/// What an [`InputParser`] holds back, waiting for more bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pending {
    /// Nothing.
    Nothing,
    /// One `ESC`: the Escape key if nothing follows soon, else the start of a sequence.
    Escape,
    /// The start of an escape sequence or of a character.
    Sequence,
}

fn key(code: KeyCode, modifiers: KeyModifiers) -> Input {
    Input::Event(Event::Key(KeyEvent::new(code, modifiers)))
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
        // OSC, DCS, APC, PM, SOS: a string up to its terminator, never keys (a terminal's
        // answer to a colour query is `ESC ] 11 ; rgb:… ESC \`).
        Some(b']' | b'P' | b'_' | b'^' | b'X') => parse_string(b),
        Some(b'O') => match b.get(2) {
            None => Parsed::Incomplete,
            Some(&f) => Parsed::Done(arrow(f).map(|c| key(c, KeyModifiers::NONE)), 3),
        },
        // ESC ESC: the first is a lone Escape.
        Some(0x1b) => Parsed::Done(Some(key(KeyCode::Esc, KeyModifiers::NONE)), 1),
        // Alt + key: read as the key itself.
        Some(_) => match parse(&b[1..]) {
            Parsed::Done(event, used) => Parsed::Done(event, used + 1),
            Parsed::Overlong(used) => Parsed::Overlong(used + 1),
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

/// The longest control string waited for; one longer is dropped as it comes.
const MAX_STRING: usize = 1 << 16;

/// A control string from `ESC x` to BEL or `ESC \` (ST), consumed whole. An `ESC` inside
/// that is not ST ends it there (the string was cut off); the `ESC` starts what follows.
fn parse_string(b: &[u8]) -> Parsed {
    for i in 2..b.len() {
        match b[i] {
            0x07 => return Parsed::Done(None, i + 1),
            0x1b => {
                return match b.get(i + 1) {
                    None => Parsed::Incomplete,
                    Some(b'\\') => Parsed::Done(None, i + 2),
                    Some(_) => Parsed::Done(None, i),
                };
            }
            _ => {}
        }
    }
    if b.len() > MAX_STRING {
        Parsed::Overlong(b.len())
    } else {
        Parsed::Incomplete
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
    let input = match (params, b[end]) {
        ([b'<', rest @ ..], f @ (b'M' | b'm')) => sgr_mouse(rest, f == b'M').map(Input::Event),
        (_, f @ b'A'..=b'D') => arrow(f).map(|c| key(c, KeyModifiers::NONE)),
        (b"5", b'~') => Some(key(KeyCode::PageUp, KeyModifiers::NONE)),
        (b"6", b'~') => Some(key(KeyCode::PageDown, KeyModifiers::NONE)),
        // Status report: 0 is "ready", 3 "malfunction"; either way the question was read.
        (b"0" | b"3", b'n') => Some(Input::Answer),
        _ => None,
    };
    Parsed::Done(input, end + 1)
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

    fn events(chunks: &[&[u8]]) -> Vec<Input> {
        let mut p = InputParser::new();
        let mut out = Vec::new();
        for c in chunks {
            p.feed(c, &mut out);
        }
        p.flush(&mut out);
        out
    }

    fn k(code: KeyCode) -> Input {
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
        assert!(out.is_empty() && p.pending() == Pending::Escape);
        p.feed(b"[", &mut out);
        assert_eq!(p.pending(), Pending::Sequence);
        p.feed(b"Dq", &mut out);
        assert_eq!(out, [k(KeyCode::Left), k(KeyCode::Char('q'))]);
        assert_eq!(p.pending(), Pending::Nothing);
    }

    #[test]
    fn a_lone_escape_is_the_escape_key() {
        assert_eq!(events(&[b"\x1b"]), [k(KeyCode::Esc)]);
        assert_eq!(events(&[b"\x1b\x1b[A"]), [k(KeyCode::Esc), k(KeyCode::Up)]);
        // ESC then [ with nothing after: the start of a sequence cut off, dropped, not a key.
        assert_eq!(events(&[b"\x1b["]), []);
        assert_eq!(events(&[b"\x1b[0"]), []);
    }

    #[test]
    fn sgr_mouse_reports() {
        let m = |kind, column, row| {
            Input::Event(Event::Mouse(MouseEvent {
                kind,
                column,
                row,
                modifiers: KeyModifiers::NONE,
            }))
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
        assert!(p.pending() == Pending::Nothing || p.pending.len() <= 64);
        p.flush(&mut out);
        p.feed(b"q", &mut out);
        assert_eq!(out.last(), Some(&k(KeyCode::Char('q'))));
    }

    /// The answers to status reports are never keys: whole, between keys, or cut
    /// anywhere by the link; `ESC [ 0 n` must not quit as an Escape and an `n`.
    #[test]
    fn status_answers_are_answers_wherever_they_are_cut() {
        assert_eq!(
            events(&[b"a\x1b[0nq\x1b[3n"]),
            [
                k(KeyCode::Char('a')),
                Input::Answer,
                k(KeyCode::Char('q')),
                Input::Answer
            ]
        );
        let answer = b"\x1b[0n";
        for cut in 1..answer.len() {
            let mut p = InputParser::new();
            let mut out = Vec::new();
            p.feed(b"h", &mut out);
            p.feed(&answer[..cut], &mut out);
            p.feed(&answer[cut..], &mut out);
            p.feed(b"l", &mut out);
            assert_eq!(
                out,
                [k(KeyCode::Char('h')), Input::Answer, k(KeyCode::Char('l'))],
                "cut after {cut} bytes"
            );
        }
        // Byte by byte, many answers in a row.
        let mut p = InputParser::new();
        let mut out = Vec::new();
        for b in answer.repeat(5) {
            p.feed(&[b], &mut out);
        }
        assert_eq!(out, vec![Input::Answer; 5]);
    }
    /// Regression: the body of an OSC or DCS string (a terminal's answer to a colour
    /// query) was read as key presses: `r` reset the view, `]` widened the field of view.
    #[test]
    fn control_strings_are_consumed_whole_never_as_keys() {
        assert_eq!(
            events(&[b"\x1b]11;rgb:ffff/0000/0000\x1b\\q"]),
            [k(KeyCode::Char('q'))]
        );
        assert_eq!(
            events(&[b"\x1b]10;rgb:0/0/0\x07h"]),
            [k(KeyCode::Char('h'))]
        );
        assert_eq!(events(&[b"\x1bP1$r0m\x1b\\l"]), [k(KeyCode::Char('l'))]);
        assert_eq!(
            events(&[b"\x1b_Gi=1;OK\x1b\\", b"\x1b^pm\x1b\\\x1bXsos\x07"]),
            []
        );
        // Cut across reads, anywhere.
        let text = b"\x1b]11;rgb:ffff/ffff/ffff\x1b\\j";
        for cut in 1..text.len() {
            assert_eq!(
                events(&[&text[..cut], &text[cut..]]),
                [k(KeyCode::Down).clone()].map(|_| k(KeyCode::Char('j'))),
                "cut at {cut}"
            );
        }
        // A string cut off by a new sequence ends there; what follows is read.
        assert_eq!(events(&[b"\x1b]11;rgb:ff\x1b[A"]), [k(KeyCode::Up)]);
        // An endless one is dropped as it comes, not held.
        let mut p = InputParser::new();
        let mut out = Vec::new();
        p.feed(b"\x1b]", &mut out);
        for _ in 0..100 {
            p.feed(&[b'x'; 1024], &mut out);
        }
        assert!(p.pending.len() <= MAX_STRING + 1024);
        p.feed(b"\x07q", &mut out);
        assert_eq!(out, [k(KeyCode::Char('q'))]);
        p.feed(b"\x1b]", &mut out);
        p.feed(&vec![b'y'; MAX_STRING + 10], &mut out);
        p.feed(b"\x1b", &mut out);
        p.feed(b"\\h", &mut out);
        assert_eq!(out, [k(KeyCode::Char('q')), k(KeyCode::Char('h'))]);
    }
}
