//! Every scenario file in `scenarios/` parses and validates, and the offline planner finds a
//! path for each of them (the scaling study included).

use mmr_core::formation::FormationModel;
use mmr_core::global_plan::plan;
use mmr_core::regions::decompose;
use mmr_core::scenario::Scenario;
use mmr_core::simulation::CollisionChecker;
use std::path::{Path, PathBuf};

fn scenario_files() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut files = Vec::new();
    let mut dirs = vec![root];
    while let Some(d) = dirs.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                dirs.push(p);
            } else if p.extension().is_some_and(|e| e == "yaml") {
                files.push(p);
            }
        }
    }
    files.sort();
    files
}

#[test]
fn every_scenario_file_plans_a_path() {
    let files = scenario_files();
    assert!(
        files.len() >= 11,
        "expected the four cases and seven scaling files, found {files:?}"
    );
    for f in files {
        let s = Scenario::from_file(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let free = decompose(&s).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let p = plan(&s, &free).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert_eq!(
            (p.path[0], *p.path.last().unwrap()),
            (0, 1),
            "{}",
            f.display()
        );
        assert_eq!(p.nodes[0].robots.len(), s.team.n_robots());
        // the run's start check: no dynamic obstacle overlaps the start formation's real
        // shapes at t = 0 (else `mmr run` refuses the file with exit 2)
        let model = FormationModel::new(&s.team).unwrap();
        let checker = CollisionChecker::new(&s, &model).unwrap();
        let distances = checker
            .dynamic_distances(&model, &p.nodes[0].configuration(), 0.0)
            .unwrap();
        println!(
            "{}: start clearance to the dynamic obstacles {distances:?} m (d_safe,dyn {} m)",
            f.display(),
            s.planner.d_safe_dyn_m
        );
        assert!(
            distances.iter().all(|&d| d > 0.0),
            "{}: {distances:?}",
            f.display()
        );
    }
}
