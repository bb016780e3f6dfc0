//! The FMUs through the C ABI, as the master drives them (needs `fopid package` and, for the
//! fmpy comparison, the .venv of tools/setup.sh):
//! - one controller fmi2DoStep (target <= 150 ns) and one plant fmi2DoStep for P1, n = 20
//!   (target <= 500 ns), each over 10^6 steps at h = 0.01 s;
//! - the closed loop of the two FMUs at h = 0.01 s in the Rust master (target >= 10^6
//!   communication steps per second on one core) and, in the same run, the same system in the
//!   Python master on fmpy's FMU2Slave (tests/python/master_loop.py; target: Rust >= 100x).
//!
//! Prints its figures; asserts nothing.

use fopid_tools::simulate::loader::{self, Fmu, Instance};
use fopid_tools::simulate::run::{run, RunOptions};
use fopid_tools::simulate::system::System;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

const H: f64 = 0.01;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

fn quiet() -> loader::LogSink {
    Arc::new(|_: &loader::LogRecord| {})
}

fn ready(fmu: &Arc<Fmu>, name: &str, reals: &[(&str, f64)], ints: &[(&str, i32)]) -> Instance {
    let mut inst = fmu.instantiate(name, false, quiet()).expect("instantiate");
    inst.setup_experiment(0.0, None);
    let vr = |n: &str| fmu.info.variables[fmu.info.index(n).expect(n)].vr;
    for (n, v) in reals {
        assert!(inst.set_real(&[vr(n)], &[*v]).is_ok());
    }
    for (n, v) in ints {
        assert!(inst.set_integer(&[vr(n)], &[*v]).is_ok());
    }
    assert!(inst.enter_initialization_mode().is_ok());
    assert!(inst.exit_initialization_mode().is_ok());
    inst
}

fn per_step(inst: &mut Instance, steps: usize) -> f64 {
    let start = Instant::now();
    for k in 0..steps {
        let status = inst.do_step(k as f64 * H, H);
        debug_assert!(status.is_ok());
        std::hint::black_box(status);
    }
    start.elapsed().as_secs_f64() / steps as f64 * 1e9
}

fn system_file(dir: &Path, stop: f64) -> PathBuf {
    let text = format!(
        r#"record = ["controller.r", "plant.y", "controller.u"]
[experiment]
stop = {stop:?}
step = {H:?}
[[fmu]]
name = "plant"
path = "{plant}"
start = {{ family = 2, plantParameter = 0.35 }}
[[fmu]]
name = "controller"
path = "{ctrl}"
start = {{ r = 1.0, controllerType = 1, sampleStep = {H:?} }}
{wiring}"#,
        plant = root().join("dist/TestBenchPlant.fmu").display(),
        ctrl = root().join("dist/FopidController.fmu").display(),
        wiring = fopid_tools::package::LOOP_CONNECTIONS,
    );
    let path = dir.join(format!("bench-loop-{stop}.toml"));
    std::fs::write(&path, text).unwrap();
    path
}

fn main() {
    if std::env::args().any(|a| a == "--list") {
        return;
    }
    let dist = root().join("dist");
    if !dist.join("FopidController.fmu").is_file() {
        eprintln!("dist/*.fmu missing: run `target/release/fopid package` first");
        return;
    }
    let controller = Fmu::load(&dist.join("FopidController.fmu")).expect("controller FMU");
    let plant = Fmu::load(&dist.join("TestBenchPlant.fmu")).expect("plant FMU");
    let steps = 1_000_000;

    let mut c = ready(
        &controller,
        "controller",
        &[
            ("r", 1.0),
            ("y", 0.3),
            ("K", 1.0),
            ("L", 0.4),
            ("tau1", 1.2),
            ("tau2", 0.3),
            ("sampleStep", H),
        ],
        &[("controllerType", 1)],
    );
    per_step(&mut c, 10_000);
    let ns_controller = per_step(&mut c, steps);
    println!("controller fmi2DoStep (FOPID, Oustaloup N = 5, h = {H}): {ns_controller:.1} ns (target <= 150 ns)");
    let u_vr = [controller.info.variables[controller.info.index("u").unwrap()].vr];
    let y_vr = [controller.info.variables[controller.info.index("y").unwrap()].vr];
    let mut u = [0.0];
    let start = Instant::now();
    for _ in 0..steps {
        std::hint::black_box(c.get_real(&u_vr, &mut u));
    }
    let ns_get = start.elapsed().as_secs_f64() / steps as f64 * 1e9;
    let start = Instant::now();
    for k in 0..steps {
        std::hint::black_box(c.set_real(&y_vr, &[k as f64 * 1e-7]));
    }
    let ns_set = start.elapsed().as_secs_f64() / steps as f64 * 1e9;
    println!("controller fmi2GetReal(u): {ns_get:.1} ns, fmi2SetReal(y): {ns_set:.1} ns");
    let mut p = ready(
        &plant,
        "plant",
        &[("u", 1.0), ("plantParameter", 20.0)],
        &[("family", 1)],
    );
    per_step(&mut p, 10_000);
    let ns_plant = per_step(&mut p, steps);
    println!("plant fmi2DoStep (P1, n = 20, h = {H}): {ns_plant:.1} ns (target <= 500 ns)");
    drop((c, p));

    let dir = std::env::temp_dir();
    let long = System::load(&system_file(&dir, steps as f64 * H), &[]).expect("system");
    let options = || RunOptions {
        overrides: vec![],
        events: vec![],
        sink: quiet(),
        progress: None,
    };
    run(&long, options()).expect("warm-up"); // page in the libraries and the allocator
    let start = Instant::now();
    let traj = run(&long, options()).expect("run");
    let rust_rate = steps as f64 / start.elapsed().as_secs_f64();
    assert!(traj.stopped.is_none());
    println!(
        "closed loop, Rust master, h = {H}: {:.2} M communication steps/s on one thread (target >= 1 M/s)",
        rust_rate / 1e6
    );

    let python = root().join(".venv/bin/python");
    if !python.is_file() {
        println!("fmpy comparison skipped: no .venv (run tools/setup.sh)");
        return;
    }
    let py_steps = 20_000;
    let short = system_file(&dir, py_steps as f64 * H);
    let out = std::process::Command::new(&python)
        .arg("-c")
        .arg(
            "import sys, time; sys.path.insert(0, sys.argv[1]); import master_loop; \
             t = time.perf_counter(); names, rows = master_loop.run(sys.argv[2]); \
             print(len(rows) - 1, time.perf_counter() - t)",
        )
        .arg(root().join("tests/python"))
        .arg(&short)
        .output()
        .expect("python");
    if !out.status.success() {
        println!("fmpy comparison failed: {}", String::from_utf8_lossy(&out.stderr));
        return;
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let mut it = text.split_whitespace();
    let n: f64 = it.next().unwrap().parse().unwrap();
    let secs: f64 = it.next().unwrap().parse().unwrap();
    let py_rate = n / secs;
    println!(
        "closed loop, Python master on fmpy FMU2Slave, same system: {:.0} steps/s; Rust / fmpy = {:.0}x (target >= 100x)",
        py_rate,
        rust_rate / py_rate
    );
}
