//! The `.cspace` reader refuses bad magic, unknown versions, truncation and CRC mismatches
//! with clear errors, and never panics on arbitrary or corrupted bytes.

use confmap::cspace::{Axis, Bitmap, CSpaceFile};
use half::f16;
use rand::{Rng, SeedableRng};

fn cases(default: usize) -> usize {
    std::env::var("CONFMAP_TEST_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(default)
}

fn sample(clearance: bool) -> CSpaceFile {
    let axes = vec![
        Axis {
            name: "t".into(),
            min: 0.0,
            step: 30.0,
            count: 12,
            wrap: true,
        },
        Axis {
            name: "e".into(),
            min: -10.0,
            step: 10.0,
            count: 8,
            wrap: false,
        },
    ];
    let mut bm = Bitmap::new(96);
    for i in (0..96).step_by(7) {
        bm.set(i, true);
    }
    let clr = clearance.then(|| (0..96).map(|i| f16::from_f32(i as f32 * 0.5)).collect());
    CSpaceFile::new("test", "00", 5.0, Some(5.0), 100.0, axes, bm, clr)
}

#[test]
fn round_trip_with_and_without_clearance() {
    for c in [false, true] {
        let mut f = sample(c);
        let bytes = f.to_bytes();
        let g = CSpaceFile::parse(&bytes).unwrap();
        assert_eq!(g.occupancy, f.occupancy);
        assert_eq!(g.clearance, f.clearance);
        assert_eq!(g.header, f.header);
        // Layout per contract §2.
        assert_eq!(&bytes[..8], b"CSPACE01");
        let n = u64::from_le_bytes(bytes[8..16].try_into().unwrap()) as usize;
        let start = (16 + n).div_ceil(64) * 64;
        assert_eq!(
            &bytes[start..start + 8],
            &f.occupancy.words()[0].to_le_bytes()
        );
        let h: serde_json::Value = serde_json::from_slice(&bytes[16..16 + n]).unwrap();
        assert_eq!(
            h["sections"]["occupancy"]["crc32"].as_u64().unwrap() as u32,
            crc32fast::hash(&f.occupancy.to_le_bytes())
        );
    }
}

#[test]
fn refuses_bad_files_with_clear_errors() {
    let bytes = sample(true).to_bytes();
    let err = |b: &[u8]| CSpaceFile::parse(b).unwrap_err().to_string();
    let mut bad_magic = bytes.clone();
    bad_magic[0] = b'X';
    assert!(err(&bad_magic).contains("bad magic"));
    assert!(err(&bytes[..bytes.len() - 1]).contains("truncated"));
    assert!(err(&bytes[..10]).contains("truncated"));
    let mut flipped = bytes.clone();
    let last = flipped.len() - 1;
    flipped[last] ^= 0x40;
    assert!(err(&flipped).contains("CRC-32 mismatch"));
    // Unknown major version.
    let n = u64::from_le_bytes(bytes[8..16].try_into().unwrap()) as usize;
    let text = std::str::from_utf8(&bytes[16..16 + n]).unwrap().replacen(
        "\"version\":1",
        "\"version\":2",
        1,
    );
    let mut v2 = bytes.clone();
    v2[16..16 + n].copy_from_slice(text.as_bytes());
    assert!(err(&v2).contains("unknown version 2"));
}

#[test]
fn never_panics_on_corrupted_or_random_bytes() {
    let good = sample(true).to_bytes();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(42);
    let n = cases(3000);
    let mut refused = 0;
    for _ in 0..n {
        let mut b = good.clone();
        match rng.random_range(0..4) {
            0 => {
                let k = rng.random_range(1..8);
                for _ in 0..k {
                    let i = rng.random_range(0..b.len());
                    b[i] = rng.random();
                }
            }
            1 => b.truncate(rng.random_range(0..b.len())),
            2 => {
                let i = rng.random_range(8..16);
                b[i] = rng.random();
            }
            _ => {
                b = (0..rng.random_range(0..400))
                    .map(|_| rng.random())
                    .collect()
            }
        }
        let r = std::panic::catch_unwind(|| CSpaceFile::parse(&b).map(|_| ()));
        let r = r.expect("parser panicked");
        refused += r.is_err() as usize;
    }
    eprintln!("{refused} of {n} corrupted inputs refused (the rest changed only JSON whitespace or padding)");
    assert!(refused > n * 9 / 10);
}

/// The header JSON of `bytes` and the bytes from `data_start` on.
fn split(bytes: &[u8]) -> (serde_json::Value, Vec<u8>) {
    let n = u64::from_le_bytes(bytes[8..16].try_into().unwrap()) as usize;
    let h = serde_json::from_slice(&bytes[16..16 + n]).unwrap();
    (h, bytes[(16 + n).div_ceil(64) * 64..].to_vec())
}

/// A file from a header and data, without `header_crc32` (as written before it existed).
fn join_old(mut h: serde_json::Value, data: &[u8]) -> Vec<u8> {
    h.as_object_mut().unwrap().remove("header_crc32");
    let json = serde_json::to_vec(&h).unwrap();
    let mut out = b"CSPACE01".to_vec();
    out.extend_from_slice(&(json.len() as u64).to_le_bytes());
    out.extend_from_slice(&json);
    out.resize((16 + json.len()).div_ceil(64) * 64, 0);
    out.extend_from_slice(data);
    out
}

/// `sample(true)` written the old way with `edit` applied to its header.
fn old_with(edit: impl FnOnce(&mut serde_json::Value)) -> Vec<u8> {
    let (mut h, data) = split(&sample(true).to_bytes());
    edit(&mut h);
    join_old(h, &data)
}

fn refusal(b: &[u8]) -> String {
    CSpaceFile::from_bytes(b).unwrap_err().to_string()
}

#[test]
fn header_crc32_is_the_last_key_and_covers_the_header() {
    let bytes = sample(true).to_bytes();
    let n = u64::from_le_bytes(bytes[8..16].try_into().unwrap()) as usize;
    let json = bytes[16..16 + n].to_vec();
    let text = std::str::from_utf8(&json).unwrap();
    let at = text.rfind("\"header_crc32\":\"").expect("key written");
    let digits = &text[at + 16..at + 24];
    assert_eq!(&text[at + 24..], "\"}", "last key, exactly as contract §2");
    assert!(digits
        .chars()
        .all(|c| c.is_ascii_hexdigit() && !c.is_ascii_uppercase()));
    let mut z = json.clone();
    z[at + 16..at + 24].copy_from_slice(b"00000000");
    assert_eq!(format!("{:08x}", crc32fast::hash(&z)), digits);
    // Written once, not once more on every rewrite.
    let mut again = CSpaceFile::from_bytes(&bytes).unwrap();
    assert_eq!(again.to_bytes(), bytes);
    // One changed digit in the header (δ 5 → 6) is caught.
    let mut one = bytes.clone();
    let d = text.find("\"safe_distance\":5").unwrap() + 16;
    one[16 + d] = b'6';
    assert!(
        refusal(&one).contains("header: CRC-32 mismatch"),
        "{}",
        refusal(&one)
    );
    // So is a flipped byte in a section name (it would silently drop the clearance section).
    let mut flip = bytes.clone();
    let c = text.find("\"clearance\":{").unwrap() + 5;
    flip[16 + c] ^= 0x01;
    assert!(refusal(&flip).contains("CRC-32 mismatch"));
    // A header_crc32 not written as the contract says is refused, not ignored.
    let spaced = text.replacen("\"header_crc32\":\"", "\"header_crc32\": \"", 1);
    let (_, data) = split(&bytes);
    let mut b = b"CSPACE01".to_vec();
    b.extend_from_slice(&(spaced.len() as u64).to_le_bytes());
    b.extend_from_slice(spaced.as_bytes());
    b.resize((16 + spaced.len()).div_ceil(64) * 64, 0);
    b.extend_from_slice(&data);
    assert!(refusal(&b).contains("header_crc32"), "{}", refusal(&b));
}

#[test]
fn old_files_without_header_crc32_still_read() {
    let f = sample(true);
    let old = old_with(|_| {});
    assert!(!String::from_utf8_lossy(&old).contains("header_crc32"));
    let g = CSpaceFile::from_bytes(&old).unwrap();
    assert_eq!(g.occupancy, f.occupancy);
    assert_eq!(g.clearance, f.clearance);
    // And on disk, through the bounded reader.
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("old.cspace");
    std::fs::write(&p, &old).unwrap();
    assert_eq!(CSpaceFile::read(&p).unwrap().occupancy, f.occupancy);
}

#[test]
fn refuses_nonsense_headers() {
    use serde_json::json;
    type Edit = Box<dyn FnOnce(&mut serde_json::Value)>;
    let cases: Vec<(Edit, &str)> = vec![
        (
            Box::new(|h| h["sections"]["clearancf"] = h["sections"]["clearance"].take()),
            "unknown section `clearancf`",
        ),
        (
            Box::new(|h| h["sections"]["extra"] = json!({})),
            "unknown section `extra`",
        ),
        (
            Box::new(|h| h["safe_distance"] = json!(0.0)),
            "`safe_distance` = 0",
        ),
        (
            Box::new(|h| h["safe_distance"] = json!(-5.0)),
            "`safe_distance` = -5",
        ),
        (
            Box::new(|h| h["clearance_cap"] = json!(-1.0)),
            "`clearance_cap`",
        ),
        (
            Box::new(|h| h["point_spacing"] = json!(0.0)),
            "`point_spacing`",
        ),
        (Box::new(|h| h["axes"][1]["step"] = json!(0.0)), "step > 0"),
        (
            Box::new(|h| h["axes"][1]["step"] = json!(-10.0)),
            "step > 0",
        ),
        (
            Box::new(|h| h["axes"][1]["step"] = json!(1e308)),
            "not a finite angle",
        ),
        (
            Box::new(|h| {
                h["axes"][1]["min"] = json!(1.79e308);
                h["axes"][1]["step"] = json!(1e306);
            }),
            "not a finite angle",
        ),
        (Box::new(|h| h["axes"][1]["count"] = json!(0)), "count is 0"),
        (
            Box::new(|h| h["axes"][1]["name"] = json!("t")),
            "appears twice",
        ),
        (Box::new(|h| h["axes"] = json!([])), "no axes"),
        (
            Box::new(|h| h["axes"][0]["name"] = json!("t\n1")),
            "axis name `t\\n1`",
        ),
        (
            Box::new(|h| h["axes"][0]["name"] = json!("")),
            "axis name ``",
        ),
        (
            Box::new(|h| h["scene"] = json!("x\u{1b}[2J")),
            "scene `x\\u{1b}[2J`",
        ),
        (
            Box::new(|h| h["sections"]["clearance"]["bytes"] = json!(190)),
            "the axes need 192",
        ),
        (
            Box::new(|h| h["sections"]["occupancy"]["bytes"] = json!(8)),
            "the axes need 16",
        ),
        (
            Box::new(|h| h["sections"]["occupancy"]["offset"] = json!(u64::MAX)),
            "truncated",
        ),
        (
            Box::new(|h| h["axes"][1]["count"] = json!(u64::MAX)),
            "too large",
        ),
    ];
    for (edit, want) in cases {
        let m = refusal(&old_with(edit));
        assert!(m.contains(want), "want `{want}`, got `{m}`");
    }
}

#[test]
fn refuses_nan_inf_and_negative_clearances() {
    for (bits, what) in [
        (0x7e00u16, "NaN"),
        (0x7c00, "inf"),
        (0xfc00, "inf"),
        (0xbc00, "-1"),
    ] {
        let (mut h, mut data) = split(&sample(true).to_bytes());
        let off = h["sections"]["clearance"]["offset"].as_u64().unwrap() as usize;
        let i = 37;
        data[off + 2 * i..off + 2 * i + 2].copy_from_slice(&bits.to_le_bytes());
        h["sections"]["clearance"]["crc32"] =
            serde_json::json!(crc32fast::hash(&data[off..off + 192]));
        let m = refusal(&join_old(h, &data));
        assert!(m.contains("configuration 37") && m.contains(what), "{m}");
    }
    // -0 is a clearance of zero, not negative.
    let (mut h, mut data) = split(&sample(true).to_bytes());
    let off = h["sections"]["clearance"]["offset"].as_u64().unwrap() as usize;
    data[off..off + 2].copy_from_slice(&0x8000u16.to_le_bytes());
    h["sections"]["clearance"]["crc32"] = serde_json::json!(crc32fast::hash(&data[off..off + 192]));
    CSpaceFile::from_bytes(&join_old(h, &data)).unwrap();
}

#[test]
fn reader_checks_kind_size_and_magic_before_reading() {
    let dir = tempfile::tempdir().unwrap();
    // A FIFO would block a reader that opens it; it is refused from its metadata.
    let fifo = dir.path().join("pipe.cspace");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let m = CSpaceFile::read(&fifo).unwrap_err().to_string();
    assert!(m.contains("not a regular file"), "{m}");
    let m = CSpaceFile::read(dir.path()).unwrap_err().to_string();
    assert!(m.contains("not a regular file"), "{m}");
    // A 64 GiB sparse file of zeros: refused by its magic after 16 bytes, not read whole.
    let big = dir.path().join("zeros.cspace");
    std::fs::File::create(&big)
        .unwrap()
        .set_len(64 << 30)
        .unwrap();
    let m = CSpaceFile::read(&big).unwrap_err().to_string();
    assert!(m.contains("bad magic"), "{m}");
    // A huge header length in a small file.
    let mut b = sample(false).to_bytes();
    b[8..16].copy_from_slice(&(1u64 << 40).to_le_bytes());
    std::fs::write(&big, &b).unwrap();
    let m = CSpaceFile::read(&big).unwrap_err().to_string();
    assert!(
        m.contains("header length") && m.contains("zeros.cspace"),
        "{m}"
    );
}

#[test]
fn old_style_files_never_panic_either() {
    let good = old_with(|_| {});
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    for _ in 0..cases(2000) {
        let mut b = good.clone();
        for _ in 0..rng.random_range(1..6) {
            let i = rng.random_range(0..b.len());
            b[i] = rng.random();
        }
        let r = std::panic::catch_unwind(|| CSpaceFile::from_bytes(&b).map(|_| ()));
        let _ = r.expect("no panic");
    }
}
