//! `confmap view`: the page in a real browser (headless Chromium). The test drives the page's
//! controls from its URL hash (select changes, slider input events and a click on the picture,
//! dispatched through the DOM), reads back the configuration panel, and checks the bit and
//! clearance against `confmap query` at seeded random configurations; screenshots must show
//! the expected colours. Skips loudly without Chromium unless CONFMAP_REQUIRE_CHROMIUM=1.
#![allow(clippy::disallowed_methods)] // tests read their own fixtures and print their own paths; the doors of clippy.toml are the library's

mod export_common;

use std::path::{Path, PathBuf};
use std::process::Command;

use confmap::render::colormap::{COLLISION_DARK, FREE, OCCUPIED, PATH};
use export_common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

fn chromium() -> Option<PathBuf> {
    let names = ["chromium", "chromium-browser", "google-chrome"];
    let from_env = std::env::var_os("CONFMAP_CHROMIUM").map(PathBuf::from);
    let found = from_env.into_iter().chain(names.iter().filter_map(|n| {
        std::env::var_os("PATH").and_then(|p| {
            std::env::split_paths(&p)
                .map(|d| d.join(n))
                .find(|c| c.is_file())
        })
    }));
    let c = found.into_iter().next();
    if c.is_none() {
        if std::env::var("CONFMAP_REQUIRE_CHROMIUM").as_deref() == Ok("1") {
            panic!("CONFMAP_REQUIRE_CHROMIUM=1 but no chromium found (set CONFMAP_CHROMIUM)");
        }
        eprintln!(
            "\n*** SKIPPED: view_browser needs headless Chromium (apt-get install chromium); \
             set CONFMAP_REQUIRE_CHROMIUM=1 to make this a failure ***\n"
        );
    }
    c
}

/// Run headless Chromium on `url` with `extra` flags; returns stdout.
fn browse(chrome: &Path, dir: &Path, url: &str, extra: &[&str]) -> String {
    let profile = tempfile::tempdir_in(dir).unwrap();
    let o = Command::new(chrome)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--disable-dev-shm-usage",
            "--force-color-profile=srgb",
            "--hide-scrollbars",
            "--window-size=1200,900",
            "--virtual-time-budget=10000",
        ])
        .arg(format!("--user-data-dir={}", profile.path().display()))
        .args(extra)
        .arg(url)
        .output()
        .expect("run chromium");
    assert!(
        o.status.success(),
        "chromium failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The text of the element with `id`, and its `data-<attr>` value.
fn element(dom: &str, id: &str, attr: &str) -> (String, Option<String>) {
    let start = dom
        .find(&format!("id=\"{id}\""))
        .unwrap_or_else(|| panic!("no #{id}"));
    let open_end = start + dom[start..].find('>').unwrap();
    let tag = &dom[start..open_end];
    let data = tag.find(&format!("data-{attr}=\"")).map(|p| {
        let v = &tag[p + attr.len() + 7..];
        v[..v.find('"').unwrap()].to_string()
    });
    let text = &dom[open_end + 1..];
    (text[..text.find('<').unwrap()].to_string(), data)
}

fn setup(dir: &Path) -> confmap::cspace::CSpaceFile {
    let mut f = synthetic(double_turret_axes(10.0), 14, true);
    write(dir, "in.cspace", &mut f);
    let csv = bfs_path_csv(&f, 0, 1, &[0, 0, 9, 2], (0, 0), (20, 0))
        .or_else(|| bfs_path_csv(&f, 0, 1, &[0, 0, 9, 2], (0, 7), (20, 7)))
        .unwrap_or_else(|| "t_s,t1,e1,t2,e2\n0,0,-10,90,10\n1,10,-10,90,10\n".into());
    std::fs::write(dir.join("p.csv"), csv).unwrap();
    let o = confmap(
        dir,
        &["view", "in.cspace", "-o", "view.html", "--path", "p.csv"],
    );
    expect_code(&o, 0);
    confmap::cspace::CSpaceFile::read(&dir.join("in.cspace")).unwrap()
}

#[test]
fn page_shows_what_query_says() {
    let dir = tempfile::tempdir().unwrap();
    let f = setup(dir.path());
    let html = std::fs::read_to_string(dir.path().join("view.html")).unwrap();
    // Self-contained: no fetches, no external scripts or styles.
    for bad in ["http://", "https://", "src=\"", "fetch(", "XMLHttpRequest"] {
        assert!(!html.contains(bad), "page contains {bad}");
    }
    let Some(chrome) = chromium() else { return };
    let url = format!("file://{}", dir.path().join("view.html").display());
    let axes = &f.header.axes;
    let mut rng = ChaCha8Rng::seed_from_u64(1414);
    for case in 0..6 {
        let h = rng.random_range(0..4usize);
        let v = (h + rng.random_range(1..4usize)) % 4;
        let at: Vec<f64> = axes
            .iter()
            .map(|a| {
                if a.wrap {
                    rng.random_range(-400.0..400.0)
                } else {
                    rng.random_range(a.min..a.max())
                }
            })
            .collect();
        let at_s: Vec<String> = at.iter().map(|x| format!("{x:.3}")).collect();
        let circ = axes[h].wrap && case % 2 == 0;
        let hash = format!(
            "h={h}&v={v}&mode=clr&circ={}&t=3&at={}",
            circ as u8,
            at_s.join(",")
        );
        let dom = browse(
            &chrome,
            dir.path(),
            &format!("{url}#{hash}"),
            &["--dump-dom"],
        );
        assert_eq!(element(&dom, "selftest", "x").0, "ok", "{hash}");
        let q = confmap(
            dir.path(),
            &["query", "in.cspace", "--at", &at_s.join(","), "--json"],
        );
        expect_code(&q, 0);
        let q: Value = serde_json::from_slice(&q.stdout).unwrap();
        let (bit, _) = element(&dom, "q-bit", "x");
        let want = if q["collision"].as_bool().unwrap() {
            "collision"
        } else {
            "free"
        };
        assert_eq!(bit, want, "case {case}: {hash}");
        let (_, ang) = element(&dom, "q-angles", "angles");
        let ang: Vec<f64> = ang
            .unwrap()
            .split(',')
            .map(|s| s.parse().unwrap())
            .collect();
        for (a, b) in ang.iter().zip(q["angles"].as_array().unwrap()) {
            assert!(
                (a - b.as_f64().unwrap()).abs() < 1e-9,
                "case {case}: {ang:?} vs {q}"
            );
        }
        let (_, mm) = element(&dom, "q-clr", "mm");
        let mm: f64 = mm.unwrap().parse().unwrap();
        let want = q["clearance_mm"].as_f64().unwrap();
        assert!(
            (mm - want).abs() <= 1e-6 * want.abs().max(1.0),
            "case {case}: {mm} vs {want}"
        );
    }
}

fn count_colour(png_path: &Path, c: [u8; 3]) -> (usize, usize) {
    let dec = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(png_path).unwrap(),
    ));
    let mut r = dec.read_info().unwrap();
    let mut buf = vec![0; r.output_buffer_size().unwrap()];
    let info = r.next_frame(&mut buf).unwrap();
    let ch = info.color_type.samples();
    let px = &buf[..info.buffer_size()];
    let n = px.chunks(ch).filter(|p| p[..3] == c).count();
    let mut distinct: Vec<[u8; 3]> = px.chunks(ch).map(|p| [p[0], p[1], p[2]]).collect();
    distinct.sort();
    distinct.dedup();
    (n, distinct.len())
}

#[test]
fn screenshots_show_the_section_colours() {
    let dir = tempfile::tempdir().unwrap();
    setup(dir.path());
    let Some(chrome) = chromium() else { return };
    let url = format!("file://{}", dir.path().join("view.html").display());
    let shot = dir.path().join("occ.png");
    browse(
        &chrome,
        dir.path(),
        &format!("{url}#h=0&v=1&t=2"),
        &[&format!("--screenshot={}", shot.display())],
    );
    for (c, what) in [(FREE, "free"), (OCCUPIED, "collision"), (PATH, "path")] {
        let (n, _) = count_colour(&shot, c);
        assert!(n > 200, "{what} colour {c:?}: {n} pixels");
    }
    let shot = dir.path().join("clr.png");
    browse(
        &chrome,
        dir.path(),
        &format!("{url}#h=2&v=3&mode=clr&circ=1"),
        &[&format!("--screenshot={}", shot.display())],
    );
    let (dark, distinct) = count_colour(&shot, COLLISION_DARK);
    assert!(
        dark > 200,
        "collision colour in the clearance picture: {dark}"
    );
    assert!(
        distinct > 40,
        "a clearance colour map has many colours: {distinct}"
    );
}

#[test]
fn bad_path_is_refused_and_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let mut f = random_bits(double_turret_axes(30.0), 3, false);
    write(dir.path(), "in.cspace", &mut f);
    std::fs::write(dir.path().join("bad.csv"), "t_s,t1,e1\n0,abc,0\n").unwrap();
    let o = confmap(
        dir.path(),
        &["view", "in.cspace", "-o", "v.html", "--path", "bad.csv"],
    );
    let err = expect_code(&o, 2);
    assert!(err.contains("bad.csv"), "{err}");
    assert!(!dir.path().join("v.html").exists());
    let o = confmap(dir.path(), &["view", "missing.cspace", "-o", "v.html"]);
    expect_code(&o, 2);
}
