//! Training samples, rendered on the fly: a partial view of an object (camera frame), its per-point
//! affordance heatmap, and the object's good and bad grasps per task moved into the same camera
//! frame — what the networks train on.

use crate::affordance::{surface_affordance, AffordanceConfig, SurfaceAffordance};
use crate::frames::AlignedObject;
use crate::render::{RenderError, Renderer, View, ViewConfig};
use nalgebra::Isometry3;
use tograsp_core::grasp::Task;

/// One task's grasps on an object.
#[derive(Debug, Clone)]
pub struct TaskGrasps {
    /// The task.
    pub task: Task,
    /// Successful grasps.
    pub good: Vec<Isometry3<f32>>,
    /// Failed grasps.
    pub bad: Vec<Isometry3<f32>>,
}

impl TaskGrasps {
    /// Both lists moved by `pose` (applied on the left).
    pub fn moved(&self, pose: &Isometry3<f32>) -> Self {
        Self {
            task: self.task,
            good: self.good.iter().map(|g| pose * g).collect(),
            bad: self.bad.iter().map(|g| pose * g).collect(),
        }
    }
}

/// One rendered, labelled view.
#[derive(Debug, Clone)]
pub struct Sample {
    /// The view (points in the camera frame, the object's pose in the camera).
    pub view: View,
    /// Row-major `points × 7` affordance heatmap, columns in [`Task::ALL`] order.
    pub heat: Vec<f32>,
    /// Per task with good grasps, the grasps in the camera frame.
    pub grasps: Vec<TaskGrasps>,
}

/// The seed of view `view` of the `object`-th object in a measurement seeded `seed` (the test
/// split's ESM, heatmap and method tables): distinct for up to 1,000 views of each object, and
/// below 2³² for any object a split holds, so seeds that differ above bit 32 share no view.
pub fn view_seed(seed: u64, object: usize, view: usize) -> u64 {
    seed ^ (object as u64 * 1000 + view as u64)
}

/// Everything needed to render samples of one object quickly, many times.
pub struct SampleSource {
    /// The object.
    pub object: AlignedObject,
    renderer: Renderer,
    affordance: SurfaceAffordance,
    grasps: Vec<TaskGrasps>,
    unlabelled: Vec<Task>,
}

impl SampleSource {
    /// Prepare an object: build its ray-casting BVH and its surface heat.
    pub fn new(object: AlignedObject, cfg: &AffordanceConfig) -> Result<Self, RenderError> {
        let renderer = Renderer::new(&object.mesh)?;
        let affordance = surface_affordance(&object, cfg);
        let grasps = object
            .tasks()
            .into_iter()
            .map(|task| TaskGrasps {
                task,
                good: object.good(task),
                bad: object.bad(task),
            })
            .collect();
        let unlabelled = object.unlabelled_tasks();
        Ok(Self {
            object,
            renderer,
            affordance,
            grasps,
            unlabelled,
        })
    }

    /// [`AlignedObject::unlabelled_tasks`], found once when the source is prepared (every
    /// training view asks).
    pub fn unlabelled_tasks(&self) -> &[Task] {
        &self.unlabelled
    }

    /// The ground-truth heatmap (row-major `points × 7`, as [`Sample::heat`]) at camera-frame
    /// `points` of `view`.
    pub fn heat_at(&self, view: &View, points: &[[f32; 3]]) -> Vec<f32> {
        self.affordance.at(&view.to_mesh_frame(points))
    }

    /// Render the sample for `seed` (the paper's random viewpoint, jitter and dropout).
    pub fn sample(&self, cfg: &ViewConfig, seed: u64) -> Result<Sample, RenderError> {
        let view = self.renderer.random_view(cfg, seed)?;
        let heat = self.heat_at(&view, &view.points);
        let grasps = self
            .grasps
            .iter()
            .map(|g| g.moved(&view.object_to_camera))
            .collect();
        Ok(Sample { view, heat, grasps })
    }
}
