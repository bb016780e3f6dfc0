//! `fopid`: the offline pipeline of Das et al. (2011) and the tools around the FMUs.
#![forbid(unsafe_code)]

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use controller_science::fopid::FopidParams;
use controller_science::schedule::{Network, Source};
use controller_science::tuning::{closed_loop, TuningSettings};
use fopid_tools::exit;
use fopid_tools::out::trimmed as num;
use fopid_tools::pipeline::{self, ReducedPlant, TunedFile};
use fopid_tools::say;
use plant_science::{Plant, ReductionOptions};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "fopid",
    version,
    about = "Gain and order scheduling of optimal FOPID controllers with an RBF network (Das et al., 2011)",
    after_help = fopid_tools::exit::HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Reduce test-bench plants to SOPTD models by the Nyquist fit of eq. 1: the paper's 38,
    /// or the map's 94-plant training grid with --set training.
    Reduce(ReduceArgs),
    /// Tune a PID and a FOPID by the GA on eq. 8: on each reduced plant of a set (the 38, or
    /// the 94 with --set training), or on one plant (--plant, --soptd).
    Tune(TuneArgs),
    /// Train the scheduling networks on a tuned set: the generalizing map on the 94 (the
    /// default), or the paper's exact RBF network on the 38 (--network paper).
    Train(TrainArgs),
    /// Write SVG figures like the paper's Figs. 3-10 and full-vs-reduced step responses.
    Figures(FiguresArgs),
    /// Evaluate one controller on one plant: J on the reduced model and on the full process.
    Evaluate(EvaluateArgs),
    /// Write the FMUs: dist/FopidController.fmu and dist/TestBenchPlant.fmu (their libraries
    /// are built into fopid: no source tree or Rust toolchain needed).
    Package(PackageArgs),
    /// Run one controller on an error signal (CSV: time,e, held from each time to the next)
    /// and print u at every sample as CSV.
    Respond(RespondArgs),
    /// Co-simulate FMI 2.0 co-simulation FMUs from a system file (TOML); with the paper's
    /// scenario, compare the RBF-scheduled PID and FOPID under random switching (Figs. 11-12).
    #[command(long_about = SIMULATE_HELP)]
    Simulate(SimulateArgs),
    /// Print the Markdown table of the reduced models and tuned controllers (as in the README).
    Table(TableArgs),
    /// Design for your own process: from a TOML file of operating points to a scheduled
    /// FOPID controller FMU, a plant FMU playing the points, a scenario, figures and a report.
    #[command(long_about = DESIGN_HELP)]
    Design(DesignArgs),
    /// Judge the scheduling off its training points: random plants over every family's
    /// whole range (reduced and GA-tuned), gain robustness and smoothness; map against the
    /// paper's network. Writes a JSON report and a figure.
    Offgrid(OffgridArgs),
}

#[derive(Args)]
struct OffgridArgs {
    /// Random plants per family (none a training point), at least 1.
    #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u16).range(1..))]
    per_family: u16,
    /// Seed of the draw, the reductions and the GA.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// The generalizing map.
    #[arg(long, default_value = "data/schedule.json")]
    schedule: PathBuf,
    /// The paper's RBF network (judged side by side).
    #[arg(long, default_value = "data/rbf.json")]
    rbf: PathBuf,
    /// The training set (for the gain-robustness check).
    #[arg(long, default_value = "data/training-tuned.json")]
    training: PathBuf,
    /// The JSON report.
    #[arg(long, default_value = "results/offgrid.json")]
    out: PathBuf,
    /// The figure: J ratio against each family's parameter.
    #[arg(long, default_value = "figures/offgrid.svg")]
    figure: PathBuf,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

const DESIGN_HELP: &str = "\
Design for your own process: reduce each operating point of PROCESS.toml to a SOPTD model (eq. 1),
tune a PID and a FOPID on each (the GA on eq. 8), fit the scheduling map and the paper's network to
them, judge the scheduled controller at the file's [[check]] points with the full process in the
loop, and package FopidController.fmu (carrying the map and its validity domain) and
TestBenchPlant.fmu (family 5 plays the points, the test bench stays available), with a scenario of
the paper's random switching among the points. See examples/water-heater.toml for the file format.

Writes into --out: reduced.json, tuned.json, rbf.json, schedule.json, schedule-report.json (the
formats of data/), processes.json (the plant FMU's points), scenario.toml, figures/*.svg,
report.md and report.json, and with packaging the two FMUs and scenario/ (the scenario's CSV,
plots and metrics). Nothing is written when the file has an error.

Exit status: 0 on success, 2 on a bad file or option (the message says what to fix), 3 when the
design has a problem: a tuned, scheduled, checked or simulated loop that diverges, is unstable or
does not hold its set-point (final error above 1 % of the step at the horizon), or a map that
does not reproduce its own design points (J above 1.02 of the GA's, or a fallback). report.md
begins with the list, report.json has it as `problems`.";

#[derive(Args)]
struct DesignArgs {
    /// The process file (TOML), e.g. examples/water-heater.toml.
    process: PathBuf,
    /// The output folder.
    #[arg(long)]
    out: PathBuf,
    /// Seed of the reductions, the GA and the scenario (overrides `[design] seed`, whose
    /// default is 1).
    #[arg(long)]
    seed: Option<u64>,
    /// Write the data, figures and report only: no FMUs, no scenario run.
    #[arg(long)]
    no_package: bool,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Refuse to start a design whose estimated run time exceeds this many seconds (the
    /// estimate times one closed loop per point; it is printed when above 30 s).
    #[arg(long, value_name = "SECONDS")]
    time_limit: Option<f64>,
    /// No progress bars.
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Args)]
struct TableArgs {
    /// The reduced models.
    #[arg(long, default_value = "data/reduced.json")]
    reduced: PathBuf,
    /// The tuned controllers.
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
fmpy's result layout (the row at t_k holds the values after the inputs of t_k were applied
and the connections exchanged, so an input jump at t_k shows at t_k); <system>.svg, the plots; <system>-metrics.json, the metrics for the
whole run and each segment between switches, the PID/FOPID comparison and, with --runs, its
distribution over the seeds.

A run diverges when, in some segment, a value is not finite, |e| exceeds 1e3, or the error's
envelope grows (the peak |e| of the segment's last quarter exceeds twice the larger of the
peak before it and the set-point step), or the error has swung away (that peak exceeds 3
times the largest of the set-point step, |e| at the segment's start and |r|, and is not down
by 10 % from the quarter before: a loop swinging between the actuator's limits at a bounded
error). Diverged runs are listed in the summary and
flagged in the JSON (\"diverged\" of each segment and of the whole run).

Exit status: 0 on success, 1 when an FMU stopped a run, 2 on bad input (the message says what
to fix), 3 when a loop diverged.";

#[derive(Args)]
struct SimulateArgs {
    /// The system file (TOML), e.g. scenarios/paper.toml.
    system: PathBuf,
    /// Run the same realization with each controller, e.g. pid,fopid (needs a `[compare]` table).
    #[arg(long, value_delimiter = ',')]
    compare: Vec<String>,
    /// Number of random realizations (seeds seed, seed+1, ...), run in parallel.
    #[arg(long, default_value_t = 1)]
    runs: usize,
    /// Seed of the scenario (overrides `seed` of `[scenario]`).
    #[arg(long)]
    seed: Option<u64>,
    /// Directory for the CSV, SVG and metrics JSON (not results/, which holds the shipped
    /// results: tools/run-main.sh writes there on purpose).
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Print the report as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// No progress bar and no FMU log messages except errors (Discard, Error, Fatal).
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Args)]
struct RespondArgs {
    /// Kp,Ki,Kd (PID) or Kp,Ki,Kd,lambda,mu (FOPID).
    #[arg(long, allow_hyphen_values = true)]
    controller: String,
    /// CSV with the header `time,e` and two columns: e from each time on, held until the
    /// next (times increasing, each a sample instant t0 + k step; give them densely or only
    /// where e changes).
    #[arg(long)]
    input: PathBuf,
    /// The controller's sample step (s).
    #[arg(long, default_value_t = 0.05)]
    step: f64,
}

#[derive(Args)]
struct PackageArgs {
    /// Directory for the .fmu files.
    #[arg(long, default_value = "dist")]
    out: PathBuf,
    /// Directory with the controller's rbf.json and schedule.json and, from `fopid design`,
    /// the plant's processes.json (the plant's test-bench table is always the shipped one);
    /// files missing from the default data/ are the copies built into fopid.
    #[arg(long, default_value = "data")]
    data: PathBuf,
}

/// Which set of test-bench plants a pipeline step works on.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum PlantSet {
    /// The paper's 38 plants (eqs. 3-6): data/reduced.json, data/tuned.json.
    Paper,
    /// The training grid of the generalizing map, every family's whole range:
    /// data/training-reduced.json, data/training-tuned.json.
    Training,
}

impl PlantSet {
    /// The plants and the default paths of their reduced and tuned files.
    fn files(self) -> (Vec<Plant>, &'static str, &'static str) {
        match self {
            PlantSet::Paper => (Plant::paper_bench(), "data/reduced.json", "data/tuned.json"),
            PlantSet::Training => (
                Plant::training_bench(),
                "data/training-reduced.json",
                "data/training-tuned.json",
            ),
        }
    }
}

#[derive(Args)]
struct ReduceArgs {
    /// The plants to reduce.
    #[arg(long, value_enum, default_value_t = PlantSet::Paper)]
    set: PlantSet,
    /// Where to write the reduced models [default: data/reduced.json, or
    /// data/training-reduced.json with --set training].
    #[arg(long)]
    out: Option<PathBuf>,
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
    /// The set of plants, for the default paths of --reduced and --out.
    #[arg(long, value_enum, default_value_t = PlantSet::Paper)]
    set: PlantSet,
    /// The reduced plants to tune (ignored with --plant) [default: data/reduced.json, or
    /// data/training-reduced.json with --set training].
    #[arg(long)]
    reduced: Option<PathBuf>,
    /// Where to write the tuned set (ignored with --plant) [default: data/tuned.json, or
    /// data/training-tuned.json with --set training].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Tune one plant, reduced on the fly: FAMILY:PARAMETER, e.g. P2:0.35, with P1:n (an
    /// integer 1-40), P2:alpha (0.01-1), P3:T (0.001-20 s) or P4:alpha (0-1.5).
    #[arg(long, conflicts_with = "soptd")]
    plant: Option<String>,
    /// Tune one SOPTD model K,L,tau1,tau2 as it is, e.g. 2.0,0.8,3,0.5 (K > 0: the GA
    /// searches positive gains; a direct-acting process is designed with `fopid design`).
    #[arg(long, value_name = "K,L,TAU1,TAU2", allow_hyphen_values = true)]
    soptd: Option<String>,
    /// Seed of the GA.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Controller sample step h (s), the FMU's sampleStep [default: 0.05].
    #[arg(long)]
    step: Option<f64>,
    /// GA generations, at least 1 (upper bound; the stall rule may stop earlier) [default: 100].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    generations: Option<u32>,
    /// Skip the Nelder-Mead polish after the GA (a paper-only run).
    #[arg(long)]
    no_polish: bool,
    /// Print JSON (with --plant or --soptd).
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

#[derive(Args)]
struct TrainArgs {
    /// map: the generalizing map, fitted to the training grid with spread and ridge chosen
    /// by leave-one-out cross-validation on J; paper: the paper's exact 38-point RBF network.
    #[arg(long, value_enum, default_value_t = NetworkArg::Map)]
    network: NetworkArg,
    /// The tuned set [default: data/training-tuned.json for map, data/tuned.json for paper].
    #[arg(long)]
    tuned: Option<PathBuf>,
    /// Where to write the networks [default: data/schedule.json for map, data/rbf.json for paper].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Where to write the map's cross-validation and leave-one-out report (map only)
    /// [default: beside --out, as NAME-report.json: data/schedule-report.json].
    #[arg(long)]
    report: Option<PathBuf>,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

/// The scheduling network, on the command line.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum NetworkArg {
    /// The generalizing map with its validity domain (data/schedule.json).
    Map,
    /// The paper's exact RBF network of eqs. 9-10 (data/rbf.json).
    Paper,
}

impl From<NetworkArg> for Network {
    fn from(a: NetworkArg) -> Network {
        match a {
            NetworkArg::Map => Network::Map,
            NetworkArg::Paper => Network::Paper,
        }
    }
}

#[derive(Args)]
struct FiguresArgs {
    /// The reduced models (for the step responses).
    #[arg(long, default_value = "data/reduced.json")]
    reduced: PathBuf,
    /// The GA optima (the dots of Figs. 3-10).
    #[arg(long, default_value = "data/tuned.json")]
    tuned: PathBuf,
    /// The paper's RBF networks (the red curves of Figs. 3-10).
    #[arg(long, default_value = "data/rbf.json")]
    rbf: PathBuf,
    /// The generalizing map (the green curves).
    #[arg(long, default_value = "data/schedule.json")]
    schedule: PathBuf,
    /// Directory for the SVG files.
    #[arg(long, default_value = "figures")]
    out: PathBuf,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
}

/// The process of `evaluate` and `tune`: a test-bench member or a SOPTD model.
#[derive(Args)]
#[group(required = true, multiple = false)]
struct ProcessArgs {
    /// A test-bench member FAMILY:PARAMETER, e.g. P2:0.35 (reduced on the fly by eq. 1):
    /// P1:n (an integer 1-40), P2:alpha (0.01-1), P3:T (0.001-20 s) or P4:alpha (0-1.5).
    #[arg(long)]
    plant: Option<String>,
    /// A SOPTD model K,L,tau1,tau2, e.g. 2.0,0.8,3,0.5 (used as it is, no reduction; K in
    /// the unit of y per unit of u, L, tau1, tau2 in seconds).
    #[arg(long, value_name = "K,L,TAU1,TAU2", allow_hyphen_values = true)]
    soptd: Option<String>,
}

impl ProcessArgs {
    /// The process and its SOPTD model (reduced with `seed` for a test-bench member).
    fn resolve(&self, seed: u64) -> Result<(Plant, ReducedPlant)> {
        if let Some(text) = &self.plant {
            let plant = Plant::parse(text)?;
            let options = ReductionOptions {
                seed,
                ..Default::default()
            };
            return Ok((plant, pipeline::reduce_one(&plant, &options)));
        }
        let text = self.soptd.as_deref().unwrap_or_default();
        let v: Vec<f64> = text
            .split(',')
            .map(|c| c.trim().parse::<f64>())
            .collect::<Result<_, _>>()
            .ok()
            .filter(|v: &Vec<f64>| v.len() == 4)
            .with_context(|| format!("--soptd '{text}': write four numbers K,L,tau1,tau2, e.g. 2.0,0.8,3,0.5"))?;
        let model = plant_science::SoptdModel {
            k: v[0],
            l: v[1],
            tau1: v[2],
            tau2: v[3],
        };
        let plant = Plant::soptd(model).with_context(|| format!("--soptd '{text}'"))?;
        let reduced = ReducedPlant {
            family: 0,
            parameter: f64::NAN,
            model,
            j_nyquist: 0.0,
            step_error: 0.0,
        };
        Ok((plant, reduced))
    }
}

#[derive(Args)]
struct EvaluateArgs {
    #[command(flatten)]
    process: ProcessArgs,
    /// rbf-fopid or rbf-pid (scheduled, as the controller FMU does), or explicit
    /// parameters `Kp,Ki,Kd[,lambda,mu]`.
    #[arg(long, default_value = "rbf-fopid", allow_hyphen_values = true)]
    controller: String,
    /// The scheduling network for rbf-fopid and rbf-pid.
    #[arg(long, value_enum, default_value_t = NetworkArg::Map)]
    network: NetworkArg,
    /// Take the network's parameters as they are: no domain check, no loop check, no
    /// fallback (the paper's scheme; the FMU's supervisor = false).
    #[arg(long)]
    no_supervisor: bool,
    /// The generalizing map.
    #[arg(long, default_value = "data/schedule.json")]
    schedule: PathBuf,
    /// The paper's RBF network.
    #[arg(long, default_value = "data/rbf.json")]
    rbf: PathBuf,
    /// Write the loop on the full process, sample by sample, as CSV (time,r,y,u,e): its
    /// e column given to `fopid respond` gives back its u.
    #[arg(long, value_name = "CSV")]
    trajectory: Option<PathBuf>,
    /// Print the report as JSON.
    #[arg(long)]
    json: bool,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Reduce(a) => reduce(a),
        Command::Tune(a) => match tune(a) {
            Ok(code) => return code,
            Err(e) => Err(e),
        },
        Command::Train(a) => train(a),
        Command::Figures(a) => figures(a),
        Command::Evaluate(a) => match evaluate(a) {
            Ok(code) => return code,
            Err(e) => Err(e),
        },
        Command::Respond(a) => respond(a),
        Command::Simulate(a) => return simulate(a),
        Command::Table(a) => table(a),
        Command::Offgrid(a) => offgrid(a),
        Command::Design(a) => match design(a) {
            Ok(code) => return code,
            Err(e) => Err(e),
        },
        Command::Package(a) => fopid_tools::package::package(&a.out, &a.data).map(|files| {
            for f in files {
                say!("{}", f.display());
            }
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(exit::BAD_INPUT)
        }
    }
}

fn reduce(a: ReduceArgs) -> Result<()> {
    let options = ReductionOptions {
        pin_gain: a.pin_gain,
        seed: a.seed,
        ..Default::default()
    };
    let (plants, default_out, _) = a.set.files();
    let out = a.out.unwrap_or_else(|| default_out.into());
    fopid_tools::out::writable_file(&out, "--out")?;
    let reduced = pipeline::reduce_all(&plants, &options, a.quiet);
    pipeline::write_json(&out, &reduced)?;
    if !a.quiet {
        eprintln!("wrote {} reduced models to {}", reduced.len(), out.display());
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
        s.ga.generations = g as usize;
    }
    s.polish = !a.no_polish;
    Ok(s)
}

/// The fewest samples a tuning horizon may have: with fewer, eq. 8's sum is no integral.
const MIN_HORIZON_SAMPLES: f64 = 50.0;
/// The most: the GA simulates thousands of loops, each this long (a 20 s horizon at
/// 0.1 ms); a smaller step would run for hours, or, at 1e-300 s, forever.
const MAX_HORIZON_SAMPLES: f64 = 200_000.0;

fn check_horizon(settings: &TuningSettings, model: &plant_science::SoptdModel, what: &str) -> Result<()> {
    let horizon = settings.cost.horizon(model);
    let samples = horizon / settings.cost.h;
    if samples < MIN_HORIZON_SAMPLES {
        bail!(
            "--step {} gives {samples:.0} samples over the {} s horizon of {what}; use a step of at most {} s",
            settings.cost.h,
            num(horizon),
            num(horizon / MIN_HORIZON_SAMPLES)
        );
    }
    if samples > MAX_HORIZON_SAMPLES {
        bail!(
            "--step {} gives {samples:.0} samples over the {} s horizon of {what}, more than {MAX_HORIZON_SAMPLES} \
             (the GA simulates thousands of such loops); use a step of at least {} s",
            settings.cost.h,
            num(horizon),
            num(horizon / MAX_HORIZON_SAMPLES)
        );
    }
    Ok(())
}

fn tune(a: TuneArgs) -> Result<ExitCode> {
    let settings = tuning_settings(&a)?;
    if a.json && a.plant.is_none() && a.soptd.is_none() {
        bail!(
            "--json prints the result of one plant: give --plant or --soptd (without them `tune` re-tunes the \
             whole set and writes it to --out)"
        );
    }
    if a.plant.is_some() || a.soptd.is_some() {
        let process = ProcessArgs {
            plant: a.plant.clone(),
            soptd: a.soptd.clone(),
        };
        let (plant, reduced) = process.resolve(a.seed)?;
        if a.soptd.is_some() {
            let m = reduced.model;
            m.validate().map_err(|e| anyhow::anyhow!("--soptd: {e}"))?;
            if m.k <= 0.0 {
                bail!(
                    "--soptd: K = {}: the GA searches the positive gains of a reverse-acting controller, so K must be \
                     > 0; for a process whose output falls as u rises, tune the model with -K and run the controller \
                     FMU with action = -1 (or design it with `fopid design`, which takes either sign)",
                    m.k
                );
            }
        }
        check_horizon(&settings, &reduced.model, &plant.to_string())?;
        let tuned = pipeline::tune_one(&reduced, Some(&plant.process()), &settings, a.seed);
        let diverged: Vec<&str> = [("PID", tuned.pid), ("FOPID", tuned.fopid)]
            .iter()
            .filter(|(_, c)| c.diverged())
            .map(|(n, _)| *n)
            .collect();
        if a.json {
            // The same shape as `evaluate --json`: the model under "soptd", and for each
            // controller its "params", J, ITAE, ISCO and "diverged" / "diverged_full" as Booleans.
            let controller = |c: &controller_science::tuning::TunedController| {
                serde_json::json!({
                    "params": c.params,
                    "J": c.cost.j,
                    "itae": c.cost.itae,
                    "isco": c.cost.isco,
                    "isco_transient": c.cost.isco_transient,
                    "diverged": c.cost.diverged,
                    "J_full": c.j_full,
                    "diverged_full": c.diverged_full(),
                    "evaluations": c.evaluations,
                })
            };
            let report = serde_json::json!({
                "plant": plant.to_string(),
                "family": plant.family().number(),
                "parameter": plant.parameter(),
                "soptd": tuned.model,
                "j_nyquist": reduced.j_nyquist,
                "h": settings.cost.h,
                "horizon": tuned.horizon,
                "seed": a.seed,
                "pid": controller(&tuned.pid),
                "fopid": controller(&tuned.fopid),
            });
            say!("{}", serde_json::to_string_pretty(&report)?);
        } else {
            let m = tuned.model;
            say!(
                "{plant}: SOPTD K={:.6} L={:.6} tau1={:.6} tau2={:.6}, horizon {} s, h {} s",
                m.k,
                m.l,
                m.tau1,
                m.tau2,
                num(tuned.horizon),
                num(settings.cost.h)
            );
            for (name, c) in [("PID", tuned.pid), ("FOPID", tuned.fopid)] {
                let p = c.params;
                let flag = if c.diverged() { "  DIVERGED" } else { "" };
                say!(
                    "{name:>5}: Kp={:.6} Ki={:.6} Kd={:.6} lambda={:.6} mu={:.6}  J={} J_full={} ITAE={} ISCO={} ISCO-T/K^2={}{flag}",
                    p.kp,
                    p.ki,
                    p.kd,
                    p.lambda,
                    p.mu,
                    num(c.cost.j),
                    num(c.j_full.unwrap_or(f64::NAN)),
                    num(c.cost.itae),
                    num(c.cost.isco),
                    num(c.cost.isco_transient)
                );
            }
        }
        if !diverged.is_empty() {
            eprintln!(
                "error: the tuned {} loop diverged (on the reduced model or the full process); exit status {EXIT_DIVERGED}",
                diverged.join(" and ")
            );
            return Ok(ExitCode::from(EXIT_DIVERGED));
        }
        return Ok(ExitCode::SUCCESS);
    }
    let (_, reduced_default, out_default) = a.set.files();
    let reduced_path = a.reduced.clone().unwrap_or_else(|| reduced_default.into());
    let out = a.out.clone().unwrap_or_else(|| out_default.into());
    let reduced: Vec<ReducedPlant> = pipeline::read_json(&reduced_path)?;
    fopid_tools::out::writable_file(&out, "--out")?;
    for r in &reduced {
        check_horizon(&settings, &r.model, &format!("P{}({})", r.family, r.parameter))?;
    }
    let tuned = pipeline::tune_all(&reduced, &settings, a.seed, a.quiet)?;
    pipeline::write_json(&out, &tuned)?;
    if !a.quiet {
        eprintln!("wrote {} tuned plants to {}", tuned.plants.len(), out.display());
    }
    let diverged: Vec<String> = tuned
        .plants
        .iter()
        .flat_map(|p| {
            [("PID", p.pid), ("FOPID", p.fopid)]
                .into_iter()
                .filter(|(_, c)| c.diverged())
                .map(move |(n, _)| format!("P{}({}) {n}", p.family, p.parameter))
        })
        .collect();
    if !diverged.is_empty() {
        eprintln!(
            "error: {} tuned loops diverged: {}; exit status {EXIT_DIVERGED}",
            diverged.len(),
            diverged.join(", ")
        );
        return Ok(ExitCode::from(EXIT_DIVERGED));
    }
    Ok(ExitCode::SUCCESS)
}

fn train(a: TrainArgs) -> Result<()> {
    let (tuned_default, out_default) = match a.network {
        NetworkArg::Map => ("data/training-tuned.json", "data/schedule.json"),
        NetworkArg::Paper => ("data/tuned.json", "data/rbf.json"),
    };
    let tuned_path = a.tuned.unwrap_or_else(|| tuned_default.into());
    let out = a.out.unwrap_or_else(|| out_default.into());
    let tuned: TunedFile = pipeline::read_json(&tuned_path)?;
    match a.network {
        NetworkArg::Paper => {
            fopid_tools::out::writable_file(&out, "--out")?;
            let rbf = pipeline::train(&tuned)?;
            pipeline::write_json(&out, &rbf)?;
            eprintln!(
                "wrote the paper's PID and FOPID networks ({} centres) to {}",
                rbf.pid.centers.len(),
                out.display()
            );
        }
        NetworkArg::Map => {
            let report_path = a.report.clone().unwrap_or_else(|| {
                let stem = out.file_stem().and_then(|s| s.to_str()).unwrap_or("schedule");
                out.with_file_name(format!("{stem}-report.json"))
            });
            fopid_tools::out::writable_file(&out, "--out")?;
            fopid_tools::out::writable_file(&report_path, "--report")?;
            let (maps, report) = fopid_tools::mapfit::train_maps(&tuned, a.quiet)?;
            pipeline::write_json(&out, &maps)?;
            pipeline::write_json(&report_path, &report)?;
            for (name, r) in [("PID", &report.pid), ("FOPID", &report.fopid)] {
                let mut loo: Vec<f64> = r.leave_one_out.iter().map(|l| l.ratio).collect();
                loo.sort_by(f64::total_cmp);
                eprintln!(
                    "{name:>5} map: spread {}, ridge {:e}; leave-one-out J / J_GA median {:.4}, max {:.4} over {} points",
                    r.chosen.spread,
                    r.chosen.ridge,
                    loo[loo.len() / 2],
                    loo[loo.len() - 1],
                    loo.len()
                );
            }
            eprintln!(
                "wrote the maps to {} and the report to {}",
                out.display(),
                report_path.display()
            );
        }
    }
    Ok(())
}

fn figures(a: FiguresArgs) -> Result<()> {
    let reduced: Vec<ReducedPlant> = pipeline::read_json(&a.reduced)?;
    let tuned: TunedFile = pipeline::read_json(&a.tuned)?;
    let scheduler = pipeline::load_scheduler(&a.schedule, &a.rbf)?;
    fopid_tools::out::writable_dir(&a.out, "--out")?;
    let written =
        fopid_tools::figures::write_all(&reduced, &tuned, &scheduler.paper, &scheduler.maps, &a.out, a.quiet)?;
    for f in written {
        say!("{}", f.display());
    }
    Ok(())
}

/// Explicit controller parameters `Kp,Ki,Kd[,lambda,mu]`.
fn parse_params(text: &str) -> Result<FopidParams> {
    let v: Vec<f64> = text
        .split(',')
        .map(|s| s.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .with_context(|| {
            format!("--controller '{text}': expected rbf-fopid, rbf-pid or numbers Kp,Ki,Kd[,lambda,mu]")
        })?;
    if v.len() != 3 && v.len() != 5 {
        bail!(
            "--controller takes 3 (PID) or 5 (FOPID) comma-separated numbers, got {}",
            v.len()
        );
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        bail!("--controller '{text}': {x} is no number a controller can use; give finite gains and orders");
    }
    let max = controller_science::fo::MAX_ORDER;
    if let Some(order) = v.iter().skip(3).find(|o| !(-max..=max).contains(*o)) {
        bail!(
            "--controller '{text}': the order {order:e} is outside [-{max}, {max}], the orders the fractional operators \
             realize (lambda and mu of eq. 7 are usually in (0, 2))"
        );
    }
    Ok(FopidParams::from_slice(&v))
}

/// Exit status of `tune` and `evaluate` when a loop diverges.
const EXIT_DIVERGED: u8 = exit::BAD_RESULT;

fn evaluate(a: EvaluateArgs) -> Result<ExitCode> {
    let (plant, reduced) = a.process.resolve(ReductionOptions::default().seed)?;
    let model = reduced.model;
    let scheduled = match a.controller.as_str() {
        "rbf-fopid" => Some(true),
        "rbf-pid" => Some(false),
        _ => None,
    };
    let (params, decision, cost_settings) = match scheduled {
        Some(fractional) => {
            let scheduler = pipeline::load_scheduler(&a.schedule, &a.rbf)?;
            let cost = scheduler.maps.cost;
            let d = scheduler.schedule(a.network.into(), fractional, !a.no_supervisor, &model, cost.h);
            if d.source == Source::Kept {
                bail!("{}", d.reason);
            }
            (d.params, Some(d), cost)
        }
        None => (parse_params(&a.controller)?, None, TuningSettings::default().cost),
    };
    let kind = a.controller.clone();
    let horizon = cost_settings.horizon(&model);
    let soptd = Plant::Soptd(model).process();
    let on_model = closed_loop(&soptd, &params, &cost_settings, horizon, None);
    let mut samples = Vec::new();
    let mut record = |x: controller_science::tuning::Sample| samples.push(x);
    let on_full = closed_loop(&plant.process(), &params, &cost_settings, horizon, Some(&mut record));
    if let Some(path) = &a.trajectory {
        let mut csv = String::from("time,r,y,u,e\n");
        for x in &samples {
            csv.push_str(&format!("{:?},{:?},{:?},{:?},{:?}\n", x.t, x.r, x.y, x.u, x.e));
        }
        std::fs::write(path, csv).with_context(|| format!("cannot write {}", path.display()))?;
    }
    // The scheduler checked the parameters it chose; explicit ones are checked here.
    let check = decision
        .as_ref()
        .and_then(|d| d.check)
        .unwrap_or_else(|| controller_science::supervisor::check_loop(&params, &model, cost_settings.h));
    let diverged = on_model.diverged || on_full.diverged;
    let report = serde_json::json!({
        "plant": plant.to_string(),
        "family": plant.family().number(),
        "parameter": plant.parameter(),
        "soptd": model,
        "j_nyquist": reduced.j_nyquist,
        "controller": kind,
        "network": scheduled.map(|_| Network::from(a.network)),
        "supervisor": scheduled.map(|_| !a.no_supervisor),
        "decision": decision,
        "params": params,
        "loop_check": check,
        "h": cost_settings.h,
        "horizon": horizon,
        "J": on_model.j,
        "itae": on_model.itae,
        "isco": on_model.isco,
        "isco_transient": on_model.isco_transient,
        "diverged": on_model.diverged,
        "J_full": on_full.j,
        "itae_full": on_full.itae,
        "isco_full": on_full.isco,
        "diverged_full": on_full.diverged,
    });
    if a.json {
        say!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        let p = params;
        say!(
            "{plant} ({kind}): Kp={:.6} Ki={:.6} Kd={:.6} lambda={:.6} mu={:.6}",
            p.kp,
            p.ki,
            p.kd,
            p.lambda,
            p.mu
        );
        if let Some(d) = &decision {
            match d.source {
                Source::Network => say!("  scheduled by the network, inside its domain: {}", d.in_domain),
                _ => say!("  supervisor fallback (robust SIMC): {}", d.reason),
            }
        }
        say!(
            "  loop check with the SOPTD model: stable {}, Ms {:.3}, gain margin {:.3}, phase margin {:.1} deg",
            check.stable,
            check.ms,
            check.gain_margin,
            check.phase_margin
        );
        let line = |name: &str, c: &controller_science::tuning::Cost| {
            if c.diverged {
                say!("  on {name}: DIVERGED (|e| exceeded 1e3 before the horizon)");
            } else {
                say!("  on {name}: J={:.6} ITAE={:.6} ISCO={:.6}", c.j, c.itae, c.isco);
            }
        };
        line("the SOPTD model", &on_model);
        line("the full process", &on_full);
    }
    if diverged {
        eprintln!(
            "error: the closed loop diverged (on the {}); exit status {EXIT_DIVERGED}",
            match (on_model.diverged, on_full.diverged) {
                (true, true) => "SOPTD model and on the full process",
                (true, false) => "SOPTD model",
                _ => "full process",
            }
        );
        return Ok(ExitCode::from(EXIT_DIVERGED));
    }
    Ok(ExitCode::SUCCESS)
}

/// The most samples `respond` computes (the input's time span over the step).
const MAX_RESPOND_SAMPLES: f64 = 1e7;

fn respond(a: RespondArgs) -> Result<()> {
    use controller_science::sampling::SAMPLE_TOLERANCE;
    let params = parse_params(&a.controller)?;
    let h = a.step;
    if !(h.is_finite() && h > 0.0) {
        bail!("--step must be a positive number of seconds, got {h}");
    }
    let file = a.input.display();
    let text = std::fs::read_to_string(&a.input).with_context(|| format!("cannot read {file}"))?;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let header = lines.next().map(|(_, l)| l.replace(' ', "")).unwrap_or_default();
    if header != "time,e" {
        bail!("{file} line 1: the header must be `time,e`, got `{header}`");
    }
    // (sample index, e): e from that sample on.
    let mut changes: Vec<(u64, f64)> = Vec::new();
    let mut t0 = None;
    let mut last_time: Option<f64> = None;
    for (i, line) in lines {
        let n = i + 1;
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if cells.len() != 2 {
            bail!("{file} line {n}: expected two columns time,e, got {}", cells.len());
        }
        let number = |c: &str, what: &str| -> Result<f64> {
            c.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .with_context(|| format!("{file} line {n}: {what} must be a finite number, got `{c}`"))
        };
        let (t, e) = (number(cells[0], "time")?, number(cells[1], "e")?);
        let start = *t0.get_or_insert(t);
        let k = ((t - start) / h).round();
        if ((t - start) / h - k).abs() > SAMPLE_TOLERANCE {
            bail!(
                "{file} line {n}: time {t} is not a sample instant t0 + k step (t0 = {start}, step = {h} s): the \
                 controller samples only there; give e at sample instants (it is held from each to the next)"
            );
        }
        if k > MAX_RESPOND_SAMPLES {
            bail!("{file} line {n}: time {t} is {k:e} samples after t0, more than {MAX_RESPOND_SAMPLES:e}");
        }
        if last_time.is_some_and(|last| t <= last) {
            bail!("{file} line {n}: time {t} is not after the line before's: times must increase");
        }
        if changes.last().is_some_and(|&(last, _)| k as u64 <= last) {
            bail!(
                "{file} line {n}: time {t} is the same sample instant as the line before's (step = {} s): give one \
                 row per sample instant, or a smaller --step",
                num(h)
            );
        }
        last_time = Some(t);
        changes.push((k as u64, e));
    }
    let Some(start) = t0 else {
        bail!("{file}: no rows after the header `time,e`");
    };
    let mut c = controller_science::fopid::Fopid::new(params, Default::default(), h)?;
    let last = changes.last().map_or(0, |&(k, _)| k);
    let mut next = changes.iter().peekable();
    let mut e = 0.0;
    let mut out = String::from("time,u\n");
    for k in 0..=last {
        while let Some(&&(at, value)) = next.peek() {
            if at > k {
                break;
            }
            e = value;
            next.next();
        }
        out.push_str(&format!("{:?},{:?}\n", start + k as f64 * h, c.step(e)));
    }
    fopid_tools::out::emit(&out);
    Ok(())
}

fn simulate(a: SimulateArgs) -> ExitCode {
    use fopid_tools::simulate::{self, Controller, SimulateOptions};
    let compare: Result<Vec<Controller>, _> = a.compare.iter().map(|c| Controller::parse(c)).collect();
    let compare = match compare {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(exit::BAD_INPUT);
        }
    };
    // --quiet silences the FMUs' chatter, never their errors: a run that stops on an error
    // points at the messages that say why.
    let sink: simulate::loader::LogSink = if a.quiet {
        let all = simulate::loader::stderr_sink();
        std::sync::Arc::new(move |r: &simulate::loader::LogRecord| {
            use simulate::loader::Status;
            if matches!(r.status, Status::Error | Status::Fatal | Status::Discard) {
                all(r)
            }
        })
    } else {
        simulate::loader::stderr_sink()
    };
    let options = SimulateOptions {
        compare,
        runs: a.runs,
        seed: a.seed,
        out: a.out,
        quiet: a.quiet,
        sink,
    };
    let report = match simulate::simulate(&a.system, &options) {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: {e}");
            // One of this project's FMUs not built yet: say how to make it.
            if let simulate::MasterError::Fmu { path, .. } = &e {
                let ours = fopid_tools::package::FMUS.iter().any(|f| {
                    path.file_name()
                        .is_some_and(|n| n == format!("{}.fmu", f.model_identifier).as_str())
                });
                if ours && !path.exists() {
                    let dir = path.parent().map_or(".".into(), |d| d.display().to_string());
                    eprintln!(
                        "hint: build the project's FMUs there with `fopid package --out {dir}` (for a design's folder, \
                         `fopid package --data {dir} --out {dir}`, or `fopid design` without --no-package)"
                    );
                }
            }
            return ExitCode::from(exit::BAD_INPUT);
        }
    };
    if a.json {
        match serde_json::to_string_pretty(&report) {
            Ok(s) => say!("{s}"),
            Err(e) => eprintln!("error: {e}"),
        }
    } else {
        fopid_tools::out::emit(&fopid_tools::simulate::summary(&report));
    }
    for e in report.ended() {
        eprintln!("note: {e}");
    }
    let stopped = report.stopped();
    for s in &stopped {
        eprintln!("error: the run stopped: {s}; the results up to that time are kept");
    }
    let diverged = report.diverged();
    if !diverged.is_empty() {
        eprintln!(
            "error: {} run(s) diverged (see the summary or the metrics JSON); exit status {}",
            diverged.len(),
            exit::BAD_RESULT
        );
    }
    ExitCode::from(exit::of_outcome(stopped.len(), diverged.len()))
}

fn offgrid(a: OffgridArgs) -> Result<()> {
    let scheduler = pipeline::load_scheduler(&a.schedule, &a.rbf)?;
    let training: TunedFile = pipeline::read_json(&a.training)?;
    fopid_tools::out::writable_file(&a.out, "--out")?;
    fopid_tools::out::writable_file(&a.figure, "--figure")?;
    let report = fopid_tools::offgrid::run(&scheduler, &training, a.per_family as usize, a.seed, a.quiet);
    pipeline::write_json(&a.out, &report)?;
    fopid_tools::figures::offgrid_figure(&a.figure, &report)
        .with_context(|| format!("cannot write {}", a.figure.display()))?;
    if a.json {
        say!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        fopid_tools::out::emit(&fopid_tools::offgrid::summary(&report));
        say!("wrote {} and {}", a.out.display(), a.figure.display());
    }
    Ok(())
}

fn design(a: DesignArgs) -> Result<ExitCode> {
    use fopid_tools::design::{self, report};
    let started = std::time::Instant::now();
    let options = design::DesignOptions {
        out: a.out.clone(),
        seed: a.seed,
        package: !a.no_package,
        quiet: a.quiet,
        time_limit: a.time_limit,
    };
    let design::DesignRun {
        design: d,
        written,
        scenario,
    } = design::run(&a.process, &options)?;
    if a.json {
        say!("{}", std::fs::read_to_string(a.out.join("report.json"))?);
    } else {
        for f in &written {
            say!("{}", f.display());
        }
        for (name, q) in [
            ("PID", report::quality(&d.checks, false)),
            ("FOPID", report::quality(&d.checks, true)),
        ] {
            if let Some(q) = q {
                say!(
                    "{name:>5} at the {} check points: J / J_opt median {}, p95 {}, max {}, {} unstable: {}",
                    q.checks,
                    num(q.median),
                    num(q.p95),
                    num(q.max),
                    q.unstable,
                    if q.meets_targets {
                        "meets the targets"
                    } else {
                        "MISSES the targets (see report.md)"
                    }
                );
            }
        }
        say!(
            "design took {:.1} s; the report is {}",
            started.elapsed().as_secs_f64(),
            a.out.join("report.md").display()
        );
    }
    let problems = report::problems(&d, scenario.as_ref());
    let stopped = scenario.as_ref().map_or(0, |s| s.stopped);
    let status = exit::of_outcome(stopped, problems.len());
    if stopped > 0 {
        eprintln!(
            "error: an FMU stopped {stopped} of the scenario's runs (its messages are above; the results up to then are \
             in {}); exit status {status}",
            a.out.join("scenario").display()
        );
    }
    if !problems.is_empty() {
        eprintln!(
            "error: the design has {} problem(s); exit status {status}:",
            problems.len()
        );
        for p in &problems {
            eprintln!("  - {p}");
        }
    }
    Ok(ExitCode::from(status))
}

fn table(a: TableArgs) -> Result<()> {
    let reduced: Vec<ReducedPlant> = pipeline::read_json(&a.reduced)?;
    let tuned: TunedFile = pipeline::read_json(&a.tuned)?;
    fopid_tools::out::emit(&fopid_tools::report::markdown_table(&reduced, &tuned));
    Ok(())
}
