//! The `gpu` backend: the same pair decomposition as the `cpu` backend (`engine::pairs`),
//! each pair table settled block by block on the CPU (`engine::block::bound_survivors`) and
//! its survivors traversed by the `pair_query` kernel batch by batch, then folded and packed
//! on the CPU by `engine::finish` (shared with the `cpu` backend).

use std::time::Instant;

use crate::engine::cpu::Prepared;
use crate::engine::known::{self, CODE_KNOWN};
use crate::engine::{self, block, BuildOptions, BuildOutput, PairTable};
use crate::error::Result;
use crate::scene::Scene;

use super::context::GpuContext;
use super::pack::{PairPlan, ScenePack};
use super::pair_query::{self, Buffers, Mode, PairKernel, TileOut};

/// Build with the `gpu` backend on `ctx`.
pub fn build_gpu(scene: &Scene, opts: &BuildOptions, ctx: &GpuContext) -> Result<BuildOutput> {
    Ok(build_gpu_stats(scene, opts, ctx, crate::engine::trace())?.0)
}

/// [`build_gpu`], with the stages' figures ([`pair_tables_stats`]).
pub fn build_gpu_stats(
    scene: &Scene,
    opts: &BuildOptions,
    ctx: &GpuContext,
    debug: bool,
) -> Result<(BuildOutput, pair_query::Stats)> {
    let t0 = Instant::now();
    let (tables, stats) = pair_tables_with(scene, opts, ctx, debug, true)?;
    let cap = opts.clearance.then_some(scene.clearance_cap as f32);
    let adapter = Some(ctx.adapter_json());
    let out = engine::finish(scene, tables, cap, t0, "gpu", adapter, opts.progress);
    Ok((out, stats))
}

/// Every checked pair's own table (nothing skipped: see [`pair_tables_with`]), computed on
/// the GPU.
pub fn pair_tables(scene: &Scene, opts: &BuildOptions, ctx: &GpuContext) -> Result<Vec<PairTable>> {
    Ok(pair_tables_stats(scene, opts, ctx, crate::engine::trace())?.0)
}

/// [`pair_tables`], with the stages' figures summed over every pair and tile; `debug` counts
/// steps, blocks and lanes too (slower: atomics per invocation).
pub fn pair_tables_stats(
    scene: &Scene,
    opts: &BuildOptions,
    ctx: &GpuContext,
    debug: bool,
) -> Result<(Vec<PairTable>, pair_query::Stats)> {
    let (tables, stats) = pair_tables_with(scene, opts, ctx, debug, false)?;
    Ok((tables.tables, stats))
}

/// [`pair_tables_stats`]; `build` (what a build folds): configurations an earlier pair's table
/// says deep are not evaluated, code [`CODE_KNOWN`] (`engine::known`: the fold's bits and band
/// are the same, a pair's own table is not), and the tables are merged per joint set as they
/// are done ([`known::eval_tables_merged_on`]); else each pair's own table.
pub fn pair_tables_with(
    scene: &Scene,
    opts: &BuildOptions,
    ctx: &GpuContext,
    debug: bool,
    build: bool,
) -> Result<(known::Merged, pair_query::Stats)> {
    let t_setup = Instant::now();
    let prep = Prepared::with_leaf(scene, super::GPU_LEAF_SIZE);
    let pack = ScenePack::new(&prep);
    let cap = opts.clearance.then_some(scene.clearance_cap as f32);
    let mode = if cap.is_some() {
        Mode::MinDistance
    } else {
        Mode::Threshold
    };
    let jobs = engine::jobs_for(scene, opts);
    // Plans are built one pair at a time, below: the host holds one pair's poses and bounds'
    // points (a 3-axis arm at 1°: 1.3 GB for each link over the table), not every pair's.
    let lens: Vec<usize> = jobs
        .iter()
        .map(|j| {
            let (na, nb) = j.own_lens(scene);
            na.saturating_mul(nb)
        })
        .collect();
    let t_plans = Instant::now();
    // Batch buffers no longer than the longest pair table needs: a small scene on a GPU would
    // otherwise hold buffers for 2²³ survivors.
    let longest = lens.iter().copied().max().unwrap_or(0);
    let max_tile = pair_query::max_tile(ctx, mode).min(longest.next_multiple_of(64).max(64));
    let bufs = Buffers::new(ctx, &pack, max_tile, mode)?;
    if engine::trace() {
        eprintln!(
            "trace: gpu setup: trees {:.3} s, batch buffers {:.3} s",
            (t_plans - t_setup).as_secs_f64(),
            t_plans.elapsed().as_secs_f64()
        );
    }
    let pb = crate::progress::bar_if(
        opts.progress,
        lens.iter().map(|&n| n as u64).sum(),
        "gpu tiles",
    );
    let mut total = pair_query::Stats::default();
    // Occupancy: configurations an earlier pair settled deep are not sent; clearance: each
    // survivor's search is bounded by what the earlier tables store there (`engine::known`).
    let skip = build;
    let own = |j: &engine::pairs::PairJob| j.own_joints(scene);
    let rank = match skip {
        true => known::probe_rank(scene, &prep, &jobs),
        false => Vec::new(),
    };
    let eval_pair = |job: &engine::pairs::PairJob, known: Option<&known::Known>| {
        let t1 = Instant::now();
        let plan = &PairPlan::new(scene, &prep, &pack, job, cap);
        let mut kernel = PairKernel::new(ctx, &bufs, plan, mode)?;
        kernel.debug = debug;
        let n = plan.len();
        let mut table = PairTable {
            joints: plan.joints.clone(),
            codes: vec![0u8; n],
            clearance: cap.map(|c| vec![c; n]),
            pair: Some((plan.a, plan.b)),
        };
        // The block stage (issue 19 item 3): whole blocks settled by bounds, the survivors
        // left for the kernel, in pieces of first-axis values of at most a PIECE_OF_TILE-th
        // of a batch in configurations (or one value), the survivors sent whenever an eighth
        // of a batch is pending: the host holds a bounded list however large the table. The
        // bar advances as blocks settle, then per round.
        let geo = plan.block_geometry(scene, &prep, job);
        let free_at = block::free_level(plan.params.thr, cap);
        let far = |k: usize, level: f32| plan.far(k, level);
        let mut stats = pair_query::Stats {
            configs: n as u64,
            ..Default::default()
        };
        let (n0, row) = match geo.dims.first() {
            Some(&d) => (d, n / d.max(1)),
            None => (1, 1),
        };
        let rows = (max_tile / block::PIECE_OF_TILE / row.max(1)).max(1);
        let dims: Vec<usize> = plan
            .joints
            .iter()
            .map(|&j| scene.joints[j].axis.count)
            .collect();
        // Clearance: a configuration's level, the least clearance the earlier tables store
        // over it (`engine::known`; the cap where none), below which its distance is proven.
        let ceiling = known.filter(|_| cap.is_some());
        let level = |k: usize| -> f32 {
            let p = &plan.params;
            match ceiling {
                Some(kn) => {
                    pair_query::level_of(p, Some(kn.ceiling_at(plan.table_index(k), &dims)))
                }
                None => p.reach,
            }
        };
        let levels = |batch: &[u32]| -> Option<Vec<f32>> {
            ceiling?;
            Some(batch.iter().map(|&k| level(k as usize)).collect())
        };
        let mut pending: Vec<u32> = Vec::new();
        for r0 in (0..n0).step_by(rows) {
            let t = Instant::now();
            let (s, b) = block::bound_survivors(&geo, r0..r0 + rows, free_at, &level, &far, &pb);
            stats.blocks.merge(&b);
            stats.blocks_s += t.elapsed().as_secs_f64();
            match known.filter(|_| cap.is_none()) {
                Some(kn) => {
                    let mut idx = vec![0; dims.len()];
                    for k in s {
                        let at = plan.table_index(k as usize);
                        if kn.deep_at(at, &dims, &mut idx) {
                            table.codes[at] = CODE_KNOWN;
                            stats.blocks.exact_configs -= 1;
                            stats.blocks.known_configs += 1;
                        } else {
                            pending.push(k);
                        }
                    }
                }
                None => pending.extend(s),
            }
            if pending.len() >= max_tile / block::PIECE_OF_TILE || r0 + rows >= n0 {
                for batch in kernel.batches(&pending) {
                    let lv = levels(batch);
                    let out = kernel.run_survivors(batch, lv.as_deref(), &mut |k| pb.inc(k))?;
                    stats.merge(&out.stats);
                    scatter(plan, &out, &mut table);
                }
                pending.clear();
            }
        }
        if engine::trace() {
            eprintln!(
                "trace: gpu pair {}-{} on {} configs: {:.3} s; blocks {:.3} s: {} tested, {} \
                 free ({} configs), {} configs by bounds one by one, {} settled by earlier \
                 pairs, {} survivors; traversal \
                 {:.3} s in {} rounds ({} traversals saved and resumed), {} steps (max {}, \
                 stack {}), active lanes {}; longest dispatch {:.1} ms",
                scene.bodies[plan.a].name,
                scene.bodies[plan.b].name,
                n,
                t1.elapsed().as_secs_f64(),
                stats.blocks_s,
                stats.blocks.blocks_tested,
                stats.blocks.free_blocks,
                stats.blocks.free_configs,
                stats.blocks.exact_configs,
                stats.blocks.known_configs,
                stats.survivors,
                stats.query_s,
                stats.rounds,
                stats.saved,
                stats.steps,
                stats.max_steps,
                stats.stack_high_water,
                stats
                    .active_lanes()
                    .map_or("-".to_string(), |f| format!("{:.1} %", 100.0 * f)),
                1e3 * stats.longest_dispatch_s,
            );
        }
        total.merge(&stats);
        Ok((table, stats.blocks.known_configs))
    };
    let tables = match build {
        true => known::eval_tables_merged_on(scene, &jobs, &[], skip, &rank, own, eval_pair)?,
        false => known::Merged::of(known::eval_tables_on(
            scene,
            &jobs,
            &[],
            skip,
            &rank,
            own,
            eval_pair,
        )?),
    };
    pb.finish_and_clear();
    ctx.check()?;
    Ok((tables, total))
}

/// Put a batch's results into the pair table (through the plan's scatter when A's joints do
/// not all come before B's).
pub fn scatter(plan: &PairPlan, out: &TileOut, t: &mut PairTable) {
    for (i, &k) in out.survivors.iter().enumerate() {
        let at = plan.table_index(k as usize);
        t.codes[at] = out.codes[i];
        if let (Some(d), Some(s)) = (t.clearance.as_mut(), out.clearance.as_ref()) {
            d[at] = s[i];
        }
    }
}
