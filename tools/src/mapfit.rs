//! Fitting the generalizing scheduling map (`controller_science::map`) to a tuned training set:
//! the spread and the ridge are chosen by leave-one-out cross-validation on J. For each
//! candidate, every training point is scheduled by a map trained without it, and the
//! candidate's score is the mean of `ln(J_scheduled / J_GA)` over the points (a diverged
//! loop scores ln 1000). The chosen map's leave-one-out penalties are the report's.

use crate::pipeline::{progress, TunedFile, TunedPlant};
use controller_science::fopid::FopidParams;
use controller_science::map::ScheduleMap;
use controller_science::schedule::MapScheduler;
use controller_science::supervisor::{check_loop, Requirements};
use controller_science::tuning::{closed_loop, CostSettings};
use indicatif::ParallelProgressIterator;
use plant_science::{Plant, SoptdModel};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub const SPREADS: [f64; 6] = [0.4, 0.6, 0.9, 1.2, 1.6, 2.2];
pub const RIDGES: [f64; 7] = [1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3, 1e-2];

/// Candidates whose mean ln(J ratio) is within this of the best count as equally good
/// (2e-4: J 0.02 % higher on average).
pub const SCORE_TOLERANCE: f64 = 2e-4;

/// The score of a diverged loop's ratio.
pub const DIVERGED_RATIO: f64 = 1e3;

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Candidate {
    pub spread: f64,
    pub ridge: f64,
    /// Mean of ln(J ratio) over the leave-one-out points.
    pub score: f64,
    pub median_ratio: f64,
    pub max_ratio: f64,
    pub diverged: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeaveOneOut {
    pub plant: String,
    /// J of the controller scheduled by the map trained without this point, over the GA's J.
    pub ratio: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    pub chosen: Candidate,
    /// How many times the grid was widened past an edge (0: the shipped grid held the best).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub widenings: usize,
    pub candidates: Vec<Candidate>,
    pub leave_one_out: Vec<LeaveOneOut>,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MapReport {
    pub pid: FitReport,
    pub fopid: FitReport,
}

/// J of `params` on the reduced model `m` over its horizon, over `j_opt`.
pub fn j_ratio(params: &FopidParams, m: &SoptdModel, j_opt: f64, cost: &CostSettings) -> f64 {
    let process = Plant::Soptd(*m).process();
    let c = closed_loop(&process, params, cost, cost.horizon(m), None);
    if c.diverged || !c.j.is_finite() {
        DIVERGED_RATIO
    } else {
        c.j / j_opt
    }
}

fn controller(p: &TunedPlant, fractional: bool) -> (FopidParams, f64) {
    let c = if fractional { p.fopid } else { p.pid };
    (c.params, c.cost.j)
}

fn plant_name(p: &TunedPlant) -> String {
    format!("P{}({})", p.family, p.parameter)
}

/// The leave-one-out J ratios of one candidate.
fn leave_one_out(tuned: &TunedFile, fractional: bool, spread: f64, ridge: f64) -> Vec<f64> {
    let models: Vec<SoptdModel> = tuned.plants.iter().map(|p| p.model).collect();
    let params: Vec<FopidParams> = tuned.plants.iter().map(|p| controller(p, fractional).0).collect();
    (0..models.len())
        .map(|i| {
            let mut m = models.clone();
            let mut p = params.clone();
            m.remove(i);
            p.remove(i);
            let Ok(map) = ScheduleMap::train(&m, &p, fractional, spread, ridge) else {
                return DIVERGED_RATIO;
            };
            match map.evaluate(&models[i]) {
                Some(out) => j_ratio(
                    &out.params,
                    &models[i],
                    controller(&tuned.plants[i], fractional).1,
                    &tuned.settings.cost,
                ),
                None => DIVERGED_RATIO,
            }
        })
        .collect()
}

fn summarize(spread: f64, ridge: f64, ratios: &[f64]) -> Candidate {
    let mut sorted = ratios.to_vec();
    sorted.sort_by(f64::total_cmp);
    Candidate {
        spread,
        ridge,
        score: ratios.iter().map(|r| r.max(1e-12).ln()).sum::<f64>() / ratios.len() as f64,
        median_ratio: sorted[sorted.len() / 2],
        max_ratio: *sorted.last().unwrap_or(&f64::NAN),
        diverged: ratios.iter().filter(|&&r| r >= DIVERGED_RATIO).count(),
    }
}

/// How many times the grid may grow past an edge (each time by one spread or ridge step).
const MAX_WIDENINGS: usize = 6;

/// The smoothest candidate whose score is within SCORE_TOLERANCE of the best: the largest
/// ridge, then the largest spread (the one-standard-error rule's idea: among fits that
/// schedule equally well, the simplest generalizes best).
fn choose(results: &[(Candidate, Vec<f64>)]) -> (usize, usize) {
    let best_score = results.iter().map(|r| r.0.score).fold(f64::INFINITY, f64::min);
    let best = results
        .iter()
        .position(|r| r.0.score == best_score)
        .expect("a non-empty grid");
    let chosen = results
        .iter()
        .enumerate()
        .filter(|(_, r)| r.0.score <= best_score + SCORE_TOLERANCE)
        .max_by(|(_, a), (_, b)| {
            (a.0.ridge, a.0.spread)
                .partial_cmp(&(b.0.ridge, b.0.spread))
                .expect("finite")
        })
        .map(|(i, _)| i)
        .expect("a non-empty grid");
    (best, chosen)
}

/// The grid one step wider where the best or the chosen candidate sits on its edge (a
/// spread step is x1.4, a ridge step x10; the ridge stops at 1e-12 and 1, the spread at
/// 0.05 and 20), or None when both are inside.
fn widened(spreads: &[f64], ridges: &[f64], at: &[&Candidate]) -> Option<(Vec<f64>, Vec<f64>)> {
    let (mut s, mut r) = (spreads.to_vec(), ridges.to_vec());
    for c in at {
        let (s_lo, s_hi) = (s[0], s[s.len() - 1]);
        let (r_lo, r_hi) = (r[0], r[r.len() - 1]);
        if c.spread == s_lo && s_lo / 1.4 >= 0.05 {
            s.insert(0, s_lo / 1.4);
        } else if c.spread == s_hi && s_hi * 1.4 <= 20.0 {
            s.push(s_hi * 1.4);
        }
        if c.ridge == r_lo && r_lo / 10.0 >= 1e-12 {
            r.insert(0, r_lo / 10.0);
        } else if c.ridge == r_hi && r_hi * 10.0 <= 1.0 {
            r.push(r_hi * 10.0);
        }
    }
    (s.len() > spreads.len() || r.len() > ridges.len()).then_some((s, r))
}

/// Chooses spread and ridge for one controller and fits the map on the whole set. The
/// grid starts at `SPREADS` x `RIDGES` and is widened while the best or the chosen
/// candidate sits on its edge (the optimum may lie beyond it).
pub fn fit(tuned: &TunedFile, fractional: bool, quiet: bool) -> anyhow::Result<(ScheduleMap, FitReport)> {
    let (mut spreads, mut ridges) = (SPREADS.to_vec(), RIDGES.to_vec());
    let mut results: Vec<(Candidate, Vec<f64>)> = Vec::new();
    let mut widenings = 0;
    loop {
        let grid: Vec<(f64, f64)> = spreads
            .iter()
            .flat_map(|&s| ridges.iter().map(move |&r| (s, r)))
            .filter(|&(s, r)| !results.iter().any(|c| c.0.spread == s && c.0.ridge == r))
            .collect();
        let bar = progress(grid.len(), if fractional { "map FOPID" } else { "map PID" }, quiet);
        results.extend(
            grid.par_iter()
                .progress_with(bar.clone())
                .map(|&(s, r)| {
                    let ratios = leave_one_out(tuned, fractional, s, r);
                    (summarize(s, r, &ratios), ratios)
                })
                .collect::<Vec<_>>(),
        );
        bar.finish_and_clear();
        let (best, chosen) = choose(&results);
        match widened(&spreads, &ridges, &[&results[best].0, &results[chosen].0]) {
            Some((s, r)) if widenings < MAX_WIDENINGS => {
                (spreads, ridges) = (s, r);
                widenings += 1;
            }
            _ => break,
        }
    }
    let best = &results[choose(&results).1];
    let models: Vec<SoptdModel> = tuned.plants.iter().map(|p| p.model).collect();
    let params: Vec<FopidParams> = tuned.plants.iter().map(|p| controller(p, fractional).0).collect();
    let map = ScheduleMap::train(&models, &params, fractional, best.0.spread, best.0.ridge)?;
    let report = FitReport {
        chosen: best.0.clone(),
        candidates: results.iter().map(|r| r.0.clone()).collect(),
        widenings,
        leave_one_out: tuned
            .plants
            .iter()
            .zip(&best.1)
            .map(|(p, &ratio)| LeaveOneOut {
                plant: plant_name(p),
                ratio,
            })
            .collect(),
    };
    Ok((map, report))
}

/// The supervisor's requirements: the textbook ones (`Requirements::default`), relaxed to
/// what the GA's own optima at the training points need, with 10 % to spare. J of eq. 8
/// is an aggressive cost: its PID optimum for P1(40) has Ms above 2, and a supervisor that
/// rejected the optimum would replace the best controller by a worse one.
pub fn requirements(tuned: &TunedFile) -> Requirements {
    let h = tuned.settings.cost.h;
    let mut r = Requirements::default();
    for p in &tuned.plants {
        for c in [p.pid.params, p.fopid.params] {
            let check = check_loop(&c, &p.model, h);
            r.ms_max = r.ms_max.max(1.1 * check.ms);
            r.gain_margin_min = r.gain_margin_min.min(0.9 * check.gain_margin);
            r.phase_margin_min = r.phase_margin_min.min(0.9 * check.phase_margin);
        }
    }
    r
}

/// Both maps, with the supervisor's requirements (`requirements`).
pub fn train_maps(tuned: &TunedFile, quiet: bool) -> anyhow::Result<(MapScheduler, MapReport)> {
    let (pid, pid_report) = fit(tuned, false, quiet)?;
    let (fopid, fopid_report) = fit(tuned, true, quiet)?;
    Ok((
        MapScheduler {
            cost: tuned.settings.cost,
            requirements: requirements(tuned),
            pid,
            fopid,
        },
        MapReport {
            pid: pid_report,
            fopid: fopid_report,
        },
    ))
}
