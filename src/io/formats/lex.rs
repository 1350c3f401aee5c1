//! Lexical items shared by the parsers: numbers, blanks, words, line ends.
//!
//! Each is a nom parser over `&str` with the [`PErr`] error type. Numbers are scanned by hand
//! (sign, digits, fraction, exponent) and converted by the standard library's correctly rounded
//! `f32` parser: this is the hot loop of every reader. NaN and infinities are refused: `nan` or
//! `inf` is not a number by this grammar, and an overflow such as `1e999` fails with "a finite
//! number".

use super::{PErr, PResult};

/// The length of the decimal number at the start of `s` (`[+-]? (d+ (. d*)? | . d+) ([eE] [+-]? d+)?`), or 0.
fn scan_number(s: &[u8]) -> usize {
    let mut i = 0;
    if matches!(s.first(), Some(b'+' | b'-')) {
        i += 1;
    }
    let int_start = i;
    while s.get(i).is_some_and(u8::is_ascii_digit) {
        i += 1;
    }
    let mut digits = i - int_start;
    if s.get(i) == Some(&b'.') {
        let f = i + 1;
        let mut j = f;
        while s.get(j).is_some_and(u8::is_ascii_digit) {
            j += 1;
        }
        digits += j - f;
        if digits > 0 {
            i = j;
        }
    }
    if digits == 0 {
        return 0;
    }
    if matches!(s.get(i), Some(b'e' | b'E')) {
        let mut j = i + 1;
        if matches!(s.get(j), Some(b'+' | b'-')) {
            j += 1;
        }
        let e = j;
        while s.get(j).is_some_and(u8::is_ascii_digit) {
            j += 1;
        }
        if j > e {
            i = j;
        }
    }
    i
}

/// Powers of ten exactly representable in `f32` (5^10 < 2^24).
const POW10: [f32; 11] = [1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];

/// One pass over a plain decimal `[+-]digits[.digits]`: its length, and its value by Clinger's
/// fast path when the digits, read as an integer m, stay below 2^24 and the fraction has at most
/// 10 digits: `m / 10^k` is then two exact `f32` values and one correctly rounded division, so
/// it equals the standard parser's result. `None` as the value (exponents, long mantissas) sends
/// the caller to the standard parser.
pub fn fast_f32(s: &[u8]) -> (usize, Option<f32>) {
    let (neg, start) = match s.first() {
        Some(b'-') => (true, 1),
        Some(b'+') => (false, 1),
        _ => (false, 0),
    };
    // Digits accumulate in u64 without per-digit checks; the bound is checked once at the end.
    let mut m: u64 = 0;
    let mut i = start;
    while let Some(d) = s.get(i).map(|b| b.wrapping_sub(b'0')).filter(|d| *d < 10) {
        m = m.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    let int_digits = i - start;
    let mut k = 0usize;
    if s.get(i) == Some(&b'.') {
        let f = i + 1;
        let mut j = f;
        while let Some(d) = s.get(j).map(|b| b.wrapping_sub(b'0')).filter(|d| *d < 10) {
            m = m.wrapping_mul(10).wrapping_add(u64::from(d));
            j += 1;
        }
        if int_digits > 0 || j > f {
            k = j - f;
            i = j;
        }
    }
    let digits = int_digits + k;
    if digits == 0
        || digits > 19
        || m >= 1 << 24
        || k >= POW10.len()
        || matches!(s.get(i), Some(b'e' | b'E'))
    {
        return (i, None);
    }
    let v = (m as f32) / POW10[k];
    (i, Some(if neg { -v } else { v }))
}

/// A finite decimal number, as `f32`.
pub fn number(i: &str) -> PResult<'_, f32> {
    if let (n, Some(v)) = fast_f32(i.as_bytes()) {
        return Ok((&i[n..], v));
    }
    let n = scan_number(i.as_bytes());
    if n == 0 {
        return Err(nom::Err::Error(PErr::new(i, "a number")));
    }
    match i[..n].parse::<f32>() {
        Ok(v) if v.is_finite() => Ok((&i[n..], v)),
        _ => PErr::fail(i, "a finite number"),
    }
}

/// A finite decimal number, as `f64` (timestamps).
pub fn number_f64(i: &str) -> PResult<'_, f64> {
    let n = scan_number(i.as_bytes());
    if n == 0 {
        return Err(nom::Err::Error(PErr::new(i, "a number")));
    }
    match i[..n].parse::<f64>() {
        Ok(v) if v.is_finite() => Ok((&i[n..], v)),
        _ => PErr::fail(i, "a finite number"),
    }
}

/// An unsigned decimal integer that fits in `u64`.
pub fn unsigned(i: &str) -> PResult<'_, u64> {
    let n = i.bytes().take_while(u8::is_ascii_digit).count();
    if n == 0 {
        return Err(nom::Err::Error(PErr::new(i, "an unsigned integer")));
    }
    match i[..n].parse::<u64>() {
        Ok(v) => Ok((&i[n..], v)),
        Err(_) => PErr::fail(i, "an integer below 2^64"),
    }
}

/// Spaces and tabs (possibly none).
pub fn blanks(i: &str) -> PResult<'_, &str> {
    let n = i.bytes().take_while(|&b| b == b' ' || b == b'\t').count();
    Ok((&i[n..], &i[..n]))
}

/// Any whitespace, line ends included (possibly none).
pub fn space(i: &str) -> PResult<'_, &str> {
    let n = i
        .bytes()
        .take_while(|b| matches!(b, b' ' | b'\t' | b'\r' | b'\n'))
        .count();
    Ok((&i[n..], &i[..n]))
}

/// A run of non-whitespace characters.
pub fn word(i: &str) -> PResult<'_, &str> {
    let n = i
        .char_indices()
        .find(|(_, c)| c.is_whitespace())
        .map_or(i.len(), |(k, _)| k);
    if n == 0 {
        return Err(nom::Err::Error(PErr::new(i, "a word")));
    }
    Ok((&i[n..], &i[..n]))
}

/// The end of a line: optional blanks, then `\r\n`, `\n` or the end of the input.
pub fn line_end(i: &str) -> PResult<'_, ()> {
    let (r, _) = blanks(i)?;
    if r.is_empty() {
        return Ok((r, ()));
    }
    if let Some(r) = r.strip_prefix("\r\n").or_else(|| r.strip_prefix('\n')) {
        return Ok((r, ()));
    }
    Err(nom::Err::Error(PErr::new(r, "end of line")))
}

/// The rest of the line, without its line end, trimmed.
pub fn rest_of_line(i: &str) -> PResult<'_, &str> {
    let n = i.find('\n').unwrap_or(i.len());
    let line = i[..n].trim();
    let r = if n < i.len() { &i[n + 1..] } else { &i[n..] };
    Ok((r, line))
}

/// The keyword `k` followed by a blank, line end or the end of input.
pub fn keyword<'a>(k: &'static str) -> impl Fn(&'a str) -> PResult<'a, &'a str> {
    move |i: &'a str| match i.strip_prefix(k) {
        Some(r) if r.is_empty() || r.starts_with(|c: char| c.is_whitespace()) => {
            Ok((r, &i[..k.len()]))
        }
        _ => Err(nom::Err::Error(PErr::new(i, k))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers() {
        assert_eq!(number("1.5 x"), Ok((" x", 1.5)));
        assert_eq!(number("-0.25e2,"), Ok((",", -25.0)));
        assert_eq!(number(".5"), Ok(("", 0.5)));
        assert_eq!(number("3."), Ok(("", 3.0)));
        assert_eq!(number("7e"), Ok(("e", 7.0)));
        assert_eq!(number("7.62852e-016"), Ok(("", 7.62852e-16)));
        assert!(matches!(number("nan"), Err(nom::Err::Error(_))));
        assert!(matches!(number("inf"), Err(nom::Err::Error(_))));
        assert!(matches!(number("-"), Err(nom::Err::Error(_))));
        assert!(matches!(number("1e999"), Err(nom::Err::Failure(_))));
        assert_eq!(number_f64("642926216"), Ok(("", 642926216.0)));
    }

    #[test]
    fn fast_path_equals_std() {
        let mut rng = fastrand::Rng::with_seed(3);
        for _ in 0..200_000 {
            let int = rng.u32(0..100_000);
            let digits = rng.usize(0..8);
            let frac: String = (0..digits)
                .map(|_| char::from(b'0' + rng.u8(0..10)))
                .collect();
            let sign = if rng.bool() { "-" } else { "" };
            let s = if digits == 0 {
                format!("{sign}{int}")
            } else {
                format!("{sign}{int}.{frac}")
            };
            let want: f32 = s.parse().unwrap();
            assert_eq!(number(&s).unwrap().1.to_bits(), want.to_bits(), "{s}");
        }
        assert_eq!(fast_f32(b"16777216").1, None);
        assert_eq!(fast_f32(b"1e5").1, None);
        assert_eq!(fast_f32(b"."), (0, None));
        assert_eq!(fast_f32(b"-"), (1, None));
        assert_eq!(fast_f32(b"-.5 "), (3, Some(-0.5)));
        assert_eq!(number("-0.0").unwrap().1.to_bits(), (-0.0f32).to_bits());
    }

    #[test]
    fn integers() {
        assert_eq!(unsigned("4000000000\n"), Ok(("\n", 4_000_000_000)));
        assert!(matches!(
            unsigned("99999999999999999999"),
            Err(nom::Err::Failure(_))
        ));
        assert!(unsigned("x").is_err());
    }

    #[test]
    fn blanks_space_word() {
        assert_eq!(blanks(" \t x"), Ok(("x", " \t ")));
        assert_eq!(space(" \r\n x"), Ok(("x", " \r\n ")));
        assert_eq!(word("Hips {"), Ok((" {", "Hips")));
        assert!(word(" ").is_err());
    }

    #[test]
    fn line_ends() {
        assert_eq!(line_end("  \r\nx"), Ok(("x", ())));
        assert_eq!(line_end(""), Ok(("", ())));
        assert!(line_end(" 1").is_err());
        assert_eq!(rest_of_line(" Left Arm \r\nx"), Ok(("x", "Left Arm")));
    }

    #[test]
    fn keywords() {
        assert_eq!(keyword("ROOT")("ROOT Hips"), Ok((" Hips", "ROOT")));
        assert!(keyword("ROOT")("ROOTS").is_err());
    }
}
