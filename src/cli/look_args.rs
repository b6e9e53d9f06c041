//! The flags `sim` and `render` share for how a frame looks: the view transform, the exposure
//! and whether the camera sees the lamps.

use crate::render::{View, ViewTransform};

#[derive(Debug, Clone, clap::Args)]
pub struct LookArgs {
    /// How linear light becomes the 8-bit image: `neutral` (Khronos PBR Neutral, Blender's
    /// "Khronos PBR Neutral" view: colours kept, highlights rolled off instead of clipped) or
    /// `standard` (plain sRGB, everything above 1 clipped). EXR output stays linear
    #[arg(long, default_value = "neutral", value_parser = parse_view)]
    pub view: View,
    /// Exposure in stops (EV): the light is multiplied by 2^EV before the view transform
    #[arg(long, value_name = "EV", default_value_t = 0.0, allow_negative_numbers = true, value_parser = parse_exposure)]
    pub exposure: f32,
    /// Let camera rays see the area lights themselves (Blender, whose default is not to, calls
    /// it the light's Ray Visibility > Camera); their light, reflections and images through
    /// glass show either way
    #[arg(long)]
    pub show_lamps: bool,
}

impl LookArgs {
    pub fn view_transform(&self) -> ViewTransform {
        ViewTransform {
            view: self.view,
            exposure_ev: self.exposure,
        }
    }
}

fn parse_view(s: &str) -> Result<View, String> {
    s.parse()
}

fn parse_exposure(s: &str) -> Result<f32, String> {
    match s.trim().parse::<f32>() {
        Ok(v) if v.is_finite() && v.abs() <= 30.0 => Ok(v),
        _ => Err(format!("'{s}' is not an exposure in stops between -30 and 30")),
    }
}
