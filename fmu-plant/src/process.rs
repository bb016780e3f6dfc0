//! The test bench of higher-order processes (eqs. 3-6) and the SOPTD template (eq. 2).

use crate::numerics::lti::{Section, StateSpace};
use crate::transfer::{self, Factor};
use nalgebra::Complex;
use serde::{Deserialize, Serialize};
use std::fmt;

/// The plant FMU's `family` value that selects one of a user's operating points.
pub const OPERATING_POINT_FAMILY: i64 = 5;

/// A process family: 0 is a SOPTD model given by its parameters, 1-4 are P1-P4.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
pub enum Family {
    Soptd,
    P1,
    P2,
    P3,
    P4,
}

impl Family {
    pub const TEST_BENCH: [Family; 4] = [Family::P1, Family::P2, Family::P3, Family::P4];

    pub fn number(self) -> u8 {
        match self {
            Family::Soptd => 0,
            Family::P1 => 1,
            Family::P2 => 2,
            Family::P3 => 3,
            Family::P4 => 4,
        }
    }

    pub fn from_number(n: i64) -> Result<Self, PlantError> {
        match n {
            0 => Ok(Family::Soptd),
            1 => Ok(Family::P1),
            2 => Ok(Family::P2),
            3 => Ok(Family::P3),
            4 => Ok(Family::P4),
            _ => Err(PlantError::UnknownFamilyNumber(n)),
        }
    }

    /// Name of the family's parameter in eqs. 3-6.
    pub fn parameter_name(self) -> &'static str {
        match self {
            Family::P1 => "n",
            Family::P2 | Family::P4 => "alpha",
            Family::P3 => "T",
            Family::Soptd => "-",
        }
    }

    /// The unit of the family's parameter: T of P3 and alpha of P4 are times (they multiply
    /// s), n of P1 is a count and alpha of P2 a ratio of time constants.
    pub fn parameter_unit(self) -> &'static str {
        match self {
            Family::P3 | Family::P4 => "s",
            _ => "-",
        }
    }

    /// The closed range of parameter values this implementation accepts. It contains the
    /// paper's grid; P1 needs an integer n.
    pub fn parameter_range(self) -> (f64, f64) {
        match self {
            Family::P1 => (1.0, 40.0),
            Family::P2 => (0.01, 1.0),
            Family::P3 => (0.001, 20.0),
            Family::P4 => (0.0, 1.5),
            Family::Soptd => (0.0, 0.0),
        }
    }

    /// The parameter values of eqs. 3-6.
    pub fn paper_grid(self) -> &'static [f64] {
        match self {
            Family::P1 => &[3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 20.0],
            Family::P2 => &[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9],
            Family::P3 => &[0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 2.0, 5.0, 10.0],
            Family::P4 => &[0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0, 1.1],
            Family::Soptd => &[],
        }
    }

    /// The training grid of the generalizing scheduling map: every family's whole range,
    /// dense where the optimal controller changes fast (small n, small T, small alpha of
    /// P2), containing the paper's grid. P1 leaves integers out (9, 11, 13, ...) so that
    /// off-grid plants of P1 exist to judge the map on.
    pub fn training_grid(self) -> &'static [f64] {
        match self {
            Family::P1 => &[
                1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0, 14.0, 17.0, 20.0, 24.0, 29.0, 34.0, 40.0,
            ],
            Family::P2 => &[
                0.01, 0.03, 0.05, 0.075, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75,
                0.8, 0.85, 0.9, 0.95, 1.0,
            ],
            Family::P3 => &[
                0.001, 0.002, 0.005, 0.01, 0.02, 0.035, 0.05, 0.075, 0.1, 0.15, 0.2, 0.3, 0.5, 0.75, 1.0, 1.5, 2.0,
                3.0, 5.0, 7.5, 10.0, 14.0, 20.0,
            ],
            Family::P4 => &[
                0.0, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9,
                0.95, 1.0, 1.05, 1.1, 1.15, 1.2, 1.25, 1.3, 1.35, 1.4, 1.45, 1.5,
            ],
            Family::Soptd => &[],
        }
    }
}

impl fmt::Display for Family {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Family::Soptd => write!(f, "SOPTD"),
            other => write!(f, "P{}", other.number()),
        }
    }
}

#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PlantError {
    #[error("unknown process family '{0}': use P1, P2, P3 or P4 (for a SOPTD model give its K,L,tau1,tau2)")]
    UnknownFamily(String),
    #[error("unknown family number {0}: use 0 (the SOPTD model of the soptd_* parameters) or 1-4 (P1-P4)")]
    UnknownFamilyNumber(i64),
    #[error("{family} parameter {name} = {value} is outside its valid range [{min}, {max}]")]
    OutOfRange {
        family: Family,
        name: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
    #[error("P1 needs an integer n, got {0}")]
    NotInteger(f64),
    #[error("invalid SOPTD model: {0}")]
    InvalidSoptd(String),
    #[error("cannot parse plant '{0}': write FAMILY:PARAMETER, for instance P2:0.35")]
    Syntax(String),
}

/// The SOPTD template `K e^{-Ls} / ((tau1 s + 1)(tau2 s + 1))` of eq. 2.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SoptdModel {
    #[serde(rename = "K")]
    pub k: f64,
    #[serde(rename = "L")]
    pub l: f64,
    pub tau1: f64,
    pub tau2: f64,
}

impl SoptdModel {
    /// The SOPTD model both FMUs start with (the plant's `soptd_*` parameters, the
    /// controller's `K`, `L`, `tau1`, `tau2` inputs): one declaration of the default.
    pub const DEFAULT_START: SoptdModel = SoptdModel {
        k: 1.0,
        l: 0.5,
        tau1: 1.0,
        tau2: 0.5,
    };

    pub fn validate(&self) -> Result<(), PlantError> {
        let finite = [self.k, self.l, self.tau1, self.tau2].iter().all(|v| v.is_finite());
        if !finite {
            return Err(PlantError::InvalidSoptd("parameters must be finite".into()));
        }
        if self.l < 0.0 || self.tau1 < 0.0 || self.tau2 < 0.0 {
            return Err(PlantError::InvalidSoptd(format!(
                "L, tau1 and tau2 must be >= 0 (L = {}, tau1 = {}, tau2 = {})",
                self.l, self.tau1, self.tau2
            )));
        }
        if self.tau1 == 0.0 && self.tau2 == 0.0 {
            return Err(PlantError::InvalidSoptd(
                "at least one time constant must be > 0 (a pure delay has no state)".into(),
            ));
        }
        Ok(())
    }

    /// Mean residence time `L + tau1 + tau2`: the model's time scale.
    pub fn residence_time(&self) -> f64 {
        self.l + self.tau1 + self.tau2
    }
}

/// A stable, strictly proper process with a delay:
/// `gain e^{-delay s} prod N_i(s) / prod D_j(s)`, every factor with constant term 1, so
/// `gain` is the DC gain. The test bench has lags only and at most one numerator factor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Process {
    pub gain: f64,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub numerator: Vec<Factor>,
    pub denominator: Vec<Factor>,
    pub delay: f64,
}

/// A member of the test bench, or a SOPTD model: what the plant FMU can be switched to.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Plant {
    TestBench { family: Family, parameter: f64 },
    Soptd(SoptdModel),
}

impl Plant {
    pub fn test_bench(family: Family, parameter: f64) -> Result<Self, PlantError> {
        if family == Family::Soptd {
            return Err(PlantError::UnknownFamily("SOPTD needs its four parameters".into()));
        }
        let (min, max) = family.parameter_range();
        if !(parameter >= min && parameter <= max) {
            return Err(PlantError::OutOfRange {
                family,
                name: family.parameter_name(),
                value: parameter,
                min,
                max,
            });
        }
        if family == Family::P1 && parameter.fract() != 0.0 {
            return Err(PlantError::NotInteger(parameter));
        }
        Ok(Plant::TestBench { family, parameter })
    }

    pub fn soptd(model: SoptdModel) -> Result<Self, PlantError> {
        model.validate()?;
        Ok(Plant::Soptd(model))
    }

    /// Parses `P2:0.35` (family letters are case-insensitive).
    pub fn parse(text: &str) -> Result<Self, PlantError> {
        let (fam, par) = text.split_once(':').ok_or_else(|| PlantError::Syntax(text.into()))?;
        let family = match fam.trim().to_ascii_uppercase().as_str() {
            "P1" | "1" => Family::P1,
            "P2" | "2" => Family::P2,
            "P3" | "3" => Family::P3,
            "P4" | "4" => Family::P4,
            other => return Err(PlantError::UnknownFamily(other.into())),
        };
        let parameter: f64 = par.trim().parse().map_err(|_| PlantError::Syntax(text.into()))?;
        Plant::test_bench(family, parameter)
    }

    /// Every member of the paper's grid, in family then parameter order (38 plants).
    pub fn paper_bench() -> Vec<Plant> {
        Self::bench(Family::paper_grid)
    }

    /// Every member of the training grid (`Family::training_grid`), family then parameter.
    pub fn training_bench() -> Vec<Plant> {
        Self::bench(Family::training_grid)
    }

    fn bench(grid: fn(Family) -> &'static [f64]) -> Vec<Plant> {
        Family::TEST_BENCH
            .iter()
            .flat_map(|&f| {
                grid(f).iter().map(move |&p| Plant::TestBench {
                    family: f,
                    parameter: p,
                })
            })
            .collect()
    }

    pub fn family(&self) -> Family {
        match self {
            Plant::TestBench { family, .. } => *family,
            Plant::Soptd(_) => Family::Soptd,
        }
    }

    pub fn parameter(&self) -> f64 {
        match self {
            Plant::TestBench { parameter, .. } => *parameter,
            Plant::Soptd(_) => f64::NAN,
        }
    }

    pub fn process(&self) -> Process {
        match *self {
            Plant::TestBench { family, parameter: p } => {
                let (numerator, lags) = match family {
                    Family::P1 => (vec![], vec![1.0; p as usize]),
                    Family::P2 => (vec![], vec![1.0, p, p * p, p * p * p]),
                    Family::P3 => (vec![], vec![1.0, p, p]),
                    Family::P4 => (vec![Factor::Lag(-p)], vec![1.0; 3]),
                    Family::Soptd => unreachable!("test_bench() rejects SOPTD"),
                };
                Process {
                    gain: 1.0,
                    numerator,
                    denominator: lags.into_iter().map(Factor::Lag).collect(),
                    delay: 0.0,
                }
            }
            Plant::Soptd(m) => Process {
                gain: m.k,
                numerator: vec![],
                denominator: [m.tau1, m.tau2]
                    .into_iter()
                    .filter(|&t| t > 0.0)
                    .map(Factor::Lag)
                    .collect(),
                delay: m.l,
            },
        }
    }
}

impl fmt::Display for Plant {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Plant::TestBench { family, parameter } => write!(f, "{family}:{parameter}"),
            Plant::Soptd(m) => write!(f, "SOPTD(K={}, L={}, tau1={}, tau2={})", m.k, m.l, m.tau1, m.tau2),
        }
    }
}

impl Process {
    pub fn dc_gain(&self) -> f64 {
        self.gain
    }

    pub fn frequency_response(&self, w: f64) -> Complex<f64> {
        let jw = Complex::new(0.0, w);
        let den: Complex<f64> = self.denominator.iter().map(|f| f.response(jw)).product();
        // Folded from the first factor, not from 1, so a single zero is evaluated as itself.
        let num = self
            .numerator
            .iter()
            .map(|f| f.response(jw))
            .reduce(|a, b| a * b)
            .unwrap_or(Complex::new(1.0, 0.0));
        let delay = Complex::from_polar(1.0, -w * self.delay);
        num / den * delay * self.gain
    }

    /// The mean residence time of the delay-free part, `sum a1(D_j) - sum a1(N_i)`.
    pub fn lag_time(&self) -> f64 {
        let den: f64 = self.denominator.iter().map(Factor::first_moment).sum();
        let num: f64 = self.numerator.iter().map(Factor::first_moment).sum();
        den - num
    }

    /// Lags only, and at most one numerator lead: the test bench's shape, realized as a
    /// chain of first-order sections.
    fn is_chain_of_lags(&self) -> bool {
        self.numerator.len() <= 1
            && self
                .numerator
                .iter()
                .chain(&self.denominator)
                .all(|f| matches!(f, Factor::Lag(_)))
    }

    /// The delay-free part as a chain of lags, the numerator merged into the last one (for
    /// a chain of lags, see `is_chain_of_lags`).
    fn sections(&self) -> Vec<Section> {
        let zero = match self.numerator.first() {
            Some(Factor::Lag(z)) => *z,
            _ => 0.0,
        };
        let n = self.denominator.len();
        self.denominator
            .iter()
            .enumerate()
            .map(|(i, f)| {
                let Factor::Lag(t) = *f else {
                    unreachable!("sections() is called for chains of lags")
                };
                if i + 1 == n {
                    Section::lead_lag(zero, 1.0, t)
                } else {
                    Section::lag(t)
                }
            })
            .collect()
    }

    pub fn state_space(&self) -> StateSpace {
        if self.is_chain_of_lags() {
            StateSpace::cascade(&self.sections(), self.gain)
        } else {
            transfer::realize(&self.numerator, &self.denominator, self.gain)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_has_38_plants() {
        assert_eq!(Plant::paper_bench().len(), 38);
        let training = Plant::training_bench();
        assert!(Plant::paper_bench().iter().all(|p| training.contains(p)));
    }

    #[test]
    fn parse_and_reject() {
        assert_eq!(
            Plant::parse("p2:0.35").unwrap(),
            Plant::TestBench {
                family: Family::P2,
                parameter: 0.35
            }
        );
        assert!(matches!(Plant::parse("P5:1"), Err(PlantError::UnknownFamily(_))));
        assert!(matches!(Plant::parse("P2:3"), Err(PlantError::OutOfRange { .. })));
        assert!(matches!(Plant::parse("P1:3.5"), Err(PlantError::NotInteger(_))));
        assert!(matches!(Plant::parse("P2"), Err(PlantError::Syntax(_))));
    }

    #[test]
    fn frequency_response_of_p4() {
        let p = Plant::parse("P4:0.5").unwrap().process();
        let w: f64 = 0.7;
        let jw = Complex::new(0.0, w);
        let exact = (Complex::new(1.0, 0.0) - jw * 0.5) / (jw + 1.0).powu(3);
        assert!((p.frequency_response(w) - exact).norm() < 1e-14);
    }
}
