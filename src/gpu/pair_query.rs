//! Host side of a pair table's traversal stage (issues 10, 19, 20): the block stage
//! (`engine::block::bound_survivors`, on the CPU) settles whole blocks of configurations by
//! bounds and leaves a sorted survivor list; `shaders/pair_query.wgsl` (CPU twin
//! `twin_pair_query`) traverses the survivors with persistent lanes that take them from a
//! queue in rounds, so no lane idles on a short traversal, and no round runs more than its
//! step budget per lane: a traversal still in flight is saved and resumed by the next round
//! (issue 20), so none is ever cut short, restarted or refused for its length. The list goes
//! to the GPU in batches no binding exceeds (`max_storage_buffer_binding_size`); only the
//! survivors' results come back.

use crate::error::{Error, Result};

use super::context::GpuContext;
use super::pack::{PairPlan, ScenePack};
use super::structs::{PairParams, CODE_SHIFT, LOCAL_BITS, SLOT_WORDS, STATS_WORDS, WORKGROUP};
use crate::engine::block::BlockStats;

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

/// One batch's results, per survivor in the order given: its code and, in `MinDistance`
/// mode, its f32 clearance (the configurations the block stage settled have code 0 and
/// clearance `cap`).
#[derive(Clone, Debug, PartialEq)]
pub struct TileOut {
    /// The batch's survivors, relative to its `start`.
    pub survivors: Vec<u32>,
    pub codes: Vec<u8>,
    pub clearance: Option<Vec<f32>>,
    pub stats: Stats,
}

/// What a pair table's stages did: the block stage's figures, and the stats words at the head
/// of `work` (`common.wgsl`) with how long each stage took on the host's clock.
/// `survivors` and `overflow` are always counted; the steps, lanes and high-water marks only
/// when the kernel runs with `debug` set ([`PairKernel::debug`]), else zero.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Configurations of the pair tables.
    pub configs: u64,
    /// The block stage: blocks tested and settled, configurations left to the bounds one by
    /// one (`exact_configs`).
    pub blocks: BlockStats,
    /// Configurations the block stage left for the traversal stage.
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
    /// Per 8-lane group, 8 × its longest traversal, summed: `steps / lane_steps` is the
    /// fraction of lanes busy in the traversal stage.
    pub lane_steps: u64,
    /// Rounds (dispatches) of persistent lanes, and traversal states saved at a round's step
    /// budget and resumed by the next round.
    pub rounds: u64,
    pub saved: u64,
    /// Seconds in the block stage (CPU) and in stage `pair_query` (host clock, upload and
    /// read-back included).
    pub blocks_s: f64,
    pub query_s: f64,
    /// The longest dispatch, submit to read-back of the stats words (issue 20 item 2: the
    /// bound each dispatch's work is chosen to keep); for a batch of rounds submitted
    /// together, the batch's time over its rounds.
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
        self.blocks.merge(&o.blocks);
        self.lane_steps += o.lane_steps;
        self.rounds += o.rounds;
        self.saved += o.saved;
        self.blocks_s += o.blocks_s;
        self.query_s += o.query_s;
        self.longest_dispatch_s = self.longest_dispatch_s.max(o.longest_dispatch_s);
    }

    /// Fraction of lanes busy in the traversal stage (debug runs; `None` without data).
    pub fn active_lanes(&self) -> Option<f64> {
        (self.lane_steps > 0).then(|| self.steps as f64 / self.lane_steps as f64)
    }
}

/// Batches of a sorted survivor list (kernel indices `k = ia·nb + ib`): each at most `max`
/// survivors, all within `2^LOCAL_BITS` of the batch's first (list entries hold `k − first` in
/// their low bits), and with a pose window ([`window`]) of at most `poses` poses, so no chain's
/// pose list is ever bound whole (a 3-axis arm at 1°: 11 M poses, 728 MB, where a binding
/// holds 128 MiB).
pub fn batches(survivors: &[u32], max: usize, nb: usize, poses: usize) -> Vec<&[u32]> {
    let nb = nb.max(1) as u64;
    let (max, poses) = (max.max(1), poses.max(2) as u64);
    let mut out = Vec::new();
    let mut rest = survivors;
    while let Some(&first) = rest.first() {
        let (ia0, ib_first) = (first as u64 / nb, first as u64 % nb);
        let (mut lo, mut hi) = (ib_first, ib_first);
        let mut len = 1;
        for &k in &rest[1..rest.len().min(max)] {
            let (ia, ib) = (k as u64 / nb, k as u64 % nb);
            let (l, h) = (lo.min(ib), hi.max(ib));
            if (k - first) as u64 >= 1 << LOCAL_BITS || (ia - ia0 + 1) + (h - l + 1) > poses {
                break;
            }
            (lo, hi, len) = (l, h, len + 1);
        }
        let (b, r) = rest.split_at(len);
        out.push(b);
        rest = r;
    }
    out
}

/// The pose window of a sorted batch: `(ia0, wa, ib0, wb)`, chain A's configurations
/// `ia0..ia0 + wa` and chain B's `ib0..ib0 + wb` that its survivors use.
pub fn window(batch: &[u32], nb: usize) -> (usize, usize, usize, usize) {
    let nb = nb.max(1);
    let (Some(&first), Some(&last)) = (batch.first(), batch.last()) else {
        return (0, 0, 0, 0);
    };
    let (lo, hi) = batch.iter().fold((usize::MAX, 0), |(l, h), &k| {
        let ib = k as usize % nb;
        (l.min(ib), h.max(ib))
    });
    let ia0 = first as usize / nb;
    (ia0, last as usize / nb - ia0 + 1, lo, hi - lo + 1)
}

/// The bound a min-distance search starts from for a survivor whose clearance an earlier
/// table bounds by `level` (none: the cap): `min(max(level, thr + 2·band), query_cap)`, so the
/// codes stay exact (`thr + 2·band` decides them) and nothing past the cap is proven.
pub fn level_of(p: &PairParams, level: Option<f32>) -> f32 {
    let floor = p.thr + 2.0 * crate::engine::query::BAND_MM;
    level.map_or(p.query_cap, |l| l.max(floor).min(p.query_cap))
}

/// The most survivors in one batch the context allows (the same in both modes).
pub fn max_tile(ctx: &GpuContext, _mode: Mode) -> usize {
    // `work` holds the stats and the survivor list; `clearance` an f32 per survivor.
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
    /// Survivors per batch at most.
    pub max_batch: usize,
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
    /// Upload the packed trees; size the batch buffers for batches of `max_tile` survivors.
    pub fn new(ctx: &GpuContext, pack: &ScenePack, max_tile: usize, mode: Mode) -> Result<Buffers> {
        use wgpu::BufferUsages as U;
        let work_bytes = ((STATS_WORDS + max_tile) * 4) as u64;
        // No more lanes than a batch has survivors (and their save slots).
        let lanes = max_lanes(ctx).min(max_tile.next_multiple_of(WORKGROUP as usize));
        let clr_bytes = if mode == Mode::MinDistance {
            max_tile as u64 * 4
        } else {
            16
        };
        // The trees are bound whole (every pair's kernel reads them at the pack's offsets):
        // past one binding wgpu would refuse the bind group with a validation error.
        let (node_bytes, point_bytes) = (
            std::mem::size_of_val(&pack.nodes[..]) as u64,
            std::mem::size_of_val(&pack.points[..]) as u64,
        );
        if node_bytes.max(point_bytes) > ctx.max_binding {
            return Err(Error::runtime(format!(
                "GPU {}: the scene's sphere trees ({} sample points: {} of points, {} of nodes) \
                 exceed one storage binding ({}), and the kernels bind them whole; use a larger \
                 `point_spacing` or --backend cpu",
                ctx.describe(),
                pack.points.len(),
                crate::resources::human(point_bytes),
                crate::resources::human(node_bytes),
                crate::resources::human(ctx.max_binding)
            )));
        }
        Ok(Buffers {
            max_batch: max_tile,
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
            clearance: ctx.buffer(
                "clearance",
                clr_bytes,
                U::STORAGE | U::COPY_SRC | U::COPY_DST,
            )?,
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

/// One pair's kernel: its poses uploaded and the traversal stage's bind group made.
pub struct PairKernel<'a> {
    ctx: &'a GpuContext,
    bufs: &'a Buffers,
    plan: &'a PairPlan,
    mode: Mode,
    query_group: wgpu::BindGroup,
    query_pipeline: wgpu::ComputePipeline,
    /// The batch's pose window (`batches`), `pose_cap` poses at most, and the window it
    /// holds now (not uploaded again for the next batch when that uses the same).
    poses: wgpu::Buffer,
    pose_cap: usize,
    held: std::cell::Cell<Option<(usize, usize, usize, usize)>>,
    /// Count steps, lanes and stack high-water marks (slower: atomics per invocation).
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
        // Room for the largest window a batch may have: every pose, or as many as a binding
        // holds (`batches` cuts the batches to fit).
        let pose_cap = ctx.pose_window.max(2).min(plan.na + plan.nb);
        let poses = ctx.buffer(
            "poses",
            (pose_cap * std::mem::size_of::<super::structs::GpuPose>()) as u64,
            wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        )?;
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
        Ok(PairKernel {
            ctx,
            bufs,
            plan,
            mode,
            query_group,
            query_pipeline: pipeline.clone(),
            poses,
            pose_cap,
            held: std::cell::Cell::new(None),
            debug: crate::engine::trace(),
        })
    }

    /// [`batches`] of a sorted survivor list that this kernel's buffers hold.
    pub fn batches<'l>(&self, list: &'l [u32]) -> Vec<&'l [u32]> {
        batches(list, self.bufs.max_batch, self.plan.nb, self.pose_cap)
    }

    /// Upload the pose window of `list` (unless held already); returns the params' window
    /// fields `(pose_a, pose_b_inv, ia0, ib0)`.
    fn upload_window(&self, list: &[u32]) -> Result<(u32, u32, u32, u32)> {
        let plan = self.plan;
        let w @ (ia0, wa, ib0, wb) = window(list, plan.nb);
        if wa + wb > self.pose_cap {
            return Err(Error::runtime(format!(
                "GPU {}: a batch's pose window of {} poses does not fit the buffer made for {}",
                self.ctx.describe(),
                wa + wb,
                self.pose_cap
            )));
        }
        if self.held.get() != Some(w) {
            let q = &self.ctx.queue;
            let size = std::mem::size_of::<super::structs::GpuPose>();
            let a = &plan.poses[ia0..ia0 + wa];
            let b = &plan.poses[plan.na + ib0..plan.na + ib0 + wb];
            q.write_buffer(&self.poses, 0, bytemuck::cast_slice(a));
            q.write_buffer(&self.poses, (wa * size) as u64, bytemuck::cast_slice(b));
            self.held.set(Some(w));
        }
        Ok((0, wa as u32, ia0 as u32, ib0 as u32))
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

    /// Traverse the survivors `list` of the pair table (kernel indices `ia·nb + ib`, ascending:
    /// one of [`batches`], at most the batch size [`Buffers::new`] was made for). `progress`
    /// is told, after each batch of rounds, how many more of them are finished (the increments
    /// sum to `list.len()`).
    ///
    /// `levels` (min-distance mode; one per survivor): the clearance an earlier pair's table
    /// already bounds each by (`engine::known`), so its search need only prove its distance up
    /// to [`level_of`] it instead of up to the cap, as the `cpu` backend's
    /// `PairEval::eval_below`: below the level the same value, at or above it some value in
    /// `level ..= cap`, which the fold's minimum makes no difference to.
    pub fn run_survivors(
        &self,
        list: &[u32],
        levels: Option<&[f32]>,
        progress: &mut dyn FnMut(u64),
    ) -> Result<TileOut> {
        let ctx = self.ctx;
        let n = list.len();
        if levels.is_some_and(|l| l.len() != n) {
            return Err(Error::runtime(format!(
                "GPU {}: {} levels for a batch of {n} survivors",
                ctx.describe(),
                levels.map_or(0, |l| l.len())
            )));
        }
        let mut codes = vec![0u8; n];
        let cap = self.plan.params.cap;
        let mut clearance = (self.mode == Mode::MinDistance).then(|| vec![cap; n]);
        let start = list.first().copied().unwrap_or(0);
        // Entries hold `k − start` in their low bits.
        let local: Vec<u32> = list.iter().map(|&k| k.wrapping_sub(start)).collect();
        let start = start as usize;
        if n > self.bufs.max_batch || local.iter().any(|&v| v as u64 >= 1 << LOCAL_BITS) {
            return Err(Error::runtime(format!(
                "GPU {}: a batch of {n} survivors does not fit the buffers made for {}",
                ctx.describe(),
                self.bufs.max_batch
            )));
        }
        let (pose_a, pose_b_inv, ia0, ib0) = self.upload_window(list)?;
        let mut stats = Stats::default();
        let mut longest = 0f64;
        let (mut rounds, mut saves) = (0u64, 0u64);
        // Stage `pair_query`: persistent lanes over the survivors.
        let t1 = std::time::Instant::now();
        let mut told = 0u64;
        if n > 0 {
            let mut head = [0u32; STATS_WORDS];
            head[0] = n as u32;
            self.set_stats(0, &head);
            ctx.queue.write_buffer(
                &self.bufs.work,
                (STATS_WORDS * 4) as u64,
                bytemuck::cast_slice(&local),
            );
            if self.mode == Mode::MinDistance {
                // Each search's starting bound, read by the kernel before it writes the result.
                let p = &self.plan.params;
                let start: Vec<f32> = (0..n).map(|i| level_of(p, levels.map(|l| l[i]))).collect();
                ctx.queue
                    .write_buffer(&self.bufs.clearance, 0, bytemuck::cast_slice(&start));
            }
            // Persistent lanes in rounds of at most `budget` steps per lane: each round's lanes
            // first resume the traversals they saved in the previous round, then take
            // survivors from the queue, whose counter runs on over the rounds. The same lanes
            // run every round of the batch, so each finds its own save slot, and the rounds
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
                    pose_a,
                    pose_b_inv,
                    ia0,
                    ib0,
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
                        *list.last().unwrap_or(&0) as usize + 1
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
                let settled = next.saturating_sub(in_flight as usize) as u64;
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
                // The kernel adds the code in the top bits of the entry, in place.
                if v & mask != local[i] {
                    return Err(Error::runtime(format!(
                        "GPU {}: survivor entry {i} came back as {v:#x}, not {:#x}",
                        ctx.describe(),
                        local[i]
                    )));
                }
                codes[i] = (v >> CODE_SHIFT) as u8;
                if let (Some(c), Some(d)) = (clearance.as_mut(), d.as_ref()) {
                    c[i] = d[i];
                }
            }
            progress((n as u64).saturating_sub(told));
        }
        (stats.rounds, stats.saved) = (rounds, saves);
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
                *list.last().unwrap_or(&0) as usize + 1,
                crate::engine::query::STACK
            )));
        }
        Ok(TileOut {
            survivors: list.to_vec(),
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
    fn batches_cover_and_fit() {
        let far = 1u32 << LOCAL_BITS;
        for (list, max, nb, poses) in [
            (vec![], 4usize, 1usize, 8usize),
            (vec![0u32, 1, 2, 3, 4], 2, 1, 100),
            (vec![5, far + 4, far + 5, 3 * far], 100, 7, 1 << 30),
            (vec![7], 1, 3, 2),
            // Windows: nb = 10, at most 4 poses.
            (vec![0, 1, 2, 13, 14, 25, 99], 100, 10, 4),
            (vec![3, 12, 21, 30], 100, 10, 2),
        ] {
            let mut seen = Vec::new();
            for b in batches(&list, max, nb, poses) {
                assert!(!b.is_empty() && b.len() <= max);
                assert!(b.iter().all(|&k| ((k - b[0]) as u64) < 1 << LOCAL_BITS));
                let (ia0, wa, ib0, wb) = window(b, nb);
                assert!(wa + wb <= poses.max(2), "{b:?}: window {wa} + {wb}");
                for &k in b {
                    let (ia, ib) = (k as usize / nb, k as usize % nb);
                    assert!((ia0..ia0 + wa).contains(&ia) && (ib0..ib0 + wb).contains(&ib));
                }
                seen.extend_from_slice(b);
            }
            assert_eq!(seen, list);
        }
        // Greedy: [0, 1, 2] (window 1 + 3), [13, 14] (1 + 2), then [25] and [99] apart
        // (with 25, 99's window would be 8 + 2).
        let lens: Vec<usize> = batches(&[0, 1, 2, 13, 14, 25, 99], 100, 10, 4)
            .iter()
            .map(|b| b.len())
            .collect();
        assert_eq!(lens, [3, 2, 1, 1]);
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
