//! The `mmr` binary: outputs are written and bad input exits with code 2 and a message.

use std::process::Command;

fn mmr() -> Command {
    Command::new(env!("CARGO_BIN_EXE_mmr"))
}

fn scenario(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

fn temp_dir(tag: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("mmr-cli-test-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn regions_writes_json_and_svg() {
    let out = temp_dir("regions");
    let o = mmr()
        .args(["regions", &scenario("case1.yaml"), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("regions.json")).unwrap()).unwrap();
    let regions = json["regions"].as_array().unwrap();
    assert!(!regions.is_empty());
    for key in ["seed", "kind", "A", "b", "vertices", "area_m2"] {
        assert!(regions[0].get(key).is_some(), "regions[0] lacks {key}");
    }
    assert!(
        json["scenario"]["planner"]["d_safe_m"].as_f64() == Some(0.05),
        "scenario defaults not filled in"
    );
    assert!(json["coverage"].as_f64().unwrap() >= 0.95);
    let svg = std::fs::read_to_string(out.join("regions.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.matches("<polygon").count() > regions.len());
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn bad_scenario_exits_2_with_the_field() {
    let dir = temp_dir("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.yaml");
    std::fs::write(&bad, "world:\n  bounds: [0, 0, 10, 10]\n  obstacles:\n    - [[1, 1], [2, 1]]\ntask: {start: [5, 5, 0], goal: [8, 8, 0]}\n").unwrap();
    let o = mmr()
        .arg("regions")
        .arg(&bad)
        .arg("--out")
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("world.obstacles[0]") && err.contains(":4:"),
        "{err}"
    );
    let o = mmr()
        .args(["regions", "no/such/file.yaml"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn plan_writes_nodes_path_and_reference() {
    let out = temp_dir("plan");
    let o = mmr()
        .args(["plan", &scenario("case1.yaml"), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    let nodes = json["nodes"].as_array().unwrap();
    let path = json["path"].as_array().unwrap();
    assert!(path.len() >= 3 && path[0] == 0 && path[path.len() - 1] == 1);
    for n in nodes {
        assert_eq!(n["object"].as_array().unwrap().len(), 3);
        assert_eq!(n["robots"].as_array().unwrap().len(), 5);
        assert_eq!(n["robots"][0].as_array().unwrap().len(), 6);
    }
    let reference = json["reference"].as_array().unwrap();
    assert!(reference.len() > 10 && reference[0].as_array().unwrap().len() == 4);
    assert!(json["path_length_m"].as_f64().unwrap() > 8.0);
    assert!(!json["regions"].as_array().unwrap().is_empty());
    assert!(std::fs::read_to_string(out.join("plan.svg"))
        .unwrap()
        .contains("<polyline"));
    let _ = std::fs::remove_dir_all(&out);
}

/// `mmr ... | head -1`: a reader that closes stdout early neither makes the binary panic
/// nor stops it from writing its files.
#[test]
fn a_closed_stdout_is_not_a_panic() {
    use std::process::Stdio;
    let out = temp_dir("closed-stdout");
    let mut child = mmr()
        .args(["plan", &scenario("case1.yaml"), "--out"])
        .arg(&out)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && !err.contains("panicked"),
        "status {:?}: {err}",
        o.status
    );
    assert!(out.join("plan.json").exists(), "plan.json not written");
    let _ = std::fs::remove_dir_all(&out);
}

/// `mmr run --no-render` writes run.json and the CSVs but no figures, and prints the
/// factorisation figures of the summary.
#[test]
fn run_without_figures() {
    let out = temp_dir("no-render");
    let o = mmr()
        .args([
            "run",
            &scenario("hardware_2mmr.yaml"),
            "--no-render",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{text}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        out.join("run.json").exists()
            && out.join("robot_0.csv").exists()
            && out.join("robot_1.csv").exists()
    );
    assert!(
        !out.join("run.gif").exists() && !out.join("viewer.html").exists(),
        "figures written with --no-render"
    );
    assert!(!text.contains("rendered"), "{text}");
    let run: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("run.json")).unwrap()).unwrap();
    let median = run["summary"]["factorisations_median"].as_f64().unwrap();
    assert!(
        median >= 1.0 && text.contains(&format!("factorisations  median {median:.1} per horizon")),
        "{text}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// Values out of range, a dynamic obstacle on the start formation and snapshot times
/// outside the input are exit 2 naming the field (or option) and the value.
#[test]
fn out_of_range_input_exits_2_naming_field_and_value() {
    let dir = temp_dir("ranges");
    std::fs::create_dir_all(&dir).unwrap();
    let world = "world:\n  bounds: [0, 0, 10, 10]\n  obstacles:\n    - [[4, 4], [6, 4], [6, 6], [4, 6]]\ntask: {start: [1.5, 1.5, 0], goal: [8.5, 8.5, 0]}\n";
    let run = |args: &[&str], text: &str| {
        let file = dir.join("s.yaml");
        std::fs::write(&file, text).unwrap();
        let o = mmr()
            .args(args)
            .arg(&file)
            .arg("--out")
            .arg(dir.join("out"))
            .arg("--no-render")
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let (code, err) = run(&["run"], &format!("{world}nmpc:\n  horizon_s: 1e308\n"));
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("nmpc.horizon_s") && err.contains("1e308") && err.contains("[0.01, 60] s"),
        "{err}"
    );
    let (code, err) = run(&["run"], &format!("{world}dynamic_obstacles:\n  - {{position: [1.6, 1.5], velocity: [0.1, 0], radius: 0.3}}\n"));
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("dynamic_obstacles[0]") && err.contains("overlaps the start formation"),
        "{err}"
    );
    let file = dir.join("s.yaml");
    std::fs::write(&file, world).unwrap();
    let o = mmr()
        .arg("plan")
        .arg(&file)
        .arg("--out")
        .arg(dir.join("plan"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = mmr()
        .arg("render")
        .arg(dir.join("plan/plan.json"))
        .args(["--no-gif", "--times", "1e308,-5", "--out"])
        .arg(dir.join("figures"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("--times") && err.contains("1e308"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Non-convex obstacles: plan.json lists the convex obstacles used with their source, the
/// summary says how many and, with `hull`, the free area given up; the figure draws the L
/// as written (one polygon), not its pieces.
#[test]
fn plan_records_the_convex_obstacles_of_a_non_convex_one() {
    let out = temp_dir("lshape");
    let o = mmr()
        .args(["plan", &scenario("l_shape.yaml"), "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("2 convex (2 from listed obstacles, 0 from the map) for 1 obstacles"),
        "{stdout}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("plan.json")).unwrap()).unwrap();
    let pieces = json["static_obstacles"].as_array().unwrap();
    assert_eq!(pieces.len(), 2);
    for p in pieces {
        assert_eq!(p["source"]["kind"], "listed");
        assert_eq!(p["source"]["index"], 0);
    }
    assert_eq!(json["hull_added_area_m2"].as_f64(), Some(0.0));
    let svg = std::fs::read_to_string(out.join("plan.svg")).unwrap();
    assert_eq!(svg.matches(r#"class="obstacle""#).count(), 1);
    // the same with hull: one convex obstacle, the area given up printed
    let hull = out.join("hull.yaml");
    let text = std::fs::read_to_string(scenario("l_shape.yaml"))
        .unwrap()
        .replace("non_convex: split", "non_convex: hull");
    std::fs::write(&hull, text).unwrap();
    let o = mmr()
        .args(["regions", hull.to_str().unwrap(), "--out"])
        .arg(out.join("hull"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("give up 2.760 m^2 of free area"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// The stages reuse each other's files: `mmr plan --regions` plans in the regions of a
/// regions.json and `mmr run --plan` simulates the plan of a plan.json, giving the run
/// that `mmr run` computes from scratch; a file of another world, or of another format,
/// is bad input (exit code 2, naming the file).
#[test]
fn stages_reuse_earlier_files() {
    let out = temp_dir("reuse");
    let run = |args: &[&str], dir: &std::path::Path| {
        let o = mmr().args(args).arg("--out").arg(dir).output().unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stderr).to_string(),
        )
    };
    let sc = scenario("hardware_2mmr.yaml");
    let read = |p: std::path::PathBuf| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    assert_eq!(run(&["regions", &sc], &out).0, Some(0));
    assert_eq!(read(out.join("regions.json"))["format"], "mmr-regions/1");
    let regions = out.join("regions.json").display().to_string();
    assert_eq!(run(&["plan", &sc, "--regions", &regions], &out).0, Some(0));
    let plan_file = out.join("plan.json").display().to_string();
    assert_eq!(read(out.join("plan.json"))["format"], "mmr-plan/1");
    let reused = out.join("reused");
    assert_eq!(
        run(&["run", &sc, "--no-render", "--plan", &plan_file], &reused).0,
        Some(0)
    );
    let fresh = out.join("fresh");
    assert_eq!(run(&["run", &sc, "--no-render"], &fresh).0, Some(0));
    let (a, b) = (read(reused.join("run.json")), read(fresh.join("run.json")));
    assert_eq!(a["format"], "mmr-run/1");
    for key in ["steps", "plan", "regions", "reference", "outcome"] {
        assert_eq!(
            a[key], b[key],
            "{key} differs between the reused and the fresh run"
        );
    }
    // another world: refused
    let (code, err) = run(
        &[
            "run",
            &scenario("case1.yaml"),
            "--no-render",
            "--plan",
            &plan_file,
        ],
        &out.join("other"),
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(
        err.contains("another scenario") && err.contains("plan.json"),
        "{err}"
    );
    // another format: refused
    let mut old = read(out.join("regions.json"));
    old["format"] = "mmr-regions/0".into();
    let old_file = out.join("old.json");
    std::fs::write(&old_file, old.to_string()).unwrap();
    let (code, err) = run(
        &["plan", &sc, "--regions", &old_file.display().to_string()],
        &out.join("old"),
    );
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("mmr-regions/0"), "{err}");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn schema_prints_the_committed_schema_file() {
    let o = mmr().arg("schema").output().unwrap();
    assert_eq!(o.status.code(), Some(0));
    let printed: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let committed: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(scenario("scenario.schema.json")).unwrap())
            .unwrap();
    // regenerate with `mmr schema > scenarios/scenario.schema.json`
    assert_eq!(printed, committed);
    assert_eq!(printed["title"], "Scenario");
    assert_eq!(printed["additionalProperties"], false);
}

#[test]
fn validate_checks_every_file_and_names_the_field() {
    let dir = temp_dir("validate");
    std::fs::create_dir_all(&dir).unwrap();
    let o = mmr()
        .arg("validate")
        .arg(scenario("case1.yaml"))
        .arg(scenario("scaling/n4.yaml"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0));
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        out.lines().filter(|l| l.starts_with("ok ")).count(),
        2,
        "{out}"
    );

    let unknown = dir.join("unknown.yaml");
    std::fs::write(&unknown, "world:\n  bounds: [0, 0, 8, 8]\ntask:\n  start: [1, 1, 0]\n  goal: [7, 7, 0]\n  speed: 3\n").unwrap();
    let outside = dir.join("outside.yaml");
    std::fs::write(
        &outside,
        "world:\n  bounds: [0, 0, 8, 8]\ntask:\n  start: [1, 1, 0]\n  goal: [9, 7, 0]\n",
    )
    .unwrap();
    let o = mmr()
        .arg("validate")
        .arg(&unknown)
        .arg(scenario("case1.yaml"))
        .arg(&outside)
        .arg(dir.join("missing.yaml"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let (out, err) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(
        out.contains("case1.yaml") && !out.contains("unknown.yaml"),
        "{out}"
    );
    // the loader's messages: the field with line and column, one line per bad file
    assert!(
        err.contains("unknown.yaml:6:3: field `task.speed`"),
        "{err}"
    );
    assert!(err.contains("task.goal"), "{err}");
    assert!(err.contains("missing.yaml"), "{err}");
    assert_eq!(
        err.lines().filter(|l| l.starts_with("error: ")).count(),
        3,
        "{err}"
    );

    let o = mmr().arg("validate").output().unwrap();
    assert_eq!(o.status.code(), Some(2), "no file is a usage error");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sweep_gives_each_seed_its_own_zhang_path() {
    let out = temp_dir("sweep");
    let o = mmr()
        .args([
            "sweep",
            &scenario("case1.yaml"),
            "--seeds",
            "0..10",
            "--planner",
            "zhang",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("sweep.json")).unwrap()).unwrap();
    assert_eq!(json["planner"], "zhang");
    let runs = json["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 10);
    let mut lengths: Vec<f64> = runs
        .iter()
        .map(|r| r["path_length_m"].as_f64().unwrap())
        .collect();
    // the statistics are those of the runs
    let stats = &json["path_length_m"];
    let mean = lengths.iter().sum::<f64>() / 10.0;
    assert!((stats["mean"].as_f64().unwrap() - mean).abs() < 1e-9);
    lengths.sort_by(f64::total_cmp);
    assert!((stats["min"].as_f64().unwrap() - lengths[0]).abs() < 1e-12);
    assert!((stats["max"].as_f64().unwrap() - lengths[9]).abs() < 1e-12);
    lengths.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    assert_eq!(lengths.len(), 10, "a stochastic planner repeats a path");
    // every path runs from the start to the goal, and its length is its polyline's
    for r in runs {
        let path = r["path"].as_array().unwrap();
        let p: Vec<[f64; 2]> = path
            .iter()
            .map(|q| [q[0].as_f64().unwrap(), q[1].as_f64().unwrap()])
            .collect();
        assert_eq!(p[0], [1.2, 1.2]);
        assert_eq!(*p.last().unwrap(), [6.8, 6.8]);
        let length: f64 = p
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum();
        assert!((length - r["path_length_m"].as_f64().unwrap()).abs() < 1e-9);
    }
}
