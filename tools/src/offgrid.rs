//! Judging a scheduled controller off its training points (`fopid offgrid`):
//! - plants drawn at random over every family's whole range, none a training point, each
//!   reduced and GA-tuned; J of the scheduled controller over J of the GA's, for the map
//!   (with the supervisor, as the FMU schedules) and for the paper's network (without);
//! - gain robustness: each training point's SOPTD with K scaled, against the GA controller
//!   with its gains divided by the factor;
//! - smoothness: the largest relative change of a scheduled parameter for a 0.1 % change
//!   of one SOPTD input, over the training and the random models.

use crate::mapfit::j_ratio;
use crate::pipeline::{plant_seed, progress, reduce_one, tune_one, Scheduler, TunedFile};
use controller_science::fopid::FopidParams;
use controller_science::schedule::Network;
use controller_science::supervisor::check_loop;
use controller_science::tuning::TuningSettings;
use indicatif::ParallelProgressIterator;
use plant_science::{Family, Plant, ReductionOptions, SoptdModel};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The K factors of the gain-robustness check.
pub const GAIN_FACTORS: [f64; 6] = [0.5, 0.9, 0.99, 1.01, 1.1, 2.0];

/// A J ratio at which a loop counts as diverged (`mapfit::j_ratio` gives 1e3 then).
const DIVERGED: f64 = 1e3;

/// `n` plants per family at random in the family's whole range, none on the training grid
/// (P1: an integer n not in the grid; P3: log-uniform T).
pub fn draw_plants(per_family: usize, seed: u64) -> Vec<Plant> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::new();
    for family in Family::TEST_BENCH {
        let (lo, hi) = family.parameter_range();
        let grid = family.training_grid();
        let mut drawn = 0;
        while drawn < per_family {
            let p = match family {
                Family::P1 => rng.random_range(lo as u32..=hi as u32) as f64,
                Family::P3 => (lo.ln() + rng.random::<f64>() * (hi / lo).ln()).exp(),
                _ => lo + rng.random::<f64>() * (hi - lo),
            };
            let drawn_before = out.contains(&Plant::TestBench { family, parameter: p });
            if grid.contains(&p) || drawn_before {
                continue;
            }
            out.push(Plant::TestBench { family, parameter: p });
            drawn += 1;
        }
    }
    out
}

/// One scheduled controller on one model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scheduled {
    /// J / J_GA (1e3 when the loop diverged).
    pub ratio: f64,
    /// The loop diverged in simulation or the Nyquist check found it unstable.
    pub unstable: bool,
    pub in_domain: bool,
    pub fallback: bool,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OffgridPoint {
    pub plant: String,
    pub family: u8,
    pub parameter: f64,
    pub model: SoptdModel,
    #[serde(rename = "J_GA_pid")]
    pub j_ga_pid: f64,
    #[serde(rename = "J_GA_fopid")]
    pub j_ga_fopid: f64,
    pub map_pid: Scheduled,
    pub map_fopid: Scheduled,
    pub paper_pid: Scheduled,
    pub paper_fopid: Scheduled,
}

/// Distribution of J ratios.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RatioStats {
    pub count: usize,
    pub median: f64,
    pub p95: f64,
    pub max: f64,
    /// The largest ratio among the points inside the map's domain.
    pub max_in_domain: f64,
    pub unstable: usize,
    pub fallbacks: usize,
}

impl RatioStats {
    fn of(points: &[Scheduled]) -> Self {
        let mut r: Vec<f64> = points.iter().map(|s| s.ratio).collect();
        r.sort_by(f64::total_cmp);
        let q = |f: f64| r[((r.len() - 1) as f64 * f).round() as usize];
        RatioStats {
            count: r.len(),
            median: q(0.5),
            p95: q(0.95),
            max: q(1.0),
            max_in_domain: points
                .iter()
                .filter(|s| s.in_domain)
                .map(|s| s.ratio)
                .fold(f64::NAN, f64::max),
            unstable: points.iter().filter(|s| s.unstable).count(),
            fallbacks: points.iter().filter(|s| s.fallback).count(),
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct GainPoint {
    pub plant: String,
    pub factor: f64,
    /// J of the scheduled controller over J of the GA controller with gains / factor, on
    /// the model with K * factor.
    pub pid_ratio: f64,
    pub fopid_ratio: f64,
    pub unstable: bool,
}

/// The largest relative parameter change per relative input change, and where.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sensitivity {
    pub value: f64,
    /// Kp, Ki, Kd, lambda or mu.
    pub parameter: String,
    pub model: SoptdModel,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Smoothness {
    /// max over models, inputs and parameters of (relative parameter change) / 0.001 (see
    /// `sensitivity`).
    pub map_pid: Sensitivity,
    pub map_fopid: Sensitivity,
    pub paper_pid: Sensitivity,
    pub paper_fopid: Sensitivity,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OffgridReport {
    pub seed: u64,
    pub points: Vec<OffgridPoint>,
    pub map_pid: RatioStats,
    pub map_fopid: RatioStats,
    pub paper_pid: RatioStats,
    pub paper_fopid: RatioStats,
    pub gain: Vec<GainPoint>,
    pub gain_max_ratio: f64,
    pub gain_unstable: usize,
    pub smoothness: Smoothness,
}

fn scheduled(scheduler: &Scheduler, network: Network, fractional: bool, m: &SoptdModel, j_opt: f64) -> Scheduled {
    let h = scheduler.maps.cost.h;
    let supervise = network == Network::Map;
    let d = scheduler.schedule(network, fractional, supervise, m, h);
    let ratio = j_ratio(&d.params, m, j_opt, &scheduler.maps.cost);
    // The scheduler checked the parameters it chose (all but a kept set).
    let stable = d.check.unwrap_or_else(|| check_loop(&d.params, m, h)).stable;
    Scheduled {
        ratio,
        unstable: ratio >= DIVERGED || !stable,
        in_domain: d.in_domain,
        fallback: d.fallback(),
    }
}

/// The largest relative change of the scheduled parameters for a 0.1 % change of any input
/// of `m`, divided by 0.001. Gains are compared in the map's dimensionless units
/// (`Kp K`, `Ki K T`, `Kd K / T`), each relative to itself but at least to 1 % of the
/// largest of the three (a gain near 0 is not divided by); orders absolutely.
fn sensitivity(scheduler: &Scheduler, network: Network, fractional: bool, m: &SoptdModel) -> (f64, usize) {
    let h = scheduler.maps.cost.h;
    let at = |m: &SoptdModel| {
        let p = scheduler.schedule(network, fractional, false, m, h).params;
        let t = m.residence_time();
        [p.kp * m.k, p.ki * m.k * t, p.kd * m.k / t, p.lambda, p.mu]
    };
    let base = at(m);
    let floor = 0.01 * base[..3].iter().fold(0.0f64, |a, b| a.max(b.abs()));
    let t = m.residence_time();
    let mut worst: (f64, usize) = (0.0, 0);
    for d in 0..4 {
        let mut v = [m.k, m.l, m.tau1, m.tau2];
        // A zero input moves by 0.1 % of the time scale.
        v[d] = if v[d] != 0.0 { v[d] * 1.001 } else { 1e-3 * t };
        let moved = at(&SoptdModel {
            k: v[0],
            l: v[1],
            tau1: v[2],
            tau2: v[3],
        });
        for (i, (a, b)) in base.iter().zip(&moved).enumerate() {
            let change = if i < 3 {
                (b - a).abs() / a.abs().max(floor)
            } else {
                (b - a).abs()
            };
            if change / 1e-3 > worst.0 {
                worst = (change / 1e-3, i);
            }
        }
    }
    worst
}

pub fn run(scheduler: &Scheduler, training: &TunedFile, per_family: usize, seed: u64, quiet: bool) -> OffgridReport {
    let plants = draw_plants(per_family, seed);
    let settings = TuningSettings {
        cost: scheduler.maps.cost,
        ..training.settings.clone()
    };
    let bar = progress(plants.len(), "off-grid", quiet);
    let points: Vec<OffgridPoint> = plants
        .par_iter()
        .enumerate()
        .progress_with(bar.clone())
        .map(|(i, plant)| {
            let options = ReductionOptions {
                seed: plant_seed(seed, i),
                ..Default::default()
            };
            let reduced = reduce_one(plant, &options);
            let tuned = tune_one(&reduced, None, &settings, plant_seed(seed, i));
            let m = reduced.model;
            let (j_pid, j_fopid) = (tuned.pid.cost.j, tuned.fopid.cost.j);
            OffgridPoint {
                plant: plant.to_string(),
                family: plant.family().number(),
                parameter: plant.parameter(),
                model: m,
                j_ga_pid: j_pid,
                j_ga_fopid: j_fopid,
                map_pid: scheduled(scheduler, Network::Map, false, &m, j_pid),
                map_fopid: scheduled(scheduler, Network::Map, true, &m, j_fopid),
                paper_pid: scheduled(scheduler, Network::Paper, false, &m, j_pid),
                paper_fopid: scheduled(scheduler, Network::Paper, true, &m, j_fopid),
            }
        })
        .collect();
    bar.finish_and_clear();

    let gain: Vec<GainPoint> = training
        .plants
        .par_iter()
        .flat_map_iter(|p| {
            GAIN_FACTORS.iter().map(move |&f| {
                let m = SoptdModel {
                    k: p.model.k * f,
                    ..p.model
                };
                let mut ratios = [0.0; 2];
                let mut unstable = false;
                for (r, c, fractional) in [(0, p.pid, false), (1, p.fopid, true)] {
                    let reference = FopidParams {
                        kp: c.params.kp / f,
                        ki: c.params.ki / f,
                        kd: c.params.kd / f,
                        ..c.params
                    };
                    let j_ref = j_ratio(&reference, &m, 1.0, &scheduler.maps.cost);
                    let s = scheduled(scheduler, Network::Map, fractional, &m, j_ref);
                    ratios[r] = s.ratio;
                    unstable |= s.unstable;
                }
                GainPoint {
                    plant: format!("P{}({})", p.family, p.parameter),
                    factor: f,
                    pid_ratio: ratios[0],
                    fopid_ratio: ratios[1],
                    unstable,
                }
            })
        })
        .collect();

    let models: Vec<SoptdModel> = training
        .plants
        .iter()
        .map(|p| p.model)
        .chain(points.iter().map(|p| p.model))
        .collect();
    let worst = |network: Network, fractional: bool| {
        let (value, i, model) = models
            .par_iter()
            .map(|m| {
                let (v, i) = sensitivity(scheduler, network, fractional, m);
                (v, i, *m)
            })
            .reduce(|| (0.0, 0, models[0]), |a, b| if b.0 > a.0 { b } else { a });
        Sensitivity {
            value,
            parameter: controller_science::schedule::FOPID_OUTPUTS[i].to_string(),
            model,
        }
    };
    let smoothness = Smoothness {
        map_pid: worst(Network::Map, false),
        map_fopid: worst(Network::Map, true),
        paper_pid: worst(Network::Paper, false),
        paper_fopid: worst(Network::Paper, true),
    };
    let collect = |f: fn(&OffgridPoint) -> Scheduled| RatioStats::of(&points.iter().map(f).collect::<Vec<_>>());
    OffgridReport {
        seed,
        map_pid: collect(|p| p.map_pid),
        map_fopid: collect(|p| p.map_fopid),
        paper_pid: collect(|p| p.paper_pid),
        paper_fopid: collect(|p| p.paper_fopid),
        gain_max_ratio: gain.iter().map(|g| g.pid_ratio.max(g.fopid_ratio)).fold(0.0, f64::max),
        gain_unstable: gain.iter().filter(|g| g.unstable).count(),
        gain,
        smoothness,
        points,
    }
}

/// The report as text: one row per statistic.
pub fn summary(r: &OffgridReport) -> String {
    let mut s = format!(
        "{} plants off the training grid (seed {}): J of the scheduled controller / J of the GA tuned for the plant\n",
        r.points.len(),
        r.seed
    );
    s += &format!(
        "{:<22} {:>8} {:>8} {:>10} {:>14} {:>9} {:>10}\n",
        "J / J_GA", "median", "p95", "max", "max in domain", "unstable", "fallbacks"
    );
    for (name, st) in [
        ("map, PID", &r.map_pid),
        ("map, FOPID", &r.map_fopid),
        ("paper network, PID", &r.paper_pid),
        ("paper network, FOPID", &r.paper_fopid),
    ] {
        s += &format!(
            "{:<22} {:>8} {:>8} {:>10} {:>14} {:>9} {:>10}\n",
            name,
            fmt_ratio(st.median),
            fmt_ratio(st.p95),
            fmt_ratio(st.max),
            fmt_ratio(st.max_in_domain),
            st.unstable,
            st.fallbacks
        );
    }
    s += &format!(
        "gain robustness ({} training points x K * {:?}): max J / J(GA gains / factor) = {:.4}, unstable {}\n",
        r.gain.len() / GAIN_FACTORS.len(),
        GAIN_FACTORS,
        r.gain_max_ratio,
        r.gain_unstable
    );
    let sm = &r.smoothness;
    // `value` is the change per unit relative input change; for a 0.1 % input change it is
    // value * 0.1 % (of the gain, or absolute for an order), as the README states it.
    s += "smoothness, the largest change of a scheduled parameter for a 0.1 % change of one SOPTD input\n\
          (in % of the gain, or of 1 % of the largest normalized gain; an order's change x 100):\n";
    for (name, x) in [
        ("map, PID", &sm.map_pid),
        ("map, FOPID", &sm.map_fopid),
        ("paper network, PID", &sm.paper_pid),
        ("paper network, FOPID", &sm.paper_fopid),
    ] {
        s += &format!(
            "  {name:<22} {:>9.3} %  ({} at K = {:.4}, L = {:.4}, tau1 = {:.4}, tau2 = {:.4})\n",
            x.value * 0.1,
            x.parameter,
            x.model.k,
            x.model.l,
            x.model.tau1,
            x.model.tau2
        );
    }
    s
}

/// A ratio for people: 4 decimals (`out::number`), "diverged" at the cap.
pub fn fmt_ratio(v: f64) -> String {
    if v >= DIVERGED {
        "diverged".into()
    } else {
        crate::out::number(v, 4)
    }
}
