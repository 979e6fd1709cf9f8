//! Text input read line by line into one reused buffer: no `String` per line, and the
//! file is never held in memory whole.

use std::io::{self, BufRead};

/// Logical lines of a text file: CR stripped, `\`-continued lines joined with a space.
pub(super) struct Lines<R> {
    reader: R,
    buf: Vec<u8>,
    next_line: usize,
    consumed: u64,
}

impl<R: BufRead> Lines<R> {
    pub(super) fn new(reader: R) -> Self {
        Lines {
            reader,
            buf: Vec::new(),
            next_line: 1,
            consumed: 0,
        }
    }

    /// The next logical line and the number (from 1) of its first physical line, or `None` at the end.
    pub(super) fn next_line(&mut self) -> io::Result<Option<(usize, &[u8])>> {
        self.buf.clear();
        let first = self.next_line;
        let mut any = false;
        loop {
            let start = self.buf.len();
            let n = self.reader.read_until(b'\n', &mut self.buf)?;
            if n == 0 {
                break;
            }
            any = true;
            self.consumed += n as u64;
            self.next_line += 1;
            if self.buf.last() == Some(&b'\n') {
                self.buf.pop();
            }
            if self.buf.last() == Some(&b'\r') {
                self.buf.pop();
            }
            // A line ending in `\` continues on the next one.
            let len = self.buf.len();
            match self.buf.last_mut() {
                Some(last) if len > start && *last == b'\\' => *last = b' ',
                _ => break,
            }
        }
        Ok(any.then_some((first, self.buf.as_slice())))
    }

    /// Bytes read so far.
    pub(super) fn consumed(&self) -> u64 {
        self.consumed
    }

    /// The reader, for a binary part that follows the text (a PLY body).
    pub(super) fn into_inner(self) -> R {
        self.reader
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crlf_continuations_and_line_numbers() {
        let mut l = Lines::new(&b"a\r\nb \\\r\nc\n\nd"[..]);
        let mut got = Vec::new();
        while let Some((n, line)) = l.next_line().unwrap() {
            got.push((n, String::from_utf8(line.to_vec()).unwrap()));
        }
        assert_eq!(
            got,
            [
                (1, "a".into()),
                (2, "b  c".into()),
                (4, "".into()),
                (5, "d".into())
            ]
        );
        assert_eq!(l.consumed(), 12);
    }
}
