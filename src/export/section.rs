//! A 2-D or 3-D section of a C-space: which axes are shown (`--axes`) and where the others are
//! held (`--at name=deg,…`), validated against the file's axes.

use crate::cspace::{Axis, Grid};
use crate::error::{Error, Result};

/// A validated section request.
#[derive(Clone, Debug, PartialEq)]
pub struct Section {
    /// Horizontal axis (file axis number).
    pub h: usize,
    /// Vertical axis (radius in a circular display).
    pub v: usize,
    /// Montage: the axis the slices are taken along.
    pub slice: Option<usize>,
    /// The other axes, held at these grid indices: (axis, index).
    pub fixed: Vec<(usize, usize)>,
}

impl Section {
    /// Parse `--axes` (2 or 3 distinct axis names; optional for a 2-D file) and `--at`
    /// (`name=deg` for every other axis).
    pub fn parse(axes: &[Axis], axes_arg: Option<&str>, at_arg: Option<&str>) -> Result<Self> {
        let names = || {
            axes.iter()
                .map(|a| a.name.as_str())
                .collect::<Vec<_>>()
                .join(",")
        };
        let find = |flag: &str, n: &str| -> Result<usize> {
            axes.iter().position(|a| a.name == n).ok_or_else(|| {
                Error::input(format!(
                    "{flag}: unknown axis `{n}` (the file has {})",
                    names()
                ))
            })
        };
        // A 2-D file needs no --axes: its two axes, in file order.
        let both = (axes.len() == 2).then(|| format!("{},{}", axes[0].name, axes[1].name));
        let axes_arg = axes_arg.or(both.as_deref()).ok_or_else(|| {
            Error::input(format!(
                "--axes: required for --format png (2 or 3 of {})",
                names()
            ))
        })?;
        let shown: Vec<usize> = axes_arg
            .split(',')
            .map(|s| find("--axes", s.trim()))
            .collect::<Result<_>>()?;
        if !(2..=3).contains(&shown.len()) {
            return Err(Error::input(format!(
                "--axes: {} axes given (`{axes_arg}`); a picture shows 2, a montage 3",
                shown.len()
            )));
        }
        for (k, a) in shown.iter().enumerate() {
            if shown[..k].contains(a) {
                return Err(Error::input(format!(
                    "--axes: axis `{}` given twice",
                    axes[*a].name
                )));
            }
        }
        let mut fixed: Vec<(usize, usize)> = Vec::new();
        for item in at_arg
            .unwrap_or("")
            .split(',')
            .map(str::trim)
            .filter(|s| !s.is_empty())
        {
            let (n, v) = item
                .split_once('=')
                .ok_or_else(|| Error::input(format!("--at: `{item}` is not `name=degrees`")))?;
            let k = find("--at", n.trim())?;
            if shown.contains(&k) {
                return Err(Error::input(format!(
                    "--at: axis `{}` is shown (--axes), it cannot also be held",
                    axes[k].name
                )));
            }
            if fixed.iter().any(|&(j, _)| j == k) {
                return Err(Error::input(format!(
                    "--at: axis `{}` given twice",
                    axes[k].name
                )));
            }
            let deg: f64 = v
                .trim()
                .parse()
                .ok()
                .filter(|d: &f64| d.is_finite())
                .ok_or_else(|| Error::input(format!("--at: {n} = `{v}` is not a number")))?;
            let ax = &axes[k];
            let i = ax.snap(deg).ok_or_else(|| {
                Error::input(format!(
                    "--at: {n} = {deg} is outside axis `{}` range [{}, {}]",
                    ax.name,
                    ax.min,
                    ax.max()
                ))
            })?;
            fixed.push((k, i));
        }
        let missing: Vec<&str> = (0..axes.len())
            .filter(|k| !shown.contains(k) && !fixed.iter().any(|&(j, _)| j == *k))
            .map(|k| axes[k].name.as_str())
            .collect();
        if !missing.is_empty() {
            return Err(Error::input(format!(
                "--at: no value for axis {} (every axis not in --axes needs `name=degrees`)",
                missing
                    .iter()
                    .map(|m| format!("`{m}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
        fixed.sort();
        Ok(Section {
            h: shown[0],
            v: shown[1],
            slice: shown.get(2).copied(),
            fixed,
        })
    }

    /// Grid indices of the configuration at (`ih`, `iv`) in slice `is` (ignored without one).
    pub fn indices(&self, dims: usize, ih: usize, iv: usize, is: usize) -> Vec<usize> {
        let mut idx = vec![0; dims];
        for &(k, i) in &self.fixed {
            idx[k] = i;
        }
        idx[self.h] = ih;
        idx[self.v] = iv;
        if let Some(s) = self.slice {
            idx[s] = is;
        }
        idx
    }

    /// Linear index of that configuration.
    pub fn linear(&self, grid: &Grid, ih: usize, iv: usize, is: usize) -> usize {
        grid.index(&self.indices(grid.dims(), ih, iv, is))
    }

    /// `name=value°` of the held axes, for titles.
    pub fn describe_fixed(&self, axes: &[Axis]) -> String {
        self.fixed
            .iter()
            .map(|&(k, i)| {
                format!(
                    "{} = {}°",
                    axes[k].name,
                    crate::render::fmt_tick(axes[k].value(i), axes[k].step)
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    fn axes() -> Vec<Axis> {
        let a = |n: &str, min, wrap| Axis {
            name: n.into(),
            min,
            step: 2.0,
            count: if wrap { 180 } else { 36 },
            wrap,
        };
        vec![
            a("t1", 0.0, true),
            a("e1", -10.0, false),
            a("t2", 0.0, true),
            a("e2", -10.0, false),
        ]
    }
    #[test]
    fn parses_and_refuses() {
        let s = Section::parse(&axes(), Some("t1,e1"), Some("t2=161, e2=16")).unwrap();
        assert_eq!((s.h, s.v, s.slice), (0, 1, None));
        assert_eq!(s.fixed, vec![(2, 81), (3, 13)]);
        let m = Section::parse(&axes(), Some("t1,e1,t2"), Some("e2=-10")).unwrap();
        let two = &axes()[..2];
        assert_eq!(Section::parse(two, None, None).unwrap().fixed, vec![]);
        assert_eq!(m.slice, Some(2));
        for (ax, at, needle) in [
            (None, None, "required"),
            (Some("t1"), Some("e1=0,t2=0,e2=0"), "shows 2"),
            (Some("t1,e1,t2,e2"), None, "montage 3"),
            (Some("t1,x"), None, "unknown axis `x`"),
            (Some("t1,t1"), None, "twice"),
            (Some("t1,e1"), Some("t2=0"), "`e2`"),
            (Some("t1,e1"), Some("t2=0,e2=61"), "outside"),
            (Some("t1,e1"), Some("t2=0,e2=abc"), "not a number"),
            (Some("t1,e1"), Some("t2=0,e2=1,e1=3"), "shown"),
            (Some("t1,e1"), Some("t2=0,t2=1,e2=0"), "twice"),
            (Some("t1,e1"), Some("t2:0,e2=0"), "name=degrees"),
        ] {
            let e = Section::parse(&axes(), ax, at).unwrap_err().to_string();
            assert!(e.contains(needle), "{ax:?} {at:?}: {e}");
        }
    }
}
