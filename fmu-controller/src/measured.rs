//! Scheduling on a measured variable w (a flow, a load, a speed): the process's SOPTD model
//! at w from a design's operating points, each reduced at its value of w
//! (`resources/scheduling.json`, written by `fopid design` for points that carry `at`).
//!
//! Between two points each quantity is interpolated linearly in ln w (in w when some point
//! has w <= 0) and in its logarithm (linearly where a point has it at 0, as a second time
//! constant may be): monotone between the points, and exact for the power laws of a
//! transport process (K, the delay and the mixing lag of the water heater all go as 1/q).
//! Outside [w_min, w_max] w is clamped, and the caller flags it.
//!
//! A continuously moving w is scheduled on a fixed grid of `NODES` values of w across the
//! range: the controller decides (map and supervisor) once per node, at the end of
//! initialization, and between nodes interpolates the nodes' parameters, so no sample of a
//! moving w costs a loop check (see the controller FMU).

use plant_science::SoptdModel;
use serde::{Deserialize, Serialize};

/// The grid of w on which decisions are made, across [w_min, w_max] (uniform in ln w or w):
/// 1.4 % apart in w for the water heater's factor of 6; each a loop check (1-2 ms), all made
/// at the end of initialization.
pub const NODES: usize = 128;

/// One operating point: its value of w and its reduced SOPTD model.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeasuredPoint {
    pub at: f64,
    #[serde(flatten)]
    pub model: SoptdModel,
}

/// `resources/scheduling.json`: the scheduling variable and the points, by increasing w.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MeasuredSchedule {
    pub name: String,
    #[serde(default)]
    pub unit: String,
    pub points: Vec<MeasuredPoint>,
}

impl MeasuredSchedule {
    /// Reads and checks the file: at least two points, finite numbers, distinct w, one sign
    /// of K; the points are sorted by w.
    pub fn from_json(text: &str) -> Result<MeasuredSchedule, String> {
        let mut s: MeasuredSchedule = serde_json::from_str(text).map_err(|e| format!("not a scheduling file: {e}"))?;
        s.check()?;
        Ok(s)
    }

    pub fn new(name: &str, unit: &str, mut points: Vec<MeasuredPoint>) -> Result<MeasuredSchedule, String> {
        points.sort_by(|a, b| a.at.total_cmp(&b.at));
        let mut s = MeasuredSchedule {
            name: name.to_string(),
            unit: unit.to_string(),
            points,
        };
        s.check()?;
        Ok(s)
    }

    fn check(&mut self) -> Result<(), String> {
        self.points.sort_by(|a, b| a.at.total_cmp(&b.at));
        if self.points.len() < 2 {
            return Err(format!(
                "{} point(s): scheduling on w needs two at least",
                self.points.len()
            ));
        }
        for p in &self.points {
            let m = p.model;
            if ![p.at, m.k, m.l, m.tau1, m.tau2].iter().all(|v| v.is_finite()) {
                return Err(format!("the point at w = {} has a number that is not finite", p.at));
            }
            if m.k == 0.0 || m.l < 0.0 || m.tau1 < 0.0 || m.tau2 < 0.0 {
                return Err(format!("the point at w = {} has no usable SOPTD model ({m:?})", p.at));
            }
        }
        if self.points.windows(2).any(|p| p[0].at == p[1].at) {
            return Err("two points have the same w".into());
        }
        if self
            .points
            .iter()
            .any(|p| (p.model.k > 0.0) != (self.points[0].model.k > 0.0))
        {
            return Err("the points' gains K differ in sign".into());
        }
        Ok(())
    }

    /// [w_min, w_max].
    pub fn range(&self) -> (f64, f64) {
        (self.points[0].at, self.points[self.points.len() - 1].at)
    }

    /// Whether w is read on a log axis (every point at w > 0).
    pub fn log_axis(&self) -> bool {
        self.points[0].at > 0.0
    }

    /// The position of w on the interpolation axis.
    fn x(&self, w: f64) -> f64 {
        if self.log_axis() {
            w.ln()
        } else {
            w
        }
    }

    /// w clamped to the range, and whether it had to be.
    pub fn clamp(&self, w: f64) -> (f64, bool) {
        let (lo, hi) = self.range();
        if w.is_nan() {
            return (lo, true);
        }
        let c = w.clamp(lo, hi);
        (c, c != w)
    }

    /// The SOPTD model at w (clamped to the range), and whether w was clamped.
    pub fn model_at(&self, w: f64) -> (SoptdModel, bool) {
        let (w, clamped) = self.clamp(w);
        let x = self.x(w);
        let i = self
            .points
            .windows(2)
            .position(|p| w <= p[1].at)
            .unwrap_or(self.points.len() - 2);
        let (a, b) = (self.points[i], self.points[i + 1]);
        let (xa, xb) = (self.x(a.at), self.x(b.at));
        let f = ((x - xa) / (xb - xa)).clamp(0.0, 1.0);
        let mix = |p: f64, q: f64| {
            if p.abs() > 0.0 && q.abs() > 0.0 {
                // Same sign (K's is checked; the others are >= 0): interpolate the logarithm.
                p.signum() * (p.abs().ln() + f * (q.abs().ln() - p.abs().ln())).exp()
            } else {
                p + f * (q - p)
            }
        };
        let model = SoptdModel {
            k: mix(a.model.k, b.model.k),
            l: mix(a.model.l, b.model.l),
            tau1: mix(a.model.tau1, b.model.tau1),
            tau2: mix(a.model.tau2, b.model.tau2),
        };
        (model, clamped)
    }

    /// The grid node below w (clamped) and w's fraction of the way to the next one.
    pub fn node_of(&self, w: f64) -> (usize, f64) {
        let (lo, hi) = self.range();
        let (w, _) = self.clamp(w);
        let (x0, x1) = (self.x(lo), self.x(hi));
        let position = (self.x(w) - x0) / (x1 - x0) * (NODES - 1) as f64;
        let node = (position.floor() as usize).min(NODES - 2);
        (node, (position - node as f64).clamp(0.0, 1.0))
    }

    /// The value of w at grid node `i`.
    pub fn node_w(&self, i: usize) -> f64 {
        let (lo, hi) = self.range();
        let f = i as f64 / (NODES - 1) as f64;
        if self.log_axis() {
            (lo.ln() + f * (hi.ln() - lo.ln())).exp()
        } else {
            lo + f * (hi - lo)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn heater() -> MeasuredSchedule {
        // K = 0.24 / q, L = 0.4 / q, tau1 = 0.6 / q, tau2 = 2: power laws in q.
        let points = [0.05, 0.1, 0.3]
            .iter()
            .map(|&q| MeasuredPoint {
                at: q,
                model: SoptdModel {
                    k: 0.24 / q,
                    l: 0.4 / q,
                    tau1: 0.6 / q,
                    tau2: 2.0,
                },
            })
            .collect();
        MeasuredSchedule::new("flow", "L/s", points).unwrap()
    }

    #[test]
    fn exact_at_the_points_and_for_power_laws_between_them() {
        let s = heater();
        let (m, clamped) = s.model_at(0.1);
        assert!(!clamped);
        assert!((m.k - 2.4).abs() < 1e-12);
        for q in [0.06, 0.077, 0.15, 0.29] {
            let (m, _) = s.model_at(q);
            assert!((m.k - 0.24 / q).abs() < 1e-12 * m.k, "{q}: {}", m.k);
            assert!((m.l - 0.4 / q).abs() < 1e-12 * m.l);
            assert!((m.tau2 - 2.0).abs() < 1e-12);
        }
    }

    #[test]
    fn outside_the_range_w_is_clamped_and_flagged() {
        let s = heater();
        let (low, clamped) = s.model_at(0.01);
        assert!(clamped);
        assert_eq!(low, s.model_at(0.05).0);
        assert!(s.model_at(1.0).1);
        assert!(s.model_at(f64::NAN).1);
    }

    #[test]
    fn monotone_between_points_and_continuous_across_them() {
        let s = heater();
        let mut last = f64::INFINITY;
        for i in 0..=1000 {
            let q = 0.05 + 0.25 * i as f64 / 1000.0;
            let k = s.model_at(q).0.k;
            assert!(k <= last);
            last = k;
        }
    }

    #[test]
    fn the_grid_spans_the_range() {
        let s = heater();
        assert!((s.node_w(0) - 0.05).abs() < 1e-15);
        assert!((s.node_w(NODES - 1) - 0.3).abs() < 1e-12);
        let (i, f) = s.node_of(s.node_w(10));
        assert!(i == 10 && f.abs() < 1e-9 || i == 9 && (f - 1.0).abs() < 1e-9, "{i} {f}");
        assert_eq!(s.node_of(0.3).0, NODES - 2);
        assert_eq!(s.node_of(0.0).0, 0);
    }

    #[test]
    fn bad_files_are_refused() {
        assert!(MeasuredSchedule::from_json(r#"{"name":"q","points":[]}"#).is_err());
        let one_sign =
            r#"{"name":"q","points":[{"at":1,"K":1,"L":1,"tau1":1,"tau2":0},{"at":2,"K":-1,"L":1,"tau1":1,"tau2":0}]}"#;
        assert!(MeasuredSchedule::from_json(one_sign).unwrap_err().contains("sign"));
    }
}
