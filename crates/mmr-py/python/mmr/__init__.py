"""mmr: kinodynamic motion planning for teams of mobile manipulators carrying one object.

A thin layer over the Rust core (the native module ``mmr._mmr``): every class mirrors one
core type. Arrays are numpy float64, shapes are documented in ``_mmr.pyi``:

* points ``(N, 2)``; poses ``(3,)`` as ``[x, y, psi]``;
* polygons ``A (m, 2)``, ``b (m,)``, vertices ``(k, 2)``;
* formation configurations ``pose (3,)`` + ``states (n, 6)`` rows ``[x, y, phi, q1, q2, q3]``.

Errors derive from :class:`MmrError`; bad argument shapes raise :class:`ValueError`.
"""

from ._mmr import (
    DynamicObstacle,
    Ellipse,
    FormationError,
    FormationModel,
    FreeRegion,
    FreeRegions,
    GlobalPlan,
    MmrError,
    ObstacleEdge,
    PlanNode,
    PlanningError,
    Reference,
    RegionError,
    Scenario,
    ScenarioError,
    SolverError,
    TargetedSeed,
    __version__,
    decompose,
    plan,
)

__all__ = [
    "DynamicObstacle",
    "Ellipse",
    "FormationError",
    "FormationModel",
    "FreeRegion",
    "FreeRegions",
    "GlobalPlan",
    "MmrError",
    "ObstacleEdge",
    "PlanNode",
    "PlanningError",
    "Reference",
    "RegionError",
    "Scenario",
    "ScenarioError",
    "SolverError",
    "TargetedSeed",
    "__version__",
    "decompose",
    "plan",
]
