//! Cursors shared by the loaders: a whitespace tokenizer with line numbers for the text formats
//! (OFF, ASCII PLY, ASCII STL) and a byte reader with offsets for the binary ones, so that every
//! message can say where it is about.

/// Tokens of a text file, separated by ASCII whitespace; `#` starts a comment to the end of the
/// line where `comments` is set.
#[derive(Clone)]
pub(crate) struct Tokens<'a> {
    bytes: &'a [u8],
    pos: usize,
    /// 1-based line of `pos`.
    cursor_line: usize,
    /// 1-based line of the last token returned (1 before the first).
    token_line: usize,
    comments: bool,
}

impl<'a> Tokens<'a> {
    pub(crate) fn new(bytes: &'a [u8], comments: bool) -> Self {
        Tokens {
            bytes,
            pos: 0,
            cursor_line: 1,
            token_line: 1,
            comments,
        }
    }

    /// Moves to the next token's first byte, counting lines; false at the end of the input.
    fn skip_space(&mut self) -> bool {
        while let Some(&b) = self.bytes.get(self.pos) {
            match b {
                b'\n' => {
                    self.cursor_line += 1;
                    self.pos += 1;
                }
                b'#' if self.comments => {
                    while self.bytes.get(self.pos).is_some_and(|&c| c != b'\n') {
                        self.pos += 1;
                    }
                }
                _ if b.is_ascii_whitespace() => self.pos += 1,
                _ => return true,
            }
        }
        false
    }

    /// The next token, on whatever line it is.
    pub(crate) fn next_token(&mut self) -> Option<&'a [u8]> {
        if !self.skip_space() {
            return None;
        }
        let start = self.pos;
        while self
            .bytes
            .get(self.pos)
            .is_some_and(|&c| !(c.is_ascii_whitespace() || self.comments && c == b'#'))
        {
            self.pos += 1;
        }
        self.token_line = self.cursor_line;
        self.bytes.get(start..self.pos)
    }

    /// The next token if it is on the line of the last one.
    pub(crate) fn next_on_line(&mut self) -> Option<&'a [u8]> {
        let save = (self.pos, self.cursor_line, self.token_line);
        match self.next_token() {
            Some(t) if self.cursor_line == save.2 => Some(t),
            _ => {
                (self.pos, self.cursor_line, self.token_line) = save;
                None
            }
        }
    }

    /// Skips the rest of the last token's line, so that extra values there are ignored.
    pub(crate) fn skip_line(&mut self) {
        if self.cursor_line != self.token_line {
            return;
        }
        while let Some(&b) = self.bytes.get(self.pos) {
            self.pos += 1;
            if b == b'\n' {
                self.cursor_line += 1;
                return;
            }
        }
    }

    /// The line of the last token returned: where a message about it, or about the data
    /// running out after it, points.
    pub(crate) fn line(&self) -> usize {
        self.token_line
    }

    /// The line of the next token (the last line at the end of the input): where a record
    /// that starts there is.
    pub(crate) fn next_line(&mut self) -> usize {
        if self.skip_space() {
            self.cursor_line
        } else {
            self.token_line
        }
    }

    /// Byte offset just past the last token.
    pub(crate) fn pos(&self) -> usize {
        self.pos
    }
}

/// A float in Rust's syntax (which includes `nan` and `inf`; callers check finiteness).
pub(crate) fn parse_f64(token: &[u8]) -> Option<f64> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

/// A decimal integer, optionally signed.
pub(crate) fn parse_i64(token: &[u8]) -> Option<i64> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

/// A token for a message: lossy UTF-8, cut to a readable length.
pub(crate) fn show(token: &[u8]) -> String {
    let s = String::from_utf8_lossy(token);
    match s.char_indices().nth(24) {
        Some((i, _)) => format!("{}...", &s[..i]),
        None => s.into_owned(),
    }
}

/// A reader of binary data that never reads past the end: every read returns `None` there.
pub(crate) struct Binary<'a> {
    bytes: &'a [u8],
    pos: usize,
    big_endian: bool,
}

impl<'a> Binary<'a> {
    pub(crate) fn new(bytes: &'a [u8], pos: usize, big_endian: bool) -> Self {
        Binary {
            bytes,
            pos,
            big_endian,
        }
    }

    /// Byte offset of the next read.
    pub(crate) fn pos(&self) -> usize {
        self.pos
    }

    /// The whole data, for readers that decode fixed-size records in parallel.
    pub(crate) fn data(&self) -> &'a [u8] {
        self.bytes
    }

    pub(crate) fn big_endian(&self) -> bool {
        self.big_endian
    }

    pub(crate) fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.pos.checked_add(n)?;
        let s = self.bytes.get(self.pos..end)?;
        self.pos = end;
        Some(s)
    }

    pub(crate) fn array<const N: usize>(&mut self) -> Option<[u8; N]> {
        let mut a: [u8; N] = self.take(N)?.try_into().ok()?;
        if self.big_endian != cfg!(target_endian = "big") {
            a.reverse();
        }
        Some(a)
    }

    pub(crate) fn u32(&mut self) -> Option<u32> {
        self.array().map(u32::from_ne_bytes)
    }

    pub(crate) fn i32(&mut self) -> Option<i32> {
        self.array().map(i32::from_ne_bytes)
    }

    pub(crate) fn f32(&mut self) -> Option<f32> {
        self.array().map(f32::from_ne_bytes)
    }
}
