//! The design's report: `report.md` for people, `report.json` for programs. Tables of the
//! points, their reductions and GA optima with the margins on the full process, the map's
//! cross-validation, the check points against the generalization targets, the scenario.

use super::{CheckResult, ControllerCheck, Design, ScenarioOutcome, OWN_POINT_RATIO, TRACKING_TOLERANCE};
use crate::out::trimmed as num;
use anyhow::Result;
use serde::Serialize;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// The scheduling issue's generalization targets for J_scheduled / J_GA off the training
/// points (the ones `tests/scheduling.rs` asserts on the test bench).
#[derive(Clone, Copy, Debug, Serialize)]
pub struct Targets {
    pub median: f64,
    pub p95: f64,
    pub max_in_domain: f64,
}

pub const TARGETS: Targets = Targets {
    median: 1.005,
    p95: 1.02,
    max_in_domain: 1.05,
};

/// The check points' J ratios for one controller, against the targets.
#[derive(Clone, Debug, Serialize)]
pub struct Quality {
    pub checks: usize,
    pub median: f64,
    pub p95: f64,
    pub max: f64,
    pub max_in_domain: f64,
    pub in_domain: usize,
    pub fallbacks: usize,
    pub unstable: usize,
    /// Loops whose final error exceeds `TRACKING_TOLERANCE`.
    pub untracked: usize,
    pub meets_targets: bool,
}

pub fn quality(checks: &[CheckResult], fractional: bool) -> Option<Quality> {
    if checks.is_empty() {
        return None;
    }
    let pick = |c: &CheckResult| -> ControllerCheck {
        if fractional {
            c.fopid.clone()
        } else {
            c.pid.clone()
        }
    };
    let all: Vec<ControllerCheck> = checks.iter().map(pick).collect();
    let mut ratios: Vec<f64> = all.iter().map(|c| c.ratio).collect();
    ratios.sort_by(f64::total_cmp);
    let at = |q: f64| ratios[((ratios.len() - 1) as f64 * q).round() as usize];
    let max_in_domain = all
        .iter()
        .filter(|c| c.in_domain)
        .map(|c| c.ratio)
        .fold(f64::NAN, f64::max);
    let unstable = all.iter().filter(|c| c.diverged).count();
    let untracked = all.iter().filter(|c| !c.tracks).count();
    let (median, p95) = (at(0.5), at(0.95));
    Some(Quality {
        checks: all.len(),
        median,
        p95,
        max: ratios[ratios.len() - 1],
        max_in_domain,
        in_domain: all.iter().filter(|c| c.in_domain).count(),
        fallbacks: all
            .iter()
            .filter(|c| c.source != controller_science::schedule::Source::Network)
            .count(),
        unstable,
        untracked,
        meets_targets: unstable == 0
            && untracked == 0
            && median <= TARGETS.median
            && p95 <= TARGETS.p95
            && (max_in_domain.is_nan() || max_in_domain <= TARGETS.max_in_domain),
    })
}

/// The map at its own design points, for one controller.
#[derive(Clone, Debug, Serialize)]
pub struct OwnPoints {
    pub points: usize,
    pub max_ratio: f64,
    pub fallbacks: usize,
    pub untracked: usize,
    pub unstable: usize,
    /// Every point within `OWN_POINT_RATIO`, no fallback, tracking and stable.
    pub reproduces: bool,
}

pub fn own_points(design: &Design, fractional: bool) -> OwnPoints {
    let all: Vec<&ControllerCheck> = design
        .points
        .iter()
        .map(|p| if fractional { &p.fopid_map } else { &p.pid_map })
        .collect();
    let max_ratio = all.iter().map(|c| c.ratio).fold(f64::NAN, f64::max);
    let fallbacks = all
        .iter()
        .filter(|c| c.source != controller_science::schedule::Source::Network)
        .count();
    let untracked = all.iter().filter(|c| !c.tracks).count();
    let unstable = all.iter().filter(|c| c.diverged).count();
    OwnPoints {
        points: all.len(),
        max_ratio,
        fallbacks,
        untracked,
        unstable,
        reproduces: max_ratio <= OWN_POINT_RATIO && fallbacks == 0 && untracked == 0 && unstable == 0,
    }
}

/// The design points whose leave-one-out loop diverged, by name, for one controller.
pub fn loo_diverged(design: &Design, fractional: bool) -> Vec<String> {
    let fit = if fractional { &design.map.fopid } else { &design.map.pid };
    fit.leave_one_out
        .iter()
        .zip(&design.points)
        .filter(|(l, _)| l.ratio >= crate::mapfit::DIVERGED_RATIO)
        .map(|(_, p)| p.point.name.clone())
        .collect()
}

/// Everything wrong with a design, one line each: a loop that diverges, is unstable or does
/// not hold its set-point (tuned, scheduled at a design point, scheduled at a check point,
/// or in the scenario run), and a map that does not reproduce its own points. Empty for a
/// good design; otherwise `fopid design` exits with status 3. The same list heads
/// report.md and is `problems` in report.json.
pub fn problems(design: &Design, scenario: Option<&ScenarioOutcome>) -> Vec<String> {
    let mut out = Vec::new();
    let untracked = |e: f64| {
        if e.is_nan() {
            "diverges".to_string()
        } else {
            format!(
                "final error {:.2} % of the step at the horizon (limit {} %)",
                100.0 * e,
                100.0 * TRACKING_TOLERANCE
            )
        }
    };
    for p in &design.points {
        let name = &p.point.name;
        for (what, c, full) in [("PID", p.tuned.pid, p.pid), ("FOPID", p.tuned.fopid, p.fopid)] {
            if c.diverged() || !full.check.stable || !full.j_full.is_finite() {
                out.push(format!("{name}: the tuned {what} is unstable on the full process"));
            } else if !full.tracks {
                out.push(format!(
                    "{name}: the tuned {what} does not track: {}",
                    untracked(full.final_error)
                ));
            }
        }
        for (what, k) in [("PID", &p.pid_map), ("FOPID", &p.fopid_map)] {
            if k.diverged {
                out.push(format!("{name}: the scheduled {what} is unstable on the full process"));
            } else if !k.tracks {
                out.push(format!(
                    "{name}: the scheduled {what} does not track: {}",
                    untracked(k.final_error)
                ));
            }
        }
    }
    for fractional in [false, true] {
        let what = if fractional { "FOPID" } else { "PID" };
        let o = own_points(design, fractional);
        if o.max_ratio > OWN_POINT_RATIO || o.fallbacks > 0 {
            out.push(format!(
                "the {what} map does not reproduce its own design points: J / J_GA up to {} (limit {OWN_POINT_RATIO}), {} fallback(s); the map cannot fit these points (see report.md, 'The map at its design points')",
                num(o.max_ratio),
                o.fallbacks
            ));
        }
    }
    for c in &design.checks {
        let name = &c.point.name;
        for (what, k) in [("PID", &c.pid), ("FOPID", &c.fopid)] {
            if k.diverged {
                out.push(format!(
                    "check {name}: the scheduled {what} is unstable on the full process"
                ));
            } else if !k.tracks {
                out.push(format!(
                    "check {name}: the scheduled {what} does not track: {}",
                    untracked(k.final_error)
                ));
            }
        }
    }
    if let Some(sc) = scenario {
        if sc.diverged > 0 {
            out.push(format!("{} scenario run(s) diverged", sc.diverged));
        }
    }
    out
}

/// A name in a Markdown table cell: `|` escaped (control characters are refused when the
/// file is read).
fn cell(name: &str) -> String {
    name.replace('\\', "\\\\").replace('|', "\\|")
}

#[derive(Serialize)]
struct ReportJson<'a> {
    design: &'a Design,
    /// What `problems` found; empty for a good design (exit status 0).
    problems: Vec<String>,
    targets: Targets,
    pid_own_points: OwnPoints,
    fopid_own_points: OwnPoints,
    pid_quality: Option<Quality>,
    fopid_quality: Option<Quality>,
    scenario: Option<&'a ScenarioOutcome>,
}

fn margins(c: &controller_science::supervisor::LoopCheck) -> String {
    if !c.stable {
        return "unstable | - | -".into();
    }
    format!("{} | {} | {}", num(c.gain_margin), num(c.phase_margin), num(c.ms))
}

fn at(v: Option<f64>) -> String {
    v.map_or("-".into(), num)
}

fn final_error_cell(e: f64, tracks: bool) -> String {
    if e.is_nan() {
        "DIVERGED".into()
    } else if tracks {
        format!("{:.2e}", e)
    } else {
        format!("{:.2e} NO TRACKING", e)
    }
}

/// The best fixed PID: one controller for all the design points, each point's J over its
/// own optimum's and its margins on the full process.
fn fixed_section(s: &mut String, design: &Design) {
    let f = &design.fixed_pid;
    let q = f.params;
    let _ = writeln!(
        s,
        "## The best fixed PID\n\nOne PID for every design point, the baseline a scheduled controller has to beat: \
         the GA and Nelder-Mead minimize the largest J / J* over the points (J* the point's own PID optimum, both on \
         the full process), with the supervisor's requirements (stable, GM >= 2, PM >= 29 deg, Ms <= 2) at every \
         point. Kp {}, Ki {}, Kd {}: worst J / J* {}, requirements {}.\n",
        num(q.kp),
        num(q.ki),
        num(q.kd),
        num(f.worst_ratio),
        if f.meets_requirements {
            "met at every point"
        } else {
            "NOT met at every point"
        }
    );
    let _ = writeln!(s, "| # | point | J / J* | GM | PM | Ms |");
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for (i, ((p, r), c)) in design.points.iter().zip(&f.ratios).zip(&f.checks).enumerate() {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            i + 1,
            cell(&p.point.name),
            num(*r),
            margins(c)
        );
    }
    let _ = writeln!(s);
}

/// The Markdown report.
pub fn markdown(design: &Design, scenario: Option<&ScenarioOutcome>) -> String {
    let mut s = String::new();
    let var = design.scheduling.as_ref().map_or("at".to_string(), |v| {
        if v.unit.is_empty() {
            cell(&v.name)
        } else {
            cell(&format!("{} ({})", v.name, v.unit))
        }
    });
    let cost = match design.cost {
        controller_science::tuning::CostKind::Normalized => {
            "the normalized cost (ITAE + the integral of (K u)^2 of a unit set-point step, `[design] cost = \"normalized\"`)"
        }
        controller_science::tuning::CostKind::Paper => "eq. 8 (ITAE + ISCO of a unit set-point step, `[design] cost = \"paper\"`)",
    };
    let _ = writeln!(s, "# Design report: {}\n", design.name);
    if !design.description.is_empty() {
        let _ = writeln!(s, "{}\n", design.description.trim());
    }
    let problems = problems(design, scenario);
    if problems.is_empty() {
        let _ = writeln!(
            s,
            "**Verdict: no problem found.** Every tuned and scheduled loop is stable and holds its set-point on \
             the full process (final error within {} % of the step at the horizon), and the map reproduces its own \
             design points (J within {OWN_POINT_RATIO} of the GA's, no fallback).\n",
            100.0 * TRACKING_TOLERANCE
        );
    } else {
        let _ = writeln!(
            s,
            "**Verdict: {} problem(s); `fopid design` exits with status 3.**\n",
            problems.len()
        );
        for p in &problems {
            let _ = writeln!(s, "- {}", cell(p));
        }
        let _ = writeln!(s);
    }
    let _ = writeln!(
        s,
        "{} operating points, {} check points; seed {}, controller sample step h = {} s. J is {cost}. GM, PM \
         (deg) and Ms are those of the loop as it runs, sampled with the hold, on the **full** process; the \
         final error is |r - y| at the horizon of that loop (a loop that does not hold its set-point is flagged).\n",
        design.points.len(),
        design.checks.len(),
        design.seed,
        num(design.h)
    );
    if design.action < 0.0 {
        let _ = writeln!(
            s,
            "The process gains are negative (direct acting): the controllers have negative gains, and the \
             controller FMU runs with `action = -1` and positive gains.\n"
        );
    }
    let _ = writeln!(s, "## Operating points and their SOPTD models (eq. 1)\n");
    let _ = writeln!(
        s,
        "| # | name | {var} | model | K | L | tau1 | tau2 | J_nyquist | step error |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for (i, p) in design.points.iter().enumerate() {
        let m = p.reduced.model;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            i + 1,
            cell(&p.point.name),
            at(p.point.at),
            p.point.form,
            num(m.k),
            num(m.l),
            num(m.tau1),
            num(m.tau2),
            num(p.reduced.j_nyquist),
            num(p.reduced.step_error)
        );
    }
    let _ = writeln!(s, "\n## GA optima and their loops on the full process\n");
    let _ = writeln!(
        s,
        "| # | controller | Kp | Ki | Kd | lambda | mu | J (SOPTD) | J (full) | final error | GM | PM | Ms |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (i, p) in design.points.iter().enumerate() {
        for (name, c, full) in [("PID", p.tuned.pid, p.pid), ("FOPID", p.tuned.fopid, p.fopid)] {
            let q = c.params;
            let _ = writeln!(
                s,
                "| {} | {name} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                i + 1,
                num(q.kp),
                num(q.ki),
                num(q.kd),
                num(q.lambda),
                num(q.mu),
                num(c.cost.j),
                num(full.j_full),
                final_error_cell(full.final_error, full.tracks),
                margins(&full.check)
            );
        }
    }
    let _ = writeln!(s, "\n## The scheduling map\n");
    let r = &design.scheduler.maps.requirements;
    for (fractional, name, f) in [(false, "PID", &design.map.pid), (true, "FOPID", &design.map.fopid)] {
        let mut loo: Vec<f64> = f.leave_one_out.iter().map(|l| l.ratio).collect();
        loo.sort_by(f64::total_cmp);
        let diverged = loo_diverged(design, fractional);
        let _ = writeln!(
            s,
            "- {name}: spread {}, ridge {:e} (leave-one-out cross-validation on J{}); leave-one-out J / J_GA \
             median {}, max {} over {} points{}.",
            num(f.chosen.spread),
            f.chosen.ridge,
            if f.widenings > 0 {
                format!(
                    ", {} candidates: the grid was widened {} time(s) because its best sat on an edge",
                    f.candidates.len(),
                    f.widenings
                )
            } else {
                String::new()
            },
            num(loo[loo.len() / 2]),
            num(loo[loo.len() - 1]),
            loo.len(),
            if diverged.is_empty() {
                String::new()
            } else {
                format!(
                    "; the loop **diverged** at {} of them when that point was left out ({}; counted as ratio {})",
                    diverged.len(),
                    diverged.iter().map(|n| cell(n)).collect::<Vec<_>>().join(", "),
                    crate::mapfit::DIVERGED_RATIO
                )
            }
        );
    }
    let _ = writeln!(
        s,
        "- Supervisor requirements: Ms <= {}, GM >= {}, PM >= {} deg.\n",
        num(r.ms_max),
        num(r.gain_margin_min),
        num(r.phase_margin_min)
    );
    let _ = writeln!(s, "## The map at its design points\n");
    let _ = writeln!(
        s,
        "What the map and the supervisor schedule at each design point (the FMU's decision for the point's \
         SOPTD model), on the full process, over the GA optimum it was trained on. A map that does not come \
         within {OWN_POINT_RATIO} of its own points, or falls back at one, cannot fit them (add points or \
         check the GA optima for outliers).\n"
    );
    let _ = writeln!(
        s,
        "| # | name | controller | source | J / J_GA | final error | GM | PM | Ms |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for (i, p) in design.points.iter().enumerate() {
        for (name, k) in [("PID", &p.pid_map), ("FOPID", &p.fopid_map)] {
            let _ = writeln!(
                s,
                "| {} | {} | {name} | {:?} | {}{} | {} | {} |",
                i + 1,
                cell(&p.point.name),
                k.source,
                num(k.ratio),
                if k.diverged { " DIVERGED" } else { "" },
                final_error_cell(k.final_error, k.tracks),
                margins(&k.check)
            );
        }
    }
    let _ = writeln!(s);
    for (name, o) in [("PID", own_points(design, false)), ("FOPID", own_points(design, true))] {
        let _ = writeln!(
            s,
            "- {name}: J / J_GA max {} over {} points, {} fallbacks, {} not tracking, {} unstable: **{}**.",
            num(o.max_ratio),
            o.points,
            o.fallbacks,
            o.untracked,
            o.unstable,
            if o.reproduces {
                "reproduces its points"
            } else {
                "DOES NOT reproduce its points"
            }
        );
    }
    let _ = writeln!(s, "\n## Off the design points: the check points\n");
    if design.checks.is_empty() {
        let _ = writeln!(
            s,
            "The file has no `[[check]]` points, so the map is judged only by leave-one-out above. Add \
             operating points between the design points as `[[check]]` to judge it there.\n"
        );
    } else {
        let _ = writeln!(
            s,
            "Each check point is reduced and GA-tuned like a design point, but left out of the map. J / J_opt is \
             J of the scheduled controller (map + supervisor, as the FMU runs it) over J of the optimum on the \
             full process (Nelder-Mead on the full process from the GA's SOPTD optimum and from the scheduled \
             controller); J_GA / J_opt is the SOPTD optimum's own ratio, what the reduction costs. The margins \
             are the scheduled loop's.\n"
        );
        let _ = writeln!(
            s,
            "| name | {var} | controller | in domain | source | J / J_opt | J_GA / J_opt | final error | GM | PM | Ms |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|");
        for c in &design.checks {
            for (name, k) in [("PID", &c.pid), ("FOPID", &c.fopid)] {
                let _ = writeln!(
                    s,
                    "| {} | {} | {name} | {} | {:?} | {}{} | {} | {} | {} |",
                    cell(&c.point.name),
                    at(c.point.at),
                    k.in_domain,
                    k.source,
                    num(k.ratio),
                    if k.diverged { " DIVERGED" } else { "" },
                    num(k.j_ga_full / k.j_opt_full.unwrap_or(f64::NAN)),
                    final_error_cell(k.final_error, k.tracks),
                    margins(&k.check)
                );
            }
        }
        let _ = writeln!(
            s,
            "\nTargets for J / J_opt (the scheduling issue's, as on the test bench): median <= {}, p95 <= {}, max \
             inside the domain <= {}, no unstable loop, every loop tracking.\n",
            TARGETS.median, TARGETS.p95, TARGETS.max_in_domain
        );
        for (name, q) in [
            ("PID", quality(&design.checks, false)),
            ("FOPID", quality(&design.checks, true)),
        ] {
            if let Some(q) = q {
                let _ = writeln!(
                    s,
                    "- {name}: median {}, p95 {}, max {} (inside the domain {} of {}), {} fallbacks, {} unstable, \
                     {} not tracking: **{}**.",
                    num(q.median),
                    num(q.p95),
                    num(q.max),
                    q.in_domain,
                    q.checks,
                    q.fallbacks,
                    q.unstable,
                    q.untracked,
                    if q.meets_targets {
                        "meets the targets"
                    } else {
                        "MISSES the targets"
                    }
                );
            }
        }
        let _ = writeln!(s);
    }
    fixed_section(&mut s, design);
    let _ = writeln!(s, "## Scenario\n");
    match scenario {
        Some(sc) => {
            let _ = writeln!(
                s,
                "`scenario.toml` run by the master with the packaged FMUs (PID against FOPID, seed {}): {} \
                 diverged, {} stopped.\n\n```\n{}```\n",
                design.seed, sc.diverged, sc.stopped, sc.summary
            );
        }
        None => {
            let _ = writeln!(s, "Not run (`--no-package`).\n");
        }
    }
    let _ = writeln!(
        s,
        "## Figures\n\n- `figures/schedule.svg`: controller parameters against {var}, the GA optima and the map \
         between them\n- `figures/steps.svg`: step responses of the full processes and of their SOPTD \
         models\n- `scenario/scenario.svg`: the scenario's plots (with the FMUs)"
    );
    s
}

/// Writes `report.md` and `report.json` into `out`.
pub fn write(design: &Design, scenario: Option<&ScenarioOutcome>, out: &Path) -> Result<Vec<PathBuf>> {
    let md = out.join("report.md");
    std::fs::write(&md, markdown(design, scenario))?;
    let json = out.join("report.json");
    crate::pipeline::write_json(
        &json,
        &ReportJson {
            design,
            problems: problems(design, scenario),
            targets: TARGETS,
            pid_own_points: own_points(design, false),
            fopid_own_points: own_points(design, true),
            pid_quality: quality(&design.checks, false),
            fopid_quality: quality(&design.checks, true),
            scenario,
        },
    )?;
    Ok(vec![md, json])
}
