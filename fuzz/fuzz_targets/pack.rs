//! Template packs: never a panic, and a pack that parses has readable parts and settings in
//! range. The first byte picks whether the rest is parsed as is, or first given a valid magic,
//! version (bit 1: 2, with its settings section, else 1) and checksum, so that the fuzzer
//! explores the grammar behind the CRC instead of stopping at it.
#![no_main]

use libfuzzer_sys::fuzz_target;
use morphmatch::core::pack::{checksum, validate, Pack, MAGIC, VERSION, VERSION_1};
use morphmatch::core::Feature;

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let mut bytes = rest.to_vec();
    if sel & 1 == 1 && bytes.len() >= 10 {
        bytes[..4].copy_from_slice(&MAGIC);
        let version = if sel & 2 == 2 { VERSION } else { VERSION_1 };
        bytes[4..6].copy_from_slice(&version.to_le_bytes());
        let n = bytes.len() - 4;
        let c = checksum(&bytes[..n]);
        bytes[n..].copy_from_slice(&c.to_le_bytes());
    }
    let parsed = Pack::<8>::parse(&bytes);
    if let Ok(p) = &parsed {
        assert_eq!(validate(&bytes).map(|h| h.settings), Ok(p.settings()));
        let s = p.settings();
        let cfg = s.config();
        assert!(cfg.hop >= 1 && !s.scales().is_empty());
        assert!(s.scales().iter().all(|x| *x > 0.0 && *x <= 4.0));
        assert!((0.0..=1.0).contains(&s.overlap));
        assert!(cfg.motion_gate.map_or(true, |g| g >= 1.0) && cfg.budget != Some(0));
        assert!(cfg.refine.map_or(true, |f| f > 0.0 && f <= 1.0));
        let mut out = [Feature::default(); 64];
        for j in 0..=p.joints() {
            let _ = p.joint(j);
        }
        for k in 0..=p.templates() {
            let Some(t) = p.template(k) else { continue };
            let _ = (t.label(), t.threshold(), t.frames());
            for j in 0..=p.joints() {
                if let Ok(n) = t.features(j, &mut out) {
                    assert!(out[..n].iter().all(|f| f.is_finite()));
                }
            }
            let _ = t.spring_sample(t.spring_frames().saturating_sub(1), 0);
        }
    }
});
