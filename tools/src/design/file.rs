//! The process file of `fopid design`: a user's operating points, each a linear model with
//! a delay, read from TOML and checked before anything is computed or written.
//!
//! Every point is one of: `num`/`den` (descending coefficients), `zeros`/`poles`/`k`
//! (MATLAB's zpk), `gain`/`lags`/`leads` (time-constant form), `fopdt`, `soptd`, or a
//! test-bench member `bench = "P2:0.35"`; `delay` goes with the first three. The paper's
//! method (eq. 1's SOPTD template, eq. 8's unit-step loop) assumes stable, strictly proper
//! processes; a negative gain (a direct-acting process: cooling, a valve that closes on
//! signal) is designed like a positive one and its controller runs with `action` = -1. The
//! map needs enough points to fit and to judge.

use anyhow::{bail, Result};
use controller_science::tuning::CostKind;
use nalgebra::Complex;
use plant_science::transfer::{self, format_root, Factor};
use plant_science::{Plant, Process, SoptdModel};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The fewest points a design takes: the map fits 3 features plus an affine tail (5
/// points), and its leave-one-out check trains on all points but one.
pub const MIN_POINTS: usize = 6;

/// The residence times (delay-free lag time plus delay, in seconds) the design suits: it
/// tunes at the controller FMU's sample step of 0.05 s and fits models over 0.01-100
/// rad/s, as the paper does for its test bench (1-21 s).
pub const RESIDENCE_RANGE: (f64, f64) = (0.5, 60.0);

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileSpec {
    name: String,
    #[serde(default)]
    description: String,
    scheduling: Option<SchedulingSpec>,
    output: Option<SignalSpec>,
    actuator: Option<SignalSpec>,
    #[serde(default)]
    design: DesignSpec,
    #[serde(default)]
    point: Vec<PointSpec>,
    #[serde(default)]
    check: Vec<PointSpec>,
}

/// The user's scheduling variable, for plots and the report.
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SchedulingSpec {
    pub name: String,
    #[serde(default)]
    pub unit: String,
}

/// The process's measured output (`[output]`) or its actuator, the controller's output u
/// (`[actuator]`): a name and a unit, for the figures' axes and titles, the units beside
/// the scenario's CSV and the report; the actuator's limits, which the designed controller
/// FMU gets as its own `uMin`/`uMax` with `limitOutput` (and anti-windup) on.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SignalSpec {
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub unit: String,
    /// The actuator's lower limit, in its unit (`[actuator]` only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    /// The actuator's upper limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
}

impl SignalSpec {
    /// The unit, if the file gives one.
    pub fn unit_of(spec: Option<&SignalSpec>) -> Option<&str> {
        spec.map(|s| s.unit.as_str()).filter(|u| !u.is_empty())
    }
}

#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    /// Seed of the reductions and the GA.
    #[serde(default = "one")]
    pub seed: u64,
    /// The tuning cost: "normalized" (the default: `t |e| + (K u)^2`, the same controllers
    /// in any unit of u) or "paper" (eq. 8 as published, `t |e| + u^2`).
    #[serde(default = "normalized")]
    pub cost: CostKind,
}

fn one() -> u64 {
    1
}

fn normalized() -> CostKind {
    CostKind::Normalized
}

impl Default for DesignSpec {
    fn default() -> Self {
        DesignSpec {
            seed: 1,
            cost: CostKind::Normalized,
        }
    }
}

/// A root in a zpk list: a real number, or `[re, im]` for a complex pair (its conjugate
/// is implied).
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
enum Root {
    Real(f64),
    Pair([f64; 2]),
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct FopdtSpec {
    K: f64,
    L: f64,
    T: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(non_snake_case)]
struct SoptdSpec {
    K: f64,
    L: f64,
    tau1: f64,
    tau2: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct PointSpec {
    name: Option<String>,
    at: Option<f64>,
    num: Option<Vec<f64>>,
    den: Option<Vec<f64>>,
    zeros: Option<Vec<Root>>,
    poles: Option<Vec<Root>>,
    k: Option<f64>,
    gain: Option<f64>,
    lags: Option<Vec<f64>>,
    leads: Option<Vec<f64>>,
    delay: Option<f64>,
    fopdt: Option<FopdtSpec>,
    soptd: Option<SoptdSpec>,
    bench: Option<String>,
}

/// One checked operating point.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OperatingPoint {
    pub name: String,
    /// The scheduling variable's value (None when the file gives none).
    pub at: Option<f64>,
    /// How the file wrote the model (tf, zpk, time constants, fopdt, soptd, bench).
    pub form: String,
    pub process: Process,
}

/// A checked process file.
#[derive(Clone, Debug, PartialEq)]
pub struct ProcessFile {
    pub name: String,
    pub description: String,
    pub scheduling: Option<SchedulingSpec>,
    pub output: Option<SignalSpec>,
    pub actuator: Option<SignalSpec>,
    pub design: DesignSpec,
    pub points: Vec<OperatingPoint>,
    /// Points held out of the design, where the scheduled controller is judged.
    pub checks: Vec<OperatingPoint>,
}

/// Reads and checks a process file; the error says what to fix, and where.
pub fn read(path: &Path) -> Result<ProcessFile> {
    let text = std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("cannot read {}: {e}", path.display()))?;
    parse(&text).map_err(|e| anyhow::anyhow!("{}: {e:#}", path.display()))
}

pub fn parse(text: &str) -> Result<ProcessFile> {
    let spec: FileSpec = toml::from_str(text).map_err(|e| anyhow::anyhow!("{}", e.to_string().trim_end()))?;
    if spec.name.trim().is_empty() {
        bail!("name is empty: give the process a name (it names the report and the scenario)");
    }
    let points = check_set(&spec.point, "point")?;
    if points.len() < MIN_POINTS {
        bail!(
            "the file has {} [[point]] entries; a design needs at least {MIN_POINTS}: the scheduling map fits 3 \
             features plus an affine tail, and its leave-one-out check trains on all points but one",
            points.len()
        );
    }
    let checks = check_set(&spec.check, "check")?;
    for c in &checks {
        if let Some(p) = points.iter().find(|p| same_process(&p.process, &c.process)) {
            bail!(
                "[[check]] '{}' is the same process as [[point]] '{}': a check point judges the map off its \
                 training points",
                c.name,
                p.name
            );
        }
    }
    let first = &points[0];
    if let Some(p) = points
        .iter()
        .chain(&checks)
        .find(|p| (p.process.gain < 0.0) != (first.process.gain < 0.0))
    {
        bail!(
            "'{}' has a DC gain of {}, of the other sign than '{}' ({}): one controller action cannot serve a \
             process whose gain changes sign; design the direct-acting (K < 0) and reverse-acting (K > 0) ranges \
             apart",
            p.name,
            p.process.gain,
            first.name,
            first.process.gain
        );
    }
    if spec.design.cost == CostKind::Paper {
        check_paper_cost_gains(points.iter().chain(&checks))?;
    }
    if spec.output.as_ref().is_some_and(|o| o.min.is_some() || o.max.is_some()) {
        bail!(
            "[output] min/max: limits belong to the [actuator] (the controller's output u), not to the measured output"
        );
    }
    if let Some(a) = &spec.actuator {
        match (a.min, a.max) {
            (None, None) => {}
            (Some(lo), Some(hi)) if lo.is_finite() && hi.is_finite() && lo < hi => {}
            (Some(_), Some(_)) => bail!(
                "[actuator] min = {}, max = {}: need finite limits with min < max",
                a.min.unwrap_or(f64::NAN),
                a.max.unwrap_or(f64::NAN)
            ),
            _ => bail!("[actuator] has one of min and max: give both (the actuator's range, in its unit), or neither"),
        }
    }
    Ok(ProcessFile {
        name: spec.name,
        description: spec.description,
        scheduling: spec.scheduling,
        output: spec.output,
        actuator: spec.actuator,
        design: spec.design,
        points,
        checks,
    })
}

/// Checks one table of points (`point` or `check`) and the points against each other.
fn check_set(specs: &[PointSpec], table: &str) -> Result<Vec<OperatingPoint>> {
    let mut out: Vec<OperatingPoint> = Vec::new();
    for (i, spec) in specs.iter().enumerate() {
        let label = match &spec.name {
            Some(n) => format!("[[{table}]] {} ('{n}')", i + 1),
            None => format!("[[{table}]] {}", i + 1),
        };
        if let Some(name) = &spec.name {
            if name.trim().is_empty() || name.chars().any(char::is_control) {
                bail!(
                    "[[{table}]] {}: the name {name:?} is empty or holds a control character (a newline, a tab): give a \
                     plain one-line name (it names files, plots and the scenario)",
                    i + 1
                );
            }
        }
        let point = check_point(spec, i).map_err(|e| anyhow::anyhow!("{label}: {e:#}"))?;
        if let Some(prev) = out.iter().find(|p| p.name == point.name) {
            bail!(
                "{label}: the name '{}' is used twice; give each point its own name",
                prev.name
            );
        }
        if let (Some(at), Some(prev)) = (point.at, out.iter().find(|p| p.at.is_some() && p.at == point.at)) {
            bail!(
                "{label}: at = {at} is also the value of '{}'; each point needs its own value of the scheduling \
                 variable",
                prev.name
            );
        }
        if let Some(prev) = out.iter().find(|p| same_process(&p.process, &point.process)) {
            bail!(
                "{label}: the same process as '{}'; each point must be a different process",
                prev.name
            );
        }
        out.push(point);
    }
    let with_at = out.iter().filter(|p| p.at.is_some()).count();
    if with_at != 0 && with_at != out.len() {
        bail!(
            "[[{table}]]: {with_at} of {} points give `at`; give the scheduling variable for every point or for none",
            out.len()
        );
    }
    Ok(out)
}

/// The same process written twice (perhaps in two forms): equal delays and frequency
/// responses to rounding.
fn same_process(a: &Process, b: &Process) -> bool {
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-12);
    close(a.delay, b.delay)
        && [0.0, 0.03, 0.3, 3.0, 30.0].iter().all(|&w| {
            let (p, q) = (a.frequency_response(w), b.frequency_response(w));
            (p - q).norm() <= 1e-9 * p.norm().max(q.norm())
        })
}

fn finite(name: &str, values: &[f64]) -> Result<()> {
    for (i, v) in values.iter().enumerate() {
        if !v.is_finite() {
            let at = if values.len() > 1 {
                format!("{name}[{i}]")
            } else {
                name.to_string()
            };
            bail!("{at} = {v}: every number must be finite");
        }
    }
    Ok(())
}

fn check_point(spec: &PointSpec, index: usize) -> Result<OperatingPoint> {
    let forms: Vec<&str> = [
        ("num/den", spec.num.is_some() || spec.den.is_some()),
        (
            "zeros/poles/k",
            spec.zeros.is_some() || spec.poles.is_some() || spec.k.is_some(),
        ),
        (
            "gain/lags/leads",
            spec.gain.is_some() || spec.lags.is_some() || spec.leads.is_some(),
        ),
        ("fopdt", spec.fopdt.is_some()),
        ("soptd", spec.soptd.is_some()),
        ("bench", spec.bench.is_some()),
    ]
    .into_iter()
    .filter(|f| f.1)
    .map(|f| f.0)
    .collect();
    match forms.len() {
        0 => bail!("no model: give num/den, zeros/poles/k, gain/lags (and leads), fopdt, soptd or bench"),
        1 => {}
        _ => bail!("more than one model ({}): give exactly one", forms.join(", ")),
    }
    let delay = spec.delay.unwrap_or(0.0);
    finite("delay", &[delay])?;
    if delay < 0.0 {
        bail!("delay = {delay}: a delay cannot be negative");
    }
    if spec.delay.is_some() && matches!(forms[0], "fopdt" | "soptd" | "bench") {
        bail!(
            "delay goes with num/den, zeros/poles/k or gain/lags; {} carries its own",
            forms[0]
        );
    }
    if let Some(at) = spec.at {
        finite("at", &[at])?;
    }
    let (form, process) = match forms[0] {
        "num/den" => ("tf", from_coefficients(spec, delay)?),
        "zeros/poles/k" => ("zpk", from_zpk(spec, delay)?),
        "gain/lags/leads" => ("time constants", from_time_constants(spec, delay)?),
        "fopdt" => {
            let f = spec.fopdt.as_ref().expect("form");
            finite("fopdt", &[f.K, f.L, f.T])?;
            if f.T <= 0.0 {
                bail!("fopdt T = {}: the time constant must be > 0", f.T);
            }
            ("fopdt", soptd_process(f.K, f.L, f.T, 0.0)?)
        }
        "soptd" => {
            let s = spec.soptd.as_ref().expect("form");
            finite("soptd", &[s.K, s.L, s.tau1, s.tau2])?;
            ("soptd", soptd_process(s.K, s.L, s.tau1, s.tau2)?)
        }
        _ => {
            let text = spec.bench.as_deref().expect("form");
            let plant = Plant::parse(text).map_err(|e| anyhow::anyhow!("bench = '{text}': {e}"))?;
            ("bench", plant.process())
        }
    };
    check_gain(process.gain)?;
    let residence = process.lag_time() + process.delay;
    let (lo, hi) = RESIDENCE_RANGE;
    if process.lag_time() <= 0.0 {
        bail!(
            "the leads outweigh the lags: the delay-free part's residence time (sum of lags minus sum of leads) is {:.4} s, not positive, so the step response overshoots or starts the wrong way before it settles; the SOPTD template (two lags and a delay) cannot describe such a process in any time unit: check the leads (a lead larger than all the lags together is unusual for a process)",
            process.lag_time()
        );
    }
    if !(lo..=hi).contains(&residence) {
        bail!(
            "the residence time (lags + delay) is {residence:.4} s, outside the {lo}-{hi} s the design suits (it \
             tunes at the controller's 0.05 s sample step and fits over 0.01-100 rad/s): write the models in a \
             time unit that brings them into range"
        );
    }
    Ok(OperatingPoint {
        name: spec.name.clone().unwrap_or_else(|| format!("point {}", index + 1)),
        at: spec.at,
        form: form.to_string(),
        process,
    })
}

fn check_gain(gain: f64) -> Result<()> {
    if gain == 0.0 {
        bail!("the DC gain is 0 (a zero at s = 0): the process does not respond to a constant input");
    }
    Ok(())
}

/// Under eq. 8 the steady state alone costs `T / K^2` of the `u^2` term; far above the
/// divergence penalty that J cannot rank loops, and long before, it makes the optimum a
/// controller that does not control (the steam heater with K = 0.04 degC/%: 23 000 against
/// some 570 for no control at all).
fn check_paper_cost_gains<'a>(points: impl Iterator<Item = &'a OperatingPoint>) -> Result<()> {
    const MAX_STEADY_STATE_COST: f64 = 1e6;
    for p in points {
        let horizon = 10.0 * (p.process.lag_time() + p.process.delay);
        let steady = horizon / (p.process.gain * p.process.gain);
        if steady > MAX_STEADY_STATE_COST {
            bail!(
                "'{}': with cost = \"paper\" (eq. 8's u^2) the steady state alone costs T/K^2 = {steady:.3e} at K = {}, \
                 more than {MAX_STEADY_STATE_COST:e}: the optimum would not control. Use cost = \"normalized\" (the \
                 default), or write u in a unit that brings K near 1",
                p.name,
                p.process.gain
            );
        }
    }
    Ok(())
}

fn soptd_process(k: f64, l: f64, tau1: f64, tau2: f64) -> Result<Process> {
    check_gain(k)?;
    let m = SoptdModel { k, l, tau1, tau2 };
    Ok(Plant::soptd(m)?.process())
}

/// Poles must lie in the open left half plane.
fn check_poles(poles: &[Complex<f64>]) -> Result<()> {
    for &p in poles {
        if p.norm() == 0.0 {
            bail!(
                "pole at s = 0: the process is integrating; the paper's method (eq. 1's SOPTD template, eq. 8's \
                 unit-step loop) assumes a stable process"
            );
        }
        if p.re >= 0.0 {
            bail!(
                "pole at {} is unstable (Re >= 0); the paper's method assumes a stable process",
                format_root(p)
            );
        }
    }
    Ok(())
}

fn check_proper(zeros: usize, poles: usize) -> Result<()> {
    if zeros > poles {
        bail!("improper: the numerator has degree {zeros}, above the denominator's {poles}; a process's numerator degree must be lower");
    }
    if zeros == poles {
        bail!(
            "not strictly proper: numerator and denominator both have degree {poles}, a direct feedthrough that the \
             SOPTD template (and the plant FMU, whose y does not depend on u within a step) cannot have"
        );
    }
    Ok(())
}

fn from_coefficients(spec: &PointSpec, delay: f64) -> Result<Process> {
    let (Some(num), Some(den)) = (&spec.num, &spec.den) else {
        bail!("num/den: give both, as descending coefficients (den = [2, 3, 1] is 2 s^2 + 3 s + 1)");
    };
    finite("num", num)?;
    finite("den", den)?;
    let strip = |c: &[f64]| -> Vec<f64> { c.iter().copied().skip_while(|&v| v == 0.0).collect() };
    let (num, den) = (strip(num), strip(den));
    if den.is_empty() {
        bail!("den is zero: give the denominator's coefficients, highest power first");
    }
    if num.is_empty() {
        bail!("num is zero: the DC gain is 0, the process does not respond to its input");
    }
    check_proper(num.len() - 1, den.len() - 1)?;
    let (den_factors, poles_at_zero) = transfer::factor(&den);
    if poles_at_zero > 0 {
        check_poles(&[Complex::new(0.0, 0.0)])?;
    }
    check_poles(&den_factors.iter().flat_map(Factor::roots).collect::<Vec<_>>())?;
    let (num_factors, zeros_at_zero) = transfer::factor(&num);
    if zeros_at_zero > 0 {
        check_gain(0.0)?;
    }
    Ok(Process {
        gain: num[num.len() - 1] / den[den.len() - 1],
        numerator: num_factors,
        denominator: den_factors,
        delay,
    })
}

/// Roots of a zpk list, each complex pair once (Im > 0) and counted twice.
fn zpk_roots(name: &str, roots: &[Root]) -> Result<(Vec<Complex<f64>>, usize)> {
    // MATLAB's zpk lists both members of a pair; here each pair is written once and its
    // conjugate implied, so a list with both would double the pair.
    for (i, r) in roots.iter().enumerate() {
        if let Root::Pair([re, im]) = *r {
            if im != 0.0 {
                if let Some(j) = roots[i + 1..]
                    .iter()
                    .position(|q| matches!(*q, Root::Pair([r2, i2]) if r2 == re && i2 == -im))
                {
                    bail!(
                        "{name}[{i}] and {name}[{}] are the two members of the complex pair {re} ± {}i: write each pair once, as [{re}, {}] (its conjugate is implied)",
                        i + 1 + j,
                        im.abs(),
                        im.abs()
                    );
                }
            }
        }
    }
    let mut out = Vec::new();
    let mut degree = 0;
    for (i, r) in roots.iter().enumerate() {
        match *r {
            Root::Real(v) => {
                finite(&format!("{name}[{i}]"), &[v])?;
                out.push(Complex::new(v, 0.0));
                degree += 1;
            }
            Root::Pair([re, im]) => {
                finite(&format!("{name}[{i}]"), &[re, im])?;
                out.push(Complex::new(re, im.abs()));
                degree += if im == 0.0 { 1 } else { 2 };
            }
        }
    }
    Ok((out, degree))
}

fn from_zpk(spec: &PointSpec, delay: f64) -> Result<Process> {
    let (Some(poles), Some(k)) = (&spec.poles, spec.k) else {
        bail!("zeros/poles/k: give poles and k (zeros may be left out): k (s - z1).../((s - p1)...), as MATLAB's zpk");
    };
    finite("k", &[k])?;
    let (poles, n_poles) = zpk_roots("poles", poles)?;
    let (zeros, n_zeros) = zpk_roots("zeros", spec.zeros.as_deref().unwrap_or_default())?;
    check_proper(n_zeros, n_poles)?;
    check_poles(&poles)?;
    if zeros.iter().any(|z| z.norm() == 0.0) || k == 0.0 {
        check_gain(0.0)?;
    }
    // k prod (s - z) / prod (s - p) at s = 0, a complex pair contributing |r|^2.
    let at_zero = |r: &[Complex<f64>]| -> f64 {
        r.iter()
            .map(|z| if z.im == 0.0 { -z.re } else { z.norm_sqr() })
            .product()
    };
    let factors = |r: &[Complex<f64>]| -> Vec<Factor> { r.iter().filter_map(|&z| Factor::from_root(z)).collect() };
    Ok(Process {
        gain: k * at_zero(&zeros) / at_zero(&poles),
        numerator: factors(&zeros),
        denominator: factors(&poles),
        delay,
    })
}

fn from_time_constants(spec: &PointSpec, delay: f64) -> Result<Process> {
    let (Some(gain), Some(lags)) = (spec.gain, &spec.lags) else {
        bail!("gain/lags: give gain and lags (leads may be left out): gain prod(T s + 1) / prod(tau s + 1)");
    };
    finite("gain", &[gain])?;
    finite("lags", lags)?;
    let leads = spec.leads.clone().unwrap_or_default();
    finite("leads", &leads)?;
    for (i, &t) in lags.iter().enumerate() {
        if t < 0.0 {
            check_poles(&[Complex::new(-1.0 / t, 0.0)])?;
        }
        if t == 0.0 {
            bail!("lags[{i}] = 0: a lag needs a time constant > 0 (leave it out)");
        }
    }
    if let Some(i) = leads.iter().position(|&t| t == 0.0) {
        bail!("leads[{i}] = 0: a lead needs a nonzero time constant (leave it out)");
    }
    check_proper(leads.len(), lags.len())?;
    Ok(Process {
        gain,
        numerator: leads.into_iter().map(Factor::Lag).collect(),
        denominator: lags.iter().copied().map(Factor::Lag).collect(),
        delay,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(points: &str) -> String {
        format!("name = \"t\"\n{points}")
    }

    fn six(extra: &str) -> String {
        let mut s = String::from("name = \"t\"\n");
        for i in 1..=5 {
            s.push_str(&format!("[[point]]\ngain = 3\nlags = [{}, 1]\ndelay = 0.5\n", 2 + i));
        }
        s.push_str("[[point]]\n");
        s.push_str(extra);
        s
    }

    #[test]
    fn whole_file_defects_are_refused_with_what_to_fix() {
        // The same `at` twice.
        let mut text = String::from("name = \"t\"\n");
        for i in 1..=6 {
            text.push_str(&format!(
                "[[point]]\nat = {}\ngain = 3\nlags = [{}, 1]\n",
                i.min(5),
                2 + i
            ));
        }
        assert!(error(&text).contains("at = 5 is also the value of"), "{}", error(&text));
        // A gain whose steady state swamps eq. 8.
        let mut text = String::from("name = \"t\"\n[design]\ncost = \"paper\"\n");
        for i in 1..=6 {
            text.push_str(&format!("[[point]]\ngain = 1e-12\nlags = [{}, 1]\n", 2 + i));
        }
        assert!(
            error(&text).contains("the optimum would not control"),
            "{}",
            error(&text)
        );
        // The same file with the default cost is fine, and so is a direct-acting one.
        assert!(parse(&text.replace("cost = \"paper\"", "")).is_ok());
        assert!(parse(&text.replace("cost = \"paper\"", "").replace("1e-12", "-2")).is_ok());
    }

    fn error(text: &str) -> String {
        format!("{:#}", parse(text).unwrap_err())
    }

    #[test]
    fn every_form_gives_the_same_process() {
        // 2 e^{-0.5 s} / ((3 s + 1)(s + 1)) in every form.
        let forms = [
            "num = [2]\nden = [3, 4, 1]\ndelay = 0.5",
            "zeros = []\npoles = [-1, -0.3333333333333333]\nk = 0.6666666666666666\ndelay = 0.5",
            "gain = 2\nlags = [3, 1]\ndelay = 0.5",
            "soptd = { K = 2, L = 0.5, tau1 = 3, tau2 = 1 }",
        ];
        let reference = Plant::soptd(SoptdModel {
            k: 2.0,
            l: 0.5,
            tau1: 3.0,
            tau2: 1.0,
        })
        .unwrap()
        .process();
        for f in forms {
            let p = parse(&six(f)).unwrap();
            let got = &p.points[5].process;
            for w in [0.01, 0.3, 1.0, 10.0] {
                let (a, b) = (got.frequency_response(w), reference.frequency_response(w));
                assert!((a - b).norm() < 1e-12, "{f}: {a} vs {b}");
            }
        }
    }

    #[test]
    fn bad_points_say_what_to_fix() {
        let cases = [
            ("num = [1, 0, 0]\nden = [1, 1]", "improper"),
            ("num = [1, 1]\nden = [1, 1]", "not strictly proper"),
            ("num = [1]\nden = [1, -1]", "pole at s = 1 is unstable"),
            (
                "num = [1]\nden = [1, 2, 0]",
                "pole at s = 0: the process is integrating",
            ),
            ("poles = [[0.5, 2]]\nk = 1", "pole at s = 0.5 ± 2i is unstable"),
            ("gain = 1\nlags = [-2]", "pole at s = 0.5 is unstable"),
            (
                "gain = 1\nlags = [2]\ndelay = -1",
                "delay = -1: a delay cannot be negative",
            ),
            ("gain = 0\nlags = [2]", "the DC gain is 0"),
            ("num = [1, 0]\nden = [1, 2, 1]", "the DC gain is 0"),
            ("gain = nan\nlags = [2]", "gain = NaN: every number must be finite"),
            ("gain = 1\nlags = [2, nan]", "lags[1] = NaN"),
            ("gain = 1\nlags = [2]\ncolour = 3", "unknown field `colour`"),
            ("gain = 1\nlags = [2]\nnum = [1]\nden = [1, 1]", "more than one model"),
            ("name = 'x'", "no model"),
            ("bench = 'P9:1'", "unknown process family"),
            (
                "gain = -2\nlags = [2]",
                "one controller action cannot serve a process whose gain changes sign",
            ),
            (
                "zeros = []\npoles = [[-1, 2], [-1, -2], -3]\nk = 5",
                "poles[0] and poles[1] are the two members of the complex pair -1 ± 2i",
            ),
            ("name = \"a\\nb\"\ngain = 1\nlags = [2]", "holds a control character"),
            (
                "gain = 1\nlags = [2, 1]\nleads = [9]\ndelay = 1",
                "the leads outweigh the lags",
            ),
            ("gain = 1\nlags = [200]", "outside the 0.5-60 s"),
            ("gain = 3\nlags = [3, 1]\ndelay = 0.5", "the same process as 'point 1'"),
            (
                "num = [3]\nden = [3, 4, 1]\ndelay = 0.5",
                "the same process as 'point 1'",
            ),
        ];
        for (extra, message) in cases {
            let e = error(&six(extra));
            assert!(e.contains(message), "{extra}: {e}");
            if !extra.contains("colour") && !extra.contains("gain = -2") {
                assert!(e.contains("[[point]] 6"), "the point is named: {e}");
            }
        }
        assert!(error(&file("[[point]]\ngain = 1\nlags = [2]\n")).contains("at least 6"));
        assert!(error("name = 't'\nsize = 3\n").contains("unknown field `size`"));
    }

    #[test]
    fn duplicate_names_and_partial_scheduling_values_are_refused() {
        let mut s = String::from("name = \"t\"\n");
        for i in 1..=6 {
            s.push_str(&format!("[[point]]\nname = \"a\"\ngain = 2\nlags = [{}, 1]\n", 2 + i));
        }
        assert!(error(&s).contains("the name 'a' is used twice"));
        let e = error(&six("gain = 1\nlags = [9]\nat = 3"));
        assert!(e.contains("1 of 6 points give `at`"), "{e}");
    }
}
