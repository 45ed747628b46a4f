//! Flat-vector layout of the formation configuration
//! `X = [p_x, p_y, psi, q_1, ..., q_n]` ("Collaborative MMRs Formation") with
//! `q_i = [x_i, y_i, phi_i, q_i1, q_i2, q_i3]`, and of the inputs
//! `u = [u_1, ..., u_n]`, `u_i = [vx, vy, omega, q1dot, q2dot, q3dot]`
//! ("Mobile Manipulator's Model"), placed at an arbitrary offset inside a bigger
//! decision vector.

/// Index of a robot state inside its 6-block `q_i`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RobotState {
    /// Base position x_i (m, world).
    X = 0,
    /// Base position y_i (m, world).
    Y = 1,
    /// Base heading phi_i (rad, world).
    Phi = 2,
    /// Base revolute joint q_i1 (rad, from the base heading).
    Q1 = 3,
    /// Prismatic reach q_i2 (m).
    Q2 = 4,
    /// EE revolute joint q_i3 (rad).
    Q3 = 5,
}

/// Where the formation variables live inside a flat vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FormationLayout {
    /// Number of robots n.
    pub n_robots: usize,
    /// Index of `p_x` in the enclosing vector.
    pub offset: usize,
}

impl FormationLayout {
    /// Dimension of the object pose block `[p_x, p_y, psi]`.
    pub const OBJECT_DIM: usize = 3;
    /// Dimension of one robot block `q_i`.
    pub const ROBOT_DIM: usize = 6;
    /// Dimension of one robot input block `u_i`.
    pub const INPUT_DIM: usize = 6;

    /// Layout of a stand-alone `X` (offset 0).
    pub const fn new(n_robots: usize) -> Self {
        FormationLayout {
            n_robots,
            offset: 0,
        }
    }
    /// Layout of `X` starting at `offset` inside a bigger vector.
    pub const fn with_offset(n_robots: usize, offset: usize) -> Self {
        FormationLayout { n_robots, offset }
    }
    /// Length of `X`: `3 + 6 n`.
    pub const fn len(&self) -> usize {
        Self::OBJECT_DIM + Self::ROBOT_DIM * self.n_robots
    }
    /// Always false (`X` holds at least the object pose).
    pub const fn is_empty(&self) -> bool {
        false
    }
    /// Index range of `X` in the enclosing vector.
    pub const fn range(&self) -> std::ops::Range<usize> {
        self.offset..self.offset + self.len()
    }
    /// Length of the input vector `u`: `6 n` (inputs are not offset by this layout).
    pub const fn input_len(&self) -> usize {
        Self::INPUT_DIM * self.n_robots
    }
    /// Index of `p_x` (m).
    pub const fn px(&self) -> usize {
        self.offset
    }
    /// Index of `p_y` (m).
    pub const fn py(&self) -> usize {
        self.offset + 1
    }
    /// Index of `psi` (rad).
    pub const fn psi(&self) -> usize {
        self.offset + 2
    }
    /// Index of the first state of robot `i` (its `x_i`).
    pub const fn robot(&self, i: usize) -> usize {
        self.offset + Self::OBJECT_DIM + Self::ROBOT_DIM * i
    }
    /// Index of state `s` of robot `i`.
    pub const fn state(&self, i: usize, s: RobotState) -> usize {
        self.robot(i) + s as usize
    }
    /// Index of `x_i`.
    pub const fn x(&self, i: usize) -> usize {
        self.robot(i)
    }
    /// Index of `y_i`.
    pub const fn y(&self, i: usize) -> usize {
        self.robot(i) + 1
    }
    /// Index of `phi_i`.
    pub const fn phi(&self, i: usize) -> usize {
        self.robot(i) + 2
    }
    /// Index of `q_i1`.
    pub const fn q1(&self, i: usize) -> usize {
        self.robot(i) + 3
    }
    /// Index of `q_i2`.
    pub const fn q2(&self, i: usize) -> usize {
        self.robot(i) + 4
    }
    /// Index of `q_i3`.
    pub const fn q3(&self, i: usize) -> usize {
        self.robot(i) + 5
    }
    /// The `X` sub-slice of an enclosing vector, `None` if it is too short.
    pub fn slice<'a>(&self, v: &'a [f64]) -> Option<&'a [f64]> {
        v.get(self.range())
    }
    /// Robot `i`'s 6 states `[x, y, phi, q1, q2, q3]`, `None` if out of range.
    pub fn robot_states(&self, v: &[f64], i: usize) -> Option<[f64; 6]> {
        if i >= self.n_robots {
            return None;
        }
        let s = v.get(self.robot(i)..self.robot(i) + 6)?;
        Some([s[0], s[1], s[2], s[3], s[4], s[5]])
    }
    /// Object pose `[p_x, p_y, psi]`, `None` if the vector is too short.
    pub fn object_pose(&self, v: &[f64]) -> Option<[f64; 3]> {
        let s = v.get(self.offset..self.offset + 3)?;
        Some([s[0], s[1], s[2]])
    }
    /// Index of input `k` (0..6: vx, vy, omega, q1dot, q2dot, q3dot) of robot `i` in `u`.
    pub const fn input(&self, i: usize, k: usize) -> usize {
        Self::INPUT_DIM * i + k
    }
}
