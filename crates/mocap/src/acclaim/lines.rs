//! Line-level lexing shared by the ASF and AMC parsers: comments, CRLF, numbers.

use std::path::Path;

use crate::MocapError;

/// A line that carries content, with its 1-based number for error messages.
#[derive(Clone, Copy, Debug)]
pub(super) struct Line<'a> {
    pub number: usize,
    pub text: &'a str,
}

/// Lines with content: `#` starts a comment, blank lines are dropped, and the
/// CR of CRLF files (the CMU files have them) goes with the surrounding blanks.
pub(super) fn significant_lines(text: &str) -> impl Iterator<Item = Line<'_>> {
    text.lines().enumerate().filter_map(|(i, raw)| {
        let content = raw.split('#').next().unwrap_or_default().trim();
        (!content.is_empty()).then_some(Line { number: i + 1, text: content })
    })
}

/// The text after each `#`: where exporters leave facts the formats have no field for.
pub(super) fn comments(text: &str) -> impl Iterator<Item = &str> {
    text.lines().filter_map(|raw| raw.split_once('#').map(|(_, comment)| comment.trim()))
}

/// The line number to blame for something missing at the end of a file.
pub(super) fn last_line(text: &str) -> usize {
    text.lines().count().max(1)
}

/// A finite number (NaN and infinities would poison every pose downstream).
pub(super) fn finite(token: &str, what: &str, path: &Path, line: usize) -> Result<f64, MocapError> {
    match token.parse::<f64>() {
        Ok(value) if value.is_finite() => Ok(value),
        Ok(_) => Err(MocapError::value(format!("{what}: '{token}' is not a finite number")).at_line(path, Some(line))),
        Err(_) => Err(MocapError::syntax(format!("{what}: '{token}' is not a number")).at_line(path, Some(line))),
    }
}

/// Exactly `N` finite numbers.
pub(super) fn finite_array<const N: usize>(
    tokens: &[&str],
    what: &str,
    path: &Path,
    line: usize,
) -> Result<[f64; N], MocapError> {
    if tokens.len() != N {
        return Err(MocapError::syntax(format!("{what}: expected {N} numbers, found {}", tokens.len()))
            .at_line(path, Some(line)));
    }
    let mut values = [0.0; N];
    for (value, token) in values.iter_mut().zip(tokens) {
        *value = finite(token, what, path, line)?;
    }
    Ok(values)
}
