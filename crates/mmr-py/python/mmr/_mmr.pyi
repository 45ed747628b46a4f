"""Type stubs of the native module ``mmr._mmr`` (checked against it by ``mypy.stubtest``).

Array arguments accept anything ``numpy.asarray(x, dtype=float64)`` accepts; a wrong shape
raises ``ValueError`` naming the argument. Returned arrays are fresh float64 copies.
Units: metres, radians, seconds.
"""

import os
import pathlib
from collections.abc import Sequence
from typing import Any, TypeAlias, final

import numpy as np
import numpy.typing as npt

__version__: str

__all__ = [
    "ArmModel",
    "DEFAULT_EE_HEIGHT_M",
    "DiscRoute",
    "DynamicObstacle",
    "Ellipse",
    "Evasion",
    "FormationError",
    "FormationEstimator",
    "FormationModel",
    "FreeRegion",
    "FreeRegions",
    "GeneratedWorld",
    "GlobalPlan",
    "Horizon",
    "InputError",
    "MmrError",
    "Nmpc",
    "NoPathCertificate",
    "ObstacleEdge",
    "ObstacleFilter",
    "PlanNode",
    "PlanningError",
    "Reference",
    "RegionError",
    "Scenario",
    "ScenarioError",
    "Simulation",
    "SolverError",
    "TargetedSeed",
    "collision_margins",
    "decompose",
    "feedback_rates",
    "generate_world",
    "load_plan",
    "load_regions",
    "plan",
    "render",
    "write_mcap",
    "run",
    "simulate",
    "world_class",
    "__version__",
]

_FloatArray: TypeAlias = npt.NDArray[np.float64]
"""A numpy float64 array; the shape is given in each docstring."""

_ArrayLike: TypeAlias = npt.ArrayLike
"""Anything convertible to a float64 array."""

# ---------------------------------------------------------------------------------------
# Errors
# ---------------------------------------------------------------------------------------

class MmrError(Exception):
    """Base class of every error raised by the mmr core.

    ``kind`` is the core error variant in snake case (e.g. ``"parse"``)."""

    kind: str | None

class ScenarioError(MmrError):
    """An invalid or unreadable scenario.

    ``kind``: ``io``, ``parse``, ``obstacle``, ``invalid_value``, ``team``,
    ``not_in_free_space``, ``mismatch`` (regions or a plan computed for another
    scenario: ``field`` is ``regions`` or ``plan``) or ``serialize``. ``field``: the field path (e.g.
    ``world.obstacles[2]``); ``line``/``column``: 1-based position of the field in
    ``origin`` (the file name, or ``<string>``), when known. For ``kind == "team"`` the
    ``__cause__`` is the :class:`FormationError`."""

    field: str | None
    line: int | None
    column: int | None
    origin: str | None

class RegionError(MmrError):
    """The free-space decomposition failed.

    ``kind``: ``solver``, ``degenerate_ellipse`` or ``seed_not_free``; ``point``: where
    ``(x, y)``; ``status``: the solver status (``solver`` only)."""

    point: tuple[float, float] | None
    status: str | None

class FormationError(MmrError):
    """An invalid team or formation input.

    ``kind`` is the core variant (``non_convex``, ``grasp_violated``,
    ``joint_limit_violated``, ...); ``field`` the team field (e.g. ``robot.q2.lower``) or
    joint (``q3``, ``u.vx``) concerned; ``robot`` the robot index, when known."""

    field: str | None
    robot: int | None

class PlanningError(MmrError):
    """The global planner found no plan.

    ``kind``: ``no_path``, ``endpoint_infeasible`` or ``solver``; ``reason``: why (for
    ``no_path``, which doorway no formation fits through). ``certificate``: for a
    ``no_path`` that is proven (every route from the start to the goal is narrower than the
    formation's smallest width), a :class:`NoPathCertificate`; else ``None``.
    :class:`Nmpc` raises it with ``kind="unusable_plan"`` for a plan without a path edge or
    with an unknown region."""

    reason: str | None
    certificate: NoPathCertificate | None

class SolverError(MmrError):
    """The online planner or the simulation rejected its input.

    ``kind``: the SQP error variant (``dimension_mismatch``, ``non_finite_input``,
    ``invalid_bounds``, ``pattern_out_of_range``, ``non_finite_evaluation``,
    ``invalid_settings``, ``unsupported_mode``, ``invalid_elimination_order``,
    ``qp_setup``), ``collision_check`` (a
    simulation distance query failed) or ``alonso_mora`` (a subproblem of the
    Alonso-Mora baseline was not solved); ``reason``: the message. A horizon that does not
    converge is never an error but a :attr:`Horizon.status`."""

    reason: str | None

class InputError(MmrError, ValueError):
    """An argument out of its range or of the wrong shape, type or count.

    ``kind`` is ``invalid_argument``; ``argument`` names it (``steps``, ``t``,
    ``obstacles``, ``obstacles[4].radius``, ``pose``, ...). Also a :class:`ValueError`."""

    argument: str | None

# ---------------------------------------------------------------------------------------
# Scenario
# ---------------------------------------------------------------------------------------

@final
class Scenario:
    """A validated scenario with every default filled in (immutable).

    Build it with :meth:`from_file` or :meth:`from_yaml`; both raise :class:`ScenarioError`.
    """

    @staticmethod
    def from_file(path: str | os.PathLike[str]) -> Scenario:
        """Reads and validates a YAML scenario file."""

    @staticmethod
    def json_schema() -> dict[str, Any]:
        """The JSON Schema of scenario files (derived from the scenario types; what
        ``mmr schema`` prints)."""

    @staticmethod
    def from_yaml(text: str, origin: str = "<string>") -> Scenario:
        """Parses and validates YAML text; ``origin`` names the source in error messages."""

    def to_yaml(self) -> str:
        """The resolved scenario (defaults filled in) as YAML text."""

    def to_dict(self) -> dict[str, Any]:
        """The resolved scenario as plain Python data (the JSON form of the YAML fields)."""

    @property
    def name(self) -> str:
        """Free-form name."""

    @property
    def bounds(self) -> _FloatArray:
        """World bounds ``[xmin, ymin, xmax, ymax]``, shape (4,)."""

    @property
    def obstacles(self) -> list[_FloatArray]:
        """Static obstacles as written (simple polygons, either winding), each of shape
        (m, 2) (m); the convex ones the planners use are :attr:`static_obstacles`."""

    @property
    def static_obstacles(self) -> list[dict[str, Any]]:
        """The convex obstacles the planners use: ``{"vertices": [[x, y], ...]`` (m,
        counter-clockwise), ``"source": {"kind": "listed", "index": i}`` or ``{"kind":
        "map", "source": name, "component": c}``, ``"group": g}`` (pieces of one group are
        one obstacle for the targeted seeding)."""

    @property
    def hull_added_area_m2(self) -> float:
        """Free area the hulls of non-convex obstacles give up (m^2; zero with ``split``)."""

    def with_world(
        self,
        *,
        obstacles: Sequence[_ArrayLike] | None = None,
        grid: _ArrayLike | None = None,
        resolution_m: float = 0.05,
        origin: _ArrayLike | None = None,
        non_convex: str | None = None,
        map_unknown: str | None = None,
        map_tolerance_cells: float | None = None,
    ) -> Scenario:
        """A copy with another static world, validated (raises :class:`ScenarioError`).

        ``obstacles``: (m, 2) arrays of simple polygons (m), replacing the listed ones.
        ``grid``: a 2-D occupancy array in percent as in ``nav_msgs/OccupancyGrid`` (row 0
        at ``origin``, y up; above 65 occupied, below 19.6 free, else or negative
        unknown), with ``resolution_m`` (m per cell) and ``origin`` ``[x, y, yaw]`` (m, m,
        rad; default zeros). ``non_convex``: ``"split"`` or ``"hull"``; ``map_unknown``:
        ``"occupied"`` or ``"free"``; ``map_tolerance_cells``: in [0, 10] (with ``grid``).
        A map file is given as ``world.occupancy_map`` in the YAML (:meth:`from_file`)."""

    @property
    def start(self) -> _FloatArray:
        """Start pose of the object ``[x, y, psi]``, shape (3,)."""

    @property
    def goal(self) -> _FloatArray:
        """Goal pose of the object ``[x, y, psi]``, shape (3,)."""

    @property
    def goal_tolerance_m(self) -> float:
        """Arrival tolerance of the object centre (m)."""

    @property
    def dynamic_obstacles(self) -> list[DynamicObstacle]:
        """Moving obstacles (possibly empty)."""

    @property
    def n_robots(self) -> int:
        """Number of robots (= grasps of the object)."""

    @property
    def d_safe_m(self) -> float:
        """Static safety distance ``d_safe`` (m)."""

    @property
    def d_safe_dyn_m(self) -> float:
        """Dynamic safety distance ``d_safe,dyn`` (m)."""

    @property
    def operating_speed_mps(self) -> float:
        """Operating speed of the formation ``v_op`` (m/s)."""

    @property
    def random_seed(self) -> int:
        """Seed of every random choice."""

    @property
    def team(self) -> dict[str, Any]:
        """The team (object, robot, margins) as plain Python data."""

    @property
    def region_settings(self) -> dict[str, Any]:
        """Free-space decomposition settings as plain Python data."""

    def __eq__(self, value: object, /) -> bool: ...

@final
class DynamicObstacle:
    """A circular moving obstacle with constant velocity."""

    @property
    def position(self) -> _FloatArray:
        """Position at t = 0 ``[x, y]``, shape (2,)."""

    @property
    def velocity(self) -> _FloatArray:
        """Velocity ``[vx, vy]`` (m/s), shape (2,)."""

    @property
    def radius(self) -> float:
        """Radius ``r_dyn`` (m)."""

    def position_at(self, t: float) -> _FloatArray:
        """True position at time ``t`` (s) under the scenario's obstacle motion, shape (2,)."""

    def velocity_at(self, t: float) -> _FloatArray:
        """True velocity at time ``t`` (s), shape (2,) (m/s)."""

    def __eq__(self, value: object, /) -> bool: ...

# ---------------------------------------------------------------------------------------
# Free-space regions
# ---------------------------------------------------------------------------------------

def decompose(scenario: Scenario) -> FreeRegions:
    """Decomposes the free space into convex regions (targeted seeds of Algorithms 1 and
    2, then random seeds, each grown by IRIS). Releases the GIL. Raises
    :class:`RegionError`."""

@final
class FreeRegions:
    """The decomposition of the free space into convex obstacle-free regions.

    ``len(regions)`` and ``regions[i]`` index :attr:`regions`."""

    @staticmethod
    def compute(scenario: Scenario) -> FreeRegions:
        """Same as :func:`decompose`."""

    @property
    def regions(self) -> list[FreeRegion]:
        """The regions: targeted ones first (in seed order), then random ones."""

    @property
    def targeted_seeds(self) -> list[TargetedSeed]:
        """Every targeted seed of Algorithm 1 with its fate."""

    @property
    def coverage(self) -> float:
        """Estimated fraction of the free area covered by the regions."""

    @property
    def random_seeds_drawn(self) -> int:
        """Number of random seeds drawn."""

    @property
    def elapsed_s(self) -> float:
        """Wall time of the decomposition (s)."""

    @property
    def route(self) -> DiscRoute:
        """The formation's disc route from the start to the goal object centre and the
        bounds on the widest route's clearance (what the ``corridor`` regions follow and
        the global planner's no-path certificate rests on)."""

    def containing(self, point: _ArrayLike, tolerance: float = 0.0) -> list[int]:
        """Indices of the regions containing ``point`` (shape (2,)) within ``tolerance``."""

    def to_dict(self) -> dict[str, Any]:
        """The decomposition as plain Python data (the fields of the CLI's regions.json)."""

    def __len__(self) -> int: ...
    def __getitem__(self, key: int, /) -> FreeRegion: ...

@final
class FreeRegion:
    """A convex obstacle-free polygon ``{x : A x <= b}`` with unit rows."""

    @property
    def A(self) -> _FloatArray:
        """Unit outward face normals, shape (m, 2)."""

    @property
    def b(self) -> _FloatArray:
        """Offsets, shape (m,): ``A x <= b``."""

    @property
    def vertices(self) -> _FloatArray:
        """Counter-clockwise vertices, shape (k, 2)."""

    @property
    def seed(self) -> _FloatArray:
        """The seed it was grown from, shape (2,)."""

    @property
    def kind(self) -> str:
        """``"targeted"``, ``"endpoint"`` (grown from the start or goal), ``"random"`` or
        ``"corridor"`` (along the formation's disc route, where no region held the disc)."""

    @property
    def area_m2(self) -> float:
        """Area (m^2)."""

    @property
    def ellipse(self) -> Ellipse:
        """The maximum-area inscribed ellipse found by IRIS."""

    @property
    def iterations(self) -> int:
        """IRIS iterations used."""

    def contains(self, point: _ArrayLike, tolerance: float = 0.0) -> bool:
        """Whether ``point`` (shape (2,)) satisfies every face within ``tolerance``."""

    def clearance(self, point: _ArrayLike) -> float:
        """Signed clearance of ``point`` (shape (2,)): the smallest ``b_i - a_i . p``."""

    def __eq__(self, value: object, /) -> bool: ...

@final
class Ellipse:
    """An ellipse ``{C u + d : |u| <= 1}``."""

    @property
    def C(self) -> _FloatArray:
        """Symmetric positive definite shape matrix, shape (2, 2)."""

    @property
    def d(self) -> _FloatArray:
        """Centre, shape (2,)."""

    @property
    def area_m2(self) -> float:
        """Area ``pi det C`` (m^2)."""

    def __eq__(self, value: object, /) -> bool: ...

@final
class TargetedSeed:
    """A targeted seed of Algorithm 1 and what became of it."""

    @property
    def rank(self) -> int:
        """Rank in the sorted seed list (1 = shortest connecting edge)."""

    @property
    def point(self) -> _FloatArray:
        """The seed point, shape (2,)."""

    @property
    def edge(self) -> ObstacleEdge:
        """The connecting edge it is the midpoint of."""

    @property
    def region(self) -> int | None:
        """Index of the region grown from it, or None if it was skipped."""

    @property
    def skipped(self) -> str | None:
        """Why it was skipped, or None."""

    def __eq__(self, value: object, /) -> bool: ...

@final
class ObstacleEdge:
    """The shortest segment between two obstacles (Algorithm 1)."""

    @property
    def obstacles(self) -> tuple[int, int]:
        """Indices ``(i, j)``, ``i < j``, of the two obstacles (indices at or beyond the
        number of scenario obstacles are the sides of the bounds)."""

    @property
    def points(self) -> _FloatArray:
        """The closest points on obstacle i and j, shape (2, 2)."""

    @property
    def length_m(self) -> float:
        """Length of the segment (m)."""

    def midpoint(self) -> _FloatArray:
        """Midpoint of the segment (the targeted seed), shape (2,)."""

    def __eq__(self, value: object, /) -> bool: ...

@final
class DiscRoute:
    """The widest and the formation's routes between the start and the goal object
    centres, on a clearance grid of spacing ``grid_m``. ``len(route)`` is the number of
    route points."""

    @property
    def grid_m(self) -> float:
        """Spacing ``h`` of the fine clearance grid (m)."""

    @property
    def coarse_grid_m(self) -> float | None:
        """Spacing of the coarse grid of the route's roomy middle (m), ``None`` where the
        whole route is on the fine grid."""

    @property
    def formation_radius_m(self) -> float:
        """Radius of the smallest disc about the object centre holding every circle of the
        formation (object and bases, nominal arms, at the start and the goal) plus
        ``d_safe`` (m)."""

    @property
    def required_clearance_m(self) -> float:
        """The least clearance a route point keeps: ``formation_radius_m + sqrt(2) h`` (m);
        each keeps ``formation_radius_m`` plus the distance to the next point where that is
        more."""

    @property
    def bottleneck_upper_m(self) -> float:
        """Every continuous route from the start to the goal comes within this distance of
        an obstacle or the bounds (m); ``inf`` where the widest route is wider than the
        grid resolves."""

    @property
    def bottleneck_lower_m(self) -> float:
        """Some route keeps at least this clearance from obstacles and bounds (m)."""

    @property
    def bottleneck_point(self) -> _FloatArray:
        """Where the widest route's clearance is smallest, shape (2,) (m)."""

    @property
    def points(self) -> _FloatArray:
        """The formation's route, start to goal, shape (P, 2) (m): fine-grid points near the
        start, the goal and narrow passages, coarse-grid points between; each keeps
        ``formation_radius_m`` plus the distance to the next point, at least
        ``required_clearance_m``; shape (0, 2) where there is none."""

    def __len__(self) -> int: ...
    def __eq__(self, value: object, /) -> bool: ...

# ---------------------------------------------------------------------------------------
# Formation model
# ---------------------------------------------------------------------------------------

@final
class FormationModel:
    """The formation kinematic model of a scenario's team.

    A configuration is ``pose`` (3,) ``[p_x, p_y, psi]`` of the object plus ``states``
    (n, 6) with rows ``[x, y, phi, q1, q2, q3]`` per robot. Raises :class:`FormationError`
    for an invalid team."""

    def __new__(cls, scenario: Scenario) -> FormationModel:
        """Builds the model of ``scenario``'s team."""

    @property
    def n_robots(self) -> int:
        """Number of robots n."""

    @property
    def team(self) -> dict[str, Any]:
        """The team configuration as plain Python data."""

    @property
    def r_base(self) -> float:
        """Base circle radius ``r_base`` (m)."""

    @property
    def r_v(self) -> float:
        """Furthest footprint vertex from the arm mount ``r_v`` (m)."""

    @property
    def r_obj(self) -> float:
        """Object circle radius ``r_obj`` (m)."""

    @property
    def r_arm(self) -> float:
        """Arm circle radius ``r_arm`` (m)."""

    @property
    def arm_shift(self) -> float:
        """Fraction of the arm at which the arm circle sits."""

    @property
    def footprint(self) -> _FloatArray:
        """Base footprint in the base frame (CCW), shape (k, 2)."""

    @property
    def object_polygon(self) -> _FloatArray:
        """Object polygon in the object frame (CCW), shape (k, 2)."""

    @property
    def admissible_boxes(self) -> _FloatArray:
        """Admissible joint boxes (physical limits with the cone modification), shape
        (n, 3, 2): ``[robot, (q1, q2, q3), (lower, upper)]``."""

    @property
    def joint_limits(self) -> _FloatArray:
        """Physical joint limits, shape (3, 2): ``[(q1, q2, q3), (lower, upper)]``."""

    @property
    def input_bounds(self) -> _FloatArray:
        """Control bounds, shape (6, 2): rows ``vx, vy, omega, q1dot, q2dot, q3dot``,
        columns ``(lower, upper)``."""

    def from_object_pose(self, pose: _ArrayLike, joints: _ArrayLike) -> tuple[_FloatArray, _FloatArray]:
        """The configuration holding the object at ``pose`` (3,) with arm joints
        ``joints`` (n, 3) rows ``[q1, q2, q3]``, satisfying the grasp constraints exactly.
        Returns ``(pose (3,), states (n, 6))``."""

    def grasp_residual(self, pose: _ArrayLike, states: _ArrayLike) -> float:
        """Max-norm of the grasp constraint residual."""

    def check_grasp(self, pose: _ArrayLike, states: _ArrayLike, tolerance: float) -> None:
        """Raises :class:`FormationError` (``grasp_violated``) if a robot's grasp residual
        exceeds ``tolerance``."""

    def check_joint_limits(self, pose: _ArrayLike, states: _ArrayLike, tolerance: float = 0.0) -> None:
        """Raises :class:`FormationError` (``joint_limit_violated``) if an arm joint
        leaves its admissible box by more than ``tolerance``."""

    def check_inputs(self, controls: _ArrayLike, tolerance: float = 0.0) -> None:
        """Raises :class:`FormationError` (``joint_limit_violated``) if a control in
        ``controls`` (n, 6) leaves its bounds by more than ``tolerance``."""

    def ee_positions(self, pose: _ArrayLike, states: _ArrayLike) -> _FloatArray:
        """End-effector positions, shape (n, 2)."""

    def base_footprints(self, pose: _ArrayLike, states: _ArrayLike) -> _FloatArray:
        """Base footprints in the world frame, shape (n, k, 2)."""

    def object_polygon_world(self, pose: _ArrayLike) -> _FloatArray:
        """Object polygon in the world frame at ``pose`` (3,), shape (k, 2)."""

    def arm_segments(self, pose: _ArrayLike, states: _ArrayLike) -> _FloatArray:
        """Arm segments (mount, EE) of every robot, shape (n, 2, 2)."""

    def base_circles(self, pose: _ArrayLike, states: _ArrayLike) -> tuple[_FloatArray, float]:
        """Base collision circles: ``(centres (n, 2), radius r_base)``."""

    def arm_circles(self, pose: _ArrayLike, states: _ArrayLike) -> tuple[_FloatArray, float]:
        """Arm collision circles: ``(centres (n, 2), radius r_arm)``."""

    def object_circle(self, pose: _ArrayLike) -> tuple[_FloatArray, float]:
        """Object collision circle at ``pose`` (3,): ``(centre (2,), radius r_obj)``."""

# ---------------------------------------------------------------------------------------
# Global plan
# ---------------------------------------------------------------------------------------

def load_regions(scenario: Scenario, path: str | os.PathLike[str]) -> FreeRegions:
    """The regions of a regions.json written by ``mmr regions`` for the same scenario
    (world, team, region and planner settings, seed). Raises :class:`InputError`
    (argument ``path``) for an unreadable file, another format or a file of another
    scenario."""

def load_plan(scenario: Scenario, path: str | os.PathLike[str]) -> tuple[FreeRegions, GlobalPlan]:
    """The regions and the global plan (with its reference) of a plan.json written by
    ``mmr plan`` for the same scenario. Raises :class:`InputError` like
    :func:`load_regions`."""

def plan(scenario: Scenario, regions: FreeRegions) -> GlobalPlan:
    """Plans the global path of the scenario's formation through the free regions
    (formation pose optimization at every polygon intersection, shortest path). Releases
    the GIL. Raises :class:`PlanningError` (or :class:`FormationError`)."""

@final
class GlobalPlan:
    """The global plan: feasible formations (nodes), the shortest path through them, its
    reference trajectory, and why intersections were dropped. ``len(plan)`` is the number
    of nodes."""

    @staticmethod
    def compute(scenario: Scenario, regions: FreeRegions) -> GlobalPlan:
        """Same as :func:`plan`."""

    @property
    def nodes(self) -> list[PlanNode]:
        """Every feasible formation: node 0 is the start, node 1 the goal."""

    @property
    def path(self) -> list[int]:
        """Node indices of the shortest path, start to goal."""

    @property
    def path_regions(self) -> list[int]:
        """The region each path edge runs in."""

    @property
    def path_length_m(self) -> float:
        """Length of the object centre's piecewise-linear path (m)."""

    @property
    def waypoints(self) -> _FloatArray:
        """Object centres of the path nodes, shape (P, 2)."""

    @property
    def dropped(self) -> list[tuple[tuple[int, int], str]]:
        """``((i, j), reason)`` for every intersection without a node."""

    @property
    def intersections(self) -> int:
        """Number of overlapping region pairs."""

    @property
    def reference(self) -> Reference:
        """The reference trajectory of the path."""

    def to_dict(self) -> dict[str, Any]:
        """The plan as plain Python data (the node, path and timing fields of plan.json)."""

    def __len__(self) -> int: ...

@final
class PlanNode:
    """A feasible formation of the global plan."""

    @property
    def pose(self) -> _FloatArray:
        """Object pose ``[x, y, psi]``, shape (3,)."""

    @property
    def states(self) -> _FloatArray:
        """Robot states, shape (n, 6), rows ``[x, y, phi, q1, q2, q3]``."""

    @property
    def regions(self) -> list[int]:
        """The regions it was optimised in (one for start and goal, two otherwise)."""

    @property
    def member_of(self) -> list[int]:
        """Every region that contains the whole formation with ``d_safe``."""

    @property
    def sqp_iterations(self) -> int:
        """SQP iterations of its formation pose optimization."""

@final
class Reference:
    """The reference trajectory ``p_r``: the path smoothed with cubic Bezier corners, timed
    at ``v_op``, sampled every ``Tc``. ``len(reference)`` is the number of samples."""

    @property
    def t(self) -> _FloatArray:
        """Sample times (s), shape (T,)."""

    @property
    def positions(self) -> _FloatArray:
        """Object centre positions (m), shape (T, 2)."""

    @property
    def psi(self) -> _FloatArray:
        """Object headings (rad), shape (T,)."""

    @property
    def c(self) -> _FloatArray:
        """Normalised path parameter ``c_t`` in [0, 1], shape (T,)."""

    @property
    def length_m(self) -> float:
        """Length of the smoothed path (m)."""

    @property
    def duration_s(self) -> float:
        """Duration at ``v_op`` (s)."""

    def __len__(self) -> int: ...

@final
class NoPathCertificate:
    """Why no formation of the team passes from the start to the goal
    (:attr:`PlanningError.certificate`): every route between the two object centres comes
    within ``gap_half_width_upper_m`` of an obstacle or the bounds, and the formation is at
    least ``formation_width_m`` wide in every direction, more than twice that."""

    @property
    def gap_half_width_upper_m(self) -> float:
        """Upper bound on the half width of the widest route from the start to the goal
        (m)."""

    @property
    def at(self) -> _FloatArray:
        """Where the widest route is narrowest ``[x, y]``, shape (2,) (m)."""

    @property
    def formation_width_m(self) -> float:
        """Lower bound on the formation's width in its narrowest direction, ``d_safe``
        included (m)."""

    def __eq__(self, value: object, /) -> bool: ...

# ---------------------------------------------------------------------------------------
# Arm (Table 1 and the Appendix mapping)
# ---------------------------------------------------------------------------------------

DEFAULT_EE_HEIGHT_M: float
"""Constant end-effector (grasp) height in the arm base frame (m), -0.050."""

@final
class ArmModel:
    """The 5-joint arm of Table 1 (base yaw, shoulder, elbow, wrist pitch, wrist roll)
    and the Appendix mapping between its joints ``qf (5,)`` and the planar model's RPR
    joints ``[q1, q2, q3]`` at a constant, top-down EE height."""

    def __new__(
        cls,
        base_height: float = 0.070,
        upper_arm: float = 0.100,
        forearm: float = 0.125,
        gripper: float = 0.120,
        wrist_roll_fixed: float | None = None,
    ) -> ArmModel:
        """An arm with these lengths (m); ``wrist_roll_fixed`` (rad) locks joint 5 (then
        ``q3`` must be 0). The defaults are the paper's simulation arm."""

    @staticmethod
    def paper_sim() -> ArmModel:
        """The simulation arm (all five joints active)."""

    @staticmethod
    def hardware() -> ArmModel:
        """The hardware arm: joint 5 fixed at 0, so its RPR ``q3`` is always 0."""

    @property
    def base_height(self) -> float:
        """Shoulder height above the mount plane, DH ``d1`` (m)."""

    @property
    def upper_arm(self) -> float:
        """Shoulder-to-elbow length (m)."""

    @property
    def forearm(self) -> float:
        """Elbow-to-wrist length (m)."""

    @property
    def gripper(self) -> float:
        """Wrist-to-EE (gripper) length (m)."""

    @property
    def wrist_roll_fixed(self) -> float | None:
        """The angle joint 5 is locked at (rad), or ``None``."""

    def forward(self, qf: _ArrayLike) -> _FloatArray:
        """Base-to-gripper homogeneous transform of ``qf (5,)``, shape (4, 4)."""

    def to_rpr(self, qf: _ArrayLike) -> _FloatArray:
        """``qf (5,)`` to ``[q1, q2, q3, height]``, shape (4,) (rad, m, rad, m)."""

    def from_rpr(self, q1: float, q2: float, q3: float, height: float = ...) -> _FloatArray:
        """RPR joints at EE height ``height`` (default :data:`DEFAULT_EE_HEIGHT_M`) to
        ``qf (5,)`` (top-down gripper, elbow-up). Raises :class:`FormationError` (kind
        ``out_of_reach``, ``yaw_not_reachable`` or ``non_finite``)."""

    def reach_at_height(self, height: float = ...) -> tuple[float, float]:
        """Horizontal reach interval ``(q2_min, q2_max)`` (m) of a top-down EE at ``height``."""

    def __eq__(self, value: object, /) -> bool: ...

# ---------------------------------------------------------------------------------------
# Online planner (NMPC)
# ---------------------------------------------------------------------------------------

_Obstacles: TypeAlias = Sequence[tuple[_ArrayLike, _ArrayLike, float] | DynamicObstacle | Any]
"""Obstacle estimates: ``(position (2,), velocity (2,), radius)`` tuples or objects with
``position``, ``velocity`` and ``radius`` attributes; entry ``d`` fills slot ``d``."""

_Trajectory: TypeAlias = tuple[_FloatArray, _FloatArray]
"""``(poses (K, 3), states (K, n, 6))``."""

@final
class Nmpc:
    """The online planner of one run: plans ``Th`` every call, warm-started from the last
    usable horizon. The state is the full formation ``pose (3,)`` + ``states (n, 6)``
    (hardware that measures only the robots derives the pose through the grasp,
    :func:`mmr.adapters.object_pose_from_robots`)."""

    def __new__(
        cls,
        scenario: Scenario,
        regions: FreeRegions,
        plan: GlobalPlan,
        pose: _ArrayLike | None = None,
        states: _ArrayLike | None = None,
    ) -> Nmpc:
        """Planner over the plan's path regions tracking its reference, from the initial
        formation (default: the plan's start node). Raises :class:`PlanningError` (kind
        ``unusable_plan``), :class:`FormationError` or :class:`SolverError`."""

    def step(
        self, pose: _ArrayLike, states: _ArrayLike, obstacles: _Obstacles | None = None, t: float = 0.0
    ) -> Horizon:
        """Plans one horizon at time ``t`` (s) from the measured ``pose (3,)`` + ``states
        (n, 6)``. Non-convergence is a :attr:`Horizon.status`. Releases the GIL."""

    def fallback_tail(
        self,
        previous: Horizon,
        t: float,
        pose: _ArrayLike,
        states: _ArrayLike,
        obstacles: _Obstacles | None = None,
        steps: int | None = None,
    ) -> _Trajectory | None:
        """The still-valid tail of ``previous`` from ``t``: ``steps + 1`` states (default
        ``execution_steps``) as ``(poses (steps+1, 3), states (steps+1, n, 6))``, or
        ``None`` (off its time grid, too short, the measured state is not its state at
        ``t``, or a predicted obstacle comes closer than ``d_safe,dyn`` to it): then
        :meth:`evade` (or :meth:`stop`) applies."""

    def stop(self, pose: _ArrayLike, states: _ArrayLike, steps: int | None = None) -> _Trajectory:
        """The controlled stop: the formation held for ``steps`` steps (zero controls)."""

    def evade(
        self,
        t: float,
        pose: _ArrayLike,
        states: _ArrayLike,
        obstacles: _Obstacles | None = None,
        steps: int | None = None,
        previous_velocity: tuple[float, float] | None = None,
        previous_move_s: float | None = None,
    ) -> Evasion:
        """The stop that still avoids, after a failed horizon at time ``t`` (s), from the
        measured ``pose (3,)`` + ``states (n, 6)``: hold still where no obstacle (predicted
        at constant velocity) comes within ``d_safe,dyn`` over ``Th``; else translate the
        whole formation rigidly (grasp, headings and arms held) at one velocity inside the
        base velocity box for ``steps`` steps (default ``execution_steps``), keeping the
        static clearance ``d_safe`` (or what it is now, where less) and preferring the
        current polygon and the free regions. Where a tail is valid too, execute the
        evasion instead when ``hold_slack_m < 0``; after executing it call
        :meth:`forget_plan`. ``previous_velocity``: the velocity of the evasion executed
        last while no plan has been executed since (m/s), kept where it is better or
        scores within a centimetre of the best (no switching between escapes of nearly
        equal worth); ``previous_move_s``: how long that escape still moves before it
        holds (s; its :attr:`Evasion.move_s` less the time executed of it), scored with
        that continuation too, so that a way out under way stays one (default:
        ``max(steps Tc, Te)``, a fresh escape's). Raises :class:`SolverError`
        (``non_finite_input``) for a non-finite state or estimate, :class:`InputError` for
        a non-finite ``previous_velocity`` or a ``previous_move_s`` that is not positive
        and finite."""

    def forget_plan(self) -> None:
        """Drops the last usable horizon as the warm start (after executing a stop or an
        evasion): the next horizon starts from the measured state held. The progress is
        kept."""

    def replan(self, pose: _ArrayLike, states: _ArrayLike, t: float) -> GlobalPlan:
        """Plans anew from the measured ``pose (3,)`` + ``states (n, 6)`` to the goal
        through the planner's regions (node 0 is that formation where all of it lies in a
        region with ``d_safe``, else the formation optimised at its object pose) and
        rebuilds the planner on it with its reference starting at time ``t`` (s): the new
        plan's reference at ``tau`` is tracked at ``t + tau``. The new plan becomes
        :attr:`plan`. Raises :class:`PlanningError` (``certificate`` set where no path is
        proven), :class:`FormationError` (``non_finite``, ``field`` naming the entry) or
        :class:`SolverError`, and then keeps the previous plan and planner. Releases the
        GIL."""

    def add_static_obstacle(self, vertices: _ArrayLike, pose: _ArrayLike, states: _ArrayLike, t: float) -> GlobalPlan:
        """A static convex obstacle appeared (``vertices (k, 2)``, m, either winding; a
        pallet dropped in an aisle): it joins the planner's static world, the free regions
        are decomposed anew in that world with the start at the measured ``pose (3,)`` +
        ``states (n, 6)``, and the planner plans anew from that formation as :meth:`replan`
        does, its reference starting at ``t`` (s). Returns the new plan; :attr:`regions`,
        :attr:`scenario` and the evasive stop's world are the new ones. Raises
        :class:`InputError` (argument ``vertices``) for a polygon that is not convex,
        leaves the bounds or has a degenerate area, :class:`RegionError`,
        :class:`PlanningError` or :class:`SolverError`, and then keeps the previous world,
        regions, plan and planner. Releases the GIL."""

    @property
    def regions(self) -> FreeRegions:
        """The free regions the planner plans in (those it was built with, or the last
        decomposed by :meth:`add_static_obstacle`)."""

    @property
    def scenario(self) -> Scenario:
        """The scenario the planner plans in: the one it was built with, its world holding
        the obstacles added by :meth:`add_static_obstacle`."""

    def holds(self, pose: _ArrayLike, states: _ArrayLike) -> bool:
        """Whether some polygon of the plan's chain from the current progress on holds the
        whole formation (base and object circles with ``d_safe``): ``False`` once it has
        left them (after an evasion), when a :meth:`replan` is due; ``False`` for a
        non-finite state."""

    @property
    def plan(self) -> GlobalPlan:
        """The global plan followed: the one given, or the last :meth:`replan`'s."""

    @property
    def reference_offset_s(self) -> float:
        """The reference is read at ``t - reference_offset_s`` (s): 0 at first, the time
        of the last :meth:`replan` after one, moved forward when a team that fell behind
        is re-timed."""

    @property
    def recovering(self) -> bool:
        """Whether the planner is recovering from falling behind its reference (since a
        re-timing the team has not entered its next polygon)."""

    @property
    def stalled_since(self) -> float | None:
        """Since when (s) every horizon has found the team stalled behind its reference,
        or ``None`` while it progresses (the simulation replans after two horizon lengths
        of it)."""

    @property
    def previous(self) -> Horizon | None:
        """The last usable horizon (the next warm start), or ``None``."""

    @property
    def n_robots(self) -> int:
        """Number of robots n."""

    @property
    def horizon_steps(self) -> int:
        """``N_h = Th / Tc``."""

    @property
    def execution_steps(self) -> int:
        """Steps executed per horizon, ``Te / Tc``."""

    @property
    def tc(self) -> float:
        """Discretisation / control step ``Tc`` (s)."""

    @property
    def te(self) -> float:
        """Execution time ``Te`` between replannings (s)."""

    @property
    def th(self) -> float:
        """Prediction horizon ``Th`` (s)."""

    @property
    def obstacle_slots(self) -> int:
        """Number of dynamic obstacle slots (the scenario's ``dynamic_obstacles``)."""

    @property
    def progress(self) -> int:
        """Progress index along the plan's path regions."""

    def grasp_residual(self, pose: _ArrayLike, states: _ArrayLike) -> float:
        """Max-norm grasp residual of ``pose (3,)`` + ``states (n, 6)`` (m / rad)."""

@final
class Horizon:
    """One horizon's solution, ``N = N_h`` steps of ``Tc``; ``len(horizon)`` is N."""

    @property
    def status(self) -> str:
        """``"converged"``, ``"feasible"`` (usable, suboptimal) or ``"failed"`` (follow the
        fallback)."""

    @property
    def usable(self) -> bool:
        """Whether the plan may be executed (``status != "failed"``)."""

    @property
    def solver_status(self) -> str:
        """The status of the solve whose plan this is (of ``method``), in snake case:
        ``"converged"``, ``"max_iterations"``, ``"locally_infeasible"``,
        ``"line_search_failed"``, ``"step_too_small"``, ``"qp_failed"``,
        ``"no_feasibility_progress"`` or ``"hessian_regularization_failed"``."""

    @property
    def method(self) -> str:
        """The method whose solve gave the plan: ``"interior_point"`` or ``"sqp"``."""

    @property
    def t0(self) -> float:
        """Start time of the horizon (s)."""

    @property
    def t(self) -> _FloatArray:
        """State times ``t0 + k Tc``, shape (N+1,) (s)."""

    @property
    def poses(self) -> _FloatArray:
        """Planned object poses, shape (N+1, 3)."""

    @property
    def states(self) -> _FloatArray:
        """Planned robot states, shape (N+1, n, 6)."""

    @property
    def controls(self) -> _FloatArray:
        """Planned inputs, shape (N, n, 6), rows ``[vx, vy, omega, q1dot, q2dot, q3dot]``
        (world-frame base velocities), constant on ``[t_k, t_k + Tc)``."""

    @property
    def regions(self) -> list[int]:
        """Path-region index constraining each step 1..N."""

    @property
    def newton_iterations(self) -> int:
        """Newton iterations of the interior-point method over the horizon's solves."""

    @property
    def sqp_iterations(self) -> int:
        """SQP iterations over the horizon's solves."""

    @property
    def qp_solves(self) -> int:
        """QP subproblems the SQP solved."""

    @property
    def qp_iterations(self) -> int:
        """Interior-point iterations of the QP solver over the SQP's QPs."""

    @property
    def factorisations(self) -> int:
        """Factorisations, ``newton_iterations + qp_iterations``: what the solve time is made of."""

    @property
    def sqp_fallback(self) -> bool:
        """Whether the SQP solved the horizon under ``nlp_solver: interior_point``: the
        interior-point method did not converge (the counters and ``solve_s`` then cover
        both solves); not where it ended infeasible before a first hold-back retry
        (``switches_held``), which follows without the SQP."""

    @property
    def sqp_from_interior_point(self) -> bool:
        """With ``sqp_fallback``: whether the SQP started from the interior point's last
        iterate (it was feasible) rather than from the warm start."""

    @property
    def switches_held(self) -> bool:
        """Whether the horizon failed where it asked for a new polygon and was solved again
        with the previous plan's polygons (``iterations`` and ``solve_s`` cover both)."""

    @property
    def switches_straddled(self) -> bool:
        """Whether a switching step could not hold the formation in the intersection of both
        polygons and the plan solved with every step in its own polygon was kept, its motion
        across each switch checked clear of the obstacles."""

    @property
    def switches_at_steps_only(self) -> bool:
        """Whether a switch was kept with ``d_safe`` at the steps only: solved with every step
        in its own polygon, a circle's motion across it leaves both polygons, and no hold-back
        was possible."""

    @property
    def rti_converged(self) -> bool:
        """``rti`` mode: whether the single iteration was not executable (infeasible in its
        first steps, or an executed input beyond its limit by more than 0.1 %) and the
        horizon was solved in full instead."""

    @property
    def executed_fraction(self) -> float:
        """The smallest fraction to which an executed step of the plan was shortened so that
        its inputs lie within the input limits (1 where none was): the executed inputs
        (``controls[:execution_steps]``) are within the limits by construction."""

    @property
    def active_constraints(self) -> int:
        """Constraints of the plan at their bound within 1e-4 (m, rad, m/s or rad/s): the
        horizon's contacts."""

    @property
    def active_set_changes(self) -> int:
        """Constraints whose activity (within 1e-4) differs between the warm start and the
        plan: the change of the active set the solve had to find."""

    @property
    def solve_s(self) -> float:
        """Wall time of the horizon's solves (s)."""

    @property
    def infeasibility(self) -> float:
        """Final constraint violation (max-norm); in ``rti`` mode over the first
        ``max_failed_horizons`` steps (what a fallback may execute)."""

    @property
    def objective(self) -> float:
        """Final objective value."""

    def __len__(self) -> int: ...

@final
class Evasion:
    """The stop that still avoids (:meth:`Nmpc.evade`): the formation held still or
    translated rigidly away from the moving obstacles, K steps of ``Tc``;
    ``len(evasion)`` is K."""

    @property
    def t0(self) -> float:
        """Start time (s)."""

    @property
    def t(self) -> _FloatArray:
        """State times ``t0 + k Tc``, shape (K+1,) (s)."""

    @property
    def poses(self) -> _FloatArray:
        """Object poses, shape (K+1, 3)."""

    @property
    def states(self) -> _FloatArray:
        """Robot states, shape (K+1, n, 6)."""

    @property
    def controls(self) -> _FloatArray:
        """Inputs, shape (K, n, 6), rows ``[vx, vy, 0, 0, 0, 0]`` (every base at
        :attr:`velocity`, world frame, m/s)."""

    @property
    def velocity(self) -> _FloatArray:
        """Common velocity ``[vx, vy]`` of the object and every base, shape (2,) (m/s,
        world frame); zero: hold still."""

    @property
    def evading(self) -> bool:
        """Whether the formation moves (the simulation's ``executed: "evade"`` rather than
        ``"stop"``)."""

    @property
    def dynamic_slack_m(self) -> float:
        """Smallest predicted clearance beyond ``d_safe,dyn`` of any formation circle to
        any obstacle over ``Th``, obstacles at constant velocity, the formation keeping
        :attr:`velocity` (m; negative: closer than ``d_safe,dyn``; ``inf`` without
        obstacles)."""

    @property
    def hold_slack_m(self) -> float:
        """The same for holding still (m): negative where something approaches within
        ``Th``."""

    @property
    def way_out_slack_m(self) -> float:
        """The largest slack beyond ``d_safe,dyn`` for ever of any escape, holding still
        included (m): non-negative where a way out exists (a translation within the
        limits and the static clearances, moving on for up to three ``Te`` or until the
        static world stops it, then holding, that keeps ``d_safe,dyn`` from every obstacle
        predicted at constant velocity for all time)."""

    @property
    def ever_slack_m(self) -> float:
        """The same for the chosen motion (m): non-negative where it is a way out."""

    @property
    def move_s(self) -> float:
        """How long the chosen motion moves before it holds in the continuation that
        gives :attr:`ever_slack_m` (s; 0 for holding still): after executing part of it,
        pass the rest as the next :meth:`Nmpc.evade`'s ``previous_move_s``."""

    def __len__(self) -> int: ...

# ---------------------------------------------------------------------------------------
# Random worlds
# ---------------------------------------------------------------------------------------

def generate_world(seed: int, world_class: dict[str, Any] | None = None) -> GeneratedWorld:
    """Draws the random world of ``seed`` (what ``mmr world SEED`` writes) from a class of
    worlds (``world_class``: a dict of the fields of ``mmr campaign --class``, missing ones
    at their defaults; ``None``: the default class). The same seed and class always give the
    same world. Raises :class:`InputError` naming ``seed`` or the field of ``world_class``
    (``world_class.door_width_m``). Releases the GIL."""

def world_class(world_class: dict[str, Any] | None = None) -> dict[str, Any]:
    """The class ``world_class`` (as for :func:`generate_world`) with every default filled
    in, validated (:class:`InputError` naming the field of a bad one)."""

@final
class GeneratedWorld:
    """A random world: its seed, its scenario and whether a route for the team provably
    exists (the path certificate, computed independently of the planner)."""

    @property
    def seed(self) -> int:
        """The seed it was drawn from."""

    @property
    def scenario(self) -> Scenario:
        """The scenario (validated)."""

    @property
    def certificate_kind(self) -> str:
        """``"exists"``, ``"blocked"`` or ``"unknown"``."""

    @property
    def certificate(self) -> dict[str, Any]:
        """The certificate: ``kind`` and its figures (``disc_radius_m`` and ``path`` for
        ``exists``; ``gap_width_m`` and ``formation_width_m`` for ``blocked``; and
        ``disc_radius_m`` too for ``unknown``)."""

# ---------------------------------------------------------------------------------------
# Closed-loop simulation
# ---------------------------------------------------------------------------------------

def simulate(scenario: Scenario, regions: FreeRegions, plan: GlobalPlan) -> Simulation:
    """Runs the closed loop from the plan's start formation. A planning failure is an
    :attr:`Simulation.outcome`. Releases the GIL."""

def run(scenario: Scenario) -> Simulation:
    """Decompose, plan and simulate, as ``mmr run`` does (its run.json holds the same
    log). Releases the GIL."""

def render(
    run: Simulation | dict[str, Any] | str | os.PathLike[str], out_dir: str | os.PathLike[str], *, gif: bool = True
) -> list[pathlib.Path]:
    """The figures of ``mmr render`` (snapshots, plots, ``run.gif`` unless ``gif=False``,
    ``viewer.html``) of a :class:`Simulation`, of run.json / plan.json data (a dict, e.g.
    :meth:`mmr.adapters.RunLog.to_run_dict`) or of a run.json / plan.json file, written
    into ``out_dir`` (created if missing); returns the files written. Raises
    :class:`InputError` (argument ``run``) for data or a file that is not a valid run or plan,
    :class:`OSError` when a file cannot be written. Releases the GIL."""

def write_mcap(run: Simulation | dict[str, Any] | str | os.PathLike[str], path: str | os.PathLike[str]) -> None:
    """The run as an MCAP file at ``path`` for Foxglove: ``/mmr/world`` (obstacles,
    regions, plan, reference; ``foxglove.SceneUpdate``, once), ``/mmr/team`` and
    ``/mmr/dynamic_obstacles`` (``foxglove.SceneUpdate`` per step, the obstacles with their
    constant-velocity prediction over the horizon), ``/mmr/object_pose``
    (``foxglove.PoseInFrame``), ``/mmr/base_poses`` (``foxglove.PosesInFrame``),
    ``/mmr/margins`` (``mmr.Margins``: ``t_s``, ``static_margin_m``, ``dynamic_margin_m``,
    ``grasp_error_m``) and ``/mmr/horizons`` (``mmr.Horizon``, one per solve), JSON
    messages at the simulated time, frame ``map``. ``run`` is a :class:`Simulation`,
    run.json data (a dict, e.g. :meth:`mmr.adapters.RunLog.to_run_dict`) or a run.json
    file. Raises :class:`InputError` (argument ``run``) for input that is not a valid run,
    :class:`OSError` when the file cannot be written. Releases the GIL."""

@final
class Simulation:
    """The log of a closed-loop run, one row per ``Tc`` instant (T rows; the last holds
    the final state with zero controls). ``len(simulation)`` is T."""

    @staticmethod
    def compute(scenario: Scenario, regions: FreeRegions, plan: GlobalPlan) -> Simulation:
        """Same as :func:`simulate`."""

    @property
    def outcome(self) -> str:
        """``"reached_goal"``, ``"collision"``, ``"stopped"`` or ``"timeout"``."""

    @property
    def t(self) -> _FloatArray:
        """Times (s), shape (T,)."""

    @property
    def poses(self) -> _FloatArray:
        """Object poses, shape (T, 3)."""

    @property
    def states(self) -> _FloatArray:
        """Robot states, shape (T, n, 6)."""

    @property
    def controls(self) -> _FloatArray:
        """Inputs applied on ``[t, t + Tc)``, shape (T, n, 6) (world frame; last row 0)."""

    @property
    def dynamic_obstacles(self) -> _FloatArray:
        """True dynamic obstacles ``[x, y, r]``, shape (T, m, 3)."""

    @property
    def static_margins(self) -> _FloatArray:
        """Smallest real-shape distance to static obstacles and bounds over ``[t, t + Tc]``,
        shape (T,) (m)."""

    @property
    def dynamic_margins(self) -> _FloatArray:
        """Smallest real-shape distance to dynamic obstacles, shape (T,) (m; inf without)."""

    @property
    def grasp_residuals(self) -> _FloatArray:
        """Max-norm grasp residual at each ``t``, shape (T,)."""

    @property
    def horizons(self) -> list[dict[str, Any]]:
        """One dict per horizon, the ``horizons`` of run.json with the same fields (``t``,
        ``solve_s``, the iteration counts, the switch flags, ``status``, ``executed``,
        ``regions`` and the others: docs/reference.md, run.json)."""

    @property
    def replans(self) -> list[dict[str, Any]]:
        """One dict per replanning from where the team was, in time order: ``t`` (s),
        ``reason`` (``left_polygons``/``failed_horizons``/``stalled``/``obstacle_appeared``), ``path_length_m``
        (m, ``None`` where planning failed), ``error`` (why, or ``None``): run.json's
        ``replans``."""

    @property
    def summary(self) -> dict[str, Any]:
        """The run's figures (run.json's ``summary``)."""

    @property
    def n_robots(self) -> int:
        """Number of robots n."""

    def to_dict(self) -> dict[str, Any]:
        """What the CLI's run.json holds: ``format``, ``scenario``, ``static_obstacles``,
        ``regions``, ``plan``, ``reference``, ``steps``, ``horizons``, ``replans``,
        ``outcome``, ``summary`` (``mmr render`` reads it written as JSON)."""

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the run as run.json at ``path`` (what ``mmr run`` writes)."""

    def __len__(self) -> int: ...

# ---------------------------------------------------------------------------------------
# State estimation and formation feedback on real robots
# ---------------------------------------------------------------------------------------

@final
class FormationEstimator:
    """The state estimator of a team: a Kalman filter bank of the robots' states
    ``(n, 6)`` over command-delay hypotheses, with the commanded world-frame rates as the
    process model, and the weighted least-squares projection of an estimate onto the
    grasp constraints (Gauss-Newton in the NMPC's grasp-reduced coordinates
    ``Z = [p_x, p_y, psi, q_11, q_12, q_13, ...]``)."""

    def __new__(
        cls,
        scenario: Scenario,
        measurement_std: _ArrayLike,
        process_std: _ArrayLike,
        delays: Sequence[float] = ...,
        forgetting: float = 0.99,
    ) -> FormationEstimator:
        """``measurement_std (6,)`` and ``process_std (6,)`` (per square-root second) of
        a robot row (m, rad; each ``> 0``); ``delays``: the command-delay hypotheses (s,
        default ``[0.0]``); ``forgetting``: the per-measurement discount of their scores."""

    @property
    def n_robots(self) -> int:
        """Number of robots n."""

    @property
    def initialised(self) -> bool:
        """Whether a measurement has been fused."""

    @property
    def delay(self) -> float:
        """The measured command delay (s): the hypothesis whose measurements surprised it
        least. ``SolverError`` (kind ``not_initialised``) before the first measurement."""

    @property
    def time(self) -> float:
        """The time of the last fused measurement (s)."""

    def measure(self, t: float, states: _ArrayLike) -> None:
        """Fuses the measured states ``(n, 6)`` taken at time ``t`` (s)."""

    def command(self, t: float, rates: _ArrayLike, immediate: bool = False) -> None:
        """Records the world-frame rates ``(n, 6)`` sent at ``t`` (s), held until the next
        command; ``immediate``: a stop (effective at once, cancelling those in flight)."""

    def steady_state_variance(self, dt: float, ahead: float) -> _FloatArray:
        """The variance row ``(6,)`` (m^2, rad^2) the filter settles to when measured every
        ``dt`` seconds (> 0), predicted ``ahead`` seconds (>= 0) past a measurement: the
        part of a variance above it is what more measurements would still resolve."""

    def predict(self, t: float) -> tuple[_FloatArray, _FloatArray]:
        """The states predicted at ``t`` (s) with the commands already sent:
        ``(mean (n, 6), variance (n, 6))``."""

    def project(
        self, states: _ArrayLike, std: _ArrayLike, z0: Sequence[float] | None = None
    ) -> tuple[_FloatArray, _FloatArray, _FloatArray]:
        """The most likely grasp-consistent formation given ``states (n, 6)`` with
        standard deviations ``std`` ((6,) or (n, 6)): ``(pose (3,), states (n, 6),
        covariance of Z (3 + 3n, 3 + 3n))``; the states hold the grasp exactly."""

    def estimate(self, t: float) -> tuple[_FloatArray, _FloatArray, _FloatArray]:
        """The prediction at ``t`` (s) projected onto the grasp constraints, as
        :meth:`project`."""

def feedback_rates(
    feedforward: _ArrayLike,
    target: _ArrayLike,
    predicted: _ArrayLike,
    deadband: _ArrayLike,
    tau: float,
    lower: _ArrayLike,
    upper: _ArrayLike,
) -> _FloatArray:
    """``feedforward + shrink(target - predicted) / tau`` clipped to ``[lower, upper]``
    (rows ``(n, 6)``, limits ``(6,)``; angle differences wrapped), ``shrink(e) = sign(e)
    max(|e| - deadband, 0)`` (``deadband`` (6,) or (n, 6), each ``>= 0``, e.g. twice the
    estimate's standard deviation): within the limits, and with ``tau`` no shorter than
    the control period it never overshoots the target."""

def collision_margins(scenario: Scenario, pose: _ArrayLike, states: _ArrayLike, t: float) -> tuple[float, float]:
    """Smallest distances (m) of the formation's real shapes at scenario time ``t`` (s):
    ``(static_m, dynamic_m)`` to the static obstacles and world bounds, and to the
    dynamic obstacles (infinite without any); ``<= 0`` is a collision."""

@final
class ObstacleFilter:
    """A constant-velocity Kalman filter of moving obstacles from their positions only
    (per axis ``[p, v]``, white-noise acceleration)."""

    def __new__(
        cls, position_std: float, acceleration_std: float = 0.05, initial_speed_std: float = 1.0
    ) -> ObstacleFilter:
        """Position noise (m), acceleration noise (m/s^1.5), prior velocity deviation of
        a new obstacle (m/s); each ``> 0``."""

    def measure(self, t: float, positions: _ArrayLike) -> None:
        """Fuses the measured centres ``(m, 2)`` (same obstacles, same order) taken at ``t`` (s)."""

    def estimates(self) -> tuple[_FloatArray, _FloatArray, _FloatArray, _FloatArray]:
        """``(positions (m, 2), velocities (m, 2), position_std (m,), velocity_std (m,))``
        at the last measurement."""
