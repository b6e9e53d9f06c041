//! The view transform: how the film's linear radiance becomes a displayable sRGB colour, as
//! Blender's colour management does it (exposure, then a view, then the sRGB display encoding).
//!
//! - `Neutral` is Khronos PBR Neutral (Khronos Group, "PBR Neutral Tone Mapping", 2024), which
//!   Blender 4.2+ ships as the view "Khronos PBR Neutral". Below about 0.76 it leaves colours as
//!   they are (apart from a tiny toe offset of at most 0.04 that keeps the darkest values black);
//!   above, the brightest channel is compressed towards 1 along the curve
//!   `1 − d² / (peak + d − s)` (s = 0.76, d = 1 − s), which never reaches 1, and the colour is
//!   desaturated towards white by how much it was compressed, as film and eyes do with very bright
//!   light. So a diffuse wall keeps its colour, while a lamp's spot or a caustic rolls off into a
//!   bright, unclipped highlight instead of a flat white blob.
//! - `Standard` is the sRGB curve alone: every channel above 1 is clipped.
//!
//! Exposure scales the radiance by 2^EV first (Blender's Film exposure). The EXR written beside
//! the frames stays linear: the view transform is for 8-bit display only.

use std::str::FromStr;

/// Which curve maps linear radiance to the display.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum View {
    /// Khronos PBR Neutral: colours kept below 0.76, highlights rolled off.
    #[default]
    Neutral,
    /// The sRGB transfer curve with values above 1 clipped.
    Standard,
}

impl View {
    pub const NAMES: [&'static str; 2] = ["neutral", "standard"];

    pub fn name(self) -> &'static str {
        match self {
            View::Neutral => "neutral",
            View::Standard => "standard",
        }
    }
}

impl FromStr for View {
    type Err = String;
    fn from_str(s: &str) -> Result<View, String> {
        match s {
            "neutral" => Ok(View::Neutral),
            "standard" => Ok(View::Standard),
            _ => Err(format!("'{s}' is not a view (use {})", View::NAMES.join(" or "))),
        }
    }
}

/// A view and an exposure: everything between the linear film and the 8-bit image.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ViewTransform {
    pub view: View,
    /// Exposure in stops: the radiance is multiplied by 2^EV before the view.
    pub exposure_ev: f32,
}

impl ViewTransform {
    /// Today's plain sRGB with clipping, no exposure change.
    pub const STANDARD: ViewTransform = ViewTransform {
        view: View::Standard,
        exposure_ev: 0.0,
    };

    /// The display-encoded sRGB colour (each channel in [0, 1]) of a linear Rec.709 colour.
    pub fn display(&self, linear: [f32; 3]) -> [f32; 3] {
        let scale = self.exposure_ev.exp2();
        let c = linear.map(|v| (v * scale).max(0.0));
        let c = match self.view {
            View::Neutral => pbr_neutral(c),
            View::Standard => c,
        };
        c.map(|v| srgb_encode(v.clamp(0.0, 1.0)))
    }

    /// The 8-bit code values of [`ViewTransform::display`].
    pub fn display8(&self, linear: [f32; 3]) -> [u8; 3] {
        self.display(linear).map(|v| (v * 255.0 + 0.5) as u8)
    }
}

/// The sRGB transfer curve (IEC 61966-2-1) of a linear value in [0, 1].
pub fn srgb_encode(x: f32) -> f32 {
    if x <= 0.003_130_8 {
        12.92 * x
    } else {
        1.055 * x.powf(1.0 / 2.4) - 0.055
    }
}

/// Khronos PBR Neutral, linear in and linear out (in [0, 1)).
fn pbr_neutral(c: [f32; 3]) -> [f32; 3] {
    const START_COMPRESSION: f32 = 0.8 - 0.04;
    const DESATURATION: f32 = 0.15;
    // The toe: a small offset, taken off the darkest channel's level, that keeps black black
    // and fades to a constant 0.04 above x = 0.08 (where both pieces meet with equal slope 0).
    let x = c[0].min(c[1]).min(c[2]);
    let offset = if x < 0.08 { x - 6.25 * x * x } else { 0.04 };
    let c = c.map(|v| v - offset);
    let peak = c[0].max(c[1]).max(c[2]);
    if peak < START_COMPRESSION {
        return c;
    }
    // The shoulder: the peak channel follows a curve that meets the identity with slope 1 at
    // START_COMPRESSION and tends to 1 as the peak grows; the hue is kept by scaling all three.
    let d = 1.0 - START_COMPRESSION;
    let new_peak = 1.0 - d * d / (peak + d - START_COMPRESSION);
    let c = c.map(|v| v * new_peak / peak);
    // How far towards white: more as more of the peak was compressed away.
    let g = 1.0 - 1.0 / (DESATURATION * (peak - new_peak) + 1.0);
    c.map(|v| v + (new_peak - v) * g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_bad_name_says_what_exists() {
        for name in View::NAMES {
            assert_eq!(name.parse::<View>().unwrap().name(), name);
        }
        let e = "agx".parse::<View>().unwrap_err();
        assert!(e.contains("neutral") && e.contains("standard"), "{e}");
    }

    #[test]
    fn neutral_is_identity_below_the_shoulder_and_never_reaches_white() {
        let v = ViewTransform::default();
        // Closed forms of the spec: 0.5 loses the 0.04 offset; 0.01 loses 0.01 − 6.25·0.01².
        let half = v.display([0.5; 3])[0];
        assert!((half - srgb_encode(0.46)).abs() < 1e-6, "{half}");
        let dark = v.display([0.01; 3])[0];
        assert!((dark - srgb_encode(6.25e-4)).abs() < 1e-6, "{dark}");
        // A peak of 10: 1 − 0.24² / (9.96 + 0.24 − 0.76).
        let bright = v.display([10.0; 3])[0];
        assert!(
            (bright - srgb_encode(1.0 - 0.0576 / 9.44)).abs() < 1e-6,
            "{bright}"
        );
        // Monotonic and below 1 over a wide range.
        let mut last = -1.0;
        for k in 0..400 {
            let x = 1e-3 * 1.05f32.powi(k);
            let y = v.display([x; 3])[0];
            assert!(y >= last && y < 1.0, "x = {x}: {y} after {last}");
            last = y;
        }
    }

    #[test]
    fn exposure_is_a_power_of_two_before_the_view() {
        let plus_one = ViewTransform {
            view: View::Standard,
            exposure_ev: 1.0,
        };
        assert_eq!(
            plus_one.display([0.1, 0.2, 0.3]),
            ViewTransform::STANDARD.display([0.2, 0.4, 0.6])
        );
        assert_eq!(
            ViewTransform::STANDARD.display8([2.0, 0.0, 0.214_041_14]),
            [255, 0, 128]
        );
    }
}
