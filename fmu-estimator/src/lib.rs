//! Online identification of the SOPTD model of eq. 2, `K e^{-Ls} / ((tau1 s + 1)(tau2 s + 1))`,
//! from the loop's measurements alone: the controller's output u and the process output y,
//! in closed loop, at whatever communication steps an importer takes. No model output of
//! the plant is needed: this is the supervisor's "extracts the corresponding reduced order
//! SOPTD model parameters" of the paper's Fig. 2 for a process that hands out none.
//!
//! # Method: state-variable-filter least squares with a bank of delays
//! The continuous model itself is estimated, not a discrete one converted afterwards: both
//! signals pass through the same filter `F(s) = w^3 / (s + w)^3` (three equal lags, the
//! state-variable filter of continuous-time identification), which gives the filtered y
//! and its first two derivatives without differentiating noise beyond `w`. The SOPTD
//! equation `tau1 tau2 y'' + (tau1 + tau2) y' + y = K u(t - L) + c` holds for the filtered
//! signals too, so at each sample (a grid of `sample_period`)
//!
//! ```text
//! y_f = -a2 y_f'' - a1 y_f' + K u_f(t - L) + c,     a2 = tau1 tau2, a1 = tau1 + tau2,
//! ```
//!
//! linear in `(a2, a1, K, c)` for a given L. The offset c is the operating point (a real
//! process is not at y = 0 for u = 0). A bank of candidate delays (`delays`, quadratic
//! spacing up to `max_delay`: fine where a small delay matters most) gives intervals, each
//! with its own least squares with the delayed input at both ends (an over-sized
//! numerator: the delay between them at sub-sample resolution). The interval with the
//! smallest residual wins, and among near-ties (within 30 % of it) the longest delay: where
//! the data cannot tell a delay from a lag, the longer delay schedules the more cautious
//! controller.
//!
//! **The hold is accounted for exactly**: the filter is propagated over each communication
//! interval by the matrix exponential with u held (the zero-order hold the plant sees) and y
//! linear between its samples, so the model identified is the continuous plant, not its
//! sampled equivalent.
//!
//! **Closed loop, and what it assumes**: least squares on the filtered equation error, with
//! u and y from the loop. Set-point changes are the excitation, as in the paper; u is then
//! driven by the reference as well as by y's noise, which identifies the plant (the
//! controller is of higher order than the model and changes with it). Measurement noise on
//! y enters the regressors `y_f'`, `y_f''` (errors in variables) and, through the feedback,
//! u: both bias the estimate by terms of order (filtered noise / filtered signal)^2. With
//! the filter's bandwidth at the loop's (default w = 1 rad/s, the bench's crossovers
//! 0.1-1 rad/s) and the test bench's noise (sd 0.01 on set-point steps of 0.1-1.5) that is
//! below 1e-3 in K: measured in this crate's tests against the noise-free estimate, so the
//! plain least squares is kept and no instrumental variable was needed.
//!
//! **No information, no drift**: the information is accumulated only while the loop is
//! excited (the filtered activity `|y_f'| + |K u_f'|` above a threshold that tracks the
//! noise floor and the size of the last excitation); forgetting (time constant `memory`,
//! in seconds of excited data) happens only then too. At a constant set-point the
//! information and the estimate stay exactly as they were, and the covariance cannot wind
//! up: without excitation nothing is forgotten.
//!
//! **Validity, and the last good model held**: an estimate is published (and `valid`) only
//! when the fit explains the excited data (residual below `fit_tolerance` of its variance),
//! K is determined to `gain_tolerance` relative standard error, the model is physical
//! (a1 > 0, a2 >= 0, real poles or the critically damped model of the same a1) and of K0's
//! sign, enough excited time is in memory, the estimate has settled (a run of agreeing
//! estimates) and its own simulation follows the filtered y over that run. Otherwise the
//! last published model is held and `valid` is false. An estimate still unsettled when the
//! loop comes to rest goes on being judged at rest (its data and so it no longer change; its
//! simulation goes on following y, or not: its error counts at rest, y's excursion, no
//! response, does not). A new excitation after a rest, or a
//! change of the set-point when it is given (`sample_with_setpoint`), starts a new
//! experiment: the old data are discounted, and while the response to it does not come the
//! published delay is raised to twice the time elapsed since the input's change became
//! large enough to be seen in y's noise, in a sample of y or in its average over about a
//! second, which has a sixth of a sample's noise (that time is a lower bound, twice it the
//! even guess: the controller detunes before the process has shown what it is), the old
//! process's smaller lag capped at a quarter of the bound (the excess folded by Skogestad's
//! half rule). Given the set-point, that watch starts at its change, however late the
//! change excites the loop.

use nalgebra::{SMatrix, SVector};
use plant_science::SoptdModel;
use serde::{Deserialize, Serialize};

/// Why an estimator cannot be made or fed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EstimatorError {
    #[error("invalid estimator setting: {0}")]
    Setting(String),
    #[error("{name} = {value}: a measurement must be finite (the estimate is unchanged)")]
    NotFinite { name: &'static str, value: f64 },
    #[error("time went from {from} back to {to}: samples must come in order (the estimate is unchanged)")]
    TimeBackwards { from: f64, to: f64 },
    #[error("the saved state does not fit these settings: {0}")]
    State(String),
}

/// The estimator's settings (the FMU's parameters).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Period of the identification grid, s (> 0).
    pub sample_period: f64,
    /// Bandwidth w of the state-variable filter, rad/s (> 0): about the loop's crossover.
    pub bandwidth: f64,
    /// Largest delay considered, s (>= 0).
    pub max_delay: f64,
    /// Candidate delays in the bank, 2 to 256.
    pub delays: usize,
    /// Time constant of forgetting, s of excited data (> 0).
    pub memory: f64,
    /// Largest residual of a valid fit, as a fraction of the excited data's variance.
    pub fit_tolerance: f64,
    /// Largest relative standard error of K in a valid fit.
    pub gain_tolerance: f64,
    /// Least excited time in memory for a valid fit, s.
    pub min_excited_time: f64,
    /// The model published before the first valid estimate.
    pub initial: SoptdModel,
    /// The input the process rested under before the first sample, when it is known (a
    /// cold start: the loop closed on a process at rest, as a simulation from its initial
    /// state or a plant started from steady state): the first step is then seen through
    /// the filters and fitted. None: the process is taken to have rested under the first
    /// sample's u (a bumpless start), and the filters' start-up is not fitted (the input
    /// before the first sample is not known, so their first 12/bandwidth s are not data).
    #[serde(default)]
    pub rest_input: Option<f64>,
}

impl Settings {
    pub const DEFAULT: Settings = Settings {
        sample_period: 0.05,
        bandwidth: 1.0,
        max_delay: 40.0,
        delays: 64,
        memory: 10.0,
        fit_tolerance: 0.01,
        gain_tolerance: 0.05,
        min_excited_time: 2.0,
        initial: SoptdModel::DEFAULT_START,
        rest_input: None,
    };

    /// The most samples of delayed input a setting may keep (the memory bound).
    pub const MAX_HISTORY: usize = 1 << 16;

    pub fn check(&self) -> Result<(), EstimatorError> {
        let bad = |m: String| Err(EstimatorError::Setting(m));
        let positive = [
            ("samplePeriod", self.sample_period),
            ("bandwidth", self.bandwidth),
            ("memory", self.memory),
            ("fitTolerance", self.fit_tolerance),
            ("gainTolerance", self.gain_tolerance),
        ];
        for (name, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} = {v}: must be finite and > 0"));
            }
        }
        if !(self.max_delay.is_finite() && self.max_delay >= 0.0) {
            return bad(format!("maxDelay = {}: must be finite and >= 0", self.max_delay));
        }
        if !(self.min_excited_time.is_finite() && self.min_excited_time >= 0.0) {
            return bad(format!(
                "minExcitedTime = {}: must be finite and >= 0",
                self.min_excited_time
            ));
        }
        if !(2..=256).contains(&self.delays) {
            return bad(format!("delays = {}: the bank holds 2 to 256 candidates", self.delays));
        }
        if self.history_len() > Self::MAX_HISTORY {
            return bad(format!(
                "maxDelay / samplePeriod = {:.0} samples: at most {} (raise samplePeriod or lower maxDelay)",
                self.max_delay / self.sample_period,
                Self::MAX_HISTORY - 3
            ));
        }
        // w h is what the filter's discretization resolves: a filter far faster than the
        // grid sees only the grid.
        if self.bandwidth * self.sample_period > 1.0 {
            return bad(format!(
                "bandwidth * samplePeriod = {}: must be <= 1 (the filter must be slower than the grid)",
                self.bandwidth * self.sample_period
            ));
        }
        self.initial
            .validate()
            .map_err(|e| EstimatorError::Setting(format!("initial model: {e}")))?;
        if let Some(u) = self.rest_input.filter(|u| !u.is_finite()) {
            return bad(format!("uRest = {u}: must be finite"));
        }
        Ok(())
    }

    /// Samples of u_f kept: enough for the largest delay and its interpolation.
    fn history_len(&self) -> usize {
        let n = (self.max_delay / self.sample_period).ceil();
        if n.is_finite() && n < (Self::MAX_HISTORY as f64) {
            n as usize + 3
        } else {
            usize::MAX
        }
    }

    /// The j-th of the `delays` candidate delays, 0 to `max_delay`, quadratically spaced
    /// (computed where used: the grid's hot path allocates no list of them).
    pub fn candidate_delay(&self, j: usize) -> f64 {
        let m = (self.delays - 1) as f64;
        self.max_delay * (j as f64 / m).powi(2)
    }
}

impl Default for Settings {
    fn default() -> Self {
        Settings::DEFAULT
    }
}

/// The three-lag filter's state for one signal: `x1, x2, x3` with `x3 = v_f`.
type Lags = [f64; 3];

/// Filtered value and its first two derivatives from the lags' states.
fn derivatives(x: &Lags, w: f64) -> (f64, f64, f64) {
    (x[2], w * (x[1] - x[2]), w * w * (x[0] - 2.0 * x[1] + x[2]))
}

/// The filter's transition over `delta` with the input `v0 + slope tau`: the exponential
/// of the augmented system `[x; v; slope]`, so a held input and a ramp are exact.
#[derive(Clone, Debug)]
struct Transition {
    delta: f64,
    e: SMatrix<f64, 5, 5>,
}

impl Transition {
    fn new(w: f64, delta: f64) -> Transition {
        let mut m = SMatrix::<f64, 5, 5>::zeros();
        // x1' = w (v - x1), x2' = w (x1 - x2), x3' = w (x2 - x3), v' = slope, slope' = 0.
        m[(0, 0)] = -w;
        m[(0, 3)] = w;
        m[(1, 0)] = w;
        m[(1, 1)] = -w;
        m[(2, 1)] = w;
        m[(2, 2)] = -w;
        m[(3, 4)] = 1.0;
        Transition {
            delta,
            e: (m * delta).exp(),
        }
    }

    fn apply(&self, x: &mut Lags, v0: f64, slope: f64) {
        let old = *x;
        for (i, xi) in x.iter_mut().enumerate() {
            *xi = self.e[(i, 0)] * old[0]
                + self.e[(i, 1)] * old[1]
                + self.e[(i, 2)] * old[2]
                + self.e[(i, 3)] * v0
                + self.e[(i, 4)] * slope;
        }
    }
}

/// Regressors of one candidate: (-y_f'', -y_f', u_f(t - L_a), u_f(t - L_b), 1).
const N: usize = 5;
/// Entries of the upper triangle of an N x N matrix.
const TRIANGLE: usize = N * (N + 1) / 2;

/// One candidate of the delay bank: the interval between two neighbouring delays L_a < L_b,
/// whose least squares has the delayed input at both, `K_a u_f(t - L_a) + K_b u_f(t - L_b)`
/// (an over-sized numerator): `K = K_a + K_b`, and the delay between them, `L_a + (L_b -
/// L_a) K_b / K`, at sub-sample resolution. Each keeps its own exponentially weighted
/// statistics, since each looks back by its own delays and the input before the first
/// sample is not known: a candidate starts accumulating only once its delayed inputs lie
/// after the start (and the filters' start-up has settled).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct Candidate {
    /// Upper triangle of the sums of products of the regressors, row by row.
    info: Vec<f64>,
    /// Sums of the regressors times y_f.
    rhs: Vec<f64>,
    /// Sum of y_f^2.
    yy: f64,
    /// Weighted count of samples.
    count: f64,
}

impl Default for Candidate {
    fn default() -> Self {
        Candidate {
            info: vec![0.0; TRIANGLE],
            rhs: vec![0.0; N],
            yy: 0.0,
            count: 0.0,
        }
    }
}

/// The least-squares fit of one candidate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    /// a2 = tau1 tau2, a1 = tau1 + tau2, K, c (the offset).
    pub a2: f64,
    pub a1: f64,
    pub k: f64,
    pub offset: f64,
    /// Where the delay lies between the candidate's two: K_b / K (0: at L_a, 1: at L_b).
    pub between: f64,
    /// Residual sum of squares of y_f.
    pub residual: f64,
    /// Residual per weighted sample: comparable between candidates that have seen
    /// different numbers of samples.
    pub mean_square: f64,
    /// Residual over the variance sum of y_f about its mean (1: nothing explained).
    pub fit_error: f64,
    /// Relative standard error of K.
    pub gain_error: f64,
    /// Weighted count of samples.
    pub count: f64,
}

impl Candidate {
    fn discount(&mut self, factor: f64) {
        self.info
            .iter_mut()
            .chain(self.rhs.iter_mut())
            .for_each(|v| *v *= factor);
        self.yy *= factor;
        self.count *= factor;
    }

    fn add(&mut self, phi: &[f64; N], y: f64, lambda: f64) {
        let mut n = 0;
        for i in 0..N {
            for k in i..N {
                self.info[n] = lambda * self.info[n] + phi[i] * phi[k];
                n += 1;
            }
            self.rhs[i] = lambda * self.rhs[i] + phi[i] * y;
        }
        self.yy = lambda * self.yy + y * y;
        self.count = lambda * self.count + 1.0;
    }

    /// Least squares, with a tiny ridge relative to the diagonal so a direction without
    /// information stays finite (its estimate is then not trusted: `gain_error` says so).
    fn fit(&self) -> Option<Fit> {
        if self.count < 2.0 * N as f64 {
            return None;
        }
        let mut r = SMatrix::<f64, N, N>::zeros();
        let mut n = 0;
        for i in 0..N {
            for k in i..N {
                r[(i, k)] = self.info[n];
                r[(k, i)] = self.info[n];
                n += 1;
            }
        }
        let f = SVector::<f64, N>::from_column_slice(&self.rhs);
        for i in 0..N {
            r[(i, i)] += 1e-12 * r[(i, i)].abs() + 1e-300;
        }
        let chol = r.cholesky()?;
        let theta = chol.solve(&f);
        let residual = (self.yy - theta.dot(&f)).max(0.0);
        let spread = (self.yy - self.rhs[N - 1] * self.rhs[N - 1] / self.count).max(0.0);
        let p = chol.inverse();
        let variance = residual / (self.count - N as f64).max(1.0);
        let k = theta[2] + theta[3];
        let gain_error = (variance * (p[(2, 2)] + 2.0 * p[(2, 3)] + p[(3, 3)]).max(0.0)).sqrt() / k.abs();
        Some(Fit {
            a2: theta[0],
            a1: theta[1],
            k,
            offset: theta[4],
            between: theta[3] / k,
            residual,
            mean_square: residual / self.count,
            fit_error: if spread > 0.0 {
                (residual / spread).min(1.0)
            } else {
                1.0
            },
            gain_error: if gain_error.is_finite() { gain_error } else { f64::MAX },
            count: self.count,
        })
    }
}

/// What "excited" means in this loop. The activity `|y_f'| + |K u_f'|` (how fast the
/// filtered signals move, in y's unit per second) is compared with what measurement noise
/// alone makes of it, from a robust running level of the second differences of y and u at
/// the grid (smooth signals have almost none; white noise of sd s has E|d2| = 2.76 s), and
/// with the size of the last excitation (a slowly decaying peak): a loop at rest, noise or
/// not, does not open the gate, so it neither forgets nor learns.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Gate {
    /// Running mean of |second difference| of y and of u.
    level_y: f64,
    level_u: f64,
    /// The last two grid samples of y and u (second differences need them).
    y_prev: [f64; 2],
    u_prev: [f64; 2],
    /// Grid samples seen (the levels are primed over the first ones).
    samples: u64,
    peak: f64,
    /// |K u_f'| while the gate is closed (u's noise at rest): the current block of
    /// REST_BLOCK closed samples (`rest_fill` of them), and the medians of the last
    /// REST_BLOCKS full blocks (`rest_blocks` of them, the next at `rest_next`).
    #[serde(default)]
    rest_block: [f64; REST_BLOCK],
    #[serde(default)]
    rest_fill: usize,
    #[serde(default)]
    rest_medians: [f64; REST_BLOCKS],
    #[serde(default)]
    rest_blocks: usize,
    #[serde(default)]
    rest_next: usize,
}

/// The median of `v` (the upper one of an even count), reordering it.
fn median(v: &mut [f64]) -> f64 {
    let n = v.len() / 2;
    *v.select_nth_unstable_by(n, f64::total_cmp).1
}

/// Closed samples in a block of the rest activity's median.
const REST_BLOCK: usize = 32;
/// Blocks whose medians' median is the rest level.
const REST_BLOCKS: usize = 16;

impl Gate {
    /// Time constant of the noise levels' average, s.
    const LEVEL_TIME: f64 = 100.0;
    /// Samples over which the levels are primed (a plain mean, no clipping).
    const PRIMING: u64 = 20;
    /// A second difference counts at most this many levels (a step's spike does not
    /// raise the noise level much; true noise of a larger sd raises it in a few times
    /// LEVEL_TIME).
    const CLIP: f64 = 4.0;
    /// E|second difference of white noise| / its sd: sqrt(6) sqrt(2 / pi).
    const D2_PER_SD: f64 = 1.954;
    /// Noise standard deviations of the activity that excitation must exceed.
    const SIGMAS: f64 = 8.0;
    /// Fraction of the last excitation's peak below which activity is rest.
    const PEAK_FRACTION: f64 = 1e-3;
    /// Time constant of the peak's decay, s.
    const PEAK_TIME: f64 = 1000.0;
    /// A normal variable's sd over its median |x|.
    const SD_PER_MEDIAN_ABS: f64 = 1.482_602_218_505_602;

    fn new() -> Gate {
        Gate {
            level_y: 0.0,
            level_u: 0.0,
            y_prev: [0.0; 2],
            u_prev: [0.0; 2],
            samples: 0,
            peak: 0.0,
            rest_block: [0.0; REST_BLOCK],
            rest_fill: 0,
            rest_medians: [0.0; REST_BLOCKS],
            rest_blocks: 0,
            rest_next: 0,
        }
    }

    /// The noise levels have had their priming samples: until then they are no measure of
    /// y's noise.
    fn primed(&self) -> bool {
        self.samples > Self::PRIMING + 2
    }

    fn level(level: f64, d2: f64, samples: u64, a: f64) -> f64 {
        let d2 = d2.abs();
        if samples <= Self::PRIMING {
            level + (d2 - level) / samples as f64
        } else {
            a * level + (1.0 - a) * d2.min(Self::CLIP * level)
        }
    }

    /// Whether the loop is excited at this grid sample; updates the trackers. `y`, `u`:
    /// the raw samples; `activity_y`, `activity_u` from the filters (|y_f'|, |K u_f'|);
    /// `gain` the model's K; `w`, `h` the filter bandwidth and grid period.
    #[allow(clippy::too_many_arguments)]
    fn open(&mut self, y: f64, u: f64, activity_y: f64, activity_u: f64, gain: f64, w: f64, h: f64) -> bool {
        let activity = activity_y + activity_u;
        self.samples += 1;
        if self.samples >= 3 {
            let a = (-h / Self::LEVEL_TIME).exp();
            let n = self.samples - 2;
            self.level_y = Self::level(self.level_y, y - 2.0 * self.y_prev[1] + self.y_prev[0], n, a);
            self.level_u = Self::level(self.level_u, u - 2.0 * self.u_prev[1] + self.u_prev[0], n, a);
        }
        self.y_prev = [self.y_prev[1], y];
        self.u_prev = [self.u_prev[1], u];
        self.peak = activity.max(self.peak * (-h / Self::PEAK_TIME).exp());
        if !self.primed() {
            return false;
        }
        // The filtered derivative of white noise of sd s sampled at h: sd s (h w^3 / 16)^0.5.
        let derivative_noise = (h * w * w * w / 16.0).sqrt();
        let white_y = self.level_y / Self::D2_PER_SD * derivative_noise;
        let white_u = gain.abs() * self.level_u / Self::D2_PER_SD * derivative_noise;
        // u's part, from its own level at rest when that is lower: in closed loop u's noise
        // is the controller's answer to y's, high-passed by the derivative, so its second
        // differences (white noise assumed) overstate what reaches the filtered derivative
        // (Kd 0.23, y noise of sd 0.01: the threshold 0.082, |K u_f'| at rest about 0.0005,
        // a set-point step of 0.14 at most 0.065, and the gate stayed shut while a switch to
        // P1(20) waited out its 13 s delay). The median of the recent blocks' medians of
        // |K u_f'| while the gate is closed. y's part stays as it is: lowered too, noise
        // opened the gate at rest and the model drifted (10 000 s at one set-point).
        let noise_u = if self.rest_blocks > 0 {
            let mut m = self.rest_medians;
            white_u.min(Self::SD_PER_MEDIAN_ABS * median(&mut m[..self.rest_blocks]))
        } else {
            white_u
        };
        let noise = white_y + noise_u;
        let open = activity > (Self::SIGMAS * noise).max(Self::PEAK_FRACTION * self.peak);
        if !open {
            self.rest_block[self.rest_fill] = activity_u;
            self.rest_fill += 1;
            if self.rest_fill == REST_BLOCK {
                let mut b = self.rest_block;
                self.rest_medians[self.rest_next] = median(&mut b);
                self.rest_next = (self.rest_next + 1) % REST_BLOCKS;
                self.rest_blocks = (self.rest_blocks + 1).min(REST_BLOCKS);
                self.rest_fill = 0;
            }
        }
        open
    }
}

/// The estimator's whole state: what a saved FMU state holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Estimator {
    settings: Settings,
    /// Time, u (held from it) and y of the last sample; None before the first.
    last: Option<(f64, f64, f64)>,
    /// Time of the next grid instant.
    next_grid: f64,
    u_lags: Lags,
    y_lags: Lags,
    /// u_f at the grid instants, a ring of `history_len` (the newest at `head`).
    history: Vec<f64>,
    head: usize,
    bank: Vec<Candidate>,
    /// The first time a candidate's delayed input may come from: the first sample plus
    /// the filters' start-up (before the first sample the input is not known).
    known_from: f64,
    gate: Gate,
    published: SoptdModel,
    /// Whether the published model came from data.
    identified: bool,
    /// Whether the latest fit passed every check.
    valid: bool,
    /// Residual / variance of the latest fit (1 before any).
    fit_error: f64,
    /// Relative standard error of K of the latest fit.
    gain_error: f64,
    /// How many grid samples were excited (a count, for the curious and the tests).
    excited_samples: u64,
    /// Grid samples at rest since the last excited one.
    rest_samples: u64,
    /// The raw u and y at the last RECENT grid samples (a ring, the oldest at
    /// `recent_head`): a new experiment starts from the oldest. The gate opens a few samples
    /// after the change that excites it (the filtered activity takes that long to rise), so
    /// the last sample at rest may already hold a set-point's kick in u.
    recent_uy: [(f64, f64); RECENT],
    recent_head: usize,
    /// The set-point at the last sample (None: not given).
    #[serde(default)]
    setpoint: Option<f64>,
    /// y measured at the last set-point change, while no excited grid sample has taken it
    /// yet: a set-point change starts a new experiment, whose response is judged from this
    /// y (y at the change itself is no response to it).
    #[serde(default)]
    setpoint_y: Option<f64>,
    /// The response awaited since a new experiment began: until y moves, the delay is at
    /// least the time elapsed (a switch to a process with a longer delay shows first as
    /// a response that does not come).
    awaited: Option<Awaited>,
    /// The published model before the response watch raised its delay (the last model from
    /// data, or the initial one), while no valid fit has replaced the raised one: a
    /// set-point change puts it back (see `sample_with_setpoint`).
    #[serde(default)]
    unraised: Option<SoptdModel>,
    /// The estimate a run of agreeing estimates started from, and the run's length in
    /// excited samples: a model is published only once the estimate has settled.
    reference: Option<SoptdModel>,
    /// The reference model simulated from the run's start on the filtered input: a fit
    /// of the equation error can be good where the model's own response is not (a fast
    /// process under a sluggish controller fitted with tau1 = 6 s for 1 s), so a model is
    /// published only when its simulation follows the filtered y too.
    simulation: Option<Simulation>,
    agreeing: u64,
    #[serde(skip)]
    transitions: Option<(Transition, Transition)>,
}

/// A model's response to the filtered input, simulated from a start where it agreed with
/// the filtered y (value and slope), and how far the filtered y went from it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Simulation {
    model: SoptdModel,
    offset: f64,
    /// The two lags' states (the second is the output).
    x: [f64; 2],
    y_start: f64,
    /// Sums over the run of (simulated - y_f)^2, and of (y_f - y_start)^2 over its excited
    /// samples (`count_excursion`).
    error: f64,
    excursion: f64,
}

impl Simulation {
    fn start(model: SoptdModel, offset: f64, yf: f64, yd: f64) -> Simulation {
        Simulation {
            model,
            offset,
            x: [yf + model.tau2 * yd, yf],
            y_start: yf,
            error: 0.0,
            excursion: 0.0,
        }
    }

    /// One grid period with the delayed filtered input `u` held, exactly; then compared
    /// with `yf`.
    fn advance(&mut self, u: f64, yf: f64, h: f64) {
        let m = self.model;
        let v = m.k * u + self.offset;
        let [x1, x2] = self.x;
        let a1 = (-h / m.tau1.max(1e-300)).exp();
        let next1 = v + (x1 - v) * a1;
        let next2 = if m.tau2 <= 1e-9 * m.tau1 {
            next1
        } else {
            // Equal lags are the limit of distinct ones; nudged apart, the formula holds to
            // about 1e-9.
            let t2 = if (m.tau1 - m.tau2).abs() < 1e-6 * m.tau1 {
                m.tau2 * (1.0 - 1e-6)
            } else {
                m.tau2
            };
            let a2 = (-h / t2).exp();
            a2 * x2 + v * (1.0 - a2) + (x1 - v) * m.tau1 / (m.tau1 - t2) * (a1 - a2)
        };
        self.x = [next1, next2];
        self.error += (next2 - yf) * (next2 - yf);
    }

    /// The excursion of an excited sample's `yf` counts. A sample at rest shows no
    /// response, and its error counts but its excursion does not: counted, a long rest
    /// diluted a fit's transient error until any model of the right gain passed (the
    /// continuous scenario with noise, seed 43: 40 s after P2(0.15) had settled, a fit with
    /// tau1 = 3.7 s for 1.0 s passed, and the gains it scheduled took u to -10 and y from
    /// 1.82 to 0.83 for a set-point of 1.83).
    fn count_excursion(&mut self, yf: f64) {
        self.excursion += (yf - self.y_start) * (yf - self.y_start);
    }

    /// Whether the simulation's RMS error is within `tolerance` of y_f's RMS excursion.
    fn follows(&self, tolerance: f64) -> bool {
        self.excursion > 0.0 && self.error <= tolerance * tolerance * self.excursion
    }
}

/// A new experiment's start: its time, and u and y before it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Awaited {
    since: f64,
    u0: f64,
    y0: f64,
    /// The largest change of y the model expects of the input's change so far (u may come
    /// back through u0 while the response is awaited: a PI's kick, then its integral).
    expected: f64,
    /// The published model's delay and lags (smaller, larger) when the watch first raised
    /// its delay (None before): what the raised model is judged against and made from.
    #[serde(default)]
    before: Option<(f64, f64, f64)>,
    /// When the expected change first passed each of `Estimator::JUDGED`'s multiples of
    /// what the noise lets be seen of y (None before): the response is awaited from then.
    #[serde(default)]
    visible_since: [Option<f64>; 2],
    /// The same watch on averages of u and y (see `MeanWatch`).
    #[serde(default)]
    mean: MeanWatch,
}

/// The response watch's test on averages: white noise of sd s averaged over n samples has
/// sd s / n^0.5, so a change of y's average can be told from the noise at a small fraction
/// of what one sample needs, and a small change of u judged: a step of 0.011, about one
/// noise sd, into P1(24) (L = 17 s) under P2's model (L = 1 s) moved u by less than the
/// sample test can judge (K |u - u0| peaked at 0.15, and it needs 0.16), and P2's gains
/// swung y on P1(24) with growing half-waves 60 s long (the identified continuous scenario
/// with noise, seed 34). The averages are exponential, of time constant `AVERAGE_TIME`,
/// started at the watch's start; their reference is the mean of the watch's first
/// `2 AVERAGE_TIME` (the same variance), taken after them (a switch may move y at the change
/// itself, and u's kick at the change is the sample test's). u's average lags u as y's lags
/// y, so the lags' start is judged as for a sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
struct MeanWatch {
    /// The exponential averages of u and y (from the first sample).
    average: Option<(f64, f64)>,
    /// Sums of u and y over the first samples, and their count, until the reference is
    /// taken.
    sums: (f64, f64),
    count: u32,
    /// The means of u and y over the watch's first samples.
    reference: Option<(f64, f64)>,
    /// The largest change of y the model expects of u's average since the reference.
    expected: f64,
    /// When `expected` first passed each of `Estimator::JUDGED`'s multiples of what the
    /// noise lets be seen of y's average.
    visible_since: [Option<f64>; 2],
}

impl MeanWatch {
    /// The time constant of the averages, s: the sample test sees the fast responses.
    const AVERAGE_TIME: f64 = 1.0;

    /// The weight the average keeps at each grid sample of period `h`, and the samples of
    /// the reference (the same noise variance: `(1 - a) / (1 + a)` of it is `1 / n`).
    fn weights(h: f64) -> (f64, u32) {
        let a = (-h / Self::AVERAGE_TIME).exp();
        (a, ((1.0 + a) / (1.0 - a)).round().max(1.0) as u32)
    }

    /// What can be seen of y's average, given `seen` of a sample, with a reference of `n`
    /// samples (both against a reference: a sample against a sample, the average against
    /// the reference mean).
    fn seen(seen: f64, n: u32) -> f64 {
        seen / (n as f64).sqrt()
    }

    /// The grid sample `u`, `y` at `g`, with `weights` of its period; the model's gain `k`,
    /// and what can be seen of y's average `seen`.
    fn sample(&mut self, g: f64, (a, n): (f64, u32), u: f64, y: f64, k: f64, seen: f64) {
        let (au, ay) = self
            .average
            .map_or((u, y), |(au, ay)| (a * au + (1.0 - a) * u, a * ay + (1.0 - a) * y));
        self.average = Some((au, ay));
        let Some((u0, _)) = self.reference else {
            self.sums = (self.sums.0 + u, self.sums.1 + y);
            self.count += 1;
            if self.count >= n {
                let n = self.count as f64;
                self.reference = Some((self.sums.0 / n, self.sums.1 / n));
            }
            return;
        };
        self.expected = self.expected.max((k * (au - u0)).abs());
        for (since, (multiple, _)) in self.visible_since.iter_mut().zip(Estimator::JUDGED) {
            if since.is_none() && self.expected > multiple * seen {
                *since = Some(g);
            }
        }
    }

    /// Whether y's average has left its reference by more than `seen` and 1 % of
    /// `expected` (the sample test's).
    fn moved(&self, seen: f64, expected: f64) -> bool {
        match (self.average, self.reference) {
            (Some((_, y)), Some((_, y0))) => (y - y0).abs() > seen.max(0.01 * expected),
            _ => false,
        }
    }
}

impl Awaited {
    /// A watch from `since`, the input's change from `u0` expected to change y by `expected`
    /// so far, y judged from `y0`.
    fn new(since: f64, u0: f64, y0: f64, expected: f64) -> Awaited {
        Awaited {
            since,
            u0,
            y0,
            expected,
            before: None,
            visible_since: [None; 2],
            mean: MeanWatch::default(),
        }
    }
}

/// Grid samples of u and y kept for where a new experiment starts (1 s at the default grid).
const RECENT: usize = 20;

/// What the latest fit says, published or not.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    pub model: SoptdModel,
    pub fit: Fit,
}

impl Estimator {
    /// Filter time constants (1 / bandwidth) after the first sample before any is used,
    /// unless the rest input is known: the filters start at rest under the first sample's
    /// u, which the loop may not have been.
    const SETTLE: f64 = 12.0;
    /// Rest before an excitation that starts a new experiment, s.
    const REST_TIME: f64 = 5.0;
    /// The largest smaller lag of a model whose delay the response watch has raised, as a
    /// fraction of the bound on that delay (see `await_response`): P1(24), the bench's
    /// process of the seeds that needed it, has lags of 0.25 times its delay.
    const LATE_LAG_SHARE: f64 = 0.25;
    /// The delay published while a response is late, as a multiple of the bound (the time
    /// it has been late; see `await_response`). The bound is only what the delay is at
    /// least: when the moment of looking is as likely anywhere in the wait, the delay is
    /// beyond twice the time waited as often as below it (Gott's argument), so twice the
    /// bound is the even guess. At the bound itself, the gains scheduled as y waited were
    /// always those of the shortest delay the process could still have, and the integral
    /// wound u up by the time y moved: a cold start on P1(26), r = 1.87 (the continuous
    /// scenario's seed 3), took u from 2.4 to 4.1 (the process needs 1.87) and y overshot to
    /// 4.05; at twice the bound, u to 2.7 and y to 2.69.
    const LATE_DELAY_FACTOR: f64 = 2.0;
    /// How the response watch judges a change of input (see `await_response`): from when it
    /// first passed this many times what the noise lets be seen of y, less this share of the
    /// model's tau1 + tau2 (the lags' start).
    const JUDGED: [(f64, f64); 2] = [(3.0, 0.1), (2.0, 0.84)];
    /// Weight left to the data before a new experiment.
    const EPISODE_DISCOUNT: f64 = 0.02;
    /// How far (relative) the estimate's K and residence time may wander in a run of
    /// agreeing estimates.
    const AGREEMENT: f64 = 0.05;
    /// Largest RMS error of the reference model's simulation, as a fraction of the
    /// filtered y's RMS excursion over the run.
    const SIMULATION_TOLERANCE: f64 = 0.1;
    /// Candidates whose residual is within this fraction of the best's are ties, and the
    /// longest delay among them wins (100 seeds of the identified grid scenario, before the
    /// set-point input: ITAE ratio medians PID 1.077, FOPID 1.363, 1 seed with a diverged
    /// run; the smallest residual alone: 1.100, 1.408, 2 seeds). 30 %, not 10 %: an inverse
    /// response (P4) is fitted best with a shorter delay than eq. 1's reduction gives it
    /// (P4(0.87): 0.65 s for 1.26 s), which schedules gains too high for it; in 30 seeds of
    /// the continuous scenario the ITAE ratios' medians went from 1.159 / 1.352 (PID /
    /// FOPID) to 1.086 / 1.318, P4's from 1.58 / 1.88 to 1.08 / 1.41, and with noise the
    /// FOPID's from 1.474 to 1.233 (60 %: 1.089 / 1.265, with noise 1.197 / 1.249, the
    /// grid's FOPID 1.152 against 1.088). In 100 seeds, with judging at rest too, P4 gained
    /// in every scenario but the medians moved both ways (README, "Identified scheduling").
    const DELAY_TIE: f64 = 0.3;

    pub fn new(settings: Settings) -> Result<Estimator, EstimatorError> {
        settings.check()?;
        Ok(Estimator {
            settings,
            last: None,
            next_grid: 0.0,
            u_lags: [0.0; 3],
            y_lags: [0.0; 3],
            history: vec![0.0; settings.history_len()],
            head: 0,
            bank: vec![Candidate::default(); settings.delays - 1],
            known_from: 0.0,
            gate: Gate::new(),
            published: settings.initial,
            identified: false,
            valid: false,
            fit_error: 1.0,
            gain_error: f64::MAX,
            excited_samples: 0,
            rest_samples: 0,
            recent_uy: [(0.0, 0.0); RECENT],
            recent_head: 0,
            setpoint: None,
            setpoint_y: None,
            awaited: None,
            unraised: None,
            reference: None,
            simulation: None,
            agreeing: 0,
            transitions: None,
        })
    }

    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The model to schedule on: the last valid estimate, or the initial model.
    pub fn model(&self) -> SoptdModel {
        self.published
    }

    /// Whether the latest fit is valid (and so is the published model).
    pub fn valid(&self) -> bool {
        self.valid
    }

    /// Whether the published model was identified from data (not the initial one).
    pub fn identified(&self) -> bool {
        self.identified
    }

    /// Residual of the latest fit over the variance of the excited data in memory.
    pub fn fit_error(&self) -> f64 {
        self.fit_error
    }

    /// Relative standard error of the latest fit's K.
    pub fn gain_error(&self) -> f64 {
        self.gain_error
    }

    /// Excited data in memory, in seconds (the weighted count of excited samples times
    /// the grid period): the measure of excitation.
    pub fn excited_time(&self) -> f64 {
        self.bank.iter().map(|c| c.count).fold(0.0, f64::max) * self.settings.sample_period
    }

    /// Excited grid samples since the start.
    pub fn excited_samples(&self) -> u64 {
        self.excited_samples
    }

    /// The largest entry of the normalized inverse information: the covariance's size, to
    /// show it stays bounded.
    pub fn covariance_scale(&self) -> f64 {
        let mut worst: f64 = 0.0;
        for f in self.bank.iter().filter_map(Candidate::fit) {
            worst = worst.max(f.gain_error);
        }
        worst
    }

    /// `sample` with the loop's set-point r at t (from t on): a change of r starts a new
    /// experiment at the next excited grid instant (without r, only a rest of REST_TIME
    /// does). A refused sample changes nothing.
    pub fn sample_with_setpoint(&mut self, t: f64, u: f64, y: f64, r: f64) -> Result<(), EstimatorError> {
        if !r.is_finite() {
            return Err(EstimatorError::NotFinite { name: "r", value: r });
        }
        let u_before = self.last.map(|(_, u, _)| u);
        self.sample(t, u, y)?;
        if let Some(before) = self.setpoint.filter(|&before| before != r) {
            self.setpoint_y = Some(y);
            // The response watch starts at the change itself, from u before it: on a small
            // change the gate may open much later (see `grid_sample`).
            if let Some(u0) = u_before {
                self.awaited = Some(Awaited::new(t, u0, y, 0.0));
            }
            // A raised delay is a bound from one experiment's late response, not an
            // identified model: kept through the next, the cautious controller it schedules
            // moved u too little for the gate to open, and no fit was valid again (the
            // continuous scenario with noise, seed 5: raised to 27 s on P1(35) and 29 s on P1(30),
            // held through P4(0.18) to the run's end). The next set-point change starts from the
            // model before the raise, and its own watch raises the delay again if the response
            // is late again. Unless the change is too small for its response to be judged in
            // the noise (below the smaller of `JUDGED`'s multiples of what can be seen): its
            // watch could never raise the delay again, and the model before the raise, often
            // the initial one, ran unguarded on the new process (the continuous scenario with
            // noise, seeds 69 and 94: steps of -0.0025 and 0.014 from a delay raised to 20 and
            // 25 s back to 0.5 s on P1(15) and P1(33), whose loops then wound u up until |e|
            // was 0.35 and 0.25, 140 and 18 times the step).
            let smallest_judged = Self::JUDGED.iter().map(|j| j.0).fold(f64::INFINITY, f64::min);
            let judged = (r - before).abs() >= smallest_judged * self.seen();
            if judged {
                if let Some(model) = self.unraised.take() {
                    self.published = model;
                }
            }
        }
        self.setpoint = Some(r);
        Ok(())
    }

    /// The measurement at `t`: the input u applied from t on (held until the next sample),
    /// the output y measured at t. Samples must come at non-decreasing times; the
    /// estimator's grid instants between two samples are processed when the second comes.
    pub fn sample(&mut self, t: f64, u: f64, y: f64) -> Result<(), EstimatorError> {
        for (name, value) in [("t", t), ("u", u), ("y", y)] {
            if !value.is_finite() {
                return Err(EstimatorError::NotFinite { name, value });
            }
        }
        let Some((t0, u0, y0)) = self.last else {
            // At rest before the first sample: every lag at its input, the history full.
            // Under the known rest input the first sample's u is a step the filters see, and
            // every delayed input is known from the start; under the first u the step that
            // brought u there, if any, is not seen, and the filters' start-up is not fitted.
            let rest = self.settings.rest_input;
            let before = rest.unwrap_or(u);
            self.u_lags = [before; 3];
            self.y_lags = [y; 3];
            self.history.fill(before);
            self.next_grid = t + self.settings.sample_period;
            self.known_from = match rest {
                Some(_) => t - self.settings.max_delay,
                None => t + Self::SETTLE / self.settings.bandwidth,
            };
            // The start is a new experiment too. Without the rest input the input before it
            // is not known, so the loop is taken to have rested where the initial model puts
            // y0 (y = K0 u).
            let u_before = rest.unwrap_or(y / self.settings.initial.k);
            self.awaited = Some(Awaited::new(t, u_before, y, 0.0));
            self.last = Some((t, u, y));
            return Ok(());
        };
        if t < t0 {
            return Err(EstimatorError::TimeBackwards { from: t0, to: t });
        }
        let h = self.settings.sample_period;
        let span = t - t0;
        let slope = if span > 0.0 { (y - y0) / span } else { 0.0 };
        let snap = 1e-9 * h;
        let mut at = t0;
        // Each grid instant in (t0, t]: filter to it, then the regression there.
        while self.next_grid <= t + snap {
            let g = self.next_grid.min(t);
            self.propagate(g - at, u0, y0 + slope * (at - t0), slope);
            at = g;
            self.grid_sample(u0, y0 + slope * (g - t0));
            self.next_grid += h;
        }
        if t > at {
            self.propagate(t - at, u0, y0 + slope * (at - t0), slope);
        }
        self.last = Some((t, u, y));
        Ok(())
    }

    /// The filters over `delta` with u held at `u` and y = `y_start + slope tau`.
    fn propagate(&mut self, delta: f64, u: f64, y_start: f64, slope: f64) {
        if delta <= 0.0 {
            return;
        }
        let w = self.settings.bandwidth;
        let h = self.settings.sample_period;
        let (grid, other) = self
            .transitions
            .get_or_insert_with(|| (Transition::new(w, h), Transition::new(w, h)));
        // The grid's transition when delta is the grid period (up to rounding of the
        // importer's time); otherwise the last other one, made again when delta changes.
        let step = if (delta - h).abs() <= 1e-9 * h {
            &*grid
        } else {
            if other.delta != delta {
                *other = Transition::new(w, delta);
            }
            &*other
        };
        step.apply(&mut self.u_lags, u, 0.0);
        step.apply(&mut self.y_lags, y_start, slope);
    }

    /// The regression at a grid instant, where the raw input is `u` and the output `y`.
    fn grid_sample(&mut self, u: f64, y: f64) {
        let s = self.settings;
        let (w, h) = (s.bandwidth, s.sample_period);
        let (uf, ud, _) = derivatives(&self.u_lags, w);
        let (yf, yd, ydd) = derivatives(&self.y_lags, w);
        let n = self.history.len();
        self.head = (self.head + 1) % n;
        self.history[self.head] = uf;

        let g = self.next_grid;
        if let Some(sim) = &mut self.simulation {
            let ul = delayed(&self.history, self.head, sim.model.l / h);
            sim.advance(ul, yf, h);
        }
        self.await_response(g, u, y);
        let (activity_y, activity_u) = (yd.abs(), (self.published.k * ud).abs());
        let start = self.recent_uy[self.recent_head];
        self.recent_uy[self.recent_head] = (u, y);
        self.recent_head = (self.recent_head + 1) % RECENT;
        if !self.gate.open(y, u, activity_y, activity_u, self.published.k, w, h) {
            self.rest_samples += 1;
            // The experiment's estimate, not yet settled when the loop came to rest, goes on
            // being judged: the data and so the estimate no longer change, and its
            // simulation goes on being checked against y as the loop settles. Otherwise a
            // response that comes to rest before a run of agreeing estimates is long enough
            // (the heater's cold start: the gate shut at 29 s, a run of 6.7 s needed, the
            // estimate's residence time still rising 1 % a second until 25 s) is never
            // published. Not while a response is awaited: the watch's raised delay stays.
            // The simulation's error at rest counts, its excursion does not
            // (`Simulation::count_excursion`).
            if !self.valid && self.reference.is_some() && self.awaited.is_none() && self.setpoint_y.is_none() {
                self.judge(yf, yd);
            }
            return;
        }
        if let Some(sim) = &mut self.simulation {
            sim.count_excursion(yf);
        }
        // A new excitation after a rest, or after a set-point change, is a new experiment
        // (in the paper's scenario the plant switches with the set-point): what the loop did
        // before it is discounted, so a changed process is not fitted together with the old
        // one for long. The set-point tells what rest cannot: a loop still settling slowly
        // never rests, and a model kept valid through a switch from P3(5) to P4(1) was
        // re-fitted 0.2 s after it on the old data with L = 0.04 s (the schedule's gains
        // ran away on P4's inverse response).
        if self.rest_samples as f64 * h >= Self::REST_TIME || self.setpoint_y.is_some() {
            for c in &mut self.bank {
                c.discount(Self::EPISODE_DISCOUNT);
            }
            self.reference = None;
            self.simulation = None;
            self.agreeing = 0;
            // What the input did since `start` counts (a kick that has decayed by now). The
            // output is judged from where it was at the set-point change, when one started
            // the experiment: a plant switched with it may jump there (the bench's new process
            // at rest under a noisy u: +0.24 at a switch to P1(18)), and judged from before,
            // that jump ended the watch at once and the old 1.2 s delay stayed in force for
            // a delay of 12 s (the continuous scenario with noise, seed 53).
            //
            // Given the set-point, a watch begun longer ago than the recent samples reach (at
            // the set-point change itself) and still waiting is kept: the gate opens late on a
            // small change, or opens and shuts with the noise, while the response is still
            // to come (a step of 0.012 into P1(35) under noise of sd 0.01: opened 38 s after
            // the change, when y had begun to move, a watch from then saw y move at once).
            let (u0, y_before) = start;
            let setpoint_y = self.setpoint_y.take();
            let waiting = self.setpoint.is_some() && self.awaited.is_some_and(|a| a.since < g - h - RECENT as f64 * h);
            if !waiting {
                let y0 = setpoint_y.unwrap_or(y_before);
                let k = self.published.k;
                let expected = self
                    .recent_uy
                    .iter()
                    .fold(0.0, |m: f64, &(ui, _)| m.max((k * (ui - u0)).abs()));
                self.awaited = Some(Awaited::new(g - h, u0, y0, expected));
            }
        }
        self.rest_samples = 0;
        self.excited_samples += 1;
        let lambda = (-h / s.memory).exp();
        for (j, c) in self.bank.iter_mut().enumerate() {
            let (la, lb) = (s.candidate_delay(j), s.candidate_delay(j + 1));
            if g - lb < self.known_from {
                continue;
            }
            let ua = delayed(&self.history, self.head, la / h);
            let ub = delayed(&self.history, self.head, lb / h);
            c.add(&[-ydd, -yd, ua, ub, 1.0], yf, lambda);
        }
        self.judge(yf, yd);
    }

    /// The smallest change of y that can be told from its noise: 8 sd by the gate's noise
    /// level on y (from y's second differences, which a loop's smooth motion raises little:
    /// near 0 without noise).
    fn seen(&self) -> f64 {
        Gate::SIGMAS * self.gate.level_y / Gate::D2_PER_SD
    }

    /// The response watch of a new experiment (or of a set-point change): while y has not
    /// left where it was by more than noise (8 sd) and 1 % of what the model expects of the
    /// input's change, the delay is at least the time since that change became large enough
    /// to be seen (less the model's lags' start; `JUDGED`), and the published model's L is
    /// raised to `LATE_DELAY_FACTOR` times that bound (the controller then schedules on a
    /// longer delay: smaller gains before the process has shown what it is), with the smaller
    /// lag capped at a quarter of the bound and the excess folded by the half rule. A change
    /// too small to be seen in the noise (twice the 8 sd) judges nothing until it grows. The
    /// same is judged on averages of u and y (`MeanWatch`), which see a change of a sixth
    /// of that size: y has moved when either has, and the bound is the larger of the two. The
    /// watch ends when y moves or the time since it began, less a tenth of the lags, passes
    /// `max_delay`.
    fn await_response(&mut self, g: f64, u: f64, y: f64) {
        let seen = self.seen();
        let k = self.published.k;
        let Some(a) = &mut self.awaited else {
            return;
        };
        let weights = MeanWatch::weights(self.settings.sample_period);
        let seen_mean = MeanWatch::seen(seen, weights.1);
        a.mean.sample(g, weights, u, y, k, seen_mean);
        let so_far = a.expected;
        a.expected = a.expected.max((k * (u - a.u0)).abs());
        for (since, (multiple, _)) in a.visible_since.iter_mut().zip(Self::JUDGED) {
            if since.is_none() {
                // A change this large before this sample (the kick the watch began with)
                // counts from the watch's start.
                if so_far > multiple * seen {
                    *since = Some(a.since);
                } else if a.expected > multiple * seen {
                    *since = Some(g);
                }
            }
        }
        let a = *a;
        let expected = a.expected;
        // Until the noise level is primed (the gate's first samples, 1 s) y's noise cannot be
        // told from a response: taken as one, the difference of two noise samples ended the
        // start's watch at its first sample, and a cold start under noise kept the initial
        // model's 0.5 s delay while a slow process had not answered (the continuous scenario
        // with noise, 10 of its 14 divergences: the initial gains wound u up to 4.7, 8.6
        // times what P1(21) needed, before y moved, and the loop swung between u's limits).
        if !self.gate.primed() {
            return;
        }
        let moved = (y - a.y0).abs() > seen.max(0.01 * expected) || a.mean.moved(seen_mean, expected);
        let p = self.published;
        let (l0, small, large) = a.before.unwrap_or((p.l, p.tau1.min(p.tau2), p.tau1.max(p.tau2)));
        // The lags' start, of the lags before the watch changed them.
        let from_start = g - a.since - 0.1 * (small + large);
        if moved || expected == 0.0 || from_start > self.settings.max_delay {
            self.awaited = None;
            return;
        }
        // A change still too small to be seen in the noise judges nothing yet, but the
        // watch stays: in a loop the integral keeps moving u while y waits out a long delay
        // (a set-point step of 0.012 into P1(35), L = 26 s: the change expected of u grew
        // from 0.006 to 0.15 before y moved; dropped at its first sample, the watch left the
        // old 0.5 s delay in force and the loop diverged, the continuous scenario's seed 93).
        // A change is judged from when it first passed a multiple of what can be seen, less
        // the time the model's lags take to pass the fraction of their step that makes it
        // visible (JUDGED, the larger bound of the two): 3 times, less a tenth of the lags
        // (the rule the bench was tuned with, from the watch's start for a set-point's
        // kick), and 2 times, less 0.84 (tau1 + tau2), when two equal lags pass half their
        // step (0.69 tau1 for one). With noise of sd 0.01 the integral's ramp of seed 93
        // peaked at 0.21, below the 0.24 of 3 times, and the 0.5 s delay stayed in force
        // for the 45 s y waited; judged from the watch's start once it passed, the bound ran
        // to max_delay before y could move so much (the change at the start was 0.04).
        let Some(bound) = a
            .visible_since
            .iter()
            .zip(Self::JUDGED)
            .chain(a.mean.visible_since.iter().zip(Self::JUDGED))
            .filter_map(|(since, (_, lags))| since.map(|v| g - v - lags * (small + large)))
            .reduce(f64::max)
        else {
            return;
        };
        // The response is later than the model's: the process is not the one the lags were
        // identified on, and its lags are unknown. SIMC's derivative time is the smaller lag:
        // kept as it was, a long lag with the raised delay scheduled a large derivative (a
        // switch from P3(16.8), tau 16.8, to P1(24), tau 4.1 and L 16.7: Kd 7.0, and the loop
        // oscillated with a period of 45 s to 3.6 times the step, the continuous scenario's
        // seeds 8 and 47). So the smaller lag is capped at LATE_LAG_SHARE of the bound,
        // and the excess is folded into the delay and the larger lag by Skogestad's half rule
        // (half of it to each). The whole lag folded (tau2 = 0) took every such model out of
        // the schedule's domain to a sluggish PI, small lags too: the grid scenario's P1
        // segments went from a median of 1.01 to 1.35 times the oracle's ITAE.
        //
        // Late means the bound beyond the delay before the watch raised it. The raised
        // model's delay has the fold's half in it too, an approximation of the same lags and
        // no evidence of lateness: compared with that, a large fold raised the model before
        // its response could be late, at every set-point change from a model with lags about
        // its delay (P4's). The delay published is LATE_DELAY_FACTOR times the bound, the
        // fold's half added.
        if bound > l0 {
            let kept = small.min(Self::LATE_LAG_SHARE * bound);
            let fold = 0.5 * (small - kept);
            if let Some(w) = &mut self.awaited {
                w.before = Some((l0, small, large));
            }
            self.unraised.get_or_insert(self.published);
            self.published.l = Self::LATE_DELAY_FACTOR * bound + fold;
            self.published.tau1 = large + fold;
            self.published.tau2 = kept;
            self.valid = false;
        }
    }

    /// The best candidate's fit and its model (None before any fit, or when the best is
    /// not a physical SOPTD).
    pub fn estimate(&self) -> Option<Estimate> {
        let s = &self.settings;
        let fits: Vec<Option<Fit>> = self.bank.iter().map(Candidate::fit).collect();
        // Candidates that have seen (nearly) as much excited data as the most: one still
        // waiting for its delayed inputs to be known is not compared on less data.
        let most = fits.iter().flatten().map(|f| f.count).fold(0.0, f64::max);
        // The best physical model among them, of the process's action (K0's sign): an
        // estimate of the other sign is a transient (an inverse response's start, a mixture
        // of two processes), not the process.
        let sign = s.initial.k.signum();
        let physical: Vec<(SoptdModel, Fit)> = fits
            .iter()
            .enumerate()
            .filter_map(|(j, f)| {
                let f = f.filter(|f| f.count >= 0.9 * most && f.k * sign > 0.0)?;
                let (la, lb) = (s.candidate_delay(j), s.candidate_delay(j + 1));
                let l = la + (lb - la) * f.between.clamp(0.0, 1.0);
                soptd_of(f.a2, f.a1, f.k, l).map(|m| (m, f))
            })
            .collect();
        // Among the near-ties of the best (within DELAY_TIE of its residual) the longest
        // delay: where the data cannot tell a delay from a lag (a slow process seen for less
        // than its residence time, an inverse response's start), the longer delay schedules
        // the more cautious controller.
        let best = physical.iter().map(|(_, f)| f.mean_square).min_by(f64::total_cmp)?;
        let (model, fit) = physical
            .into_iter()
            .filter(|(_, f)| f.mean_square <= (1.0 + Self::DELAY_TIE) * best)
            .max_by(|a, b| a.0.l.total_cmp(&b.0.l))?;
        Some(Estimate { model, fit })
    }

    /// Publishes the latest estimate if it passes every check; `yf`, `yd`: the filtered y
    /// and its slope now (where a new reference's simulation starts).
    fn judge(&mut self, yf: f64, yd: f64) {
        let s = self.settings;
        let estimate = self.estimate();
        let (fit_error, gain_error) = match &estimate {
            Some(e) => (e.fit.fit_error, e.fit.gain_error),
            None => (1.0, f64::MAX),
        };
        self.fit_error = fit_error;
        self.gain_error = gain_error;
        // The run of agreeing estimates: K and the residence time within AGREEMENT of where
        // the run started.
        match (&estimate, self.reference) {
            (Some(e), Some(r))
                if (e.model.k / r.k - 1.0).abs() <= Self::AGREEMENT
                    && (e.model.residence_time() / r.residence_time() - 1.0).abs() <= Self::AGREEMENT =>
            {
                self.agreeing += 1;
            }
            (Some(e), _) => {
                self.reference = Some(e.model);
                self.simulation = Some(Simulation::start(e.model, e.fit.offset, yf, yd));
                self.agreeing = 0;
            }
            (None, _) => {
                self.reference = None;
                self.simulation = None;
                self.agreeing = 0;
            }
        }
        let simulated = self.simulation.is_some_and(|m| m.follows(Self::SIMULATION_TOLERANCE));
        // Settled: the run of agreeing estimates lasts min_excited_time and half the model's
        // residence time (a slow process's early estimates extrapolate a response that has
        // barely begun).
        let needed = self
            .reference
            .map_or(s.min_excited_time, |r| s.min_excited_time.max(0.5 * r.residence_time()));
        let settled = self.agreeing as f64 * s.sample_period >= needed;
        self.valid = estimate.is_some()
            && fit_error <= s.fit_tolerance
            && gain_error <= s.gain_tolerance
            && settled
            && simulated
            && self.excited_time() >= s.min_excited_time;
        if self.valid {
            if let Some(e) = estimate {
                self.published = e.model;
                self.unraised = None;
                self.identified = true;
            }
        }
    }

    /// Checks a state read back from outside (fmi2SetFMUstate) against these settings.
    pub fn check_state(&self) -> Result<(), EstimatorError> {
        self.settings.check()?;
        if self.history.len() != self.settings.history_len() || self.head >= self.history.len() {
            return Err(EstimatorError::State("the delay history has the wrong length".into()));
        }
        if self.bank.len() + 1 != self.settings.delays {
            return Err(EstimatorError::State("the delay bank has the wrong size".into()));
        }
        self.published
            .validate()
            .map_err(|e| EstimatorError::State(format!("published model: {e}")))?;
        // The model a set-point change puts back is published then: it is checked now.
        match self.unraised {
            Some(m) => m
                .validate()
                .map_err(|e| EstimatorError::State(format!("model before the raised delay: {e}"))),
            None => Ok(()),
        }
    }
}

/// u_f `samples` grid periods before the newest entry, linear between two entries.
fn delayed(history: &[f64], head: usize, samples: f64) -> f64 {
    let n = history.len();
    let i = samples.floor() as usize;
    let frac = samples - i as f64;
    let at = |back: usize| history[(head + n - back.min(n - 1)) % n];
    let (a, b) = (at(i), at(i + 1));
    a + frac * (b - a)
}

/// Eq. 2's model from `a2 = tau1 tau2`, `a1 = tau1 + tau2`, K and L; None when it is not a
/// stable, physical SOPTD. Complex poles (an underdamped fit, which eq. 2 cannot be) become
/// the critically damped pair with the same a1 (the same mean residence time).
pub fn soptd_of(a2: f64, a1: f64, k: f64, l: f64) -> Option<SoptdModel> {
    if !(a1 > 0.0 && k.is_finite() && k != 0.0 && l.is_finite() && l >= 0.0 && a2.is_finite()) {
        return None;
    }
    let a2 = if a2 < 0.0 {
        // A slightly negative product is a first-order fit's noise; a large one is an
        // unstable or non-minimum-phase pole pair.
        if a2 > -1e-3 * a1 * a1 {
            0.0
        } else {
            return None;
        }
    } else {
        a2
    };
    let disc = a1 * a1 - 4.0 * a2;
    let (tau1, tau2) = if disc > 0.0 {
        let tau1 = 0.5 * (a1 + disc.sqrt());
        (tau1, a2 / tau1)
    } else {
        (0.5 * a1, 0.5 * a1)
    };
    let model = SoptdModel { k, l, tau1, tau2 };
    model.validate().ok().map(|_| model)
}

#[cfg(test)]
mod tests;
