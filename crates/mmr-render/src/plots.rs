//! Time-series figures as SVG: the safety margins (Fig. 7e), base pose, joints and EE
//! tracking (the hardware figures) and the grasp error (Fig. 12). Stacked panels share the
//! time axis; each has round ticks labelled with the digits their spacing needs, a legend
//! outside the data, and values in a unit chosen for their size.

use crate::analysis::Scene;
use crate::text::{escape, width_px};
use crate::ticks::{fmt_tick, nice_ticks, tick_step};
use mmr_core::formation::rot;
use std::fmt::Write;

/// One line of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Stroke colour.
    pub color: String,
    /// Dashed (references, limits).
    pub dashed: bool,
    /// `(t, value)` points; non-finite values break the line.
    pub points: Vec<(f64, f64)>,
}

/// A marked point of a panel with its text (a minimum, say).
#[derive(Debug, Clone)]
pub struct Note {
    /// Time (s).
    pub t: f64,
    /// Value, in the panel's unit.
    pub value: f64,
    /// The text beside the mark.
    pub text: String,
    /// Colour of mark and text.
    pub color: String,
}

/// One panel: axes, lines, a y label.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// Y axis label (with unit).
    pub ylabel: String,
    /// The lines.
    pub series: Vec<Series>,
    /// The y range shown; `None`: the data's range. Lines beyond it are clipped.
    pub y_range: Option<(f64, f64)>,
    /// Marked points.
    pub notes: Vec<Note>,
}

/// Robot colours (colour-blind-friendly cycle).
pub const PALETTE: [&str; 8] = [
    "#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#000000", "#f0e442",
];

fn color(i: usize) -> String {
    PALETTE[i % PALETTE.len()].to_string()
}

/// A length unit for values whose largest magnitude is `max_abs_m` metres: the factor
/// from metres and its name (m from 1 m, mm from 1 mm, µm from 1 µm, nm below).
pub fn length_unit(max_abs_m: f64) -> (f64, &'static str) {
    if !(max_abs_m < 1.0) {
        (1.0, "m")
    } else if max_abs_m >= 1e-3 {
        (1e3, "mm")
    } else if max_abs_m >= 1e-6 {
        (1e6, "µm")
    } else {
        (1e9, "nm")
    }
}

/// The largest finite magnitude of the values.
fn max_abs(values: impl Iterator<Item = f64>) -> f64 {
    values
        .filter(|v| v.is_finite())
        .fold(0.0, |m, v| m.max(v.abs()))
}

/// Figure width (px).
const WIDTH: f64 = 900.0;
/// Height of one panel (px).
const PANEL_H: f64 = 230.0;

/// The y range of a panel: its own, or the data's (padded by 6 %; a constant series gets a
/// band of 10 % of its value about it, 1e-3 about zero; a varying one keeps its own scale
/// however small).
fn y_range(panel: &Panel) -> (f64, f64) {
    if let Some(r) = panel.y_range {
        return r;
    }
    let values = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .map(|p| p.1)
        .filter(|v| v.is_finite());
    let (mut lo, mut hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if !(hi - lo > 1e-12 * lo.abs().max(hi.abs())) {
        let m = if lo == 0.0 { 1e-3 } else { lo.abs() * 0.1 };
        lo -= m;
        hi += m;
    }
    let pad = 0.06 * (hi - lo);
    (lo - pad, hi + pad)
}

/// Stacked panels sharing the time axis; `title` on top. 900 px wide, 230 px a panel; the
/// left margin fits the widest y tick label, the right one the widest legend label.
pub fn panels_svg(title: &str, panels: &[Panel], xlabel: &str) -> String {
    let (top, tick_px, label_px) = (40.0, 11.0, 12.0);
    let h = top + PANEL_H * panels.len() as f64 + 30.0;
    let all = || {
        panels
            .iter()
            .flat_map(|p| p.series.iter())
            .flat_map(|s| s.points.iter())
    };
    let (t0, t1) = all()
        .filter(|p| p.0.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let (t0, t1) = if t0.is_finite() && t1 > t0 {
        (t0, t1)
    } else if t0.is_finite() {
        (t0, t0 + 1.0)
    } else {
        (0.0, 1.0)
    };
    let ranges: Vec<(f64, f64)> = panels.iter().map(y_range).collect();
    let y_ticks: Vec<Vec<f64>> = ranges
        .iter()
        .map(|&(lo, hi)| nice_ticks(lo, hi, 5))
        .collect();
    let y_labels: Vec<Vec<String>> = y_ticks
        .iter()
        .map(|ticks| {
            let step = tick_step(ticks);
            ticks.iter().map(|&v| fmt_tick(v, step)).collect()
        })
        .collect();
    let widest_tick = y_labels
        .iter()
        .flatten()
        .map(|l| width_px(l, tick_px))
        .fold(0.0, f64::max);
    let widest_legend = panels
        .iter()
        .flat_map(|p| p.series.iter())
        .map(|s| width_px(&s.label, tick_px))
        .fold(0.0, f64::max);
    let left = (8.0 + 1.2 * label_px + 8.0 + widest_tick + 8.0).max(70.0);
    let right = (12.0 + 28.0 + widest_legend + 10.0).max(120.0);
    let pw = WIDTH - left - right;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH:.0}" height="{h:.0}" viewBox="0 0 {WIDTH:.0} {h:.0}" font-family="DejaVu Sans, sans-serif">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text class="title" x="{:.0}" y="24" font-size="18" text-anchor="middle">{}</text>"#,
        WIDTH / 2.0,
        escape(title)
    );
    for (pi, panel) in panels.iter().enumerate() {
        let y0 = top + PANEL_H * pi as f64 + 10.0;
        let pih = PANEL_H - 60.0;
        let (lo, hi) = ranges[pi];
        let xs = |t: f64| left + (t - t0) / (t1 - t0) * pw;
        let ys = |v: f64| y0 + pih - (v - lo) / (hi - lo) * pih;
        let _ = writeln!(
            s,
            r##"<g class="panel"><clipPath id="panel-{pi}"><rect x="{left:.1}" y="{y0:.1}" width="{pw:.1}" height="{pih:.1}"/></clipPath>"##
        );
        let _ = writeln!(
            s,
            r#"<text class="panel-title" x="{left:.1}" y="{:.1}" font-size="14">{}</text>"#,
            y0 - 4.0,
            escape(&panel.title)
        );
        let _ = writeln!(
            s,
            r#"<g class="axis" data-axis="{pi}-y" font-size="{tick_px}" text-anchor="end">"#
        );
        for (v, label) in y_ticks[pi].iter().zip(&y_labels[pi]) {
            let y = ys(*v);
            let _ = writeln!(
                s,
                r##"<line x1="{left:.1}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text class="tick" x="{:.1}" y="{:.1}">{}</text>"##,
                left + pw,
                left - 6.0,
                y + 4.0,
                label
            );
        }
        s.push_str("</g>\n");
        let t_ticks = nice_ticks(t0, t1, 8);
        let t_step = tick_step(&t_ticks);
        let _ = writeln!(
            s,
            r#"<g class="axis" data-axis="{pi}-t" font-size="{tick_px}" text-anchor="middle">"#
        );
        for t in t_ticks {
            let x = xs(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{y0:.1}" x2="{x:.1}" y2="{:.1}" stroke="#eee"/><text class="tick" x="{x:.1}" y="{:.1}">{}</text>"##,
                y0 + pih,
                y0 + pih + 15.0,
                fmt_tick(t, t_step)
            );
        }
        s.push_str("</g>\n");
        let _ = writeln!(
            s,
            r##"<rect x="{left:.1}" y="{y0:.1}" width="{pw:.1}" height="{pih:.1}" fill="none" stroke="#444"/>"##
        );
        let _ = writeln!(
            s,
            r#"<text class="axis-label" transform="translate({:.1},{:.1}) rotate(-90)" font-size="{label_px}" text-anchor="middle">{}</text>"#,
            8.0 + label_px,
            y0 + pih / 2.0,
            escape(&panel.ylabel)
        );
        if pi + 1 == panels.len() {
            let _ = writeln!(
                s,
                r#"<text class="axis-label" x="{:.1}" y="{:.1}" font-size="{label_px}" text-anchor="middle">{}</text>"#,
                left + pw / 2.0,
                y0 + pih + 34.0,
                escape(xlabel)
            );
        }
        // far beyond the panel a coordinate is clamped (the clip hides it either way)
        let (ylo, yhi) = (lo - 10.0 * (hi - lo), hi + 10.0 * (hi - lo));
        let _ = writeln!(s, r#"<g clip-path="url(#panel-{pi})">"#);
        for series in &panel.series {
            let mut d = String::new();
            let mut pen = false;
            for &(t, v) in &series.points {
                if !(t.is_finite() && v.is_finite()) {
                    pen = false;
                    continue;
                }
                let _ = write!(
                    d,
                    "{}{:.1},{:.1} ",
                    if pen { "L" } else { "M" },
                    xs(t),
                    ys(v.clamp(ylo, yhi))
                );
                pen = true;
            }
            let dash = if series.dashed {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            };
            let _ = writeln!(
                s,
                r#"<path class="series" d="{}" fill="none" stroke="{}" stroke-width="1.6"{dash}/>"#,
                d.trim_end(),
                series.color
            );
        }
        s.push_str("</g>\n");
        // boxes of the notes placed so far (x0, y0, x1, y1)
        let mut placed: Vec<[f64; 4]> = Vec::new();
        for note in &panel.notes {
            let (x, y) = (xs(note.t), ys(note.value.clamp(lo, hi)));
            // the text on the side of the mark with more room, above it (or below near the
            // top), further away where an earlier note is; on a white box that keeps the
            // lines from crossing it
            let w = width_px(&note.text, 12.0);
            let tx = if x > left + pw / 2.0 {
                x - 8.0 - w
            } else {
                x + 8.0
            };
            let fits = |ty: f64| {
                ty - 12.0 >= y0 + 2.0
                    && ty + 4.0 <= y0 + pih - 2.0
                    && placed.iter().all(|b| {
                        tx + w + 2.0 < b[0]
                            || tx - 2.0 > b[2]
                            || ty + 4.0 < b[1]
                            || ty - 12.0 > b[3]
                    })
            };
            let ty = [-12.0, 20.0, -30.0, 38.0, -48.0, 56.0]
                .iter()
                .map(|dy| y + dy)
                .find(|&ty| fits(ty))
                .unwrap_or(if y - 12.0 < y0 + 16.0 {
                    y + 20.0
                } else {
                    y - 12.0
                });
            placed.push([tx - 2.0, ty - 12.0, tx + w + 2.0, ty + 4.0]);
            let _ = writeln!(
                s,
                r##"<g class="note"><circle cx="{x:.1}" cy="{y:.1}" r="4" fill="none" stroke="{c}" stroke-width="2"/><rect x="{:.1}" y="{:.1}" width="{:.1}" height="16" fill="white" fill-opacity="0.85"/><text x="{tx:.1}" y="{ty:.1}" font-size="12" fill="{c}">{}</text></g>"##,
                tx - 2.0,
                ty - 12.0,
                w + 4.0,
                escape(&note.text),
                c = note.color
            );
        }
        let _ = writeln!(s, r#"<g class="legend" font-size="{tick_px}">"#);
        for (si, series) in panel.series.iter().enumerate() {
            let dash = if series.dashed {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            };
            let ly = y0 + 12.0 + 16.0 * si as f64;
            let lx = left + pw + 12.0;
            let _ = writeln!(
                s,
                r#"<line x1="{lx:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="{}" stroke-width="2"{dash}/><text x="{:.1}" y="{:.1}">{}</text>"#,
                lx + 22.0,
                series.color,
                lx + 28.0,
                ly + 4.0,
                escape(&series.label)
            );
        }
        s.push_str("</g></g>\n");
    }
    s.push_str("</svg>\n");
    s
}

/// The figure title: what it shows, the scenario, and how the run was made where that is
/// not the ideal simulation (a replay of the reference, a sensing model).
fn caption(scene: &Scene, what: &str) -> String {
    let show = mmr_core::scenario::validate::show;
    let sensing = &scene.scenario.sensing;
    let how = match scene.source {
        crate::analysis::Source::PlanReplay => " (reference replay, not a simulation)".to_string(),
        crate::analysis::Source::Run if !sensing.is_ideal() => format!(
            " (sensing noise {} m, {} rad, delay {} s)",
            show(sensing.noise_m),
            show(sensing.noise_rad),
            show(sensing.delay_s)
        ),
        crate::analysis::Source::Run => String::new(),
    };
    format!("{what} — {}{how}", scene.scenario.name)
}

fn hline(label: &str, c: &str, v: f64, t0: f64, t1: f64) -> Series {
    Series {
        label: label.into(),
        color: c.into(),
        dashed: true,
        points: vec![(t0, v), (t1, v)],
    }
}

/// The smallest finite value of a series and its time.
fn minimum(points: &[(f64, f64)]) -> Option<(f64, f64)> {
    points
        .iter()
        .filter(|p| p.0.is_finite() && p.1.is_finite())
        .copied()
        .reduce(|a, b| if b.1 < a.1 { b } else { a })
}

/// Minimum distance to the static and to the dynamic obstacles vs time, with the
/// `d_safe` and `d_safe_dyn` lines (Fig. 7e), each minimum marked; below, the same
/// margins as the distance above their clearance in mm on an axis a few times the
/// smallest of them, so that 3 mm above `d_safe` is seen apart from touching it.
pub fn margins_svg(scene: &Scene) -> String {
    let (t0, t1) = scene.time_span();
    let p = &scene.scenario.planner;
    let statics: Vec<(f64, f64)> = scene
        .frames
        .iter()
        .map(|f| (f.t, f.static_margin))
        .collect();
    let dynamics: Option<Vec<(f64, f64)>> = scene
        .frames
        .iter()
        .any(|f| f.dynamic_margin.is_some())
        .then(|| {
            scene
                .frames
                .iter()
                .map(|f| (f.t, f.dynamic_margin.unwrap_or(f64::NAN)))
                .collect()
        });
    // (label, points, clearance, its name, colour)
    let mut kinds = vec![("static", statics, p.d_safe_m, "d_safe", color(0))];
    if let Some(d) = dynamics {
        kinds.push(("dynamic", d, p.d_safe_dyn_m, "d_safe_dyn", color(1)));
    }
    let mut series = Vec::new();
    let mut notes = Vec::new();
    for (label, points, clearance, name, c) in &kinds {
        if let Some((t, v)) = minimum(points) {
            notes.push(Note {
                t,
                value: v,
                text: format!("{label} min {v:.3} m at {t:.1} s"),
                color: c.clone(),
            });
        }
        series.push(Series {
            label: (*label).into(),
            color: c.clone(),
            dashed: false,
            points: points.clone(),
        });
        series.push(hline(
            &format!(
                "{name} {} m",
                mmr_core::scenario::validate::show(*clearance)
            ),
            c,
            *clearance,
            t0,
            t1,
        ));
    }
    // the full range from 0 (margins of several metres in an open world are not clipped)
    let top = kinds
        .iter()
        .flat_map(|k| k.1.iter().map(|p| p.1).chain([k.2]))
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let overview = Panel {
        title: "minimum distance of bases, object and arms to the obstacles".into(),
        ylabel: "distance (m)".into(),
        series,
        y_range: Some((-0.03 * top.max(0.1), 1.06 * top.max(0.1))),
        notes,
    };
    // the zoom: distance minus clearance (mm), 0 where a margin touches its clearance
    let mut series = Vec::new();
    let mut notes = Vec::new();
    let mut closest = f64::INFINITY;
    for (label, points, clearance, name, c) in &kinds {
        let above: Vec<(f64, f64)> = points
            .iter()
            .map(|&(t, v)| (t, 1e3 * (v - clearance)))
            .collect();
        if let Some((t, v)) = minimum(&above) {
            closest = closest.min(v);
            let side = if v >= 0.0 { "above" } else { "below" };
            notes.push(Note {
                t,
                value: v,
                text: format!("{label}: {:.1} mm {side} {name} at {t:.1} s", v.abs()),
                color: c.clone(),
            });
        }
        series.push(Series {
            label: format!("{label} − {name}"),
            color: c.clone(),
            dashed: false,
            points: above,
        });
    }
    series.push(hline("clearance", "#000000", 0.0, t0, t1));
    let hi = if closest.is_finite() {
        (6.0 * closest.abs()).clamp(10.0, 200.0)
    } else {
        10.0
    };
    let lo = closest.min(0.0) * 1.3 - 0.12 * hi;
    let zoom = Panel {
        title: "near the clearance: distance above d_safe (static) and d_safe_dyn (dynamic)".into(),
        ylabel: "above clearance (mm)".into(),
        series,
        y_range: Some((lo, hi)),
        notes,
    };
    panels_svg(
        &caption(scene, "Safety margins"),
        &[overview, zoom],
        "time (s)",
    )
}

fn per_robot(
    scene: &Scene,
    title: &str,
    ylabel: &str,
    value: impl Fn(&[f64], usize) -> f64,
) -> Panel {
    let n = scene.model.n_robots();
    let series = (0..n)
        .map(|i| Series {
            label: format!("robot {i}"),
            color: color(i),
            dashed: false,
            points: scene.frames.iter().map(|f| (f.t, value(&f.x, i))).collect(),
        })
        .collect();
    Panel {
        title: title.into(),
        ylabel: ylabel.into(),
        series,
        ..Panel::default()
    }
}

/// Base poses `x_i`, `y_i`, `phi_i` of every robot vs time.
pub fn base_pose_svg(scene: &Scene) -> String {
    let panels = [
        per_robot(scene, "base x", "x (m)", |x, i| x[3 + 6 * i]),
        per_robot(scene, "base y", "y (m)", |x, i| x[4 + 6 * i]),
        per_robot(scene, "base heading", "phi (rad)", |x, i| x[5 + 6 * i]),
    ];
    panels_svg(&caption(scene, "Base poses"), &panels, "time (s)")
}

/// Arm joints `q1`, `q2`, `q3` of every robot vs time.
pub fn joints_svg(scene: &Scene) -> String {
    let panels = [
        per_robot(scene, "q1 (base revolute)", "q1 (rad)", |x, i| x[6 + 6 * i]),
        per_robot(scene, "q2 (prismatic reach)", "q2 (m)", |x, i| x[7 + 6 * i]),
        per_robot(scene, "q3 (EE revolute)", "q3 (rad)", |x, i| x[8 + 6 * i]),
    ];
    panels_svg(&caption(scene, "Arm joints"), &panels, "time (s)")
}

/// EE positions vs time (solid) against the EE positions the reference object pose asks
/// for (dashed, `p_ref + R(psi_ref) r_i`), and the EE tracking error in a unit for its
/// size.
pub fn ee_tracking_svg(scene: &Scene) -> String {
    let n = scene.model.n_robots();
    let grasps = &scene.model.config().object.grasps;
    let has_reference = scene.reference_at(0.0).is_some();
    let desired = |t: f64, i: usize| -> Option<[f64; 2]> {
        let r = scene.reference_at(t)?;
        let g = rot(r[2], grasps.get(i)?.point);
        Some([r[0] + g[0], r[1] + g[1]])
    };
    let mut panels = Vec::new();
    for (axis, name) in [(0usize, "x"), (1, "y")] {
        let mut series = Vec::new();
        for i in 0..n {
            series.push(Series {
                label: format!("EE {i}"),
                color: color(i),
                dashed: false,
                points: scene.frames.iter().map(|f| (f.t, f.ee[i][axis])).collect(),
            });
            if has_reference {
                series.push(Series {
                    label: format!("EE {i} ref"),
                    color: color(i),
                    dashed: true,
                    points: scene
                        .frames
                        .iter()
                        .map(|f| (f.t, desired(f.t, i).map_or(f64::NAN, |d| d[axis])))
                        .collect(),
                });
            }
        }
        panels.push(Panel {
            title: if has_reference {
                format!("EE {name}: actual (solid), from the reference (dashed)")
            } else {
                format!("EE {name}")
            },
            ylabel: format!("{name} (m)"),
            series,
            ..Panel::default()
        });
    }
    if has_reference {
        let errors: Vec<Vec<(f64, f64)>> = (0..n)
            .map(|i| {
                scene
                    .frames
                    .iter()
                    .map(|f| {
                        (
                            f.t,
                            desired(f.t, i)
                                .map_or(f64::NAN, |d| (f.ee[i][0] - d[0]).hypot(f.ee[i][1] - d[1])),
                        )
                    })
                    .collect()
            })
            .collect();
        let (k, unit) = length_unit(max_abs(errors.iter().flatten().map(|p| p.1)));
        let series = errors
            .into_iter()
            .enumerate()
            .map(|(i, points)| Series {
                label: format!("EE {i}"),
                color: color(i),
                dashed: false,
                points: points.into_iter().map(|(t, v)| (t, k * v)).collect(),
            })
            .collect();
        panels.push(Panel {
            title: "EE tracking error |p_ee - p_ee,ref|".into(),
            ylabel: format!("error ({unit})"),
            series,
            ..Panel::default()
        });
    }
    panels_svg(
        &caption(scene, "End-effector tracking"),
        &panels,
        "time (s)",
    )
}

/// Below this (m) a grasp error is the arithmetic's, not the plant's.
const ROUND_OFF_M: f64 = 1e-9;

/// The grasp error (Fig. 12): per adjacent robot pair, the EE distance minus the designed
/// grasp-point distance, and the max-norm of the grasp residual, each in a unit for its
/// size; at round-off level (a simulated plant without sensing noise holds the grasp
/// exactly) the titles say so.
pub fn grasp_error_svg(scene: &Scene) -> String {
    let n = scene.model.n_robots();
    let pairs = scene.frames.first().map_or(0, |f| f.grasp_pair_error.len());
    let pair_max = max_abs(
        scene
            .frames
            .iter()
            .flat_map(|f| f.grasp_pair_error.iter().copied()),
    );
    let (k, unit) = length_unit(pair_max);
    let round_off = |m: f64| {
        if m < ROUND_OFF_M {
            " — round-off level, the grasp is held exactly"
        } else {
            ""
        }
    };
    let series = (0..pairs)
        .map(|p| Series {
            label: format!("EE {p}-{}", (p + 1) % n),
            color: color(p),
            dashed: false,
            points: scene
                .frames
                .iter()
                .map(|f| {
                    (
                        f.t,
                        k * f.grasp_pair_error.get(p).copied().unwrap_or(f64::NAN),
                    )
                })
                .collect(),
        })
        .collect();
    let residual_max = max_abs(scene.frames.iter().map(|f| f.grasp_residual));
    let (kr, unit_r) = length_unit(residual_max);
    let angle_r = match unit_r {
        "m" => "rad",
        "mm" => "mrad",
        "µm" => "µrad",
        _ => "nrad",
    };
    let residual = Series {
        label: "max |g(X)|".into(),
        color: color(6),
        dashed: false,
        points: scene
            .frames
            .iter()
            .map(|f| (f.t, kr * f.grasp_residual))
            .collect(),
    };
    let panels = [
        Panel {
            title: format!(
                "EE distance error |p_ee,i - p_ee,j| - |r_i - r_j|{}",
                round_off(pair_max)
            ),
            ylabel: format!("error ({unit})"),
            series,
            ..Panel::default()
        },
        Panel {
            title: format!(
                "grasp constraint residual (max-norm){}",
                round_off(residual_max)
            ),
            ylabel: format!("residual ({unit_r} | {angle_r})"),
            series: vec![residual],
            ..Panel::default()
        },
    ];
    panels_svg(&caption(scene, "Grasp error"), &panels, "time (s)")
}
