//! Host side of a pair table's two stages (issue 10): `shaders/cull.wgsl` (CPU twin
//! `twin_cull`) proves configurations free by bounds, whole B-blocks at once, and compacts
//! the rest into a survivor list; `shaders/pair_query.wgsl` (CPU twin `twin_pair_query`)
//! traverses the survivors with persistent lanes that take them from a queue in rounds, so no
//! lane idles on a settled configuration or on a short traversal, and no round runs more than
//! its step budget per lane: a traversal still in flight is saved and resumed by the next round
//! (issue 20), so none is ever cut short, restarted or refused for its length. The table is
//! cut into tiles so no binding exceeds the adapter's `max_storage_buffer_binding_size`; each
//! stage dispatches in 2-D when it needs more than `max_groups_x` workgroups. Only the
//! survivor count (between the stages) and the survivors' results come back.

use crate::error::{Error, Result};

use super::context::GpuContext;
use super::pack::{PairPlan, ScenePack};
use super::structs::{
    PairParams, CODES_PER_WORD, CODE_SHIFT, LOCAL_BITS, SLOT_WORDS, STATS_WORDS, WORKGROUP,
};

/// Stats words the host reads or sets (`common.wgsl`).
const STAT_NEXT: usize = 8;
const STAT_UNFINISHED: usize = 9;
const STAT_RESUMES: usize = 10;
const STAT_SAVES: usize = 11;
// `set_stats(STAT_NEXT, &[0; 4])` clears all four.
const _: () = assert!(
    STAT_UNFINISHED == STAT_NEXT + 1
        && STAT_RESUMES == STAT_NEXT + 2
        && STAT_SAVES == STAT_NEXT + 3
);

/// Rounds of stage `pair_query` submitted together at most. Rounds need nothing from the host,
/// so it reads the stats back only after each batch (a read-back waits for the queue to drain,
/// which a GPU would do after every short dispatch); the batch doubles from 1 while work
/// remains, so at most half of a tile's rounds run after its queue is empty. On llvmpipe the
/// batching measured no different in time: there each dispatch runs synchronously anyway.
pub const MAX_BATCH: usize = 16;

/// Node-pair steps one lane of stage `pair_query` runs in one dispatch, at most, on software
/// adapters and on GPUs: a dispatch's work is bounded by budget × lanes (issue 20 item 2).
/// A traversal still in flight then is saved and resumed in the next round, so a lane's loops
/// stay far below Mesa's limit of 65 535 iterations (docs/gpu.md) however long the traversal.
/// Software: 1 024 lanes × 256 steps, about 40 ms a dispatch on llvmpipe on this 2-core
/// machine (6–7 M steps/s, docs/gpu.md). GPUs: 2¹⁷ lanes × 2 048 steps = 2.7·10⁸ steps, a
/// fraction of a second even at 10⁹ steps/s, far under the 2 s Windows watchdog; not yet
/// measured on a hardware GPU (none was lent to this task): `scripts/gpu_bench.sh` prints it.
pub const SOFTWARE_BUDGET: u32 = 256;
pub const HARDWARE_BUDGET: u32 = 2048;
/// Persistent lanes per round on software adapters (a few per SIMD lane of the CPU's cores: few
/// enough that each takes many survivors, the point of persistence) and on GPUs (enough to
/// fill one).
pub const SOFTWARE_LANES: usize = 1024;
pub const HARDWARE_LANES: usize = 1 << 17;

/// Which entry point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Occupancy codes only (`threshold_main`).
    Threshold,
    /// Codes and clearance (`min_distance_main`).
    MinDistance,
}

/// One tile's results: codes packed 4 bits per configuration (8 per word), and the f32
/// clearance per configuration in `MinDistance` mode (the host expands the survivors'
/// results: configurations stage `cull` settled have code 0 and clearance `cap`).
#[derive(Clone, Debug, PartialEq)]
pub struct TileOut {
    pub codes: Vec<u32>,
    pub clearance: Option<Vec<f32>>,
    /// Stage `cull`'s survivors, tile-local, in the order of the GPU's list (any order).
    pub survivors: Vec<u32>,
    pub stats: Stats,
}

/// What a tile's stages did (the stats words at the head of `work`, `common.wgsl`), and how
/// long each stage took on the host's clock (submit to read-back). `survivors` and
/// `overflow` are always counted; the rest only when the kernels run with `debug` set
/// ([`PairKernel::debug`]), else zero.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Configurations given to stage `cull`.
    pub configs: u64,
    /// Configurations stage `cull` left for the traversal stage.
    pub survivors: u64,
    /// Traversals that overflowed their stack or were cut short by the driver (a fault:
    /// never dropped).
    pub overflow: u64,
    /// Deepest stack of any traversal (entries); must stay below `STACK`.
    pub stack_high_water: u32,
    /// Most node-pair steps of one traversal.
    pub max_steps: u32,
    /// All node-pair steps.
    pub steps: u64,
    /// B-blocks stage `cull` tested, and those it culled whole.
    pub blocks: u64,
    pub blocks_culled: u64,
    /// Per 8-lane group, 8 × its longest traversal, summed: `steps / lane_steps` is the
    /// fraction of lanes busy in the traversal stage.
    pub lane_steps: u64,
    /// Rounds (dispatches) of persistent lanes, and traversal states saved at a round's step
    /// budget and resumed by the next round.
    pub rounds: u64,
    pub saved: u64,
    /// Seconds in stage `cull` and in stage `pair_query` (host clock, read-back included).
    pub cull_s: f64,
    pub query_s: f64,
    /// The longest dispatch of either stage, submit to read-back of the stats words (issue 20
    /// item 2: the bound each dispatch's work is chosen to keep); for a batch of rounds
    /// submitted together, the batch's time over its rounds.
    pub longest_dispatch_s: f64,
}

impl Stats {
    fn from_words(w: &[u32]) -> Stats {
        Stats {
            survivors: w[0] as u64,
            overflow: w[1] as u64,
            stack_high_water: w[2],
            max_steps: w[3],
            steps: w[4] as u64,
            blocks: w[5] as u64,
            blocks_culled: w[6] as u64,
            lane_steps: w[7] as u64,
            ..Default::default()
        }
    }

    /// Fold another tile's stats into these.
    pub fn merge(&mut self, o: &Stats) {
        self.configs += o.configs;
        self.survivors += o.survivors;
        self.overflow += o.overflow;
        self.stack_high_water = self.stack_high_water.max(o.stack_high_water);
        self.max_steps = self.max_steps.max(o.max_steps);
        self.steps += o.steps;
        self.blocks += o.blocks;
        self.blocks_culled += o.blocks_culled;
        self.lane_steps += o.lane_steps;
        self.rounds += o.rounds;
        self.saved += o.saved;
        self.cull_s += o.cull_s;
        self.query_s += o.query_s;
        self.longest_dispatch_s = self.longest_dispatch_s.max(o.longest_dispatch_s);
    }

    /// Fraction of lanes busy in the traversal stage (debug runs; `None` without data).
    pub fn active_lanes(&self) -> Option<f64> {
        (self.lane_steps > 0).then(|| self.steps as f64 / self.lane_steps as f64)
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

/// The longest tile the context allows (the same in both modes).
pub fn max_tile(ctx: &GpuContext, _mode: Mode) -> usize {
    // `work` holds the stats and the survivor list (one u32 per configuration at most);
    // `clearance` an f32 per survivor.
    let by_binding = ctx.max_binding / 4 - STATS_WORDS as u64;
    // One dispatch covers at most max_groups_x² workgroups.
    let by_dispatch = (ctx.max_groups_x as u64).pow(2) * WORKGROUP as u64;
    let most = by_binding.min(by_dispatch).min(1 << LOCAL_BITS);
    (ctx.tile_configs as u64).clamp(64, most.max(64)) as usize
}

/// Persistent lanes of stage `pair_query` per round at most: a few per SIMD lane of the CPU's
/// cores on software adapters, enough to fill a GPU on hardware (`ctx.lanes` overrides), and
/// no more than one binding of save slots holds. A multiple of `WORKGROUP`.
pub fn max_lanes(ctx: &GpuContext) -> usize {
    let most = ctx.lanes.unwrap_or(if ctx.is_software() {
        SOFTWARE_LANES
    } else {
        HARDWARE_LANES
    });
    let by_binding = (ctx.max_binding / (SLOT_WORDS as u64 * 4)) as usize;
    let w = WORKGROUP as usize;
    most.max(1)
        .next_multiple_of(w)
        .min(by_binding / w * w)
        .max(w)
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
    /// Stats words and the survivor list (`common.wgsl`).
    work: wgpu::Buffer,
    /// One save slot of `SLOT_WORDS` per persistent lane (`shaders/pair_query.wgsl`); all
    /// empty (zero) between tiles.
    saved: wgpu::Buffer,
    /// Persistent lanes per round at most (`max_lanes`).
    lanes: usize,
    clearance: wgpu::Buffer,
    work_staging: wgpu::Buffer,
    clearance_staging: wgpu::Buffer,
}

impl Buffers {
    /// Upload the packed trees; size the tile buffers for tiles of `max_tile` configurations.
    pub fn new(ctx: &GpuContext, pack: &ScenePack, max_tile: usize, mode: Mode) -> Result<Buffers> {
        use wgpu::BufferUsages as U;
        let work_bytes = ((STATS_WORDS + max_tile) * 4) as u64;
        // No more lanes than a tile can have survivors (and their save slots).
        let lanes = max_lanes(ctx).min(max_tile.next_multiple_of(WORKGROUP as usize));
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
            work: ctx.buffer("work", work_bytes, U::STORAGE | U::COPY_SRC | U::COPY_DST)?,
            // Zeroed at creation (wgpu's guarantee): every slot empty.
            saved: ctx.buffer("save slots", (lanes * SLOT_WORDS * 4) as u64, U::STORAGE)?,
            lanes,
            clearance: ctx.buffer("clearance", clr_bytes, U::STORAGE | U::COPY_SRC)?,
            // Only the stats and the survivor list come back.
            work_staging: ctx.buffer(
                "work staging",
                ((STATS_WORDS + max_tile) * 4) as u64,
                U::MAP_READ | U::COPY_DST,
            )?,
            clearance_staging: ctx.buffer(
                "clearance staging",
                clr_bytes,
                U::MAP_READ | U::COPY_DST,
            )?,
        })
    }
}

/// One pair's kernels: its poses and cull data uploaded and both stages' bind groups made.
pub struct PairKernel<'a> {
    ctx: &'a GpuContext,
    bufs: &'a Buffers,
    plan: &'a PairPlan,
    mode: Mode,
    cull_group: wgpu::BindGroup,
    query_group: wgpu::BindGroup,
    query_pipeline: wgpu::ComputePipeline,
    _poses: wgpu::Buffer,
    _cull: wgpu::Buffer,
    /// Count steps, blocks, lanes and stack high-water marks (slower: atomics per invocation).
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
        let cull = ctx.upload("cull", bytemuck::cast_slice(&plan.cull))?;
        let pipeline = match mode {
            Mode::Threshold => &ctx.threshold_pipeline,
            Mode::MinDistance => &ctx.min_distance_pipeline,
        };
        let mut entries = vec![
            entry(0, &bufs.params),
            entry(1, &bufs.nodes),
            entry(2, &bufs.points),
            entry(3, &poses),
            entry(4, &bufs.work),
            entry(6, &bufs.saved),
        ];
        if mode == Mode::MinDistance {
            entries.push(entry(5, &bufs.clearance));
        }
        // Bind groups: the auto layout of an entry point holds only the bindings it uses.
        let query_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("pair_query"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &entries,
        });
        let cull_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("cull"),
            layout: &ctx.cull_pipeline.get_bind_group_layout(0),
            entries: &[
                entry(0, &bufs.params),
                entry(1, &cull),
                entry(2, &bufs.work),
            ],
        });
        Ok(PairKernel {
            ctx,
            bufs,
            plan,
            mode,
            cull_group,
            query_group,
            query_pipeline: pipeline.clone(),
            _poses: poses,
            _cull: cull,
            debug: crate::engine::trace(),
        })
    }

    /// Submit `rounds` dispatches of `n` invocations with the same `params` in one command
    /// buffer.
    fn dispatch_rounds(
        &self,
        label: &str,
        pipeline: &wgpu::ComputePipeline,
        group: &wgpu::BindGroup,
        params: PairParams,
        n: usize,
        rounds: usize,
    ) {
        let ctx = self.ctx;
        let (gx, gy) = dispatch_size(n, ctx.max_groups_x);
        let params = PairParams {
            row_pitch: gx * WORKGROUP,
            debug: self.debug as u32,
            ..params
        };
        ctx.queue
            .write_buffer(&self.bufs.params, 0, bytemuck::bytes_of(&params));
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        for _ in 0..rounds {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(label),
                timestamp_writes: None,
            });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, group, &[]);
            pass.dispatch_workgroups(gx, gy, 1);
        }
        ctx.queue.submit([enc.finish()]);
    }

    /// Write stats words from `at` on, before the next submit.
    fn set_stats(&self, at: usize, words: &[u32]) {
        self.ctx.queue.write_buffer(
            &self.bufs.work,
            (at * 4) as u64,
            bytemuck::cast_slice(words),
        );
    }

    fn read_head(&self) -> Result<Vec<u32>> {
        let bytes = (STATS_WORDS * 4) as u64;
        let h = self
            .ctx
            .read_back(&self.bufs.work, &self.bufs.work_staging, bytes)?;
        Ok(bytemuck::pod_collect_to_vec(&h[..STATS_WORDS * 4]))
    }

    /// Run configurations `start .. start + len` of the pair table through both stages.
    /// `progress` is told, after each round, how many more of the tile's configurations are
    /// settled (the increments sum to `len`).
    pub fn run_tile(
        &self,
        start: usize,
        len: usize,
        progress: &mut dyn FnMut(u64),
    ) -> Result<TileOut> {
        let ctx = self.ctx;
        let nb = self.plan.nb.max(1);
        let mut codes = vec![0u32; len.div_ceil(CODES_PER_WORD)];
        let cap = self.plan.params.cap;
        let mut clearance = (self.mode == Mode::MinDistance).then(|| vec![cap; len]);
        if len == 0 {
            progress(0);
            return Ok(TileOut {
                codes,
                clearance,
                survivors: Vec::new(),
                stats: Stats::default(),
            });
        }
        // Stage `cull`: one invocation per (row, B-block) the tile touches.
        let t0 = std::time::Instant::now();
        let (row0, row1) = (start / nb, (start + len - 1) / nb + 1);
        let blocks = self.plan.params.blocks as usize;
        let p = PairParams {
            start: start as u32,
            len: len as u32,
            row0: row0 as u32,
            ..self.plan.params
        };
        self.set_stats(0, &[0; STATS_WORDS]);
        let invocations = (row1 - row0) * blocks;
        let (pipeline, group) = (&ctx.cull_pipeline, &self.cull_group);
        self.dispatch_rounds("cull", pipeline, group, p, invocations, 1);
        let head = self.read_head()?;
        let n = head[0] as usize;
        if n > len {
            return Err(Error::runtime(format!(
                "GPU {}: stage cull reported {n} survivors of a {len}-configuration tile",
                ctx.describe()
            )));
        }
        let cull_s = t0.elapsed().as_secs_f64();
        let mut longest = cull_s;
        // Stage `pair_query`: persistent lanes over the survivors.
        let t1 = std::time::Instant::now();
        let mut stats = Stats::from_words(&head);
        let (mut rounds, mut saves) = (0u64, 0u64);
        let mut survivors = Vec::with_capacity(n);
        // Configurations reported settled so far: the culled ones now, each survivor when its
        // traversal ends.
        let mut told = (len - n) as u64;
        progress(told);
        if n > 0 {
            // Persistent lanes in rounds of at most `budget` steps per lane: each round's lanes
            // first resume the traversals they saved in the previous round, then take
            // survivors from the queue, whose counter runs on over the rounds. The same lanes
            // run every round of the tile, so each finds its own save slot, and the rounds
            // need nothing from the host: batches of them go in one submit.
            let budget = ctx.lane_budget.max(1);
            let lanes = self.bufs.lanes.min(n.next_multiple_of(WORKGROUP as usize));
            self.set_stats(STAT_NEXT, &[0; 4]);
            let (mut next, mut in_flight, mut batch) = (0usize, 0u32, 1usize);
            let mut head;
            loop {
                let p = PairParams {
                    start: start as u32,
                    len: n as u32,
                    // The first round finds every slot empty.
                    resume: (rounds > 0) as u32,
                    budget,
                    ..self.plan.params
                };
                let (pipeline, group) = (&self.query_pipeline, &self.query_group);
                let t = std::time::Instant::now();
                self.dispatch_rounds("pair_query", pipeline, group, p, lanes, batch);
                head = self.read_head()?;
                longest = longest.max(t.elapsed().as_secs_f64() / batch as f64);
                rounds += batch as u64;
                if head[STAT_UNFINISHED] > 0 {
                    return Err(Error::runtime(format!(
                        "GPU {}: {} traversals of pair table configurations {start}..{} were cut \
                         short by the driver although no lane ran more than {budget} steps in a \
                         dispatch; the result would be incomplete, so nothing is written. Use \
                         --backend cpu",
                        ctx.describe(),
                        head[STAT_UNFINISHED],
                        start + len
                    )));
                }
                let took = (head[STAT_NEXT] as usize).min(n);
                let was = in_flight;
                // Saved and not yet resumed.
                in_flight = head[STAT_SAVES].wrapping_sub(head[STAT_RESUMES]);
                if took == next && in_flight == 0 && was == 0 && took < n {
                    return Err(Error::runtime(format!(
                        "GPU {}: stage pair_query took no survivor of the queue",
                        ctx.describe()
                    )));
                }
                if in_flight as usize > lanes {
                    return Err(Error::runtime(format!(
                        "GPU {}: stage pair_query saved {in_flight} traversals with {lanes} lanes",
                        ctx.describe()
                    )));
                }
                next = took;
                // Survivors finished: taken and not in flight.
                let settled = (len - n + next).saturating_sub(in_flight as usize) as u64;
                progress(settled.saturating_sub(told));
                told = settled;
                if next == n && in_flight == 0 {
                    break;
                }
                batch = (2 * batch).min(MAX_BATCH);
            }
            saves = head[STAT_SAVES] as u64;
            let bytes = ((STATS_WORDS + n) * 4) as u64;
            let w = ctx.read_back(&self.bufs.work, &self.bufs.work_staging, bytes)?;
            let w: Vec<u32> = bytemuck::pod_collect_to_vec(&w[..bytes as usize]);
            stats = Stats::from_words(&w);
            let d = match self.mode {
                Mode::Threshold => None,
                Mode::MinDistance => {
                    let b = ctx.read_back(
                        &self.bufs.clearance,
                        &self.bufs.clearance_staging,
                        n as u64 * 4,
                    )?;
                    Some(bytemuck::pod_collect_to_vec::<u8, f32>(&b[..n * 4]))
                }
            };
            let mask = (1u32 << LOCAL_BITS) - 1;
            for (i, &v) in w[STATS_WORDS..].iter().enumerate() {
                let lin = (v & mask) as usize;
                if lin >= len {
                    return Err(Error::runtime(format!(
                        "GPU {}: survivor entry {v:#x} outside its tile of {len}",
                        ctx.describe()
                    )));
                }
                survivors.push(lin as u32);
                codes[lin / CODES_PER_WORD] |= (v >> CODE_SHIFT) << ((lin % CODES_PER_WORD) * 4);
                if let (Some(c), Some(d)) = (clearance.as_mut(), d.as_ref()) {
                    c[lin] = d[i];
                }
            }
        }
        stats.configs = len as u64;
        (stats.rounds, stats.saved) = (rounds, saves);
        stats.cull_s = cull_s;
        stats.longest_dispatch_s = longest;
        stats.query_s = t1.elapsed().as_secs_f64();
        if stats.overflow > 0 {
            // Unreachable for trees of median splits (depth bound in `sphere_tree`); if it
            // ever happens the tile's bits are incomplete, so the build must fail, not lie.
            return Err(Error::runtime(format!(
                "GPU {}: {} traversals of pair table configurations {start}..{} did not finish \
                 (their stack of {} entries overflowed); the result would be incomplete, so \
                 nothing is written. Use --backend cpu",
                ctx.describe(),
                stats.overflow,
                start + len,
                crate::engine::query::STACK
            )));
        }
        Ok(TileOut {
            codes,
            clearance,
            survivors,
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
