"""mmr: kinodynamic motion planning for teams of mobile manipulators carrying one object.

A thin layer over the Rust core (the native module ``mmr._mmr``): every class mirrors one
core type. Arrays are numpy float64, shapes are documented in ``_mmr.pyi``:

* points ``(N, 2)``; poses ``(3,)`` as ``[x, y, psi]``;
* polygons ``A (m, 2)``, ``b (m,)``, vertices ``(k, 2)``;
* formation configurations ``pose (3,)`` + ``states (n, 6)`` rows ``[x, y, phi, q1, q2, q3]``;
* trajectories ``t (T,)``, ``poses (T, 3)``, ``states (T, n, 6)``, ``controls (T, n, 6)``
  rows ``[vx, vy, omega, q1dot, q2dot, q3dot]`` (world-frame base velocities).

The online planner is :class:`Nmpc` (one :class:`Horizon` per ``step``; after a failed
horizon ``fallback_tail`` or the :class:`Evasion` of ``evade``; ``replan`` from where the
team is), the closed-loop simulation :func:`run` / :func:`simulate` (a :class:`Simulation`
log); many runs at once on any ``concurrent.futures`` executor (a process pool, Dask,
Ray) in :mod:`mmr.batch`, over scenarios or the random worlds of :func:`generate_world`;
hardware adapters and the receding-horizon runner live in :mod:`mmr.adapters`, with the
state estimation of real robots (:class:`FormationEstimator`, :func:`feedback_rates`) and
the true-state check :func:`collision_margins`.

Errors derive from :class:`MmrError`; bad arguments (shapes, ranges, counts, NaN times)
raise :class:`InputError`, which is also a :class:`ValueError`.
"""

from . import batch as batch
from . import scenarios as scenarios
from ._mmr import (
    DEFAULT_EE_HEIGHT_M,
    ArmModel,
    DiscRoute,
    DynamicObstacle,
    Ellipse,
    Evasion,
    FormationError,
    FormationEstimator,
    FormationModel,
    FreeRegion,
    FreeRegions,
    GeneratedWorld,
    GlobalPlan,
    Horizon,
    InputError,
    MmrError,
    Nmpc,
    NoPathCertificate,
    ObstacleEdge,
    ObstacleFilter,
    PlanningError,
    PlanNode,
    Reference,
    RegionError,
    Scenario,
    ScenarioError,
    Simulation,
    SolverError,
    TargetedSeed,
    __version__,
    collision_margins,
    decompose,
    feedback_rates,
    generate_world,
    load_plan,
    load_regions,
    plan,
    render,
    run,
    simulate,
    world_class,
    write_mcap,
)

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
    "InputError",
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
    "run",
    "simulate",
    "write_mcap",
    "world_class",
    "__version__",
]
