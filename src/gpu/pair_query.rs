//! Host side of `shaders/pair_query.wgsl` (CPU twin: `twin_pair_query`): one pair table,
//! cut into tiles so no binding exceeds the adapter's `max_storage_buffer_binding_size`,
//! each tile dispatched in 2-D when it needs more than `max_groups_x` workgroups.

use crate::error::{Error, Result};

use super::context::GpuContext;
use super::pack::{PairPlan, ScenePack};
use super::structs::{PairParams, CODES_PER_WORD, STATS_WORDS, WORKGROUP};

/// Which entry point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Occupancy codes only (`threshold_main`).
    Threshold,
    /// Codes and clearance (`min_distance_main`).
    MinDistance,
}

/// One tile's results: codes packed 4 bits per configuration (8 per word), and the f32
/// clearance per configuration in `MinDistance` mode.
#[derive(Clone, Debug, PartialEq)]
pub struct TileOut {
    pub codes: Vec<u32>,
    pub clearance: Option<Vec<f32>>,
    pub stats: Stats,
}

/// What the traversals of a tile cost (the stats words after its codes, `common.wgsl`).
/// `overflow` is always counted; the rest only when the kernel runs with `debug` set
/// ([`PairKernel::debug`]), else zero.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Invocations whose traversal overflowed its stack or was cut short by the driver (a
    /// fault: never dropped).
    pub overflow: u32,
    /// Deepest stack of any invocation (entries); must stay below `STACK`.
    pub stack_high_water: u32,
    /// Most node-pair steps of one invocation.
    pub max_steps: u32,
    /// All node-pair steps (wraps at 2³²; debug figures only).
    pub steps: u32,
}

impl Stats {
    fn from_words(w: &[u32]) -> Stats {
        Stats {
            overflow: w[0],
            stack_high_water: w[1],
            max_steps: w[2],
            steps: w[3],
        }
    }

    /// Fold another tile's stats into these.
    pub fn merge(&mut self, o: &Stats) {
        self.overflow += o.overflow;
        self.stack_high_water = self.stack_high_water.max(o.stack_high_water);
        self.max_steps = self.max_steps.max(o.max_steps);
        self.steps = self.steps.wrapping_add(o.steps);
    }
}

impl TileOut {
    /// Code of tile-local configuration `lin`.
    #[inline]
    pub fn code(&self, lin: usize) -> u8 {
        ((self.codes[lin / CODES_PER_WORD] >> ((lin % CODES_PER_WORD) * 4)) & 0xF) as u8
    }
}

/// Tiles `(start, len)` covering `0..n`: each a multiple of 64 configurations long (so code
/// words never straddle tiles), at most `max` long.
pub fn tiles(n: usize, max: usize) -> Vec<(usize, usize)> {
    let step = (max / 64).max(1) * 64;
    (0..n).step_by(step).map(|s| (s, step.min(n - s))).collect()
}

/// The longest tile the context allows in `mode`.
pub fn max_tile(ctx: &GpuContext, mode: Mode) -> usize {
    let by_binding = match mode {
        Mode::MinDistance => ctx.max_binding / 4,
        Mode::Threshold => ctx.max_binding.saturating_mul(CODES_PER_WORD as u64 / 4),
    };
    // One dispatch covers at most max_groups_x² workgroups.
    let by_dispatch = (ctx.max_groups_x as u64).pow(2) * WORKGROUP as u64;
    (ctx.tile_configs as u64)
        .min(by_binding)
        .min(by_dispatch)
        .max(64) as usize
}

/// Workgroup counts `(x, y)` for `len` invocations.
pub fn dispatch_size(len: usize, max_groups_x: u32) -> (u32, u32) {
    let groups = len.div_ceil(WORKGROUP as usize).max(1);
    let gx = groups.min(max_groups_x as usize);
    (gx as u32, groups.div_ceil(gx) as u32)
}

/// Scene-wide buffers (uploaded once per build) and the reusable tile buffers.
pub struct Buffers {
    nodes: wgpu::Buffer,
    points: wgpu::Buffer,
    params: wgpu::Buffer,
    codes: wgpu::Buffer,
    clearance: wgpu::Buffer,
    codes_staging: wgpu::Buffer,
    clearance_staging: wgpu::Buffer,
}

impl Buffers {
    /// Upload the packed trees; size the tile buffers for tiles of `max_tile` configurations.
    pub fn new(ctx: &GpuContext, pack: &ScenePack, max_tile: usize, mode: Mode) -> Result<Buffers> {
        use wgpu::BufferUsages as U;
        let code_bytes = ((max_tile.div_ceil(CODES_PER_WORD) + STATS_WORDS) * 4) as u64;
        let clr_bytes = if mode == Mode::MinDistance {
            max_tile as u64 * 4
        } else {
            16
        };
        Ok(Buffers {
            nodes: ctx.upload("nodes", bytemuck::cast_slice(&pack.nodes))?,
            points: ctx.upload("points", bytemuck::cast_slice(&pack.points))?,
            params: ctx.buffer(
                "params",
                std::mem::size_of::<PairParams>() as u64,
                U::UNIFORM | U::COPY_DST,
            )?,
            codes: ctx.buffer("codes", code_bytes, U::STORAGE | U::COPY_SRC | U::COPY_DST)?,
            clearance: ctx.buffer("clearance", clr_bytes, U::STORAGE | U::COPY_SRC)?,
            codes_staging: ctx.buffer("codes staging", code_bytes, U::MAP_READ | U::COPY_DST)?,
            clearance_staging: ctx.buffer(
                "clearance staging",
                clr_bytes,
                U::MAP_READ | U::COPY_DST,
            )?,
        })
    }
}

/// One pair's kernel: its poses uploaded and its bind group made.
pub struct PairKernel<'a> {
    ctx: &'a GpuContext,
    bufs: &'a Buffers,
    plan: &'a PairPlan,
    mode: Mode,
    bind_group: wgpu::BindGroup,
    _poses: wgpu::Buffer,
    /// Count steps and stack high-water marks (slower: atomics per invocation).
    pub debug: bool,
}

impl<'a> PairKernel<'a> {
    pub fn new(
        ctx: &'a GpuContext,
        bufs: &'a Buffers,
        plan: &'a PairPlan,
        mode: Mode,
    ) -> Result<PairKernel<'a>> {
        if plan.len() >= u32::MAX as usize {
            return Err(Error::runtime(format!(
                "GPU: pair table of {} configurations exceeds the kernel's u32 index",
                plan.len()
            )));
        }
        let poses = ctx.upload("poses", bytemuck::cast_slice(&plan.poses))?;
        let pipeline = match mode {
            Mode::Threshold => &ctx.threshold_pipeline,
            Mode::MinDistance => &ctx.min_distance_pipeline,
        };
        let mut entries = vec![
            entry(0, &bufs.params),
            entry(1, &bufs.nodes),
            entry(2, &bufs.points),
            entry(3, &poses),
            entry(4, &bufs.codes),
        ];
        if mode == Mode::MinDistance {
            entries.push(entry(5, &bufs.clearance));
        }
        // Bind group: the auto layout of the entry point holds only the bindings it uses.
        let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("pair_query"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        Ok(PairKernel {
            ctx,
            bufs,
            plan,
            mode,
            bind_group,
            _poses: poses,
            debug: crate::build::trace(),
        })
    }

    /// Run configurations `start .. start + len` of the pair table.
    pub fn run_tile(&self, start: usize, len: usize) -> Result<TileOut> {
        let ctx = self.ctx;
        let (gx, gy) = dispatch_size(len, ctx.max_groups_x);
        let params = PairParams {
            start: start as u32,
            len: len as u32,
            row_pitch: gx * WORKGROUP,
            debug: self.debug as u32,
            ..self.plan.params
        };
        ctx.queue
            .write_buffer(&self.bufs.params, 0, bytemuck::bytes_of(&params));
        let code_words = len.div_ceil(CODES_PER_WORD);
        let code_bytes = ((code_words + STATS_WORDS) * 4) as u64;
        let clr_bytes = len as u64 * 4;
        // Encoder: clear the code words, dispatch, copy results to the staging buffers.
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        enc.clear_buffer(&self.bufs.codes, 0, Some(code_bytes.next_multiple_of(4)));
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some("pair_query"),
                timestamp_writes: None,
            });
            pass.set_pipeline(match self.mode {
                Mode::Threshold => &ctx.threshold_pipeline,
                Mode::MinDistance => &ctx.min_distance_pipeline,
            });
            pass.set_bind_group(0, &self.bind_group, &[]);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        ctx.queue.submit([enc.finish()]);
        let words = ctx.read_back(&self.bufs.codes, &self.bufs.codes_staging, code_bytes)?;
        let mut codes: Vec<u32> = bytemuck::pod_collect_to_vec(&words[..code_bytes as usize]);
        let stats = Stats::from_words(&codes[code_words..]);
        codes.truncate(code_words);
        if stats.overflow > 0 {
            // Unreachable for trees of median splits (depth bound in `sphere_tree`); if it
            // ever happens the tile's bits are incomplete, so the build must fail, not lie.
            return Err(Error::runtime(format!(
                "GPU {}: {} traversals of pair table configurations {start}..{} did not finish \
                 (stack of {} entries overflowed, or the driver ended the loop early: Mesa's \
                 llvmpipe/lavapipe stop every shader loop after 65535 iterations); the result \
                 would be incomplete, so nothing is written. Use --backend cpu",
                ctx.describe(),
                stats.overflow,
                start + len,
                crate::build::query::STACK
            )));
        }
        let clearance = match self.mode {
            Mode::Threshold => None,
            Mode::MinDistance => {
                let b = ctx.read_back(
                    &self.bufs.clearance,
                    &self.bufs.clearance_staging,
                    clr_bytes,
                )?;
                Some(bytemuck::pod_collect_to_vec(&b[..clr_bytes as usize]))
            }
        };
        Ok(TileOut {
            codes,
            clearance,
            stats,
        })
    }
}

fn entry(binding: u32, b: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: b.as_entire_binding(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn tiles_cover_and_align() {
        for (n, max) in [
            (0usize, 64usize),
            (1, 64),
            (64, 64),
            (65, 64),
            (1000, 100),
            (5, 1),
        ] {
            let t = tiles(n, max);
            let mut next = 0;
            for &(s, l) in &t {
                assert_eq!(s, next);
                assert_eq!(s % 64, 0);
                assert!(l > 0);
                next = s + l;
            }
            assert_eq!(next, n);
        }
    }

    #[test]
    fn dispatch_covers() {
        for (len, mx) in [(1usize, 65535u32), (64 * 65535 + 1, 65535), (10_000, 7)] {
            let (x, y) = dispatch_size(len, mx);
            assert!(x <= mx && y <= mx.max(y));
            assert!((x as usize * y as usize) * 64 >= len);
            assert!(((x as usize) * (y as usize - 1)) * 64 < len);
        }
    }
}
