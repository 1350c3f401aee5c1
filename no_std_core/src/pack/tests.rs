//! Unit tests of the pack: each grammar item, parsing back what was emitted, every corruption
//! and truncation rejected, the emitter's errors.

use super::emit::{JointSpec, PackParts, TemplateSpec};
use super::parse::{
    check_crc, feature, header, joint_entry, joint_features, sample, setting_record,
    settings_section, short_str, spring_block, template, to_error, validate, Res,
};
use super::settings::Settings;
use super::view::{Header, JointInfo, Pack};
use super::wire::{checksum, KindTag, SettingTag, CHECKSUM_LEN, HEADER_LEN, VERSION};
use crate::error::{Capacity, EmitError, PackError};
use crate::matcher::{FeatureMode, MatcherConfig};
use crate::motion::{Feature, JointKind, Sample};
use crate::simplify::assign_masses;
use proptest::prelude::*;

const A: [Feature; 2] = [
    Feature::new([0.0; 3], 0.0, 0.5),
    Feature::new([90.0, 0.0, 0.0], 1.0, 0.5),
];
const B: [Feature; 3] = [
    Feature::new([1.0, 2.0, 3.0], 0.0, 0.25),
    Feature::new([4.0, 5.0, 6.0], 0.5, 0.5),
    Feature::new([7.0, 8.0, 9.0], 1.0, 0.25),
];
const SPRING: [Sample; 4] = [
    [1.0, 2.0, 3.0],
    [4.0, 5.0, 6.0],
    [7.0, 8.0, 9.0],
    [10.0, 11.0, 12.0],
];

/// The two-joint, two-template pack of [`build_v2`] in version 1: the same bytes without the
/// settings section. Layout: header 0..24, joint "elbow" 24..35, "hand" 35..45; template 0 at
/// 45 (label 46..50, thresholds 50..58, frames 58..62, joint 0's count at 62, features 64..104,
/// joint 1's count at 104, features 106..166, spring frames at 166, samples 168..216);
/// template 1 at 216.
fn build() -> Vec<u8> {
    v1_of(&build_v2())
}

/// Bytes of [`build_v2`]'s settings section (three scales), its length field included.
const SETTINGS: usize = 56;

/// `v2` (a version 2 pack with a settings section of [`SETTINGS`] bytes) in version 1.
fn v1_of(v2: &[u8]) -> Vec<u8> {
    let mut b = v2[..HEADER_LEN].to_vec();
    b[4..6].copy_from_slice(&1u16.to_le_bytes());
    b.extend_from_slice(&v2[HEADER_LEN + SETTINGS..]);
    reseal(&mut b);
    b
}

/// The settings of [`build_v2`]: none of them the default.
fn custom_settings() -> Settings {
    Settings {
        hop: 4,
        scales: [0.75, 1.0, 1.5, 0.0],
        scale_count: 3,
        compete: false,
        hold: 12,
        overlap: 0.5,
        motion_gate: None,
        budget: Some(1800),
        mode: FeatureMode::Incremental,
        refine: Some(0.5),
    }
}

/// A two-joint, two-template pack of version 2 with [`custom_settings`]: header 0..24, the
/// settings section 24..80 (its length at 24, records from 26: hop at 26, scales at 32,
/// compete at 46, hold at 49, overlap at 55, motion gate at 61, budget at 67, features at 73),
/// then the layout of [`build`] 56 bytes later.
fn build_v2() -> Vec<u8> {
    let joints = [
        JointSpec {
            kind: JointKind::Angle,
            weight: 1.0,
            name: "elbow",
        },
        JointSpec {
            kind: JointKind::Linear,
            weight: 0.5,
            name: "hand",
        },
    ];
    let f0: [&[Feature]; 2] = [&A, &B];
    let f1: [&[Feature]; 2] = [&B, &A];
    let templates = [
        TemplateSpec {
            label: "wave",
            threshold: 40.0,
            spring_threshold: 12.0,
            frames: 30,
            features: &f0,
            spring: &SPRING,
        },
        TemplateSpec {
            label: "bow",
            threshold: 55.5,
            spring_threshold: 0.0,
            frames: 45,
            features: &f1,
            spring: &[],
        },
    ];
    let parts = PackParts {
        lambda: 128.0,
        epsilon: 10.0,
        fps: 30.0,
        settings: custom_settings(),
        joints: &joints,
        templates: &templates,
    };
    let mut buf = vec![0; parts.buffer_len().unwrap()];
    assert_eq!(parts.emit(&mut buf), Ok(buf.len()));
    buf
}

/// Recompute the trailing checksum after an edit.
fn reseal(b: &mut [u8]) {
    let n = b.len() - CHECKSUM_LEN;
    let c = checksum(&b[..n]);
    b[n..].copy_from_slice(&c.to_le_bytes());
}

fn put_f32(b: &mut [u8], at: usize, v: f32) {
    b[at..at + 4].copy_from_slice(&v.to_le_bytes());
}

/// The error of a grammar function on `input`, offsets counted in `input`.
fn err<T: core::fmt::Debug>(input: &[u8], r: Res<'_, T>) -> PackError {
    to_error(r.unwrap_err(), input.len())
}

fn f32s(vals: &[f32]) -> Vec<u8> {
    vals.iter().flat_map(|v| v.to_le_bytes()).collect()
}

#[test]
fn kind_tags_round_trip_and_unknown_tags_are_errors() {
    assert_eq!(KindTag::try_from(0), Ok(KindTag::Angle));
    assert_eq!(KindTag::try_from(1), Ok(KindTag::Linear));
    assert_eq!(KindTag::try_from(2), Err(2));
    assert_eq!(JointKind::from(KindTag::Linear), JointKind::Linear);
    assert_eq!(KindTag::from(JointKind::Angle) as u8, 0);
}

#[test]
fn grammar_header() {
    let b = build();
    let (rest, h) = header(&b).unwrap();
    assert_eq!(b.len() - rest.len(), HEADER_LEN);
    assert_eq!(
        h,
        Header {
            version: 1,
            settings: Settings::version_1(30.0),
            joints: 2,
            templates: 2,
            lambda: 128.0,
            epsilon: 10.0,
            fps: 30.0
        }
    );
    let h = &b[..HEADER_LEN];
    let edit = |at: usize, bytes: &[u8]| {
        let mut c = h.to_vec();
        c[at..at + bytes.len()].copy_from_slice(bytes);
        c
    };
    let c = edit(0, b"MMPX");
    assert_eq!(err(&c, header(&c)), PackError::BadMagic);
    let c = edit(4, &3u16.to_le_bytes());
    assert_eq!(
        err(&c, header(&c)),
        PackError::UnsupportedVersion { version: 3 }
    );
    let c = edit(6, &1u16.to_le_bytes());
    assert_eq!(err(&c, header(&c)), PackError::BadFlags { flags: 1 });
    let c = edit(8, &0u16.to_le_bytes());
    assert_eq!(err(&c, header(&c)), PackError::NoJoints);
    let c = edit(12, &(-1.0f32).to_le_bytes());
    assert_eq!(err(&c, header(&c)), PackError::Negative { offset: 12 });
    let c = edit(16, &f32::NAN.to_le_bytes());
    assert_eq!(err(&c, header(&c)), PackError::NonFinite { offset: 16 });
    let c = edit(20, &0.0f32.to_le_bytes());
    assert_eq!(err(&c, header(&c)), PackError::BadFrameRate { offset: 20 });
    let c = edit(20, &f32::INFINITY.to_le_bytes());
    assert_eq!(err(&c, header(&c)), PackError::NonFinite { offset: 20 });
    let c = &h[..21];
    assert_eq!(err(c, header(c)), PackError::Truncated { offset: 20 });
}

#[test]
fn grammar_short_str() {
    assert_eq!(short_str(b"\x03abcd").unwrap(), (&b"d"[..], "abc"));
    assert_eq!(short_str(b"\x00").unwrap(), (&b""[..], ""));
    let c = b"\x02\xff\xfe";
    assert_eq!(err(c, short_str(c)), PackError::BadUtf8 { offset: 1 });
    let c = b"\x05ab";
    assert_eq!(err(c, short_str(c)), PackError::Truncated { offset: 1 });
    let c = b"";
    assert_eq!(err(c, short_str(c)), PackError::Truncated { offset: 0 });
}

#[test]
fn grammar_joint_entry() {
    let mut c = vec![1u8];
    c.extend(f32s(&[0.5]));
    c.extend(b"\x04hand");
    let (rest, j) = joint_entry(&c).unwrap();
    assert!(rest.is_empty());
    assert_eq!(
        j,
        JointInfo {
            kind: JointKind::Linear,
            weight: 0.5,
            name: "hand"
        }
    );
    let mut d = c.clone();
    d[0] = 7;
    assert_eq!(
        err(&d, joint_entry(&d)),
        PackError::BadKind { offset: 0, tag: 7 }
    );
    let mut d = c.clone();
    d[1..5].copy_from_slice(&(-0.1f32).to_le_bytes());
    assert_eq!(err(&d, joint_entry(&d)), PackError::Negative { offset: 1 });
    let d = &c[..8];
    assert_eq!(err(d, joint_entry(d)), PackError::Truncated { offset: 6 });
}

#[test]
fn grammar_feature_and_joint_features() {
    let raw = f32s(&[1.0, 2.0, 3.0, 0.5, 0.25]);
    assert_eq!(
        feature(&raw).unwrap().1,
        Feature::new([1.0, 2.0, 3.0], 0.5, 0.25)
    );
    let block = |fs: &[[f32; 5]]| {
        let mut c = (fs.len() as u16).to_le_bytes().to_vec();
        for f in fs {
            c.extend(f32s(f));
        }
        c
    };
    let good = block(&[[0.0, 0.0, 0.0, 0.0, 0.5], [1.0, 1.0, 1.0, 1.0, 0.5]]);
    let (rest, (n, bytes)) = joint_features(&good).unwrap();
    assert_eq!((rest.len(), n, bytes.len()), (0, 2, 40));
    let c = block(&[]);
    assert_eq!(
        err(&c, joint_features(&c)),
        PackError::NoKeyPoints { offset: 0 }
    );
    let c = block(&[[0.0, 0.0, 0.0, 0.5, 0.5], [0.0, 0.0, 0.0, 0.4, 0.5]]);
    assert_eq!(
        err(&c, joint_features(&c)),
        PackError::BadTime { offset: 22 }
    );
    let c = block(&[[0.0, 0.0, 0.0, 1.5, 1.0]]);
    assert_eq!(
        err(&c, joint_features(&c)),
        PackError::BadTime { offset: 2 }
    );
    let c = block(&[[0.0, 0.0, 0.0, -0.1, 1.0]]);
    assert_eq!(
        err(&c, joint_features(&c)),
        PackError::BadTime { offset: 2 }
    );
    let c = block(&[[0.0, 0.0, 0.0, 0.0, 1.5], [0.0, 0.0, 0.0, 1.0, -0.5]]);
    assert_eq!(
        err(&c, joint_features(&c)),
        PackError::BadMass { offset: 22 }
    );
    let c = block(&[[0.0, 0.0, 0.0, 0.0, 0.5], [0.0, 0.0, 0.0, 1.0, 0.498]]);
    assert_eq!(
        err(&c, joint_features(&c)),
        PackError::BadMass { offset: 0 }
    );
    let c = block(&[[0.0, 0.0, 0.0, 0.0, 0.5], [0.0, 0.0, 0.0, 1.0, 0.5009]]);
    assert!(joint_features(&c).is_ok(), "within the tolerance");
    let c = block(&[[0.0, f32::NAN, 0.0, 0.0, 1.0]]);
    assert_eq!(
        err(&c, joint_features(&c)),
        PackError::NonFinite { offset: 6 }
    );
    let c = &good[..30];
    assert_eq!(
        err(c, joint_features(c)),
        PackError::Truncated { offset: 2 }
    );
}

#[test]
fn grammar_sample_and_spring_block() {
    let mut c = 2u16.to_le_bytes().to_vec();
    c.extend(f32s(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]));
    let (rest, (m, raw)) = spring_block(&c, 1).unwrap();
    assert_eq!((rest.len(), m, raw.len()), (0, 2, 24));
    assert_eq!(sample(&raw[12..]).unwrap().1, [4.0, 5.0, 6.0]);
    assert_eq!(
        err(&c, spring_block(&c, 2)),
        PackError::Truncated { offset: 2 }
    );
    assert_eq!(spring_block(&[0, 0], 31).unwrap().1 .0, 0);
    c[10..14].copy_from_slice(&f32::NEG_INFINITY.to_le_bytes());
    assert_eq!(
        err(&c, spring_block(&c, 1)),
        PackError::NonFinite { offset: 10 }
    );
}

#[test]
fn grammar_template() {
    let b = build();
    let body = &b[45..b.len() - CHECKSUM_LEN];
    let (rest, t) = template(body, 2).unwrap();
    assert_eq!(body.len() - rest.len(), 216 - 45);
    assert_eq!(
        (t.label, t.threshold, t.spring_threshold, t.frames),
        ("wave", 40.0, 12.0, 30)
    );
    assert_eq!(
        (t.features.len(), t.spring_frames, t.spring.len()),
        (104, 2, 48)
    );
    let mut c = body.to_vec();
    put_f32(&mut c, 5, -1.0);
    assert_eq!(err(&c, template(&c, 2)), PackError::Negative { offset: 5 });
}

#[test]
fn grammar_checksum() {
    let b = build();
    assert_eq!(check_crc(&b).unwrap().len(), b.len() - CHECKSUM_LEN);
    let mut c = b.clone();
    *c.last_mut().unwrap() ^= 1;
    let stored = u32::from_le_bytes(c[c.len() - 4..].try_into().unwrap());
    assert_eq!(
        check_crc(&c),
        Err(PackError::ChecksumMismatch {
            stored,
            computed: stored ^ (1 << 24)
        })
    );
    assert_eq!(
        check_crc(&b[..HEADER_LEN]),
        Err(PackError::Truncated { offset: HEADER_LEN })
    );
}

#[test]
fn parse_reads_everything_back() {
    let b = build();
    let p = Pack::<4>::parse(&b).unwrap();
    assert_eq!((p.joints(), p.templates()), (2, 2));
    assert_eq!((p.lambda(), p.epsilon(), p.fps()), (128.0, 10.0, 30.0));
    assert_eq!(
        p.joint(1),
        Some(JointInfo {
            kind: JointKind::Linear,
            weight: 0.5,
            name: "hand"
        })
    );
    assert_eq!(p.joint(0).unwrap().name, "elbow");
    assert_eq!(p.joint(2), None);
    assert!(p.template(2).is_none());
    let t = p.template(0).unwrap();
    assert_eq!(
        (t.key_points(0), t.key_points(1), t.key_points(2)),
        (Some(2), Some(3), None)
    );
    let mut out = [Feature::default(); 3];
    assert_eq!(t.features(1, &mut out), Ok(3));
    assert_eq!(out, B);
    assert_eq!(
        t.features(1, &mut out[..2]),
        Err(PackError::CapacityExceeded {
            what: Capacity::KeyPoints,
            capacity: 2
        })
    );
    assert_eq!(
        t.features(5, &mut out),
        Err(PackError::NoSuchJoint { joint: 5 })
    );
    assert_eq!(t.spring_frames(), 2);
    assert_eq!(t.spring_sample(1, 0), Some([7.0, 8.0, 9.0]));
    assert_eq!(t.spring_sample(1, 1), Some([10.0, 11.0, 12.0]));
    assert_eq!(t.spring_sample(2, 0), None);
    assert_eq!(t.spring_sample(0, 2), None);
    let t = p.template(1).unwrap();
    assert_eq!(
        (t.label(), t.threshold(), t.frames(), t.spring_frames()),
        ("bow", 55.5, 45, 0)
    );
    assert_eq!(t.features(0, &mut out), Ok(3));
    assert_eq!(out, B);
    assert_eq!(validate(&b).unwrap().templates, 2);
}

#[test]
fn parse_errors_in_order() {
    let b = build();
    assert_eq!(
        Pack::<1>::parse(&b).unwrap_err(),
        PackError::CapacityExceeded {
            what: Capacity::Templates,
            capacity: 1
        }
    );
    assert_eq!(
        Pack::<0>::parse(&b).unwrap_err().to_string(),
        "capacity exceeded: more than 0 templates"
    );
    // The version is named before the checksum is checked.
    let mut c = b.clone();
    c[4] = 9;
    assert_eq!(
        Pack::<4>::parse(&c).unwrap_err(),
        PackError::UnsupportedVersion { version: 9 }
    );
    let mut c = b.clone();
    c[0] = b'X';
    assert_eq!(Pack::<4>::parse(&c).unwrap_err(), PackError::BadMagic);
    assert_eq!(
        Pack::<4>::parse(b"MM").unwrap_err(),
        PackError::Truncated { offset: 2 }
    );
    assert_eq!(
        Pack::<4>::parse(b"").unwrap_err(),
        PackError::Truncated { offset: 0 }
    );
    assert_eq!(
        Pack::<4>::parse(b"PK\x03\x04").unwrap_err(),
        PackError::BadMagic
    );
    // A value error behind a valid checksum is found at its offset.
    let mut c = b.clone();
    put_f32(&mut c, 25, -2.0);
    reseal(&mut c);
    assert_eq!(
        Pack::<4>::parse(&c).unwrap_err(),
        PackError::Negative { offset: 25 }
    );
    let mut c = b.clone();
    c[24] = 3;
    reseal(&mut c);
    assert_eq!(
        Pack::<4>::parse(&c).unwrap_err(),
        PackError::BadKind { offset: 24, tag: 3 }
    );
    let mut c = b.clone();
    put_f32(&mut c, 64 + 20 + 12, 0.5);
    put_f32(&mut c, 64 + 12, 0.7);
    reseal(&mut c);
    assert_eq!(
        Pack::<4>::parse(&c).unwrap_err(),
        PackError::BadTime { offset: 84 }
    );
    // One template fewer declared: the second becomes trailing bytes.
    let mut c = b.clone();
    c[10] = 1;
    reseal(&mut c);
    assert_eq!(
        Pack::<4>::parse(&c).unwrap_err(),
        PackError::TrailingBytes { offset: 216 }
    );
    // One more declared: the bytes run out where the third would start.
    let mut c = b.clone();
    c[10] = 3;
    reseal(&mut c);
    let end = b.len() - CHECKSUM_LEN;
    assert_eq!(
        Pack::<4>::parse(&c).unwrap_err(),
        PackError::Truncated { offset: end }
    );
}

#[test]
fn every_single_byte_corruption_is_rejected() {
    let b = build();
    for i in 0..b.len() {
        for flip in [0x01u8, 0x80, 0xff] {
            let mut c = b.clone();
            c[i] ^= flip;
            assert!(
                Pack::<4>::parse(&c).is_err(),
                "byte {i} ^ {flip:#x} accepted"
            );
        }
    }
    // Past the version, every corruption is caught by the checksum.
    let mut c = b.clone();
    c[100] ^= 0x10;
    assert!(matches!(
        Pack::<4>::parse(&c),
        Err(PackError::ChecksumMismatch { .. })
    ));
}

#[test]
fn every_truncation_and_extension_is_rejected() {
    let b = build();
    for n in 0..b.len() {
        assert!(
            Pack::<4>::parse(&b[..n]).is_err(),
            "truncated to {n} accepted"
        );
    }
    let mut c = b.clone();
    c.push(0);
    assert!(Pack::<4>::parse(&c).is_err());
}

#[test]
fn emit_rejects_parts_the_format_cannot_hold() {
    let joints = [JointSpec {
        kind: JointKind::Angle,
        weight: 1.0,
        name: "j",
    }];
    let f: [&[Feature]; 1] = [&A];
    let t = |label, features, spring| TemplateSpec {
        label,
        threshold: 1.0,
        spring_threshold: 0.0,
        frames: 10,
        features,
        spring,
    };
    let parts = |joints, templates| PackParts {
        lambda: 1.0,
        epsilon: 1.0,
        fps: 30.0,
        settings: Settings::defaults(30.0),
        joints,
        templates,
    };
    let mut buf = [0u8; 512];
    let ok = [t("a", &f, &[])];
    let n = parts(&joints, &ok).buffer_len().unwrap();
    assert_eq!(
        parts(&joints, &ok).emit(&mut buf[..n - 1]),
        Err(EmitError::BufferTooSmall { needed: n })
    );
    let long = "x".repeat(256);
    let bad = [t(&long, &f, &[])];
    assert_eq!(
        parts(&joints, &bad).emit(&mut buf),
        Err(EmitError::LabelTooLong { template: 0 })
    );
    let two: [&[Feature]; 2] = [&A, &A];
    let bad = [t("a", &two, &[])];
    assert_eq!(
        parts(&joints, &bad).emit(&mut buf),
        Err(EmitError::Shape { template: 0 })
    );
    let bad_j = [JointSpec {
        weight: f32::NAN,
        ..joints[0]
    }];
    assert_eq!(
        parts(&bad_j, &ok).emit(&mut buf),
        Err(EmitError::Invalid(PackError::NonFinite { offset: 81 }))
    );
    assert_eq!(
        parts(&[], &[]).emit(&mut buf),
        Err(EmitError::Invalid(PackError::NoJoints))
    );
    let heavy = [Feature::new([0.0; 3], 0.0, 0.9)];
    let hf: [&[Feature]; 1] = [&heavy];
    let bad = [t("a", &hf, &[])];
    assert!(matches!(
        parts(&joints, &bad).emit(&mut buf),
        Err(EmitError::Invalid(PackError::BadMass { .. }))
    ));
    let named = [JointSpec {
        name: &long,
        ..joints[0]
    }];
    assert_eq!(
        parts(&named, &ok).emit(&mut buf),
        Err(EmitError::NameTooLong { joint: 0 })
    );
}

/// Valid settings of any kind.
fn settings() -> impl Strategy<Value = Settings> {
    (
        (
            1u32..1000,
            prop::collection::vec(0.01f32..=4.0, 1..=4),
            any::<bool>(),
            any::<u32>(),
        ),
        (
            0.0f32..=1.0,
            prop::option::of(1.0f32..100.0),
            prop::option::of(1u32..u32::MAX),
        ),
        (any::<bool>(), prop::option::of(0.01f32..=1.0)),
    )
        .prop_map(
            |((hop, sc, compete, hold), (overlap, motion_gate, budget), (batch, refine))| {
                let mut scales = [0.0; 4];
                scales[..sc.len()].copy_from_slice(&sc);
                Settings {
                    hop,
                    scales,
                    scale_count: sc.len(),
                    compete,
                    hold,
                    overlap,
                    motion_gate,
                    budget,
                    mode: if batch && refine.is_none() {
                        FeatureMode::Batch
                    } else {
                        FeatureMode::Incremental
                    },
                    refine,
                }
            },
        )
}

/// Sorted times in [0, 1] with the simplifier's masses.
fn key_points() -> impl Strategy<Value = Vec<Feature>> {
    prop::collection::vec((prop::array::uniform3(-1e4f32..1e4), 0.0f32..=1.0), 1..6).prop_map(
        |mut v| {
            v.sort_by(|a, b| a.1.total_cmp(&b.1));
            let mut f: Vec<Feature> = v
                .into_iter()
                .map(|(p, t)| Feature::new(p, t, 0.0))
                .collect();
            assign_masses(&mut f);
            f
        },
    )
}

proptest! {
    #[test]
    fn emit_then_parse_round_trips(
        joints in prop::collection::vec(("\\PC{0,6}", any::<bool>(), 0.0f32..10.0), 1..4),
        templates in prop::collection::vec(
            ("\\PC{0,10}", 0.0f32..1e4, 0.0f32..1e4, any::<u32>(), 0usize..3, prop::collection::vec(key_points(), 4)),
            0..4,
        ),
        spring_values in prop::collection::vec(prop::array::uniform3(-1e3f32..1e3), 12),
        (lambda, epsilon, fps) in (0.0f32..500.0, 0.0f32..50.0, 0.5f32..1000.0),
        settings in settings(),
    ) {
        let jn = joints.len();
        let js: Vec<JointSpec> = joints
            .iter()
            .map(|(n, lin, w)| JointSpec {
                kind: if *lin { JointKind::Linear } else { JointKind::Angle },
                weight: *w,
                name: n,
            })
            .collect();
        let feats: Vec<Vec<&[Feature]>> = templates
            .iter()
            .map(|t| t.5[..jn].iter().map(Vec::as_slice).collect())
            .collect();
        let ts: Vec<TemplateSpec> = templates
            .iter()
            .zip(&feats)
            .map(|(t, f)| TemplateSpec {
                label: &t.0,
                threshold: t.1,
                spring_threshold: t.2,
                frames: t.3,
                features: f,
                spring: &spring_values[..t.4 * jn],
            })
            .collect();
        let parts = PackParts { lambda, epsilon, fps, settings, joints: &js, templates: &ts };
        let mut buf = vec![0; parts.buffer_len().unwrap()];
        prop_assert_eq!(parts.emit(&mut buf), Ok(buf.len()));
        let p = Pack::<4>::parse(&buf).unwrap();
        prop_assert_eq!((p.lambda(), p.epsilon(), p.fps()), (lambda, epsilon, fps));
        prop_assert_eq!((p.version(), p.settings()), (VERSION, settings));
        prop_assert_eq!(p.joints(), jn);
        for (j, spec) in js.iter().enumerate() {
            let info = p.joint(j).unwrap();
            prop_assert_eq!((info.kind, info.weight, info.name), (spec.kind, spec.weight, spec.name));
        }
        prop_assert_eq!(p.templates(), ts.len());
        let mut out = [Feature::default(); 8];
        for (k, spec) in ts.iter().enumerate() {
            let t = p.template(k).unwrap();
            prop_assert_eq!(t.label(), spec.label);
            prop_assert_eq!((t.threshold(), t.spring_threshold(), t.frames()), (spec.threshold, spec.spring_threshold, spec.frames));
            for j in 0..jn {
                let n = t.features(j, &mut out).unwrap();
                prop_assert_eq!(&out[..n], spec.features[j]);
                prop_assert_eq!(t.key_points(j), Some(n));
            }
            prop_assert_eq!(t.spring_frames() * jn, spec.spring.len());
            for f in 0..t.spring_frames() {
                for j in 0..jn {
                    prop_assert_eq!(t.spring_sample(f, j), Some(spec.spring[f * jn + j]));
                }
            }
        }
    }

    #[test]
    fn parse_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..300), seal in 0u8..3) {
        let mut b = bytes;
        if seal > 0 && b.len() >= 10 {
            b[..4].copy_from_slice(b"MMPK");
            b[4..6].copy_from_slice(&u16::from(seal).to_le_bytes());
            reseal(&mut b);
        }
        let _ = Pack::<4>::parse(&b);
    }

    /// A settings section of random records behind a valid header: an error or settings that
    /// make a matcher configuration passing the matcher's own checks, never a panic.
    #[test]
    fn settings_never_panic(records in prop::collection::vec((0u8..11, prop::collection::vec(any::<u8>(), 0..18)), 0..10), fit in any::<bool>()) {
        let mut sec = Vec::new();
        for (tag, value) in &records {
            let len = if fit { value.len() } else { value.len() / 2 };
            sec.push(*tag);
            sec.push(len as u8);
            sec.extend_from_slice(value);
        }
        let mut b = build_v2();
        let mut c = b[..HEADER_LEN].to_vec();
        c.extend_from_slice(&(sec.len() as u16).to_le_bytes());
        c.extend_from_slice(&sec);
        c.extend_from_slice(&b.split_off(HEADER_LEN + SETTINGS));
        reseal(&mut c);
        if let Ok(h) = validate(&c) {
            let cfg = h.settings.config();
            prop_assert!(cfg.check().is_ok() && cfg.check_options().is_ok());
        }
    }
}

#[test]
fn v2_round_trips_its_settings_and_reads_as_v1_without_them() {
    let b = build_v2();
    let p = Pack::<4>::parse(&b).unwrap();
    assert_eq!((p.version(), p.settings()), (2, custom_settings()));
    assert_eq!(validate(&b).unwrap().settings, custom_settings());
    let cfg: MatcherConfig = p.settings().into();
    assert_eq!((cfg.hop, cfg.scale_count, cfg.compete), (4, 3, None));
    assert_eq!(
        (cfg.budget, cfg.motion_gate, cfg.refine),
        (Some(1800), None, Some(0.5))
    );
    assert!(cfg.check().is_ok() && cfg.check_options().is_ok());
    // The version 1 form of the same pack: the same templates, the settings of its time (a
    // 0.3 s hold, a third of overlap), otherwise the defaults.
    let v1b = build();
    let v1 = Pack::<4>::parse(&v1b).unwrap();
    assert_eq!(
        (v1.version(), v1.settings()),
        (1, Settings::version_1(30.0))
    );
    assert_eq!(v1.template(1).unwrap(), p.template(1).unwrap());
    let old = v1.settings().config();
    assert_eq!(
        old.compete.map(|c| (c.hold, c.overlap)),
        Some((9, 1.0 / 3.0))
    );
    let d = Settings::defaults(30.0).config();
    assert_eq!(d.compete.map(|c| (c.hold, c.overlap)), Some((15, 0.0)));
    assert_eq!((d.hop, d.motion_gate, d.budget), (2, Some(2.0), None));
    assert_eq!(
        Settings {
            hold: d.compete.map_or(0, |c| c.hold),
            overlap: 0.0,
            ..v1.settings()
        },
        Settings::defaults(30.0)
    );
}

/// A version 2 header of fps 30 followed by the section `records`, for the grammar's tests.
fn section(records: &[u8]) -> Vec<u8> {
    let mut c = (records.len() as u16).to_le_bytes().to_vec();
    c.extend_from_slice(records);
    c
}

fn rec(tag: u8, value: &[u8]) -> Vec<u8> {
    let mut r = vec![tag, value.len() as u8];
    r.extend_from_slice(value);
    r
}

#[test]
fn grammar_settings_section() {
    // Empty: every default.
    let c = section(&[]);
    assert_eq!(
        settings_section(&c, 30.0).unwrap(),
        (&[][..], Settings::defaults(30.0))
    );
    // A record left out keeps its default; the section's bytes are all consumed.
    let mut c = section(&rec(1, &7u32.to_le_bytes()));
    c.push(0xaa);
    let (rest, s) = settings_section(&c, 30.0).unwrap();
    assert_eq!((rest, s.hop), (&[0xaa][..], 7));
    assert_eq!(
        s,
        Settings {
            hop: 7,
            ..Settings::defaults(30.0)
        }
    );
    // Tags ascend: a repeat or a step back is named at its record.
    let mut r = rec(4, &3u32.to_le_bytes());
    r.extend(rec(4, &3u32.to_le_bytes()));
    let c = section(&r);
    assert_eq!(
        err(&c, settings_section(&c, 30.0)),
        PackError::SettingOrder { offset: 8, tag: 4 }
    );
    let mut r = rec(4, &3u32.to_le_bytes());
    r.extend(rec(1, &3u32.to_le_bytes()));
    let c = section(&r);
    assert_eq!(
        err(&c, settings_section(&c, 30.0)),
        PackError::SettingOrder { offset: 8, tag: 1 }
    );
    // A record may not run past the section, nor the section past the bytes.
    let mut c = section(&rec(1, &3u32.to_le_bytes()));
    c[0] = 5;
    c.extend([0; 8]);
    assert_eq!(
        err(&c, settings_section(&c, 30.0)),
        PackError::Truncated { offset: 4 }
    );
    let c = section(&rec(1, &3u32.to_le_bytes()))[..5].to_vec();
    assert_eq!(
        err(&c, settings_section(&c, 30.0)),
        PackError::Truncated { offset: 2 }
    );
    let c = [1u8];
    assert_eq!(
        err(&c, settings_section(&c, 30.0)),
        PackError::Truncated { offset: 0 }
    );
}

#[test]
fn grammar_setting_record_tags_and_lengths() {
    let mut s = Settings::defaults(30.0);
    for t in SettingTag::ALL {
        assert_eq!(SettingTag::try_from(t as u8), Ok(t));
    }
    assert_eq!(SettingTag::try_from(0), Err(0));
    assert_eq!(SettingTag::try_from(9), Err(9));
    for tag in [0u8, 9, 200] {
        let c = rec(tag, &[0; 4]);
        assert_eq!(
            err(&c, setting_record(&c, &mut s)),
            PackError::UnknownSetting { offset: 0, tag }
        );
    }
    assert_eq!(
        PackError::UnknownSetting { offset: 30, tag: 9 }.to_string(),
        "unknown setting tag 9 at byte 30"
    );
    for (tag, len) in [
        (1u8, 3u8),
        (2, 0),
        (2, 6),
        (2, 20),
        (3, 4),
        (4, 8),
        (5, 1),
        (6, 5),
        (7, 2),
        (8, 4),
    ] {
        let c = rec(tag, &vec![0; len as usize]);
        assert_eq!(
            err(&c, setting_record(&c, &mut s)),
            PackError::SettingLength {
                offset: 0,
                tag,
                len
            }
        );
    }
    // A value shorter than its length: truncated at the value.
    let c = [1u8, 4, 0];
    assert_eq!(
        err(&c, setting_record(&c, &mut s)),
        PackError::Truncated { offset: 2 }
    );
    assert_eq!(s, Settings::defaults(30.0), "failed records change nothing");
}

/// The error of the record `tag | value`, or the settings it gives.
fn one(tag: u8, value: &[u8]) -> Result<Settings, PackError> {
    let c = rec(tag, value);
    let mut s = Settings::defaults(30.0);
    setting_record(&c, &mut s)
        .map(|_| s)
        .map_err(|e| to_error(e, c.len()))
}

fn bad(setting: SettingTag) -> Result<Settings, PackError> {
    Err(PackError::BadSetting { offset: 2, setting })
}

#[test]
fn grammar_each_setting_and_its_range() {
    let d = Settings::defaults(30.0);
    let u = |v: u32| v.to_le_bytes().to_vec();
    let f = |v: &[f32]| f32s(v);
    assert_eq!(one(1, &u(5)).map(|s| s.hop), Ok(5));
    assert_eq!(one(1, &u(0)), bad(SettingTag::Hop));
    let s = one(2, &f(&[0.5, 4.0])).unwrap();
    assert_eq!(
        (s.scales(), s.scales),
        (&[0.5, 4.0][..], [0.5, 4.0, 0.0, 0.0])
    );
    assert_eq!(
        one(2, &f(&[1.0, 1.0, 1.0, 1.0])).map(|s| s.scale_count),
        Ok(4)
    );
    for x in [0.0, -1.0, 4.5, f32::NAN, f32::INFINITY] {
        assert_eq!(one(2, &f(&[1.0, x])), bad(SettingTag::Scales));
    }
    assert_eq!(one(3, &[0]).map(|s| s.compete), Ok(false));
    assert_eq!(one(3, &[1]).map(|s| s.compete), Ok(true));
    assert_eq!(one(3, &[2]), bad(SettingTag::Compete));
    assert_eq!(one(4, &u(u32::MAX)).map(|s| s.hold), Ok(u32::MAX));
    assert_eq!(one(5, &f(&[1.0])).map(|s| s.overlap), Ok(1.0));
    for x in [-0.1, 1.1, f32::NAN] {
        assert_eq!(one(5, &f(&[x])), bad(SettingTag::Overlap));
    }
    assert_eq!(one(6, &f(&[0.0])).map(|s| s.motion_gate), Ok(None));
    assert_eq!(one(6, &f(&[1.0])).map(|s| s.motion_gate), Ok(Some(1.0)));
    for x in [0.5, -1.0, f32::INFINITY, f32::NAN] {
        assert_eq!(one(6, &f(&[x])), bad(SettingTag::MotionGate));
    }
    assert_eq!(one(7, &u(0)).map(|s| s.budget), Ok(None));
    assert_eq!(one(7, &u(1800)).map(|s| s.budget), Ok(Some(1800)));
    let feat = |mode: u8, refine: f32| {
        let mut v = vec![mode];
        v.extend(f32s(&[refine]));
        one(8, &v).map(|s| (s.mode, s.refine))
    };
    assert_eq!(feat(0, 0.0), Ok((FeatureMode::Incremental, None)));
    assert_eq!(feat(1, 0.0), Ok((FeatureMode::Batch, None)));
    assert_eq!(feat(0, 0.25), Ok((FeatureMode::Incremental, Some(0.25))));
    for (mode, refine) in [(2u8, 0.0f32), (1, 0.5), (0, 1.5), (0, -0.5), (0, f32::NAN)] {
        assert_eq!(
            feat(mode, refine),
            bad(SettingTag::Features).map(|s| (s.mode, s.refine))
        );
    }
    assert_eq!(d.hold, 15);
    assert_eq!(
        PackError::BadSetting {
            offset: 28,
            setting: SettingTag::Hop
        }
        .to_string(),
        "setting hop at byte 28 out of range (at least 1)"
    );
}

#[test]
fn setting_errors_in_a_whole_pack_are_found_at_their_offsets() {
    let b = build_v2();
    let mut c = b.clone();
    c[28..32].copy_from_slice(&0u32.to_le_bytes());
    reseal(&mut c);
    assert_eq!(
        Pack::<4>::parse(&c).unwrap_err(),
        PackError::BadSetting {
            offset: 28,
            setting: SettingTag::Hop
        }
    );
    let mut c = b.clone();
    c[73] = 9;
    reseal(&mut c);
    assert_eq!(
        Pack::<4>::parse(&c).unwrap_err(),
        PackError::UnknownSetting { offset: 73, tag: 9 }
    );
    let mut c = b.clone();
    put_f32(&mut c, 63, 0.5);
    reseal(&mut c);
    assert_eq!(
        Pack::<4>::parse(&c).unwrap_err(),
        PackError::BadSetting {
            offset: 63,
            setting: SettingTag::MotionGate
        }
    );
    // The section one byte longer: the first joint's kind (0) becomes a record's tag; made 5,
    // a tag out of order.
    let mut c = b.clone();
    c[24] += 1;
    reseal(&mut c);
    assert_eq!(
        Pack::<4>::parse(&c).unwrap_err(),
        PackError::UnknownSetting { offset: 80, tag: 0 }
    );
    let mut c = b.clone();
    c[80] = 5;
    c[24] += 1;
    reseal(&mut c);
    assert_eq!(
        Pack::<4>::parse(&c).unwrap_err(),
        PackError::SettingOrder { offset: 80, tag: 5 }
    );
    // Version 2 with the section of version 1's place read as a section: an error.
    let mut c = build();
    c[4] = 2;
    reseal(&mut c);
    assert!(Pack::<4>::parse(&c).is_err());
    for i in 0..b.len() {
        let mut c = b.clone();
        c[i] ^= 0x01;
        assert!(Pack::<4>::parse(&c).is_err(), "byte {i} accepted");
    }
}

#[test]
fn emit_rejects_settings_the_format_cannot_hold() {
    let joints = [JointSpec {
        kind: JointKind::Angle,
        weight: 1.0,
        name: "j",
    }];
    let f: [&[Feature]; 1] = [&A];
    let ts = [TemplateSpec {
        label: "a",
        threshold: 1.0,
        spring_threshold: 0.0,
        frames: 10,
        features: &f,
        spring: &[],
    }];
    let parts = |settings| PackParts {
        lambda: 1.0,
        epsilon: 1.0,
        fps: 30.0,
        settings,
        joints: &joints,
        templates: &ts,
    };
    let d = Settings::defaults(30.0);
    let mut buf = [0u8; 256];
    for count in [0, 5] {
        assert_eq!(
            parts(Settings {
                scale_count: count,
                ..d
            })
            .emit(&mut buf),
            Err(EmitError::ScaleCount { count })
        );
    }
    assert_eq!(
        parts(Settings { hop: 0, ..d }).emit(&mut buf),
        Err(EmitError::Invalid(PackError::BadSetting {
            offset: 28,
            setting: SettingTag::Hop
        }))
    );
    assert_eq!(
        parts(Settings {
            mode: FeatureMode::Batch,
            refine: Some(0.5),
            ..d
        })
        .emit(&mut buf),
        Err(EmitError::Invalid(PackError::BadSetting {
            offset: 75,
            setting: SettingTag::Features
        }))
    );
    assert_eq!(
        parts(Settings {
            budget: Some(0),
            ..d
        })
        .emit(&mut buf)
        .map(|n| Pack::<1>::parse(&buf[..n]).unwrap().settings().budget),
        Ok(None),
        "a budget of 0 is written as none"
    );
}
