//! The cost of scheduling on a measured w (the real-process issue's target: with w changing
//! every sample, the controller's average fmi2DoStep within 3x its cost at constant w).
//! The model as the FMI layer drives it (set y and w, read u, step), on the water-heater
//! example's controller, PID and FOPID; a run is 6 000 samples (5 min) of an initialized
//! instance (the decisions per grid node of w are made at the end of initialization, which
//! the bench times apart).

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion};
use fmi2_slave::{CoSimulation, InstantiateContext};
use fopid_controller_fmu::model::{vr, FopidController};

const STEPS: usize = 6000;

fn instance(fractional: bool) -> FopidController {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/water-heater");
    let context = InstantiateContext {
        instance_name: "bench".into(),
        resources: Some(
            dir.canonicalize()
                .expect("examples/water-heater (run fopid design or bless)"),
        ),
    };
    let mut c = FopidController::instantiate(&context).unwrap();
    c.set_integer(vr::SCHEDULING_SOURCE, 1).unwrap();
    c.set_integer(vr::CONTROLLER_TYPE, fractional as i32).unwrap();
    c.set_real(vr::W, 0.12).unwrap();
    c.set_real(vr::R, 40.0).unwrap();
    c
}

fn controller(fractional: bool) -> FopidController {
    let mut c = instance(fractional);
    c.exit_initialization(0.0).unwrap();
    c
}

/// One run: y a first-order response to u, w constant or sweeping the range and back
/// every 60 s with a wobble (a new value at every sample).
fn run(mut c: FopidController, moving: bool) -> f64 {
    let (mut y, mut sum) = (30.0, 0.0);
    for k in 0..STEPS {
        let t = k as f64 * 0.05;
        if moving {
            let phase = (t / 60.0 * std::f64::consts::TAU).sin();
            let w = 0.05 * 6.0f64.powf(0.5 + 0.5 * phase) * (1.0 + 0.01 * (t * 7.0).sin());
            c.set_real(vr::W, w).unwrap();
        }
        c.set_real(vr::Y, y).unwrap();
        let u = c.get_real(vr::U).unwrap();
        c.do_step(t, 0.05).unwrap();
        y += 0.05 / 20.0 * (15.0 + 2.4 * u - y);
        sum += u;
    }
    sum
}

fn measured(c: &mut Criterion) {
    let mut group = c.benchmark_group("controller, 6000 samples scheduled on w");
    group.sample_size(10);
    for (name, fractional) in [("PID", false), ("FOPID", true)] {
        group.bench_function(format!("{name}, w constant"), |b| {
            b.iter_batched(
                || controller(fractional),
                |c| black_box(run(c, false)),
                BatchSize::LargeInput,
            )
        });
        group.bench_function(format!("{name}, w moving every sample"), |b| {
            b.iter_batched(
                || controller(fractional),
                |c| black_box(run(c, true)),
                BatchSize::LargeInput,
            )
        });
        group.bench_function(format!("{name}, end of initialization (every node decided)"), |b| {
            b.iter_batched(
                || instance(fractional),
                |mut c| {
                    c.exit_initialization(0.0).unwrap();
                    black_box(c)
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, measured);
criterion_main!(benches);
