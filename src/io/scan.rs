//! Cursors shared by the loaders: a whitespace tokenizer with line numbers for the text formats
//! (OFF, ASCII PLY, ASCII STL) and a byte reader with offsets for the binary ones, so that every
//! message can say where it is about.

use rayon::prelude::*;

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

    /// The same tokens numbered from `line` on: a piece of a larger file.
    pub(crate) fn numbered_from(mut self, line: usize) -> Self {
        (self.cursor_line, self.token_line) = (line, line);
        self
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
            .is_some_and(|&c| !(c.is_ascii_whitespace() || self.comments && self.comment_here(c)))
        {
            self.pos += 1;
        }
        self.token_line = self.cursor_line;
        self.bytes.get(start..self.pos)
    }

    /// The next token that is not padding, for what follows a body's last record: NULs (a
    /// write cut short, a file made its size first) and vertical tabs are passed over, and
    /// nothing after DOS's end-of-file mark (Ctrl-Z, which Windows tools in text mode append)
    /// is read, as DOS reads nothing past it.
    pub(crate) fn next_past_padding(&mut self) -> Option<&'a [u8]> {
        while let Some(token) = self.next_token() {
            match token.iter().find(|&&b| b != 0 && b != 0x0b) {
                Some(0x1a) => return None,
                Some(_) => return Some(token),
                None => {}
            }
        }
        None
    }

    /// Whether `c`, the byte at the cursor, starts a comment.
    fn comment_here(&self, c: u8) -> bool {
        c == b'#' && !msvc_special_at(self.bytes, self.pos)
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

/// Whether `token` is how a C runtime prints a NaN or an infinity where Rust's parser does not
/// read it: MSVC's `1.#INF`, `-1.#IND`, `1.#QNAN`, `1.#SNAN` (before 2015, with digits and an
/// exponent after it as `%e` adds them), and C99's `nan(…)`, which MSVC prints as `-nan(ind)`
/// and `nan(snan)`.
pub(crate) fn c_special(token: &[u8]) -> bool {
    let unsigned = token
        .strip_prefix(b"-")
        .or(token.strip_prefix(b"+"))
        .unwrap_or(token);
    if let Some(payload) = unsigned
        .get(..4)
        .filter(|head| head.eq_ignore_ascii_case(b"nan("))
        .and_then(|_| unsigned[4..].strip_suffix(b")"))
    {
        return payload
            .iter()
            .all(|&b| b.is_ascii_alphanumeric() || b == b'_');
    }
    // At its first `#`: one after it is in a comment (`0#1.#INF`).
    memchr::memchr(b'#', token).is_some_and(|i| msvc_special_at(token, i))
}

/// Whether the `#` at `i` is inside a number as MSVC prints a NaN or an infinity: after a
/// digit and a point, before `INF`, `IND`, `QNAN` or `SNAN` (any case).
fn msvc_special_at(text: &[u8], i: usize) -> bool {
    if i < 2 || text[i - 1] != b'.' || !text[i - 2].is_ascii_digit() {
        return false;
    }
    let rest = text.get(i + 1..).unwrap_or_default();
    let end = rest
        .iter()
        .position(u8::is_ascii_whitespace)
        .unwrap_or(rest.len());
    let word = &rest[..end];
    // The whole token, digits and an exponent after the word (`1.#INF00e+000`): a comment
    // that merely starts so (`1.#Index of rows`) is one.
    [&b"INF"[..], b"IND", b"QNAN", b"SNAN"].iter().any(|w| {
        word.get(..w.len())
            .is_some_and(|r| r.eq_ignore_ascii_case(w))
            && digits_then_exponent(&word[w.len()..])
    })
}

/// Whether `s` is digits, then optionally an exponent (`e+000`).
fn digits_then_exponent(s: &[u8]) -> bool {
    let k = s.iter().take_while(|b| b.is_ascii_digit()).count();
    match &s[k..] {
        [] => true,
        [b'e' | b'E', exponent @ ..] => {
            let digits = exponent.strip_prefix(b"+").or(exponent.strip_prefix(b"-"));
            let digits = digits.unwrap_or(exponent);
            !digits.is_empty() && digits.iter().all(u8::is_ascii_digit)
        }
        _ => false,
    }
}

/// Where a comment starts in `line`: at its first `#` that is not in a number as MSVC prints
/// a NaN or an infinity, which cut there would read as a finite `1.` (`1.#INF00`).
pub(crate) fn comment_start(line: &[u8]) -> Option<usize> {
    memchr::memchr_iter(b'#', line).find(|&i| !msvc_special_at(line, i))
}

/// A float token as [`parse_f64`] reads it, or NaN where it is how a C runtime prints a NaN or
/// an infinity ([`c_special`]): a value no reader uses (a PLY's normals) may be written so, and
/// one that is used is not finite, which its reader tells.
pub(crate) fn parse_c_float(token: &[u8]) -> Option<f64> {
    parse_f64(token).or_else(|| c_special(token).then_some(f64::NAN))
}

/// A float in Rust's syntax (which includes `nan` and `inf`; callers check finiteness).
pub(crate) fn parse_f64(token: &[u8]) -> Option<f64> {
    // The syntax is ASCII, and checking for ASCII costs a fraction of validating UTF-8 on a
    // token this short.
    if !token.is_ascii() {
        return None;
    }
    // SAFETY: ASCII bytes are valid UTF-8.
    unsafe { std::str::from_utf8_unchecked(token) }.parse().ok()
}

/// A decimal integer, optionally signed: what `str::parse::<i64>` accepts, without its UTF-8
/// check and generic dispatch (indices are most of a text mesh's tokens).
pub(crate) fn parse_i64(token: &[u8]) -> Option<i64> {
    let (negative, digits) = match token {
        [b'-', rest @ ..] => (true, rest),
        [b'+', rest @ ..] => (false, rest),
        _ => (false, token),
    };
    if digits.is_empty() {
        return None;
    }
    let mut v: u64 = 0;
    // Nineteen digits always fit a u64: only longer tokens (leading zeros, or out of range)
    // need the checked steps. Indices and counts have a few digits.
    let (fast, slow) = digits.split_at(digits.len().min(19));
    for &d in fast {
        let d = d.wrapping_sub(b'0');
        if d > 9 {
            return None;
        }
        v = 10 * v + u64::from(d);
    }
    for &d in slow {
        let d = d.wrapping_sub(b'0');
        if d > 9 {
            return None;
        }
        v = v.checked_mul(10)?.checked_add(u64::from(d))?;
    }
    if negative {
        0i64.checked_sub_unsigned(v)
    } else {
        i64::try_from(v).ok()
    }
}

/// `text` up to DOS's end-of-file mark (Ctrl-Z), which Windows tools in text mode still
/// append, where only white space, NULs (a file made its size first) and more marks follow it.
pub(crate) fn before_end_mark(text: &[u8]) -> &[u8] {
    let tail = text
        .iter()
        .rposition(|&b| !b.is_ascii_whitespace() && b != 0x1a && b != 0)
        .map_or(0, |i| i + 1);
    match memchr::memchr(0x1a, &text[tail..]) {
        Some(k) => &text[..tail + k],
        None => text,
    }
}

/// The index of the first item for which `bad` holds, looked for in parallel blocks: rayon's
/// own searches check a shared flag per item, which costs more than these checks.
pub(crate) fn first_bad<T: Sync>(items: &[T], bad: impl Fn(&T) -> bool + Sync) -> Option<usize> {
    const BLOCK: usize = 1 << 14;
    // One block is searched on this thread: waking the pool for it costs more (a glTF file
    // of many small primitives searches each primitive's lists).
    if items.len() <= BLOCK {
        return items.iter().position(bad);
    }
    let block = items
        .par_chunks(BLOCK)
        .position_first(|c| c.iter().any(&bad))?;
    let start = block * BLOCK;
    items[start..].iter().position(&bad).map(|i| start + i)
}

/// Where each of consecutive runs of lengths `lens` starts, as indices (the caller has checked
/// that the total fits in u32).
pub(crate) fn starts(lens: impl Iterator<Item = usize>) -> Vec<u32> {
    running_starts(lens, 0)
        .into_iter()
        .map(|s| s as u32)
        .collect()
}

/// Where each of consecutive runs of lengths `lens` starts, the first at `first`.
pub(crate) fn running_starts(lens: impl Iterator<Item = usize>, first: usize) -> Vec<usize> {
    lens.scan(first, |next, len| {
        let start = *next;
        *next += len;
        Some(start)
    })
    .collect()
}

/// `n` copies of `x`, written in parallel: an output array's pages are first touched (and
/// faulted in) by both cores, not one.
pub(crate) fn filled<T: Copy + Send + Sync>(n: usize, x: T) -> Vec<T> {
    (0..n)
        .into_par_iter()
        .with_min_len(1 << 14)
        .map(|_| x)
        .collect()
}

/// Joins the pieces' arrays into `out` (as long as all of them), each piece copied by its own
/// task; `map(x, k)` adjusts an element of piece `k`.
pub(crate) fn concat<'a, T: Copy + Send + Sync + 'a>(
    out: &mut [T],
    parts: impl Iterator<Item = &'a [T]>,
    map: impl Fn(T, usize) -> T + Sync,
) {
    let mut rest = out;
    let mut jobs = Vec::new();
    for (k, part) in parts.enumerate() {
        let (slot, r) = rest.split_at_mut(part.len());
        rest = r;
        jobs.push((k, part, slot));
    }
    jobs.into_par_iter().for_each(|(k, part, slot)| {
        for (o, &x) in slot.iter_mut().zip(part) {
            *o = map(x, k);
        }
    });
}

/// A token for a message: lossy UTF-8, cut to a readable length, control characters escaped
/// (a NUL or an escape sequence printed raw would garble the terminal that shows it).
pub(crate) fn show(token: &[u8]) -> String {
    let s = String::from_utf8_lossy(token);
    let (kept, cut) = match s.char_indices().nth(24) {
        Some((i, _)) => (&s[..i], "..."),
        None => (&s[..], ""),
    };
    let mut shown = String::with_capacity(kept.len() + cut.len());
    for c in kept.chars() {
        if c.is_control() {
            shown.extend(c.escape_debug());
        } else {
            shown.push(c);
        }
    }
    shown + cut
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

#[cfg(test)]
mod tests {
    use super::{parse_i64, show};

    #[test]
    fn show_escapes_control_characters_and_cuts_long_tokens() {
        assert_eq!(show(b"v\0\x1b[2J"), "v\\0\\u{1b}[2J");
        assert_eq!(show("é\t".as_bytes()), "é\\t");
        assert_eq!(show(&[b'a'; 30]), format!("{}...", "a".repeat(24)));
        assert_eq!(show(b"\xff1"), "\u{fffd}1");
    }

    #[test]
    fn parse_i64_accepts_what_str_parse_does() {
        for t in [
            "",
            "+",
            "-",
            "0",
            "-0",
            "+5",
            "007",
            "42",
            "9223372036854775807",
            "9223372036854775808",
            "-9223372036854775808",
            "-9223372036854775809",
            "1.0",
            "1e3",
            " 1",
            "1 ",
            "12a",
            "--1",
            "+-1",
            "٣",
            "18446744073709551616",
            "1844674407370955161",
            "9999999999999999999",
            "-9999999999999999999",
            "00000000000000000000042",
            "0000000000000000000000000000009223372036854775807",
        ] {
            assert_eq!(parse_i64(t.as_bytes()), t.parse::<i64>().ok(), "'{t}'");
        }
    }
}
