//! Which tasks an object affords, read off the visual affordance network's heatmap. The network
//! paints one column per task over the whole cloud, and it is trained cold (all zero) on the
//! tasks an object's category does not have: a mug's `cut`, a knife's `pour`. So the mean heat of
//! a task's hottest points (the [`TOP_POINTS`] the fine ranking takes for the task's region)
//! says whether the object has a part for the task at all: a task's presence. Below
//! its [`presence_threshold`], the fine ranking pulls the grasps towards points that hold no heat
//! to speak of, and the grasps are the IEN's stream for a task the object may not afford.

use crate::grasp::Task;
use crate::nets::affordance::TASKS;
use crate::pipeline::{heat_column, hottest, Detection, TOP_POINTS};
use serde::Serialize;

/// The presence below which a task is read as absent, for most tasks: chosen on the training
/// objects, for a warning that is seldom wrong, as the highest threshold at which at most about
/// 3% of the tasks the views show are warned of (`tograsp-train eval-affordance
/// --train-objects`, which sweeps it; the README gives the figures, and the test split's).
pub const PRESENCE_THRESHOLD: f32 = 0.3;

/// Per task ([`Task::ALL`] order), the presence below which the object is read as not affording
/// it (see the module doc): [`PRESENCE_THRESHOLD`], lowered for a task where it would warn of
/// more than 3% of the training views that show the task, to the highest threshold that warns of
/// at most 3% of them (`eval-affordance --train-objects` prints it per task). `grasp` (0.3 warns
/// of 4 of 116) and `tooluse` (1 of 6) come down a little; `wear` comes down to 0, never warned
/// of: the network paints hats' `wear` too faintly to tell (0 of 11 views at 0.3).
pub const PRESENCE_THRESHOLDS: [f32; TASKS] = [0.26, 0.3, 0.3, 0.3, 0.3, 0.0, 0.24];

/// The presence below which `task` is read as absent ([`PRESENCE_THRESHOLDS`]).
pub fn presence_threshold(task: Task) -> f32 {
    PRESENCE_THRESHOLDS[task.index()]
}

/// Whether the heatmap can say anything of `task`: a task whose threshold is 0 is never warned
/// of, and never named as present either.
fn readable(task: Task) -> bool {
    presence_threshold(task) > 0.0
}

/// Per task ([`Task::ALL`] order), the mean heat of its [`TOP_POINTS`] hottest points in a
/// row-major `points × TASKS` heatmap (all zero for an empty one).
pub fn task_presence(heat: &[f32]) -> [f32; TASKS] {
    Task::ALL.map(|t| {
        let column = heat_column(heat, t);
        let top = hottest(&column, TOP_POINTS);
        if top.is_empty() {
            0.0
        } else {
            top.iter().map(|&i| column[i]).sum::<f32>() / top.len() as f32
        }
    })
}

/// The heatmap's reading of which tasks a cloud affords, for a detection of one task, with the
/// words every status line uses.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Presence {
    /// Each task's presence ([`task_presence`]), in [`Task::ALL`] order.
    pub values: [f32; TASKS],
    /// Whether the detected task's presence is below its [`presence_threshold`].
    pub absent: bool,
    /// When it is: the warning, naming the tasks the heatmap does read as present.
    pub text: Option<String>,
}

impl Presence {
    /// The reading of a row-major `points × TASKS` heatmap for a detection of `task`; `None` for
    /// an empty heatmap (no affordance network).
    pub fn read(heat: &[f32], task: Task) -> Option<Self> {
        if heat.len() < TASKS {
            return None;
        }
        let values = task_presence(heat);
        let p = values[task.index()];
        let threshold = presence_threshold(task);
        let absent = p < threshold;
        let text = absent.then(|| {
            let present: Vec<&str> = Task::ALL
                .iter()
                .filter(|&&t| readable(t) && values[t.index()] >= presence_threshold(t))
                .map(|t| t.name())
                .collect();
            format!(
                "the heatmap shows little of {task} on this cloud (presence {p:.2}, below \
                 {threshold}): the object, or this view of it, may not afford {task}{}",
                if present.is_empty() {
                    String::new()
                } else {
                    format!("; it reads {} as present", present.join(", "))
                }
            )
        });
        Some(Self {
            values,
            absent,
            text,
        })
    }
}

impl Detection {
    /// The reading of this detection's heatmap for `task`, the task it was run for
    /// ([`Presence::read`]); `None` without an affordance network.
    pub fn presence(&self, task: Task) -> Option<Presence> {
        self.heat.as_deref().and_then(|h| Presence::read(h, task))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presence_is_the_mean_of_the_hottest_points_and_warns_of_a_cold_task() {
        // 400 points: `grasp` hot on a quarter of them, `cut` cold everywhere but one point.
        let mut heat = vec![0.0; 400 * TASKS];
        for i in 0..400 {
            heat[i * TASKS + Task::Grasp.index()] = if i < 100 { 0.9 } else { 0.1 };
        }
        heat[7 * TASKS + Task::Cut.index()] = 1.0;
        let p = task_presence(&heat);
        assert!((p[Task::Grasp.index()] - 0.9).abs() < 1e-6);
        assert!((p[Task::Cut.index()] - 0.01).abs() < 1e-6);
        let cut = Presence::read(&heat, Task::Cut).expect("a reading");
        assert!(cut.absent);
        assert_eq!(
            cut.text.as_deref(),
            Some(
                "the heatmap shows little of cut on this cloud (presence 0.01, below 0.3): the \
                 object, or this view of it, may not afford cut; it reads grasp as present"
            )
        );
        let grasp = Presence::read(&heat, Task::Grasp).expect("a reading");
        assert!(!grasp.absent);
        assert_eq!(grasp.text, None);
        assert_eq!(grasp.values, p);
        // `wear` is never warned of (the network cannot tell), nor named present above.
        assert_eq!(
            Presence::read(&heat, Task::Wear).map(|w| w.absent),
            Some(false)
        );
        assert_eq!(Presence::read(&[], Task::Grasp), None);
        assert_eq!(task_presence(&[]), [0.0; TASKS]);
    }
}
