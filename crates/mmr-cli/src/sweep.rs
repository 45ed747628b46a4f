//! `mmr sweep`: the offline stage of one scenario over a range of `random_seed` values
//! (the paper's Table 6: path length over ten runs), with the statistics and every
//! path, for either planner.

use crate::campaign::parse_seeds;
use crate::{write_json, Failure};
use mmr_core::pipeline;
use mmr_core::scenario::{PlannerAlgorithm, Scenario};
use serde::Serialize;
use std::path::Path;

/// One seed's offline plan.
#[derive(Serialize)]
struct SweepRun {
    seed: u64,
    /// Length of the object centre's piecewise-linear path (m).
    path_length_m: f64,
    /// Length of the smoothed reference (m).
    reference_length_m: f64,
    /// The path's object poses `[x, y, psi]`.
    path: Vec<[f64; 3]>,
    /// Wall time of the offline stage (s).
    offline_s: f64,
}

/// Min, mean, max and population SD.
#[derive(Serialize)]
struct Stats {
    min: f64,
    mean: f64,
    max: f64,
    sd: f64,
}

fn stats(v: &[f64]) -> Option<Stats> {
    let n = v.len() as f64;
    if v.is_empty() {
        return None;
    }
    let mean = v.iter().sum::<f64>() / n;
    Some(Stats {
        min: v.iter().copied().fold(f64::INFINITY, f64::min),
        mean,
        max: v.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        sd: (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt(),
    })
}

#[derive(Serialize)]
struct SweepFile<'a> {
    format: &'static str,
    scenario: &'a Scenario,
    planner: &'static str,
    seeds: [u64; 2],
    runs: Vec<SweepRun>,
    /// Seeds whose offline stage failed, with the reason.
    failures: Vec<(u64, String)>,
    path_length_m: Option<Stats>,
}

/// Runs the sweep and writes `out/sweep.json`; prints one line per seed and the
/// statistics.
pub fn run_sweep(
    scenario_path: &Path,
    seeds: &str,
    algorithm: Option<PlannerAlgorithm>,
    out: &Path,
) -> Result<(), Failure> {
    let range = parse_seeds(seeds)?;
    let mut scenario = Scenario::from_file(scenario_path)?;
    if let Some(a) = algorithm {
        scenario.planner.algorithm = a;
    }
    let mut runs = Vec::new();
    let mut failures = Vec::new();
    for seed in range.clone() {
        let mut s = scenario.clone();
        s.random_seed = seed;
        let started = std::time::Instant::now();
        match pipeline::offline(&s) {
            Ok(offline) => {
                let plan = &offline.plan;
                let run = SweepRun {
                    seed,
                    path_length_m: plan.path_length_m,
                    reference_length_m: offline.reference.length_m,
                    path: plan
                        .path
                        .iter()
                        .filter_map(|&k| plan.nodes.get(k).map(|n| n.object))
                        .collect(),
                    offline_s: started.elapsed().as_secs_f64(),
                };
                say!(
                    "seed {seed:>6}  path {:.3} m  reference {:.3} m",
                    run.path_length_m,
                    run.reference_length_m
                );
                runs.push(run);
            }
            Err(e) => {
                say!("seed {seed:>6}  failed: {e}");
                failures.push((seed, e.to_string()));
            }
        }
    }
    let lengths: Vec<f64> = runs.iter().map(|r| r.path_length_m).collect();
    let summary = stats(&lengths);
    if let Some(st) = &summary {
        say!(
            "path length     min {:.3} m, mean {:.3} m, max {:.3} m, SD {:.3} m over {} seeds",
            st.min,
            st.mean,
            st.max,
            st.sd,
            lengths.len()
        );
    }
    std::fs::create_dir_all(out).map_err(|e| crate::io_failure(out, e))?;
    let file = SweepFile {
        format: "mmr-sweep/1",
        scenario: &scenario,
        planner: scenario.planner.algorithm.as_str(),
        seeds: [range.start, range.end],
        runs,
        failures,
        path_length_m: summary,
    };
    write_json(&out.join("sweep.json"), &file)?;
    say!("wrote           {}", out.join("sweep.json").display());
    Ok(())
}
