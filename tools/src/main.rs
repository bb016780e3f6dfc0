//! `fopid`: the offline pipeline of Das et al. (2011) and the tools around the FMUs.

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use fmu_controller::fopid::FopidParams;
use fmu_controller::tuning::{closed_loop, TuningSettings};
use fmu_plant::{Plant, ReductionOptions};
use fopid_tools::pipeline::{self, RbfScheduler, ReducedPlant, TunedFile};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "fopid",
    version,
    about = "Gain and order scheduling of optimal FOPID controllers with an RBF network (Das et al., 2011)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Reduce the 38 test-bench plants to SOPTD models by the Nyquist fit of eq. 1.
    Reduce(ReduceArgs),
    /// Tune a PID and a FOPID on each reduced plant by the GA on eq. 8.
    Tune(TuneArgs),
    /// Train the PID and FOPID RBF networks on the tuned set.
    Train(TrainArgs),
    /// Write SVG figures like the paper's Figs. 3-10 and full-vs-reduced step responses.
    Figures(FiguresArgs),
    /// Evaluate one controller on one plant: J on the reduced model and on the full process.
    Evaluate(EvaluateArgs),
    /// Build the FMUs: dist/FopidController.fmu and dist/TestBenchPlant.fmu.
    Package(PackageArgs),
    /// Run one controller on an error signal (CSV: time,e) and print u as CSV.
    Respond(RespondArgs),
    /// Co-simulate FMI 2.0 co-simulation FMUs from a system file (TOML); with the paper's
    /// scenario, compare the RBF-scheduled PID and FOPID under random switching (Figs. 11-12).
    #[command(long_about = SIMULATE_HELP)]
    Simulate(SimulateArgs),
    /// Print the Markdown table of the reduced models and tuned controllers (as in the README).
    Table(TableArgs),
}

#[derive(Args)]
struct TableArgs {
    #[arg(long, default_value = "data/reduced.json")]
    reduced: PathBuf,
    #[arg(long, default_value = "data/tuned.json")]
    tuned: PathBuf,
}

const SIMULATE_HELP: &str = "\
Co-simulate FMI 2.0 co-simulation FMUs described by a system file (TOML): FMUs with instance
names and start values, connections output -> input, the communication step, start and stop
time, the variables to record, and input signals (an fmpy-style CSV, or the paper's random
set-point and plant-switching scenario). See scenarios/paper.toml for a commented example.

The step is fixed, t_k = t0 + k*h. Connections are exchanged in the order the model
descriptions' ModelStructure dependencies require, so a direct feedthrough (the controller's
u from y) gets this step's value; an algebraic loop is refused. A Discard or Error from an FMU
stops the run, names the instance, the time and the status, and keeps the results so far.

Writes, in --out: <system>.csv (or <system>-pid.csv and <system>-fopid.csv with --compare),
fmpy's result layout; <system>.svg, the plots; <system>-metrics.json, the metrics for the
whole run and each segment between switches, the PID/FOPID comparison and, with --runs, its
distribution over the seeds.

Exit status: 0 on success, 1 when an FMU stopped a run, 2 on bad input (the message says what
to fix).";

#[derive(Args)]
struct SimulateArgs {
    /// The system file (TOML), e.g. scenarios/paper.toml.
    system: PathBuf,
    /// Run the same realization with each controller, e.g. pid,fopid (needs a [compare] table).
    #[arg(long, value_delimiter = ',')]
    compare: Vec<String>,
    /// Number of random realizations (seeds seed, seed+1, ...), run in parallel.
    #[arg(long, default_value_t = 1)]
    runs: usize,
    /// Seed of the scenario (overrides [scenario] seed).
    #[arg(long)]
    seed: Option<u64>,
    /// Directory for the CSV, SVG and metrics JSON.
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// No progress bar and no FMU log messages.
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Args)]
struct RespondArgs {
    /// Kp,Ki,Kd (PID) or Kp,Ki,Kd,lambda,mu (FOPID).
    #[arg(long)]
    controller: String,
    /// CSV with a header and columns time,e; e is held from each time to the next.
    #[arg(long)]
    input: PathBuf,
    /// The controller's sample step (s); the input's times must be multiples of it.
    #[arg(long, default_value_t = 0.05)]
    step: f64,
}

#[derive(Args)]
struct PackageArgs {
    /// Directory for the .fmu files.
    #[arg(long, default_value = "dist")]
    out: PathBuf,
    /// Directory with rbf.json and reduced.json (the FMUs' resources).
    #[arg(long, default_value = "data")]
    data: PathBuf,
}

#[derive(Args)]
struct ReduceArgs {
    /// Where to write the reduced models.
    #[arg(long, default_value = "data/reduced.json")]
    out: PathBuf,
    /// Pin K to the process's DC gain instead of fitting it.
    #[arg(long)]
    pin_gain: bool,
    /// Seed of the global search.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Args)]
struct TuneArgs {
    /// The reduced plants to tune (ignored with --plant).
    #[arg(long, default_value = "data/reduced.json")]
    reduced: PathBuf,
    /// Where to write the tuned set (ignored with --plant).
    #[arg(long, default_value = "data/tuned.json")]
    out: PathBuf,
    /// Tune one plant, any parameter in range, reduced on the fly: FAMILY:PARAMETER, e.g. P2:0.35.
    #[arg(long)]
    plant: Option<String>,
    /// Seed of the GA.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Controller sample step h (s), the FMU's communication step.
    #[arg(long)]
    step: Option<f64>,
    /// GA generations (upper bound; the stall rule may stop earlier).
    #[arg(long)]
    generations: Option<usize>,
    /// Skip the Nelder-Mead polish after the GA (a paper-only run).
    #[arg(long)]
    no_polish: bool,
    /// Print JSON (with --plant).
    #[arg(long)]
    json: bool,
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Args)]
struct TrainArgs {
    #[arg(long, default_value = "data/tuned.json")]
    tuned: PathBuf,
    #[arg(long, default_value = "data/rbf.json")]
    out: PathBuf,
}

#[derive(Args)]
struct FiguresArgs {
    #[arg(long, default_value = "data/reduced.json")]
    reduced: PathBuf,
    #[arg(long, default_value = "data/tuned.json")]
    tuned: PathBuf,
    #[arg(long, default_value = "data/rbf.json")]
    rbf: PathBuf,
    /// Directory for the SVG files.
    #[arg(long, default_value = "figures")]
    out: PathBuf,
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Args)]
struct EvaluateArgs {
    /// FAMILY:PARAMETER, e.g. P2:0.35 (reduced on the fly).
    #[arg(long)]
    plant: String,
    /// rbf-fopid, rbf-pid, or explicit parameters Kp,Ki,Kd[,lambda,mu].
    #[arg(long, default_value = "rbf-fopid")]
    controller: String,
    #[arg(long, default_value = "data/rbf.json")]
    rbf: PathBuf,
    #[arg(long)]
    json: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Reduce(a) => reduce(a),
        Command::Tune(a) => tune(a),
        Command::Train(a) => train(a),
        Command::Figures(a) => figures(a),
        Command::Evaluate(a) => evaluate(a),
        Command::Respond(a) => respond(a),
        Command::Simulate(a) => return simulate(a),
        Command::Table(a) => table(a),
        Command::Package(a) => fopid_tools::package::package(&a.out, &a.data).map(|files| {
            for f in files {
                println!("{}", f.display());
            }
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}

fn reduce(a: ReduceArgs) -> Result<()> {
    let options = ReductionOptions {
        pin_gain: a.pin_gain,
        seed: a.seed,
        ..Default::default()
    };
    let reduced = pipeline::reduce_all(&Plant::paper_bench(), &options, a.quiet);
    pipeline::write_json(&a.out, &reduced)?;
    if !a.quiet {
        eprintln!("wrote {} reduced models to {}", reduced.len(), a.out.display());
    }
    Ok(())
}

fn tuning_settings(a: &TuneArgs) -> Result<TuningSettings> {
    let mut s = TuningSettings::default();
    if let Some(h) = a.step {
        if !(h.is_finite() && h > 0.0) {
            bail!("--step must be a positive number of seconds, got {h}");
        }
        s.cost.h = h;
    }
    if let Some(g) = a.generations {
        s.ga.generations = g;
    }
    s.polish = !a.no_polish;
    Ok(s)
}

fn tune(a: TuneArgs) -> Result<()> {
    let settings = tuning_settings(&a)?;
    if let Some(text) = &a.plant {
        let plant = Plant::parse(text)?;
        let reduced = pipeline::reduce_one(
            &plant,
            &ReductionOptions {
                seed: a.seed,
                ..Default::default()
            },
        );
        let tuned = pipeline::tune_one(&reduced, Some(&plant), &settings, a.seed);
        if a.json {
            println!("{}", serde_json::to_string_pretty(&tuned)?);
        } else {
            let m = tuned.model;
            println!(
                "{plant}: SOPTD K={:.6} L={:.6} tau1={:.6} tau2={:.6}, horizon {} s, h {} s",
                m.k, m.l, m.tau1, m.tau2, tuned.horizon, settings.cost.h
            );
            for (name, c) in [("PID", tuned.pid), ("FOPID", tuned.fopid)] {
                let p = c.params;
                println!(
                    "{name:>5}: Kp={:.6} Ki={:.6} Kd={:.6} lambda={:.6} mu={:.6}  J={:.6} J_full={:.6} ITAE={:.6} ISCO={:.6} ISCO-T/K^2={:.6}",
                    p.kp, p.ki, p.kd, p.lambda, p.mu, c.cost.j, c.j_full.unwrap_or(f64::NAN), c.cost.itae, c.cost.isco, c.cost.isco_transient
                );
            }
        }
        return Ok(());
    }
    let reduced: Vec<ReducedPlant> = pipeline::read_json(&a.reduced)?;
    let tuned = pipeline::tune_all(&reduced, &settings, a.seed, a.quiet)?;
    pipeline::write_json(&a.out, &tuned)?;
    if !a.quiet {
        eprintln!("wrote {} tuned plants to {}", tuned.plants.len(), a.out.display());
    }
    Ok(())
}

fn train(a: TrainArgs) -> Result<()> {
    let tuned: TunedFile = pipeline::read_json(&a.tuned)?;
    let rbf = pipeline::train(&tuned)?;
    pipeline::write_json(&a.out, &rbf)?;
    eprintln!(
        "wrote the PID and FOPID networks ({} centres) to {}",
        rbf.pid.centers.len(),
        a.out.display()
    );
    Ok(())
}

fn figures(a: FiguresArgs) -> Result<()> {
    let reduced: Vec<ReducedPlant> = pipeline::read_json(&a.reduced)?;
    let tuned: TunedFile = pipeline::read_json(&a.tuned)?;
    let rbf: RbfScheduler = pipeline::read_json(&a.rbf)?;
    let written = fopid_tools::figures::write_all(&reduced, &tuned, &rbf, &a.out, a.quiet)?;
    for f in written {
        println!("{}", f.display());
    }
    Ok(())
}

fn parse_controller(
    text: &str,
    rbf: &dyn Fn() -> Result<RbfScheduler>,
    model: &fmu_plant::SoptdModel,
) -> Result<(String, FopidParams)> {
    match text {
        "rbf-fopid" => Ok(("rbf-fopid".into(), rbf()?.fopid_params(model))),
        "rbf-pid" => Ok(("rbf-pid".into(), rbf()?.pid_params(model))),
        other => {
            let v: Vec<f64> = other
                .split(',')
                .map(|s| s.trim().parse::<f64>())
                .collect::<Result<_, _>>()
                .with_context(|| {
                    format!("--controller '{other}': expected rbf-fopid, rbf-pid or numbers Kp,Ki,Kd[,lambda,mu]")
                })?;
            if v.len() != 3 && v.len() != 5 {
                bail!(
                    "--controller takes 3 (PID) or 5 (FOPID) comma-separated numbers, got {}",
                    v.len()
                );
            }
            Ok(("explicit".into(), FopidParams::from_slice(&v)))
        }
    }
}

fn evaluate(a: EvaluateArgs) -> Result<()> {
    let plant = Plant::parse(&a.plant)?;
    let reduced = pipeline::reduce_one(&plant, &ReductionOptions::default());
    let load = || pipeline::read_json::<RbfScheduler>(&a.rbf);
    let (kind, params) = parse_controller(&a.controller, &load, &reduced.model)?;
    let cost_settings = match load() {
        Ok(r) => r.cost,
        Err(_) => TuningSettings::default().cost,
    };
    let horizon = cost_settings.horizon(&reduced.model);
    let soptd = Plant::Soptd(reduced.model).process();
    let on_model = closed_loop(&soptd, &params, &cost_settings, horizon, None);
    let on_full = closed_loop(&plant.process(), &params, &cost_settings, horizon, None);
    let report = serde_json::json!({
        "plant": plant.to_string(),
        "family": plant.family().number(),
        "parameter": plant.parameter(),
        "soptd": reduced.model,
        "j_nyquist": reduced.j_nyquist,
        "controller": kind,
        "params": params,
        "h": cost_settings.h,
        "horizon": horizon,
        "J": on_model.j,
        "itae": on_model.itae,
        "isco": on_model.isco,
        "isco_transient": on_model.isco_transient,
        "J_full": on_full.j,
        "itae_full": on_full.itae,
        "isco_full": on_full.isco,
    });
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        let p = params;
        println!(
            "{plant} ({kind}): Kp={:.6} Ki={:.6} Kd={:.6} lambda={:.6} mu={:.6}",
            p.kp, p.ki, p.kd, p.lambda, p.mu
        );
        println!(
            "  on the reduced SOPTD: J={:.6} ITAE={:.6} ISCO={:.6}",
            on_model.j, on_model.itae, on_model.isco
        );
        println!(
            "  on the full process:  J={:.6} ITAE={:.6} ISCO={:.6}",
            on_full.j, on_full.itae, on_full.isco
        );
    }
    Ok(())
}

fn respond(a: RespondArgs) -> Result<()> {
    let model = fmu_plant::SoptdModel {
        k: 1.0,
        l: 0.0,
        tau1: 1.0,
        tau2: 0.0,
    };
    let (_, params) = parse_controller(&a.controller, &|| bail!("respond takes explicit parameters"), &model)?;
    let text = std::fs::read_to_string(&a.input).with_context(|| format!("cannot read {}", a.input.display()))?;
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate().skip(1) {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let parse = |j: usize| -> Result<f64> {
            cells
                .get(j)
                .and_then(|c| c.parse::<f64>().ok())
                .with_context(|| format!("{} line {}: expected two numbers time,e", a.input.display(), i + 1))
        };
        rows.push((parse(0)?, parse(1)?));
    }
    let mut c = fmu_controller::fopid::Fopid::new(params, Default::default(), a.step)?;
    println!("time,u");
    for (t, e) in rows {
        println!("{t:?},{:?}", c.step(e));
    }
    Ok(())
}

fn simulate(a: SimulateArgs) -> ExitCode {
    use fopid_tools::master::{self, Controller, SimulateOptions};
    let compare: Result<Vec<Controller>, _> = a.compare.iter().map(|c| Controller::parse(c)).collect();
    let compare = match compare {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let sink: master::loader::LogSink = if a.quiet {
        std::sync::Arc::new(|_: &master::loader::LogRecord| {})
    } else {
        master::loader::stderr_sink()
    };
    let options = SimulateOptions {
        compare,
        runs: a.runs,
        seed: a.seed,
        out: a.out,
        quiet: a.quiet,
        sink,
    };
    let report = match master::simulate(&a.system, &options) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    if a.json {
        match serde_json::to_string_pretty(&report) {
            Ok(s) => println!("{s}"),
            Err(e) => eprintln!("error: {e}"),
        }
    } else {
        print!("{}", fopid_tools::master::summary(&report));
    }
    let stopped = report.stopped();
    for s in &stopped {
        eprintln!("error: the run stopped: {s}; the results up to that time are kept");
    }
    if stopped.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}

fn table(a: TableArgs) -> Result<()> {
    let reduced: Vec<ReducedPlant> = pipeline::read_json(&a.reduced)?;
    let tuned: TunedFile = pipeline::read_json(&a.tuned)?;
    print!("{}", fopid_tools::report::markdown_table(&reduced, &tuned));
    Ok(())
}
