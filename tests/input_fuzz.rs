//! Mutation fuzzing of every input the command line reads: the scenario loader (every
//! numeric field of every file in `scenarios/` set to NaN, infinities, -1, 0, a subnormal,
//! 1e308, a huge integer, a string, a boolean, or removed), and the render input (every
//! number of a run.json likewise). Each input must be accepted or refused with an error
//! naming a field, within 10 s, and never panic. A sample of the mutated scenarios goes
//! through the `mmr` binary (`mmr plan`): exit 0, 1 or 2, never 101, within 10 s.
//!
//! `MMR_FUZZ_BUDGET_S` bounds the wall time of each part (default 15 s, the share of
//! `scripts/test`); `benches/fuzz.sh` runs it with a long budget and every mutation.

use serde_yaml_ng::Value as Yaml;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// Each input must be answered within this.
const PER_INPUT: Duration = Duration::from_secs(10);

fn budget() -> Duration {
    let s = std::env::var("MMR_FUZZ_BUDGET_S")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .unwrap_or(15.0);
    Duration::from_secs_f64(s)
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn scenario_files() -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut dirs = vec![root().join("scenarios")];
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

/// A step into a YAML or JSON tree.
#[derive(Debug, Clone)]
enum Key {
    Field(String),
    Index(usize),
}

/// Paths of every number in a YAML tree.
fn yaml_numbers(v: &Yaml, path: &mut Vec<Key>, out: &mut Vec<Vec<Key>>) {
    match v {
        Yaml::Number(_) => out.push(path.clone()),
        Yaml::Mapping(m) => {
            for (k, x) in m {
                if let Some(k) = k.as_str() {
                    path.push(Key::Field(k.to_string()));
                    yaml_numbers(x, path, out);
                    path.pop();
                }
            }
        }
        Yaml::Sequence(s) => {
            for (i, x) in s.iter().enumerate() {
                path.push(Key::Index(i));
                yaml_numbers(x, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

/// The mutations of a number: `Some(value)` replaces it, `None` removes it (from its
/// mapping or sequence).
fn yaml_mutations() -> Vec<Option<Yaml>> {
    let n = |s: &str| Some(serde_yaml_ng::from_str::<Yaml>(s).unwrap());
    vec![
        n(".nan"),
        n(".inf"),
        n("-.inf"),
        n("-1"),
        n("0"),
        n("1e-320"),
        n("1e308"),
        n("__HUGE__"),
        n("1000000000"),
        n("\"text\""),
        n("true"),
        None,
    ]
}

fn mutate_yaml(v: &mut Yaml, path: &[Key], to: &Option<Yaml>) {
    let (last, parents) = path.split_last().unwrap();
    let mut cur = v;
    for k in parents {
        cur = match k {
            Key::Field(f) => cur.get_mut(f.as_str()).unwrap(),
            Key::Index(i) => cur.get_mut(*i).unwrap(),
        };
    }
    match (last, to) {
        (Key::Field(f), Some(x)) => *cur.get_mut(f.as_str()).unwrap() = x.clone(),
        (Key::Index(i), Some(x)) => *cur.get_mut(*i).unwrap() = x.clone(),
        (Key::Field(f), None) => {
            cur.as_mapping_mut().unwrap().remove(f.as_str());
        }
        (Key::Index(i), None) => {
            cur.as_sequence_mut().unwrap().remove(*i);
        }
    }
}

/// Every (file, mutated text) pair, interleaved across files so that any prefix samples all
/// files and fields.
fn mutated_scenarios() -> Vec<(PathBuf, String)> {
    let mut per_file = Vec::new();
    for f in scenario_files() {
        let tree: Yaml = serde_yaml_ng::from_str(&std::fs::read_to_string(&f).unwrap()).unwrap();
        let mut paths = Vec::new();
        yaml_numbers(&tree, &mut Vec::new(), &mut paths);
        let mut cases = Vec::new();
        for p in &paths {
            for m in yaml_mutations() {
                let mut t = tree.clone();
                mutate_yaml(&mut t, p, &m);
                cases.push((
                    f.clone(),
                    serde_yaml_ng::to_string(&t)
                        .unwrap()
                        .replace("__HUGE__", "99999999999999999999999"),
                ));
            }
        }
        per_file.push(cases.into_iter());
    }
    let mut out = Vec::new();
    loop {
        let before = out.len();
        for it in per_file.iter_mut() {
            out.extend(it.next());
        }
        if out.len() == before {
            return out;
        }
    }
}

#[test]
fn mutated_scenarios_are_accepted_or_refused_naming_a_field() {
    let cases = mutated_scenarios();
    let started = Instant::now();
    let (mut accepted, mut refused) = (0, 0);
    for (file, text) in &cases {
        if started.elapsed() > budget() {
            break;
        }
        let t = Instant::now();
        let result = catch_unwind(AssertUnwindSafe(|| {
            mmr_core::scenario::Scenario::from_yaml_str(text, "fuzz.yaml")
        }));
        let took = t.elapsed();
        let result = result.unwrap_or_else(|_| {
            panic!(
                "the loader panicked on a mutation of {}:\n{text}",
                file.display()
            )
        });
        assert!(
            took < PER_INPUT,
            "{} took {took:?} to load:\n{text}",
            file.display()
        );
        match result {
            Ok(_) => accepted += 1,
            Err(e) => {
                refused += 1;
                let m = e.to_string();
                assert!(
                    e.field().is_some() && !m.is_empty(),
                    "{}: an error without a field: {m}",
                    file.display()
                );
                for rust in [
                    "expected u64",
                    "expected usize",
                    "expected f64",
                    "capacity overflow",
                    "index out of bounds",
                ] {
                    assert!(!m.contains(rust), "{}: Rust words in {m}", file.display());
                }
            }
        }
    }
    println!("scenario loader: {} inputs in {:.1} s ({accepted} accepted, {refused} refused; {} mutations in all)", accepted + refused, started.elapsed().as_secs_f64(), cases.len());
    assert!(
        accepted + refused >= cases.len().min(500),
        "the budget ran out after {} inputs",
        accepted + refused
    );
}

/// The `mmr` binary on mutated scenarios: an answer (0, 1 or 2), never a panic (101) or a
/// signal, within 10 s each.
#[test]
fn mutated_scenarios_through_the_binary() {
    let dir = std::env::temp_dir().join(format!("mmr-fuzz-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = mutated_scenarios();
    // a spread sample: every k-th mutation (`MMR_FUZZ_STRIDE`, 1 in the bench)
    let stride = std::env::var("MMR_FUZZ_STRIDE")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
        .unwrap_or(37)
        .max(1);
    let started = Instant::now();
    let mut codes = std::collections::BTreeMap::new();
    for (i, (_, text)) in cases.iter().enumerate().step_by(stride) {
        if started.elapsed() > budget() {
            break;
        }
        let file = dir.join(format!("case{i}.yaml"));
        std::fs::write(&file, text).unwrap();
        let t = Instant::now();
        let mut child = Command::new(env!("CARGO_BIN_EXE_mmr"))
            .arg("plan")
            .arg(&file)
            .arg("--out")
            .arg(dir.join("out"))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let status = loop {
            if let Some(s) = child.try_wait().unwrap() {
                break s;
            }
            if t.elapsed() > PER_INPUT {
                let _ = child.kill();
                panic!("mmr plan ran past {PER_INPUT:?} on:\n{text}");
            }
            std::thread::sleep(Duration::from_millis(5));
        };
        let code = status
            .code()
            .unwrap_or_else(|| panic!("mmr plan died of a signal on:\n{text}"));
        assert!(
            [0, 1, 2].contains(&code),
            "mmr plan exited {code} on:\n{text}"
        );
        if code == 1 {
            // a planning answer (no path, no formation at an endpoint), shown for the log
            let mut stderr = String::new();
            if let Some(mut e) = child.stderr.take() {
                let _ = std::io::Read::read_to_string(&mut e, &mut stderr);
            }
            println!(
                "exit 1: {}",
                stderr
                    .lines()
                    .next()
                    .unwrap_or("")
                    .chars()
                    .take(160)
                    .collect::<String>()
            );
        }
        *codes.entry(code).or_insert(0) += 1;
    }
    println!(
        "mmr plan: exit codes {codes:?} in {:.1} s",
        started.elapsed().as_secs_f64()
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Paths of every number in a JSON tree.
fn json_numbers(v: &serde_json::Value, path: &mut Vec<Key>, out: &mut Vec<Vec<Key>>) {
    match v {
        serde_json::Value::Number(_) => out.push(path.clone()),
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                path.push(Key::Field(k.clone()));
                json_numbers(x, path, out);
                path.pop();
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                path.push(Key::Index(i));
                json_numbers(x, path, out);
                path.pop();
            }
        }
        _ => {}
    }
}

fn json_at<'a>(v: &'a mut serde_json::Value, path: &[Key]) -> &'a mut serde_json::Value {
    path.iter().fold(v, |cur, k| match k {
        Key::Field(f) => &mut cur[f.as_str()],
        Key::Index(i) => &mut cur[*i],
    })
}

/// A run.json as `mmr run` writes it, made without a simulation: the case-1 plan's
/// reference replayed kinematically (the fixture of the render tests).
fn run_json() -> serde_json::Value {
    let dir = std::env::temp_dir().join(format!("mmr-fuzz-render-{}", std::process::id()));
    let o = Command::new(env!("CARGO_BIN_EXE_mmr"))
        .arg("plan")
        .arg(root().join("scenarios/case1.yaml"))
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(dir.join("plan.json")).unwrap();
    let plan_value: serde_json::Value = serde_json::from_str(&text).unwrap();
    let mmr_render::Input::Plan(plan) =
        mmr_render::Input::from_json_str(&text, &dir.join("plan.json")).unwrap()
    else {
        panic!("not a plan")
    };
    let scene = mmr_render::Scene::from_plan_replay(&plan, &dir, 40).unwrap();
    let n = scene.model.n_robots();
    let steps: Vec<serde_json::Value> = scene
        .frames
        .iter()
        .map(|f| {
            let robots: Vec<&[f64]> = (0..n).map(|i| &f.x[3 + 6 * i..9 + 6 * i]).collect();
            serde_json::json!({"t": f.t, "object": &f.x[..3], "robots": robots, "controls": vec![vec![0.0; 6]; n], "dynamic_obstacles": f.dynamic})
        })
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    serde_json::json!({
        "scenario": plan_value["scenario"],
        "regions": plan_value["regions"],
        "plan": {"nodes": plan_value["nodes"], "path": plan_value["path"], "path_regions": plan_value["path_regions"]},
        "reference": plan_value["reference"],
        "steps": steps,
        "horizons": [{"t": 0.0, "solve_s": 0.01, "method": "interior_point", "newton_iterations": 3, "sqp_iterations": 0, "factorisations": 3, "status": "converged"}],
        "outcome": "reached_goal",
        "summary": {"horizons": 1},
    })
}

#[test]
fn mutated_run_files_are_read_or_refused() {
    let base = run_json();
    let origin = Path::new("run.json");
    mmr_render::Input::from_value(base.clone(), origin).expect("the unmutated run.json is read");
    let mut paths = Vec::new();
    json_numbers(&base, &mut Vec::new(), &mut paths);
    let mutations = [
        serde_json::json!(-1.0),
        serde_json::json!(0),
        serde_json::json!(1e300),
        serde_json::json!(-1e300),
        serde_json::json!(u64::MAX),
        serde_json::json!("text"),
        serde_json::Value::Null,
        serde_json::json!(true),
    ];
    let started = Instant::now();
    let (mut read, mut refused) = (0, 0);
    // every mutation of a spread of the numbers (the tree has thousands)
    let stride = (paths.len() / 400).max(1);
    for p in paths.iter().step_by(stride) {
        for m in &mutations {
            if started.elapsed() > budget() {
                break;
            }
            let mut v = base.clone();
            *json_at(&mut v, p) = m.clone();
            let t = Instant::now();
            let result = catch_unwind(AssertUnwindSafe(|| {
                mmr_render::Input::from_value(v, origin).and_then(|input| match input {
                    mmr_render::Input::Run(run) => {
                        mmr_render::Scene::from_run(&run, origin).map(|_| ())
                    }
                    mmr_render::Input::Plan(_) => Ok(()),
                })
            }))
            .unwrap_or_else(|_| panic!("render panicked with {p:?} = {m}"));
            assert!(
                t.elapsed() < PER_INPUT,
                "{p:?} = {m} took {:?}",
                t.elapsed()
            );
            match result {
                Ok(()) => read += 1,
                Err(e) => {
                    assert_eq!(e.exit_code(), 2, "{p:?} = {m}: {e}");
                    refused += 1;
                }
            }
        }
    }
    println!(
        "render input: {} inputs in {:.1} s ({read} read, {refused} refused)",
        read + refused,
        started.elapsed().as_secs_f64()
    );
    // the classes of the issue, each refused
    let refuse = |f: &dyn Fn(&mut serde_json::Value), needle: &str| {
        let mut v = base.clone();
        f(&mut v);
        let e = mmr_render::Input::from_value(v, origin)
            .err()
            .unwrap_or_else(|| panic!("accepted ({needle})"));
        assert!(
            e.to_string().contains(needle) && e.exit_code() == 2,
            "{needle}: {e}"
        );
    };
    refuse(
        &|v| {
            v["steps"][1]["dynamic_obstacles"]
                .as_array_mut()
                .unwrap()
                .pop();
        },
        "steps[1].dynamic_obstacles",
    );
    refuse(
        &|v| v["steps"][1]["dynamic_obstacles"][0][2] = serde_json::json!(-0.25),
        "radius -0.25",
    );
    refuse(
        &|v| v["steps"][1]["object"][0] = serde_json::json!(1e300),
        "steps[1].object[0]",
    );
    refuse(
        &|v| v["outcome"] = serde_json::json!("exploded"),
        "exploded",
    );
    refuse(
        &|v| {
            v.as_object_mut().unwrap().remove("horizons");
        },
        "horizons",
    );
    refuse(
        &|v| {
            v.as_object_mut().unwrap().remove("summary");
        },
        "summary",
    );
    refuse(&|v| v["reference"] = serde_json::json!([]), "reference");
}
