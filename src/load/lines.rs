//! Text input read line by line into one reused buffer: no `String` per line, and the
//! file is never held in memory whole.
//!
//! Lines end in LF, CRLF, or CR in a file whose first block has no LF (old Mac files);
//! a UTF-8 byte-order mark at the start is skipped; a line ending in `\` continues on the next. No line may be longer
//! than [`MAX_LINE`]: a file without line breaks (a device, a file of zeros, a binary
//! file read as text) is refused after that many bytes, not held whole.

use std::fmt;
use std::io::{self, BufRead};

/// The longest a line of a text model may be: far beyond any real OBJ, STL or PLY line.
pub const MAX_LINE: usize = 1 << 20;

/// Why no line could be read.
#[derive(Debug)]
pub(super) enum LineError {
    /// The reader failed.
    Io(io::Error),
    /// Line `line` goes on past [`MAX_LINE`] bytes.
    TooLong {
        /// Its number, from 1.
        line: usize,
    },
}

/// What is wrong with a line longer than [`MAX_LINE`].
fn too_long() -> String {
    format!(
        "the line is longer than {} MiB, the most a line of a model may be (is this a model file?)",
        MAX_LINE >> 20
    )
}

impl fmt::Display for LineError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LineError::Io(e) => write!(f, "{e}"),
            LineError::TooLong { line } => write!(f, "line {line}: {}", too_long()),
        }
    }
}

impl LineError {
    /// The error as a loader reports it for the file at `path`.
    pub(super) fn into_load_error(self, path: &std::path::Path) -> super::LoadError {
        match self {
            LineError::Io(source) => super::LoadError::io(path, source),
            LineError::TooLong { line } => super::LoadError::Syntax {
                path: path.to_path_buf(),
                line,
                message: too_long(),
            },
        }
    }
}

/// The offset of the first LF in `bytes`. On x86-64 by SSE2, which every such CPU has,
/// rather than by `memchr::memchr`, which asks the CPU for its features the first time:
/// a one-frame run does that once, and in a virtual machine each CPUID instruction can
/// trap to the host (about 10 µs each on the benchmark machine).
#[inline]
fn find_newline(bytes: &[u8]) -> Option<usize> {
    #[cfg(target_arch = "x86_64")]
    if let Some(finder) = memchr::arch::x86_64::sse2::memchr::One::new(b'\n') {
        return finder.find(bytes);
    }
    memchr::memchr(b'\n', bytes)
}

/// The byte-order mark some editors put at the start of UTF-8 text.
const BOM: &[u8] = b"\xef\xbb\xbf";

/// Logical lines of a text file: line ends stripped, `\`-continued lines joined with a space.
pub(super) struct Lines<R> {
    reader: R,
    /// The logical line being built.
    buf: Vec<u8>,
    /// The line break to read up to: LF (CRLF is LF with its CR dropped), or CR in a
    /// file that has no LF in its first block, as old Mac files.
    newline: Option<u8>,
    next_line: usize,
    consumed: u64,
    /// Bytes of the reader's buffer handed out as the last line, consumed on the next call.
    pending: usize,
}

impl<R: BufRead> Lines<R> {
    pub(super) fn new(reader: R) -> Self {
        Lines {
            reader,
            buf: Vec::new(),
            newline: None,
            next_line: 1,
            consumed: 0,
            pending: 0,
        }
    }

    /// The next logical line and the number (from 1) of its first physical line, or `None` at the end.
    pub(super) fn next_line(&mut self) -> Result<Option<(usize, &[u8])>, LineError> {
        self.reader.consume(std::mem::take(&mut self.pending));
        // The common case: a whole LF-ended line in the reader's buffer, handed out where
        // it lies, without a copy. The first line (a byte-order mark, the kind of line
        // break), a continued line and a line across the buffer's end take the way below.
        if self.newline == Some(b'\n') {
            let avail = self.reader.fill_buf().map_err(LineError::Io)?;
            if let Some(at) = find_newline(avail) {
                let end = if at > 0 && avail[at - 1] == b'\r' {
                    at - 1
                } else {
                    at
                };
                if end == 0 || avail[end - 1] != b'\\' {
                    self.pending = at + 1;
                    self.consumed += (at + 1) as u64;
                    let first = self.next_line;
                    self.next_line += 1;
                    let avail = self.reader.fill_buf().map_err(LineError::Io)?;
                    return Ok(Some((first, &avail[..end])));
                }
            }
        }
        self.buf.clear();
        let first = self.next_line;
        let mut any = false;
        loop {
            let start = self.buf.len();
            if !self.physical_line()? {
                break;
            }
            any = true;
            self.next_line += 1;
            if first == 1 && start == 0 && self.buf.starts_with(BOM) {
                self.buf.drain(..BOM.len());
            }
            // A line ending in `\` continues on the next one.
            let len = self.buf.len();
            match self.buf.last_mut() {
                Some(last) if len > start && *last == b'\\' => *last = b' ',
                _ => break,
            }
            if self.buf.len() > MAX_LINE {
                return Err(LineError::TooLong { line: first });
            }
        }
        Ok(any.then_some((first, self.buf.as_slice())))
    }

    /// Appends the next physical line (without its line break) to `buf`; false at the end.
    fn physical_line(&mut self) -> Result<bool, LineError> {
        let newline = match self.newline {
            Some(b) => b,
            None => {
                // An old Mac file has CRs and no LF: read it up to its CRs.
                let head = self.reader.fill_buf().map_err(LineError::Io)?;
                let cr_only = !head.contains(&b'\n') && head.contains(&b'\r');
                *self.newline.insert(if cr_only { b'\r' } else { b'\n' })
            }
        };
        let start = self.buf.len();
        let limit = (MAX_LINE + 1) as u64;
        let n = io::Read::take(&mut self.reader, limit)
            .read_until(newline, &mut self.buf)
            .map_err(LineError::Io)?;
        if n == 0 {
            return Ok(false);
        }
        self.consumed += n as u64;
        if self.buf.last() == Some(&newline) {
            self.buf.pop();
        } else if n > MAX_LINE {
            return Err(LineError::TooLong {
                line: self.next_line,
            });
        }
        if newline == b'\n' {
            if self.buf.last() == Some(&b'\r') {
                self.buf.pop();
            }
        } else if self.buf.get(start) == Some(&b'\n') {
            // A CRLF in a file read up to its CRs.
            self.buf.remove(start);
        }
        Ok(true)
    }

    /// The reader's buffered bytes from the start of the next line, for a caller that
    /// reads whole lines where they lie and then takes them ([`Lines::take_lines`]); empty
    /// until the first line has been read, and in a file of CR line ends. The lines in it
    /// end in LF (a CR before it is the caller's to drop) and a line ending in `\` goes on
    /// past its LF, as [`Lines::next_line`] reads them; its last line may be cut off by the
    /// buffer's end.
    pub(super) fn buffered(&mut self) -> Result<&[u8], LineError> {
        self.reader.consume(std::mem::take(&mut self.pending));
        if self.newline != Some(b'\n') {
            return Ok(&[]);
        }
        self.reader.fill_buf().map_err(LineError::Io)
    }

    /// Takes the first `bytes` of [`Lines::buffered`], which the caller has read as
    /// `lines` whole lines, each ended by its LF.
    pub(super) fn take_lines(&mut self, bytes: usize, lines: usize) {
        self.reader.consume(bytes);
        self.consumed += bytes as u64;
        self.next_line += lines;
    }

    /// The number (from 1) of the next line.
    pub(super) fn line_number(&self) -> usize {
        self.next_line
    }

    /// Bytes read so far.
    pub(super) fn consumed(&self) -> u64 {
        self.consumed
    }

    /// The reader, for a binary part that follows the text (a PLY body).
    pub(super) fn into_inner(mut self) -> R {
        self.reader.consume(self.pending);
        self.reader
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all(text: &[u8]) -> Vec<(usize, String)> {
        let mut l = Lines::new(text);
        let mut got = Vec::new();
        while let Some((n, line)) = l.next_line().unwrap() {
            got.push((n, String::from_utf8(line.to_vec()).unwrap()));
        }
        got
    }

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

    /// Regression: CR-only line ends (old Mac files) were read as one line, so a model's
    /// vertices were miscounted; a byte-order mark made the first statement unknown.
    #[test]
    fn lone_cr_line_ends_and_a_byte_order_mark() {
        let expected = [
            (1, "v 0 0 0".into()),
            (2, "v 1 0 0".into()),
            (3, "f 1 2".into()),
        ];
        assert_eq!(all(b"v 0 0 0\rv 1 0 0\rf 1 2\r"), expected);
        assert_eq!(all(b"\xef\xbb\xbfv 0 0 0\nv 1 0 0\r\nf 1 2"), expected);
        // A file with LF in its first block ends its lines there; a CR alone is text.
        assert_eq!(all(b"v 0 0\r0\nv 1 0 0\nf 1 2\n")[0].1, "v 0 0\r0");
        // A BOM is only skipped at the very start.
        assert_eq!(all(b"a\n\xef\xbb\xbfb")[1].1, "\u{feff}b");
    }

    proptest::proptest! {
        /// Lines handed out from the reader's buffer are the lines read byte by byte,
        /// whatever the buffer's size and wherever lines cross its end.
        #[test]
        fn lines_are_the_same_through_any_buffer(
            body in proptest::collection::vec(proptest::sample::select(b"ab \\\r\n".to_vec()), 0..200),
            capacity in 2usize..40,
        ) {
            // An LF in the first two bytes: the kind of line break is the same for every
            // buffer size (it is judged from the first block).
            let text = [&b"a\n"[..], &body].concat();
            let read = |capacity: usize| {
                let mut l = Lines::new(io::BufReader::with_capacity(capacity, &text[..]));
                let mut got = Vec::new();
                while let Some((n, line)) = l.next_line().unwrap() {
                    got.push((n, line.to_vec()));
                }
                (got, l.consumed())
            };
            // Two bytes at a time, almost every line is copied; with 64 KiB, almost none.
            proptest::prop_assert_eq!(read(capacity), read(2));
            proptest::prop_assert_eq!(read(1 << 16), read(2));
        }
    }

    /// Regression: a file without line breaks was held whole (a symlink to /dev/zero grew
    /// to gigabytes); now it is refused after a mebibyte.
    #[test]
    fn a_line_longer_than_the_limit_is_refused_without_reading_on() {
        let endless = io::BufReader::new(io::repeat(0));
        let mut l = Lines::new(endless);
        match l.next_line() {
            Err(LineError::TooLong { line: 1 }) => {}
            other => panic!("{other:?}"),
        }
        assert!(l.consumed() <= MAX_LINE as u64 + 1);
        let mut text = b"ok\n".to_vec();
        text.extend(std::iter::repeat_n(b'x', MAX_LINE + 10));
        let mut l = Lines::new(&text[..]);
        assert!(l.next_line().unwrap().is_some());
        assert!(matches!(l.next_line(), Err(LineError::TooLong { line: 2 })));
        // Exactly the limit is fine.
        let mut text = vec![b'y'; MAX_LINE];
        text.push(b'\n');
        assert_eq!(
            Lines::new(&text[..])
                .next_line()
                .unwrap()
                .map(|(_, l)| l.len()),
            Some(MAX_LINE)
        );
    }
}
