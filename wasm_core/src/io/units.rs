//! Length units of a cloud file. The networks and the gripper model work in metres (ROS 2's
//! convention, and every depth camera driver's); a file from a scanner or a CAD export may be in
//! millimetres, and read as metres it is a thousand times too big, so every candidate misses it.
//! [`Units`] scales a cloud to metres, [`units_hint`] says when a cloud read as metres is too
//! big to be what a depth camera sees, and [`scaled_too_small`] when one scaled from other units
//! is too small to be an object.

use crate::cloud::bounds_of;

/// The length unit of a cloud's coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Units {
    /// Metres (the default; what the networks take).
    #[default]
    Metres,
    /// Centimetres.
    Centimetres,
    /// Millimetres.
    Millimetres,
}

impl Units {
    /// Every unit, largest first.
    pub const ALL: [Units; 3] = [Units::Metres, Units::Centimetres, Units::Millimetres];

    /// Metres per unit.
    pub fn to_metres(self) -> f32 {
        match self {
            Units::Metres => 1.0,
            Units::Centimetres => 0.01,
            Units::Millimetres => 0.001,
        }
    }

    /// The unit's symbol (`m`, `cm`, `mm`), as [`Units::from_str`](std::str::FromStr) reads it.
    pub fn symbol(self) -> &'static str {
        match self {
            Units::Metres => "m",
            Units::Centimetres => "cm",
            Units::Millimetres => "mm",
        }
    }

    /// `points` in this unit, scaled to metres in place.
    pub fn scale_to_metres(self, points: &mut [[f32; 3]]) {
        let k = self.to_metres();
        if k != 1.0 {
            points.iter_mut().flatten().for_each(|c| *c *= k);
        }
    }

    /// `points`, read in this unit: scaled to metres in place, and what their size then says of
    /// the unit ([`units_hint`], [`scaled_too_small`]).
    pub fn read(self, points: &mut [[f32; 3]]) -> UnitsCheck {
        self.scale_to_metres(points);
        UnitsCheck {
            too_big: units_hint(points),
            too_small: scaled_too_small(points, self),
        }
    }
}

/// What a cloud's size, scaled to metres, says of the units it was read in: at most one of the
/// two is set.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct UnitsCheck {
    /// Too big for a depth camera's frame: read as metres, the file may be in other units.
    pub too_big: Option<UnitsHint>,
    /// Too small to be an object: read in other units, the file may be in metres already (the
    /// warning's words).
    pub too_small: Option<String>,
}

impl std::fmt::Display for Units {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.symbol())
    }
}

impl std::str::FromStr for Units {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Units::ALL
            .into_iter()
            .find(|u| u.symbol() == s)
            .ok_or_else(|| format!("unknown units '{s}' (m, cm or mm)"))
    }
}

/// The largest extent, in metres, a cloud can have and still be one depth camera frame: the far
/// end of the usual depth cameras' range, a whole scene's back wall included.
pub const MAX_FRAME_EXTENT_M: f32 = 20.0;

/// The smallest extent, in metres, a cloud scaled to metres can have and still hold an object.
pub const MIN_OBJECT_EXTENT_M: f32 = 0.01;

/// A cloud read as metres that is too big to be a depth camera's frame.
#[derive(Debug, Clone, PartialEq)]
pub struct UnitsHint {
    /// The largest side of the cloud's bounding box, in the file's numbers.
    pub extent: f32,
    /// The units that would make it between [`MIN_OBJECT_EXTENT_M`] and [`MAX_FRAME_EXTENT_M`]
    /// across, millimetres first (the commoner).
    pub fitting: Vec<Units>,
}

impl std::fmt::Display for UnitsHint {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the cloud spans {:.1} m, more than a depth camera sees (coordinates are read as metres)",
            self.extent
        )?;
        let guesses: Vec<String> = self
            .fitting
            .iter()
            .map(|&u| {
                let name = match u {
                    Units::Centimetres => "centimetres",
                    Units::Millimetres => "millimetres",
                    Units::Metres => "metres",
                };
                format!("{name} ({:.2} m across)", self.extent * u.to_metres())
            })
            .collect();
        if guesses.is_empty() {
            Ok(())
        } else {
            write!(f, ": are they in {}?", guesses.join(" or "))
        }
    }
}

/// The largest side of `points`' bounding box (`None` for no points).
fn extent(points: &[[f32; 3]]) -> Option<f32> {
    let (lo, hi) = bounds_of(points)?;
    Some((0..3).map(|i| hi[i] - lo[i]).fold(0.0f32, f32::max))
}

/// Whether `points`, read as metres, are too big for one depth camera frame
/// ([`MAX_FRAME_EXTENT_M`]), and which units would make them an object's or a scene's size.
/// `None` for a cloud of a plausible size, or an empty one.
pub fn units_hint(points: &[[f32; 3]]) -> Option<UnitsHint> {
    let extent = extent(points)?;
    if extent.is_nan() || extent <= MAX_FRAME_EXTENT_M {
        return None;
    }
    let fitting = [Units::Millimetres, Units::Centimetres]
        .into_iter()
        .filter(|u| (MIN_OBJECT_EXTENT_M..=MAX_FRAME_EXTENT_M).contains(&(extent * u.to_metres())))
        .collect();
    Some(UnitsHint { extent, fitting })
}

/// Whether `points`, scaled to metres from `units` (not metres), are too small to hold an
/// object ([`MIN_OBJECT_EXTENT_M`]): a file already in metres, read in other units. The warning's
/// words, or `None`.
pub fn scaled_too_small(points: &[[f32; 3]], units: Units) -> Option<String> {
    let extent = extent(points)?;
    (units != Units::Metres && extent < MIN_OBJECT_EXTENT_M).then(|| {
        format!(
            "read in {units}, the cloud spans {:.1} mm, smaller than anything a gripper holds: \
             are its coordinates in metres already?",
            extent * 1000.0
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A box `size` across in the file's numbers.
    fn cloud(size: f32) -> Vec<[f32; 3]> {
        vec![[0.0, 0.0, 1.0], [size, size / 2.0, 1.0 + size / 3.0]]
    }

    #[test]
    fn a_cloud_in_metres_needs_no_hint() {
        assert_eq!(units_hint(&cloud(0.25)), None);
        // A depth camera's whole frame, the back wall 6 m away.
        assert_eq!(units_hint(&cloud(6.0)), None);
        assert_eq!(units_hint(&[]), None);
    }

    #[test]
    fn a_mug_in_millimetres_is_named_and_scales_back_to_metres() {
        let mut mug = cloud(120.0);
        let hint = units_hint(&mug).expect("a hint");
        assert_eq!(hint.fitting, [Units::Millimetres, Units::Centimetres]);
        assert_eq!(
            hint.to_string(),
            "the cloud spans 120.0 m, more than a depth camera sees (coordinates are read as \
             metres): are they in millimetres (0.12 m across) or centimetres (1.20 m across)?"
        );
        Units::Millimetres.scale_to_metres(&mut mug);
        for (got, want) in mug[1].iter().zip([0.12, 0.06, 0.041]) {
            assert!((got - want).abs() < 1e-6, "{:?}", mug[1]);
        }
        assert_eq!(units_hint(&mug), None);
    }

    #[test]
    fn only_the_units_that_give_an_objects_or_a_scenes_size_are_guessed() {
        // A 6 m scene in millimetres: in centimetres it would be 60 m.
        assert_eq!(
            units_hint(&cloud(6000.0)).map(|h| h.fitting),
            Some(vec![Units::Millimetres])
        );
        // Too big in any unit: named, with no guess.
        let hint = units_hint(&cloud(5.0e5)).expect("a hint");
        assert!(hint.fitting.is_empty());
        assert!(!hint.to_string().contains('?'), "{hint}");
    }

    #[test]
    fn a_metre_cloud_read_in_millimetres_is_named_too_small() {
        let mut mug = cloud(0.12);
        Units::Millimetres.scale_to_metres(&mut mug);
        assert_eq!(
            scaled_too_small(&mug, Units::Millimetres).as_deref(),
            Some(
                "read in mm, the cloud spans 0.1 mm, smaller than anything a gripper holds: are \
                 its coordinates in metres already?"
            )
        );
        // Read as metres, or a real millimetre file: nothing to say.
        assert_eq!(scaled_too_small(&cloud(0.12), Units::Metres), None);
        let mut real = cloud(120.0);
        Units::Millimetres.scale_to_metres(&mut real);
        assert_eq!(scaled_too_small(&real, Units::Millimetres), None);
    }

    #[test]
    fn reading_in_units_scales_and_says_what_the_size_suggests() {
        let mut mm = cloud(120.0);
        assert_eq!(Units::Millimetres.read(&mut mm), UnitsCheck::default());
        assert!((mm[1][0] - 0.12).abs() < 1e-6, "{:?}", mm[1]);
        let as_metres = Units::Metres.read(&mut cloud(120.0));
        assert_eq!(as_metres.too_big, units_hint(&cloud(120.0)));
        assert!(as_metres.too_big.is_some() && as_metres.too_small.is_none());
        let metres_as_mm = Units::Millimetres.read(&mut cloud(0.12));
        assert!(metres_as_mm.too_big.is_none() && metres_as_mm.too_small.is_some());
    }

    #[test]
    fn units_read_their_symbols_and_refuse_others() {
        for u in Units::ALL {
            assert_eq!(u.symbol().parse::<Units>(), Ok(u));
        }
        assert_eq!(
            "inch".parse::<Units>(),
            Err("unknown units 'inch' (m, cm or mm)".to_string())
        );
    }
}
