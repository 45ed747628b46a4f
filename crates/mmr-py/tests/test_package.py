"""The package surface: exports, docstrings, and the stubs checked by mypy.stubtest."""

import importlib.util
import inspect
import os
import subprocess
import sys
from pathlib import Path

import mmr
import mmr._mmr


def test_exports() -> None:
    assert sorted(mmr.__all__) == sorted(mmr._mmr.__all__)
    for name in mmr.__all__:
        assert getattr(mmr, name) is getattr(mmr._mmr, name)
    assert mmr.__version__ and mmr.__version__[0].isdigit()


def test_everything_public_has_a_docstring() -> None:
    missing = []
    for name in mmr.__all__:
        obj = getattr(mmr, name)
        if name.startswith("__"):
            continue
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for member, value in vars(obj).items():
                if not member.startswith("_") and not (getattr(value, "__doc__", None) or "").strip():
                    missing.append(f"{name}.{member}")
    assert missing == []


def test_package_is_typed() -> None:
    package = Path(mmr.__file__).parent
    assert (package / "py.typed").exists()
    assert (package / "_mmr.pyi").exists()


def run_mypy_tool(args: list[str], cwd: Path, cache: Path) -> None:
    env = {**os.environ, "MYPY_CACHE_DIR": str(cache)}
    result = subprocess.run(
        [sys.executable, "-m", *args], cwd=cwd, env=env, capture_output=True, text=True, check=False
    )
    assert result.returncode == 0, result.stdout + result.stderr


def test_stubs_match_the_native_module(tmp_path: Path) -> None:
    # From a scratch directory, so that the installed package (not a source tree) is
    # checked against its stubs.
    args = ["mypy.stubtest", "mmr", "--mypy-config-file", os.devnull]
    if importlib.util.find_spec("rclpy") is None:
        # mmr.adapters.ros2 cannot be imported without the optional ROS 2 wheels
        allowlist = tmp_path / "allowlist.txt"
        allowlist.write_text("mmr.adapters.ros2\nmmr.adapters.ros2.*\n")
        args += ["--allowlist", str(allowlist), "--ignore-unused-allowlist"]
    run_mypy_tool(args, tmp_path, tmp_path / "cache")


def test_tests_type_check_against_the_stubs(tmp_path: Path) -> None:
    # The stubs are usable: these tests type-check under --strict.
    tests = Path(__file__).resolve().parent
    run_mypy_tool(["mypy", "--strict", "--config-file", os.devnull, str(tests)], tests, tmp_path / "cache")
