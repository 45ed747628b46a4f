use mmr_core::nmpc::{NmpcPlanner, ObstacleEstimate};
use mmr_core::scenario::Scenario;
use mmr_core::{global_plan, reference, regions};
fn main() {
    let path = std::env::args().nth(1).unwrap_or("scenarios/case1.yaml".into());
    let sc = Scenario::from_file(&path).unwrap();
    let free = regions::decompose(&sc).unwrap();
    let plan = global_plan::plan(&sc, &free).unwrap();
    let rf = reference::for_plan(&sc, &free, &plan);
    let mut x = plan.nodes[0].configuration();
    let mut p = NmpcPlanner::new(&sc, &free, &plan, rf, &x).unwrap();
    dims(&p);
    let ne = p.execution_steps();
    let tc = sc.planner.step_s;
    let mut t = 0.0;
    for _ in 0..12 {
        let est: Vec<_> = sc.dynamic_obstacles.iter().map(|d| ObstacleEstimate { position: d.position_at(t), velocity: d.velocity_at(t), radius: d.radius }).collect();
        let s = p.plan(t, &x, &est).unwrap();
        println!("t={t:5.1} {:?} sqp={} qps={} ipm={} {:.1} ms obj={:.4}", s.status, s.sqp_iterations, s.qp_solves, s.qp_iterations, s.solve_s*1e3, s.objective);
        x = s.states[ne].clone();
        t += ne as f64 * tc;
    }
}
#[allow(dead_code)]
fn dims(p: &NmpcPlanner) {
    use mmr_core::sqp::NlpProblem;
    let pr = p.problem();
    eprintln!("vars {} ineq {:?} fmax {}", pr.num_variables(), pr.inequality_blocks(), pr.faces_per_step());
}
