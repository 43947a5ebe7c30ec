//! `merge` (contract §9): shards of one build, in any order, back into the file an unsharded
//! build writes. Shard `I` holds the full grid's configurations
//! `[⌊I·n₀/N⌋·s₀, ⌊(I+1)·n₀/N⌋·s₀)` (`s₀` = configurations per first-axis value), so its bits and
//! clearances are copied to that offset; the CRCs follow from identical section bytes.
//!
//! Refused (exit 2, naming the files): a file that is not a shard, shards of different scenes,
//! grids or options, a duplicate shard and a missing one — all from the headers, before any
//! section is read. `confmap merge` ([`merge_to`]) holds the merged occupancy and one shard's
//! sections at a time and streams the clearance into the file, so its peak is about a quarter
//! byte a configuration whatever the clearance (the 0.5° double turret with clearance: 22 GB of
//! file, about 2.5 GB of memory).

use std::path::{Path, PathBuf};

use serde_json::{json, Value};

use super::shard::{self, Shard};
use crate::cspace::file::{self, SectionReader};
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

/// The shards of one build, checked from their headers: in index order, with their rows of
/// the first axis, and the merged file's header (sections not yet filled in).
struct Plan {
    header: Header,
    /// `(path, lo, hi)`: the shard holds first-axis values `lo..hi`, in index order.
    shards: Vec<(PathBuf, usize, usize)>,
    /// Configurations of the merged grid and per first-axis value.
    total: usize,
    inner: usize,
    clearance: bool,
}

/// The header key of the worst displacement per grid step, by axis (README *Formats*): a per-run
/// key like `band`, since shards of one build may come from binaries whose bound differs (the
/// line reach of 5f0b0d5 made it smaller); each value is a valid bound for the same scene and
/// grid, so the merged file states the largest each axis was built with.
const DISPLACEMENT: &str = "displacement_per_step_mm";

/// Raise `acc`'s numbers to those of the object `v` key by key (keys `acc` lacks are added;
/// anything but an object of numbers is ignored).
fn max_per_key(acc: &mut serde_json::Map<String, Value>, v: Option<&Value>) {
    let Some(Value::Object(m)) = v else {
        return;
    };
    for (k, x) in m {
        let Some(x) = x.as_f64() else {
            continue;
        };
        let keep = acc.get(k).and_then(Value::as_f64).is_some_and(|y| y >= x);
        if !keep {
            acc.insert(k.clone(), json!(x));
        }
    }
}

/// Read every shard's header and check that they are one build's shards, each exactly once
/// (the refusals of the module comment, in the order given); no section is read yet.
fn plan(paths: &[PathBuf]) -> Result<Plan> {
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
    let mut seen: Vec<Option<(PathBuf, usize, usize)>> = Vec::new();
    let mut merged: Option<(Header, usize, usize, bool)> = None;
    let mut band = 0u64;
    let mut backends: Vec<String> = Vec::new();
    let mut displacement = serde_json::Map::new();
    for p in paths {
        let (h, lay) = CSpaceFile::read_header(p)?;
        let has_clearance = lay.clr.is_some();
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
        let id = Identity::of(&h, has_clearance, count, n0);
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
                let inner: usize = axes[1..].iter().map(|a| a.count).product();
                let total = resources_check(p, n0, inner)?;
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
                merged = Some((header, total, inner, has_clearance));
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
        if let Some((prev, _, _)) = &seen[index] {
            return Err(Error::input(format!(
                "merge: {}: both are shard {index}/{count} (duplicate)",
                names(&[prev, p])
            )));
        }
        seen[index] = Some((p.clone(), lo, hi));
        band += h.extra.get("band").and_then(Value::as_u64).unwrap_or(0);
        max_per_key(&mut displacement, h.extra.get(DISPLACEMENT));
        if let Some(b) = h.extra.get("backend").and_then(Value::as_str) {
            if !backends.iter().any(|x| x == b) {
                backends.push(b.to_string());
            }
        }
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
    let (mut header, total, inner, clearance) = merged.expect("at least one shard");
    header
        .extra
        .insert("backend".into(), json!(backends.join("+")));
    header.extra.insert("band".into(), json!(band));
    if !displacement.is_empty() {
        header
            .extra
            .insert(DISPLACEMENT.into(), Value::Object(displacement));
    }
    Ok(Plan {
        header,
        shards: seen.into_iter().map(|s| s.expect("none missing")).collect(),
        total,
        inner,
        clearance,
    })
}

/// A shard's sections, opened again after [`plan`]: its header must still be the one planned
/// (a file replaced meanwhile is refused, never merged).
fn reopen(path: &Path, lo: usize, hi: usize, plan: &Plan) -> Result<SectionReader> {
    let r = SectionReader::open(path)?;
    let expect = (hi - lo) as u64 * plan.inner as u64;
    if r.layout.count != expect || r.layout.clr.is_some() != plan.clearance {
        return Err(Error::input(format!(
            "merge: {}: changed while being merged",
            crate::term::shown(&path)
        )));
    }
    Ok(r)
}

/// What [`merge_to`] wrote.
#[derive(Clone, Copy, Debug)]
pub struct Merged {
    pub configs: usize,
    pub colliding: usize,
}

/// Merge shard files straight into the `.cspace` file `out` (atomic), holding the merged
/// occupancy and one shard's sections at a time, never the merged clearance: the shards'
/// clearances are read twice, once for the section's CRC-32 (the header comes first) and once
/// to stream them out in index order. `progress` advances once per shard and pass
/// ([`passes`]).
pub fn merge_to(
    paths: &[PathBuf],
    out: &Path,
    progress: &indicatif::ProgressBar,
) -> Result<Merged> {
    let plan = plan(paths)?;
    let mut occupancy = Bitmap::new(plan.total);
    let mut crc = crc32fast::Hasher::new();
    let mut crcs = Vec::new();
    for (p, lo, hi) in &plan.shards {
        let mut r = reopen(p, *lo, *hi, &plan)?;
        occupancy.or_bits_at(lo * plan.inner, &r.occupancy()?);
        r.clearance_pieces(|part| {
            file::hash_f16(&mut crc, part);
            Ok(())
        })?;
        crcs.push(r.layout.clr.as_ref().map(|s| s.crc32));
        progress.inc(1);
    }
    let colliding = occupancy.count_ones();
    let mut file = CSpaceFile {
        header: plan.header.clone(),
        occupancy,
        clearance: None,
    };
    if !plan.clearance {
        file.write(out)?;
    } else {
        let (total, shards) = (plan.total as u64, &plan.shards);
        file.write_streaming_clearance(
            out,
            total,
            crc.finalize(),
            &indicatif::ProgressBar::hidden(),
            |w| {
                for ((p, lo, hi), want) in shards.iter().zip(&crcs) {
                    let mut r = reopen(p, *lo, *hi, &plan)?;
                    if r.layout.clr.as_ref().map(|s| s.crc32) != *want {
                        return Err(Error::input(format!(
                            "merge: {}: changed while being merged",
                            crate::term::shown(&p)
                        )));
                    }
                    r.clearance_pieces(|part| {
                        file::for_le_f16_chunks(part, |b| w.write_all(b))
                            .map_err(|e| Error::write(out, e))
                    })?;
                    progress.inc(1);
                }
                Ok(())
            },
        )?;
    }
    Ok(Merged {
        configs: plan.total,
        colliding,
    })
}

/// Shard reads per shard in [`merge_to`]: 2 when the shards hold clearance, else 1.
pub fn passes(paths: &[PathBuf]) -> u64 {
    let clr = paths
        .first()
        .and_then(|p| CSpaceFile::read_header(p).ok())
        .is_some_and(|(_, lay)| lay.clr.is_some());
    1 + clr as u64
}

/// Bytes `confmap merge` ([`merge_to`]) holds for a merged grid of `total` configurations:
/// the merged bits, one shard's bits (at most as many) and a piece of a clearance, whatever
/// the clearance's size (it is streamed).
pub fn memory_needed(total: u64) -> u64 {
    crate::resources::estimate(total, 0.25, (64 << 20) + (8 << 20))
}

/// Refuse (exit 2) a merged grid that does not fit in memory; returns its configuration count.
fn resources_check(p: &Path, n0: usize, inner: usize) -> Result<usize> {
    let total = (n0 as u64).saturating_mul(inner as u64);
    let est = memory_needed(total);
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
