//! A run of failures logged once, not once per attempt: a camera's clouds fail at its rate (a
//! silent `/tf`, a detection that cannot run), and an operator needs the start of the run, its
//! reason and its end, not a line per cloud. Used by the relay's placer and headless mode.

/// A run of failures logged once: its first failure as a warning (with its reason), the first
/// success after it as the recovery (with how many failed), nothing in between, so a broken
/// `/tf` at a camera's rate is two log lines, not one a cloud.
#[derive(Debug)]
pub struct FailureStreak {
    failing: &'static str,
    recovered: &'static str,
    failed: u64,
}

impl FailureStreak {
    /// A streak said as `failing` (followed by the reason) and ended as `recovered`.
    pub fn new(failing: &'static str, recovered: &'static str) -> Self {
        Self {
            failing,
            recovered,
            failed: 0,
        }
    }

    /// One more failure, for `reason`; returns the warning when it starts a run.
    pub fn failed(&mut self, reason: &dyn std::fmt::Display) -> Option<String> {
        self.failed += 1;
        let m = (self.failed == 1).then(|| format!("{}: {reason}", self.failing));
        if let Some(m) = &m {
            tracing::warn!("{m}");
        }
        m
    }

    /// A success; returns the recovery when it ends a run of failures.
    pub fn succeeded(&mut self) -> Option<String> {
        let m = (self.failed > 0)
            .then(|| format!("{} (after {} failures)", self.recovered, self.failed));
        if let Some(m) = &m {
            tracing::info!("{m}");
        }
        self.failed = 0;
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_of_failures_is_said_once_and_so_is_its_end() {
        let mut streak = FailureStreak::new(
            "relayed clouds are not placed on the robot",
            "relayed clouds are placed on the robot again",
        );
        assert_eq!(streak.succeeded(), None);
        assert_eq!(
            streak.failed(&"no /tf").as_deref(),
            Some("relayed clouds are not placed on the robot: no /tf")
        );
        assert_eq!(streak.failed(&"no /tf"), None);
        assert_eq!(streak.failed(&"another reason"), None);
        assert_eq!(
            streak.succeeded().as_deref(),
            Some("relayed clouds are placed on the robot again (after 3 failures)")
        );
        assert_eq!(streak.succeeded(), None);
        assert!(streak.failed(&"no /tf").is_some());
    }
}
