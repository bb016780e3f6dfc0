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

#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct RunMetrics {
    pub whole: SegmentMetrics,
    pub segments: Vec<SegmentMetrics>,
}

/// `switches` are step indices (> 0) where a new segment starts.
pub fn compute(t: &[f64], r: &[f64], y: &[f64], u: &[f64], h: f64, switches: &[usize]) -> RunMetrics {
    let n = t.len().min(r.len()).min(y.len()).min(u.len());
    let mut bounds = vec![0];
    bounds.extend(switches.iter().copied().filter(|&k| k > 0 && k < n));
    bounds.push(n);
    bounds.dedup();
    let segments = bounds
        .windows(2)
        .filter(|w| w[1] > w[0])
        .map(|w| segment(t, r, y, u, h, w[0], w[1]))
        .collect::<Vec<_>>();
    let mut whole = segment(t, r, y, u, h, 0, n);
    whole.u_jump = segments.iter().filter_map(|s| s.u_jump).reduce(f64::max);
    whole.overshoot = segments.iter().filter_map(|s| s.overshoot).reduce(f64::max);
    whole.settling_time = None;
    whole.diverged = segments.iter().any(|s| s.diverged);
    RunMetrics { whole, segments }
}

fn segment(t: &[f64], r: &[f64], y: &[f64], u: &[f64], h: f64, a: usize, b: usize) -> SegmentMetrics {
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
    let growing = quarter >= 2 && peak_e(b - quarter, b) > 2.0 * peak_e(a, b - quarter).max(step.abs());
    let diverged = !finite || peak_e(a, b) > DIVERGED_ERROR || growing;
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
        let mut nan = decaying;
        nan[900] = f64::NAN;
        assert!(compute(&t, &r, &nan, &u, h, &[]).whole.diverged);
    }
}
