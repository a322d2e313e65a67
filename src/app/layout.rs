//! Named rectangles of the widgets drawn last frame: the browser test finds
//! buttons and views through them (`layout_json()`), not by pixel positions.

use std::collections::BTreeMap;

use serde::Serialize;

/// A rectangle in CSS/egui points: left, top, width, height.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NamedRect {
    pub x: f32,
    pub y: f32,
    pub w: f32,
    pub h: f32,
}

#[derive(Debug, Clone, Default, PartialEq)]
pub struct Layout {
    rects: BTreeMap<String, NamedRect>,
}

impl Layout {
    /// Forgets the last frame's rectangles (at the start of a frame), so
    /// that a closed view is never outlined or clicked where it was.
    pub fn clear(&mut self) {
        self.rects.clear();
    }

    /// Records where `name` was drawn this frame.
    pub fn record(&mut self, name: impl Into<String>, rect: egui::Rect) {
        self.rects.insert(name.into(), NamedRect { x: rect.min.x, y: rect.min.y, w: rect.width(), h: rect.height() });
    }

    /// Records a widget's response rectangle and hands the response back.
    pub fn named(&mut self, name: impl Into<String>, response: egui::Response) -> egui::Response {
        self.record(name, response.rect);
        response
    }

    pub fn get(&self, name: &str) -> Option<NamedRect> {
        self.rects.get(name).copied()
    }

    /// `{"name": {"x", "y", "w", "h"}, ...}`.
    pub fn to_json(&self) -> String {
        serde_json::to_string(&self.rects).unwrap_or_else(|_| "{}".into())
    }
}
