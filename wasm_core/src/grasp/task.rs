//! The paper's tasks and object categories.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// A task a grasp serves (the paper's affordance labels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Task {
    /// Hold the object to hand it over (a mug by its handle).
    Grasp,
    /// Wrap the fingers around the body.
    Wrap,
    /// Hold it so it can pour (a mug or bottle by its rim or body, opening free).
    Pour,
    /// Hold it so it can contain something (opening up and free).
    Contain,
    /// Hold a knife by its handle so the blade cuts.
    Cut,
    /// Hold a hat so it can be put on.
    Wear,
    /// Hold scissors so they can be used as a tool.
    Tooluse,
}

impl Task {
    /// Every task, in the order of the heatmap's columns.
    pub const ALL: [Task; 7] = [
        Task::Grasp,
        Task::Wrap,
        Task::Pour,
        Task::Contain,
        Task::Cut,
        Task::Wear,
        Task::Tooluse,
    ];

    /// Column of this task in a heatmap with one column per task in [`Task::ALL`] order.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The lowercase name used in files, JSON and the CLI.
    pub fn name(self) -> &'static str {
        match self {
            Task::Grasp => "grasp",
            Task::Wrap => "wrap",
            Task::Pour => "pour",
            Task::Contain => "contain",
            Task::Cut => "cut",
            Task::Wear => "wear",
            Task::Tooluse => "tooluse",
        }
    }
}

/// A name that is not a known task or category.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {kind} '{name}'")]
pub struct UnknownName {
    /// "task" or "category".
    pub kind: &'static str,
    /// The name given.
    pub name: String,
}

impl FromStr for Task {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let l = s.trim().to_ascii_lowercase();
        Task::ALL
            .into_iter()
            .find(|t| t.name() == l)
            .ok_or(UnknownName {
                kind: "task",
                name: s.to_string(),
            })
    }
}

impl fmt::Display for Task {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The object categories of the paper's dataset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Category {
    /// Mugs.
    Mug,
    /// Bottles.
    Bottle,
    /// Bowls.
    Bowl,
    /// Knives.
    Knife,
    /// Hats.
    Hat,
    /// Scissors.
    Scissors,
}

impl Category {
    /// Every category.
    pub const ALL: [Category; 6] = [
        Category::Mug,
        Category::Bottle,
        Category::Bowl,
        Category::Knife,
        Category::Hat,
        Category::Scissors,
    ];

    /// The tasks labelled for this category in the dataset.
    pub fn tasks(self) -> &'static [Task] {
        match self {
            Category::Mug => &[Task::Grasp, Task::Wrap, Task::Pour, Task::Contain],
            Category::Bottle => &[Task::Wrap, Task::Pour, Task::Contain],
            Category::Bowl => &[Task::Grasp, Task::Wrap],
            Category::Knife => &[Task::Grasp, Task::Cut],
            Category::Hat => &[Task::Grasp, Task::Wear],
            Category::Scissors => &[Task::Grasp, Task::Tooluse],
        }
    }

    /// The name as in the dataset's file names ("Mug", "Bottle", …).
    pub fn name(self) -> &'static str {
        match self {
            Category::Mug => "Mug",
            Category::Bottle => "Bottle",
            Category::Bowl => "Bowl",
            Category::Knife => "Knife",
            Category::Hat => "Hat",
            Category::Scissors => "Scissors",
        }
    }
}

impl FromStr for Category {
    type Err = UnknownName;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Category::ALL
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(s.trim()))
            .ok_or(UnknownName {
                kind: "category",
                name: s.to_string(),
            })
    }
}

impl fmt::Display for Category {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for t in Task::ALL {
            assert_eq!(t.name().parse::<Task>(), Ok(t));
            assert_eq!(Task::ALL[t.index()], t);
        }
        for c in Category::ALL {
            assert_eq!(c.name().to_lowercase().parse::<Category>(), Ok(c));
        }
        assert!("pour ".parse::<Task>().is_ok());
        assert!("juggle".parse::<Task>().is_err());
        assert_eq!(
            serde_json::to_string(&Task::Tooluse).unwrap(),
            "\"tooluse\""
        );
    }
}
