//! Time-series figures as SVG: the safety margins (Fig. 7e), base pose, joints and EE
//! tracking (the hardware figures) and the grasp error (Fig. 12).

use crate::analysis::Scene;
use crate::svg::escape;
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

/// One panel: axes, lines, a y label.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Panel title.
    pub title: String,
    /// Y axis label (with unit).
    pub ylabel: String,
    /// The lines.
    pub series: Vec<Series>,
}

/// Robot colours (colour-blind-friendly cycle).
pub const PALETTE: [&str; 8] = [
    "#0072b2", "#d55e00", "#009e73", "#cc79a7", "#e69f00", "#56b4e9", "#000000", "#f0e442",
];

fn color(i: usize) -> String {
    PALETTE[i % PALETTE.len()].to_string()
}

fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let span = (hi - lo).max(1e-12);
    let raw = span / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let mut t = (lo / step).ceil() * step;
    let mut out = Vec::new();
    while t <= hi + 1e-9 * step && out.len() < 50 {
        out.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        t += step;
    }
    out
}

/// A tick label with as many digits as the tick spacing `step` needs to tell neighbouring
/// ticks apart (one beyond the step's first significant digit, for steps of 2.5 x 10^k),
/// in scientific notation for spacings below 1e-3 or values from 1e6 (a grasp error of
/// 1e-11 mm reads `2e-11`, not `0`).
fn fmt_tick(v: f64, step: f64) -> String {
    let step = if step.is_finite() && step > 0.0 {
        step
    } else {
        1.0
    };
    if v == 0.0 || v.abs() < 1e-9 * step {
        return "0".into();
    }
    let trim = |m: &str| -> String {
        if m.contains('.') {
            m.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            m.to_string()
        }
    };
    let step_exp = step.log10().floor();
    if step < 1e-3 || v.abs() >= 1e6 {
        let digits = ((v.abs().log10().floor() - step_exp + 1.0).max(0.0) as usize).min(8);
        let s = format!("{v:.digits$e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        format!("{}e{exponent}", trim(mantissa))
    } else {
        let decimals = ((1.0 - step_exp).max(0.0) as usize).min(8);
        let s = trim(&format!("{v:.decimals$}"));
        if s == "-0" {
            "0".into()
        } else {
            s
        }
    }
}

/// The spacing of evenly spaced ticks (1 for fewer than two).
fn tick_step(ticks: &[f64]) -> f64 {
    match ticks {
        [a, b, ..] => b - a,
        _ => 1.0,
    }
}

/// Stacked panels sharing the time axis; `title` on top. Width 900 px, 230 px a panel.
pub fn panels_svg(title: &str, panels: &[Panel], xlabel: &str) -> String {
    let (w, ph, top, left, right) = (900.0, 230.0, 40.0, 80.0, 190.0);
    let h = top + ph * panels.len() as f64 + 30.0;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{h:.0}" viewBox="0 0 {w:.0} {h:.0}" font-family="DejaVu Sans, sans-serif">"#
    );
    let _ = writeln!(s, r#"<rect width="100%" height="100%" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{:.0}" y="24" font-size="18" text-anchor="middle">{}</text>"#,
        w / 2.0,
        escape(title)
    );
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
    for (pi, panel) in panels.iter().enumerate() {
        let y0 = top + ph * pi as f64 + 10.0;
        let (pw, pih) = (w - left - right, ph - 60.0);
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
        // a constant series: a band of 10 % of its value about it (of 1e-3 about zero);
        // a varying one keeps its own scale however small (grasp errors of 1e-11 mm)
        if !(hi - lo > 1e-12 * lo.abs().max(hi.abs())) {
            let m = if lo == 0.0 { 1e-3 } else { lo.abs() * 0.1 };
            lo -= m;
            hi += m;
        }
        let pad = 0.06 * (hi - lo);
        let (lo, hi) = (lo - pad, hi + pad);
        let xs = |t: f64| left + (t - t0) / (t1 - t0) * pw;
        let ys = |v: f64| y0 + pih - (v - lo) / (hi - lo) * pih;
        let _ = writeln!(
            s,
            r##"<g class="panel"><rect x="{left}" y="{y0:.1}" width="{pw:.1}" height="{pih:.1}" fill="none" stroke="#444"/>"##
        );
        let _ = writeln!(
            s,
            r#"<text x="{left}" y="{:.1}" font-size="14">{}</text>"#,
            y0 - 4.0,
            escape(&panel.title)
        );
        let y_ticks = nice_ticks(lo, hi, 5);
        let y_step = tick_step(&y_ticks);
        for v in y_ticks {
            let y = ys(v);
            let _ = writeln!(
                s,
                r##"<line x1="{left}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" font-size="11" text-anchor="end">{}</text>"##,
                left + pw,
                left - 6.0,
                y + 4.0,
                fmt_tick(v, y_step)
            );
        }
        let t_ticks = nice_ticks(t0, t1, 8);
        let t_step = tick_step(&t_ticks);
        for t in t_ticks {
            let x = xs(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.1}" y1="{y0:.1}" x2="{x:.1}" y2="{:.1}" stroke="#eee"/><text x="{x:.1}" y="{:.1}" font-size="11" text-anchor="middle">{}</text>"##,
                y0 + pih,
                y0 + pih + 15.0,
                fmt_tick(t, t_step)
            );
        }
        let _ = writeln!(
            s,
            r#"<text transform="translate({:.1},{:.1}) rotate(-90)" font-size="12" text-anchor="middle">{}</text>"#,
            22.0,
            y0 + pih / 2.0,
            escape(&panel.ylabel)
        );
        if pi + 1 == panels.len() {
            let _ = writeln!(
                s,
                r#"<text x="{:.1}" y="{:.1}" font-size="12" text-anchor="middle">{}</text>"#,
                left + pw / 2.0,
                y0 + pih + 34.0,
                escape(xlabel)
            );
        }
        for (si, series) in panel.series.iter().enumerate() {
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
                    ys(v.clamp(lo, hi))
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
            let ly = y0 + 12.0 + 16.0 * si as f64;
            let lx = left + pw + 12.0;
            let _ = writeln!(
                s,
                r#"<line x1="{lx:.1}" y1="{ly:.1}" x2="{:.1}" y2="{ly:.1}" stroke="{}" stroke-width="2"{dash}/><text x="{:.1}" y="{:.1}" font-size="11">{}</text>"#,
                lx + 22.0,
                series.color,
                lx + 28.0,
                ly + 4.0,
                escape(&series.label)
            );
        }
        s.push_str("</g>\n");
    }
    s.push_str("</svg>\n");
    s
}

fn caption(scene: &Scene, what: &str) -> String {
    match scene.source {
        crate::analysis::Source::Run => format!("{what} — {}", scene.scenario.name),
        crate::analysis::Source::PlanReplay => format!(
            "{what} — {} (reference replay, not a simulation)",
            scene.scenario.name
        ),
    }
}

fn hline(label: &str, c: &str, v: f64, t0: f64, t1: f64) -> Series {
    Series {
        label: label.into(),
        color: c.into(),
        dashed: true,
        points: vec![(t0, v), (t1, v)],
    }
}

/// Minimum distance to the static and to the dynamic obstacles vs time, with the
/// `d_safe` and `d_safe_dyn` lines (Fig. 7e).
pub fn margins_svg(scene: &Scene) -> String {
    let (t0, t1) = scene.time_span();
    let p = &scene.scenario.planner;
    let stat = Series {
        label: "static".into(),
        color: color(0),
        dashed: false,
        points: scene
            .frames
            .iter()
            .map(|f| (f.t, f.static_margin))
            .collect(),
    };
    let mut series = vec![stat, hline("d_safe", "#0072b2", p.d_safe_m, t0, t1)];
    if scene.frames.iter().any(|f| f.dynamic_margin.is_some()) {
        series.push(Series {
            label: "dynamic".into(),
            color: color(1),
            dashed: false,
            points: scene
                .frames
                .iter()
                .map(|f| (f.t, f.dynamic_margin.unwrap_or(f64::NAN)))
                .collect(),
        });
        series.push(hline("d_safe_dyn", "#d55e00", p.d_safe_dyn_m, t0, t1));
    }
    let panel = Panel {
        title: "minimum distance of bases, object and arms to the obstacles".into(),
        ylabel: "distance (m)".into(),
        series,
    };
    panels_svg(&caption(scene, "Safety margins"), &[panel], "time (s)")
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
            label: format!("robot {}", i + 1),
            color: color(i),
            dashed: false,
            points: scene.frames.iter().map(|f| (f.t, value(&f.x, i))).collect(),
        })
        .collect();
    Panel {
        title: title.into(),
        ylabel: ylabel.into(),
        series,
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
/// for (dashed, `p_ref + R(psi_ref) r_i`), and the EE tracking error.
pub fn ee_tracking_svg(scene: &Scene) -> String {
    let n = scene.model.n_robots();
    let grasps = &scene.model.config().object.grasps;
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
                label: format!("EE {}", i + 1),
                color: color(i),
                dashed: false,
                points: scene.frames.iter().map(|f| (f.t, f.ee[i][axis])).collect(),
            });
            if scene.reference_at(0.0).is_some() {
                series.push(Series {
                    label: format!("EE {} ref", i + 1),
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
            title: format!("EE {name}: actual (solid), from the reference (dashed)"),
            ylabel: format!("{name} (m)"),
            series,
        });
    }
    if scene.reference_at(0.0).is_some() {
        let series = (0..n)
            .map(|i| Series {
                label: format!("EE {}", i + 1),
                color: color(i),
                dashed: false,
                points: scene
                    .frames
                    .iter()
                    .map(|f| {
                        (
                            f.t,
                            desired(f.t, i).map_or(f64::NAN, |d| {
                                1e3 * (f.ee[i][0] - d[0]).hypot(f.ee[i][1] - d[1])
                            }),
                        )
                    })
                    .collect(),
            })
            .collect();
        panels.push(Panel {
            title: "EE tracking error |p_ee - p_ee,ref|".into(),
            ylabel: "error (mm)".into(),
            series,
        });
    }
    panels_svg(
        &caption(scene, "End-effector tracking"),
        &panels,
        "time (s)",
    )
}

/// The grasp error (Fig. 12): per adjacent robot pair, the EE distance minus the designed
/// grasp-point distance, and the max-norm of the grasp residual.
pub fn grasp_error_svg(scene: &Scene) -> String {
    let n = scene.model.n_robots();
    let pairs = scene.frames.first().map_or(0, |f| f.grasp_pair_error.len());
    let series = (0..pairs)
        .map(|k| Series {
            label: format!("EE {}-{}", k + 1, (k + 1) % n + 1),
            color: color(k),
            dashed: false,
            points: scene
                .frames
                .iter()
                .map(|f| {
                    (
                        f.t,
                        1e3 * f.grasp_pair_error.get(k).copied().unwrap_or(f64::NAN),
                    )
                })
                .collect(),
        })
        .collect();
    let residual = Series {
        label: "max |g(X)|".into(),
        color: color(6),
        dashed: false,
        points: scene
            .frames
            .iter()
            .map(|f| (f.t, 1e3 * f.grasp_residual))
            .collect(),
    };
    let panels = [
        Panel {
            title: "EE distance error |p_ee,i - p_ee,j| - |r_i - r_j|".into(),
            ylabel: "error (mm)".into(),
            series,
        },
        Panel {
            title: "grasp constraint residual (max-norm)".into(),
            ylabel: "residual (mm | mrad)".into(),
            series: vec![residual],
        },
    ];
    panels_svg(&caption(scene, "Grasp error"), &panels, "time (s)")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Over ranges from 1e-11 to 1e4 wide (grasp errors in mm, margins in m, times in s),
    /// neighbouring tick labels differ and only a zero tick reads `0`.
    #[test]
    fn tick_labels_tell_neighbouring_ticks_apart() {
        let ranges = [
            (1.0e-11, 9.0e-11),
            (-2.0e-11, 3.0e-11),
            (0.05, 0.053),
            (0.0, 1.0),
            (0.0, 65.0),
            (0.0, 250.0),
            (-0.6, 0.6),
            (0.192, 0.220),
            (1.0e5, 4.0e6),
            (3.0e-4, 4.0e-4),
        ];
        for (lo, hi) in ranges {
            for n in [5, 8] {
                let ticks = nice_ticks(lo, hi, n);
                assert!(ticks.len() >= 2, "{lo}..{hi}: {ticks:?}");
                let step = tick_step(&ticks);
                let labels: Vec<String> = ticks.iter().map(|&v| fmt_tick(v, step)).collect();
                for w in labels.windows(2) {
                    assert_ne!(w[0], w[1], "{lo}..{hi} ({n} ticks): {labels:?}");
                }
                for (v, l) in ticks.iter().zip(&labels) {
                    assert_eq!(l == "0", *v == 0.0, "{lo}..{hi}: tick {v} labelled {l}");
                    let back: f64 = l
                        .parse()
                        .unwrap_or_else(|_| panic!("label {l} is not a number"));
                    assert!(
                        (back - v).abs() <= 0.5 * step,
                        "{lo}..{hi}: tick {v} labelled {l}"
                    );
                }
            }
        }
    }
}
