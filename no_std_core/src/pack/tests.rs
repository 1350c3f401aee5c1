//! Unit tests of the pack: each grammar item, parsing back what was emitted, every corruption
//! and truncation rejected, the emitter's errors.

use super::emit::{JointSpec, PackParts, TemplateSpec};
use super::parse::{
    check_crc, feature, header, joint_entry, joint_features, sample, short_str, spring_block,
    template, to_error, validate, Res,
};
use super::view::{Header, JointInfo, Pack};
use super::wire::{checksum, KindTag, CHECKSUM_LEN, HEADER_LEN};
use crate::error::{Capacity, EmitError, PackError};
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

/// A two-joint, two-template pack. Layout: header 0..24, joint "elbow" 24..35, "hand"
/// 35..45; template 0 at 45 (label 46..50, thresholds 50..58, frames 58..62, joint 0's count
/// at 62, features 64..104, joint 1's count at 104, features 106..166, spring frames at 166,
/// samples 168..216); template 1 at 216.
fn build() -> Vec<u8> {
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
    let c = edit(4, &2u16.to_le_bytes());
    assert_eq!(
        err(&c, header(&c)),
        PackError::UnsupportedVersion { version: 2 }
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
        Err(EmitError::Invalid(PackError::NonFinite { offset: 25 }))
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
        let parts = PackParts { lambda, epsilon, fps, joints: &js, templates: &ts };
        let mut buf = vec![0; parts.buffer_len().unwrap()];
        prop_assert_eq!(parts.emit(&mut buf), Ok(buf.len()));
        let p = Pack::<4>::parse(&buf).unwrap();
        prop_assert_eq!((p.lambda(), p.epsilon(), p.fps()), (lambda, epsilon, fps));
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
    fn parse_never_panics(bytes in prop::collection::vec(any::<u8>(), 0..300), seal in any::<bool>()) {
        let mut b = bytes;
        if seal && b.len() >= 10 {
            b[..6].copy_from_slice(b"MMPK\x01\x00");
            reseal(&mut b);
        }
        let _ = Pack::<4>::parse(&b);
    }
}
