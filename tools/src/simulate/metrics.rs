//! Loop metrics on the communication grid, for the whole run and for each segment between
//! switches (the moments the set-point or the plant change).
//!
//! With samples r_k, y_k, u_k at t_k and e_k = r_k − y_k, a segment [a, b) starting at t_a:
//! ITAE = Σ h (t_k − t_a)|e_k|, ISE = Σ h e_k², ISCO = Σ h u_k² (rectangle rule: the inputs are
//! held over each step); overshoot = max(0, max_k (y_k − r_a)·sign(Δr)) / |Δr| in per cent for
//! a set-point step Δr; settling time = time from t_a until |e| stays within 2 % of |Δr|;
//! u jump = |u_a − u_(a−1)|, the kick the switch gives the actuator; total variation =
//! Σ |u_k − u_(k−1)| over the segment, the jump included.
//!
//! A segment has diverged when a value is not finite, when |e| exceeds `DIVERGED_ERROR`,
//! or when its error envelope grows: the peak |e| over the segment's last quarter exceeds
//! twice the larger of the peak over the three quarters before it and the set-point step.
//! (A switching transient of a slow plant can peak late in a segment, so the comparison is
//! with everything before the last quarter, not with its start, and the factor is 2.)
//! It has also diverged when it has **swung away**: the peak |e| over its last quarter
//! exceeds `SWUNG_AWAY` (3) times the loop's scale, the largest of the set-point step, |e| at
//! the segment's start and |r|, and is not down by 10 % from the quarter before. A loop that
//! swings between the actuator's limits makes a bounded error whose envelope does not grow
//! (the identified continuous scenario with noise, seed 2: |e| from 0.55 to 10 with u at ±10
//! for the whole segment, which the envelope test called healthy). |r| is in the scale
//! because the paper's plant switches (bumpless off) move a healthy loop far from its
//! set-point and it recovers slowly on P1(35): without |r| the test flagged 34 of the paper's
//! 200 continuous runs, with it none.
//! A process scenario's loop is never quiet, so `Judge` can narrow the envelope test: a
//! segment shorter than `envelope_min` steps (a set-point change a few seconds before a
//! flow move) has no envelope to judge, the transient it starts peaking in the next
//! segment; and growth counts only above `envelope_floor` (in the output's unit), the level
//! a slow random walk of the operating point keeps the error at.

use super::process_scenario::Cause;
use serde::Serialize;

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct SegmentMetrics {
    pub start: f64,
    pub end: f64,
    pub setpoint: f64,
    pub setpoint_step: f64,
    pub itae: f64,
    pub ise: f64,
    pub isco: f64,
    /// Per cent of the set-point step; None when the set-point did not change.
    pub overshoot: Option<f64>,
    /// None when the output never settles within the segment.
    pub settling_time: Option<f64>,
    /// None for the first segment (no switch before it).
    pub u_jump: Option<f64>,
    pub total_variation: f64,
    pub max_abs_u: f64,
    /// See the module docs; for the whole run, whether any segment diverged.
    pub diverged: bool,
}

/// |e| above this is a divergence, whatever the envelope.
pub const DIVERGED_ERROR: f64 = 1e3;

/// A segment whose last quarter's peak |e| is beyond this many times the loop's scale, and
/// not decaying, has swung away (see the module docs).
pub const SWUNG_AWAY: f64 = 3.0;

/// The last quarter's peak over the quarter before's below which a swung error is decaying,
/// a recovery under way.
const NOT_DECAYING: f64 = 0.9;

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RunMetrics {
    pub whole: SegmentMetrics,
    pub segments: Vec<SegmentMetrics>,
}

/// `switches` are step indices (> 0) where a new segment starts.
pub fn compute(t: &[f64], r: &[f64], y: &[f64], u: &[f64], h: f64, switches: &[usize]) -> RunMetrics {
    compute_judged(t, r, y, u, h, switches, Judge::default())
}

/// How the growing-envelope test judges a segment (see the module docs); the default
/// judges every segment from zero error, as the paper's scenarios are judged.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Judge {
    /// Segments shorter than this many steps are not judged by the envelope.
    pub envelope_min: usize,
    /// The envelope grows only when its last quarter's peak exceeds twice the larger of
    /// the peak before, the set-point step and this.
    pub envelope_floor: f64,
}

/// `compute`, with the envelope test as `judge` says (see the module docs).
pub fn compute_judged(
    t: &[f64],
    r: &[f64],
    y: &[f64],
    u: &[f64],
    h: f64,
    switches: &[usize],
    judge: Judge,
) -> RunMetrics {
    let n = t.len().min(r.len()).min(y.len()).min(u.len());
    let mut bounds = vec![0];
    bounds.extend(switches.iter().copied().filter(|&k| k > 0 && k < n));
    bounds.push(n);
    bounds.dedup();
    let segments = bounds
        .windows(2)
        .filter(|w| w[1] > w[0])
        .map(|w| segment(t, r, y, u, h, w[0], w[1], judge))
        .collect::<Vec<_>>();
    let mut whole = segment(t, r, y, u, h, 0, n, judge);
    whole.u_jump = segments.iter().filter_map(|s| s.u_jump).reduce(f64::max);
    whole.overshoot = segments.iter().filter_map(|s| s.overshoot).reduce(f64::max);
    whole.settling_time = None;
    whole.diverged = segments.iter().any(|s| s.diverged);
    RunMetrics { whole, segments }
}

#[allow(clippy::too_many_arguments)]
fn segment(t: &[f64], r: &[f64], y: &[f64], u: &[f64], h: f64, a: usize, b: usize, judge: Judge) -> SegmentMetrics {
    let ta = t[a];
    let previous_r = if a == 0 { 0.0 } else { r[a - 1] };
    let step = r[a] - previous_r;
    let (mut itae, mut ise, mut isco, mut tv, mut max_u) = (0.0, 0.0, 0.0, 0.0, 0.0f64);
    let mut peak = f64::NEG_INFINITY;
    let band = 0.02 * step.abs();
    let mut last_outside = None;
    for k in a..b {
        let e = r[k] - y[k];
        itae += h * (t[k] - ta) * e.abs();
        ise += h * e * e;
        isco += h * u[k] * u[k];
        max_u = max_u.max(u[k].abs());
        if k > 0 {
            tv += (u[k] - u[k - 1]).abs();
        }
        peak = peak.max((y[k] - r[a]) * step.signum());
        if e.abs() > band {
            last_outside = Some(k);
        }
    }
    let moved = step.abs() > 1e-12;
    let quarter = (b - a) / 4;
    let peak_e = |from: usize, to: usize| (from..to).map(|k| (r[k] - y[k]).abs()).fold(0.0, f64::max);
    let finite = (a..b).all(|k| r[k].is_finite() && y[k].is_finite() && u[k].is_finite());
    let growing = quarter >= 2
        && b - a >= judge.envelope_min
        && peak_e(b - quarter, b) > 2.0 * peak_e(a, b - quarter).max(step.abs()).max(judge.envelope_floor);
    let last_quarter = peak_e(b - quarter, b);
    let scale = step
        .abs()
        .max((r[a] - y[a]).abs())
        .max(r[a].abs())
        .max(judge.envelope_floor);
    let swung_away = quarter >= 2
        && b - a >= judge.envelope_min
        && last_quarter > SWUNG_AWAY * scale
        && last_quarter > NOT_DECAYING * peak_e(b - 2 * quarter, b - quarter);
    let diverged = !finite || peak_e(a, b) > DIVERGED_ERROR || growing || swung_away;
    SegmentMetrics {
        start: ta,
        end: t[b - 1],
        setpoint: r[a],
        setpoint_step: step,
        itae,
        ise,
        isco,
        overshoot: moved.then(|| 100.0 * peak.max(0.0) / step.abs()),
        settling_time: if !moved {
            None
        } else {
            match last_outside {
                None => Some(0.0),
                Some(k) if k + 1 < b => Some(t[k + 1] - ta),
                Some(_) => None,
            }
        },
        u_jump: (a > 0).then(|| (u[a] - u[a - 1]).abs()),
        total_variation: tv,
        max_abs_u: max_u,
        diverged,
    }
}

/// How FOPID compares with PID on the switching transients of one realization: for each
/// metric, the FOPID/PID ratio of its sum over the segments after a switch, and in how many of
/// those segments FOPID had the smaller value.
#[derive(Clone, Debug, Serialize)]
pub struct Comparison {
    pub switches: usize,
    pub metrics: Vec<MetricComparison>,
}

#[derive(Clone, Debug, Serialize)]
pub struct MetricComparison {
    pub metric: Metric,
    pub pid: f64,
    pub fopid: f64,
    /// fopid / pid: below 1 means FOPID had the smaller switching transients.
    pub ratio: f64,
    pub fopid_smaller_in: usize,
}

/// A metric of a segment, as the PID/FOPID comparison names it (the JSON's and the
/// summary's names are the serde names). A new metric: a field of `SegmentMetrics`, a
/// variant here, its arm in `of`, and a place in `COMPARED` if it is compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    UJump,
    TotalVariation,
    Overshoot,
    Itae,
    Ise,
    MaxAbsU,
}

impl Metric {
    /// The segment's value of the metric (None where it is undefined, e.g. no jump in the
    /// first segment, no overshoot without a set-point step).
    pub fn of(self, s: &SegmentMetrics) -> Option<f64> {
        match self {
            Metric::UJump => s.u_jump,
            Metric::TotalVariation => Some(s.total_variation),
            Metric::Overshoot => s.overshoot,
            Metric::Itae => Some(s.itae),
            Metric::Ise => Some(s.ise),
            Metric::MaxAbsU => Some(s.max_abs_u),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Metric::UJump => "u_jump",
            Metric::TotalVariation => "total_variation",
            Metric::Overshoot => "overshoot",
            Metric::Itae => "itae",
            Metric::Ise => "ise",
            Metric::MaxAbsU => "max_abs_u",
        }
    }
}

impl std::fmt::Display for Metric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

/// The metrics the PID/FOPID comparison reports, in its order.
pub const COMPARED: [Metric; 6] = [
    Metric::UJump,
    Metric::TotalVariation,
    Metric::Overshoot,
    Metric::Itae,
    Metric::Ise,
    Metric::MaxAbsU,
];

pub fn compare(pid: &RunMetrics, fopid: &RunMetrics) -> Comparison {
    let pairs: Vec<(&SegmentMetrics, &SegmentMetrics)> = pid
        .segments
        .iter()
        .zip(fopid.segments.iter())
        .filter(|(p, _)| p.u_jump.is_some())
        .collect();
    let metrics = COMPARED
        .iter()
        .map(|&m| {
            let (mut sp, mut sf, mut smaller) = (0.0, 0.0, 0);
            for (p, f) in &pairs {
                if let (Some(a), Some(b)) = (m.of(p), m.of(f)) {
                    sp += a;
                    sf += b;
                    if b < a {
                        smaller += 1;
                    }
                }
            }
            MetricComparison {
                metric: m,
                pid: sp,
                fopid: sf,
                ratio: if sp > 0.0 { sf / sp } else { f64::NAN },
                fopid_smaller_in: smaller,
            }
        })
        .collect();
    Comparison {
        switches: pairs.len(),
        metrics,
    }
}

/// A real process's loop over one realization of a `[process-scenario]`: what a control
/// engineer compares controllers by, in the process's units.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ProcessMetrics {
    /// Σ over the segments of each segment's ITAE (time from the segment's start: each
    /// set-point change and each operating-point move is a transient of its own).
    pub itae: f64,
    /// The largest overshoot beyond a new set-point, in the output's unit (None: no
    /// set-point change). Not per cent of the step: a process's set-point moves by small
    /// steps too, and a disturbance's error over a step of 0.1 degC is no 300 % overshoot.
    pub overshoot: Option<f64>,
    /// Σ |u_k − u_(k−1)| over the run, in the unit of u.
    pub total_variation: f64,
    /// Seconds u spends at the actuator's limits (within 1e-9 of the range; None without
    /// `[metrics] limits`).
    pub time_at_limit: Option<f64>,
    /// The largest |e| in a segment that an operating-point move started (None: no move).
    pub max_abs_e_after_move: Option<f64>,
    /// The smallest and largest u of the run (the actuator's range is what it may use).
    pub u_min: f64,
    pub u_max: f64,
    /// Operating-point moves, set-point changes and disturbance moves in the run.
    pub moves: usize,
    pub setpoint_changes: usize,
    pub disturbances: usize,
}

/// `causes[i]` is what started segment i + 1 (the segment after the i-th switch).
pub fn process_metrics(
    run: &RunMetrics,
    y: &[f64],
    r: &[f64],
    u: &[f64],
    h: f64,
    causes: &[Cause],
    limits: Option<[f64; 2]>,
) -> ProcessMetrics {
    let n = y.len().min(r.len()).min(u.len());
    let after_moves: Vec<&SegmentMetrics> = run
        .segments
        .iter()
        .skip(1)
        .zip(causes)
        .filter(|(_, &c)| c == Cause::OperatingPoint)
        .map(|(s, _)| s)
        .collect();
    let index = |t: f64| ((t - run.whole.start) / h).round() as usize;
    let max_e = |s: &SegmentMetrics| {
        (index(s.start)..=index(s.end).min(n.saturating_sub(1)))
            .map(|k| (r[k] - y[k]).abs())
            .fold(0.0, f64::max)
    };
    let time_at_limit = limits.map(|[lo, hi]| {
        let tol = 1e-9 * (hi - lo);
        h * u[..n].iter().filter(|&&v| v <= lo + tol || v >= hi - tol).count() as f64
    });
    let setpoint_changes = causes.iter().filter(|&&c| c == Cause::Setpoint).count();
    ProcessMetrics {
        itae: run.segments.iter().map(|s| s.itae).sum(),
        overshoot: run
            .segments
            .iter()
            .skip(1)
            .zip(causes)
            .filter(|(_, &c)| c == Cause::Setpoint)
            .filter_map(|(s, _)| s.overshoot.map(|o| o * s.setpoint_step.abs() / 100.0))
            .reduce(f64::max),
        total_variation: run.whole.total_variation,
        u_min: u[..n].iter().copied().fold(f64::INFINITY, f64::min),
        u_max: u[..n].iter().copied().fold(f64::NEG_INFINITY, f64::max),
        time_at_limit,
        max_abs_e_after_move: after_moves.iter().map(|s| max_e(s)).reduce(f64::max),
        moves: after_moves.len(),
        setpoint_changes,
        disturbances: causes.iter().filter(|&&c| c == Cause::Disturbance).count(),
    }
}

/// A process metric, as the comparison with the fixed PID names it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ProcessMetric {
    Itae,
    Overshoot,
    TotalVariation,
    TimeAtLimit,
    MaxAbsEAfterMove,
}

impl ProcessMetric {
    pub const ALL: [ProcessMetric; 5] = [
        ProcessMetric::Itae,
        ProcessMetric::Overshoot,
        ProcessMetric::TotalVariation,
        ProcessMetric::TimeAtLimit,
        ProcessMetric::MaxAbsEAfterMove,
    ];

    pub fn of(self, m: &ProcessMetrics) -> Option<f64> {
        match self {
            ProcessMetric::Itae => Some(m.itae),
            ProcessMetric::Overshoot => m.overshoot,
            ProcessMetric::TotalVariation => Some(m.total_variation),
            ProcessMetric::TimeAtLimit => m.time_at_limit,
            ProcessMetric::MaxAbsEAfterMove => m.max_abs_e_after_move,
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            ProcessMetric::Itae => "itae",
            ProcessMetric::Overshoot => "overshoot",
            ProcessMetric::TotalVariation => "total_variation",
            ProcessMetric::TimeAtLimit => "time_at_limit",
            ProcessMetric::MaxAbsEAfterMove => "max_abs_e_after_move",
        }
    }
}

impl std::fmt::Display for ProcessMetric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.pad(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_metrics_of_a_known_response() {
        // r steps to 1 at k = 0; y = 1 - exp(-t) sampled; u constant 2 then jumps at a switch.
        let h = 0.01;
        let n = 2001;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * h).collect();
        let r = vec![1.0; n];
        let y: Vec<f64> = t.iter().map(|t| 1.0 - (-t).exp()).collect();
        let u: Vec<f64> = (0..n).map(|k| if k < 1000 { 2.0 } else { 3.0 }).collect();
        let m = compute(&t, &r, &y, &u, h, &[1000]);
        assert_eq!(m.segments.len(), 2);
        let s = &m.segments[0];
        // ITAE of e = exp(-t) over [0, 10): ∫ t e^-t dt = 1 - 11 e^-10, rectangle rule error O(h).
        assert!((s.itae - (1.0 - 11.0 * (-10.0f64).exp())).abs() < 2e-2, "{}", s.itae);
        assert!((s.ise - 0.5 * (1.0 - (-20.0f64).exp())).abs() < 1e-2, "{}", s.ise);
        assert_eq!(s.overshoot, Some(0.0));
        // |e| = e^-t > 0.02 until t = ln 50 = 3.912.
        assert!((s.settling_time.unwrap() - 50f64.ln()).abs() < 2.0 * h);
        assert_eq!(s.u_jump, None);
        assert_eq!(m.segments[1].u_jump, Some(1.0));
        assert_eq!(
            m.segments[1].overshoot, None,
            "no set-point change in the second segment"
        );
        assert!((m.whole.total_variation - 1.0).abs() < 1e-15);
        assert!((s.isco - 4.0 * 10.0).abs() < 1e-9);
        assert!(!m.whole.diverged);
    }

    #[test]
    fn divergence_is_a_growing_envelope_a_huge_error_or_a_non_finite_value() {
        let h = 0.05;
        let n = 1200;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * h).collect();
        let r = vec![1.0; n];
        let u = vec![0.0; n];
        // A decaying oscillation settles: not diverged.
        let decaying: Vec<f64> = t.iter().map(|t| 1.0 - (-0.1 * t).exp() * (2.0 * t).cos()).collect();
        assert!(!compute(&t, &r, &decaying, &u, h, &[]).whole.diverged);
        // A slowly growing one (its error stays far below 1e3): diverged.
        let growing: Vec<f64> = t.iter().map(|t| 1.0 - (0.1 * t).exp() * (2.0 * t).cos()).collect();
        let m = compute(&t, &r, &growing, &u, h, &[600]);
        assert!(m.whole.diverged && m.segments[1].diverged, "{:?}", m.segments);
        let mut huge = decaying.clone();
        huge[700] = -5e3;
        assert!(compute(&t, &r, &huge, &u, h, &[]).whole.diverged);
        let mut nan = decaying.clone();
        nan[900] = f64::NAN;
        assert!(compute(&t, &r, &nan, &u, h, &[]).whole.diverged);
        // A short segment whose transient has just begun (the error rising over its 20
        // samples) looks like a growing envelope; with a minimum length it is not judged by
        // it, and a long one still is.
        let rising: Vec<f64> = (0..n)
            .map(|k| {
                if k < 600 {
                    1.0
                } else {
                    1.0 - 1e-3 * (0.3 * (k - 600) as f64).exp()
                }
            })
            .collect();
        assert!(compute(&t, &r, &rising, &u, h, &[600, 620]).segments[1].diverged);
        let short = Judge {
            envelope_min: 100,
            envelope_floor: 0.0,
        };
        assert!(!compute_judged(&t, &r, &rising, &u, h, &[600, 620], short).segments[1].diverged);
        assert!(compute_judged(&t, &r, &growing, &u, h, &[600], short).segments[1].diverged);
        // A wobble of the error from 0.3 to 0.9 late in a quiet segment: a growth by 3, but
        // below a floor of 1 it is the process's disturbance level, not a divergence; the
        // growing oscillation (to e^30) is one with any floor.
        let wobble: Vec<f64> = (0..n)
            .map(|k| 1.0 - if k < 1000 { 0.3 } else { 0.9 } * (0.5 * k as f64).sin())
            .collect();
        assert!(compute(&t, &r, &wobble, &u, h, &[100]).segments[1].diverged);
        let floor = Judge {
            envelope_min: 0,
            envelope_floor: 1.0,
        };
        assert!(!compute_judged(&t, &r, &wobble, &u, h, &[100], floor).whole.diverged);
        assert!(compute_judged(&t, &r, &growing, &u, h, &[600], floor).segments[1].diverged);
    }

    #[test]
    fn a_loop_swinging_at_a_bounded_error_far_from_its_set_point_has_diverged() {
        let h = 0.05;
        let n = 1200;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * h).collect();
        let u = vec![0.0; n];
        // r steps from 1 to 1.5 at k = 600; y = r - e, with e(j) from the step's j-th sample on.
        let r: Vec<f64> = (0..n).map(|k| if k < 600 { 1.0 } else { 1.5 }).collect();
        let output = |e: &dyn Fn(f64) -> f64| -> Vec<f64> {
            (0..n)
                .map(|k| r[k] - if k < 600 { 0.0 } else { e((k - 600) as f64) })
                .collect()
        };
        // The error swings between 0.5 and 10 at a constant amplitude (u between its limits):
        // no growth, but 10 is 6.7 times the scale.
        let swing = |j: f64| 5.25 - 4.75 * (0.5 * j).cos();
        let m = compute(&t, &r, &output(&swing), &u, h, &[600]);
        assert!(!m.segments[0].diverged && m.segments[1].diverged, "{:?}", m.segments);
        // The same swing decaying by a third per quarter is a recovery under way.
        let recovering = output(&|j| (-j / 150.0 * (1.5f64).ln()).exp() * swing(j));
        assert!(!compute(&t, &r, &recovering, &u, h, &[600]).whole.diverged);
        // At 2.5 times the scale (|r| = 1.5) it is a large error, not a divergence.
        let bounded = output(&|j| 3.75 * (0.5 * j).sin());
        assert!(!compute(&t, &r, &bounded, &u, h, &[600]).whole.diverged);
    }

    #[test]
    fn process_metrics_of_a_known_run() {
        // A set-point step at k = 0 (from 0), a move at k = 100 that kicks e to 0.5 and a
        // set-point step at k = 200; u at its upper limit for the first 10 samples.
        let h = 0.1;
        let n = 300;
        let t: Vec<f64> = (0..n).map(|k| k as f64 * h).collect();
        let r: Vec<f64> = (0..n).map(|k| if k < 200 { 1.0 } else { 2.0 }).collect();
        let y: Vec<f64> = (0..n)
            .map(|k| match k {
                0..100 => 1.0 - (-(k as f64) * h).exp(),
                100..200 => 1.0 - 0.5 * (-((k - 100) as f64) * h).exp(),
                _ => 2.1,
            })
            .collect();
        let u: Vec<f64> = (0..n).map(|k| if k < 10 { 36.0 } else { 10.0 }).collect();
        let run = compute(&t, &r, &y, &u, h, &[100, 200]);
        let causes = [Cause::OperatingPoint, Cause::Setpoint];
        let m = process_metrics(&run, &y, &r, &u, h, &causes, Some([0.0, 36.0]));
        assert_eq!(m.moves, 1);
        assert_eq!((m.u_min, m.u_max), (10.0, 36.0));
        assert_eq!(m.setpoint_changes, 1);
        assert!((m.max_abs_e_after_move.unwrap() - 0.5).abs() < 1e-12);
        assert!((m.time_at_limit.unwrap() - 1.0).abs() < 1e-12);
        // The overshoot of the set-point step at k = 200: 0.1 beyond the new set-point.
        assert!((m.overshoot.unwrap() - 0.1).abs() < 1e-9, "{:?}", m.overshoot);
        let sum: f64 = run.segments.iter().map(|s| s.itae).sum();
        assert_eq!(m.itae, sum);
        assert!(
            m.itae < run.whole.itae,
            "per-segment time weights are smaller than from t = 0"
        );
        assert_eq!(process_metrics(&run, &y, &r, &u, h, &causes, None).time_at_limit, None);
    }
}
