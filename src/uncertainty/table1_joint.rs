//! Table 1 as one draw of six (spec/uncertainty.md#table-1-as-one-draw-of-six): the paper's six
//! holes share one calibration session, so they are compared with the model as one session of
//! six holes, not as six independent draws. Each simulated session draws the per-session
//! inputs ([`idx::PER_SESSION`]) once and the others anew for each of its six holes, and gives
//! the six verified distances `|e + tau|`; the statistics of Table 1's six distances are
//! placed in the distribution of the same statistics over the sessions.

use super::distributions::InputSampler;
use super::montecarlo::Model;
use super::vision::{idx, Budget};
use super::BudgetError;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// How the per-session inputs are chosen.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum Sharing {
    /// [`idx::PER_SESSION`] shared, every other input per hole.
    Session,
    /// As `Session`, and the robot's camera-TCP-to-drill-TCP move error (`robot_shift`) shared
    /// too (a systematic error of the same move at nearby poses).
    SessionAndShift,
    /// Every input drawn per hole (the six holes as independent draws).
    Independent,
}

/// Where Table 1's six distances fall among the model's sessions of six holes.
#[derive(Clone, Debug, PartialEq)]
pub struct JointComparison {
    /// Sessions simulated.
    pub sessions: usize,
    /// The mean of Table 1's six distances, mm.
    pub observed_mean: f64,
    /// The smallest of Table 1's six distances, mm.
    pub observed_min: f64,
    /// P(mean of six >= the observed mean).
    pub p_mean_at_least: f64,
    /// P(smallest of six >= the observed smallest): all six at least as far as Table 1's.
    pub p_min_at_least: f64,
    /// The 2.5 % and 97.5 % quantiles of the mean of six, mm.
    pub mean_interval: [f64; 2],
}

//= spec/uncertainty.md#table-1-as-one-draw-of-six
//# Table 1 MUST be compared with the model as one session of six holes that share the
//# per-session inputs, and the comparison MUST state the probability that six holes give a
//# mean distance at least Table 1's and that all six are at least as far as Table 1's nearest.
/// Simulates `sessions` sessions of `distances.len()` holes of `budget` (seeded) and compares
/// them with the observed `distances` (mm); no session or no distance is an error.
pub fn compare(
    budget: &Budget,
    distances: &[f64],
    sharing: Sharing,
    sessions: usize,
    seed: u64,
) -> Result<JointComparison, BudgetError> {
    if sessions == 0 || distances.is_empty() {
        return Err(BudgetError::Budget {
            path: "<Table 1 comparison>".into(),
            message: format!(
                "needs at least one session and one distance (got {sessions} sessions, {} distances)",
                distances.len()
            ),
        });
    }
    let model = budget.model()?;
    let sampler: InputSampler = budget.input_set().sampler()?;
    let n = model.input_count();
    let k = distances.len();
    let mut shared = vec![false; n];
    if sharing != Sharing::Independent {
        for &j in idx::PER_SESSION {
            shared[j] = true;
        }
    }
    if sharing == Sharing::SessionAndShift {
        shared[idx::SHIFT_X] = true;
        shared[idx::SHIFT_Y] = true;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut session_x, mut hole_x, mut x) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut y = vec![0.0; model.output_count()];
    let mut means = Vec::with_capacity(sessions);
    let mut mins = Vec::with_capacity(sessions);
    for _ in 0..sessions {
        sampler.sample_into(&mut rng, &mut session_x);
        let (mut sum, mut min) = (0.0, f64::INFINITY);
        for _ in 0..k {
            sampler.sample_into(&mut rng, &mut hole_x);
            for j in 0..n {
                x[j] = if shared[j] { session_x[j] } else { hole_x[j] };
            }
            model.evaluate(&x, &mut y);
            let d = y[2].hypot(y[3]);
            sum += d;
            min = min.min(d);
        }
        means.push(sum / k as f64);
        mins.push(min);
    }
    let observed_mean = distances.iter().sum::<f64>() / k as f64;
    let observed_min = distances.iter().copied().fold(f64::INFINITY, f64::min);
    let share = |v: &[f64], f: &dyn Fn(f64) -> bool| {
        v.iter().filter(|d| f(**d)).count() as f64 / v.len() as f64
    };
    let p_mean_at_least = share(&means, &|m| m >= observed_mean);
    let p_min_at_least = share(&mins, &|m| m >= observed_min);
    means.sort_by(f64::total_cmp);
    let q = |p: f64| means[((p * sessions as f64) as usize).min(sessions - 1)];
    Ok(JointComparison {
        sessions,
        observed_mean,
        observed_min,
        p_mean_at_least,
        p_min_at_least,
        mean_interval: [q(0.025), q(0.975)],
    })
}
