"""Hostile calls from Python: every class of bad input of the package's issue list raises a
typed ``mmr`` exception naming the argument or field (never a ``PanicException``, an
abort, a bare ``OverflowError`` or a silently dropped value), and hypothesis drives the
online planner's and the scenario loader's arguments with arbitrary values.

``MMR_FUZZ_EXAMPLES`` sets hypothesis' examples per property (default 60, the share of
``scripts/test``; ``benches/fuzz.sh`` runs more)."""

import math
import os
import time

import mmr
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

EXAMPLES = int(os.environ.get("MMR_FUZZ_EXAMPLES", "60"))
FUZZ = settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

WORLD = """\
world:
  bounds: [0, 0, 10, 10]
  obstacles:
    - [[4, 4], [6, 4], [6, 6], [4, 6]]
task:
  start: [1.5, 1.5, 0]
  goal: [8.5, 8.5, 0]
dynamic_obstacles:
  - {position: [8, 2], velocity: [0, 0.05], radius: 0.2}
"""


@pytest.fixture(scope="module")
def world() -> tuple[mmr.Scenario, mmr.FreeRegions, mmr.GlobalPlan, mmr.Nmpc]:
    scenario = mmr.Scenario.from_yaml(WORLD)
    regions = mmr.decompose(scenario)
    plan = mmr.plan(scenario, regions)
    return scenario, regions, plan, mmr.Nmpc(scenario, regions, plan)


def start(plan: mmr.GlobalPlan) -> tuple[np.ndarray, np.ndarray]:
    node = plan.nodes[0]
    return node.pose, node.states


def test_input_error_is_an_mmr_error_and_a_value_error() -> None:
    assert issubclass(mmr.InputError, mmr.MmrError) and issubclass(mmr.InputError, ValueError)
    assert mmr.InputError.argument is None and mmr.InputError.__module__ == "mmr"


def test_counts_are_bounded_before_allocating(world) -> None:  # type: ignore[no-untyped-def]
    _, _, plan, nmpc = world
    pose, states = start(plan)
    for steps in (10**12, 10**30, -1, 2.5, "3", True):
        with pytest.raises(mmr.InputError) as info:
            nmpc.stop(pose, states, steps=steps)
        assert info.value.argument == "steps" and "steps" in str(info.value), info.value
    previous = nmpc.step(pose, states, [], t=0.0)
    with pytest.raises(mmr.InputError) as info:
        nmpc.fallback_tail(previous, 0.0, pose, states, steps=-1)
    assert info.value.argument == "steps" and "-1" in str(info.value)
    with pytest.raises(mmr.InputError) as info:
        nmpc.evade(0.0, pose, states, steps=10**9)
    assert info.value.argument == "steps" and "1000000000" in str(info.value)
    assert len(nmpc.stop(pose, states, steps=3)[0]) == 4


def test_times_and_tolerances_are_checked(world) -> None:  # type: ignore[no-untyped-def]
    scenario, regions, plan, _ = world
    nmpc = mmr.Nmpc(scenario, regions, plan)
    pose, states = start(plan)
    for t in (math.nan, math.inf):
        with pytest.raises(mmr.InputError) as info:
            nmpc.step(pose, states, [], t=t)
        assert info.value.argument == "t" and "finite" in str(info.value)
    nmpc.step(pose, states, [], t=2.0)
    with pytest.raises(mmr.InputError) as info:
        nmpc.step(pose, states, [], t=1.0)
    assert info.value.argument == "t" and "backwards" in str(info.value)
    model = mmr.FormationModel(scenario)
    for tolerance in (math.nan, -1.0):
        with pytest.raises(mmr.InputError) as info:
            model.check_grasp(pose, states, tolerance)
        assert info.value.argument == "tolerance"
        with pytest.raises(mmr.InputError):
            regions.containing(scenario.start[:2], tolerance)


def test_obstacles_are_never_dropped(world) -> None:  # type: ignore[no-untyped-def]
    scenario, regions, plan, _ = world
    nmpc = mmr.Nmpc(scenario, regions, plan)
    pose, states = start(plan)
    obstacle = ((8.0, 2.0), (0.0, 0.05), 0.2)
    assert nmpc.obstacle_slots == 1
    with pytest.raises(mmr.InputError) as info:
        nmpc.step(pose, states, [obstacle, ((3.0, 3.0), (0.0, 0.0), 0.3)], t=0.0)
    assert info.value.argument == "obstacles" and "2 obstacle estimates for 1 slots" in str(info.value)
    for bad, argument in (
        (((8.0, 2.0), (0.0, 0.05), -0.2), "obstacles[0].radius"),
        (((8.0, 2.0), (0.0, 0.05), 50.0), "obstacles[0].radius"),
        (((1e308, 2.0), (0.0, 0.05), 0.2), "obstacles[0].position[0]"),
    ):
        with pytest.raises(mmr.InputError) as info:
            nmpc.step(pose, states, [bad], t=0.0)
        assert info.value.argument == argument, info.value


def test_arm_links_are_checked() -> None:
    for kwargs, argument in (
        ({"upper_arm": -0.1}, "upper_arm"),
        ({"forearm": math.nan}, "forearm"),
        ({"gripper": 1e9}, "gripper"),
        ({"wrist_roll_fixed": math.inf}, "wrist_roll_fixed"),
    ):
        with pytest.raises(mmr.InputError) as info:
            mmr.ArmModel(**kwargs)
        assert info.value.argument == argument


def test_regions_and_plans_carry_their_scenario(world) -> None:  # type: ignore[no-untyped-def]
    scenario, regions, plan, _ = world
    other = mmr.Scenario.from_yaml(
        WORLD.replace("[[4, 4], [6, 4], [6, 6], [4, 6]]", "[[3, 6], [7, 6], [7, 7], [3, 7]]")
    )
    for call, field in (
        (lambda: mmr.Nmpc(other, regions, plan), "regions"),
        (lambda: mmr.simulate(other, regions, plan), "regions"),
        (lambda: mmr.plan(other, regions), "regions"),
        (lambda: mmr.Nmpc(other, mmr.decompose(other), plan), "plan"),
    ):
        with pytest.raises(mmr.ScenarioError) as info:
            call()
        assert info.value.kind == "mismatch" and info.value.field == field


def test_a_dynamic_obstacle_on_the_start_is_refused() -> None:
    scenario = mmr.Scenario.from_yaml(WORLD.replace("position: [8, 2]", "position: [1.6, 1.5]"))
    regions = mmr.decompose(scenario)
    with pytest.raises(mmr.ScenarioError) as info:
        mmr.simulate(scenario, regions, mmr.plan(scenario, regions))
    assert info.value.field == "dynamic_obstacles[0]" and "overlaps the start formation" in str(info.value)


@pytest.mark.parametrize(
    "setting, field",
    [
        ("nmpc:\n  horizon_s: 1e308\n", "nmpc.horizon_s"),
        ("planner:\n  step_s: 1e-320\n", "planner.step_s"),
        ("planner:\n  operating_speed_mps: 1e-320\n", "planner.operating_speed_mps"),
        ("regions:\n  coverage_samples: 1000000000\n", "regions.coverage_samples"),
        ("planner:\n  d_safe_m: 1e-320\n", "planner.d_safe_m"),
        ("nmpc:\n  max_failed_horizons: 1.5\n", "nmpc.max_failed_horizons"),
    ],
)
def test_scenario_values_out_of_range(setting: str, field: str) -> None:
    started = time.monotonic()
    with pytest.raises(mmr.ScenarioError) as info:
        mmr.Scenario.from_yaml(WORLD + setting)
    assert time.monotonic() - started < 10
    assert info.value.field == field, info.value
    assert "u64" not in str(info.value) and "usize" not in str(info.value)


numbers = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(min_value=-(10**30), max_value=10**30))


@FUZZ
@given(
    t=st.floats(allow_nan=True, allow_infinity=True),
    steps=st.one_of(st.none(), st.integers(min_value=-(10**20), max_value=10**20)),
    radius=numbers,
    position=st.tuples(numbers, numbers),
    count=st.integers(min_value=0, max_value=4),
    offset=st.floats(min_value=-1e6, max_value=1e6, allow_nan=False),
)
def test_fuzz_the_online_planner(world, t, steps, radius, position, count, offset) -> None:  # type: ignore[no-untyped-def]
    """Arbitrary times, counts, obstacle estimates and poses: an answer or an MmrError."""
    scenario, regions, plan, _ = world
    nmpc = mmr.Nmpc(scenario, regions, plan)
    pose, states = start(plan)
    obstacles = [(position, (0.0, 0.0), radius)] * count
    shifted = pose + np.array([offset, 0.0, 0.0])
    started = time.monotonic()
    for call in (
        lambda: nmpc.step(shifted, states, obstacles, t=t),
        lambda: nmpc.stop(pose, states, steps=steps),
        lambda: nmpc.evade(t, pose, states, obstacles, steps=steps),
        lambda: nmpc.holds(shifted, states),
    ):
        try:
            call()
        except mmr.MmrError:
            pass
    assert time.monotonic() - started < 10


FIELDS = [
    "planner.step_s",
    "planner.d_safe_m",
    "planner.operating_speed_mps",
    "nmpc.horizon_s",
    "nmpc.execution_s",
    "nmpc.weight_terminal",
    "regions.coverage_samples",
    "regions.coverage_target",
    "task.goal_tolerance_m",
    "team.self_collision_margin_m",
]


@FUZZ
@given(
    field=st.sampled_from(FIELDS),
    value=st.one_of(
        numbers, st.text(alphabet=st.characters(whitelist_categories=("L", "N")), max_size=5), st.booleans(), st.none()
    ),
)
def test_fuzz_the_scenario_loader(field: str, value: object) -> None:
    """One setting set to anything: a scenario, or a ScenarioError naming that field."""
    section, key = field.split(".")
    text = repr(value) if not isinstance(value, str) else '"' + value.replace("\\", "").replace('"', "") + '"'
    if isinstance(value, float) and math.isnan(value):
        text = ".nan"
    elif isinstance(value, float) and math.isinf(value):
        text = ".inf" if value > 0 else "-.inf"
    elif value is None:
        text = "null"
    elif isinstance(value, bool):
        text = "true" if value else "false"
    body = (
        WORLD.replace("  goal: [8.5, 8.5, 0]\n", f"  goal: [8.5, 8.5, 0]\n  {key}: {text}\n")
        if section == "task"
        else WORLD + f"{section}:\n  {key}: {text}\n"
    )
    started = time.monotonic()
    try:
        mmr.Scenario.from_yaml(body)
    except mmr.ScenarioError as e:
        # the field itself, one of its section, or (a rule between two fields, such as
        # nmpc.execution_s being a multiple of planner.step_s) a field whose message names it
        assert e.field is not None and (e.field == field or e.field.startswith(section) or field in str(e)), (
            field,
            text,
            e,
        )
    assert time.monotonic() - started < 10
