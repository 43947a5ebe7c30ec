//! `export --format rects`: the master–slave rectangle atlas for End Damping (thesis §4.4.1).
//!
//! For every grid pose of the slave turret, the 2-D section of the 4-D C-space over the
//! master's axes is grouped by ObstacleGrouping (thesis Alg. 4.5,
//! [`crate::damp::grouping::obstacle_grouping`], not re-implemented here) into at most n_o − 2
//! groups, i.e. rectangles (a group across ±180° gives two); the two elevation limits, the
//! other two of the n_o obstacles, are not stored (End Damping adds them itself).
//!
//! # Binary layout (`NAME.bin`, little-endian)
//!
//! | bytes | content |
//! |---|---|
//! | 0..8 | magic `CMRECTS1` |
//! | 8..12 | u32 `poses` = slave traverse count × slave elevation count |
//! | 12..16 | u32 `rects` in all |
//! | 16..20 | u32 n_o |
//! | 20..24 | u32 CRC-32 of the source `.cspace` occupancy section |
//! | 24..24+4·(poses+1) | u32 `offset[p]`: pose p's rectangles are `offset[p] .. offset[p+1]` |
//! | then | `rects` records of 20 bytes: f32 t_lo, t_hi, e_lo, e_hi [deg], u32 hang (0 lower, 1 upper) |
//!
//! Pose index `p = i_t · count_e + i_e` over the slave's grid indices (its traverse, the wrap
//! axis, first). Master traverse values are in [−180, 180] as End Damping uses them.
//! `NAME.h`/`NAME.c` hold the same data as `const` arrays plus `NAME_pose()`, which snaps the
//! slave's angles exactly as `Axis::snap` (see [`super::c`]).

use std::fmt::Write as _;

use rayon::prelude::*;

use super::c::c_double;
use crate::cspace::axis::ANGLE_EPS;
use crate::cspace::{Axis, CSpaceFile};
use crate::damp::grouping::{obstacle_grouping, Grouped, GroupingParams};
use crate::damp::Hang;
use crate::error::{Error, Result};

/// Binary magic.
pub const MAGIC: &[u8; 8] = b"CMRECTS1";

/// Which axes are whose, validated.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Roles {
    /// Master `[traverse, elevation]` axis numbers.
    pub master: [usize; 2],
    /// Slave `[traverse, elevation]` axis numbers (traverse = the wrapping one, as
    /// `damp::master_slave` assigns them).
    pub slave: [usize; 2],
}

impl Roles {
    /// From `--axes MT,ME` on a 4-D file.
    pub fn parse(axes: &[Axis], master: Option<&str>) -> Result<Self> {
        let names: Vec<&str> = axes.iter().map(|a| a.name.as_str()).collect();
        if axes.len() != 4 {
            return Err(Error::input(format!(
                "--format rects needs a 4-D C-space (two turrets); this file has {} axes ({})",
                axes.len(),
                names.join(",")
            )));
        }
        let m = master.ok_or_else(|| {
            Error::input(format!(
                "--axes: required for --format rects: the master turret's traverse,elevation (of {})",
                names.join(",")
            ))
        })?;
        let parts: Vec<&str> = m.split(',').map(str::trim).collect();
        if parts.len() != 2 {
            return Err(Error::input(format!(
                "--axes: `{m}`: give the master's traverse,elevation (2 axes)"
            )));
        }
        let mut master = [0; 2];
        for k in 0..2 {
            master[k] = names.iter().position(|n| *n == parts[k]).ok_or_else(|| {
                Error::input(format!(
                    "--axes: unknown axis `{}` (the file has {})",
                    parts[k],
                    names.join(",")
                ))
            })?;
        }
        if master[0] == master[1] {
            return Err(Error::input(format!(
                "--axes: axis `{}` given twice",
                parts[0]
            )));
        }
        if !axes[master[0]].wrap {
            return Err(Error::input(format!(
                "--axes: master traverse `{}` is not a full-turn (wrap) axis",
                parts[0]
            )));
        }
        let rest: Vec<usize> = (0..4).filter(|k| !master.contains(k)).collect();
        let slave = if !axes[rest[0]].wrap && axes[rest[1]].wrap {
            [rest[1], rest[0]]
        } else {
            [rest[0], rest[1]]
        };
        Ok(Roles { master, slave })
    }
}

/// The atlas: per slave pose, the grouped rectangles.
#[derive(Clone, Debug, PartialEq)]
pub struct Atlas {
    pub roles: Roles,
    pub n_o: usize,
    /// `offsets[p]..offsets[p+1]` index `rects` for pose `p`.
    pub offsets: Vec<u32>,
    pub rects: Vec<Grouped>,
}

/// The master's section at slave grid pose (`it`, `ie`): `occ[i_t·count_e + i_e]`, the layout
/// `obstacle_grouping` takes.
pub fn master_section(file: &CSpaceFile, roles: &Roles, it: usize, ie: usize) -> Vec<bool> {
    let axes = &file.header.axes;
    let grid = file.grid();
    let (nt, ne) = (axes[roles.master[0]].count, axes[roles.master[1]].count);
    let mut idx = [0usize; 4];
    idx[roles.slave[0]] = it;
    idx[roles.slave[1]] = ie;
    let mut out = vec![false; nt * ne];
    for t in 0..nt {
        for e in 0..ne {
            idx[roles.master[0]] = t;
            idx[roles.master[1]] = e;
            out[t * ne + e] = file.occupancy.get(grid.index(&idx));
        }
    }
    out
}

/// Group every slave pose's section (in parallel; `tick` is called once per pose).
/// `limits`: the master's elevation limits `[LL, UL]` [deg] (a scenario's `elevation_range`);
/// `None`: the elevation axis' range widened by half a step.
pub fn build_atlas(
    file: &CSpaceFile,
    roles: &Roles,
    n_o: usize,
    limits: Option<[f64; 2]>,
    tick: &(dyn Fn() + Sync),
) -> Result<Atlas> {
    if n_o < 3 {
        return Err(Error::input(format!(
            "--max-obstacles: {n_o}; n_o counts the two elevation limits, so ≥ 3"
        )));
    }
    if let Some([lo, hi]) = limits {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(Error::input(format!(
                "--limits: [{lo}, {hi}] is not an interval (lower,upper)"
            )));
        }
    }
    let axes = &file.header.axes;
    let (st, se) = (&axes[roles.slave[0]], &axes[roles.slave[1]]);
    let mut params = GroupingParams::new(n_o);
    params.limits = limits;
    let master = [&axes[roles.master[0]], &axes[roles.master[1]]];
    let per_pose: Vec<Vec<Grouped>> = (0..st.count * se.count)
        .into_par_iter()
        .map(|p| {
            let occ = master_section(file, roles, p / se.count, p % se.count);
            let g = obstacle_grouping(&occ, master, &params);
            tick();
            g
        })
        .collect::<Result<_>>()?;
    let mut offsets = Vec::with_capacity(per_pose.len() + 1);
    let mut rects = Vec::new();
    offsets.push(0u32);
    for g in per_pose {
        rects.extend(g);
        let n = u32::try_from(rects.len())
            .map_err(|_| Error::input("rects: more than 2^32 rectangles"))?;
        offsets.push(n);
    }
    Ok(Atlas {
        roles: roles.clone(),
        n_o,
        offsets,
        rects,
    })
}

fn hang_code(h: Hang) -> u32 {
    match h {
        Hang::Lower => 0,
        Hang::Upper => 1,
    }
}

impl Atlas {
    /// The binary file (layout in the module docs).
    pub fn to_bytes(&self, occupancy_crc: u32) -> Vec<u8> {
        let mut b = Vec::with_capacity(24 + 4 * self.offsets.len() + 20 * self.rects.len());
        b.extend_from_slice(MAGIC);
        for v in [
            self.offsets.len() as u32 - 1,
            self.rects.len() as u32,
            self.n_o as u32,
            occupancy_crc,
        ] {
            b.extend_from_slice(&v.to_le_bytes());
        }
        for o in &self.offsets {
            b.extend_from_slice(&o.to_le_bytes());
        }
        for r in &self.rects {
            for v in [r.rect.t[0], r.rect.t[1], r.rect.e[0], r.rect.e[1]] {
                b.extend_from_slice(&(v as f32).to_le_bytes());
            }
            b.extend_from_slice(&hang_code(r.hang).to_le_bytes());
        }
        b
    }

    /// C header and source: constants, `const` arrays, and `NAME_pose()`.
    pub fn c_sources(
        &self,
        file: &CSpaceFile,
        prefix: &str,
        occupancy_crc: u32,
    ) -> Result<(String, String)> {
        super::c::check_prefix(prefix)?;
        let n = prefix;
        let up = prefix.to_ascii_uppercase();
        let axes = &file.header.axes;
        let (st, se) = (&axes[self.roles.slave[0]], &axes[self.roles.slave[1]]);
        let (mt, me) = (&axes[self.roles.master[0]], &axes[self.roles.master[1]]);
        let poses = self.offsets.len() - 1;
        let mut h = String::new();
        let _ = writeln!(
            h,
            "/* Generated by confmap {} (`confmap export --format rects`). Do not edit. */",
            env!("CARGO_PKG_VERSION")
        );
        let _ = writeln!(h, "/* Master-slave rectangle atlas (thesis 4.4.1, Alg. 4.5): for every grid pose of the slave");
        let _ = writeln!(
            h,
            "   turret ({}, {}), the obstacle rectangles of the master turret ({}, {}).",
            super::c::c_comment(&st.name),
            super::c::c_comment(&se.name),
            super::c::c_comment(&mt.name),
            super::c::c_comment(&me.name)
        );
        let _ = writeln!(
            h,
            "   The two elevation limits (the last two of the n_o obstacles) are not stored. */"
        );
        let _ = writeln!(h, "#ifndef {up}_H\n#define {up}_H\n\n#include <stdint.h>\n");
        let _ = writeln!(h, "#define {n}_POSES {poses}u");
        let _ = writeln!(h, "#define {n}_RECTS {}u", self.rects.len());
        let _ = writeln!(h, "#define {n}_N_O {}", self.n_o);
        let _ = writeln!(
            h,
            "#define {n}_MAX_PER_POSE {}",
            self.offsets
                .windows(2)
                .map(|w| w[1] - w[0])
                .max()
                .unwrap_or(0)
        );
        let _ = writeln!(h, "/* CRC-32 of the source .cspace occupancy section. */");
        let _ = writeln!(h, "#define {n}_CSPACE_CRC32 0x{occupancy_crc:08x}u");
        for (tag, a) in [
            ("SLAVE_T", st),
            ("SLAVE_E", se),
            ("MASTER_T", mt),
            ("MASTER_E", me),
        ] {
            let _ = writeln!(h, "/* {tag}: axis `{}` */", super::c::c_comment(&a.name));
            let _ = writeln!(h, "#define {n}_{tag}_MIN {}", c_double(a.min));
            let _ = writeln!(h, "#define {n}_{tag}_STEP {}", c_double(a.step));
            let _ = writeln!(h, "#define {n}_{tag}_COUNT {}u", a.count);
            let _ = writeln!(h, "#define {n}_{tag}_WRAP {}", a.wrap as u8);
        }
        h.push_str("\n#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n");
        let _ = writeln!(h, "/* One obstacle rectangle [deg]; traverse within [-180, 180]. hang: 0 = linked to the lower");
        let _ = writeln!(
            h,
            "   elevation limit (avoid by rising), 1 = upper (avoid by depressing). */"
        );
        let _ = writeln!(
            h,
            "typedef struct {{ float t_lo, t_hi, e_lo, e_hi; uint8_t hang; }} {n}_rect;\n"
        );
        let _ = writeln!(h, "/* Pose p's rectangles are {n}_rects[{n}_offset[p]] .. {n}_rects[{n}_offset[p+1] - 1];");
        let _ = writeln!(h, "   p = i_t * {n}_SLAVE_E_COUNT + i_e. */");
        let _ = writeln!(h, "extern const uint32_t {n}_offset[{n}_POSES + 1];");
        let _ = writeln!(
            h,
            "extern const {n}_rect {n}_rects[{n}_RECTS > 0 ? {n}_RECTS : 1];\n"
        );
        let _ = writeln!(
            h,
            "/* Pose index of the slave at (traverse, elevation) [deg], snapped to the grid as"
        );
        let _ = writeln!(
            h,
            "   `confmap query` does; -1 if outside a non-wrapping axis or not finite. */"
        );
        let _ = writeln!(h, "long {n}_pose(float slave_t_deg, float slave_e_deg);\n");
        h.push_str("#ifdef __cplusplus\n}\n#endif\n\n");
        let _ = writeln!(h, "#endif /* {up}_H */");

        let mut c = String::new();
        let _ = writeln!(
            c,
            "/* Generated by confmap {} (`confmap export --format rects`). Do not edit. */",
            env!("CARGO_PKG_VERSION")
        );
        let _ = writeln!(c, "#include \"{n}.h\"\n#include <math.h>\n");
        let _ = writeln!(
            c,
            "/* Axis::snap in double (see confmap docs/exports.md, C export). */"
        );
        let _ = writeln!(c, "static long {n}_snap(double a, double min, double step, uint32_t count, int wrap, double lo, double hi)\n{{");
        c.push_str(
            "    uint32_t i;\n    if (!(a - a == 0))\n        return -1;\n    if (wrap) {\n        double r = fmod(a - min, 360.0);\n        if (r < 0)\n            r += 360.0;\n        i = (uint32_t)(r / step + 0.5) % count;\n    } else {\n        double q;\n        if (a < lo || a > hi)\n            return -1;\n        q = (a - min) / step + 0.5;\n        i = q > 0 ? (uint32_t)q : 0u;\n        if (i > count - 1u)\n            i = count - 1u;\n    }\n    return (long)i;\n}\n\n",
        );
        let _ = writeln!(c, "long {n}_pose(float slave_t_deg, float slave_e_deg)\n{{");
        let _ = writeln!(
            c,
            "    long it = {n}_snap((double)slave_t_deg, {}, {}, {}u, {}, {}, {});",
            c_double(st.min),
            c_double(st.step),
            st.count,
            st.wrap as u8,
            c_double(st.min - ANGLE_EPS),
            c_double(st.max() + ANGLE_EPS)
        );
        let _ = writeln!(
            c,
            "    long ie = {n}_snap((double)slave_e_deg, {}, {}, {}u, {}, {}, {});",
            c_double(se.min),
            c_double(se.step),
            se.count,
            se.wrap as u8,
            c_double(se.min - ANGLE_EPS),
            c_double(se.max() + ANGLE_EPS)
        );
        let _ = writeln!(
            c,
            "    if (it < 0 || ie < 0)\n        return -1;\n    return it * (long){}u + ie;\n}}\n",
            se.count
        );
        let _ = writeln!(c, "const uint32_t {n}_offset[{n}_POSES + 1] = {{");
        for chunk in self.offsets.chunks(12) {
            let _ = writeln!(
                c,
                "    {},",
                chunk
                    .iter()
                    .map(|o| format!("{o}u"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
        c.push_str("};\n\n");
        let _ = writeln!(
            c,
            "const {n}_rect {n}_rects[{n}_RECTS > 0 ? {n}_RECTS : 1] = {{"
        );
        if self.rects.is_empty() {
            c.push_str("    { 0.0f, 0.0f, 0.0f, 0.0f, 0 },\n");
        }
        for r in &self.rects {
            let f = |v: f64| c_float(v as f32);
            let _ = writeln!(
                c,
                "    {{ {}, {}, {}, {}, {} }},",
                f(r.rect.t[0]),
                f(r.rect.t[1]),
                f(r.rect.e[0]),
                f(r.rect.e[1]),
                hang_code(r.hang)
            );
        }
        c.push_str("};\n");
        Ok((h, c))
    }

    /// Parse [`Atlas::to_bytes`] output back (for tests and tools): (poses' offsets, rects as
    /// `[t_lo, t_hi, e_lo, e_hi]` f32 with hang code, n_o, crc).
    #[allow(clippy::type_complexity)]
    pub fn parse_bytes(b: &[u8]) -> Result<(Vec<u32>, Vec<([f32; 4], u32)>, u32, u32)> {
        let bad = |m: &str| Error::input(format!("rects atlas: {m}"));
        if b.len() < 24 || &b[..8] != MAGIC {
            return Err(bad("bad magic"));
        }
        let u = |o: usize| u32::from_le_bytes(b[o..o + 4].try_into().unwrap());
        let (poses, nr, n_o, crc) = (u(8) as usize, u(12) as usize, u(16), u(20));
        let want = 24 + 4 * (poses + 1) + 20 * nr;
        if b.len() != want {
            return Err(bad(&format!("{} bytes, header says {want}", b.len())));
        }
        let offsets: Vec<u32> = (0..=poses).map(|k| u(24 + 4 * k)).collect();
        let base = 24 + 4 * (poses + 1);
        let rects = (0..nr)
            .map(|k| {
                let o = base + 20 * k;
                let f =
                    |j: usize| f32::from_le_bytes(b[o + 4 * j..o + 4 * j + 4].try_into().unwrap());
                ([f(0), f(1), f(2), f(3)], u(o + 16))
            })
            .collect();
        Ok((offsets, rects, n_o, crc))
    }
}

/// A float literal that C parses back to exactly `v`.
fn c_float(v: f32) -> String {
    let s = format!("{v:?}");
    if s.contains(['.', 'e', 'E']) {
        format!("{s}f")
    } else {
        format!("{s}.0f")
    }
}
