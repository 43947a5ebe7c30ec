//! Where a clearance build's time goes (issue 19 item 2): for every pair table of at least a
//! million configurations, every `EVERY`-th configuration is queried on its own (after its
//! table neighbour, so the witness hint is as in a build) and timed, bucketed by the distance
//! it returns.
//!
//!     cargo run --release --example clearance_profile -- meshes/double_turret/scene.toml [EVERY]
use confmap::engine::{
    self,
    cpu::{PairEval, Prepared},
    BuildOptions,
};
use confmap::scene::Scene;
use std::time::Instant;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let scene = Scene::load(std::path::Path::new(&args[1])).unwrap();
    let every: usize = args.get(2).map(|s| s.parse().unwrap()).unwrap_or(97);
    let cap = scene.clearance_cap as f32;
    let prep = Prepared::new(&scene);
    let opts = BuildOptions {
        clearance: true,
        ..Default::default()
    };
    for job in engine::jobs_for(&scene, &opts) {
        let g = job.grid(&scene);
        if g.len() < 1_000_000 {
            continue;
        }
        let ev = PairEval::new(&scene, &prep, &job, Some(cap));
        let edges = [
            0.0f32, 1.0, 3.0, job.thr, 10.0, 20.0, 40.0, 70.0, 100.0, 1e9,
        ];
        let mut cnt = vec![0u64; edges.len()];
        let mut tim = vec![0f64; edges.len()];
        let mut hint = confmap::engine::query::NO_HINT;
        let mut i = 0;
        while i < g.len() {
            let idx = g.unindex(i);
            // The hint from the table neighbour, as a build would have it.
            if i > 0 {
                let _ = ev.eval(&g.unindex(i - 1), &mut hint);
            }
            let t0 = Instant::now();
            let (_c, d) = ev.eval(&idx, &mut hint);
            let dt = t0.elapsed().as_secs_f64();
            let b = edges.iter().rposition(|&e| d >= e).unwrap();
            cnt[b] += 1;
            tim[b] += dt;
            i += every;
        }
        println!(
            "pair {}-{} ({} configs, every {every})",
            scene.bodies[job.a].name,
            scene.bodies[job.b].name,
            g.len()
        );
        let tot: f64 = tim.iter().sum();
        for b in 0..edges.len() - 1 {
            if cnt[b] == 0 {
                continue;
            }
            println!(
                "  d in [{:6.1},{:6.1}): {:8} configs, {:8.2} us each, {:5.1} % of time",
                edges[b],
                edges[b + 1],
                cnt[b],
                tim[b] / cnt[b] as f64 * 1e6,
                tim[b] / tot * 100.0
            );
        }
    }
}
