//! Byte-level helpers shared by the text parsers: lines with numbers, tokens, numbers.

/// Removes a UTF-8 byte-order mark.
pub(crate) fn strip_bom(bytes: &[u8]) -> &[u8] {
    bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes)
}

/// Lines of a byte slice with their 1-based numbers, without the `\n` / `\r\n` terminator.
pub(crate) struct Lines<'a> {
    rest: &'a [u8],
    line: usize,
    done: bool,
}

impl<'a> Lines<'a> {
    /// Iterates over the lines of `bytes`.
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Lines {
            rest: bytes,
            line: 0,
            done: bytes.is_empty(),
        }
    }

    /// The bytes not yet returned.
    pub(crate) fn remaining(&self) -> usize {
        self.rest.len()
    }
}

impl<'a> Iterator for Lines<'a> {
    type Item = (usize, &'a [u8]);

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        self.line += 1;
        let (line, rest) = match self.rest.iter().position(|&b| b == b'\n') {
            Some(i) => (&self.rest[..i], &self.rest[i + 1..]),
            None => {
                self.done = true;
                (self.rest, &self.rest[self.rest.len()..])
            }
        };
        self.rest = rest;
        if rest.is_empty() {
            self.done = true;
        }
        let line = line.strip_suffix(b"\r").unwrap_or(line);
        Some((self.line, line))
    }
}

/// The part of a line before a `#` comment.
pub(crate) fn strip_comment(line: &[u8]) -> &[u8] {
    match line.iter().position(|&b| b == b'#') {
        Some(i) => &line[..i],
        None => line,
    }
}

/// Whitespace-separated tokens of a line.
pub(crate) fn tokens(line: &[u8]) -> impl Iterator<Item = &[u8]> {
    line.split(u8::is_ascii_whitespace)
        .filter(|t| !t.is_empty())
}

/// The first token of the first non-blank, non-comment line.
pub(crate) fn first_token(bytes: &[u8]) -> Option<&[u8]> {
    Lines::new(bytes)
        .take(10_000)
        .find_map(|(_, line)| tokens(strip_comment(line)).next())
}

/// A decimal floating-point number (accepts `nan`/`inf`, which callers reject as non-finite).
pub(crate) fn parse_f64(token: &[u8]) -> Option<f64> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

/// A decimal integer, optionally signed.
pub(crate) fn parse_i64(token: &[u8]) -> Option<i64> {
    std::str::from_utf8(token).ok()?.parse().ok()
}

/// A token for an error message: lossy UTF-8, at most 40 characters.
pub(crate) fn show(token: &[u8]) -> String {
    let s = String::from_utf8_lossy(token);
    if s.chars().count() > 40 {
        let cut: String = s.chars().take(40).collect();
        format!("{cut}...")
    } else {
        s.into_owned()
    }
}

/// Reads the three coordinates `x y z` of vertex `vertex` (0-based) on line `line` from
/// `toks`; `what` names the statement in the error (e.g. "`v`"). Errors: a missing or
/// non-numeric coordinate ([`MeshError::Parse`]) or a non-finite one ([`MeshError::NonFinite`]).
pub(crate) fn parse_xyz<'a>(
    toks: &mut impl Iterator<Item = &'a [u8]>,
    format: crate::mesh::MeshFormat,
    line: usize,
    vertex: usize,
    what: &str,
) -> Result<[f64; 3], crate::mesh::MeshError> {
    use crate::mesh::MeshError;
    let mut xyz = [0.0f64; 3];
    for (k, c) in xyz.iter_mut().enumerate() {
        let tok = toks.next().ok_or_else(|| {
            MeshError::parse(
                format,
                Some(line),
                format!("vertex {vertex} has {k} coordinates; {what} needs x y z"),
            )
        })?;
        *c = parse_f64(tok).ok_or_else(|| {
            MeshError::parse(
                format,
                Some(line),
                format!("vertex coordinate {:?} is not a number", show(tok)),
            )
        })?;
    }
    if !xyz.iter().all(|c| c.is_finite()) {
        return Err(MeshError::NonFinite {
            format: Some(format),
            vertex,
            line: Some(line),
        });
    }
    Ok(xyz)
}
