//! The design's report: `report.md` for people, `report.json` for programs. Tables of the
//! points, their reductions and GA optima with the margins on the full process, the map's
//! cross-validation, the check points against the generalization targets, the scenario.

use super::{CheckResult, ControllerCheck, Design, ScenarioOutcome};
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
            .filter(|c| c.source != fmu_controller::schedule::Source::Network)
            .count(),
        unstable,
        meets_targets: unstable == 0
            && median <= TARGETS.median
            && p95 <= TARGETS.p95
            && (max_in_domain.is_nan() || max_in_domain <= TARGETS.max_in_domain),
    })
}

#[derive(Serialize)]
struct ReportJson<'a> {
    design: &'a Design,
    targets: Targets,
    pid_quality: Option<Quality>,
    fopid_quality: Option<Quality>,
    scenario: Option<&'a ScenarioOutcome>,
}

fn margins(c: &fmu_controller::supervisor::LoopCheck) -> String {
    if !c.stable {
        return "unstable | - | -".into();
    }
    format!("{} | {} | {}", num(c.gain_margin), num(c.phase_margin), num(c.ms))
}

fn at(v: Option<f64>) -> String {
    v.map_or("-".into(), num)
}

/// The Markdown report.
pub fn markdown(design: &Design, scenario: Option<&ScenarioOutcome>) -> String {
    let mut s = String::new();
    let var = design.scheduling.as_ref().map_or("at".to_string(), |v| {
        if v.unit.is_empty() {
            v.name.clone()
        } else {
            format!("{} ({})", v.name, v.unit)
        }
    });
    let _ = writeln!(s, "# Design report: {}\n", design.name);
    if !design.description.is_empty() {
        let _ = writeln!(s, "{}\n", design.description.trim());
    }
    let _ = writeln!(
        s,
        "{} operating points, {} check points; seed {}, controller sample step h = {} s. J is eq. 8 \
         (ITAE + ISCO of a unit set-point step). GM, PM (deg) and Ms are the loop's on the **full** process, \
         with the sample-and-hold's h/2 delay.\n",
        design.points.len(),
        design.checks.len(),
        design.seed,
        num(design.h)
    );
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
            p.point.name,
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
    let _ = writeln!(s, "\n## GA optima (eq. 8) and their loops on the full process\n");
    let _ = writeln!(
        s,
        "| # | controller | Kp | Ki | Kd | lambda | mu | J (SOPTD) | J (full) | GM | PM | Ms |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for (i, p) in design.points.iter().enumerate() {
        for (name, c, full) in [("PID", p.tuned.pid, p.pid), ("FOPID", p.tuned.fopid, p.fopid)] {
            let q = c.params;
            let _ = writeln!(
                s,
                "| {} | {name} | {} | {} | {} | {} | {} | {} | {} | {} |",
                i + 1,
                num(q.kp),
                num(q.ki),
                num(q.kd),
                num(q.lambda),
                num(q.mu),
                num(c.cost.j),
                num(full.j_full),
                margins(&full.check)
            );
        }
    }
    let _ = writeln!(s, "\n## The scheduling map\n");
    let r = &design.scheduler.maps.requirements;
    for (name, f) in [("PID", &design.map.pid), ("FOPID", &design.map.fopid)] {
        let mut loo: Vec<f64> = f.leave_one_out.iter().map(|l| l.ratio).collect();
        loo.sort_by(f64::total_cmp);
        let _ = writeln!(
            s,
            "- {name}: spread {}, ridge {:e} (leave-one-out cross-validation on J); leave-one-out J / J_GA \
             median {}, max {} over {} points.",
            f.chosen.spread,
            f.chosen.ridge,
            num(loo[loo.len() / 2]),
            num(loo[loo.len() - 1]),
            loo.len()
        );
    }
    let _ = writeln!(
        s,
        "- Supervisor requirements (from the GA optima, 10 % to spare): Ms <= {}, GM >= {}, PM >= {} deg.\n",
        num(r.ms_max),
        num(r.gain_margin_min),
        num(r.phase_margin_min)
    );
    let _ = writeln!(s, "## Off the design points: the check points\n");
    if design.checks.is_empty() {
        let _ = writeln!(
            s,
            "The file has no `[[check]]` points, so the map is judged only by leave-one-out above. Add \
             operating points between the design points as `[[check]]` to judge it there.\n"
        );
    } else {
        let _ = writeln!(
            s,
            "Each check point is reduced and GA-tuned like a design point, but left out of the map. The table \
             gives J of the scheduled controller (map + supervisor, as the FMU runs it) over J of the GA \
             optimum for that point, both on the full process, and the scheduled loop's margins on the full \
             process.\n"
        );
        let _ = writeln!(
            s,
            "| name | {var} | controller | in domain | source | J / J_GA | GM | PM | Ms |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
        for c in &design.checks {
            for (name, k) in [("PID", &c.pid), ("FOPID", &c.fopid)] {
                let _ = writeln!(
                    s,
                    "| {} | {} | {name} | {} | {:?} | {}{} | {} |",
                    c.point.name,
                    at(c.point.at),
                    k.in_domain,
                    k.source,
                    num(k.ratio),
                    if k.diverged { " DIVERGED" } else { "" },
                    margins(&k.check)
                );
            }
        }
        let _ = writeln!(
            s,
            "\nTargets (the scheduling issue's, as on the test bench): median <= {}, p95 <= {}, max inside the \
             domain <= {}, no unstable loop.\n",
            TARGETS.median, TARGETS.p95, TARGETS.max_in_domain
        );
        for (name, q) in [
            ("PID", quality(&design.checks, false)),
            ("FOPID", quality(&design.checks, true)),
        ] {
            if let Some(q) = q {
                let _ = writeln!(
                    s,
                    "- {name}: median {}, p95 {}, max {} (inside the domain {} of {}), {} fallbacks, {} unstable: \
                     **{}**.",
                    num(q.median),
                    num(q.p95),
                    num(q.max),
                    q.in_domain,
                    q.checks,
                    q.fallbacks,
                    q.unstable,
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
            targets: TARGETS,
            pid_quality: quality(&design.checks, false),
            fopid_quality: quality(&design.checks, true),
            scenario,
        },
    )?;
    Ok(vec![md, json])
}
