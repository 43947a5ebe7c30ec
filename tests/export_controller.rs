//! `confmap export FILE --format controller --scenario S -o DIR` (issue 24 item 3): the exported
//! C data compiles with the controller's header under the strict flags, its CRC recomputed on
//! the "target" equals the one written, the obstacles and config equal what `confmap drive`
//! uses bit for bit, and the C library driven with the exported data gives `drive`'s CSV to
//! the last bit (master–slave on a synthetic 4-D C-space; a 2-D one too). Refusals exit 2 and
//! write nothing.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

use std::path::{Path, PathBuf};
use std::process::Command;

use confmap::cspace::{Axis, Bitmap, CSpaceFile, Grid};
use confmap::damp::{Hang, Obstacle, Rect, Scenario};
use confmap::export::controller::{controller_data, C_MAX_OBSTACLES};

#[path = "common/cdrive.rs"]
mod cdrive;
#[path = "common/four_d.rs"]
mod four_d;
use cdrive::{assert_rows_equal, capi, compile, drive_csv, encode, root, run_drive_c};

fn export(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_confmap"))
        .arg("export")
        .args(args)
        .output()
        .unwrap()
}

/// The master–slave scenario on `cspace` (the bundled one's limits and commands).
fn master_scenario(dir: &Path, cspace: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join("scenarios/master_slave.toml")).unwrap();
    let text = text.replace("../out/double-turret.cspace", cspace);
    let p = dir.join("ms.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// A C program printing what the exported data holds: the CRC check, cd_init's status, the
/// config and every obstacle in round-trip precision.
fn check_program(dir: &Path, p: &str) -> PathBuf {
    let src = format!(
        r#"#include <stdio.h>
#include "{p}.h"
int main(void) {{
  static cd_state s;
  const cd_config *c = &{p}_config;
  unsigned i;
  printf("crc %d\n", {p}_data_crc32() == {p}_DATA_CRC32);
  printf("init %d\n", (int)cd_init(&s, c, {p}_obstacles, {p}_N_OBSTACLES));
  printf("config %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g %d\n",
         c->limits[0].velocity, c->limits[0].acceleration, c->limits[0].jerk,
         c->limits[1].velocity, c->limits[1].acceleration, c->limits[1].jerk, c->barrier[0],
         c->barrier[1], c->elevation_range[0], c->elevation_range[1], c->plant_lag, c->dt,
         (int)c->guard);
  for (i = 0; i < {p}_N_OBSTACLES; i++) {{
    const cd_obstacle *o = &{p}_obstacles[i];
    printf("obstacle %.17g %.17g %.17g %.17g %d %.17g\n", o->traverse[0], o->traverse[1],
           o->elevation[0], o->elevation[1], (int)o->hang, o->active_from);
  }}
  return 0;
}}
"#
    );
    let path = dir.join("check.c");
    std::fs::write(&path, src).unwrap();
    path
}

/// Compile the export with the check program and run it: (crc ok, init status, config
/// values, obstacles).
fn run_check(out: &Path, p: &str, name: &str) -> (bool, i32, Vec<f64>, Vec<Obstacle>) {
    let check = check_program(out, p);
    // both files are in `out`; the header they include comes from -I controller/capi/include
    let exe = compile(&[check, out.join(format!("{p}.c"))], name);
    let text = String::from_utf8(Command::new(exe).output().unwrap().stdout).unwrap();
    let mut crc = false;
    let mut init = -1;
    let mut config = Vec::new();
    let mut obstacles = Vec::new();
    for line in text.lines() {
        let w: Vec<&str> = line.split_whitespace().collect();
        let f = |i: usize| w[i].parse::<f64>().unwrap();
        match w[0] {
            "crc" => crc = w[1] == "1",
            "init" => init = w[1].parse().unwrap(),
            "config" => config = (1..w.len()).map(f).collect(),
            "obstacle" => obstacles.push(Obstacle::new(
                Rect {
                    t: [f(1), f(2)],
                    e: [f(3), f(4)],
                },
                if w[5] == "0" {
                    Hang::Lower
                } else {
                    Hang::Upper
                },
                f(6),
            )),
            _ => panic!("check printed {line:?}"),
        }
    }
    (crc, init, config, obstacles)
}

fn same_bits(a: &[Obstacle], b: &[Obstacle]) -> bool {
    let key = |o: &Obstacle| {
        [
            o.rect.t[0],
            o.rect.t[1],
            o.rect.e[0],
            o.rect.e[1],
            o.active_from,
        ]
        .map(f64::to_bits)
        .to_vec()
    };
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| key(x) == key(y) && x.hang == y.hang)
}

#[test]
fn header_capacity_is_the_exports() {
    let h = std::fs::read_to_string(capi().join("include/confmap_controller.h")).unwrap();
    assert!(
        h.contains(&format!("#define CD_MAX_OBSTACLES {C_MAX_OBSTACLES}\n")),
        "CD_MAX_OBSTACLES in the header is not export::controller::C_MAX_OBSTACLES"
    );
}

#[test]
fn master_section_export_drives_like_drive_bit_for_bit() {
    let tmp = tempfile::tempdir().unwrap();
    let four = tmp.path().join("four.cspace");
    four_d::synthetic_4d(&four);
    let ms = master_scenario(tmp.path(), "four.cspace");
    let out = tmp.path().join("out");
    let o = export(&[
        four.to_str().unwrap(),
        "--format",
        "controller",
        "--scenario",
        ms.to_str().unwrap(),
        "--prefix",
        "turret",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["turret.c", "turret.h"], "no temporary files left");

    // what drive groups at the start of this scenario
    let sc = Scenario::load(&ms).unwrap();
    let file = CSpaceFile::read(&four).unwrap();
    let data = controller_data(&file, &sc, None).unwrap();
    let mut master = confmap::damp::master_slave::MasterSlave::load(
        sc.master.as_ref().unwrap(),
        sc.elevation_range,
    )
    .unwrap();
    let want = master
        .regroup(sc.master.as_ref().unwrap().slave_at)
        .unwrap()
        .unwrap();
    assert!(want.len() >= 2, "{want:?}");
    assert!(same_bits(&data.obstacles, &want));

    let (crc, init, config, obstacles) = run_check(&out, "turret", "check_four");
    assert!(crc, "turret_data_crc32() differs from turret_DATA_CRC32");
    assert_eq!(init, 0, "cd_init on the exported data");
    assert!(same_bits(&obstacles, &want), "{obstacles:?} vs {want:?}");
    let l = &sc.limits;
    let expect = [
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
        1.0,
    ];
    assert_eq!(config.len(), expect.len());
    assert!(config
        .iter()
        .zip(&expect)
        .all(|(a, b)| a.to_bits() == b.to_bits()));
    let header = std::fs::read_to_string(out.join("turret.h")).unwrap();
    assert!(header.contains(&format!(
        "#define turret_DATA_CRC32 0x{:08x}u",
        data.data_crc()
    )));
    assert!(header.contains(&format!(
        "#define turret_CSPACE_CRC32 0x{:08x}u",
        file.occupancy.crc32()
    )));

    // the C library with the exported obstacles and config = `confmap drive` on the scenario
    let drive = drive_csv(&ms, &tmp.path().join("ms.csv"));
    let mut plain = sc.clone();
    plain.master = None;
    plain.obstacles = obstacles;
    let cmds: Vec<[f64; 2]> = drive.iter().map(|r| [r[1], r[2]]).collect();
    let mut input = Vec::new();
    encode(&plain, true, true, &cmds, &mut input);
    let exe = compile(&[capi().join("tests/drive.c")], "drive");
    let text = run_drive_c(&exe, input);
    assert_rows_equal("master_slave (exported)", &text, &drive);
}

/// A 2-D C-space (traverse wraps) with three blocks.
fn two_d(path: &Path) {
    let axes = vec![
        Axis {
            name: "t".into(),
            min: -180.0,
            step: 2.0,
            count: 180,
            wrap: true,
        },
        Axis {
            name: "e".into(),
            min: -10.0,
            step: 2.0,
            count: 36,
            wrap: false,
        },
    ];
    let grid = Grid::new(axes.clone());
    let mut occ = Bitmap::new(grid.len());
    for i in 0..grid.len() {
        let a = grid.angles(&grid.unindex(i));
        let hit = ((20.0..=30.0).contains(&a[0]) && a[1] <= 10.0)
            || ((-100.0..=-90.0).contains(&a[0]) && a[1] >= 40.0)
            || (a[0] >= 176.0 && a[1] <= 0.0);
        occ.set(i, hit);
    }
    CSpaceFile::new("two-d", "", 5.0, None, 100.0, axes, occ, None)
        .write(path)
        .unwrap();
}

#[test]
fn two_d_export_compiles_and_refusals_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("two.cspace");
    two_d(&f);
    let sc = root().join("scenarios/narrow_left.toml");
    let out = tmp.path().join("out");
    let o = export(&[
        f.to_str().unwrap(),
        "--format",
        "controller",
        "--scenario",
        sc.to_str().unwrap(),
        "--max-obstacles",
        "8",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let p = "confmap_cd";
    let (crc, init, config, obstacles) = run_check(&out, p, "check_two");
    assert!(crc);
    assert_eq!(init, 0);
    assert_eq!(config.len(), 13);
    assert_eq!(obstacles.len(), 3, "{obstacles:?}");
    assert!(obstacles.iter().all(|o| o.active_from == f64::NEG_INFINITY));

    let refuse = |args: &[&str], needle: &str| {
        let dir = tmp.path().join("refused");
        let mut all = vec![f.to_str().unwrap(), "--format", "controller", "-o"];
        all.push(dir.to_str().unwrap());
        all.extend_from_slice(args);
        let o = export(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!dir.exists() || std::fs::read_dir(&dir).unwrap().next().is_none());
    };
    refuse(&[], "--scenario");
    refuse(
        &["--scenario", sc.to_str().unwrap(), "--word", "64"],
        "--word",
    );
    refuse(
        &["--scenario", sc.to_str().unwrap(), "--max-obstacles", "2"],
        "n_o",
    );
    refuse(
        &["--scenario", sc.to_str().unwrap(), "--prefix", "9bad"],
        "C identifier",
    );
    // a 4-D file needs the scenario's [master] to pick the section
    let four = tmp.path().join("four.cspace");
    four_d::synthetic_4d(&four);
    let o = export(&[
        four.to_str().unwrap(),
        "--format",
        "controller",
        "--scenario",
        sc.to_str().unwrap(),
        "-o",
        tmp.path().join("r4").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("[master]"));
    assert!(!tmp.path().join("r4").exists());
}
