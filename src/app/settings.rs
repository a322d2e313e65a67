//! What the app remembers between sessions: the theme and the UI zoom, and
//! the student's exercise records. In the browser they live in localStorage
//! (`fingercal.settings`, `fingercal.exercises`), natively in
//! `$XDG_CONFIG_HOME/fingercal/settings.json` and `exercises.json` (or
//! `~/.config/...`). Tests and headless renders never read or write them.

use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    pub dark: bool,
    /// egui's zoom factor (Ctrl +/−).
    pub zoom: f32,
}

impl Default for Settings {
    fn default() -> Self {
        Settings { dark: true, zoom: 1.0 }
    }
}

/// The zoom range a stored setting may restore (egui's keyboard zoom goes from 0.2 to 5).
const ZOOM: std::ops::RangeInclusive<f32> = 0.2..=5.0;

impl Settings {
    /// Parses stored settings; anything unreadable gives the defaults, so a
    /// damaged file can never stop the app from starting.
    pub fn from_json(text: &str) -> Settings {
        let s: Settings = serde_json::from_str(text).unwrap_or_default();
        let zoom = if s.zoom.is_finite() { s.zoom.clamp(*ZOOM.start(), *ZOOM.end()) } else { 1.0 };
        Settings { zoom, ..s }
    }

    pub fn to_json(self) -> String {
        serde_json::to_string(&self).unwrap_or_default()
    }

    pub fn load() -> Option<Settings> {
        read("settings").map(|t| Settings::from_json(&t))
    }

    pub fn save(self) {
        write("settings", &self.to_json());
    }
}

#[cfg(not(target_arch = "wasm32"))]
fn path(name: &str) -> Option<std::path::PathBuf> {
    let base = std::env::var_os("XDG_CONFIG_HOME")
        .map(std::path::PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| std::path::PathBuf::from(h).join(".config")))?;
    Some(base.join("fingercal").join(format!("{name}.json")))
}

/// The stored text of `name` (`settings`, `exercises`).
#[cfg(not(target_arch = "wasm32"))]
pub fn read(name: &str) -> Option<String> {
    std::fs::read_to_string(path(name)?).ok()
}

#[cfg(not(target_arch = "wasm32"))]
pub fn write(name: &str, text: &str) {
    let Some(p) = path(name) else { return };
    if let Some(dir) = p.parent() {
        let _ = std::fs::create_dir_all(dir);
    }
    if let Err(e) = std::fs::write(&p, text) {
        log::warn!("cannot save {name} to {}: {e}", p.display());
    }
}

#[cfg(target_arch = "wasm32")]
pub fn read(name: &str) -> Option<String> {
    web_sys::window()?.local_storage().ok()??.get_item(&format!("fingercal.{name}")).ok()?
}

#[cfg(target_arch = "wasm32")]
pub fn write(name: &str, text: &str) {
    if let Some(Ok(Some(s))) = web_sys::window().map(|w| w.local_storage()) {
        let _ = s.set_item(&format!("fingercal.{name}"), text);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stored_settings_round_trip_and_damage_gives_defaults() {
        let s = Settings { dark: false, zoom: 1.5 };
        assert_eq!(Settings::from_json(&s.to_json()), s);
        assert_eq!(Settings::from_json("not json"), Settings::default());
        assert_eq!(Settings::from_json("{\"zoom\": 40}").zoom, 5.0);
        assert_eq!(Settings::from_json("{\"dark\": false}"), Settings { dark: false, zoom: 1.0 });
    }
}
