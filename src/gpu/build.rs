//! The `gpu` backend: the same pair decomposition as the `cpu` backend (`engine::pairs`),
//! each pair table computed by the `pair_query` kernel tile by tile, then folded and packed
//! on the CPU by `engine::finish` (shared with the `cpu` backend).

use std::time::Instant;

use crate::engine::cpu::Prepared;
use crate::engine::{self, BuildOptions, BuildOutput, PairTable};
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
    let (tables, stats) = pair_tables_stats(scene, opts, ctx, debug)?;
    let cap = opts.clearance.then_some(scene.clearance_cap as f32);
    let out = engine::finish(scene, tables, cap, t0, "gpu", Some(ctx.adapter_json()));
    Ok((out, stats))
}

/// Every checked pair's table, computed on the GPU.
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
    let t_setup = Instant::now();
    let prep = Prepared::with_leaf(scene, super::GPU_LEAF_SIZE);
    let pack = ScenePack::new(&prep);
    let cap = opts.clearance.then_some(scene.clearance_cap as f32);
    let mode = if cap.is_some() {
        Mode::MinDistance
    } else {
        Mode::Threshold
    };
    let plans: Vec<PairPlan> = engine::jobs_for(scene, opts)
        .iter()
        .map(|j| PairPlan::new(scene, &prep, &pack, j, cap))
        .collect();
    let t_plans = Instant::now();
    // Tile buffers no longer than the longest pair table needs: a small scene on a GPU would
    // otherwise hold buffers for 2²³ configurations.
    let longest = plans.iter().map(|p| p.len()).max().unwrap_or(0);
    let max_tile = pair_query::max_tile(ctx, mode).min(longest.next_multiple_of(64).max(64));
    let bufs = Buffers::new(ctx, &pack, max_tile, mode)?;
    if engine::trace() {
        eprintln!(
            "trace: gpu setup: trees and plans {:.3} s, tile buffers {:.3} s",
            (t_plans - t_setup).as_secs_f64(),
            t_plans.elapsed().as_secs_f64()
        );
    }
    let pb = crate::progress::bar(plans.iter().map(|p| p.len() as u64).sum(), "gpu tiles");
    if !opts.progress {
        pb.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    let mut tables = Vec::with_capacity(plans.len());
    let mut total = pair_query::Stats::default();
    for plan in &plans {
        let t1 = Instant::now();
        let mut kernel = PairKernel::new(ctx, &bufs, plan, mode)?;
        kernel.debug = debug;
        let n = plan.len();
        let mut table = PairTable {
            joints: plan.joints.clone(),
            codes: vec![0u8; n],
            clearance: cap.map(|c| vec![c; n]),
            pair: Some((plan.a, plan.b)),
        };
        let mut stats = pair_query::Stats::default();
        for (start, len) in pair_query::tiles(n, max_tile) {
            // The bar advances per round of the traversal stage (issue 20 item 2).
            let out = kernel.run_tile(start, len, &mut |k| pb.inc(k))?;
            stats.merge(&out.stats);
            scatter_tile(plan, start, len, &out, &mut table);
        }
        if engine::trace() {
            eprintln!(
                "trace: gpu pair {}-{} on {} configs: {:.3} s; cull {:.3} s, {} of {} B-blocks \
                 culled whole, {} survivors; traversal {:.3} s in {} rounds ({} traversals \
                 saved and resumed), {} steps (max {}, stack {}), active lanes {}; longest \
                 dispatch {:.1} ms",
                scene.bodies[plan.a].name,
                scene.bodies[plan.b].name,
                n,
                t1.elapsed().as_secs_f64(),
                stats.cull_s,
                stats.blocks_culled,
                stats.blocks,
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
        tables.push(table);
    }
    pb.finish_and_clear();
    ctx.check()?;
    Ok((tables, total))
}

/// Put a tile's results into the pair table (through the plan's scatter when A's joints do
/// not all come before B's).
pub fn scatter_tile(plan: &PairPlan, start: usize, len: usize, out: &TileOut, t: &mut PairTable) {
    if plan.scatter.is_none() {
        for (lin, c) in t.codes[start..start + len].iter_mut().enumerate() {
            *c = out.code(lin);
        }
        if let (Some(d), Some(s)) = (t.clearance.as_mut(), out.clearance.as_ref()) {
            d[start..start + len].copy_from_slice(&s[..len]);
        }
        return;
    }
    for lin in 0..len {
        let k = plan.table_index(start + lin);
        t.codes[k] = out.code(lin);
        if let (Some(d), Some(s)) = (t.clearance.as_mut(), out.clearance.as_ref()) {
            d[k] = s[lin];
        }
    }
}
