//! The learning rate of a training run, step by step: constant (every run before 2026-12-20), or a
//! cosine decay from the base rate to zero over the run's steps, which ends a run on small steps
//! so that its last weights are not one noisy step's (the affordance runs' test AUC moved by up
//! to 0.11 from one 250-step stage to the next at a constant rate). A run trained in stages, each
//! command taking it a few hundred steps on, follows one cosine over all of them with a horizon
//! (`--lr-horizon`) past the command's own steps.

use std::num::NonZeroUsize;

/// How the rate changes over a run (`--lr-schedule`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum LrSchedule {
    /// The base rate at every step.
    #[default]
    Constant,
    /// `base · ½(1 + cos(π · step / steps))`: the base rate at step 0, half of it midway, near
    /// zero at the last step (or at the horizon, where one is set). The schedule follows the
    /// step number, so a resumed run goes on where it stopped, and a fine-tune (`--init`)
    /// decays over its own steps.
    Cosine,
}

/// A run's learning rate: its base rate and schedule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LearningRate {
    /// The rate at step 0 (Adam's step size).
    pub base: f64,
    /// How it changes over the run.
    pub schedule: LrSchedule,
    /// The step a cosine reaches zero at, where that is not the command's last step: a run
    /// trained in stages decays over all of them. `None`: the command's own steps.
    pub horizon: Option<NonZeroUsize>,
}

impl LearningRate {
    /// `base` at every step.
    pub const fn constant(base: f64) -> Self {
        Self {
            base,
            schedule: LrSchedule::Constant,
            horizon: None,
        }
    }

    /// The rate of step `step` (0-based) of a command that trains to step `steps`.
    pub fn at(&self, step: usize, steps: usize) -> f64 {
        match self.schedule {
            LrSchedule::Constant => self.base,
            LrSchedule::Cosine => {
                let span = self.horizon.map_or(steps, NonZeroUsize::get);
                let t = (step as f64 / span.max(1) as f64).clamp(0.0, 1.0);
                self.base * 0.5 * (1.0 + (std::f64::consts::PI * t).cos())
            }
        }
    }
}

/// `--lr` and `--lr-schedule` of the training commands.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct LrArgs {
    /// Learning rate (Adam), at the start of the run.
    #[arg(long, default_value_t = 1e-3)]
    pub lr: f64,
    /// How the learning rate changes over the run: `constant`, or `cosine` (decays to zero at
    /// `--steps`).
    #[arg(long, value_enum, default_value = "constant")]
    pub lr_schedule: LrSchedule,
    /// The step `cosine` decays to zero at, for a run trained in stages: each command trains to
    /// its own `--steps` on one cosine over all of them (default: `--steps`).
    #[arg(long)]
    pub lr_horizon: Option<NonZeroUsize>,
}

impl LrArgs {
    /// The learning rate these options ask for; an error for a horizon on a constant rate,
    /// which has nothing to decay.
    pub fn rate(&self) -> anyhow::Result<LearningRate> {
        if self.lr_horizon.is_some() && self.lr_schedule == LrSchedule::Constant {
            anyhow::bail!(
                "--lr-horizon sets where a cosine rate ends: it needs --lr-schedule cosine"
            );
        }
        Ok(LearningRate {
            base: self.lr,
            schedule: self.lr_schedule,
            horizon: self.lr_horizon,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_decays_from_the_base_rate_to_zero_and_constant_stays() {
        let c = LearningRate {
            base: 1e-3,
            schedule: LrSchedule::Cosine,
            horizon: None,
        };
        assert_eq!(c.at(0, 1000), 1e-3);
        assert!((c.at(500, 1000) - 5e-4).abs() < 1e-12);
        assert!(c.at(999, 1000) < 1e-8 && c.at(999, 1000) > 0.0);
        let rates: Vec<f64> = (0..1000).map(|s| c.at(s, 1000)).collect();
        assert!(rates.windows(2).all(|w| w[1] <= w[0]), "not decreasing");
        // Past the end (a run resumed with fewer steps) it stays at zero, never negative.
        assert_eq!(c.at(1200, 1000), 0.0);
        let k = LearningRate::constant(2e-4);
        assert!((0..1000).all(|s| k.at(s, 1000) == 2e-4));
    }

    #[test]
    fn a_horizon_spreads_one_cosine_over_commands_that_train_in_stages() {
        let whole = LearningRate {
            base: 1e-3,
            schedule: LrSchedule::Cosine,
            horizon: None,
        };
        let staged = LearningRate {
            horizon: NonZeroUsize::new(4000),
            ..whole
        };
        // Stage by stage (each command to its own --steps), the rate is the whole run's.
        for (step, stage_end) in [(0, 250), (249, 250), (1999, 2000), (3999, 4000)] {
            assert_eq!(staged.at(step, stage_end), whole.at(step, 4000));
        }
        // Without a horizon a stage would decay to zero at its own end.
        assert!(whole.at(249, 250) < 1e-7);
        assert!(staged.at(249, 250) > 9.9e-4);
    }

    #[test]
    fn a_horizon_on_a_constant_rate_is_refused() {
        let args = LrArgs {
            lr: 1e-3,
            lr_schedule: LrSchedule::Constant,
            lr_horizon: NonZeroUsize::new(4000),
        };
        let e = args.rate().unwrap_err().to_string();
        assert!(e.contains("--lr-schedule cosine"), "{e}");
        let cosine = LrArgs {
            lr_schedule: LrSchedule::Cosine,
            ..args
        };
        assert_eq!(cosine.rate().unwrap().horizon, NonZeroUsize::new(4000));
    }
}
