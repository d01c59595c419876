//! The inspected joint: its values in GPO units and a plot of its recent positions.

use egui::{Color32, Pos2, Sense, Stroke, Ui, Vec2};
use shapewrap::Joint;

/// What the joint panel shows, as plain data: the studio copies it from the capture's
/// joint inspector (`capture::inspect::JointInspector`), so that the console needs no
/// capture and its tests no app.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointView {
    /// The joint clicked; none while nothing is inspected.
    pub joint: Option<Joint>,
    /// Its latest values; none before its first sample.
    pub latest: Option<JointValues>,
    /// Seconds since inspection of the joint began and its position then (mm), oldest
    /// first.
    pub track: Vec<(f32, [f32; 3])>,
    /// How much time the plot spans (s): the inspector's span.
    pub span_s: f32,
}

/// A joint's values in Global Position and Orientation units, as the GPO file writes
/// them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointValues {
    /// X forward at homing, Y up, Z right; mm.
    pub position: [f32; 3],
    /// Roll, pitch, yaw; degrees.
    pub angles: [f32; 3],
}

/// The inspected joint: position (mm) and orientation (degrees) in GPO units, and a plot
/// of its position over the inspector's span (x red, y green, z blue).
pub fn joint_panel(ui: &mut Ui, view: &JointView) {
    let Some(joint) = view.joint else {
        ui.label("click a joint to inspect it");
        return;
    };
    ui.strong(joint.name());
    if let Some(now) = &view.latest {
        let [x, y, z] = now.position;
        // in the order `roll_pitch_yaw` gives them, as the GPO file writes them
        let [roll, pitch, yaw] = now.angles;
        // a position and an angle a row, so that it fits a narrow panel
        egui::Grid::new("joint values").show(ui, |ui| {
            for ((axis, mm), (angle, degrees)) in [("x", x), ("y", y), ("z", z)].into_iter().zip([
                ("roll", roll),
                ("pitch", pitch),
                ("yaw", yaw),
            ]) {
                ui.label(axis);
                ui.monospace(format!("{mm:7.1} mm"));
                ui.label(angle);
                ui.monospace(format!("{degrees:6.1}°"));
                ui.end_row();
            }
        });
    }
    plot(ui, &view.track, view.span_s);
}

/// The plot's widest (points); it is as wide as the panel leaves it, down to
/// [`PLOT_MIN_WIDTH`].
const PLOT_WIDTH: f32 = 300.0;
const PLOT_MIN_WIDTH: f32 = 160.0;
const PLOT_HEIGHT: f32 = 120.0;
/// Below the plot: the time axis's ticks and their seconds.
const AXIS_HEIGHT: f32 = 16.0;

/// The least range an axis of the plot spans.
const MIN_RANGE_MM: f32 = 50.0;

/// The axes' names and colours, in the legend and the plot.
const AXES: [(&str, Color32); 3] = [
    ("x", Color32::LIGHT_RED),
    ("y", Color32::LIGHT_GREEN),
    ("z", Color32::LIGHT_BLUE),
];

/// x, y and z against time (seconds since the joint was clicked, on the axis below),
/// each in its own colour and scaled to its own range (at least [`MIN_RANGE_MM`]); the
/// legend under it names each line and the range it spans, bottom to top.
fn plot(ui: &mut Ui, samples: &[(f32, [f32; 3])], span_s: f32) {
    let width = ui.available_width().clamp(PLOT_MIN_WIDTH, PLOT_WIDTH);
    let size = Vec2::new(width, PLOT_HEIGHT + AXIS_HEIGHT);
    let (response, painter) = ui.allocate_painter(size, Sense::hover());
    let area = egui::Rect::from_min_size(response.rect.min, Vec2::new(width, PLOT_HEIGHT));
    painter.rect_filled(area, 2.0, Color32::from_gray(24));
    let (Some(first), Some(last)) = (samples.first(), samples.last()) else {
        return;
    };
    // a margin, so that the extremes are drawn whole
    let rect = area.shrink(4.0);
    let start = first.0.max(last.0 - span_s);
    let x = |t: f32| rect.left() + (t - start) / span_s * rect.width();
    time_axis(&painter, rect, area.bottom(), start, span_s);
    let mut ranges = [(0.0, 0.0); 3];
    for (axis, (_, colour)) in AXES.iter().enumerate() {
        // each axis over its own range, so that a small motion still shows its shape
        let (low, high) = samples
            .iter()
            .map(|(_, p)| p[axis])
            .fold((f32::MAX, f32::MIN), |(lo, hi), v| (lo.min(v), hi.max(v)));
        // at least MIN_RANGE_MM tall, centred, so that a still axis draws flat
        let height = (high - low).max(MIN_RANGE_MM);
        let low = (low + high - height) / 2.0;
        ranges[axis] = (low, low + height);
        let y = |v: f32| rect.bottom() - (v - low) / height * rect.height();
        // two points a pixel at the most
        let step = samples.len().div_ceil(2 * width as usize).max(1);
        let line: Vec<Pos2> = samples
            .iter()
            .step_by(step)
            .chain(std::iter::once(last))
            .map(|(t, p)| Pos2::new(x(*t), y(p[axis])))
            .collect();
        painter.add(egui::Shape::line(line, Stroke::new(2.0, *colour)));
    }
    ui.horizontal_wrapped(|ui| {
        for ((name, colour), (low, high)) in AXES.iter().zip(ranges) {
            // rounded outwards, so that the range shown holds the whole line
            let (low, high) = (low.floor(), high.ceil());
            let text = egui::RichText::new(format!("{name}: {low:.0} to {high:.0} mm"));
            // an entry wraps whole, not in the middle of a number
            ui.add(egui::Label::new(text.color(*colour)).extend());
        }
    });
}

/// Ticks along the plot's bottom edge (`rect` is the plotted area), labelled in whole
/// seconds since inspection began, about five of them over the span.
fn time_axis(painter: &egui::Painter, rect: egui::Rect, bottom: f32, start: f32, span_s: f32) {
    let colour = Color32::GRAY;
    let x = |t: f32| rect.left() + (t - start) / span_s * rect.width();
    let every = (span_s / 5.0).ceil().max(1.0);
    let mut tick = (start / every).ceil() * every;
    while tick <= start + span_s + 1e-3 {
        let at = x(tick);
        painter.line_segment(
            [Pos2::new(at, bottom - 3.0), Pos2::new(at, bottom + 2.0)],
            Stroke::new(1.0, colour),
        );
        // the end labels kept within the plot's width
        let align = if at - rect.left() < 8.0 {
            egui::Align2::LEFT_TOP
        } else if rect.right() - at < 8.0 {
            egui::Align2::RIGHT_TOP
        } else {
            egui::Align2::CENTER_TOP
        };
        painter.text(
            Pos2::new(at, bottom + 2.0),
            align,
            format!("{tick:.0} s"),
            egui::FontId::proportional(10.0),
            colour,
        );
        tick += every;
    }
}
