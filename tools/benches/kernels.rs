//! Per-step costs: one FOPID controller sample, one RBF evaluation, one plant step.

use controller_science::fo::Approximation;
use controller_science::fopid::{Fopid, FopidParams};
use controller_science::schedule::Network;
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use fopid_tools::pipeline::{self, RbfScheduler};
use plant_science::{Plant, ProcessSimulator, SoptdModel};
use std::path::Path;

fn rbf() -> RbfScheduler {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/rbf.json");
    pipeline::read_json(&path).expect("shipped data/rbf.json")
}

fn kernels(c: &mut Criterion) {
    let h = 0.05;
    let params = FopidParams {
        kp: 0.8,
        ki: 0.4,
        kd: 0.3,
        lambda: 0.97,
        mu: 0.6,
    };
    let mut fopid = Fopid::new(params, Approximation::default(), h).unwrap();
    let mut k = 0u64;
    c.bench_function("FOPID controller step (Oustaloup N=5)", |b| {
        b.iter(|| {
            k += 1;
            let e = if k % 200 < 100 { 0.5 } else { -0.5 };
            black_box(fopid.step(black_box(e)))
        })
    });
    let mut pid = Fopid::new(FopidParams::pid(0.8, 0.4, 0.3), Approximation::default(), h).unwrap();
    c.bench_function("PID controller step", |b| {
        b.iter(|| black_box(pid.step(black_box(0.1))))
    });

    let nets = rbf();
    let m = SoptdModel {
        k: 1.0,
        l: 0.7,
        tau1: 1.3,
        tau2: 0.9,
    };
    let x = pipeline::soptd_input(&m);
    let mut out = [0.0; 5];
    c.bench_function("RBF evaluation (FOPID network, 38 centres)", |b| {
        b.iter(|| {
            nets.fopid.evaluate(black_box(&x), &mut out);
            black_box(out[0])
        })
    });

    // The default scheduling: the map (94 centres) and the whole supervised decision (map,
    // domain, loop check), as the controller FMU runs them when its SOPTD inputs change.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data");
    let scheduler = pipeline::load_scheduler(&root.join("schedule.json"), &root.join("rbf.json")).unwrap();
    c.bench_function("map evaluation (FOPID map, 94 centres)", |b| {
        b.iter(|| black_box(scheduler.maps.fopid.evaluate(black_box(&m))))
    });
    let model = SoptdModel {
        k: 1.0032,
        l: 0.455,
        tau1: 1.3201,
        tau2: 1.3201,
    };
    c.bench_function("supervised schedule (map + domain + loop check), P1(3)", |b| {
        b.iter(|| black_box(scheduler.schedule(Network::Map, true, true, black_box(&model), h)))
    });

    let mut p1 = ProcessSimulator::new(&Plant::parse("P1:20").unwrap().process());
    let mut t = 0.0;
    c.bench_function("plant step P1 n=20", |b| {
        b.iter(|| {
            p1.advance(t, black_box(1.0), h);
            t += h;
            black_box(p1.output())
        })
    });
    let mut soptd = ProcessSimulator::new(
        &Plant::Soptd(SoptdModel {
            k: 1.0,
            l: 0.737,
            tau1: 1.2,
            tau2: 0.4,
        })
        .process(),
    );
    let mut t2 = 0.0;
    let mut n = 0u64;
    c.bench_function("plant step SOPTD with fractional delay", |b| {
        b.iter(|| {
            n += 1;
            let u = if n % 100 < 50 { 1.0 } else { 0.0 };
            soptd.advance(t2, black_box(u), h);
            t2 += h;
            black_box(soptd.output())
        })
    });
}

criterion_group!(benches, kernels);
criterion_main!(benches);
