//! Joint weights files: one `joint weight` (or `joint,weight`) a line, `#` comments, over the
//! default weights of the clip's joints ([`crate::motion::weights`]).

use std::path::Path;

use super::lex;
use super::FormatError;
use crate::motion::weights::{weights, DEFAULT_WEIGHTING};

/// Parse a weights text: one `joint weight` (or `joint,weight`) a line, `#` comments; joints it
/// does not name keep `base`'s weight. A joint the clip lacks, or a negative or non-finite weight,
/// is an error with its position.
///
/// # Errors
/// [`FormatError::Syntax`].
pub fn parse_weights(
    text: &str,
    file: &str,
    names: &[String],
    base: &[f32],
) -> Result<Vec<f32>, FormatError> {
    let mut w = base.to_vec();
    for (k, line) in text.lines().enumerate() {
        let l = line.split('#').next().unwrap_or("").trim();
        if l.is_empty() {
            continue;
        }
        let col = |s: &str| {
            line[..s.as_ptr() as usize - line.as_ptr() as usize]
                .chars()
                .count()
                + 1
        };
        let mut parts = l.split([',', ' ', '\t']).filter(|s| !s.is_empty());
        let name = parts.next().unwrap_or("");
        let Some(j) = names.iter().position(|n| n == name) else {
            return Err(FormatError::syntax(
                file,
                k + 1,
                col(name),
                "a joint name of the clip",
                format!("{name:?}"),
            ));
        };
        let v = parts.next().unwrap_or("");
        match lex::number(v) {
            Ok(("", x)) if x >= 0.0 => w[j] = x,
            _ => {
                let at = if v.is_empty() { line.len() + 1 } else { col(v) };
                return Err(FormatError::syntax(
                    file,
                    k + 1,
                    at,
                    "a weight (a finite number >= 0)",
                    if v.is_empty() {
                        "end of line".into()
                    } else {
                        format!("{v:?}")
                    },
                ));
            }
        }
        if let Some(extra) = parts.next() {
            return Err(FormatError::syntax(
                file,
                k + 1,
                col(extra),
                "end of line",
                format!("{extra:?}"),
            ));
        }
    }
    Ok(w)
}

/// Read a weights file (see [`parse_weights`]) over the default weights of `names`.
///
/// # Errors
/// [`FormatError`].
pub fn read_weights_file(path: &Path, names: &[String]) -> Result<Vec<f32>, FormatError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| FormatError::Io {
        file: file.clone(),
        source,
    })?;
    parse_weights(&text, &file, names, &weights(names, DEFAULT_WEIGHTING))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn weights_file() {
        let n = names(&["a", "b"]);
        assert_eq!(
            parse_weights("# w\nb 0.5\n", "w", &n, &[1.0, 1.0]).unwrap(),
            vec![1.0, 0.5]
        );
        let e = parse_weights("c 1\n", "w", &n, &[1.0, 1.0])
            .unwrap_err()
            .to_string();
        assert_eq!(e, "w:1:1: expected a joint name of the clip, found \"c\"");
        let e = parse_weights("a,-1\n", "w", &n, &[1.0, 1.0])
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "w:1:3: expected a weight (a finite number >= 0), found \"-1\""
        );
    }
}
