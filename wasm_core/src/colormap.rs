//! Colour maps shared by everything that draws tograsp's results: the PNG pictures of the training
//! tools and the bridge's viser scene (the browser app keeps its own copy in TypeScript).

/// An 8-bit RGB colour.
pub type Rgb = [u8; 3];

/// A perceptual-ish heat colour map: dark blue (0) → cyan → green → yellow → red (1). Values
/// outside [0, 1] are clamped; NaN maps to 0.
pub fn heat_color(v: f32) -> Rgb {
    const STOPS: [(f32, [f32; 3]); 5] = [
        (0.0, [40.0, 40.0, 120.0]),
        (0.3, [40.0, 140.0, 200.0]),
        (0.55, [90.0, 200.0, 120.0]),
        (0.8, [250.0, 210.0, 40.0]),
        (1.0, [220.0, 40.0, 30.0]),
    ];
    let v = if v.is_finite() {
        v.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let k = STOPS
        .iter()
        .position(|s| s.0 >= v)
        .unwrap_or(STOPS.len() - 1)
        .max(1);
    let (a, b) = (STOPS[k - 1], STOPS[k]);
    let t = (v - a.0) / (b.0 - a.0);
    std::array::from_fn(|i| (a.1[i] + t * (b.1[i] - a.1[i])) as u8)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heat_colours_run_cold_to_hot() {
        assert_eq!(heat_color(0.0), [40, 40, 120]);
        assert_eq!(heat_color(1.0), [220, 40, 30]);
        assert_eq!(heat_color(f32::NAN), heat_color(0.0));
        assert_eq!(heat_color(7.0), heat_color(1.0));
        // Hotter means redder and less blue across the map.
        assert!(heat_color(0.9)[0] > heat_color(0.1)[0]);
        assert!(heat_color(0.9)[2] < heat_color(0.1)[2]);
    }
}
