//! The alignment view: a lab's two recordings, the import's settings, and
//! what the import found (DESIGN §4.11): both speeds before and after the
//! clock offset, the calibrated RMS against the offset, and which marker
//! frames were kept or dropped, and why.

use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};

use super::palette::{color32, ERROR, EXCLUDED, MEASURED, OUTLIER, PREDICTED};
use super::panel::Panel;
use super::platform::{self, PickFor, Picked};
use super::plots::lod::min_max_columns;
use super::session::{AppState, LabImport};
use crate::io::lab::{FrameFate, Signal};

/// Pixel columns the speed traces and the frame strip are reduced to.
const COLUMNS: usize = 1200;
const PLOT_HEIGHT: f32 = 110.0;

/// What the view draws of one import, reduced once.
struct Drawn {
    revision: u64,
    /// Fingertip speed, glove speed on its own clock, and moved by the offset;
    /// each scaled to its largest value.
    speeds: [Vec<[f64; 2]>; 3],
    /// The marker clock's span and, per strip column, the worst fate in it.
    span: (f64, f64),
    strip: Vec<Option<FrameFate>>,
}

pub struct LabWindow {
    pub tx: std::sync::mpsc::Sender<Picked>,
    drawn: Option<Drawn>,
}

impl LabWindow {
    pub fn new(tx: std::sync::mpsc::Sender<Picked>) -> LabWindow {
        LabWindow { tx, drawn: None }
    }
}

/// A speed signal as points, scaled to its largest finite value, `shift` s later.
fn scaled(s: &Signal, shift: f64) -> Vec<[f64; 2]> {
    let max = s.v.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max);
    let k = if max > 0.0 { 1.0 / max } else { 1.0 };
    let t: Vec<f64> = (0..s.v.len()).map(|j| s.t0 + j as f64 * s.h + shift).collect();
    let (lo, hi) = (t.first().copied().unwrap_or(0.0), t.last().copied().unwrap_or(0.0));
    min_max_columns(0..t.len(), &t, |j| s.v[j] * k, (lo, hi), COLUMNS)
}

/// Dropped frames show over kept ones in a column: the worse fate wins.
fn severity(f: FrameFate) -> u8 {
    match f {
        FrameFate::Kept => 0,
        FrameFate::Outside => 1,
        FrameFate::GloveGap => 2,
        FrameFate::MarkerGap => 3,
        FrameFate::HandGap => 4,
    }
}

fn fate_color(f: FrameFate) -> egui::Color32 {
    match f {
        FrameFate::Kept => color32(MEASURED),
        FrameFate::MarkerGap => color32(OUTLIER),
        FrameFate::GloveGap => color32(PREDICTED),
        FrameFate::Outside => color32(EXCLUDED),
        FrameFate::HandGap => color32(ERROR),
    }
}

impl Drawn {
    fn of(lab: &LabImport) -> Option<Drawn> {
        let imported = lab.imported.as_ref()?;
        let speeds = imported.speed_traces();
        let times = &imported.track.times;
        let span = (times.first().copied()?, times.last().copied()?);
        let width = (span.1 - span.0).max(1e-9) / COLUMNS as f64;
        let mut strip: Vec<Option<FrameFate>> = vec![None; COLUMNS];
        for (&t, &f) in times.iter().zip(&imported.fates) {
            let c = (((t - span.0) / width) as usize).min(COLUMNS - 1);
            if strip[c].is_none_or(|g| severity(f) > severity(g)) {
                strip[c] = Some(f);
            }
        }
        Some(Drawn {
            revision: lab.revision,
            speeds: [scaled(&speeds.marker, 0.0), scaled(&speeds.glove, 0.0), scaled(&speeds.glove, speeds.offset_s)],
            span,
            strip,
        })
    }
}

impl Panel for LabWindow {
    fn ui(&mut self, ui: &mut egui::Ui, state: &mut AppState) {
        files(ui, state, &self.tx);
        settings(ui, state);
        if let Some(e) = &state.lab.error {
            ui.colored_label(ui.visuals().error_fg_color, format!("Error: {e}"));
            ui.weak("The trial loaded before is unchanged.");
        }
        if state.lab.imported.is_none() {
            return;
        }
        if self.drawn.as_ref().is_none_or(|d| d.revision != state.lab.revision) {
            self.drawn = Drawn::of(&state.lab);
        }
        report(ui, state);
        let Some(drawn) = &self.drawn else { return };
        speed_plots(ui, state, drawn);
        hand_residual_plot(ui, state);
        cost_plot(ui, state);
        frame_strip(ui, state, drawn);
    }
}

/// The two files, and where the other one is to come from.
fn files(ui: &mut egui::Ui, state: &mut AppState, tx: &std::sync::mpsc::Sender<Picked>) {
    let lab = &state.lab;
    egui::Grid::new("lab_files").num_columns(2).show(ui, |ui| {
        ui.label("Marker file:");
        ui.strong(lab.markers.as_ref().map_or("drop or open one (C3D, TRC, TSV, CSV)", |m| m.name.as_str()));
        ui.end_row();
        ui.label("Glove log:");
        ui.strong(
            lab.glove.as_ref().map_or("drop or open one (CSV: time and one column per input)", |g| g.name.as_str()),
        );
        ui.end_row();
    });
    let open = ui.button("Open lab recordings…");
    if state.layout.named("lab_open", open).clicked() {
        platform::pick_file(tx.clone(), ui.ctx().clone(), PickFor::Lab);
    }
}

/// The import's settings, as `fingercal import` takes them; *Import* applies them.
fn settings(ui: &mut egui::Ui, state: &mut AppState) {
    let lab = &mut state.lab;
    ui.horizontal(|ui| {
        ui.label("Marker:");
        let combo = egui::ComboBox::from_id_salt("lab_marker").selected_text(lab.marker.clone()).show_ui(ui, |ui| {
            for l in &lab.labels {
                ui.selectable_value(&mut lab.marker, l.clone(), l);
            }
        });
        state.layout.record("lab_marker", combo.response.rect);
        ui.label("Glove columns:");
        ui.add(egui::TextEdit::singleline(&mut lab.map).hint_text("theta2=MCP,…").desired_width(120.0))
            .on_hover_text("as --map: model input = the log's column; unmapped inputs go by their own name");
        ui.checkbox(&mut lab.degrees, "degrees");
    });
    ui.horizontal(|ui| {
        let mut given = lab.offset.is_some();
        ui.checkbox(&mut given, "offset given (s)")
            .on_hover_text("marker time = glove time + offset; unticked, the offset is estimated");
        if given {
            let mut o = lab.offset.unwrap_or(lab.imported.as_ref().map_or(0.0, |i| i.report.offset_s));
            ui.add(egui::DragValue::new(&mut o).speed(0.001).max_decimals(4));
            lab.offset = Some(o);
        } else {
            lab.offset = None;
        }
        ui.label("max gap (ms):");
        ui.add(egui::DragValue::new(&mut lab.max_gap_ms).range(1.0..=10_000.0).speed(1.0));
        ui.checkbox(&mut lab.drift, "apply drift");
    });
    hand_markers(ui, state);
    let lab = &mut state.lab;
    if lab.proposed {
        let hand = if lab.hand_markers.is_empty() { "none".to_string() } else { lab.hand_markers.join(", ") };
        ui.colored_label(
            ui.visuals().warn_fg_color,
            format!(
                "Proposed from the labels: fingertip `{}` for the model's index finger, hand markers {hand}. Check them, then press Import.",
                lab.marker
            ),
        );
    }
    let ready = lab.markers.is_some() && lab.glove.is_some();
    ui.horizontal(|ui| {
        let import = ui.add_enabled(ready, egui::Button::new("Import"));
        if state.layout.named("lab_import", import).clicked() {
            state.lab.proposed = false;
            let _ = state.import_lab();
        }
        if let Some(i) = &state.lab.imported {
            if ui.button("Export trial CSV").clicked() {
                platform::save_text("fingercal-trial.csv", i.trial.to_csv(&i.report.provenance()));
            }
        }
    });
}

/// The alignment report, as `fingercal import --json` gives it.
fn report(ui: &mut egui::Ui, state: &mut AppState) {
    let Some(r) = state.lab.imported.as_ref().map(|i| &i.report) else { return };
    let grid = egui::Grid::new("lab_report").num_columns(2).striped(true).show(ui, |ui| {
        let mut row = |k: &str, v: String| {
            ui.label(k);
            ui.strong(v);
            ui.end_row();
        };
        row("markers", format!("{} {}, {} Hz, units {}", r.marker_format, r.marker, r.marker_rate_hz, r.marker_units));
        row("glove", format!("{:.3} Hz{}", r.glove_rate_hz, if r.glove_degrees { ", degrees" } else { "" }));
        let how = if r.offset_given { "given".to_string() } else { confidence(r.confidence) };
        row("clock offset", format!("{:.4} s ({how})", r.offset_s));
        if let Some(rms) = r.rms_mm {
            row("calibrated RMS there", format!("{rms:.3} mm"));
        }
        row("frames kept", format!("{} of {}", r.frames_kept, r.marker_frames));
        row(
            "dropped",
            format!(
                "{} marker gap ({} gaps), {} glove gap > {:.0} ms, {} outside the glove log",
                r.dropped_marker_gap,
                r.gap_count,
                r.dropped_glove_gap,
                r.max_gap_s * 1e3,
                r.dropped_outside
            ),
        );
        if let Some(d) = &r.drift {
            let applied = if d.applied { "applied" } else { "not applied" };
            row("clock drift", format!("{:.1} ms per 100 s ({applied})", d.slope_s_per_s * 1e5));
        }
        match &r.hand {
            Some(h) => {
                let [x, y, z] = h.travel_mm;
                row(
                    "hand frame",
                    format!("{}; travel {x:.0} × {y:.0} × {z:.0} mm, turn {:.1}°", h.markers.join(", "), h.turn_deg),
                );
                let worst = h.per_marker.iter().max_by(|a, b| a.rms_mm.total_cmp(&b.rms_mm));
                let worst = worst.map_or(String::new(), |m| format!("; most: {} {:.2} mm", m.label, m.rms_mm));
                row(
                    "rigid-fit residual",
                    format!("{:.2} mm RMS{worst}; {} frames without the hand", h.residual_rms_mm, h.frames_dropped),
                );
            }
            None => row("frame", "the tracker's (no hand markers)".into()),
        }
        if let Some(f) = r.noise_floor_mm {
            row("noise floor there", format!("{f:.3} mm (the paper's noise)"));
        }
    });
    state.layout.record("lab_report", grid.response.rect);
    for w in &r.warnings {
        ui.colored_label(ui.visuals().warn_fg_color, w);
    }
}

fn confidence(c: Option<f64>) -> String {
    c.map_or("estimated".into(), |c| format!("estimated, confidence {c:.2}"))
}

fn small_plot(id: &str, x_label: &str) -> Plot<'static> {
    Plot::new(id.to_string())
        .height(PLOT_HEIGHT)
        .x_axis_label(x_label.to_string())
        .legend(Legend::default())
        .allow_scroll(false)
}

/// The speeds on the marker clock: the glove's on its own clock first, then moved by the offset.
fn speed_plots(ui: &mut egui::Ui, state: &mut AppState, d: &Drawn) {
    let points = |v: &Vec<[f64; 2]>| v.iter().copied().collect::<PlotPoints<'static>>();
    let offset = state.lab.imported.as_ref().map_or(0.0, |i| i.report.offset_s);
    for (k, (id, title)) in
        [("lab_speed_before", "before: glove on its own clock"), ("lab_speed_after", "after the offset")]
            .into_iter()
            .enumerate()
    {
        ui.label(format!("Speeds, each scaled to its largest, {title}"));
        let shown = small_plot(id, "t (s), marker clock").show(ui, |p| {
            p.line(Line::new("fingertip speed", points(&d.speeds[0])).color(color32(MEASURED)));
            let label =
                if k == 0 { "joint-angle speed".to_string() } else { format!("joint-angle speed, +{offset:.3} s") };
            p.line(Line::new(label, points(&d.speeds[1 + k])).color(color32(PREDICTED)));
        });
        state.layout.record(id, shown.response.rect);
    }
}

/// The calibrated RMS against the offset, filling in as it is computed.
fn cost_plot(ui: &mut egui::Ui, state: &mut AppState) {
    let Some(cost) = &state.lab.cost else { return };
    let pts = cost.points();
    let progress =
        if cost.done() { String::new() } else { format!(" (computing: {} of {})", pts.len(), cost.offsets.len()) };
    ui.label(format!("Calibrated RMS against the offset{progress}"));
    let offset = state.lab.imported.as_ref().map_or(0.0, |i| i.report.offset_s);
    let shown = small_plot("lab_cost", "offset (s)").y_axis_label("RMS (mm)").show(ui, |p| {
        p.line(Line::new("RMS", pts.into_iter().collect::<PlotPoints<'static>>()).color(color32(PREDICTED)));
        p.vline(VLine::new("offset used", offset).color(color32(MEASURED)));
    });
    state.layout.record("lab_cost_plot", shown.response.rect);
}

/// One strip along the marker clock: each column coloured by the worst fate of its frames.
fn frame_strip(ui: &mut egui::Ui, state: &mut AppState, d: &Drawn) {
    ui.label(format!("Marker frames, {:.1} s to {:.1} s:", d.span.0, d.span.1));
    let width = ui.available_width().max(50.0);
    let (rect, _) = ui.allocate_exact_size(egui::vec2(width, 18.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    let w = rect.width() / d.strip.len() as f32;
    for (c, f) in d.strip.iter().enumerate() {
        let Some(f) = f else { continue };
        let x = rect.left() + c as f32 * w;
        let col = egui::Rect::from_min_max(egui::pos2(x, rect.top()), egui::pos2(x + w.max(1.0), rect.bottom()));
        painter.rect_filled(col, 0.0, fate_color(*f));
    }
    state.layout.record("lab_frames", rect);
    ui.horizontal_wrapped(|ui| {
        for (f, name) in [
            (FrameFate::Kept, "kept"),
            (FrameFate::MarkerGap, "marker hidden"),
            (FrameFate::GloveGap, "glove gap"),
            (FrameFate::Outside, "outside the glove log"),
            (FrameFate::HandGap, "hand frame lost"),
        ] {
            let (r, _) = ui.allocate_exact_size(egui::vec2(10.0, 10.0), egui::Sense::hover());
            ui.painter().rect_filled(r, 2.0, fate_color(f));
            ui.label(name);
        }
    });
}

/// The hand markers, ticked from the file's labels (the fingertip is not one).
fn hand_markers(ui: &mut egui::Ui, state: &mut AppState) {
    let lab = &mut state.lab;
    let mut boxes: Vec<(String, egui::Rect)> = Vec::new();
    let response = ui
        .horizontal_wrapped(|ui| {
            ui.label("Hand markers:").on_hover_text(
                "three or more markers on the back of the hand: the fingertip is fitted in the hand's frame, \
                 so the hand may move (as --hand-markers)",
            );
            for l in lab.labels.clone() {
                if l.eq_ignore_ascii_case(&lab.marker) {
                    continue;
                }
                let mut on = lab.hand_markers.iter().any(|h| h.eq_ignore_ascii_case(&l));
                let tick = ui.checkbox(&mut on, &l);
                boxes.push((format!("lab_hand_{l}"), tick.rect));
                if tick.changed() {
                    lab.hand_markers.retain(|h| !h.eq_ignore_ascii_case(&l));
                    if on {
                        lab.hand_markers.push(l.clone());
                    }
                }
            }
            if (1..3).contains(&lab.hand_markers.len()) {
                ui.colored_label(ui.visuals().warn_fg_color, "tick three or more (or none)");
            }
        })
        .response;
    state.layout.record("lab_hand_markers", response.rect);
    for (name, rect) in boxes {
        state.layout.record(&name, rect);
    }
}

/// The hand frame's rigid-fit residual over time: skin motion, or a marker
/// that slides, shows as a rise.
fn hand_residual_plot(ui: &mut egui::Ui, state: &mut AppState) {
    let Some(imported) = state.lab.imported.as_ref() else { return };
    let Some(hand) = imported.hand.as_ref() else { return };
    let times = &imported.track.times;
    let (lo, hi) = (times.first().copied().unwrap_or(0.0), times.last().copied().unwrap_or(0.0));
    let r = &hand.residual_mm;
    let seen = (0..times.len().min(r.len())).filter(|&f| r[f].is_some());
    let points = min_max_columns(seen, times, |f| r[f].unwrap_or(0.0), (lo, hi), COLUMNS);
    ui.label("Hand frame: the rigid fit's residual over time (skin motion)");
    let shown = small_plot("lab_hand_residual", "t (s), marker clock").show(ui, |p| {
        p.line(
            Line::new("residual RMS (mm)", points.into_iter().collect::<PlotPoints<'static>>()).color(color32(ERROR)),
        );
    });
    state.layout.record("lab_hand_residual", shown.response.rect);
}
