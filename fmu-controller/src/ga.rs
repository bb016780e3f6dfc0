//! A real-coded genetic algorithm with the paper's settings: population 20, crossover
//! fraction 0.8 (of the children that are not elite, 80% come from crossover and the
//! other 20% from mutation), elitism. Deterministic for a seed.

use plant_science::numerics::optim::Bounds;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GaSettings {
    pub population: usize,
    pub crossover_fraction: f64,
    pub elite: usize,
    /// Upper bound on generations.
    pub generations: usize,
    /// Stop when the best value has not improved by more than `stall_tolerance`
    /// (relative) for this many generations.
    pub stall_generations: usize,
    pub stall_tolerance: f64,
}

impl Default for GaSettings {
    fn default() -> Self {
        GaSettings {
            population: 20,
            crossover_fraction: 0.8,
            elite: 2,
            generations: 100,
            stall_generations: 30,
            stall_tolerance: 1e-6,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct GaResult {
    pub best: Vec<f64>,
    pub value: f64,
    pub generations: usize,
    pub evaluations: usize,
}

/// Minimizes `f` over `bounds`. `seeds` join the initial population (for instance the PID
/// optimum for the FOPID search), so with elitism the result is never worse than a seed.
pub fn minimize(
    f: &mut dyn FnMut(&[f64]) -> f64,
    bounds: &Bounds,
    seeds: &[Vec<f64>],
    settings: &GaSettings,
    seed: u64,
) -> GaResult {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let dim = bounds.dim();
    let size = settings.population.max(settings.elite + 2);
    let mut evaluations = 0usize;
    let mut score = |x: &[f64], evaluations: &mut usize| {
        *evaluations += 1;
        let v = f(x);
        if v.is_nan() {
            f64::INFINITY
        } else {
            v
        }
    };

    let mut population: Vec<(Vec<f64>, f64)> = Vec::with_capacity(size);
    for s in seeds.iter().take(size) {
        let mut x = s.clone();
        bounds.clamp(&mut x);
        let v = score(&x, &mut evaluations);
        population.push((x, v));
    }
    while population.len() < size {
        let frac: Vec<f64> = (0..dim).map(|_| rng.random::<f64>()).collect();
        let x = bounds.at(&frac);
        let v = score(&x, &mut evaluations);
        population.push((x, v));
    }
    population.sort_by(|a, b| a.1.total_cmp(&b.1));

    let children = size - settings.elite;
    let crossovers = (settings.crossover_fraction * children as f64).round() as usize;
    let mut best = population[0].1;
    let mut stall = 0usize;
    let mut generation = 0usize;
    while generation < settings.generations && stall < settings.stall_generations {
        generation += 1;
        // Mutation shrinks linearly to a tenth of its initial spread over the run.
        let spread = 0.1 * (1.0 - 0.9 * generation as f64 / settings.generations as f64);
        let mut next: Vec<(Vec<f64>, f64)> = population[..settings.elite].to_vec();
        for c in 0..children {
            let a = tournament(&population, &mut rng);
            let mut x = if c < crossovers {
                let b = tournament(&population, &mut rng);
                // Blend crossover (BLX-0.5): each gene anywhere in the parents' span widened by half.
                (0..dim)
                    .map(|i| {
                        let (lo, hi) = (a[i].min(b[i]), a[i].max(b[i]));
                        let w = hi - lo;
                        lo - 0.5 * w + rng.random::<f64>() * 2.0 * w
                    })
                    .collect::<Vec<f64>>()
            } else {
                (0..dim)
                    .map(|i| {
                        let width = bounds.upper[i] - bounds.lower[i];
                        a[i] + gaussian(&mut rng) * spread * width
                    })
                    .collect()
            };
            bounds.clamp(&mut x);
            let v = score(&x, &mut evaluations);
            next.push((x, v));
        }
        next.sort_by(|a, b| a.1.total_cmp(&b.1));
        population = next;
        let now = population[0].1;
        if best - now > settings.stall_tolerance * best.abs() {
            stall = 0;
        } else {
            stall += 1;
        }
        best = best.min(now);
    }
    let (x, value) = population.swap_remove(0);
    GaResult {
        best: x,
        value,
        generations: generation,
        evaluations,
    }
}

fn tournament<'a>(population: &'a [(Vec<f64>, f64)], rng: &mut ChaCha8Rng) -> &'a [f64] {
    let i = rng.random_range(0..population.len());
    let j = rng.random_range(0..population.len());
    if population[i].1 <= population[j].1 {
        &population[i].0
    } else {
        &population[j].0
    }
}

/// Standard normal by Box-Muller (rand_distr is not needed for one distribution).
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_shifted_sphere_and_is_deterministic() {
        let b = Bounds::new(vec![-5.0; 3], vec![5.0; 3]);
        let mut f = |x: &[f64]| x.iter().map(|v| (v - 1.5).powi(2)).sum::<f64>();
        let s = GaSettings {
            generations: 200,
            stall_generations: 200,
            ..Default::default()
        };
        let r1 = minimize(&mut f, &b, &[], &s, 7);
        let r2 = minimize(&mut f, &b, &[], &s, 7);
        assert_eq!(r1, r2);
        assert!(r1.value < 1e-3, "{r1:?}");
    }

    #[test]
    fn never_worse_than_a_seed() {
        let b = Bounds::new(vec![0.0; 2], vec![1.0; 2]);
        let mut f = |x: &[f64]| (x[0] - 0.123).abs() + (x[1] - 0.456).abs();
        let s = GaSettings {
            generations: 3,
            ..Default::default()
        };
        let r = minimize(&mut f, &b, &[vec![0.123, 0.456]], &s, 1);
        assert_eq!(r.value, 0.0);
    }
}
