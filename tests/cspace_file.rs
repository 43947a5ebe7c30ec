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
