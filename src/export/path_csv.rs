//! Reading a planned path for `--path`: the CSV of `plan -o` (contract §3), header
//! `t_s,<axis names…>`. Columns are matched by axis name; extra columns are ignored.

use std::path::Path;

use crate::cspace::Axis;
use crate::error::{Error, Result};

/// A path: for each row, the angle of every file axis (`None` where the CSV has no column).
#[derive(Clone, Debug, PartialEq)]
pub struct PathCsv {
    pub rows: Vec<Vec<Option<f64>>>,
    /// Which file axes the CSV has.
    pub has: Vec<bool>,
}

impl PathCsv {
    /// Parse CSV text (`name` is for messages); `need` lists file axes that must have columns.
    pub fn parse(text: &str, name: &str, axes: &[Axis], need: &[usize]) -> Result<Self> {
        let mut lines = text
            .lines()
            .enumerate()
            .filter(|(_, l)| !l.trim().is_empty());
        let (_, header) = lines
            .next()
            .ok_or_else(|| Error::input(format!("{name}: empty path CSV")))?;
        let cols: Vec<&str> = header.split(',').map(str::trim).collect();
        let col_of: Vec<Option<usize>> = axes
            .iter()
            .map(|a| cols.iter().position(|c| *c == a.name))
            .collect();
        let missing: Vec<&str> = need
            .iter()
            .filter(|&&k| col_of[k].is_none())
            .map(|&k| axes[k].name.as_str())
            .collect();
        if !missing.is_empty() {
            return Err(Error::input(format!(
                "{name}: header `{header}` has no column for axis {} (expected `t_s,<axis names>`)",
                missing.join(", ")
            )));
        }
        let mut rows = Vec::new();
        for (ln, line) in lines {
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if cells.len() != cols.len() {
                return Err(Error::input(format!(
                    "{name}:{}: {} fields, the header has {}",
                    ln + 1,
                    cells.len(),
                    cols.len()
                )));
            }
            let mut row = Vec::with_capacity(axes.len());
            for (k, c) in col_of.iter().enumerate() {
                row.push(match c {
                    None => None,
                    Some(j) => Some(
                        cells[*j]
                            .parse::<f64>()
                            .ok()
                            .filter(|v| v.is_finite())
                            .ok_or_else(|| {
                                Error::input(format!(
                                    "{name}:{}: `{}` in column `{}` is not a number",
                                    ln + 1,
                                    cells[*j],
                                    axes[k].name
                                ))
                            })?,
                    ),
                });
            }
            rows.push(row);
        }
        if rows.is_empty() {
            return Err(Error::input(format!(
                "{name}: path CSV has a header but no rows"
            )));
        }
        Ok(PathCsv {
            rows,
            has: col_of.iter().map(Option::is_some).collect(),
        })
    }

    /// Read and parse a file.
    pub fn read(path: &Path, axes: &[Axis], need: &[usize]) -> Result<Self> {
        let text = crate::input::read_text(path, crate::input::Kind::PathCsv)?;
        Self::parse(&text, &crate::term::shown(&path).to_string(), axes, need)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn matches_columns_by_name() {
        let ax = |n: &str| Axis {
            name: n.into(),
            min: 0.0,
            step: 2.0,
            count: 180,
            wrap: true,
        };
        let axes = vec![ax("t1"), ax("e1"), ax("t2")];
        let p = PathCsv::parse("t_s,e1,t1\n0,1,2\n0.4,3,4\n", "p.csv", &axes, &[0, 1]).unwrap();
        assert_eq!(
            p.rows,
            vec![
                vec![Some(2.0), Some(1.0), None],
                vec![Some(4.0), Some(3.0), None]
            ]
        );
        assert_eq!(p.has, vec![true, true, false]);
        for (text, needle) in [
            ("t_s,t1\n0,1\n", "no column for axis e1"),
            ("t_s,t1,e1\n0,1\n", ":2: 2 fields"),
            ("t_s,t1,e1\n0,x,1\n", "`x` in column `t1`"),
            ("t_s,t1,e1\n", "no rows"),
            ("", "empty"),
        ] {
            let e = PathCsv::parse(text, "p.csv", &axes, &[0, 1])
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
    }
}
