//! Numbers as JSON text a program can trust: the shortest text that reads back to the value.
//!
//! `serde_json` writes an `f64` as its shortest round-trip decimal, but a `f32` put into a
//! [`Value`] is widened to `f64` first, and its widened value prints with all its binary digits
//! (`0.800000011920929` for `0.8f32`). [`f32`](fn@f32) goes through the `f32`'s own shortest decimal
//! instead, so `0.8f32` prints `0.8` and reads back (as an `f32`) to the same value. Times are
//! counted in microseconds by the core's clock ([`morphmatch_core::motion::Instant`]); [`secs`]
//! rounds seconds to the microsecond, so `3.458333` prints instead of `3.4583329999999997`.
//! A non-finite number, which JSON cannot hold, becomes `null`.
//!
//! The JSON of every `--json` command and of `watch`'s event lines goes through these (the fields
//! are listed in docs/json.md).

use serde_json::Value;

/// A `f32` as the JSON number of its shortest decimal (`0.8f32` as `0.8`); `null` if not finite.
pub fn f32(x: f32) -> Value {
    if !x.is_finite() {
        return Value::Null;
    }
    // Display gives the shortest decimal that reads back to the same f32; read as f64 it is the
    // f64 nearest that decimal, whose own shortest text is the same decimal (at most 9 digits).
    let v: f64 = x.to_string().parse().unwrap_or(f64::from(x));
    serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)
}

/// Each `f32` of a slice as [`f32`](fn@f32) does.
pub fn f32s(xs: &[f32]) -> Value {
    Value::Array(xs.iter().map(|&x| f32(x)).collect())
}

/// A key point feature (`[x, y, z, t, m]`, each as [`f32`](fn@f32) does).
pub fn feature(f: &morphmatch_core::motion::Feature) -> Value {
    f32s(&[f.p[0], f.p[1], f.p[2], f.t, f.m])
}

/// Seconds rounded to the microsecond (the core's clock), as a JSON number; `null` if not finite.
pub fn secs(t: f64) -> Value {
    round(t, 6)
}

/// `x` rounded to `digits` decimals, as the JSON number of its shortest text; `null` if not
/// finite.
pub fn round(x: f64, digits: i32) -> Value {
    if !x.is_finite() {
        return Value::Null;
    }
    let scale = 10f64.powi(digits);
    let r = (x * scale).round() / scale;
    // Past 2^53 / scale the rounding cannot be expressed; the value is kept as it is.
    let v = if r.is_finite() { r } else { x };
    serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)
}

/// A `f64` as the JSON number of its shortest round-trip text; `null` if not finite.
pub fn f64(x: f64) -> Value {
    serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number)
}

/// A rate or a ratio for people: `x` at `digits` significant digits, trailing zeros dropped
/// (`30.00003` at 7, `30` at 6 for `30.00003000003`).
pub fn significant(x: f64, digits: usize) -> String {
    if !x.is_finite() || x == 0.0 {
        return x.to_string();
    }
    let s = format!("{:.*e}", digits.saturating_sub(1), x);
    s.parse::<f64>().map_or(s, |v| v.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn f32_prints_its_shortest_decimal_and_reads_back() {
        assert_eq!(f32(0.8).to_string(), "0.8");
        assert_eq!(f32(1.25).to_string(), "1.25");
        assert_eq!(f32(f32::NAN), Value::Null);
        assert_eq!(f32(f32::INFINITY), Value::Null);
        for x in [
            0.1f32,
            1.0 / 3.0,
            123_456.79,
            1e-7,
            f32::MAX,
            f32::MIN_POSITIVE,
            -2.5e-3,
        ] {
            let text = f32(x).to_string();
            assert_eq!(text.parse::<f32>().unwrap(), x, "{text}");
            assert!(text.len() <= x.to_string().len() + 4, "{text} for {x}");
        }
    }

    #[test]
    fn secs_rounds_to_the_microsecond() {
        assert_eq!(secs(3.458_333 - 3e-16).to_string(), "3.458333");
        assert_eq!(secs(3.458_333 + 4e-10).to_string(), "3.458333");
        assert_eq!(secs(0.0).to_string(), "0.0");
        assert_eq!(secs(12.5).to_string(), "12.5");
        assert_eq!(secs(f64::NAN), Value::Null);
        let t = 415_000_001_f64 / 1e6;
        assert_eq!(secs(t).to_string(), "415.000001");
    }

    #[test]
    fn significant_digits_for_people() {
        assert_eq!(significant(30.0 + 3e-5, 6), "30");
        assert_eq!(significant(30.0 + 3e-5, 7), "30.00003");
        assert_eq!(significant(119.880_12, 6), "119.88");
        assert_eq!(significant(0.0, 6), "0");
    }
}
