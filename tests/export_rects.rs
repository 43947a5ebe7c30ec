//! `export --format rects`: the atlas entries equal what the End Damping controller computes
//! online (`damp::master_slave::MasterSlave::regroup`, i.e. ObstacleGrouping, Alg. 4.5) for
//! random slave poses; the generated C finds the same entries; refusals.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

mod export_common;

use std::io::Write;
use std::process::{Command, Stdio};

use confmap::cspace::CSpaceFile;
use confmap::damp::master_slave::MasterSlave;
use confmap::damp::scenario::MasterSpec;
use confmap::damp::Hang;
use confmap::export::rects::Atlas;
use export_common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const MAIN_C: &str = r#"
#include <stdio.h>
#include <string.h>
#include "atlas.h"
static unsigned int bits(float f) { unsigned int u; memcpy(&u, &f, 4); return u; }
int main(void) {
    unsigned int tb, eb;
    float t, e;
    while (scanf("%x %x", &tb, &eb) == 2) {
        long p, k;
        memcpy(&t, &tb, 4);
        memcpy(&e, &eb, 4);
        p = atlas_pose(t, e);
        printf("%ld", p);
        if (p >= 0)
            for (k = (long)atlas_offset[p]; k < (long)atlas_offset[p + 1]; ++k)
                printf(" %x %x %x %x %u", bits(atlas_rects[k].t_lo), bits(atlas_rects[k].t_hi),
                       bits(atlas_rects[k].e_lo), bits(atlas_rects[k].e_hi), (unsigned)atlas_rects[k].hang);
        printf("\n");
    }
    return 0;
}
"#;

fn check(f: &mut CSpaceFile, master: [&str; 2], n_o: usize, limits: Option<[f64; 2]>, seed: u64) {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let p = write(d, "in.cspace", f);
    let f = CSpaceFile::read(&p).unwrap();
    let m = format!("{},{}", master[0], master[1]);
    let n_o_s = n_o.to_string();
    let mut args = vec![
        "export",
        "in.cspace",
        "--format",
        "rects",
        "--axes",
        &m,
        "--max-obstacles",
        &n_o_s,
        "-o",
        "out",
        "--prefix",
        "atlas",
    ];
    let lim_s = limits.map(|[a, b]| format!("{a},{b}"));
    if let Some(l) = &lim_s {
        args.extend(["--limits", l.as_str()]);
    }
    let o = confmap(d, &args);
    expect_code(&o, 0);
    let bin = std::fs::read(d.join("out/atlas.bin")).unwrap();
    let (offsets, rects, n_o_file, crc) = Atlas::parse_bytes(&bin).unwrap();
    assert_eq!(n_o_file as usize, n_o);
    assert_eq!(
        crc as u64,
        f.header.sections["occupancy"]["crc32"].as_u64().unwrap()
    );

    let axes = &f.header.axes;
    let pos = |n: &str| axes.iter().position(|a| a.name == n).unwrap();
    let (mt, me) = (pos(master[0]), pos(master[1]));
    let rest: Vec<usize> = (0..4).filter(|k| *k != mt && *k != me).collect();
    let (st, se) = if axes[rest[0]].wrap {
        (rest[0], rest[1])
    } else {
        (rest[1], rest[0])
    };
    let (sa, sb) = (&axes[st], &axes[se]);
    assert_eq!(offsets.len(), sa.count * sb.count + 1);
    let ea = &axes[me];
    let spec = MasterSpec {
        cspace: p.clone(),
        axes: [master[0].to_string(), master[1].to_string()],
        slave_at: [sa.value(0), sb.value(0)],
        max_obstacles: n_o,
        slave_steps: vec![],
    };
    // Without --limits the atlas groups within the elevation axis' range widened by half a step.
    let lim = limits.unwrap_or([ea.min - ea.step / 2.0, ea.max() + ea.step / 2.0]);
    let mut ms = MasterSlave::new(f.clone(), &spec, lim).unwrap();

    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n = count(60);
    let mut c_input = String::new();
    let mut c_want = Vec::new();
    let mut nonempty = 0;
    for _ in 0..n {
        let (it, ie) = (rng.random_range(0..sa.count), rng.random_range(0..sb.count));
        // Slave angles near (not on) the grid value, a turn away sometimes.
        let jit =
            |a: &confmap::cspace::Axis, rng: &mut ChaCha8Rng| rng.random_range(-0.4..0.4) * a.step;
        let t = sa.value(it) + jit(sa, &mut rng) + 360.0 * rng.random_range(-1..=1) as f64;
        let e = (sb.value(ie) + jit(sb, &mut rng)).clamp(sb.min, sb.max());
        let pose = it * sb.count + ie;
        // regroup() skips a pose in the cell of its previous call: visit a neighbour first.
        ms.regroup([sa.value((it + 1) % sa.count), sb.value(ie)])
            .unwrap();
        let direct = ms.regroup([t, e]).unwrap().expect("a new cell regroups");
        let got = &rects[offsets[pose] as usize..offsets[pose + 1] as usize];
        assert_eq!(got.len(), direct.len(), "pose {pose} ({t}, {e})");
        nonempty += !direct.is_empty() as usize;
        let mut line = format!("{pose}");
        for (g, o) in got.iter().zip(&direct) {
            let r = [
                o.rect.t[0] as f32,
                o.rect.t[1] as f32,
                o.rect.e[0] as f32,
                o.rect.e[1] as f32,
            ];
            assert_eq!(g.0, r, "pose {pose}");
            let h = match o.hang {
                Hang::Lower => 0,
                Hang::Upper => 1,
            };
            assert_eq!(g.1, h, "pose {pose}");
            line += &format!(
                " {:x} {:x} {:x} {:x} {h}",
                r[0].to_bits(),
                r[1].to_bits(),
                r[2].to_bits(),
                r[3].to_bits()
            );
        }
        c_input += &format!("{:x} {:x}\n", (t as f32).to_bits(), (e as f32).to_bits());
        // The float-rounded angles snap to the same cell (the jitter is < step/2).
        c_want.push(line);
    }
    assert!(
        nonempty > 0,
        "no pose had any obstacle: the test would not test anything"
    );
    c_input += &format!(
        "{:x} {:x}\n",
        0.0f32.to_bits(),
        ((sb.max() + 1.0) as f32).to_bits()
    );
    c_want.push("-1".into());

    let out = d.join("out");
    std::fs::write(out.join("main.c"), MAIN_C).unwrap();
    let cc = Command::new("cc")
        .current_dir(&out)
        .args([
            "-std=c99",
            "-O2",
            "-Wall",
            "-Wextra",
            "-pedantic",
            "-Werror",
            "main.c",
            "atlas.c",
            "-lm",
            "-o",
            "probe",
        ])
        .output()
        .expect("the C compiler `cc` must be installed for this test");
    assert!(
        cc.status.success(),
        "cc failed:\n{}",
        String::from_utf8_lossy(&cc.stderr)
    );
    let mut child = Command::new(out.join("probe"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(c_input.as_bytes())
        .unwrap();
    let res = child.wait_with_output().unwrap();
    let got: Vec<String> = String::from_utf8(res.stdout)
        .unwrap()
        .lines()
        .map(str::to_string)
        .collect();
    assert_eq!(got, c_want);
}

#[test]
fn rects_atlas_matches_online_grouping() {
    check(&mut toy_double_turret(10.0), ["t2", "e2"], 6, None, 1);
    check(&mut toy_double_turret(10.0), ["t1", "e1"], 4, None, 2);
    // A scenario's narrower elevation range (thesis §4.1: cells beyond it belong to the limits).
    check(
        &mut toy_double_turret(10.0),
        ["t2", "e2"],
        5,
        Some([-5.0, 45.0]),
        4,
    );
    let axes = vec![
        axis("e1", -10.0, 10.0, 8, false),
        axis("t1", 0.0, 20.0, 18, true),
        axis("t2", 0.0, 30.0, 12, true),
        axis("e2", 0.0, 15.0, 5, false),
    ];
    check(&mut random_bits(axes, 3, false), ["t2", "e2"], 6, None, 3);
}

#[test]
fn rects_refuses_what_it_cannot_do() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    write(
        d,
        "in.cspace",
        &mut random_bits(double_turret_axes(30.0), 1, false),
    );
    write(
        d,
        "three.cspace",
        &mut random_bits(
            vec![
                axis("t", 0.0, 30.0, 12, true),
                axis("e", 0.0, 10.0, 4, false),
                axis("u", 0.0, 30.0, 12, true),
            ],
            1,
            false,
        ),
    );
    let cases: Vec<(&str, Vec<&str>, &str)> = vec![
        ("three.cspace", vec!["--axes", "t,e"], "4-D"),
        ("in.cspace", vec![], "--axes"),
        ("in.cspace", vec!["--axes", "t2"], "2 axes"),
        ("in.cspace", vec!["--axes", "t2,x"], "unknown axis `x`"),
        ("in.cspace", vec!["--axes", "e2,t2"], "not a full-turn"),
        ("in.cspace", vec!["--axes", "t2,t2"], "twice"),
        (
            "in.cspace",
            vec!["--axes", "t2,e2", "--max-obstacles", "2"],
            "--max-obstacles",
        ),
        ("in.cspace", vec!["--axes", "t2,e2", "--at", "t1=0"], "--at"),
        (
            "in.cspace",
            vec!["--axes", "t2,e2", "--prefix", "1x"],
            "--prefix",
        ),
        (
            "in.cspace",
            vec!["--axes", "t2,e2", "--limits", "10"],
            "--limits",
        ),
        (
            "in.cspace",
            vec!["--axes", "t2,e2", "--limits", "40,10"],
            "--limits",
        ),
    ];
    for (file, args, needle) in cases {
        let mut a = vec!["export", file, "--format", "rects", "-o", "out"];
        a.extend(args.iter());
        let err = expect_code(&confmap(d, &a), 2);
        assert!(
            err.contains(needle),
            "{args:?}: expected `{needle}` in: {err}"
        );
        assert!(!d.join("out").exists(), "{args:?} wrote something");
    }
}
