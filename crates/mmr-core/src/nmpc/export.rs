//! Horizon problems as plain data (`horizons.json`, format `mmr-horizons/2`), so that an
//! independent implementation (the CasADi + IPOPT script `benches/casadi_compare.py`) can
//! solve exactly the problems mmr solved and compare optimum and time.
//!
//! Every horizon holds the data of Eqn. lo as mmr set it: the measured `X^0`, the
//! reference `p_r^1..p_r^Nh`, each step's free-polygon faces, the predicted dynamic
//! obstacles (only the sensed ones), the warm start mmr used and mmr's own solution. The
//! team block holds the constants: grasp points and angles (Eqn. gpco), circle radii,
//! input bounds and the admissible joint boxes (cone limits included).

use super::problem::HorizonProblem;
use super::HorizonSolution;
use serde::{Deserialize, Serialize};

/// Format tag written into every export.
pub const FORMAT: &str = "mmr-horizons/2";

/// One grasp (Eqn. gpco): object-frame point `r_i` (m) and angle `gamma_i` (rad).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GraspExport {
    /// `^o r_i` (m).
    pub r: [f64; 2],
    /// `gamma_i` (rad).
    pub gamma: f64,
}

/// The team constants shared by all horizons.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TeamExport {
    /// Robots `n`.
    pub n: usize,
    /// One grasp per robot.
    pub grasps: Vec<GraspExport>,
    /// Base circle radius (m).
    pub r_base: f64,
    /// Object circle radius (m).
    pub r_obj: f64,
    /// Arm circle radius (m).
    pub r_arm: f64,
    /// The arm circle sits at `p_i + arm_shift * q2 * [cos(phi+q1), sin(phi+q1)]`.
    pub arm_shift: f64,
    /// Input lower bounds `[vx, vy, omega, q1dot, q2dot, q3dot]` (m/s, rad/s).
    pub input_lower: [f64; 6],
    /// Input upper bounds.
    pub input_upper: [f64; 6],
    /// Admissible joint box lower corner `[q1, q2, q3]` per robot (rad, m, rad).
    pub joint_lower: Vec<[f64; 3]>,
    /// Admissible joint box upper corner per robot.
    pub joint_upper: Vec<[f64; 3]>,
}

/// Weights of Eqns. tcf / tlcf.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WeightsExport {
    /// `W_u` diagonal per robot.
    pub input: [f64; 6],
    /// `W_e` diagonal.
    pub tracking: [f64; 2],
    /// `W_Nh`.
    pub terminal: f64,
}

/// mmr's solution of a horizon.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolutionExport {
    /// `X^0..X^Nh`, full formation states.
    pub states: Vec<Vec<f64>>,
    /// Objective (Eqns. tcf + tlcf).
    pub objective: f64,
    /// Wall time of the solve (s).
    pub solve_s: f64,
    /// `converged`, `feasible` or `failed`.
    pub status: String,
    /// The method whose solve gave the plan: `interior_point` or `sqp`.
    pub method: String,
    /// Newton iterations of the interior-point method over the horizon's solves.
    pub newton_iterations: usize,
    /// SQP iterations over the horizon's solves.
    pub sqp_iterations: usize,
    /// Interior-point iterations of the QP solver (banded, or Clarabel with
    /// `nmpc.qp_solver: clarabel`) over the SQP's QPs.
    pub qp_iterations: usize,
    /// Factorisations, `newton_iterations + qp_iterations`.
    pub factorisations: usize,
    /// Max-norm constraint violation of the solution.
    pub infeasibility: f64,
}

/// One horizon problem and mmr's answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HorizonExport {
    /// Start time (s).
    pub t: f64,
    /// `N_h`.
    pub steps: usize,
    /// `Tc` (s).
    pub tc: f64,
    /// Static clearance `d_safe` (m).
    pub d_safe: f64,
    /// Dynamic clearance `d_safe,dyn` (m).
    pub d_safe_dyn: f64,
    /// Static clearance back-off `delta_k` added to `d_safe` at steps `1..=Nh` (m; `rti`
    /// mode, see [`HorizonProblem::set_backoff`]; empty in older files: zero).
    #[serde(default)]
    pub backoff_static: Vec<f64>,
    /// Dynamic clearance back-off `epsilon_k` added to `d_safe,dyn` at steps `1..=Nh` (m).
    #[serde(default)]
    pub backoff_dynamic: Vec<f64>,
    /// Cost weights.
    pub weights: WeightsExport,
    /// Measured `X^0` (layout `[p_x, p_y, psi, x_1, y_1, phi_1, q_11, q_12, q_13, ...]`).
    pub x0: Vec<f64>,
    /// `p_r^k`, `k = 1..=Nh` (m).
    pub reference: Vec<[f64; 2]>,
    /// Faces `[a_x, a_y, b]` (`a . c <= b`) of the polygon of each step `1..=Nh`.
    pub faces: Vec<Vec<[f64; 3]>>,
    /// Sensed obstacles: per obstacle, `[c_x, c_y, r]` for each step `1..=Nh` (m).
    pub dynamic: Vec<Vec<[f64; 3]>>,
    /// Warm start `X^1..X^Nh` mmr started from.
    pub initial_guess: Vec<Vec<f64>>,
    /// mmr's result.
    pub mmr: SolutionExport,
}

/// A whole export file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct HorizonExportFile {
    /// Always [`FORMAT`].
    pub format: String,
    /// The team constants.
    pub team: TeamExport,
    /// The horizons in the order they were solved.
    pub horizons: Vec<HorizonExport>,
}

impl TeamExport {
    /// The constants of `problem`'s team.
    pub fn of(problem: &HorizonProblem) -> Self {
        let model = problem.model();
        let (input_lower, input_upper) = model.config().robot.input_bounds();
        let boxes = model.admissible_boxes();
        TeamExport {
            n: model.n_robots(),
            grasps: model
                .config()
                .object
                .grasps
                .iter()
                .map(|g| GraspExport {
                    r: g.point,
                    gamma: g.angle,
                })
                .collect(),
            r_base: model.r_base(),
            r_obj: model.r_obj(),
            r_arm: model.r_arm(),
            arm_shift: model.arm_shift(),
            input_lower,
            input_upper,
            joint_lower: boxes.iter().map(|b| b.bounds().0).collect(),
            joint_upper: boxes.iter().map(|b| b.bounds().1).collect(),
        }
    }
}

impl HorizonExport {
    /// The data `problem` holds now, the warm start `guess` (`X^1..X^Nh`) and `solution`.
    pub fn of(problem: &HorizonProblem, guess: &[Vec<f64>], solution: &HorizonSolution) -> Self {
        let w = problem.weights();
        HorizonExport {
            t: solution.t,
            steps: problem.steps(),
            tc: problem.step_s(),
            d_safe: problem.d_safe(),
            d_safe_dyn: problem.d_safe_dyn(),
            backoff_static: problem.backoff().0.to_vec(),
            backoff_dynamic: problem.backoff().1.to_vec(),
            weights: WeightsExport {
                input: w.input,
                tracking: w.tracking,
                terminal: w.terminal,
            },
            x0: problem.initial_state().to_vec(),
            reference: problem.reference().to_vec(),
            faces: (1..=problem.steps())
                .map(|k| {
                    problem
                        .polygon(k)
                        .iter()
                        .map(|(a, b)| [a[0], a[1], *b])
                        .collect()
                })
                .collect(),
            dynamic: (0..problem.dynamic_slots())
                .filter_map(|d| {
                    problem.dynamic(d).map(|c| {
                        c.iter()
                            .map(|p| [p.centre[0], p.centre[1], p.radius])
                            .collect()
                    })
                })
                .collect(),
            initial_guess: guess.to_vec(),
            mmr: SolutionExport {
                states: solution.states.clone(),
                objective: solution.objective,
                solve_s: solution.solve_s,
                status: format!("{:?}", solution.status).to_lowercase(),
                method: solution.method.as_str().to_string(),
                newton_iterations: solution.newton_iterations,
                sqp_iterations: solution.sqp_iterations,
                qp_iterations: solution.qp_iterations,
                factorisations: solution.factorisations,
                infeasibility: solution.infeasibility,
            },
        }
    }
}
