//! The offline pipeline as a user runs it: `reduce` + `tune` + `train` on all 38 plants,
//! timed once (criterion would repeat a 15 s job dozens of times), and the GA's J against
//! a search ten times longer on a few plants. Prints its figures; asserts nothing.

use fopid_tools::pipeline;
use plant_science::{Plant, ReductionOptions};
use std::time::Instant;

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return; // `cargo bench -- --list` and `cargo test --benches` probe the harness
    }
    let threads = rayon::current_num_threads();
    let start = Instant::now();
    let reduced = pipeline::reduce_all(&Plant::paper_bench(), &ReductionOptions::default(), true);
    let t_reduce = start.elapsed().as_secs_f64();
    let settings = controller_science::tuning::TuningSettings::default();
    let tuned = pipeline::tune_all(&reduced, &settings, 1, true).expect("tune");
    let t_tune = start.elapsed().as_secs_f64() - t_reduce;
    let _rbf = pipeline::train(&tuned).expect("train");
    let total = start.elapsed().as_secs_f64();
    println!("pipeline on {threads} threads: reduce {t_reduce:.2} s, tune {t_tune:.2} s, train {:.3} s, total {total:.2} s (target <= 30 s)", total - t_reduce - t_tune);

    // GA (+ polish) against a search with 10x the generations, stall window and polish
    // budget from another seed, and the GA alone (a paper-only run, no polish) against it.
    let mut long = settings.clone();
    long.ga.generations *= 10;
    long.ga.stall_generations *= 10;
    long.polish_evaluations *= 10;
    let mut paper = settings.clone();
    paper.polish = false;
    println!("GA quality: J / J_10x - 1 (target < 1e-3)");
    for (i, r) in reduced
        .iter()
        .enumerate()
        .filter(|(i, _)| [0usize, 7, 12, 22, 26, 35].contains(i))
    {
        let short = &tuned.plants[i];
        let l = pipeline::tune_one(r, None, &long, pipeline::plant_seed(777, i));
        let g = pipeline::tune_one(r, None, &paper, pipeline::plant_seed(1, i));
        println!(
            "  P{}:{:<6} GA+polish: PID {:+.2e} FOPID {:+.2e} | GA alone: PID {:+.2e} FOPID {:+.2e} | J_PID {:.4} J_FOPID {:.4}",
            r.family,
            r.parameter,
            short.pid.cost.j / l.pid.cost.j - 1.0,
            short.fopid.cost.j / l.fopid.cost.j - 1.0,
            g.pid.cost.j / l.pid.cost.j - 1.0,
            g.fopid.cost.j / l.fopid.cost.j - 1.0,
            short.pid.cost.j,
            short.fopid.cost.j
        );
    }
}
