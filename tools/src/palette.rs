//! The figures' colours: Okabe and Ito's colour-blind-safe palette, in an order whose first
//! colours stay apart under every common colour-vision deficiency (the pairs a panel shows
//! most, r/y, Kp/Ki, lambda/mu, PID/FOPID, are blue and vermillion). Yellow is left out: it
//! has too little contrast on the plots' light background.

use plotters::style::{Color, RGBAColor, RGBColor};

pub const BLUE: RGBColor = RGBColor(0, 114, 178);
pub const VERMILLION: RGBColor = RGBColor(213, 94, 0);
pub const BLUISH_GREEN: RGBColor = RGBColor(0, 158, 115);
pub const REDDISH_PURPLE: RGBColor = RGBColor(204, 121, 167);
pub const SKY_BLUE: RGBColor = RGBColor(86, 180, 233);
pub const ORANGE: RGBColor = RGBColor(230, 159, 0);
pub const BLACK: RGBColor = RGBColor(0, 0, 0);

/// The series colours in the order they are handed out.
pub const SERIES: [RGBColor; 7] = [BLUE, VERMILLION, BLUISH_GREEN, REDDISH_PURPLE, SKY_BLUE, ORANGE, BLACK];

/// The colour of series `i` (repeating after seven).
pub fn pick(i: usize) -> RGBAColor {
    SERIES[i % SERIES.len()].to_rgba()
}
