//! `export --format png`: decode the picture and check the colour of every grid cell against
//! the file (free/collision, clearance colour map), in plain, montage and circular layouts,
//! using the panel geometry that `--json` reports; path overlay; refusals.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

mod export_common;

use confmap::cspace::{Axis, CSpaceFile};
use confmap::render::colormap::{viridis, COLLISION_DARK, FREE, OCCUPIED, START, TARGET};
use export_common::*;
use serde_json::Value;

struct Img {
    w: usize,
    h: usize,
    px: Vec<u8>,
}
impl Img {
    fn read(p: &std::path::Path) -> Img {
        let dec = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(p).unwrap()));
        let mut r = dec.read_info().unwrap();
        let mut buf = vec![0; r.output_buffer_size().unwrap()];
        let info = r.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        Img {
            w: info.width as usize,
            h: info.height as usize,
            px: buf,
        }
    }
    fn at(&self, x: i64, y: i64) -> [u8; 3] {
        assert!(
            x >= 0 && y >= 0 && (x as usize) < self.w && (y as usize) < self.h,
            "({x},{y}) outside"
        );
        let o = (y as usize * self.w + x as usize) * 3;
        [self.px[o], self.px[o + 1], self.px[o + 2]]
    }
}

fn export_png(dir: &std::path::Path, args: &[&str]) -> (Img, Value) {
    let mut a = vec![
        "export",
        "in.cspace",
        "--format",
        "png",
        "-o",
        "out.png",
        "--json",
    ];
    a.extend_from_slice(args);
    let o = confmap(dir, &a);
    expect_code(&o, 0);
    let v: Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    (Img::read(&dir.join("out.png")), v)
}

/// The colour cell (idx) must have.
fn want(f: &CSpaceFile, idx: &[usize], clearance: bool) -> [u8; 3] {
    let i = f.grid().index(idx);
    match (clearance, f.occupancy.get(i)) {
        (false, true) => OCCUPIED,
        (false, false) => FREE,
        (true, true) => COLLISION_DARK,
        (true, false) => viridis(f.clearance_at(i).unwrap() as f64 / f.header.clearance_cap),
    }
}

/// Check every cell of every panel. `fixed` = grid indices of the held axes (others ignored).
#[allow(clippy::too_many_arguments)]
fn check_cells(
    img: &Img,
    v: &Value,
    f: &CSpaceFile,
    h: usize,
    vv: usize,
    s: Option<usize>,
    fixed: &[usize],
    clearance: bool,
) -> usize {
    let (ah, av) = (&f.header.axes[h], &f.header.axes[vv]);
    let mut checked = 0;
    let panels = v["panels"].as_array().unwrap();
    assert!(!panels.is_empty());
    for p in panels {
        let mut idx = fixed.to_vec();
        if let Some(s) = s {
            idx[s] = p["slice"].as_u64().expect("montage panel has a slice") as usize;
        } else {
            assert!(p["slice"].is_null());
        }
        let cell = p["cell"].as_i64().unwrap();
        for ih in 0..ah.count {
            for iv in 0..av.count {
                idx[h] = ih;
                idx[vv] = iv;
                let (x, y) = if p["kind"] == "rect" {
                    let (l, t) = (p["left"].as_i64().unwrap(), p["top"].as_i64().unwrap());
                    (
                        l + ih as i64 * cell + cell / 2,
                        t + (av.count - 1 - iv) as i64 * cell + cell / 2,
                    )
                } else {
                    let (cx, cy, r0) = (
                        p["cx"].as_f64().unwrap(),
                        p["cy"].as_f64().unwrap(),
                        p["r0"].as_f64().unwrap(),
                    );
                    let r = r0 + (iv as f64 + 0.8) * cell as f64;
                    let a = ah.value(ih).to_radians();
                    let (x, y) = (cx - r * a.sin(), cy - r * a.cos());
                    // Elevation labels sit right of the 0° ray: skip cells under them.
                    if x > cx - 3.0 && x < cx + 40.0 && y < cy {
                        continue;
                    }
                    (x.floor() as i64, y.floor() as i64)
                };
                assert_eq!(
                    img.at(x, y),
                    want(f, &idx, clearance),
                    "cell {idx:?} at pixel ({x},{y}), panel {p}"
                );
                checked += 1;
            }
        }
    }
    checked
}

fn axes4() -> Vec<Axis> {
    vec![
        axis("t1", 0.0, 30.0, 12, true),
        axis("e1", -10.0, 10.0, 8, false),
        axis("t2", -180.0, 45.0, 8, true),
        axis("e2", 0.0, 15.0, 5, false),
    ]
}

#[test]
fn png_every_cell_has_the_right_colour() {
    let n = count(3).max(1);
    for seed in 0..n as u64 {
        let tmp = tempfile::tempdir().unwrap();
        let p = write(
            tmp.path(),
            "in.cspace",
            &mut random_bits(axes4(), seed, true),
        );
        let f = CSpaceFile::read(&p).unwrap();
        let d = tmp.path();
        // at t1=95 → index 3 (90°), e2=31 → index 2 (30°); t2=-170 → index 0 (-180°).
        let (img, v) = export_png(d, &["--axes", "e1,t2", "--at", "t1=95,e2=31"]);
        assert!(check_cells(&img, &v, &f, 1, 2, None, &[3, 0, 0, 2], false) == 64);
        let (img, v) = export_png(
            d,
            &[
                "--axes",
                "t2,e1",
                "--at",
                "t1=-265,e2=30",
                "--clearance",
                "--cell",
                "7",
            ],
        );
        assert_eq!(v["panels"][0]["cell"], 7);
        assert_eq!(
            check_cells(&img, &v, &f, 2, 1, None, &[3, 0, 0, 2], true),
            64
        );
        let (img, v) = export_png(
            d,
            &[
                "--axes",
                "e1,t2",
                "--at",
                "t1=95,e2=31",
                "--font-scale",
                "3",
            ],
        );
        assert_eq!(
            check_cells(&img, &v, &f, 1, 2, None, &[3, 0, 0, 2], false),
            64
        );
        // Montage along e2 (all 5 slices) and along t1 (4 of 12 slices, evenly spaced).
        let (img, v) = export_png(d, &["--axes", "t1,e1,e2", "--at", "t2=-180"]);
        assert_eq!(v["panels"].as_array().unwrap().len(), 5);
        assert_eq!(
            check_cells(&img, &v, &f, 0, 1, Some(3), &[0, 0, 0, 0], false),
            5 * 96
        );
        let (img, v) = export_png(
            d,
            &[
                "--axes",
                "t2,e2,t1",
                "--at",
                "e1=0",
                "--slices",
                "4",
                "--clearance",
            ],
        );
        let sl: Vec<u64> = v["panels"]
            .as_array()
            .unwrap()
            .iter()
            .map(|p| p["slice"].as_u64().unwrap())
            .collect();
        assert_eq!(sl, vec![0, 3, 6, 9]);
        check_cells(&img, &v, &f, 2, 3, Some(0), &[0, 1, 0, 0], true);
        // Circular, single and montage.
        let (img, v) = export_png(
            d,
            &[
                "--axes",
                "t1,e1",
                "--at",
                "t2=0,e2=60",
                "--circular",
                "--cell",
                "8",
            ],
        );
        assert_eq!(v["panels"][0]["kind"], "ring");
        assert!(check_cells(&img, &v, &f, 0, 1, None, &[0, 0, 4, 4], false) > 60);
        let (img, v) = export_png(
            d,
            &[
                "--axes",
                "t2,e2,e1",
                "--at",
                "t1=330",
                "--circular",
                "--clearance",
                "--cell",
                "6",
            ],
        );
        let n = check_cells(&img, &v, &f, 2, 3, Some(1), &[11, 0, 0, 0], true);
        assert!(n >= 8 * 25, "{n}");
    }
}

#[test]
fn png_path_overlay_marks_start_and_target() {
    let tmp = tempfile::tempdir().unwrap();
    let p = write(tmp.path(), "in.cspace", &mut toy_double_turret(10.0));
    let f = CSpaceFile::read(&p).unwrap();
    // t2 = 160 → index 16, e2 = 16 → 20° (index 3).
    let csv =
        bfs_path_csv(&f, 0, 1, &[0, 0, 16, 3], (20, 0), (33, 0)).expect("toy scene has a path");
    std::fs::write(tmp.path().join("path.csv"), &csv).unwrap();
    let first: Vec<f64> = csv
        .lines()
        .nth(1)
        .unwrap()
        .split(',')
        .skip(1)
        .map(|x| x.parse().unwrap())
        .collect();
    let last: Vec<f64> = csv
        .lines()
        .last()
        .unwrap()
        .split(',')
        .skip(1)
        .map(|x| x.parse().unwrap())
        .collect();
    let (img, v) = export_png(
        tmp.path(),
        &[
            "--axes",
            "t1,e1",
            "--at",
            "t2=160,e2=16",
            "--path",
            "path.csv",
        ],
    );
    let pn = &v["panels"][0];
    let (l, t, c) = (
        pn["left"].as_i64().unwrap(),
        pn["top"].as_i64().unwrap(),
        pn["cell"].as_i64().unwrap(),
    );
    let ax = &f.header.axes;
    let centre = |a: &[f64]| {
        let (ih, iv) = (
            ax[0].snap(a[0]).unwrap() as i64,
            ax[1].snap(a[1]).unwrap() as i64,
        );
        (
            l + ih * c + c / 2,
            t + (ax[1].count as i64 - 1 - iv) * c + c / 2,
        )
    };
    let (sx, sy) = centre(&first);
    let (tx, ty) = centre(&last);
    assert_eq!(img.at(sx, sy), START);
    assert_eq!(img.at(tx, ty), TARGET);
    // The same path in the circular display.
    let (img, v) = export_png(
        tmp.path(),
        &[
            "--axes",
            "t1,e1",
            "--at",
            "t2=160,e2=16",
            "--path",
            "path.csv",
            "--circular",
        ],
    );
    let pn = &v["panels"][0];
    let (cx, cy, r0, cell) = (
        pn["cx"].as_f64().unwrap(),
        pn["cy"].as_f64().unwrap(),
        pn["r0"].as_f64().unwrap(),
        pn["cell"].as_f64().unwrap(),
    );
    let r = r0 + (first[1] - ax[1].min + ax[1].step / 2.0) / ax[1].step * cell;
    let a = first[0].to_radians();
    assert_eq!(
        img.at(
            (cx - r * a.sin()).floor() as i64,
            (cy - r * a.cos()).floor() as i64
        ),
        START
    );
    // A path off the section is drawn projected, with a note.
    let o = confmap(
        tmp.path(),
        &[
            "export",
            "in.cspace",
            "--format",
            "png",
            "-o",
            "o2.png",
            "--axes",
            "t1,e1",
            "--at",
            "t2=0,e2=16",
            "--path",
            "path.csv",
        ],
    );
    let err = expect_code(&o, 0);
    assert!(err.contains("off the section"), "{err}");
}

#[test]
fn svg_output_for_svg_names() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    write(d, "in.cspace", &mut random_bits(axes4(), 5, true));
    for (extra, layer) in [(&[][..], false), (&["--circular"][..], true)] {
        let mut a = vec!["export", "in.cspace", "--format", "png", "-o", "out.SVG"];
        a.extend_from_slice(&["--axes", "t1,e1", "--at", "t2=0,e2=0"]);
        a.extend_from_slice(extra);
        expect_code(&confmap(d, &a), 0);
        let s = std::fs::read_to_string(d.join("out.SVG")).unwrap();
        assert!(s.starts_with("<svg ") && s.trim_end().ends_with("</svg>"));
        // Cells are rectangles in the picture colours; labels are text.
        let red = format!("#{:02X}{:02X}{:02X}", OCCUPIED[0], OCCUPIED[1], OCCUPIED[2]);
        assert!(s.contains(&red) && s.contains("<text"), "{extra:?}");
        // The circular display's per-pixel ring is one embedded PNG layer.
        assert_eq!(s.contains("data:image/png;base64,"), layer, "{extra:?}");
    }
}

#[test]
fn png_refuses_bad_requests_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    write(d, "in.cspace", &mut random_bits(axes4(), 9, false));
    write(d, "clr.cspace", &mut random_bits(axes4(), 9, true));
    std::fs::write(d.join("nopath.csv"), "t_s,t1\n0,1\n").unwrap();
    std::fs::write(d.join("badpath.csv"), "t_s,t1,e1\n0,1,x\n").unwrap();
    std::fs::create_dir(d.join("adir")).unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec![], "--axes"),
        (vec!["--axes", "t1,e1"], "no value for axis `t2`, `e2`"),
        (vec!["--axes", "t1,e1", "--at", "t2=0"], "`e2`"),
        (
            vec!["--axes", "t1,x", "--at", "t2=0,e2=0"],
            "unknown axis `x`",
        ),
        (vec!["--axes", "t1", "--at", "e1=0,t2=0,e2=0"], "shows 2"),
        (vec!["--axes", "t1,e1,t2,e2"], "montage 3"),
        (vec!["--axes", "t1,e1", "--at", "t2=0,e2=99"], "outside"),
        (vec!["--axes", "t1,e1", "--at", "t2=0,e2=0,t1=3"], "shown"),
        (
            vec!["--axes", "t1,e1", "--at", "t2=0,e2=0", "--clearance"],
            "no clearance section",
        ),
        (
            vec!["--axes", "e1,t1", "--at", "t2=0,e2=0", "--circular"],
            "does not wrap",
        ),
        (
            vec![
                "--axes",
                "t1,e1",
                "--at",
                "t2=0,e2=0",
                "--path",
                "nopath.csv",
            ],
            "no column for shown axis `e1`",
        ),
        (
            vec![
                "--axes",
                "t1,e1",
                "--at",
                "t2=0,e2=0",
                "--path",
                "badpath.csv",
            ],
            "not a number",
        ),
        (
            vec![
                "--axes",
                "t1,e1",
                "--at",
                "t2=0,e2=0",
                "--path",
                "missing.csv",
            ],
            "missing.csv",
        ),
        (
            vec!["--axes", "t1,e1", "--at", "t2=0,e2=0", "--slices", "3"],
            "--slices",
        ),
        (
            vec!["--axes", "t1,e1,e2", "--at", "t2=0", "--slices", "9"],
            "--slices",
        ),
        (
            vec!["--axes", "t1,e1", "--at", "t2=0,e2=0", "--cell", "0"],
            "--cell",
        ),
        (
            vec!["--axes", "t1,e1", "--at", "t2=0,e2=0", "--word", "32"],
            "--word",
        ),
    ];
    for (args, needle) in cases {
        let mut a = vec!["export", "in.cspace", "--format", "png", "-o", "out.png"];
        a.extend(args.iter());
        let err = expect_code(&confmap(d, &a), 2);
        assert!(
            err.contains(needle),
            "{args:?}: expected `{needle}` in: {err}"
        );
        assert!(!d.join("out.png").exists(), "{args:?} wrote out.png");
    }
    let err = expect_code(
        &confmap(
            d,
            &[
                "export",
                "clr.cspace",
                "--format",
                "png",
                "-o",
                "adir",
                "--axes",
                "t1,e1",
                "--at",
                "t2=0,e2=0",
            ],
        ),
        2,
    );
    assert!(err.contains("is a folder"), "{err}");
    assert!(
        files_below(d).iter().all(|f| !f.ends_with(".png")),
        "{:?}",
        files_below(d)
    );
}

/// Regenerates the sample pictures in docs/img from the toy scene (not run by default):
/// `cargo test --no-default-features --test export_png -- --ignored sample_pictures`.
#[test]
#[ignore]
fn sample_pictures() {
    let img = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/img");
    std::fs::create_dir_all(&img).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let p = write(d, "in.cspace", &mut toy_double_turret(5.0));
    let f = CSpaceFile::read(&p).unwrap();
    // Thesis Eq. 2.18/2.19-like pair moves: first (t1, e1) at the start of turret 2.
    let csv = bfs_path_csv(&f, 0, 1, &[0, 0, 32, 5], (40, 0), (66, 0)).expect("path");
    std::fs::write(d.join("path.csv"), csv).unwrap();
    let runs: Vec<(&str, Vec<&str>)> = vec![
        (
            "sample-section.png",
            vec![
                "--axes",
                "t1,e1",
                "--at",
                "t2=160,e2=16",
                "--path",
                "path.csv",
            ],
        ),
        (
            "sample-clearance.png",
            vec!["--axes", "t1,e1", "--at", "t2=160,e2=16", "--clearance"],
        ),
        (
            "sample-montage.png",
            vec!["--axes", "t1,e1,t2", "--at", "e2=10", "--slices", "8"],
        ),
        (
            "sample-circular.png",
            vec![
                "--axes",
                "t1,e1",
                "--at",
                "t2=160,e2=16",
                "--circular",
                "--path",
                "path.csv",
            ],
        ),
    ];
    for (name, args) in runs {
        let out = img.join(name);
        let mut a = vec![
            "export",
            "in.cspace",
            "--format",
            "png",
            "--font-scale",
            "2",
            "-o",
            out.to_str().unwrap(),
        ];
        a.extend(args.iter());
        expect_code(&confmap(d, &a), 0);
    }
}
