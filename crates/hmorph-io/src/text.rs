//! A cursor over the bytes of a file that mixes text and binary parts (MSH, VTK legacy): tokens
//! and lines with 1-based line numbers for the text parts, exact byte runs for the binary parts.
//! Every read is bounds-checked and returns an error at the end of the data, never a panic.

use crate::error::ErrorKind;
use std::str::FromStr;

/// Position in a byte buffer with the line number of the text read so far.
pub(crate) struct Cursor<'a> {
    data: &'a [u8],
    pos: usize,
    line: usize,
}

impl<'a> Cursor<'a> {
    /// A cursor at the start of `data`, on line 1.
    pub(crate) fn new(data: &'a [u8]) -> Self {
        Cursor { data, pos: 0, line: 1 }
    }

    /// The 1-based line of the next byte (exact as long as only text methods were used).
    pub(crate) fn line(&self) -> usize {
        self.line
    }

    /// Skips ASCII whitespace, counting newlines.
    pub(crate) fn skip_ws(&mut self) {
        while let Some(&b) = self.data.get(self.pos) {
            if !b.is_ascii_whitespace() {
                break;
            }
            if b == b'\n' {
                self.line += 1;
            }
            self.pos += 1;
        }
    }

    /// The next whitespace-separated token, or `None` at the end of the data.
    pub(crate) fn token(&mut self) -> Result<Option<&'a str>, ErrorKind> {
        self.skip_ws();
        let start = self.pos;
        while let Some(&b) = self.data.get(self.pos) {
            if b.is_ascii_whitespace() {
                break;
            }
            self.pos += 1;
        }
        if start == self.pos {
            return Ok(None);
        }
        let bytes = self.data.get(start..self.pos).unwrap_or_default();
        std::str::from_utf8(bytes).map(Some).map_err(|_| ErrorKind::at(self.line, "not text (invalid UTF-8)"))
    }

    /// The next token; at the end of the data an error saying what was expected.
    pub(crate) fn expect_token(&mut self, what: &str) -> Result<&'a str, ErrorKind> {
        match self.token()? {
            Some(t) => Ok(t),
            None => Err(ErrorKind::at(self.line, format!("unexpected end of file, expected {what}"))),
        }
    }

    /// The next token parsed as `T`.
    pub(crate) fn parse<T: FromStr>(&mut self, what: &str) -> Result<T, ErrorKind> {
        let t = self.expect_token(what)?;
        t.parse::<T>().map_err(|_| ErrorKind::at(self.line, format!("expected {what}, found '{}'", short(t))))
    }

    /// The next token parsed as a finite `f64`.
    pub(crate) fn finite(&mut self, what: &str) -> Result<f64, ErrorKind> {
        let line = self.line;
        let v: f64 = self.parse(what)?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(ErrorKind::at(line, format!("non-finite {what} ({v})")))
        }
    }

    /// The rest of the current line (without `\r\n`), moving to the start of the next line;
    /// `None` at the end of the data.
    pub(crate) fn rest_of_line(&mut self) -> Result<Option<&'a str>, ErrorKind> {
        if self.pos >= self.data.len() {
            return Ok(None);
        }
        let start = self.pos;
        let rest = self.data.get(start..).unwrap_or_default();
        let (end, next) = match rest.iter().position(|&b| b == b'\n') {
            Some(i) => (start + i, start + i + 1),
            None => (self.data.len(), self.data.len()),
        };
        let mut bytes = self.data.get(start..end).unwrap_or_default();
        if let Some(b) = bytes.strip_suffix(b"\r") {
            bytes = b;
        }
        let line = self.line;
        if next > end {
            self.line += 1;
        }
        self.pos = next;
        std::str::from_utf8(bytes).map(Some).map_err(|_| ErrorKind::at(line, "not text (invalid UTF-8)"))
    }

    /// Skips blank space and returns the next non-empty line, trimmed.
    pub(crate) fn next_line(&mut self) -> Result<Option<&'a str>, ErrorKind> {
        self.skip_ws();
        Ok(self.rest_of_line()?.map(str::trim))
    }

    /// True when the data after any whitespace starts with `prefix` (nothing is consumed).
    pub(crate) fn peek_starts_with(&self, prefix: &[u8]) -> bool {
        let mut p = self.pos;
        while let Some(&b) = self.data.get(p) {
            if !b.is_ascii_whitespace() {
                break;
            }
            p += 1;
        }
        self.data.get(p..).is_some_and(|rest| rest.starts_with(prefix))
    }

    /// Exactly `n` raw bytes (for binary sections); `what` names them in the error.
    pub(crate) fn bytes(&mut self, n: usize, what: &str) -> Result<&'a [u8], ErrorKind> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.data.len()).ok_or_else(|| {
            ErrorKind::truncated(format!("{what} needs {n} bytes, {} left", self.data.len().saturating_sub(self.pos)))
        })?;
        let b = self.data.get(self.pos..end).unwrap_or_default();
        self.pos = end;
        Ok(b)
    }

    /// The bytes not read yet.
    pub(crate) fn remaining(&self) -> &'a [u8] {
        self.data.get(self.pos..).unwrap_or_default()
    }

    /// Moves forward by `n` bytes (clamped to the end), counting the newlines passed.
    pub(crate) fn advance_text(&mut self, n: usize) {
        let end = self.pos.saturating_add(n).min(self.data.len());
        let skipped = self.data.get(self.pos..end).unwrap_or_default();
        self.line += skipped.iter().filter(|&&b| b == b'\n').count();
        self.pos = end;
    }
}

/// A token cut to a length fit for an error message.
pub(crate) fn short(t: &str) -> String {
    if t.chars().count() > 40 {
        let s: String = t.chars().take(40).collect();
        format!("{s}...")
    } else {
        t.to_string()
    }
}
