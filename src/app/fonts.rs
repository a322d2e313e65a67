//! The app's two fonts: subsets of egui's defaults (Ubuntu Light for text,
//! Hack for numbers), made by `assets/fonts/subset.py`. They replace egui's
//! full fonts, which are a tenth of the web bundle, and cover what our text
//! uses: Latin, Greek, Cyrillic (file names), punctuation, arrows and
//! mathematical signs.

use std::sync::Arc;

use egui::{FontData, FontDefinitions, FontFamily};

const PROPORTIONAL: &str = "Ubuntu-Light-derivative-fingercal";
const MONOSPACE: &str = "Hack-Regular-derivative-fingercal";

/// Both families, each falling back on the other for what it lacks.
pub fn definitions() -> FontDefinitions {
    let mut fonts = FontDefinitions::empty();
    fonts.font_data.insert(
        PROPORTIONAL.into(),
        Arc::new(FontData::from_static(include_bytes!("../../assets/fonts/Ubuntu-Light-fingercal.ttf"))),
    );
    fonts.font_data.insert(
        MONOSPACE.into(),
        Arc::new(FontData::from_static(include_bytes!("../../assets/fonts/Hack-Regular-fingercal.ttf"))),
    );
    fonts.families.insert(FontFamily::Proportional, vec![PROPORTIONAL.into(), MONOSPACE.into()]);
    fonts.families.insert(FontFamily::Monospace, vec![MONOSPACE.into(), PROPORTIONAL.into()]);
    fonts
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every character in the app's sources (its strings, that is: the code
    /// is ASCII), the lesson, the exercises and some file-name scripts has a glyph in both
    /// families: a missing one would draw as a box.
    #[test]
    fn every_character_we_write_has_a_glyph() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut text = String::from("Привет ÅÉÎØÜßçñ αβγδθλμσφω ΔΣΦ ±×÷−√≈≤≥∞ →←↑↓ …–—°²³µ");
        let mut files = vec![root.join("assets/lesson.md"), root.join("assets/exercises.md")];
        let dirs = ["src/app", "src/app/session", "src/app/plots", "src/calibration", "src/io", "src/kinematics"];
        for dir in dirs.into_iter().chain(["src/sim", "src/render", "src"]) {
            for entry in std::fs::read_dir(root.join(dir)).unwrap() {
                let path = entry.unwrap().path();
                if path.extension().is_some_and(|e| e == "rs") {
                    files.push(path);
                }
            }
        }
        for f in &files {
            text.push_str(&std::fs::read_to_string(f).unwrap());
        }
        let ctx = egui::Context::default();
        ctx.set_fonts(definitions());
        ctx.run_ui(Default::default(), |_| {}).textures_delta.clear();
        let mut missing = std::collections::BTreeSet::new();
        ctx.fonts_mut(|f| {
            for family in [FontFamily::Proportional, FontFamily::Monospace] {
                let id = egui::FontId::new(14.0, family.clone());
                for c in text.chars().filter(|c| !c.is_control()) {
                    if !f.has_glyph(&id, c) {
                        missing.insert(format!("{c:?} U+{:04X} {family:?}", c as u32));
                    }
                }
            }
        });
        assert!(missing.is_empty(), "no glyph for {missing:?} (in {} files)", files.len());
    }
}
