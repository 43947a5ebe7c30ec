//! `confmap view`: one self-contained HTML page for scrubbing through a C-space in a browser
//! (no network at view time: data, script and style are inline). The page slices a 2-D section
//! on the fly from the packed occupancy bits (and the f16 clearances), so even W1's 42 M
//! configurations need no precomputed images; it shows occupancy or clearance colours, paths
//! with a time slider, the configuration under the pointer (snapped as `query` snaps, Eq. 3.7)
//! and the circular display of thesis Fig. 2.15 for a wrapping horizontal axis.
//!
//! The template is `src/view/template.html`; this module fills in the metadata (JSON) and the
//! two base64 blocks.

use std::path::Path;

use serde_json::json;

use crate::cspace::CSpaceFile;
use crate::error::{Error, Result};
use crate::export::path_csv::PathCsv;
use crate::render::{base64, colormap};

const TEMPLATE: &str = include_str!("template.html");

/// The most raw data (occupancy bits + clearance halves) a page embeds: 128 MiB, about 171 MiB
/// of HTML. W1 (42.0 M configurations: 5.0 MiB of bits, 80.1 MiB of clearance) fits; beyond this
/// browsers get slow to parse the page, so `view` refuses (or, with `--no-clearance`, embeds
/// the bits only: up to 1 G configurations).
pub const MAX_EMBED_BYTES: u64 = 128 << 20;

/// A path to overlay: the rows of `plan -o` (angle per file axis) and their times.
#[derive(Clone, Debug)]
pub struct ViewPath {
    pub name: String,
    pub t: Vec<Option<f64>>,
    pub path: PathCsv,
}

impl ViewPath {
    /// Read a path CSV (header `t_s,<axis names…>`) for the axes of `file`.
    pub fn read(p: &Path, file: &CSpaceFile) -> Result<Self> {
        let path = PathCsv::read(p, &file.header.axes, &[])?;
        let text = crate::input::read_text(p, crate::input::Kind::PathCsv)
            .map_err(|e| e.context("--path"))?;
        let mut lines = text.lines().filter(|l| !l.trim().is_empty());
        let header: Vec<&str> = lines
            .next()
            .unwrap_or("")
            .split(',')
            .map(str::trim)
            .collect();
        let tcol = header.iter().position(|c| *c == "t_s");
        let t = lines
            .map(|l| tcol.and_then(|c| l.split(',').nth(c)?.trim().parse::<f64>().ok()))
            .collect();
        Ok(ViewPath {
            name: p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            t,
            path,
        })
    }
}

/// Embedded bytes (occupancy, clearance) for `file`.
pub fn payload(file: &CSpaceFile, with_clearance: bool) -> (u64, u64) {
    let n = file.configs() as u64;
    let occ = n.div_ceil(64) * 8;
    let clr = if with_clearance && file.clearance.is_some() {
        2 * n
    } else {
        0
    };
    (occ, clr)
}

/// Refuse (exit 2) a file whose embedded data would pass [`MAX_EMBED_BYTES`].
pub fn check_size(name: &str, file: &CSpaceFile, with_clearance: bool) -> Result<()> {
    check_size_limit(name, file, with_clearance, MAX_EMBED_BYTES)
}

fn check_size_limit(name: &str, file: &CSpaceFile, with_clearance: bool, limit: u64) -> Result<()> {
    let (occ, clr) = payload(file, with_clearance);
    if occ + clr > limit {
        let mib = |b: u64| b as f64 / (1u64 << 20) as f64;
        return Err(Error::input(format!(
            "{name}: {} configurations need {:.1} MiB of page data (occupancy {:.1} MiB + \
             clearance {:.1} MiB); `view` embeds at most {:.0} MiB{}",
            file.configs(),
            mib(occ + clr),
            mib(occ),
            mib(clr),
            mib(limit),
            if clr > 0 && occ <= limit {
                ": add --no-clearance to show occupancy only"
            } else {
                ": export a coarser C-space"
            }
        )));
    }
    // The page text is built in memory: base64 (4/3) of the data, plus a copy while writing.
    crate::resources::check_memory(
        "view page",
        crate::resources::estimate(occ + clr, 2.0 * 4.0 / 3.0 + 1.0, 1 << 20),
    )
}

/// The HTML page for `file` (shown as `file_name`) with `paths` overlaid.
pub fn html(
    file: &CSpaceFile,
    file_name: &str,
    paths: &[ViewPath],
    with_clearance: bool,
) -> Result<String> {
    check_size(file_name, file, with_clearance)?;
    let clr = if with_clearance {
        file.clearance.as_ref()
    } else {
        None
    };
    let viridis: Vec<_> = (0..9).map(|k| colormap::viridis(k as f64 / 8.0)).collect();
    let meta = json!({
        "scene": file.header.scene,
        "file": file_name,
        "configs": file.configs(),
        "axes": file.header.axes,
        "clearance": clr.is_some(),
        "cap": file.header.clearance_cap,
        "safe_distance": file.header.safe_distance,
        "colors": {
            "free": colormap::FREE, "occupied": colormap::OCCUPIED,
            "collision_dark": colormap::COLLISION_DARK, "path": colormap::PATH,
            "start": colormap::START, "target": colormap::TARGET, "viridis": viridis,
        },
        "paths": paths.iter().map(|p| json!({"name": p.name, "t": p.t, "rows": p.path.rows})).collect::<Vec<_>>(),
    });
    // `</` inside a <script> block would end it early.
    let meta = meta.to_string().replace("</", "<\\/");
    let occ = base64::encode(&file.occupancy.to_le_bytes());
    let clr = clr.map_or(String::new(), |c| {
        let bytes: Vec<u8> = c.iter().flat_map(|h| h.to_bits().to_le_bytes()).collect();
        base64::encode(&bytes)
    });
    let mut out = String::with_capacity(TEMPLATE.len() + meta.len() + occ.len() + clr.len());
    let (head, rest) = TEMPLATE.split_once("/*@CSP@*/").expect("template: CSP");
    out.push_str(head);
    out.push_str(&csp());
    let (a, rest) = rest.split_once("/*@META@*/").expect("template: META");
    let (b, rest) = rest.split_once("@OCC@").expect("template: OCC");
    let (c, d) = rest.split_once("@CLR@").expect("template: CLR");
    for part in [a, &meta, b, &occ, c, &clr, d] {
        out.push_str(part);
    }
    Ok(out)
}

/// The page's Content-Security-Policy: nothing may load or run but the page's own script,
/// named by its SHA-256 (so a script that a forged file's text smuggled in would not run even
/// if it reached the DOM), inline styles and `data:` images; no network at all.
fn csp() -> String {
    use sha2::Digest;
    let (_, tail) = TEMPLATE
        .rsplit_once("<script>")
        .expect("template: main script");
    let (script, _) = tail.split_once("</script>").expect("template: script end");
    let hash = base64::encode(&sha2::Sha256::digest(script.as_bytes()));
    format!(
        "default-src 'none'; script-src 'sha256-{hash}'; style-src 'unsafe-inline'; \
         img-src data:; base-uri 'none'; form-action 'none'"
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cspace::{Axis, Bitmap};
    use half::f16;

    fn file(n: usize) -> CSpaceFile {
        let axes = vec![Axis {
            name: "a".into(),
            min: 0.0,
            step: 360.0 / n as f64,
            count: n,
            wrap: true,
        }];
        let mut occ = Bitmap::new(n);
        occ.set(1, true);
        let clr = vec![f16::from_f32(7.5); n];
        CSpaceFile::new("s", "00", 5.0, None, 100.0, axes, occ, Some(clr))
    }

    #[test]
    fn size_limit_names_the_sizes_and_the_way_out() {
        let f = file(720);
        // 720 configurations: 96 bytes of words, 1440 of clearance.
        assert_eq!(payload(&f, true), (96, 1440));
        assert_eq!(payload(&f, false), (96, 0));
        assert!(check_size_limit("f.cspace", &f, true, 1536).is_ok());
        let e = check_size_limit("f.cspace", &f, true, 1000).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let m = e.to_string();
        assert!(
            m.contains("f.cspace") && m.contains("720 configurations"),
            "{m}"
        );
        assert!(m.contains("--no-clearance"), "{m}");
        assert!(check_size_limit("f.cspace", &f, false, 1000).is_ok());
        let m = check_size_limit("f.cspace", &f, false, 50)
            .unwrap_err()
            .to_string();
        assert!(m.contains("coarser"), "{m}");
    }

    #[test]
    fn page_embeds_data_and_escapes_script_ends() {
        let mut f = file(8);
        f.header.scene = "</script><b>".into();
        let page = html(&f, "x.cspace", &[], true).unwrap();
        assert!(!page.contains("</script><b>"));
        // Bit 1 set: first word 0x02 → base64 of [2, 0, 0, 0, 0, 0, 0, 0].
        assert!(page.contains(&base64::encode(&[2, 0, 0, 0, 0, 0, 0, 0])));
        assert!(!page.contains("@OCC@") && !page.contains("/*@META@*/"));
        assert!(page.contains("script-src 'sha256-") && !page.contains("/*@CSP@*/"));
        // Names from the file never go through the HTML parser.
        assert!(!TEMPLATE.contains("innerHTML") && !TEMPLATE.contains("insertAdjacentHTML"));
    }
}
