//! `merge` (contract §9): shards of one build, in any order, back into the file an unsharded
//! build writes. Shard `I` holds the full grid's configurations
//! `[⌊I·n₀/N⌋·s₀, ⌊(I+1)·n₀/N⌋·s₀)` (`s₀` = configurations per first-axis value), so its bits and
//! clearances are copied to that offset; the CRCs follow from identical section bytes.
//!
//! Refused (exit 2, naming the files): a file that is not a shard, shards of different scenes,
//! grids or options, a duplicate shard and a missing one. Shards are read one at a time, so the
//! peak is the merged file plus one shard.

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use super::shard::{self, Shard};
use crate::cspace::{Axis, Bitmap, CSpaceFile, Header};
use crate::error::{Error, Result};

/// What must agree between shards: everything in the header but the shard's own first axis,
/// its counts and the per-run keys (`backend`, `band`, the header checksum).
#[derive(Debug, PartialEq)]
struct Identity {
    scene: String,
    scene_sha256: String,
    safe_distance: u64,
    point_spacing: Option<u64>,
    clearance_cap: u64,
    certified: bool,
    rest_axes: Vec<Axis>,
    axis0: Value,
    count: usize,
    axis0_count: usize,
    clearance: bool,
    bodies: Value,
}

impl Identity {
    fn of(h: &Header, clearance: bool, count: usize, axis0_count: usize) -> Identity {
        Identity {
            scene: h.scene.clone(),
            scene_sha256: h.scene_sha256.clone(),
            safe_distance: h.safe_distance.to_bits(),
            point_spacing: h.point_spacing.map(f64::to_bits),
            clearance_cap: h.clearance_cap.to_bits(),
            certified: h.certified,
            rest_axes: h.axes[1..].to_vec(),
            axis0: h
                .extra
                .get(shard::KEY_AXIS0)
                .cloned()
                .unwrap_or(Value::Null),
            count,
            axis0_count,
            clearance,
            bodies: h.extra.get("bodies").cloned().unwrap_or(Value::Null),
        }
    }

    /// The first field that differs, for the error message. Grids and options come before the
    /// scene hash, which changes with them.
    fn differs(&self, o: &Identity) -> &'static str {
        if self.rest_axes != o.rest_axes
            || self.axis0 != o.axis0
            || self.axis0_count != o.axis0_count
        {
            "different grids (axes)"
        } else if self.count != o.count {
            "different shard counts N"
        } else if (
            self.safe_distance,
            self.point_spacing,
            self.clearance_cap,
            self.certified,
            self.clearance,
        ) != (
            o.safe_distance,
            o.point_spacing,
            o.clearance_cap,
            o.certified,
            o.clearance,
        ) {
            "different options (safe_distance, point_spacing, clearance_cap, --certified or --clearance)"
        } else {
            "different scenes (scene name, scene_sha256 or bodies)"
        }
    }
}

/// Merge shard files into one [`CSpaceFile`]; `progress` advances once per shard read.
pub fn merge(paths: &[PathBuf], progress: &indicatif::ProgressBar) -> Result<CSpaceFile> {
    if paths.is_empty() {
        return Err(Error::input("merge: no shard files given"));
    }
    let names = |ps: &[&Path]| {
        ps.iter()
            .map(|p| crate::term::shown(&p).to_string())
            .collect::<Vec<_>>()
            .join(" and ")
    };
    let mut first: Option<(PathBuf, Identity)> = None;
    let mut seen: Vec<Option<PathBuf>> = Vec::new();
    let mut out: Option<CSpaceFile> = None;
    let mut inner = 0usize;
    let mut band = 0u64;
    let mut backends: Vec<String> = Vec::new();
    for p in paths {
        let f = CSpaceFile::read(p)?;
        let h = &f.header;
        let (index, count, n0) = h
            .extra
            .get(shard::KEY)
            .and_then(shard::parse_key)
            .ok_or_else(|| {
                Error::input(format!(
                    "{}: not a shard (no `shard` header key; build it with --shard I/N)",
                    crate::term::shown(&p)
                ))
            })?;
        if count == 0 || index >= count || count > n0 {
            return Err(Error::input(format!(
                "{}: header key `shard` = {index}/{count} of an axis of {n0} values is not a valid shard",
                crate::term::shown(&p)
            )));
        }
        let id = Identity::of(h, f.clearance.is_some(), count, n0);
        match &first {
            None => {
                let axis0: Axis = h
                    .extra
                    .get(shard::KEY_AXIS0)
                    .and_then(|v| serde_json::from_value(v.clone()).ok())
                    .filter(|a: &Axis| a.check().is_ok() && a.count == n0)
                    .ok_or_else(|| {
                        Error::input(format!(
                            "{}: header key `{}` is missing or does not describe an axis of {n0} values",
                            crate::term::shown(&p),
                            shard::KEY_AXIS0
                        ))
                    })?;
                let mut axes = h.axes.clone();
                axes[0] = axis0;
                inner = axes[1..].iter().map(|a| a.count).product();
                let total = resources_check(p, n0, inner, f.clearance.is_some())?;
                let mut header = h.clone();
                header.axes = axes;
                for k in [
                    shard::KEY,
                    shard::KEY_AXIS0,
                    "header_crc32",
                    "band",
                    "backend",
                ] {
                    header.extra.remove(k);
                }
                out = Some(CSpaceFile {
                    header,
                    occupancy: Bitmap::new(total),
                    clearance: f.clearance.as_ref().map(|_| vec![half::f16::ZERO; total]),
                });
                seen = vec![None; count];
                first = Some((p.clone(), id));
            }
            Some((p0, id0)) if *id0 != id => {
                return Err(Error::input(format!(
                    "merge: {}: {}",
                    names(&[p0, p]),
                    id0.differs(&id)
                )));
            }
            _ => {}
        }
        let sh = Shard { index, count };
        let (lo, hi) = sh.range(n0);
        let axis0: Axis = serde_json::from_value(first.as_ref().unwrap().1.axis0.clone())
            .expect("checked on the first shard");
        // The shard's own first axis must be exactly its sub-range: catches a renamed or
        // hand-edited header before bits land at the wrong offset.
        if sh.sub_axis(&axis0).ok().as_ref() != Some(&h.axes[0]) {
            return Err(Error::input(format!(
                "{}: header says shard {index}/{count}, but its first axis is not indices {lo}..{hi} of `{}`",
                crate::term::shown(&p),
                axis0.name
            )));
        }
        if let Some(prev) = &seen[index] {
            return Err(Error::input(format!(
                "merge: {}: both are shard {index}/{count} (duplicate)",
                names(&[prev, p])
            )));
        }
        seen[index] = Some(p.clone());
        let o = out.as_mut().expect("set with the first shard");
        o.occupancy.or_bits_at(lo * inner, &f.occupancy);
        if let (Some(dst), Some(src)) = (o.clearance.as_mut(), f.clearance.as_ref()) {
            dst[lo * inner..hi * inner].copy_from_slice(src);
        }
        band += h.extra.get("band").and_then(Value::as_u64).unwrap_or(0);
        if let Some(b) = h.extra.get("backend").and_then(Value::as_str) {
            if !backends.iter().any(|x| x == b) {
                backends.push(b.to_string());
            }
        }
        progress.inc(1);
    }
    let missing: Vec<String> = seen
        .iter()
        .enumerate()
        .filter(|(_, s)| s.is_none())
        .map(|(i, _)| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(Error::input(format!(
            "merge: shard(s) {} of {} missing (given: {})",
            missing.join(", "),
            seen.len(),
            names(&paths.iter().map(|p| p.as_path()).collect::<Vec<_>>())
        )));
    }
    let mut o = out.expect("at least one shard");
    o.header
        .extra
        .insert("backend".into(), json!(backends.join("+")));
    o.header.extra.insert("band".into(), json!(band));
    Ok(o)
}

/// Bytes `merge` holds for a merged grid of `total` configurations: bits twice (bitmap and
/// serialized bytes), clearance twice, plus one shard being read.
pub fn memory_needed(total: u64, clearance: bool) -> u64 {
    let per = if clearance { 2.0 * 0.125 + 4.0 } else { 0.25 };
    crate::resources::estimate(total, per * 1.5, 64 << 20)
}

/// Refuse (exit 2) a merged grid that does not fit in memory; returns its configuration count.
fn resources_check(p: &Path, n0: usize, inner: usize, clearance: bool) -> Result<usize> {
    let total = (n0 as u64).saturating_mul(inner as u64);
    let est = memory_needed(total, clearance);
    crate::resources::check_memory(
        &format!(
            "merge: {}: a merged grid of {total} configurations",
            crate::term::shown(&p)
        ),
        est,
    )?;
    usize::try_from(total)
        .map_err(|_| Error::input(format!("{}: grid too large", crate::term::shown(&p))))
}
