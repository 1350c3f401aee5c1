//! How each fuzz target turns its input bytes into a parser call, shared by the cargo-fuzz targets
//! (`fuzz_targets/*.rs`) and by the corpus replay test (`tests/it/fuzz_corpus.rs`), which both
//! include this file with `#[path]`.
//!
//! Each function returns `Ok(())` when the input parses, or the parser's typed error as text when
//! it is rejected; a broken invariant (two readers disagreeing, a parsed pack failing its own
//! validation, a non-finite decoded feature) panics, which the fuzzer reports as a crash and the
//! test as a failure.

use morphmatch::core::pack::{checksum, validate, Pack, MAGIC, VERSION, VERSION_1};
use morphmatch::core::Feature;
use morphmatch::io::formats::asf_amc::{parse_asf, AmcReader};
use morphmatch::io::formats::bvh::{parse_str, BvhReader};
use morphmatch::io::formats::csv::CsvReader;
use morphmatch::io::formats::{read_stream, Layout, ReadOptions};

/// The skeleton the AMC half is read against when the ASF half is absent or rejected.
const FALLBACK_ASF: &str =
    ":root\n order TX TY TZ RX RY RZ\n:bonedata\n begin\n  name a\n  dof rx rz\n end\n";

/// BVH: the frame-at-a-time reader on the bytes and, when they are UTF-8, the whole-text parser;
/// both must accept or reject alike and, when both accept, give the same series.
pub fn bvh(data: &[u8]) -> Result<(), String> {
    let streamed = BvhReader::new(data, "f", &ReadOptions::default())
        .and_then(|mut r| read_stream(&mut r, "f"));
    if let Ok(text) = std::str::from_utf8(data) {
        let whole = parse_str(text, "f");
        if let (Ok(a), Ok(b)) = (&whole, &streamed) {
            assert_eq!(
                a.all_series(),
                b.all_series(),
                "whole and streamed BVH differ"
            );
        }
        assert_eq!(
            whole.is_ok(),
            streamed.is_ok(),
            "whole-text BVH {:?}, streamed {:?}",
            whole.as_ref().err().map(ToString::to_string),
            streamed.as_ref().err().map(ToString::to_string),
        );
    }
    streamed.map(drop).map_err(|e| e.to_string())
}

/// ASF/AMC: the input is an ASF text, a NUL byte, then an AMC text (no NUL: all AMC). The AMC is
/// read against the ASF's skeleton, or against a two-bone fallback when the ASF is rejected.
/// `Ok` only when both halves parse.
pub fn asf_amc(data: &[u8]) -> Result<(), String> {
    let (asf, amc) = match data.iter().position(|&b| b == 0) {
        Some(i) => (&data[..i], &data[i + 1..]),
        None => (&b""[..], data),
    };
    let parsed = std::str::from_utf8(asf)
        .map_err(|e| e.to_string())
        .and_then(|t| parse_asf(t, "s.asf").map_err(|e| e.to_string()));
    let (skel, asf_err) = match parsed {
        Ok(s) => (s, None),
        Err(e) => (
            parse_asf(FALLBACK_ASF, "s.asf").expect("the fallback skeleton parses"),
            Some(e),
        ),
    };
    AmcReader::new(amc, "m.amc", skel, &ReadOptions::default())
        .and_then(|mut r| read_stream(&mut r, "m.amc"))
        .map_err(|e| e.to_string())?;
    asf_err.map_or(Ok(()), Err)
}

/// Delimited text. The first byte picks the options (its value mod 3): 0 a header line, 1 the
/// `kinect20` preset, 2 a column map (`time,a.x,_,b.rz`); the rest is the file.
pub fn csv(data: &[u8]) -> Result<(), String> {
    let Some((&sel, rest)) = data.split_first() else {
        return Err("empty input".into());
    };
    let opts = match sel % 3 {
        0 => ReadOptions::default(),
        1 => ReadOptions {
            layout: Layout::Kinect20,
            ..Default::default()
        },
        _ => ReadOptions {
            columns: Some(vec!["time".into(), "a.x".into(), "_".into(), "b.rz".into()]),
            sequence: None,
            ..Default::default()
        },
    };
    CsvReader::new(rest, "f.csv", &opts)
        .and_then(|mut r| read_stream(&mut r, "f.csv"))
        .map(drop)
        .map_err(|e| e.to_string())
}

/// Template packs. The first byte picks whether the rest is parsed as is (even) or first given a
/// valid magic, version 1 and checksum (odd), so that the fuzzer explores the grammar behind the
/// CRC instead of stopping at it. A pack that parses must pass [`validate`], and every part of it
/// must be readable, its decoded features finite.
pub fn pack(data: &[u8]) -> Result<(), String> {
    let Some((&sel, rest)) = data.split_first() else {
        return Err("empty input".into());
    };
    let mut bytes = rest.to_vec();
    if sel & 1 == 1 && bytes.len() >= 10 {
        bytes[..4].copy_from_slice(&MAGIC);
        // Bit 1 picks version 2 (with its settings section), else version 1.
        let version = if sel & 2 == 2 { VERSION } else { VERSION_1 };
        bytes[4..6].copy_from_slice(&version.to_le_bytes());
        let n = bytes.len() - 4;
        let c = checksum(&bytes[..n]);
        bytes[n..].copy_from_slice(&c.to_le_bytes());
    }
    let p = Pack::<8>::parse(&bytes).map_err(|e| e.to_string())?;
    assert_eq!(
        validate(&bytes).map(|h| h.settings),
        Ok(p.settings()),
        "a parsed pack fails validate or reads other settings"
    );
    let s = p.settings();
    let cfg = s.config();
    assert!(cfg.hop >= 1 && !s.scales().is_empty(), "no hop or scales");
    assert!(
        s.scales().iter().all(|x| *x > 0.0 && *x <= 4.0),
        "a scale out of range"
    );
    assert!((0.0..=1.0).contains(&s.overlap), "overlap out of range");
    assert!(
        cfg.motion_gate.is_none_or(|g| g >= 1.0) && cfg.budget != Some(0),
        "gate or budget out of range"
    );
    assert!(
        cfg.refine.is_none_or(|f| f > 0.0 && f <= 1.0),
        "refinement out of range"
    );
    let mut out = [Feature::default(); 64];
    for j in 0..=p.joints() {
        let _ = p.joint(j);
    }
    for k in 0..=p.templates() {
        let Some(t) = p.template(k) else { continue };
        let _ = (t.label(), t.threshold(), t.frames());
        for j in 0..=p.joints() {
            if let Ok(n) = t.features(j, &mut out) {
                assert!(
                    out[..n].iter().all(|f| f.is_finite()),
                    "a decoded feature is not finite"
                );
            }
        }
        let _ = t.spring_sample(t.spring_frames().saturating_sub(1), 0);
    }
    Ok(())
}
