//! The full-grid fold straight into packed bits: a configuration collides iff some pair does
//! (OR of codes), its clearance is the minimum over pairs (contract §1), exactly as
//! [`super::combine::fold`] — but the code byte per configuration lives only in a small
//! per-thread chunk, so the peak is the bits (and the f16 clearance), not one byte a
//! configuration (the 6-D triple turret: 157 MB instead of 1.26 GB).
//!
//! The grid is cut into chunks of whole rows (a row = the last axis) whose size is a multiple of
//! 64 configurations, so each chunk owns whole words of the bitmap and the chunks run in
//! parallel. In a chunk every maximal table (and every table a full-grid one would absorb:
//! [`super::combine::reduce_below_full`]) is broadcast row by row as in
//! [`super::combine::broadcast_into`] (a run of the table when it has the last axis, else one
//! value repeated), its row offsets stepped by an odometer instead of a division per row; then
//! the codes are packed eight at a time.

use half::f16;
use half::slice::HalfFloatSliceExt;
use rayon::prelude::*;

use super::combine::reduce_below_full;
use super::pairs::sub_grid;
use super::{PairTable, CODE_BAND, CODE_COLLIDE, CODE_DEEP};
use crate::cspace::Bitmap;
use crate::scene::Scene;

/// Configurations per chunk (about; rounded to whole rows and whole words).
const CHUNK: usize = 1 << 16;

/// The folded C-space: occupancy bits, the band count, the clearance saturated at the cap.
pub struct Folded {
    pub occupancy: Bitmap,
    pub band: usize,
    pub clearance: Option<Vec<f16>>,
}

/// How one maximal table maps the full grid's rows: per prefix axis (all axes but the last) its
/// stride in the table (0 when the table lacks that axis), and whether it has the last axis.
struct Source<'a> {
    table: &'a PairTable,
    strides: Vec<usize>,
    has_last: bool,
}

/// Fold `tables` over the full grid of `scene` into bits; `cap`: clearance saturated there
/// (the tables then carry clearance). `progress` advances by configurations.
pub fn fold_bits(
    scene: &Scene,
    tables: Vec<PairTable>,
    cap: Option<f32>,
    progress: &indicatif::ProgressBar,
) -> Folded {
    fold_bits_chunked(scene, tables, cap, progress, CHUNK)
}

/// [`fold_bits`] with chunks of about `chunk` configurations (tests use tiny ones, so rows,
/// chunks and the odometer's carries are all exercised on small grids).
pub fn fold_bits_chunked(
    scene: &Scene,
    tables: Vec<PairTable>,
    cap: Option<f32>,
    progress: &indicatif::ProgressBar,
    chunk: usize,
) -> Folded {
    let dims = scene.joints.len();
    assert!(dims >= 1, "scenes have joints");
    let maximal = reduce_below_full(scene, tables);
    // A row is the longest run of trailing axes (at most CHUNK configurations) that every table
    // has all or none of: in a table that has them they are its last axes, so a row is one
    // contiguous run of it (the 6-D grid: rows of t3 × e3 = 1080, not 15).
    let count = |j: usize| scene.joints[j].axis.count;
    let mut k0 = dims - 1;
    while k0 > 0 {
        let suffix = k0 - 1..dims;
        let all_or_none = maximal.iter().all(|t| {
            let has = suffix.clone().filter(|j| t.joints.contains(j)).count();
            has == 0 || has == suffix.len()
        });
        if !all_or_none || suffix.clone().map(count).product::<usize>() > chunk {
            break;
        }
        k0 -= 1;
    }
    let row_len: usize = (k0..dims).map(count).product();
    let prefix: Vec<usize> = (0..k0).collect();
    let counts: Vec<usize> = prefix.iter().map(|&j| scene.joints[j].axis.count).collect();
    let rows: usize = counts.iter().product();
    let n = rows * row_len;
    let sources: Vec<Source> = maximal
        .iter()
        .map(|t| {
            let sg = sub_grid(scene, &t.joints);
            Source {
                table: t,
                strides: prefix
                    .iter()
                    .map(|j| {
                        t.joints
                            .iter()
                            .position(|x| x == j)
                            .map_or(0, |k| sg.stride(k))
                    })
                    .collect(),
                has_last: t.joints.contains(&(dims - 1)),
            }
        })
        .collect();
    // Rows per chunk: a multiple of 64/gcd(row_len, 64), so a chunk is whole words.
    let base = 64 / gcd(row_len, 64);
    let chunk_rows = base * (chunk / (base * row_len)).max(1);
    let chunk_cfg = chunk_rows * row_len;
    let mut occupancy = Bitmap::new(n);
    let mut clearance = cap.map(|_| vec![f16::ZERO; n]);
    let mut cl_chunks: Vec<Option<&mut [f16]>> = match clearance.as_mut() {
        Some(c) => c.chunks_mut(chunk_cfg).map(Some).collect(),
        None => (0..n.div_ceil(chunk_cfg)).map(|_| None).collect(),
    };
    let band: usize = occupancy
        .words_mut()
        .par_chunks_mut(chunk_cfg / 64)
        .zip(cl_chunks.par_iter_mut())
        .enumerate()
        .map_init(
            || (Vec::new(), Vec::new()),
            |(codes, dist): &mut (Vec<u8>, Vec<f32>), (c, (words, cl))| {
                let r0 = c * chunk_rows;
                let nrows = chunk_rows.min(rows - r0);
                let len = nrows * row_len;
                codes.clear();
                codes.resize(len, 0);
                if let Some(cap) = cap {
                    dist.clear();
                    dist.resize(len, cap);
                }
                for s in &sources {
                    broadcast_rows(s, &counts, r0, row_len, codes, cap.map(|_| &mut dist[..]));
                }
                if let (Some(cl), Some(cap)) = (cl.as_deref_mut(), cap) {
                    dist.iter_mut().for_each(|d| *d = d.min(cap));
                    // The slice conversion uses the CPU's f16 instructions where it has them
                    // (same rounding as `f16::from_f32`, round to nearest even).
                    cl.convert_from_f32_slice(dist);
                }
                progress.inc(len as u64);
                pack(codes, words)
            },
        )
        .sum();
    Folded {
        occupancy,
        band,
        clearance,
    }
}

/// Broadcast source `s` into the chunk starting at full-grid row `r0`: codes OR, clearance min.
fn broadcast_rows(
    s: &Source,
    counts: &[usize],
    r0: usize,
    row_len: usize,
    codes: &mut [u8],
    mut dist: Option<&mut [f32]>,
) {
    // Odometer over the prefix axes, started at row r0.
    let mut idx = vec![0usize; counts.len()];
    let mut rem = r0;
    for k in (0..counts.len()).rev() {
        idx[k] = rem % counts[k];
        rem /= counts[k];
    }
    let mut o: usize = idx.iter().zip(&s.strides).map(|(i, st)| i * st).sum();
    let src = &s.table.codes;
    let src_d = s.table.clearance.as_deref();
    for (r, row) in codes.chunks_exact_mut(row_len).enumerate() {
        if s.has_last {
            for (d, x) in row.iter_mut().zip(&src[o..o + row_len]) {
                *d |= *x;
            }
        } else {
            let x = src[o];
            if x != 0 {
                row.iter_mut().for_each(|d| *d |= x);
            }
        }
        if let (Some(dd), Some(sd)) = (dist.as_deref_mut(), src_d) {
            let drow = &mut dd[r * row_len..(r + 1) * row_len];
            if s.has_last {
                for (d, x) in drow.iter_mut().zip(&sd[o..o + row_len]) {
                    *d = d.min(*x);
                }
            } else {
                let x = sd[o];
                drow.iter_mut().for_each(|d| *d = d.min(x));
            }
        }
        // Next row: step the last prefix axis, carrying into the ones before.
        for k in (0..counts.len()).rev() {
            idx[k] += 1;
            o += s.strides[k];
            if idx[k] < counts[k] {
                break;
            }
            idx[k] = 0;
            o -= s.strides[k] * counts[k];
        }
    }
}

/// Pack codes into words (bit = [`CODE_COLLIDE`]), eight codes per step; returns the band count
/// (band bit set, deep bit clear: as [`super::pack_codes`]). Whole words take eight aligned
/// loads and count the band by byte lanes, one horizontal sum a word and only where some
/// lane is set (band codes are rare, and `count_ones` without a popcount instruction was a
/// fifth of the fold's time: W1 at 1°).
fn pack(codes: &[u8], words: &mut [u64]) -> usize {
    const ONES: u64 = 0x0101_0101_0101_0101;
    // Gathers bit 0 of each byte into the top byte (byte k → bit 56 + k).
    const GATHER: u64 = 0x0102_0408_1020_4080;
    const HIT: u64 = ONES * CODE_COLLIDE as u64;
    // One byte lane per code: 1 where the band bit is set and the deep bit is not.
    #[inline(always)]
    fn band_lanes(x: u64) -> u64 {
        let in_band = (x >> CODE_BAND.trailing_zeros()) & ONES;
        let deep = (x >> CODE_DEEP.trailing_zeros()) & ONES;
        in_band & !deep
    }
    // The sum of a word's byte lanes (each at most 8, the total at most 64: no carry out).
    #[inline(always)]
    fn lane_sum(acc: u64) -> usize {
        (acc.wrapping_mul(ONES) >> 56) as usize
    }
    // One word of 64 codes: eight aligned loads, the band summed by byte lanes.
    #[inline(always)]
    fn word(c64: &[u8; 64]) -> (u64, usize) {
        let (mut out, mut acc) = (0u64, 0u64);
        for (k, c8) in c64.chunks_exact(8).enumerate() {
            let x = u64::from_le_bytes(c8.try_into().expect("8 bytes"));
            out |= ((x & HIT).wrapping_mul(GATHER) >> 56) << (8 * k);
            acc += band_lanes(x);
        }
        (out, if acc != 0 { lane_sum(acc) } else { 0 })
    }
    let mut band = 0usize;
    for (w, c64) in words.iter_mut().zip(codes.chunks(64)) {
        let (out, b) = match c64.try_into() {
            Ok(full) => word(full),
            // The last, partial word, padded with code 0 (no bit, no band).
            Err(_) => {
                let mut pad = [0u8; 64];
                pad[..c64.len()].copy_from_slice(c64);
                word(&pad)
            }
        };
        *w = out;
        band += b;
    }
    band
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pack_matches_bytewise() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for len in [1usize, 7, 8, 63, 64, 65, 128, 200, 1000] {
            // Codes 0..16: collide, band, deep and the known bit of `engine::known`.
            let random: Vec<u8> = (0..len).map(|_| rng.random_range(0..16u8)).collect();
            // Every lane in the band (the lane sums' largest value), with and without collide.
            for codes in [
                random,
                vec![CODE_BAND; len],
                vec![CODE_BAND | CODE_COLLIDE; len],
            ] {
                let mut words = vec![0u64; len.div_ceil(64)];
                let band = pack(&codes, &mut words);
                let (want, want_band) = super::super::pack_codes(&codes);
                assert_eq!(words, want.words(), "len {len}");
                assert_eq!(band, want_band, "len {len}");
            }
        }
    }
}
