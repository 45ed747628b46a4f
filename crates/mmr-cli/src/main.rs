//! `mmr`: run the planner's stages on a scenario file and write their outputs.

mod render;

use clap::{Parser, Subcommand};
use mmr_core::global_plan::PlanError;
use mmr_core::io;
use mmr_core::nmpc::export;
use mmr_core::pipeline;
use mmr_core::regions::{self, RegionError};
use mmr_core::scenario::{PlannerAlgorithm, Scenario, ScenarioError};
use mmr_core::simulation;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// `println!` that keeps going when stdout is closed (`mmr run | head`): the run still
/// writes its files, and nothing panics on the broken pipe.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        // a closed stdout only loses the summary lines; the files are the result
        let _ = writeln!(std::io::stdout(), $($arg)*);
    }};
}

mod campaign;
mod sweep;

#[derive(Parser)]
#[command(
    name = "mmr",
    version,
    about = "Kinodynamic motion planning for teams of mobile manipulators carrying one object"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Decompose the free space into convex regions (targeted seeds + IRIS); writes
    /// DIR/regions.json and DIR/regions.svg.
    Regions {
        /// Scenario YAML file.
        scenario: PathBuf,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// Regions, then the global plan (formations at polygon intersections, shortest path,
    /// Bezier reference); writes DIR/plan.json and DIR/plan.svg.
    Plan {
        /// Scenario YAML file.
        scenario: PathBuf,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Plan in the regions of this regions.json (written by `mmr regions` for the same
        /// scenario) instead of decomposing again.
        #[arg(long)]
        regions: Option<PathBuf>,
    },
    /// Regions, plan, then the receding-horizon NMPC simulation; prints a Table-3-like
    /// summary and writes DIR/run.json and DIR/robot_I.csv (I = 0, 1, ...). Exit code 0:
    /// reached the goal; 3: collision; 4: stopped (too many failed horizons); 5: timeout;
    /// 2: bad input; 1: other errors.
    Run {
        /// Scenario YAML file.
        #[arg(default_value = "scenarios/case1.yaml")]
        scenario: PathBuf,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Also write DIR/horizons.json: every horizon problem as solved (data, warm
        /// start, mmr's solution), for `benches/casadi_compare.py`.
        #[arg(long)]
        export_horizons: bool,
        /// Skip the figures (snapshots, plots, run.gif, viewer.html): run.json and the CSVs
        /// only, for batch runs such as `benches/scaling.py` (`mmr render DIR/run.json`
        /// draws them later).
        #[arg(long)]
        no_render: bool,
        /// Also write the run as an MCAP file for Foxglove here: the world, regions, plan
        /// and reference, then every step's formation, moving obstacles and their
        /// prediction, poses, margins and every horizon solve (topics in
        /// docs/reference.md).
        #[arg(long, value_name = "FILE")]
        mcap: Option<PathBuf>,
        /// Reuse the regions of this regions.json (`mmr regions`, same scenario): plan and
        /// simulate only.
        #[arg(long, conflicts_with = "plan")]
        regions: Option<PathBuf>,
        /// Reuse the regions and global plan of this plan.json (`mmr plan`, same
        /// scenario): simulate only.
        #[arg(long)]
        plan: Option<PathBuf>,
        /// The planner, in place of the scenario's `planner.algorithm`: `mmr`, or the
        /// baseline `alonso_mora` or `zhang`.
        #[arg(long, value_enum)]
        planner: Option<PlannerArg>,
    },
    /// One random world (mmr_core::worlds) as a scenario file, with its seed and path
    /// certificate in a comment line; `mmr run FILE` reproduces any campaign run.
    World {
        /// The world's seed.
        seed: u64,
        /// Write the YAML here (default: print it).
        #[arg(long)]
        out: Option<PathBuf>,
        /// World class YAML (the fields of WorldClass; default: the default class).
        #[arg(long)]
        class: Option<PathBuf>,
    },
    /// A generated warehouse hall (mmr_core::worlds::warehouse) as a scenario file: 4 m x 1 m
    /// shelves in rows, 2.4 m aisles and cross aisles, a free strip along the walls, start
    /// and goal in opposite corners, the default team.
    Warehouse {
        /// Side of the square hall (m).
        side: f64,
        /// Randomize the shelf pattern with this seed (shelves missing, shorter, shifted).
        #[arg(long)]
        shuffle: Option<u64>,
        /// Write the YAML here (default: print it).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The offline stage of one scenario for every `random_seed` of a range (the paper's
    /// Table 6: path length over ten runs); prints each path length and min / mean / max /
    /// SD, writes DIR/sweep.json with every path.
    Sweep {
        /// Scenario YAML file.
        scenario: PathBuf,
        /// Seed range A..B (B excluded).
        #[arg(long)]
        seeds: String,
        /// The planner, in place of the scenario's `planner.algorithm`.
        #[arg(long, value_enum)]
        planner: Option<PlannerArg>,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out/sweep")]
        out: PathBuf,
    },
    /// Run the whole pipeline on the random worlds of a seed range, re-check every run on
    /// the real shapes independently, classify it; writes DIR/campaign.json and
    /// DIR/campaign.md and prints the table. Exit code 0 whatever the runs do.
    Campaign {
        /// Seed range A..B (B excluded).
        #[arg(long)]
        seeds: String,
        /// NMPC mode of the runs.
        #[arg(long, value_enum, default_value = "converged")]
        mode: campaign::CampaignMode,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out/campaign")]
        out: PathBuf,
        /// Also write every run's scenario.yaml and run.json into DIR/SEED/MODE/.
        #[arg(long)]
        keep_runs: bool,
        /// World class YAML (the fields of WorldClass; default: the default class).
        #[arg(long)]
        class: Option<PathBuf>,
        /// Runs at once (default: the available cores). 1 measures the offline time of a
        /// run as `mmr plan` does (the formation optimizations use the cores themselves).
        #[arg(long)]
        workers: Option<usize>,
        /// Measurement noise on every generated world's robot positions and prismatic
        /// joints (m, standard deviation; the scenario field `sensing.noise_m`).
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        noise_m: f64,
        /// Measurement noise on the robots' headings and revolute joints (rad, standard
        /// deviation; `sensing.noise_rad`).
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        noise_rad: f64,
        /// Command delay of every generated world (s; `sensing.delay_s`). The noise seed of
        /// a world is its world seed.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        delay_s: f64,
    },
    /// Load every scenario file as `mmr run` would (parse, map, ranges, geometry) and print
    /// `ok FILE` or the loader's error naming the field. Exit code 0: all valid; 2: any
    /// invalid.
    Validate {
        /// Scenario YAML files.
        #[arg(required = true)]
        scenarios: Vec<PathBuf>,
    },
    /// Print the JSON Schema of scenario files (derived from the scenario types; the same
    /// as scenarios/scenario.schema.json).
    Schema,
    /// Figures of a run.json (snapshots, margins, base pose, joints, EE tracking, grasp
    /// error as SVG + PNG, run.gif, viewer.html) or of a plan.json (plan_snapshot.svg/png
    /// and viewer.html replaying the reference).
    Render {
        /// A run.json (from `mmr run`) or plan.json (from `mmr plan`).
        input: PathBuf,
        /// Output directory (created if missing).
        #[arg(long, default_value = "out")]
        out: PathBuf,
        /// Snapshot times in seconds, comma separated (default: four evenly spaced).
        #[arg(long, value_delimiter = ',')]
        times: Vec<f64>,
        /// Skip the animated GIF (the slowest output).
        #[arg(long)]
        no_gif: bool,
        /// For a plan.json: also write every run figure of the reference replay (a
        /// kinematic preview, not a simulation).
        #[arg(long)]
        replay: bool,
        /// GIF size: pixels of the longer world side.
        #[arg(long, default_value_t = 360.0)]
        gif_size: f64,
        /// GIF: most frames (the steps are subsampled evenly).
        #[arg(long, default_value_t = 90)]
        gif_frames: usize,
    },
}

/// A failure with its exit code: 2 for bad input, 1 for everything else.
struct Failure {
    code: u8,
    message: String,
}

impl From<ScenarioError> for Failure {
    fn from(e: ScenarioError) -> Self {
        Failure {
            code: 2,
            message: e.to_string(),
        }
    }
}

impl From<RegionError> for Failure {
    fn from(e: RegionError) -> Self {
        match e {
            RegionError::Scenario(s) => s.into(),
            other => Failure {
                code: 1,
                message: other.to_string(),
            },
        }
    }
}

impl From<PlanError> for Failure {
    fn from(e: PlanError) -> Self {
        match e {
            PlanError::Scenario(s) => s.into(),
            other => Failure {
                code: 1,
                message: other.to_string(),
            },
        }
    }
}

impl From<pipeline::PipelineError> for Failure {
    fn from(e: pipeline::PipelineError) -> Self {
        match e {
            pipeline::PipelineError::Regions(e) => e.into(),
            pipeline::PipelineError::Plan(e) => e.into(),
            pipeline::PipelineError::Simulation(e) => e.into(),
        }
    }
}

impl From<io::FileError> for Failure {
    fn from(e: io::FileError) -> Self {
        Failure {
            code: 2,
            message: e.to_string(),
        }
    }
}

impl From<render::RenderError> for Failure {
    fn from(e: render::RenderError) -> Self {
        Failure {
            code: e.exit_code(),
            message: e.to_string(),
        }
    }
}

fn run_render(
    input: &Path,
    out: &Path,
    times: &[f64],
    no_gif: bool,
    replay: bool,
    gif_size: f64,
    gif_frames: usize,
) -> Result<(), Failure> {
    if !(gif_size.is_finite() && (32.0..=4000.0).contains(&gif_size)) || gif_frames < 2 {
        return Err(Failure { code: 2, message: format!("--gif-size must be within 32..4000 px (got {gif_size}) and --gif-frames at least 2 (got {gif_frames})") });
    }
    if let Some(t) = times.iter().find(|t| !t.is_finite()) {
        return Err(Failure {
            code: 2,
            message: format!("--times: {t} is not a finite time"),
        });
    }
    let gif_options = render::animation::GifOptions {
        size_px: gif_size,
        max_frames: gif_frames,
        ..Default::default()
    };
    let opts = render::RenderOptions {
        times: times.to_vec(),
        gif: !no_gif,
        replay,
        gif_options,
    };
    let done = render::render_file(input, out, &opts)?;
    say!("input         {}", input.display());
    for f in &done.files {
        say!("wrote         {}", f.display());
    }
    Ok(())
}

fn io_failure(path: &Path, e: impl std::fmt::Display) -> Failure {
    Failure {
        code: 1,
        message: format!("cannot write {}: {e}", path.display()),
    }
}

fn write_json(path: &Path, value: &impl Serialize) -> Result<(), Failure> {
    let text = serde_json::to_string_pretty(value).map_err(|e| io_failure(path, e))?;
    std::fs::write(path, text).map_err(|e| io_failure(path, e))
}

fn write_text(path: &Path, text: &str) -> Result<(), Failure> {
    std::fs::write(path, text).map_err(|e| io_failure(path, e))
}

/// The convex obstacles line of a summary, for scenarios with non-convex obstacles or a
/// map (other scenarios print what they always printed).
fn say_obstacles(free: &regions::FreeRegions, width: usize) {
    let listed = free
        .static_obstacles
        .iter()
        .filter(|o| matches!(o.source, mmr_core::scenario::ObstacleSource::Listed { .. }))
        .count();
    let groups = free
        .static_obstacles
        .iter()
        .map(|o| o.group + 1)
        .max()
        .unwrap_or(0);
    if free.static_obstacles.len() == groups && free.hull_added_area_m2 == 0.0 {
        return;
    }
    say!(
        "{:width$}{} convex ({} from listed obstacles, {} from the map) for {} obstacles",
        "obstacles",
        free.static_obstacles.len(),
        listed,
        free.static_obstacles.len() - listed,
        groups
    );
    if free.hull_added_area_m2 > 0.0 {
        say!(
            "{:width$}give up {:.3} m^2 of free area",
            "hulls",
            free.hull_added_area_m2
        );
    }
}

fn run_regions(scenario_path: &Path, out: &Path) -> Result<(), Failure> {
    let scenario = Scenario::from_file(scenario_path)?;
    let free = regions::decompose(&scenario)?;
    std::fs::create_dir_all(out).map_err(|e| io_failure(out, e))?;
    write_json(
        &out.join("regions.json"),
        &io::RegionsFile::new(&scenario, &free),
    )?;
    write_text(
        &out.join("regions.svg"),
        &render::regions_svg(&scenario, &free),
    )?;
    let targeted = free
        .regions
        .iter()
        .filter(|r| r.kind == regions::SeedKind::Targeted)
        .count();
    let skipped = free
        .targeted_seeds
        .iter()
        .filter(|s| s.skipped.is_some())
        .count();
    say!("scenario      {}", scenario_path.display());
    say_obstacles(&free, 14);
    say!(
        "regions       {} ({} targeted, {} random)",
        free.regions.len(),
        targeted,
        free.regions.len() - targeted
    );
    say!(
        "seeds         {} targeted ({} skipped), {} random drawn",
        free.targeted_seeds.len(),
        skipped,
        free.random_seeds_drawn
    );
    say!(
        "coverage      {:.1} % of the free area (target {:.1} %)",
        100.0 * free.coverage,
        100.0 * scenario.regions.coverage_target
    );
    say!("time          {:.2} ms", 1e3 * free.elapsed_s);
    say!(
        "wrote         {}, {}",
        out.join("regions.json").display(),
        out.join("regions.svg").display()
    );
    Ok(())
}

/// What `mmr run` reuses of earlier stages.
enum Reuse<'a> {
    /// Nothing: decompose, plan, run.
    Nothing,
    /// The regions of a regions.json.
    Regions(&'a Path),
    /// The regions and plan of a plan.json.
    Plan(&'a Path),
}

/// The offline stage of `scenario`, reusing what `reuse` names.
fn offline(scenario: &Scenario, reuse: Reuse<'_>) -> Result<pipeline::Offline, Failure> {
    Ok(match reuse {
        Reuse::Nothing => pipeline::offline(scenario)?,
        Reuse::Regions(path) => {
            pipeline::plan_in(scenario, io::RegionsFile::read(path, scenario)?)?
        }
        Reuse::Plan(path) => {
            let (free, plan) = io::PlanFile::read(path, scenario)?;
            pipeline::with_plan(scenario, free, plan)
        }
    })
}

fn run_plan(scenario_path: &Path, out: &Path, regions: Option<&Path>) -> Result<(), Failure> {
    let started = std::time::Instant::now();
    let scenario = Scenario::from_file(scenario_path)?;
    let reuse = regions.map_or(Reuse::Nothing, Reuse::Regions);
    let offline = offline(&scenario, reuse)?;
    let total_s = started.elapsed().as_secs_f64();
    std::fs::create_dir_all(out).map_err(|e| io_failure(out, e))?;
    let file = io::PlanFile::new(&scenario, &offline, total_s);
    let timings = file.timings;
    let pipeline::Offline {
        regions: free,
        plan,
        reference,
        ..
    } = offline;
    write_json(&out.join("plan.json"), &file)?;
    write_text(
        &out.join("plan.svg"),
        &render::plan_svg(&scenario, &free, &plan, &reference),
    )?;
    say!("scenario      {}", scenario_path.display());
    say_obstacles(&free, 14);
    say!(
        "regions       {} (coverage {:.1} %)",
        free.regions.len(),
        100.0 * free.coverage
    );
    say!(
        "intersections {} ({} evaluated: {} nodes, {} dropped; {} SQP solves, {} edge checks)",
        plan.intersections,
        plan.evaluated_intersections,
        plan.nodes.len() - 2,
        plan.dropped.len(),
        plan.sqp_solves,
        plan.edges_checked
    );
    say!(
        "path          {} nodes, {:.2} m (smoothed {:.2} m, {:.1} s at {:.2} m/s)",
        plan.path.len(),
        plan.path_length_m,
        reference.length_m,
        reference.duration_s,
        scenario.planner.operating_speed_mps
    );
    say!(
        "time          regions {:.1} ms, formations {:.1} ms, graph {:.1} ms, reference {:.1} ms, total {:.1} ms",
        1e3 * timings.regions_s, 1e3 * timings.formations_s, 1e3 * timings.graph_s, 1e3 * timings.reference_s, 1e3 * total_s
    );
    say!(
        "wrote         {}, {}",
        out.join("plan.json").display(),
        out.join("plan.svg").display()
    );
    Ok(())
}

impl From<mmr_core::simulation::SimulationError> for Failure {
    fn from(e: mmr_core::simulation::SimulationError) -> Self {
        use mmr_core::nmpc::NmpcError;
        use mmr_core::simulation::SimulationError;
        match e {
            // bad input: a dynamic obstacle on the start formation, objects of another scenario
            SimulationError::Scenario(s) | SimulationError::Nmpc(NmpcError::Scenario(s)) => {
                s.into()
            }
            other => Failure {
                code: 1,
                message: other.to_string(),
            },
        }
    }
}

/// The values of `mmr run --planner` (`planner.algorithm`).
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum PlannerArg {
    /// mmr's NMPC.
    #[value(name = "mmr")]
    Mmr,
    /// Alonso-Mora et al. 2017.
    #[value(name = "alonso_mora")]
    AlonsoMora,
    /// Zhang et al. 2025.
    #[value(name = "zhang")]
    Zhang,
}

impl From<PlannerArg> for PlannerAlgorithm {
    fn from(p: PlannerArg) -> Self {
        match p {
            PlannerArg::Mmr => PlannerAlgorithm::Mmr,
            PlannerArg::AlonsoMora => PlannerAlgorithm::AlonsoMora,
            PlannerArg::Zhang => PlannerAlgorithm::Zhang,
        }
    }
}

fn robot_csv(result: &simulation::SimulationResult, i: usize) -> String {
    let mut s = String::from("t,x,y,phi,q1,q2,q3,vx,vy,omega,q1dot,q2dot,q3dot\n");
    for st in &result.steps {
        let (q, u) = (
            st.robots.get(i).copied().unwrap_or_default(),
            st.controls.get(i).copied().unwrap_or_default(),
        );
        let cells: Vec<String> = std::iter::once(st.t)
            .chain(q)
            .chain(u)
            .map(|v| format!("{v:.6}"))
            .collect();
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

fn run_run(
    scenario_path: &Path,
    out: &Path,
    export_horizons: bool,
    no_render: bool,
    mcap: Option<&Path>,
    reuse: Reuse<'_>,
    algorithm: Option<PlannerAlgorithm>,
) -> Result<u8, Failure> {
    let mut scenario = Scenario::from_file(scenario_path)?;
    if let Some(a) = algorithm {
        scenario.planner.algorithm = a;
    }
    let offline = offline(&scenario, reuse)?;
    let mut exported = Vec::new();
    let mut team = None;
    let result = pipeline::simulate_observed(&scenario, &offline, &mut |planner, solution| {
        if export_horizons {
            team.get_or_insert_with(|| export::TeamExport::of(planner.problem()));
            exported.push(planner.export(solution));
        }
    })?;
    std::fs::create_dir_all(out).map_err(|e| io_failure(out, e))?;
    if let Some(team) = team {
        let file = export::HorizonExportFile {
            format: export::FORMAT.to_string(),
            team,
            horizons: exported,
        };
        write_json(&out.join("horizons.json"), &file)?;
    }
    let pipeline::Offline {
        regions: free,
        plan,
        reference,
        ..
    } = offline;
    let file = io::RunFile::new(&scenario, &free, &plan, &reference, &result);
    write_json(&out.join("run.json"), &file)?;
    let n = result.steps.first().map(|s| s.robots.len()).unwrap_or(0);
    for i in 0..n {
        write_text(&out.join(format!("robot_{i}.csv")), &robot_csv(&result, i))?;
    }
    let s = &result.summary;
    say!("scenario        {}", scenario_path.display());
    say!("planner         {}", scenario.planner.algorithm.as_str());
    say_obstacles(&free, 16);
    say!(
        "path            {} nodes, reference {:.2} m, {:.1} s",
        plan.path.len(),
        reference.length_m,
        reference.duration_s
    );
    say!(
        "horizons        {} ({} converged, {} feasible, {} failed; {} with switches held, {} straddled, {} at steps only)",
        s.horizons,
        s.status_counts[0],
        s.status_counts[1],
        s.status_counts[2],
        s.switches_held,
        s.switches_straddled,
        s.switches_at_steps_only
    );
    say!(
        "solve time      min {:.1} ms, mean {:.1} ms, median {:.1} ms, max {:.1} ms, SD {:.1} ms",
        1e3 * s.solve_min_s,
        1e3 * s.solve_mean_s,
        1e3 * s.solve_median_s,
        1e3 * s.solve_max_s,
        1e3 * s.solve_sd_s
    );
    say!(
        "iterations      Newton mean {:.1}, max {}; SQP mean {:.1}, max {}",
        s.newton_iterations_mean,
        s.newton_iterations_max,
        s.sqp_iterations_mean,
        s.sqp_iterations_max
    );
    say!(
        "factorisations  median {:.1} per horizon, {:.3} ms each (median per horizon)",
        s.factorisations_median,
        1e3 * s.solve_per_factorisation_median_s
    );
    match s.time_to_goal_s {
        Some(t) => say!("time to goal    {t:.2} s"),
        None => say!(
            "time to goal    - (ended at {:.2} s, {:.3} m from the goal)",
            s.final_time_s,
            s.final_goal_distance_m
        ),
    }
    say!(
        "static margin   {:.4} m (min, real shapes; d_safe {:.3} m)",
        s.min_static_margin_m,
        scenario.planner.d_safe_m
    );
    say!(
        "dynamic margin  {:.4} m (min, real shapes; d_safe,dyn {:.3} m)",
        s.min_dynamic_margin_m,
        scenario.planner.d_safe_dyn_m
    );
    say!("grasp error     {:.2e} (max)", s.max_grasp_residual);
    if !result.replans.is_empty() {
        let list: Vec<String> = result
            .replans
            .iter()
            .map(|r| {
                let reason = serde_json::to_value(r.reason)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
                    .unwrap_or_default();
                format!(
                    "t = {:.2} s {reason}{}",
                    r.t,
                    if r.error.is_some() {
                        " (no new plan)"
                    } else {
                        ""
                    }
                )
            })
            .collect();
        say!(
            "replans         {}: {}",
            result.replans.len(),
            list.join(", ")
        );
    }
    let outcome = serde_json::to_value(result.outcome)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default();
    say!("outcome         {outcome}");
    say!(
        "wrote           {}, robot_<i>.csv",
        out.join("run.json").display()
    );
    if let Some(file) = mcap {
        mmr_render::mcap_log::write_file(&out.join("run.json"), file)?;
        say!("wrote           {} (MCAP)", file.display());
    }
    if !no_render {
        let rendered = render::render_file(&out.join("run.json"), out, &Default::default())?;
        say!(
            "rendered        {} files (snapshots, plots, run.gif, viewer.html) in {}",
            rendered.files.len(),
            out.display()
        );
    }
    Ok(match result.outcome {
        simulation::Outcome::ReachedGoal => 0,
        simulation::Outcome::Collision => 3,
        simulation::Outcome::Stopped => 4,
        simulation::Outcome::Timeout => 5,
    })
}

/// `mmr validate`: every file is loaded, each error printed; exit 2 if any is invalid.
fn run_validate(paths: &[PathBuf]) -> u8 {
    let mut code = 0;
    for path in paths {
        match Scenario::from_file(path) {
            Ok(_) => say!("ok            {}", path.display()),
            Err(e) => {
                eprintln!("error: {e}");
                code = 2;
            }
        }
    }
    code
}

fn run_schema() -> Result<(), Failure> {
    let text = serde_json::to_string_pretty(&Scenario::json_schema()).map_err(|e| Failure {
        code: 1,
        message: format!("cannot print the schema: {e}"),
    })?;
    say!("{text}");
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Regions { scenario, out } => run_regions(scenario, out).map(|()| 0),
        Command::Plan {
            scenario,
            out,
            regions,
        } => run_plan(scenario, out, regions.as_deref()).map(|()| 0),
        Command::Run {
            scenario,
            out,
            export_horizons,
            no_render,
            mcap,
            regions,
            plan,
            planner,
        } => {
            let reuse = match (regions, plan) {
                (_, Some(p)) => Reuse::Plan(p),
                (Some(r), None) => Reuse::Regions(r),
                (None, None) => Reuse::Nothing,
            };
            run_run(
                scenario,
                out,
                *export_horizons,
                *no_render,
                mcap.as_deref(),
                reuse,
                planner.map(PlannerAlgorithm::from),
            )
        }
        Command::World { seed, out, class } => {
            campaign::run_world(*seed, out.as_deref(), class.as_deref()).map(|()| 0)
        }
        Command::Warehouse { side, shuffle, out } => {
            campaign::run_warehouse(*side, *shuffle, out.as_deref()).map(|()| 0)
        }
        Command::Sweep {
            scenario,
            seeds,
            planner,
            out,
        } => {
            sweep::run_sweep(scenario, seeds, planner.map(PlannerAlgorithm::from), out).map(|()| 0)
        }
        Command::Campaign {
            seeds,
            mode,
            out,
            keep_runs,
            class,
            workers,
            noise_m,
            noise_rad,
            delay_s,
        } => campaign::run_campaign(
            seeds,
            *mode,
            out,
            *keep_runs,
            class.as_deref(),
            *workers,
            campaign::Sensing {
                noise_m: *noise_m,
                noise_rad: *noise_rad,
                delay_s: *delay_s,
            },
        )
        .map(|()| 0),
        Command::Validate { scenarios } => Ok(run_validate(scenarios)),
        Command::Schema => run_schema().map(|()| 0),
        Command::Render {
            input,
            out,
            times,
            no_gif,
            replay,
            gif_size,
            gif_frames,
        } => run_render(input, out, times, *no_gif, *replay, *gif_size, *gif_frames).map(|()| 0),
    };
    match result {
        Ok(code) => ExitCode::from(code),
        Err(f) => {
            eprintln!("error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
