//! Rendering of mmr plans and runs, kept out of the planning library: snapshots like the
//! paper's Figs. 6–9, the safety-margin plot (Fig. 7e), base pose / joint / EE tracking
//! plots, the grasp error (Fig. 12), an animated GIF and a self-contained HTML viewer.
//!
//! Entry points: [`render_file`] (what `mmr render` calls), [`render_run`] (for the end
//! of `mmr run`), [`render_plan`]. Input readers: [`data`]; geometry and margins:
//! [`analysis`].

pub mod analysis;
pub mod animation;
pub mod canvas;
pub mod data;
pub mod error;
pub mod html;
pub mod mcap_log;
pub mod plots;
pub mod raster;
pub mod svg;
pub mod text;
pub mod ticks;

pub use analysis::{Frame, Scene, Source};
pub use canvas::Canvas;
pub use data::{Input, PlanFile, RunFile};
pub use error::{RenderError, Result};
/// The rasteriser, re-exported so users (and tests) can decode or draw PNGs with the same version.
pub use resvg;
pub use svg::{draw_formation, plan_svg, regions_svg};

use std::path::{Path, PathBuf};

/// What to render.
#[derive(Debug, Clone)]
pub struct RenderOptions {
    /// Snapshot times (s); empty: four evenly spaced times from start to end.
    pub times: Vec<f64>,
    /// Write the GIF.
    pub gif: bool,
    /// GIF size and speed.
    pub gif_options: animation::GifOptions,
    /// For a plan.json: also write every run output (snapshots, plots, GIF) of the
    /// kinematic replay of the reference (a preview, not a simulation).
    pub replay: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        Self {
            times: Vec::new(),
            gif: true,
            gif_options: animation::GifOptions::default(),
            replay: false,
        }
    }
}

/// The files written, in order.
#[derive(Debug, Clone, Default)]
pub struct Rendered {
    /// Every file written.
    pub files: Vec<PathBuf>,
}

fn write(out: &Path, name: &str, bytes: &[u8], done: &mut Rendered) -> Result<()> {
    let path = out.join(name);
    std::fs::write(&path, bytes).map_err(|e| RenderError::write(&path, e))?;
    done.files.push(path);
    Ok(())
}

fn svg_and_png(out: &Path, stem: &str, svg: &str, done: &mut Rendered) -> Result<()> {
    write(out, &format!("{stem}.svg"), svg.as_bytes(), done)?;
    let png = raster::png(svg, 1.0, &format!("{stem}.svg"))?;
    write(out, &format!("{stem}.png"), &png, done)
}

/// The snapshot times: the requested ones, or four evenly spaced over the run.
pub fn snapshot_times(scene: &Scene, requested: &[f64]) -> Vec<f64> {
    if !requested.is_empty() {
        return requested.to_vec();
    }
    let (t0, t1) = scene.time_span();
    (0..4).map(|j| t0 + (t1 - t0) * j as f64 / 3.0).collect()
}

/// Errors unless every requested snapshot time lies in the scene's time span (a time
/// outside it is not clamped to the nearest frame, it is refused: exit 2).
pub fn check_times(scene: &Scene, requested: &[f64]) -> Result<()> {
    let (t0, t1) = scene.time_span();
    match requested
        .iter()
        .find(|t| !(t.is_finite() && **t >= t0 - 1e-9 && **t <= t1 + 1e-9))
    {
        Some(t) => Err(RenderError::Option {
            option: "--times",
            message: format!(
                "{} s is outside the input's time span [{t0}, {t1}] s",
                mmr_core::scenario::validate::show(*t)
            ),
        }),
        None => Ok(()),
    }
}

/// File stem of the snapshot at time `t`: `snapshot_t012.3s`.
pub fn snapshot_stem(t: f64) -> String {
    format!("snapshot_t{t:05.1}s")
}

/// Writes every figure of a scene into `out`: snapshots, margins, base_pose, joints,
/// ee_tracking, grasp_error (SVG + PNG each), run.gif, viewer.html.
pub fn render_scene(scene: &Scene, out: &Path, opts: &RenderOptions) -> Result<Rendered> {
    check_times(scene, &opts.times)?;
    std::fs::create_dir_all(out).map_err(|e| RenderError::write(out, e))?;
    let mut done = Rendered::default();
    let style = svg::SnapshotStyle::default();
    for t in snapshot_times(scene, &opts.times) {
        let k = scene.frame_at(t);
        svg_and_png(
            out,
            &snapshot_stem(scene.frames[k].t),
            &svg::snapshot_svg(scene, k, &style),
            &mut done,
        )?;
    }
    svg_and_png(out, "margins", &plots::margins_svg(scene), &mut done)?;
    svg_and_png(out, "base_pose", &plots::base_pose_svg(scene), &mut done)?;
    svg_and_png(out, "joints", &plots::joints_svg(scene), &mut done)?;
    svg_and_png(
        out,
        "ee_tracking",
        &plots::ee_tracking_svg(scene),
        &mut done,
    )?;
    svg_and_png(
        out,
        "grasp_error",
        &plots::grasp_error_svg(scene),
        &mut done,
    )?;
    if opts.gif {
        write(
            out,
            "run.gif",
            &animation::gif_bytes(scene, &opts.gif_options)?,
            &mut done,
        )?;
    }
    write(
        out,
        "viewer.html",
        html::viewer_html(scene).as_bytes(),
        &mut done,
    )?;
    Ok(done)
}

/// Renders a parsed run into `out` (see [`render_scene`] for the files). `origin` names
/// the run in error messages (e.g. the path of its run.json).
pub fn render_run(
    run: &RunFile,
    origin: &Path,
    out: &Path,
    opts: &RenderOptions,
) -> Result<Rendered> {
    render_scene(&Scene::from_run(run, origin)?, out, opts)
}

/// Renders a plan into `out`: `plan_snapshot.svg/png` (like Fig. 6) and `viewer.html`
/// animating the reference with interpolated, grasp-consistent formations; with
/// `opts.replay` also every run figure of that replay.
pub fn render_plan(
    plan: &PlanFile,
    origin: &Path,
    out: &Path,
    opts: &RenderOptions,
) -> Result<Rendered> {
    let scene = Scene::from_plan_replay(plan, origin, 1)?;
    // (checked here too: without --replay the times are not used, but never ignored when wrong)
    check_times(&scene, &opts.times)?;
    std::fs::create_dir_all(out).map_err(|e| RenderError::write(out, e))?;
    if opts.replay {
        let mut done = render_scene(&scene, out, opts)?;
        svg_and_png(
            out,
            "plan_snapshot",
            &svg::plan_snapshot_svg(&scene),
            &mut done,
        )?;
        return Ok(done);
    }
    let mut done = Rendered::default();
    svg_and_png(
        out,
        "plan_snapshot",
        &svg::plan_snapshot_svg(&scene),
        &mut done,
    )?;
    write(
        out,
        "viewer.html",
        html::viewer_html(&scene).as_bytes(),
        &mut done,
    )?;
    Ok(done)
}

/// Reads a run.json or plan.json and renders it into `out`: the one-line hook for the
/// end of `mmr run` is `mmr_render::render_file(&out.join("run.json"), &out, &Default::default())`.
pub fn render_file(input: &Path, out: &Path, opts: &RenderOptions) -> Result<Rendered> {
    match Input::from_file(input)? {
        Input::Run(run) => render_run(&run, input, out, opts),
        Input::Plan(plan) => render_plan(&plan, input, out, opts),
    }
}

/// Renders run.json or plan.json data already parsed (e.g. handed over from Python), with the
/// same checks as a file; `origin` names it in messages.
pub fn render_value(
    value: serde_json::Value,
    origin: &Path,
    out: &Path,
    opts: &RenderOptions,
) -> Result<Rendered> {
    match Input::from_value(value, origin)? {
        Input::Run(run) => render_run(&run, origin, out, opts),
        Input::Plan(plan) => render_plan(&plan, origin, out, opts),
    }
}
