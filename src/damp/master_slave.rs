//! Master–slave driving on a 4-D C-space (thesis §4.4.1): the 2-D section of the `.cspace`
//! at the slave turret's pose is the master's C-space; ObstacleGrouping (Alg. 4.5) turns it
//! into rectangles for End Damping. Instant multi-driving (§4.4.2): regroup whenever the other
//! turret enters another grid cell.

use super::grouping::{obstacle_grouping, GroupingParams};
use super::obstacle::{wrap180, Obstacle};
use super::scenario::MasterSpec;
use crate::cspace::{Axis, CSpaceFile};
use crate::error::{Error, Result};

/// The loaded 4-D C-space and which axes are whose.
#[derive(Clone, Debug)]
pub struct MasterSlave {
    file: CSpaceFile,
    /// Axis indices of the master's traverse and elevation.
    master: [usize; 2],
    /// Axis indices of the slave's traverse and elevation.
    slave: [usize; 2],
    params: GroupingParams,
    last_cell: Option<[usize; 2]>,
}

impl MasterSlave {
    /// Load and check the file named in `spec` (4-D, axes present, traverse axes full turns).
    pub fn load(spec: &MasterSpec, elevation_range: [f64; 2]) -> Result<Self> {
        let file = CSpaceFile::read(&spec.cspace).map_err(|e| e.context("master.cspace"))?;
        MasterSlave::new(file, spec, elevation_range)
    }

    /// As [`MasterSlave::load`] with the file already read.
    pub fn new(file: CSpaceFile, spec: &MasterSpec, elevation_range: [f64; 2]) -> Result<Self> {
        let axes = &file.header.axes;
        let names: Vec<&str> = axes.iter().map(|a| a.name.as_str()).collect();
        if axes.len() != 4 {
            return Err(Error::input(format!(
                "master.cspace: {} has {} axes ({}); master–slave needs a 4-D C-space",
                crate::term::shown(&spec.cspace),
                axes.len(),
                names.join(",")
            )));
        }
        let mut master = [0usize; 2];
        for (k, m) in master.iter_mut().enumerate() {
            *m = names
                .iter()
                .position(|n| *n == spec.axes[k])
                .ok_or_else(|| {
                    Error::input(format!(
                        "master.axes[{k}]: axis `{}` is not in {} (axes: {})",
                        spec.axes[k],
                        crate::term::shown(&spec.cspace),
                        names.join(",")
                    ))
                })?;
        }
        if master[0] == master[1] {
            return Err(Error::input(format!(
                "master.axes: `{}` named twice",
                spec.axes[0]
            )));
        }
        if !axes[master[0]].wrap {
            return Err(Error::input(format!(
                "master.axes[0]: `{}` is not a full-turn (wrap) axis, cannot be a traverse",
                spec.axes[0]
            )));
        }
        let rest: Vec<usize> = (0..4).filter(|k| !master.contains(k)).collect();
        // the slave's traverse is its wrapping axis; file order otherwise
        let slave = if !axes[rest[0]].wrap && axes[rest[1]].wrap {
            [rest[1], rest[0]]
        } else {
            [rest[0], rest[1]]
        };
        let mut params = GroupingParams::new(spec.max_obstacles);
        params.limits = Some(elevation_range);
        let ms = MasterSlave {
            file,
            master,
            slave,
            params,
            last_cell: None,
        };
        ms.snap_slave(spec.slave_at)?;
        Ok(ms)
    }

    /// The master's `[traverse, elevation]` axes: the section's.
    pub fn master_axes(&self) -> [&Axis; 2] {
        [self.axis(self.master[0]), self.axis(self.master[1])]
    }

    fn axis(&self, k: usize) -> &Axis {
        &self.file.header.axes[k]
    }

    fn snap_slave(&self, at: [f64; 2]) -> Result<[usize; 2]> {
        let mut idx = [0usize; 2];
        for k in 0..2 {
            let a = self.axis(self.slave[k]);
            idx[k] = a.snap(at[k]).ok_or_else(|| {
                Error::input(format!(
                    "master.slave_at[{k}]: {} is outside axis `{}` [{}, {}]",
                    at[k],
                    a.name,
                    a.min,
                    a.max()
                ))
            })?;
        }
        Ok(idx)
    }

    /// The 2-D section at the slave's grid cell: `occ[i_t·count_e + i_e]` over the master's
    /// axes (§4.4.1, Fig. 4.45).
    pub fn section(&self, slave_cell: [usize; 2]) -> Vec<bool> {
        let grid = self.file.grid();
        let (nt, ne) = (
            self.axis(self.master[0]).count,
            self.axis(self.master[1]).count,
        );
        let mut idx = [0usize; 4];
        idx[self.slave[0]] = slave_cell[0];
        idx[self.slave[1]] = slave_cell[1];
        let mut out = vec![false; nt * ne];
        for it in 0..nt {
            for ie in 0..ne {
                idx[self.master[0]] = it;
                idx[self.master[1]] = ie;
                out[it * ne + ie] = self.file.occupancy.get(grid.index(&idx));
            }
        }
        out
    }

    /// Obstacles for End Damping at the slave pose `at`; `None` when the slave is still in the
    /// grid cell of the last call (nothing to regroup).
    pub fn regroup(&mut self, at: [f64; 2]) -> Result<Option<Vec<Obstacle>>> {
        let at = [wrap180(at[0]), at[1]];
        let cell = self.snap_slave(at)?;
        if self.last_cell == Some(cell) {
            return Ok(None);
        }
        self.last_cell = Some(cell);
        let occ = self.section(cell);
        let groups = obstacle_grouping(
            &occ,
            [self.axis(self.master[0]), self.axis(self.master[1])],
            &self.params,
        )?;
        Ok(Some(
            groups
                .into_iter()
                .map(|g| Obstacle::new(g.rect, g.hang, f64::NEG_INFINITY))
                .collect(),
        ))
    }
}
