"""The example scenarios of the repository (``scenarios/`` there), shipped with the package.

>>> import mmr
>>> scenario = mmr.Scenario.from_file(mmr.scenarios.path("case1"))

``names()`` lists them (``"case1"``, ``"scaling/n4"``, ...); ``path(name)`` is the file,
so that a snippet works from any working directory.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["names", "path"]

_ROOT = Path(__file__).resolve().parent / "data"


def names() -> list[str]:
    """The shipped scenarios, sorted: file paths below the scenario folder without ``.yaml``."""
    return sorted(p.relative_to(_ROOT).with_suffix("").as_posix() for p in _ROOT.rglob("*.yaml"))


def path(name: str) -> Path:
    """The file of the shipped scenario ``name`` (``"case1"`` or ``"case1.yaml"``).

    Raises ``mmr.InputError`` (argument ``name``) for a name that is not shipped.
    """
    stem = name.removesuffix(".yaml")
    if stem in names():
        return _ROOT / f"{stem}.yaml"
    from .._mmr import InputError

    error = InputError(f"argument `name`: no shipped scenario {name!r} (shipped: {', '.join(names())})")
    error.kind = "invalid_argument"
    error.argument = "name"
    raise error
