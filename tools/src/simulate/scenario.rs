//! The paper's random scenario (Section IV.B): a random set-point and random switching between
//! the test-bench processes, by default at the moments the set-point changes.

use plant_science::process::OPERATING_POINT_FAMILY;
use plant_science::Family;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

fn default_hold() -> [f64; 2] {
    [60.0, 120.0]
}
fn default_setpoint_range() -> [f64; 2] {
    [0.5, 2.0]
}
fn default_families() -> Vec<u8> {
    vec![1, 2, 3, 4]
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum PlantChoice {
    /// One of the 38 parameter values of eqs. 3-6.
    Grid,
    /// Uniform over the family's whole valid range (P1: every integer n).
    Continuous,
    /// A user's operating points (family 5 of a plant FMU made by `fopid design`): one of
    /// the `points` numbers 1-N, `families` ignored.
    Points,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum SwitchTiming {
    /// The plant switches whenever the set-point changes (the paper's Figs. 11-12).
    WithSetpoint,
    /// Plant switches have their own hold times, drawn from `plant_hold`.
    Independent,
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum Distribution {
    Uniform,
    /// Normal with the range's midpoint as mean and a sixth of its width as standard deviation,
    /// redrawn until it falls inside the range.
    Normal,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioConfig {
    /// The set-point input, e.g. "controller.r".
    pub setpoint: String,
    /// Further inputs that get the same set-point, e.g. ["estimator.r"] (an identifier that
    /// takes a set-point change as a new experiment).
    #[serde(default)]
    pub setpoint_also: Vec<String>,
    /// The plant's family input, e.g. "plant.family".
    pub family: String,
    /// The plant's parameter input, e.g. "plant.plantParameter".
    pub parameter: String,
    #[serde(default)]
    pub seed: u64,
    /// Time between set-point changes (s), in [min, max], quantized to the step.
    #[serde(default = "default_hold")]
    pub hold: [f64; 2],
    /// How hold times are drawn (set-point and, when independent, plant).
    #[serde(default = "default_hold_distribution")]
    pub hold_distribution: HoldDistribution,
    /// The set-point's values.
    #[serde(default = "default_setpoint_range")]
    pub setpoint_range: [f64; 2],
    #[serde(default = "default_distribution")]
    pub setpoint_distribution: Distribution,
    #[serde(default = "default_plants")]
    pub plants: PlantChoice,
    #[serde(default = "default_families")]
    pub families: Vec<u8>,
    /// How many operating points the plant plays (with `plants = "points"`).
    #[serde(default)]
    pub points: usize,
    #[serde(default = "default_switch")]
    pub switch: SwitchTiming,
    /// Hold times of the plant when `switch = "independent"`.
    #[serde(default = "default_hold")]
    pub plant_hold: [f64; 2],
}

fn default_hold_distribution() -> HoldDistribution {
    HoldDistribution::Uniform
}

#[derive(Clone, Copy, Debug, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "kebab-case")]
pub enum HoldDistribution {
    /// Uniform in [min, max].
    Uniform,
    /// min plus an exponential with mean (max − min) / 2, redrawn while it exceeds max: changes
    /// that come as a Poisson process with a dead time.
    Exponential,
}

fn default_distribution() -> Distribution {
    Distribution::Uniform
}
fn default_plants() -> PlantChoice {
    PlantChoice::Grid
}
fn default_switch() -> SwitchTiming {
    SwitchTiming::WithSetpoint
}

/// One realization: what the set-point and the plant are from which step on.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Realization {
    pub seed: u64,
    /// (step index, set-point), the first at step 0.
    pub setpoint: Vec<(usize, f64)>,
    /// (step index, family, parameter), the first at step 0.
    pub plant: Vec<(usize, u8, f64)>,
}

impl Realization {
    /// Step indices where the plant or the set-point changes, after step 0, sorted.
    pub fn switch_steps(&self) -> Vec<usize> {
        let mut s: Vec<usize> = self
            .setpoint
            .iter()
            .map(|e| e.0)
            .chain(self.plant.iter().map(|e| e.0))
            .filter(|&k| k > 0)
            .collect();
        s.sort_unstable();
        s.dedup();
        s
    }
}

impl ScenarioConfig {
    pub fn validate(&self) -> Result<(), String> {
        let range_ok = |r: [f64; 2]| r[0].is_finite() && r[1].is_finite() && r[0] <= r[1];
        if !(range_ok(self.hold) && self.hold[0] > 0.0) {
            return Err(format!("[scenario] hold = {:?}: need 0 < min <= max", self.hold));
        }
        if !(range_ok(self.plant_hold) && self.plant_hold[0] > 0.0) {
            return Err(format!(
                "[scenario] plant_hold = {:?}: need 0 < min <= max",
                self.plant_hold
            ));
        }
        if !range_ok(self.setpoint_range) {
            return Err(format!(
                "[scenario] setpoint_range = {:?}: need min <= max",
                self.setpoint_range
            ));
        }
        if self.plants == PlantChoice::Points && self.points < 2 {
            return Err(format!(
                "[scenario] plants = \"points\" needs points = N (the number of operating points, at least 2), got {}",
                self.points
            ));
        }
        if self.families.is_empty() {
            return Err("[scenario] families is empty; list some of 1, 2, 3, 4".into());
        }
        for &f in &self.families {
            Family::from_number(f as i64).map_err(|e| format!("[scenario] families: {e}"))?;
        }
        Ok(())
    }

    /// Draws a realization on the grid t_k = t0 + k·h for k in 0..=steps. The same seed gives
    /// the same realization, bit for bit (ChaCha8).
    pub fn realize(&self, seed: u64, step: f64, steps: usize) -> Realization {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let kind = self.hold_distribution;
        let hold_steps = |rng: &mut ChaCha8Rng, hold: [f64; 2]| -> usize {
            let t = if hold[1] <= hold[0] {
                hold[0]
            } else {
                match kind {
                    HoldDistribution::Uniform => rng.random_range(hold[0]..=hold[1]),
                    HoldDistribution::Exponential => loop {
                        let u: f64 = rng.random_range(f64::MIN_POSITIVE..1.0);
                        let t = hold[0] - 0.5 * (hold[1] - hold[0]) * u.ln();
                        if t <= hold[1] {
                            break t;
                        }
                    },
                }
            };
            ((t / step).round() as usize).max(1)
        };
        let mut setpoint = Vec::new();
        let mut plant = Vec::new();
        let mut k = 0;
        let mut current = self.draw_plant(&mut rng, None);
        plant.push((0, current.0, current.1));
        while k <= steps {
            setpoint.push((k, self.draw_setpoint(&mut rng)));
            if k > 0 && self.switch == SwitchTiming::WithSetpoint {
                current = self.draw_plant(&mut rng, Some(current));
                plant.push((k, current.0, current.1));
            }
            k += hold_steps(&mut rng, self.hold);
        }
        if self.switch == SwitchTiming::Independent {
            let mut k = hold_steps(&mut rng, self.plant_hold);
            while k <= steps {
                current = self.draw_plant(&mut rng, Some(current));
                plant.push((k, current.0, current.1));
                k += hold_steps(&mut rng, self.plant_hold);
            }
        }
        Realization { seed, setpoint, plant }
    }

    fn draw_setpoint(&self, rng: &mut ChaCha8Rng) -> f64 {
        let [lo, hi] = self.setpoint_range;
        if hi <= lo {
            return lo;
        }
        match self.setpoint_distribution {
            Distribution::Uniform => rng.random_range(lo..=hi),
            Distribution::Normal => {
                let (mean, sd) = (0.5 * (lo + hi), (hi - lo) / 6.0);
                loop {
                    let x = mean + sd * standard_normal(rng);
                    if (lo..=hi).contains(&x) {
                        return x;
                    }
                }
            }
        }
    }

    /// A plant different from `current` when the choice allows it.
    fn draw_plant(&self, rng: &mut ChaCha8Rng, current: Option<(u8, f64)>) -> (u8, f64) {
        for _ in 0..64 {
            if self.plants == PlantChoice::Points {
                let candidate = (OPERATING_POINT_FAMILY as u8, rng.random_range(1..=self.points) as f64);
                if Some(candidate) != current {
                    return candidate;
                }
                continue;
            }
            let family = Family::from_number(self.families[rng.random_range(0..self.families.len())] as i64)
                .expect("validated families");
            let parameter = match self.plants {
                PlantChoice::Grid => {
                    let grid = family.paper_grid();
                    grid[rng.random_range(0..grid.len())]
                }
                PlantChoice::Points => unreachable!("drawn above"),
                PlantChoice::Continuous => {
                    let (lo, hi) = family.parameter_range();
                    if family == Family::P1 {
                        rng.random_range(lo as i64..=hi as i64) as f64
                    } else {
                        rng.random_range(lo..=hi)
                    }
                }
            };
            let candidate = (family.number(), parameter);
            if Some(candidate) != current {
                return candidate;
            }
        }
        current.expect("a first draw always returns")
    }
}

/// A standard normal from two uniforms (Box-Muller), for every generator of scenarios.
pub(crate) fn standard_normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.random();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config() -> ScenarioConfig {
        toml::from_str(
            r#"setpoint = "c.r"
               family = "p.family"
               parameter = "p.plantParameter""#,
        )
        .unwrap()
    }

    #[test]
    fn same_seed_same_realization_and_switches_follow_setpoint() {
        let c = config();
        c.validate().unwrap();
        let a = c.realize(7, 0.05, 12_000);
        assert_eq!(a, c.realize(7, 0.05, 12_000));
        assert_ne!(a, c.realize(8, 0.05, 12_000));
        let set_steps: Vec<usize> = a.setpoint.iter().map(|e| e.0).collect();
        let plant_steps: Vec<usize> = a.plant.iter().map(|e| e.0).collect();
        assert_eq!(set_steps, plant_steps);
        for w in set_steps.windows(2) {
            let dt = (w[1] - w[0]) as f64 * 0.05;
            assert!((60.0 - 1e-9..=120.0 + 1e-9).contains(&dt), "{dt}");
        }
        for (_, r) in &a.setpoint {
            assert!((0.5..=2.0).contains(r));
        }
        for w in a.plant.windows(2) {
            assert_ne!((w[0].1, w[0].2), (w[1].1, w[1].2), "a switch changes the plant");
        }
        for (_, f, p) in &a.plant {
            let fam = Family::from_number(*f as i64).unwrap();
            assert!(fam.paper_grid().contains(p));
        }
    }

    #[test]
    fn exponential_holds_stay_in_their_limits() {
        let mut c = config();
        c.hold_distribution = HoldDistribution::Exponential;
        let a = c.realize(11, 0.05, 200_000);
        let holds: Vec<f64> = a.setpoint.windows(2).map(|w| (w[1].0 - w[0].0) as f64 * 0.05).collect();
        assert!(holds.len() > 50);
        assert!(holds.iter().all(|&t| (60.0 - 1e-9..=120.0 + 1e-9).contains(&t)));
        // Skewed towards the minimum, unlike the uniform draw (mean 90 s).
        let mean = holds.iter().sum::<f64>() / holds.len() as f64;
        assert!(mean < 85.0, "{mean}");
    }

    #[test]
    fn operating_points_are_numbers_one_to_n() {
        let mut c = config();
        c.plants = PlantChoice::Points;
        assert!(c.validate().unwrap_err().contains("needs points = N"));
        c.points = 6;
        c.validate().unwrap();
        let a = c.realize(5, 0.05, 40_000);
        assert!(a.plant.len() > 3);
        let mut seen = std::collections::BTreeSet::new();
        for (_, f, p) in &a.plant {
            assert_eq!(*f, 5);
            assert!(p.fract() == 0.0 && (1.0..=6.0).contains(p), "{p}");
            seen.insert(*p as usize);
        }
        assert!(seen.len() > 2, "{seen:?}");
    }

    #[test]
    fn continuous_plants_stay_in_range() {
        let mut c = config();
        c.plants = PlantChoice::Continuous;
        c.switch = SwitchTiming::Independent;
        let a = c.realize(3, 0.05, 40_000);
        assert!(a.plant.len() > 3);
        for (_, f, p) in &a.plant {
            let (lo, hi) = Family::from_number(*f as i64).unwrap().parameter_range();
            assert!((lo..=hi).contains(p));
        }
    }
}
