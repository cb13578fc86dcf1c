//! What the geometric checks made of a detection's coarse candidates ([`CandidateCounts`]), in
//! words and in JSON.

use crate::checks::Fit;

/// What the geometric checks ([`fit`](crate::checks::fit) on the IEN's cloud) made of a detection's coarse
/// candidates, and how many of the ones they kept the fine ranking then left out for their
/// evaluator score. In JSON the counts come with their `Display` words as `text`
/// (`{"proposed": 256, "empty": 104, "colliding": 90, "below_threshold": 12, "text": "256
/// candidates, …"}`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize)]
#[serde(into = "CountsJson")]
pub struct CandidateCounts {
    /// Coarse candidates proposed.
    pub proposed: usize,
    /// Dropped before the checks for approaching from outside the request's approach cone
    /// ([`DetectOptions::approach`](super::DetectOptions::approach)); 0 without one.
    pub off_approach: usize,
    /// Dropped for closing on nothing ([`Fit::Empty`]).
    pub empty: usize,
    /// Dropped for colliding with the cloud ([`Fit::Colliding`]).
    pub colliding: usize,
    /// Kept by the checks, then left out of the fine ranking for scoring below its `S_C`
    /// threshold ([`FineRanking::min_coarse`](super::FineRanking::min_coarse)); 0 for a ranking by `S_C` alone. A view whose
    /// candidates all pass the checks and none ranks has its reason here.
    pub below_threshold: usize,
}

/// "256 candidates, 104 closed on nothing and 90 collided", and where the fine ranking left some
/// out for their score, "; 12 scored below the S_C threshold": the words the status lines use.
impl std::fmt::Display for CandidateCounts {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} candidates, ", self.proposed)?;
        if self.off_approach > 0 {
            write!(
                f,
                "{} approached from outside the cone, ",
                self.off_approach
            )?;
        }
        write!(
            f,
            "{} closed on nothing and {} collided",
            self.empty, self.colliding
        )?;
        if self.below_threshold > 0 {
            write!(
                f,
                "; {} scored below the S_C threshold",
                self.below_threshold
            )?;
        }
        Ok(())
    }
}

/// [`CandidateCounts`] as JSON: the counts and their words, made from the counts when written.
#[derive(serde::Serialize)]
struct CountsJson {
    proposed: usize,
    off_approach: usize,
    empty: usize,
    colliding: usize,
    /// Passed the checks ([`CandidateCounts::kept`]), so a client need not work it out.
    kept: usize,
    below_threshold: usize,
    text: String,
}

impl From<CandidateCounts> for CountsJson {
    fn from(c: CandidateCounts) -> Self {
        Self {
            proposed: c.proposed,
            off_approach: c.off_approach,
            empty: c.empty,
            colliding: c.colliding,
            kept: c.kept(),
            below_threshold: c.below_threshold,
            text: c.to_string(),
        }
    }
}

impl CandidateCounts {
    /// Count what the checks made of a set of candidates, one [`Fit`] each.
    pub fn of<'a>(fits: impl IntoIterator<Item = &'a Fit>) -> Self {
        fits.into_iter().fold(Self::default(), |mut c, f| {
            c.proposed += 1;
            match f {
                Fit::Empty => c.empty += 1,
                Fit::Colliding => c.colliding += 1,
                Fit::Kept { .. } => {}
            }
            c
        })
    }

    /// The candidates inside the approach cone that pass the checks: the ones the evaluator
    /// scores.
    pub fn kept(&self) -> usize {
        self.proposed
            .saturating_sub(self.off_approach)
            .saturating_sub(self.empty)
            .saturating_sub(self.colliding)
    }
}
