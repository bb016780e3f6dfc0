//! The SoptdEstimator's cost per fmi2DoStep, as the FMI layer drives it (set u and y, step,
//! read the model): a run is 6 000 samples (5 min at 0.05 s) of a PI loop on a SOPTD plant
//! with a set-point step every 60 s, so most steps fit the whole delay bank (the loop is
//! excited) and some are at rest (the gate closed).

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion};
use fmi2_slave::{CoSimulation, InstantiateContext};
use soptd_estimator_fmu::model::{vr, SoptdEstimator};

const STEPS: usize = 6000;

fn estimator() -> SoptdEstimator {
    let context = InstantiateContext {
        instance_name: "bench".into(),
        resources: None,
    };
    let mut e = SoptdEstimator::instantiate(&context).unwrap();
    e.exit_initialization(0.0).unwrap();
    e
}

/// One run: a second-order lag with a 1 s delay (a 20-sample FIFO) under a PI controller.
fn run(mut e: SoptdEstimator) -> f64 {
    let h = 0.05;
    let (mut x1, mut x2, mut integral, mut sum) = (0.0, 0.0, 0.0, 0.0);
    let mut fifo = std::collections::VecDeque::from(vec![0.0; 20]);
    for k in 0..STEPS {
        let t = k as f64 * h;
        let r = 1.0 + ((t / 60.0) as usize % 3) as f64 * 0.4;
        let y = x2;
        let err = r - y;
        let u = 0.8 * (err + integral / 3.0);
        integral += err * h;
        e.set_real(vr::U, u).unwrap();
        e.set_real(vr::Y, y).unwrap();
        e.do_step(t, h).unwrap();
        sum += e.get_real(vr::K).unwrap();
        fifo.push_back(u);
        let delayed = fifo.pop_front().unwrap();
        x1 += h / 3.0 * (2.0 * delayed - x1);
        x2 += h / 0.7 * (x1 - x2);
    }
    sum
}

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("SoptdEstimator, 6000 samples of a PI loop");
    group.sample_size(10);
    group.bench_function("default settings (64 delays)", |b| {
        b.iter_batched(estimator, |e| black_box(run(e)), BatchSize::SmallInput)
    });
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
