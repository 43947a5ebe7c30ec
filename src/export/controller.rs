//! `export --format controller`: what the End Damping controller (the C library of
//! `controller/capi`, header `confmap_controller.h`) needs beside the bitmap, as C source:
//! the obstacle rectangles of the section the operator drives (thesis Alg. 4.5 grouping, the
//! same [`crate::damp::grouping`] as `drive` and `--format rects`), the section's axes, and the
//! safety configuration of a scenario (limits, barriers, elevation range, plant lag, period).
//!
//! The section: a 2-D C-space is the operator's whole map (traverse = the wrap axis); a 4-D
//! one is the master's section at the scenario's `master.slave_at` (thesis §4.4.1), grouped
//! exactly as `confmap drive` groups it at the start of that scenario.
//!
//! `NAME.h` declares `const cd_config NAME_config` and `const cd_obstacle NAME_obstacles[]`,
//! ready for `cd_init(&state, &NAME_config, NAME_obstacles, NAME_N_OBSTACLES)`. Two CRCs, as
//! in `--format c`: `NAME_CSPACE_CRC32`, the source `.cspace` occupancy section's; and
//! `NAME_DATA_CRC32`, the IEEE CRC-32 of the data as stored (each double's bits as 8
//! little-endian bytes, each int as 4, in field order: the config, then the obstacle count as
//! 4 bytes, then the obstacles), which `NAME_data_crc32()` recomputes from the `const` data on
//! the target (a check of the flash image at start-up).

use std::fmt::Write as _;

use super::c::{c_comment, c_double, check_prefix};
use crate::cspace::{Axis, CSpaceFile};
use crate::damp::grouping::{obstacle_grouping, GroupingParams};
use crate::damp::master_slave::MasterSlave;
use crate::damp::{Hang, Obstacle, Scenario};
use crate::error::{Error, Result};

/// Most obstacles the C library's `cd_state` holds (`CD_MAX_OBSTACLES` in
/// `confmap_controller.h`; tests/export_controller.rs checks the two agree).
pub const C_MAX_OBSTACLES: usize = 30;

/// The data of the export.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerData {
    pub scenario: Scenario,
    /// The section's `[traverse, elevation]` axes.
    pub axes: [Axis; 2],
    /// The grouped obstacles (without the elevation limits).
    pub obstacles: Vec<Obstacle>,
    /// n_o of Alg. 4.5 used.
    pub n_o: usize,
    /// CRC-32 of the source occupancy section.
    pub cspace_crc: u32,
}

/// Group the section of `file` that the scenario drives. `max_obstacles` (n_o) overrides the
/// scenario's `master.max_obstacles` (default 6).
pub fn controller_data(
    file: &CSpaceFile,
    sc: &Scenario,
    max_obstacles: Option<usize>,
) -> Result<ControllerData> {
    let axes = &file.header.axes;
    let er = sc.elevation_range;
    let (section_axes, obstacles, n_o) = match (axes.len(), &sc.master) {
        (2, _) => {
            let k_t = match (axes[0].wrap, axes[1].wrap) {
                (true, false) | (true, true) => 0,
                (false, true) => 1,
                (false, false) => {
                    return Err(Error::input(format!(
                        "--format controller: neither axis of the 2-D C-space ({}, {}) is a full turn (wrap): no traverse",
                        axes[0].name, axes[1].name
                    )))
                }
            };
            let (ta, ea) = (&axes[k_t], &axes[1 - k_t]);
            let mut occ = vec![false; ta.count * ea.count];
            let grid = file.grid();
            for it in 0..ta.count {
                for ie in 0..ea.count {
                    let mut idx = [0usize; 2];
                    idx[k_t] = it;
                    idx[1 - k_t] = ie;
                    occ[it * ea.count + ie] = file.occupancy.get(grid.index(&idx));
                }
            }
            let n_o = max_obstacles
                .or(sc.master.as_ref().map(|m| m.max_obstacles))
                .unwrap_or(6);
            let mut params = GroupingParams::new(n_o);
            params.limits = Some(er);
            let groups = obstacle_grouping(&occ, [ta, ea], &params)
                .map_err(|e| e.context("--format controller"))?;
            let obs = groups
                .into_iter()
                .map(|g| Obstacle::new(g.rect, g.hang, f64::NEG_INFINITY))
                .collect();
            ([ta.clone(), ea.clone()], obs, n_o)
        }
        (4, Some(m)) => {
            let mut spec = m.clone();
            if let Some(n) = max_obstacles {
                spec.max_obstacles = n;
            }
            let n_o = spec.max_obstacles;
            let mut ms = MasterSlave::new(file.clone(), &spec, er)?;
            let obs = ms.regroup(spec.slave_at)?.unwrap_or_default();
            let [t, e] = ms.master_axes();
            ([t.clone(), e.clone()], obs, n_o)
        }
        (4, None) => {
            return Err(Error::input(
                "--format controller: a 4-D C-space needs a scenario with a [master] section (axes, slave_at) to choose the section",
            ))
        }
        (d, _) => {
            return Err(Error::input(format!(
                "--format controller needs a 2-D C-space (one turret) or a 4-D one (master–slave); this file has {d} axes"
            )))
        }
    };
    if obstacles.len() > C_MAX_OBSTACLES {
        return Err(Error::input(format!(
            "--format controller: {} obstacle rectangles for n_o = {n_o}; the C library holds at most {C_MAX_OBSTACLES}: lower --max-obstacles",
            obstacles.len()
        )));
    }
    Ok(ControllerData {
        scenario: sc.clone(),
        axes: section_axes,
        obstacles,
        n_o,
        cspace_crc: file.occupancy.crc32(),
    })
}

fn hang_code(h: Hang) -> i32 {
    match h {
        Hang::Lower => 0,
        Hang::Upper => 1,
    }
}

/// A C double constant; infinities as `INFINITY` (math.h).
fn c_value(v: f64) -> String {
    if v == f64::INFINITY {
        "INFINITY".into()
    } else if v == f64::NEG_INFINITY {
        "-INFINITY".into()
    } else {
        c_double(v)
    }
}

impl ControllerData {
    /// The config as `cd_config` fields in declaration order.
    fn config_values(&self) -> ([f64; 12], i32) {
        let sc = &self.scenario;
        let l = &sc.limits;
        (
            [
                l[0].velocity,
                l[0].acceleration,
                l[0].jerk,
                l[1].velocity,
                l[1].acceleration,
                l[1].jerk,
                sc.barrier[0],
                sc.barrier[1],
                sc.elevation_range[0],
                sc.elevation_range[1],
                sc.plant_lag,
                sc.dt,
            ],
            1,
        )
    }

    /// The bytes `NAME_data_crc32()` hashes (layout in the module docs).
    pub fn data_bytes(&self) -> Vec<u8> {
        let mut b = Vec::new();
        let (vals, guard) = self.config_values();
        for v in vals {
            b.extend_from_slice(&v.to_bits().to_le_bytes());
        }
        b.extend_from_slice(&guard.to_le_bytes());
        b.extend_from_slice(&(self.obstacles.len() as u32).to_le_bytes());
        for o in &self.obstacles {
            for v in [o.rect.t[0], o.rect.t[1], o.rect.e[0], o.rect.e[1]] {
                b.extend_from_slice(&v.to_bits().to_le_bytes());
            }
            b.extend_from_slice(&hang_code(o.hang).to_le_bytes());
            b.extend_from_slice(&o.active_from.to_bits().to_le_bytes());
        }
        b
    }

    /// `NAME_DATA_CRC32`.
    pub fn data_crc(&self) -> u32 {
        crc32fast::hash(&self.data_bytes())
    }

    /// Header and source text: (`NAME.h`, `NAME.c`).
    pub fn c_sources(&self, prefix: &str) -> Result<(String, String)> {
        check_prefix(prefix)?;
        let n = prefix;
        let up = prefix.to_ascii_uppercase();
        let gen = format!(
            "/* Generated by confmap {} (`confmap export --format controller`). Do not edit. */",
            env!("CARGO_PKG_VERSION")
        );
        let mut h = String::new();
        let _ = writeln!(h, "{gen}");
        let _ = writeln!(
            h,
            "/* End Damping data for the controller library (confmap_controller.h): the safety"
        );
        let _ = writeln!(h, "   configuration of a scenario and the obstacle rectangles (thesis Alg. 4.5, n_o = {}) of", self.n_o);
        let _ = writeln!(
            h,
            "   the section over the axes `{}` (traverse), `{}` (elevation). */",
            c_comment(&self.axes[0].name),
            c_comment(&self.axes[1].name)
        );
        let _ = writeln!(h, "#ifndef {up}_H\n#define {up}_H\n\n#include <stdint.h>\n#include \"confmap_controller.h\"\n");
        let _ = writeln!(h, "#define {n}_N_OBSTACLES {}u", self.obstacles.len());
        let _ = writeln!(h, "#define {n}_N_O {}", self.n_o);
        let _ = writeln!(
            h,
            "/* IEEE CRC-32 of the source .cspace occupancy section (as --format c). */"
        );
        let _ = writeln!(h, "#define {n}_CSPACE_CRC32 0x{:08x}u", self.cspace_crc);
        let _ = writeln!(
            h,
            "/* IEEE CRC-32 of {n}_config and {n}_obstacles as stored: every double's bits as 8"
        );
        let _ = writeln!(h, "   little-endian bytes, every int as 4, in field order, the obstacle count (4 bytes) between. */");
        let _ = writeln!(h, "#define {n}_DATA_CRC32 0x{:08x}u", self.data_crc());
        h.push_str(
            "\n/* The section's axes [deg]: grid value i is MIN + i*STEP, i = 0 .. COUNT-1. */\n",
        );
        for (tag, a) in [("TRAVERSE", &self.axes[0]), ("ELEVATION", &self.axes[1])] {
            let _ = writeln!(h, "/* {tag}: axis `{}` */", c_comment(&a.name));
            let _ = writeln!(h, "#define {n}_{tag}_MIN {}", c_double(a.min));
            let _ = writeln!(h, "#define {n}_{tag}_STEP {}", c_double(a.step));
            let _ = writeln!(h, "#define {n}_{tag}_COUNT {}u", a.count);
        }
        let er = self.scenario.elevation_range;
        let _ = writeln!(h, "/* Elevation limits [deg] (also in {n}_config). */");
        let _ = writeln!(h, "#define {n}_ELEVATION_LOWER {}", c_double(er[0]));
        let _ = writeln!(h, "#define {n}_ELEVATION_UPPER {}", c_double(er[1]));
        h.push_str("\n#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n");
        let _ = writeln!(h, "extern const cd_config {n}_config;");
        let _ = writeln!(
            h,
            "extern const cd_obstacle {n}_obstacles[{n}_N_OBSTACLES > 0 ? {n}_N_OBSTACLES : 1];\n"
        );
        let _ = writeln!(
            h,
            "/* CRC-32 of the data as stored now: {n}_DATA_CRC32 unless it was corrupted. */"
        );
        let _ = writeln!(h, "uint32_t {n}_data_crc32(void);\n");
        h.push_str("#ifdef __cplusplus\n}\n#endif\n\n");
        let _ = writeln!(h, "#endif /* {up}_H */");

        let (vals, guard) = self.config_values();
        let v: Vec<String> = vals.iter().map(|x| c_value(*x)).collect();
        let mut c = String::new();
        let _ = writeln!(c, "{gen}");
        let _ = writeln!(
            c,
            "#include \"{n}.h\"\n#include <math.h>\n#include <string.h>\n"
        );
        let _ = writeln!(c, "const cd_config {n}_config = {{");
        let _ = writeln!(
            c,
            "    {{{{{}, {}, {}}}, {{{}, {}, {}}}}}, /* limits: velocity, acceleration, jerk */",
            v[0], v[1], v[2], v[3], v[4], v[5]
        );
        let _ = writeln!(c, "    {{{}, {}}}, /* barrier */", v[6], v[7]);
        let _ = writeln!(c, "    {{{}, {}}}, /* elevation_range */", v[8], v[9]);
        let _ = writeln!(
            c,
            "    {}, /* plant_lag */\n    {}, /* dt */\n    {guard} /* guard */\n}};\n",
            v[10], v[11]
        );
        let _ = writeln!(
            c,
            "const cd_obstacle {n}_obstacles[{n}_N_OBSTACLES > 0 ? {n}_N_OBSTACLES : 1] = {{"
        );
        if self.obstacles.is_empty() {
            let _ = writeln!(
                c,
                "    {{{{0.0, 0.0}}, {{0.0, 0.0}}, CD_HANG_LOWER, INFINITY}} /* unused */"
            );
        }
        for o in &self.obstacles {
            let _ = writeln!(
                c,
                "    {{{{{}, {}}}, {{{}, {}}}, {}, {}}},",
                c_value(o.rect.t[0]),
                c_value(o.rect.t[1]),
                c_value(o.rect.e[0]),
                c_value(o.rect.e[1]),
                if o.hang == Hang::Lower {
                    "CD_HANG_LOWER"
                } else {
                    "CD_HANG_UPPER"
                },
                c_value(o.active_from)
            );
        }
        c.push_str("};\n\n");
        let _ = writeln!(
            c,
            "static uint32_t {n}_crc(uint32_t crc, const unsigned char *p, size_t len)\n{{"
        );
        c.push_str("    size_t i;\n    int k;\n    for (i = 0; i < len; i++) {\n        crc ^= p[i];\n        for (k = 0; k < 8; k++)\n            crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));\n    }\n    return crc;\n}\n\n");
        let _ = writeln!(c, "static uint32_t {n}_f64(uint32_t crc, double v)\n{{");
        c.push_str("    uint64_t b;\n    unsigned char le[8];\n    int k;\n    memcpy(&b, &v, sizeof b);\n    for (k = 0; k < 8; k++)\n        le[k] = (unsigned char)(b >> (8 * k));\n");
        let _ = writeln!(c, "    return {n}_crc(crc, le, 8);\n}}\n");
        let _ = writeln!(c, "static uint32_t {n}_u32(uint32_t crc, uint32_t v)\n{{");
        c.push_str("    unsigned char le[4];\n    int k;\n    for (k = 0; k < 4; k++)\n        le[k] = (unsigned char)(v >> (8 * k));\n");
        let _ = writeln!(c, "    return {n}_crc(crc, le, 4);\n}}\n");
        let _ = writeln!(c, "uint32_t {n}_data_crc32(void)\n{{");
        let _ = writeln!(
            c,
            "    const cd_config *g = &{n}_config;\n    uint32_t crc = 0xFFFFFFFFu, i;\n    int a;"
        );
        c.push_str("    for (a = 0; a < 2; a++) {\n");
        let _ = writeln!(c, "        crc = {n}_f64(crc, g->limits[a].velocity);");
        let _ = writeln!(c, "        crc = {n}_f64(crc, g->limits[a].acceleration);");
        let _ = writeln!(c, "        crc = {n}_f64(crc, g->limits[a].jerk);\n    }}");
        for f in [
            "barrier[0]",
            "barrier[1]",
            "elevation_range[0]",
            "elevation_range[1]",
            "plant_lag",
            "dt",
        ] {
            let _ = writeln!(c, "    crc = {n}_f64(crc, g->{f});");
        }
        let _ = writeln!(c, "    crc = {n}_u32(crc, (uint32_t)g->guard);");
        let _ = writeln!(c, "    crc = {n}_u32(crc, {n}_N_OBSTACLES);");
        // (no loop over none: `i < 0u` would warn under -Wextra)
        if !self.obstacles.is_empty() {
            let _ = writeln!(c, "    for (i = 0; i < {n}_N_OBSTACLES; i++) {{\n        const cd_obstacle *o = &{n}_obstacles[i];");
            for f in ["traverse[0]", "traverse[1]", "elevation[0]", "elevation[1]"] {
                let _ = writeln!(c, "        crc = {n}_f64(crc, o->{f});");
            }
            let _ = writeln!(c, "        crc = {n}_u32(crc, (uint32_t)o->hang);");
            let _ = writeln!(c, "        crc = {n}_f64(crc, o->active_from);\n    }}");
        } else {
            c.push_str("    (void)i;\n");
        }
        c.push_str("    return crc ^ 0xFFFFFFFFu;\n}\n");
        Ok((h, c))
    }
}
