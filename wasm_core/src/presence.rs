//! Which tasks an object affords, read off the visual affordance network's heatmap. The network
//! paints one column per task over the whole cloud, and it is trained cold (all zero) on the
//! tasks an object's category does not have: a mug's `cut`, a knife's `pour`. So the mean heat of
//! a task's hottest points (the [`TOP_POINTS`] the fine ranking takes for the task's region)
//! says whether the object has a part for the task at all: a task's presence. Below
//! [`PRESENCE_THRESHOLD`], the fine ranking pulls the grasps towards points that hold no heat
//! to speak of, and the grasps are the IEN's stream for a task the object may not afford.

use crate::grasp::Task;
use crate::nets::affordance::TASKS;
use crate::pipeline::{heat_column, hottest, Detection, TOP_POINTS};
use serde::Serialize;

/// A task's presence below which the object is read as not affording it (see the module doc).
/// Chosen on the training objects, for a warning that is seldom wrong: the highest threshold at
/// which at most about 3% of the tasks a view shows are warned of (`tograsp-train
/// eval-affordance --train-objects`, which sweeps it; the README gives the figures, and the test
/// split's).
pub const PRESENCE_THRESHOLD: f32 = 0.3;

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
    /// Whether the detected task's presence is below [`PRESENCE_THRESHOLD`].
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
        let absent = p < PRESENCE_THRESHOLD;
        let text = absent.then(|| {
            let present: Vec<&str> = Task::ALL
                .iter()
                .filter(|t| values[t.index()] >= PRESENCE_THRESHOLD)
                .map(|t| t.name())
                .collect();
            format!(
                "the heatmap shows little of {task} on this cloud (presence {p:.2}, below \
                 {PRESENCE_THRESHOLD}): the object, or this view of it, may not afford {task}{}",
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
        assert_eq!(Presence::read(&[], Task::Grasp), None);
        assert_eq!(task_presence(&[]), [0.0; TASKS]);
    }
}
