//! `mmr`: run the planner's stages on a scenario file and write their outputs.

mod render;

use clap::{Parser, Subcommand};
use mmr_core::regions::{self, RegionError};
use mmr_core::scenario::{Scenario, ScenarioError};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(name = "mmr", version, about = "Kinodynamic motion planning for teams of mobile manipulators carrying one object")]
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
}

/// A failure with its exit code: 2 for bad input, 1 for everything else.
struct Failure {
    code: u8,
    message: String,
}

impl From<ScenarioError> for Failure {
    fn from(e: ScenarioError) -> Self {
        Failure { code: 2, message: e.to_string() }
    }
}

impl From<RegionError> for Failure {
    fn from(e: RegionError) -> Self {
        match e {
            RegionError::Scenario(s) => s.into(),
            other => Failure { code: 1, message: other.to_string() },
        }
    }
}

fn io_failure(path: &Path, e: impl std::fmt::Display) -> Failure {
    Failure { code: 1, message: format!("cannot write {}: {e}", path.display()) }
}

fn write_json(path: &Path, value: &impl Serialize) -> Result<(), Failure> {
    let text = serde_json::to_string_pretty(value).map_err(|e| io_failure(path, e))?;
    std::fs::write(path, text).map_err(|e| io_failure(path, e))
}

fn write_text(path: &Path, text: &str) -> Result<(), Failure> {
    std::fs::write(path, text).map_err(|e| io_failure(path, e))
}

#[derive(Serialize)]
struct RegionsFile<'a> {
    scenario: &'a Scenario,
    #[serde(flatten)]
    regions: &'a regions::FreeRegions,
}

fn run_regions(scenario_path: &Path, out: &Path) -> Result<(), Failure> {
    let scenario = Scenario::from_file(scenario_path)?;
    let free = regions::decompose(&scenario)?;
    std::fs::create_dir_all(out).map_err(|e| io_failure(out, e))?;
    write_json(&out.join("regions.json"), &RegionsFile { scenario: &scenario, regions: &free })?;
    write_text(&out.join("regions.svg"), &render::regions_svg(&scenario, &free))?;
    let targeted = free.regions.iter().filter(|r| r.kind == regions::SeedKind::Targeted).count();
    let skipped = free.targeted_seeds.iter().filter(|s| s.skipped.is_some()).count();
    println!("scenario      {}", scenario_path.display());
    println!("regions       {} ({} targeted, {} random)", free.regions.len(), targeted, free.regions.len() - targeted);
    println!("seeds         {} targeted ({} skipped), {} random drawn", free.targeted_seeds.len(), skipped, free.random_seeds_drawn);
    println!("coverage      {:.1} % of the free area (target {:.1} %)", 100.0 * free.coverage, 100.0 * scenario.regions.coverage_target);
    println!("time          {:.2} ms", 1e3 * free.elapsed_s);
    println!("wrote         {}, {}", out.join("regions.json").display(), out.join("regions.svg").display());
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Regions { scenario, out } => run_regions(scenario, out),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}
