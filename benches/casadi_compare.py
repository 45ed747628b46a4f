#!/usr/bin/env python3
"""mmr's NMPC horizon problem (Eqn. lo) solved independently by CasADi + IPOPT.

Reads an export of ``mmr run SCENARIO --out DIR --export-horizons`` (``DIR/horizons.json``,
format ``mmr-horizons/2``, documented in ``crates/mmr-core/src/nmpc/export.rs``), solves
every horizon problem with IPOPT from the warm start mmr used, and compares wall time and
optimum with mmr's own solution stored in the file.

Usage::

    python benches/casadi_compare.py DIR/horizons.json [--limit N] [--json OUT]

Requirements: ``benches/requirements-casadi.txt`` (CasADi 3.7.2, which bundles IPOPT and
MUMPS, and numpy).

The problem (the same as mmr's, see ``crates/mmr-core/src/nmpc/problem.rs``)
-----------------------------------------------------------------------------
Decision variables ``X^1..X^Nh`` (``D = 3 + 6 n`` each, layout
``[px, py, psi, x_1, y_1, phi_1, q_11, q_12, q_13, x_2, ...]``); ``X^0 = x0`` is a
parameter. The inputs are eliminated, ``u^k = (X^{k+1}_robots - X^k_robots) / Tc``.

* cost ``sum_{k=0}^{Nh-1} sum_i u_i^k' W_u u_i^k + sum_{k=1}^{Nh-1} e^k' W_e e^k
  + W_N |e^Nh|^2``, ``e^k = (px^k, py^k) - p_r^k``;
* grasp equalities (3 per robot and step, no angle wrapping);
* joint boxes on ``(q1, q2, q3)`` of every robot (variable bounds);
* rate limits ``Tc u_min <= X^k - X^{k-1} <= Tc u_max`` on the 6 robot entries;
* static polygon: every base centre and the object centre inside the step's polygon
  shrunk by the circle radius plus ``d_safe``;
* dynamic obstacles (squared form): every base, object and arm circle at least
  ``r_dyn + r_m + d_safe_dyn`` from each sensed obstacle's predicted centre.

How it is built
---------------
One ``casadi.nlpsol('ipopt')`` per problem *structure* ``(Nh, faces per step, obstacle
slots)`` -- in practice one per file -- built once and reused for every horizon; what
changes between horizons is a parameter vector: ``x0``, the reference, the faces (padded
to the file's largest face count with inactive rows ``a = [0, 0], b = 1e3``), the
predicted obstacles (padded to the file's largest count with masked slots: an inactive
slot's rows are the constant ``1 >= 0``), the weights, ``1/Tc^2`` and the clearances. The
team constants (grasps, radii, joint boxes) are compiled in; the rate limits are the
numeric bounds ``lbg/ubg`` of linear rows. IPOPT runs with the exact Hessian of the
Lagrangian (CasADi's AD), MUMPS, default tolerances (``tol = 1e-8``), primal warm start
from the exported ``initial_guess``.

The expressions are built with ``SX`` (scalar graph), the fastest choice measured:
``MX`` with ``expand: true`` gives the same SX functions after expansion (same solve
time within noise, slower build); ``MX`` without expansion is about 25 % slower per
solve on the n = 5 file (CasADi's function evaluations take ~28 % of the solve instead
of ~2.5 %). ``--symbolic mx`` / ``--symbolic mx-expand`` select the others. The Opti
stack builds the same ``nlpsol`` underneath and only adds Python overhead per call, so it
is not used. With SX the solve time is almost entirely IPOPT's own linear algebra
(MUMPS factorisations and back solves of the KKT system, with OpenBLAS).

Each solve is timed by the wall clock around the solver call only (setting up the
parameter vectors and the one-time build are excluded; the build time is reported
separately). mmr solves on one thread, so the script runs IPOPT on one too: it sets
``OPENBLAS_NUM_THREADS=1`` (CasADi's bundled OpenBLAS, used by MUMPS) unless the variable
is already set; on a busy machine OpenBLAS's worker threads otherwise cost ~15 %.

Independent checks
------------------
:func:`evaluate` recomputes cost and constraint violations with numpy, straight from the
formulas above and independent of the CasADi graph. It is applied to mmr's exported
``mmr.states`` (its cost must equal the exported ``objective`` to ~1e-9 relative; its
violation is the max-norm over all constraints, the dynamic rows in the squared form mmr
uses) and to IPOPT's solution (IPOPT's default ``bound_relax_factor = 1e-8`` lets its
solutions sit up to ~1e-8 outside the inequalities).

The cost gap is ``(f_mmr - f_ipopt) / max(1, |f_ipopt|)``: positive when IPOPT found a
lower cost. The problem is nonconvex (grasp equalities, obstacle circles), so two
correct solvers may end in different local minima from the same warm start. When
``|gap| > 1e-6`` the horizon is solved once more, untimed, by IPOPT started from mmr's
solution without the push into the interior (``DIAG_OPTIONS``): if IPOPT converges there
at mmr's cost, mmr's answer is a local minimum and the verdict is
``ipopt-better-local-min`` / ``mmr-better-local-min``; if it finds a lower cost nearby,
mmr stopped early (``mmr-not-stationary``). See :func:`classify`.

Exit codes: 0 done, 2 bad input (not an ``mmr-horizons/2`` file, or missing or malformed
fields), 1 casadi missing.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time

# Before numpy and casadi load their OpenBLAS (see the module docs).
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
from collections import Counter
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np  # noqa: E402 (after the thread setting)

FORMAT = "mmr-horizons/2"
# Padding of unused face rows: 0 * c <= 1e3 (inactive).
PAD_FACE = (0.0, 0.0, 1.0e3)
# IPOPT return statuses counted as solved.
IPOPT_OK = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def _backoff(h: dict[str, Any], key: str, nh: int) -> np.ndarray:
    """A horizon's clearance back-off per step (``rti`` mode); zeros when absent."""
    v = h.get(key) or []
    return np.asarray(v, dtype=float) if len(v) == nh else np.zeros(nh)


class ExportFormatError(ValueError):
    """The input is not a well-formed ``mmr-horizons/2`` export."""


# ---------------------------------------------------------------------------------------
# Loading and validation
# ---------------------------------------------------------------------------------------


def _field(obj: Any, key: str, where: str) -> Any:
    if not isinstance(obj, dict):
        raise ExportFormatError(f"{where}: expected an object, got {type(obj).__name__}")
    if key not in obj:
        raise ExportFormatError(f"{where}: missing field '{key}'")
    return obj[key]


def _number(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ExportFormatError(f"{where}: expected a number, got {v!r}")
    return float(v)


def _int(v: Any, where: str) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise ExportFormatError(f"{where}: expected an integer, got {v!r}")
    return v


def _matrix(v: Any, rows: int | None, cols: int, where: str) -> np.ndarray:
    """A list of ``rows`` lists of ``cols`` numbers (``rows=None``: any count)."""
    if not isinstance(v, list):
        raise ExportFormatError(f"{where}: expected a list, got {type(v).__name__}")
    if rows is not None and len(v) != rows:
        raise ExportFormatError(f"{where}: expected {rows} rows, got {len(v)}")
    for r, row in enumerate(v):
        if not isinstance(row, list) or len(row) != cols:
            raise ExportFormatError(f"{where}[{r}]: expected a list of {cols} numbers")
        for c, x in enumerate(row):
            _number(x, f"{where}[{r}][{c}]")
    return np.asarray(v, dtype=float).reshape(len(v), cols)


def _vector(v: Any, length: int, where: str) -> np.ndarray:
    if not isinstance(v, list) or len(v) != length:
        raise ExportFormatError(f"{where}: expected a list of {length} numbers")
    for c, x in enumerate(v):
        _number(x, f"{where}[{c}]")
    return np.asarray(v, dtype=float)


def validate(data: Any) -> None:
    """Raise :class:`ExportFormatError` unless ``data`` is a complete ``mmr-horizons/2``
    export with consistent dimensions."""
    fmt = _field(data, "format", "file")
    if fmt != FORMAT:
        raise ExportFormatError(f"file: format is {fmt!r}, expected {FORMAT!r}")
    team = _field(data, "team", "file")
    n = _int(_field(team, "n", "team"), "team.n")
    if n < 1:
        raise ExportFormatError(f"team.n: expected >= 1, got {n}")
    grasps = _field(team, "grasps", "team")
    if not isinstance(grasps, list) or len(grasps) != n:
        raise ExportFormatError(f"team.grasps: expected a list of {n} grasps")
    for i, g in enumerate(grasps):
        _vector(_field(g, "r", f"team.grasps[{i}]"), 2, f"team.grasps[{i}].r")
        _number(_field(g, "gamma", f"team.grasps[{i}]"), f"team.grasps[{i}].gamma")
    for key in ("r_base", "r_obj", "r_arm", "arm_shift"):
        _number(_field(team, key, "team"), f"team.{key}")
    for key in ("input_lower", "input_upper"):
        _vector(_field(team, key, "team"), 6, f"team.{key}")
    for key in ("joint_lower", "joint_upper"):
        _matrix(_field(team, key, "team"), n, 3, f"team.{key}")
    horizons = _field(data, "horizons", "file")
    if not isinstance(horizons, list):
        raise ExportFormatError("file.horizons: expected a list")
    d = 3 + 6 * n
    for j, h in enumerate(horizons):
        w = f"horizons[{j}]"
        nh = _int(_field(h, "steps", w), f"{w}.steps")
        if nh < 1:
            raise ExportFormatError(f"{w}.steps: expected >= 1, got {nh}")
        for key in ("t", "tc", "d_safe", "d_safe_dyn"):
            _number(_field(h, key, w), f"{w}.{key}")
        if float(h["tc"]) <= 0.0:
            raise ExportFormatError(f"{w}.tc: expected > 0")
        wt = _field(h, "weights", w)
        _vector(_field(wt, "input", f"{w}.weights"), 6, f"{w}.weights.input")
        _vector(_field(wt, "tracking", f"{w}.weights"), 2, f"{w}.weights.tracking")
        _number(_field(wt, "terminal", f"{w}.weights"), f"{w}.weights.terminal")
        _vector(_field(h, "x0", w), d, f"{w}.x0")
        _matrix(_field(h, "reference", w), nh, 2, f"{w}.reference")
        faces = _field(h, "faces", w)
        if not isinstance(faces, list) or len(faces) != nh:
            raise ExportFormatError(f"{w}.faces: expected {nh} lists of faces")
        for k, fk in enumerate(faces):
            _matrix(fk, None, 3, f"{w}.faces[{k}]")
        dyn = _field(h, "dynamic", w)
        if not isinstance(dyn, list):
            raise ExportFormatError(f"{w}.dynamic: expected a list")
        for o, ob in enumerate(dyn):
            _matrix(ob, nh, 3, f"{w}.dynamic[{o}]")
        for key in ("backoff_static", "backoff_dynamic"):
            if h.get(key):
                _vector(h[key], nh, f"{w}.{key}")
        _matrix(_field(h, "initial_guess", w), nh, d, f"{w}.initial_guess")
        m = _field(h, "mmr", w)
        _matrix(_field(m, "states", f"{w}.mmr"), nh + 1, d, f"{w}.mmr.states")
        for key in ("objective", "solve_s", "infeasibility"):
            _number(_field(m, key, f"{w}.mmr"), f"{w}.mmr.{key}")
        for key in ("newton_iterations", "sqp_iterations", "qp_iterations", "factorisations"):
            _int(_field(m, key, f"{w}.mmr"), f"{w}.mmr.{key}")
        if not isinstance(_field(m, "status", f"{w}.mmr"), str):
            raise ExportFormatError(f"{w}.mmr.status: expected a string")


def load_export(path: str | Path) -> dict[str, Any]:
    """Read and validate an export (raises :class:`ExportFormatError`, ``OSError``)."""
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except json.JSONDecodeError as e:
        raise ExportFormatError(f"{path}: not JSON ({e})") from e
    validate(data)
    return data


# ---------------------------------------------------------------------------------------
# Independent evaluation (numpy, from the formulas)
# ---------------------------------------------------------------------------------------


@dataclass
class Evaluation:
    """Cost and max violation per constraint group of a trajectory ``X^0..X^Nh``."""

    cost: float
    grasp: float
    joint: float
    rate: float
    static: float
    dynamic: float

    @property
    def max_violation(self) -> float:
        return max(self.grasp, self.joint, self.rate, self.static, self.dynamic)


def evaluate(team: dict[str, Any], h: dict[str, Any], states: Sequence[Sequence[float]] | np.ndarray) -> Evaluation:
    """Cost and constraint violations of ``states`` for horizon ``h``.

    ``states`` is ``X^1..X^Nh`` or ``X^0..X^Nh`` (then ``X^0`` is ignored: the horizon's
    ``x0`` is used, as in the problem). Violations are max-norms of the positive parts
    (absolute values for the grasp equalities); dynamic rows in squared form
    ``(r_dyn + r_m + d_safe_dyn)^2 - |c_dyn - c_m|^2``.
    """
    n = int(team["n"])
    nh = int(h["steps"])
    x = np.asarray(states, dtype=float)
    if x.shape[0] == nh + 1:
        x = x[1:]
    if x.shape != (nh, 3 + 6 * n):
        raise ValueError(f"states: expected {nh} or {nh + 1} rows of {3 + 6 * n}, got {x.shape}")
    xall = np.vstack([np.asarray(h["x0"], dtype=float), x])  # X^0..X^Nh
    tc = float(h["tc"])
    w = h["weights"]
    wu = np.asarray(w["input"], dtype=float)
    we = np.asarray(w["tracking"], dtype=float)
    wn = float(w["terminal"])
    ref = np.asarray(h["reference"], dtype=float)

    robots = xall[:, 3:].reshape(nh + 1, n, 6)  # [x, y, phi, q1, q2, q3] per robot
    du = np.diff(robots, axis=0)  # (Nh, n, 6): X^k - X^{k-1}
    e = x[:, 0:2] - ref  # e^1..e^Nh
    cost = float(np.sum(wu * (du / tc) ** 2)) + float(np.sum(we * e[:-1] ** 2)) + wn * float(np.sum(e[-1] ** 2))

    px, py, psi = x[:, 0], x[:, 1], x[:, 2]
    rb = robots[1:]
    xi, yi, phi, q1, q2, q3 = (rb[:, :, c] for c in range(6))
    r = np.asarray([g["r"] for g in team["grasps"]], dtype=float)  # (n, 2)
    gam = np.asarray([g["gamma"] for g in team["grasps"]], dtype=float)
    cp, sp = np.cos(psi)[:, None], np.sin(psi)[:, None]
    th = phi + q1
    g1 = xi + q2 * np.cos(th) - px[:, None] - (cp * r[:, 0] - sp * r[:, 1])
    g2 = yi + q2 * np.sin(th) - py[:, None] - (sp * r[:, 0] + cp * r[:, 1])
    g3 = th + q3 - psi[:, None] - gam - math.pi
    grasp = float(max(np.abs(g1).max(), np.abs(g2).max(), np.abs(g3).max()))

    jl = np.asarray(team["joint_lower"], dtype=float)
    ju = np.asarray(team["joint_upper"], dtype=float)
    q = rb[:, :, 3:6]
    joint = float(max(0.0, (jl - q).max(), (q - ju).max()))

    ul = tc * np.asarray(team["input_lower"], dtype=float)
    uu = tc * np.asarray(team["input_upper"], dtype=float)
    rate = float(max(0.0, (du - uu).max(), (ul - du).max()))

    rbase, robj, rarm = float(team["r_base"]), float(team["r_obj"]), float(team["r_arm"])
    ds, dsd = float(h["d_safe"]), float(h["d_safe_dyn"])
    bos, bod = _backoff(h, "backoff_static", nh), _backoff(h, "backoff_dynamic", nh)
    static = 0.0
    for k in range(nh):
        fk = np.asarray(h["faces"][k], dtype=float).reshape(-1, 3)
        if fk.shape[0] == 0:
            continue
        a, b = fk[:, 0:2], fk[:, 2]
        bases = np.stack([xi[k], yi[k]], axis=1)  # (n, 2)
        vb = bases @ a.T - (b - rbase - ds - bos[k])
        vo = a @ np.array([px[k], py[k]]) - (b - robj - ds - bos[k])
        static = max(static, float(vb.max()), float(vo.max()))

    dynamic = 0.0
    arm_x = xi + float(team["arm_shift"]) * q2 * np.cos(th)
    arm_y = yi + float(team["arm_shift"]) * q2 * np.sin(th)
    for ob in h["dynamic"]:
        o = np.asarray(ob, dtype=float)  # (Nh, 3)
        for cx, cy, rm in ((xi, yi, rbase), (px[:, None], py[:, None], robj), (arm_x, arm_y, rarm)):
            rs = o[:, 2:3] + rm + dsd + bod[:, None]
            dist2 = (o[:, 0:1] - cx) ** 2 + (o[:, 1:2] - cy) ** 2
            dynamic = max(dynamic, float((rs * rs - dist2).max()))
    return Evaluation(cost, grasp, joint, rate, max(0.0, static), max(0.0, dynamic))


# ---------------------------------------------------------------------------------------
# The CasADi / IPOPT problem
# ---------------------------------------------------------------------------------------


@dataclass
class IpoptResult:
    """One IPOPT solve."""

    states: np.ndarray  # X^1..X^Nh
    objective: float
    status: str
    success: bool
    iterations: int
    solve_s: float  # wall clock around the solver call
    function_s: float  # of which in CasADi's function evaluations (f, g, derivatives)


class HorizonNlp:
    """The horizon NLP of one team and structure ``(Nh, fmax, ndyn)``, built once."""

    def __init__(
        self,
        team: dict[str, Any],
        steps: int,
        fmax: int,
        ndyn: int,
        *,
        symbolic: str = "sx",
        tol: float | None = None,
        max_iter: int | None = None,
        ipopt_options: dict[str, Any] | None = None,
    ) -> None:
        import casadi as ca

        self.ca = ca
        self.team = team
        self.n = n = int(team["n"])
        self.nh = nh = int(steps)
        self.fmax = fmax = max(int(fmax), 1)
        self.ndyn = ndyn = int(ndyn)
        self.dim = d = 3 + 6 * n
        t0 = time.perf_counter()

        sym = ca.SX.sym if symbolic == "sx" else ca.MX.sym
        z = sym("z", nh * d)
        # Parameters (sizes fixed by the structure).
        sizes = {
            "x0": d,
            "ref": 2 * nh,
            "faces": 3 * fmax * nh,
            "dyn": 3 * ndyn * nh,
            "dyn_on": ndyn * nh,
            "wu": 6,
            "we": 2,
            "wn": 1,
            "inv_tc2": 1,
            "d_safe": 1,
            "d_safe_dyn": 1,
            "backoff_static": nh,
            "backoff_dynamic": nh,
        }
        self._slices: dict[str, slice] = {}
        off = 0
        for key, size in sizes.items():
            self._slices[key] = slice(off, off + size)
            off += size
        self.np_ = off
        p = sym("p", off)

        def par(key: str) -> Any:
            s = self._slices[key]
            return p[s.start : s.stop]

        x0, ref, faces, dyn, dyn_on = par("x0"), par("ref"), par("faces"), par("dyn"), par("dyn_on")
        wu, we, wn, inv_tc2 = par("wu"), par("we"), par("wn"), par("inv_tc2")
        ds, dsd = par("d_safe"), par("d_safe_dyn")
        bos, bod = par("backoff_static"), par("backoff_dynamic")

        states = [x0] + [z[k * d : (k + 1) * d] for k in range(nh)]
        rbase, robj, rarm = float(team["r_base"]), float(team["r_obj"]), float(team["r_arm"])
        shift = float(team["arm_shift"])
        grasps = [(float(g["r"][0]), float(g["r"][1]), float(g["gamma"])) for g in team["grasps"]]

        # Cost.
        f = 0
        for k in range(nh):
            dx = states[k + 1][3:] - states[k][3:]
            for i in range(n):
                for j in range(6):
                    f += wu[j] * inv_tc2 * dx[6 * i + j] ** 2
        for k in range(1, nh + 1):
            ex = states[k][0] - ref[2 * (k - 1)]
            ey = states[k][1] - ref[2 * (k - 1) + 1]
            if k < nh:
                f += we[0] * ex**2 + we[1] * ey**2
            else:
                f += wn * (ex**2 + ey**2)

        g: list[Any] = []
        lbg: list[float] = []
        ubg: list[float] = []
        inf = math.inf
        ulo = [float(v) for v in team["input_lower"]]
        uhi = [float(v) for v in team["input_upper"]]
        self._rate_rows: list[tuple[int, int]] = []  # (row, j) for the Tc-dependent bounds
        for k in range(1, nh + 1):
            xk = states[k]
            px, py, psi = xk[0], xk[1], xk[2]
            cp, sp = ca.cos(psi), ca.sin(psi)
            # Grasp equalities.
            for i, (rx, ry, gam) in enumerate(grasps):
                b = 3 + 6 * i
                xi, yi, phi, q1, q2, q3 = (xk[b + c] for c in range(6))
                th = phi + q1
                g += [
                    xi + q2 * ca.cos(th) - px - (cp * rx - sp * ry),
                    yi + q2 * ca.sin(th) - py - (sp * rx + cp * ry),
                    phi + q1 + q3 - psi - gam - math.pi,
                ]
                lbg += [0.0, 0.0, 0.0]
                ubg += [0.0, 0.0, 0.0]
            # Rate limits (bounds set per horizon from Tc).
            dx = xk[3:] - states[k - 1][3:]
            for j in range(6 * n):
                self._rate_rows.append((len(g), j % 6))
                g.append(dx[j])
                lbg.append(ulo[j % 6])
                ubg.append(uhi[j % 6])
            # Static polygon: a . c - b + r + d_safe <= 0.
            circles = [(xk[3 + 6 * i], xk[4 + 6 * i], rbase) for i in range(n)] + [(px, py, robj)]
            for cx, cy, rr in circles:
                for fi in range(fmax):
                    o = 3 * (fmax * (k - 1) + fi)
                    g.append(faces[o] * cx + faces[o + 1] * cy - faces[o + 2] + rr + ds + bos[k - 1])
                    lbg.append(-inf)
                    ubg.append(0.0)
            # Dynamic obstacles (squared form), masked slots give the constant 1 >= 0.
            for o in range(ndyn):
                oo = 3 * (nh * o + (k - 1))
                cx0, cy0, r0 = dyn[oo], dyn[oo + 1], dyn[oo + 2]
                on = dyn_on[nh * o + (k - 1)]
                dyn_circles = [(xk[3 + 6 * i], xk[4 + 6 * i], rbase) for i in range(n)] + [(px, py, robj)]
                for i in range(n):
                    b = 3 + 6 * i
                    th = xk[b + 2] + xk[b + 3]
                    dyn_circles.append(
                        (xk[b] + shift * xk[b + 4] * ca.cos(th), xk[b + 1] + shift * xk[b + 4] * ca.sin(th), rarm)
                    )
                for cx, cy, rr in dyn_circles:
                    rs = r0 + rr + dsd + bod[k - 1]
                    g.append(on * ((cx0 - cx) ** 2 + (cy0 - cy) ** 2 - rs**2) + (1 - on))
                    lbg.append(0.0)
                    ubg.append(inf)

        self._lbg = np.asarray(lbg, dtype=float)
        self._ubg = np.asarray(ubg, dtype=float)
        self._ulo = np.asarray(ulo)
        self._uhi = np.asarray(uhi)
        self._rate_idx = np.asarray([r for r, _ in self._rate_rows], dtype=int)
        self._rate_j = np.asarray([j for _, j in self._rate_rows], dtype=int)

        # Joint boxes (variable bounds).
        lbx = np.full(nh * d, -inf)
        ubx = np.full(nh * d, inf)
        jl, ju = team["joint_lower"], team["joint_upper"]
        for k in range(nh):
            for i in range(n):
                for c in range(3):
                    col = k * d + 3 + 6 * i + 3 + c
                    lbx[col] = float(jl[i][c])
                    ubx[col] = float(ju[i][c])
        self._lbx, self._ubx = lbx, ubx

        opts: dict[str, Any] = {
            "print_time": False,
            "ipopt": {"print_level": 0, "sb": "yes"},
        }
        if symbolic == "mx-expand":
            opts["expand"] = True
        if tol is not None:
            opts["ipopt"]["tol"] = float(tol)
        if max_iter is not None:
            opts["ipopt"]["max_iter"] = int(max_iter)
        if ipopt_options:
            opts["ipopt"].update(ipopt_options)
        gv = ca.vertcat(*g)
        self.solver = ca.nlpsol("mmr_horizon", "ipopt", {"x": z, "p": p, "f": f, "g": gv}, opts)
        self.num_constraints = int(gv.numel())
        self.build_s = time.perf_counter() - t0

    # -- per-horizon data --------------------------------------------------------------

    def parameters(self, h: dict[str, Any]) -> np.ndarray:
        """The parameter vector of horizon ``h`` (faces and obstacles padded)."""
        nh, fmax, ndyn = self.nh, self.fmax, self.ndyn
        if int(h["steps"]) != nh:
            raise ValueError(f"horizon has {h['steps']} steps, the NLP was built for {nh}")
        p = np.zeros(self.np_)

        def put(key: str, v: Any) -> None:
            p[self._slices[key]] = np.asarray(v, dtype=float).ravel()

        put("x0", h["x0"])
        put("ref", h["reference"])
        faces = np.tile(np.asarray(PAD_FACE), (nh, fmax, 1))
        for k, fk in enumerate(h["faces"]):
            if len(fk) > fmax:
                raise ValueError(f"step {k + 1} has {len(fk)} faces, the NLP was built for {fmax}")
            if fk:
                faces[k, : len(fk)] = np.asarray(fk, dtype=float)
        put("faces", faces)
        if len(h["dynamic"]) > ndyn:
            raise ValueError(f"{len(h['dynamic'])} obstacles, the NLP was built for {ndyn}")
        dyn = np.zeros((ndyn, nh, 3))
        on = np.zeros((ndyn, nh))
        for o, ob in enumerate(h["dynamic"]):
            dyn[o] = np.asarray(ob, dtype=float)
            on[o] = 1.0
        put("dyn", dyn)
        put("dyn_on", on)
        w = h["weights"]
        put("wu", w["input"])
        put("we", w["tracking"])
        put("wn", [w["terminal"]])
        put("inv_tc2", [1.0 / float(h["tc"]) ** 2])
        put("d_safe", [h["d_safe"]])
        put("d_safe_dyn", [h["d_safe_dyn"]])
        put("backoff_static", _backoff(h, "backoff_static", nh))
        put("backoff_dynamic", _backoff(h, "backoff_dynamic", nh))
        return p

    def bounds_g(self, tc: float) -> tuple[np.ndarray, np.ndarray]:
        lbg, ubg = self._lbg.copy(), self._ubg.copy()
        lbg[self._rate_idx] = tc * self._ulo[self._rate_j]
        ubg[self._rate_idx] = tc * self._uhi[self._rate_j]
        return lbg, ubg

    def solve(self, h: dict[str, Any], guess: Sequence[Sequence[float]] | np.ndarray | None = None) -> IpoptResult:
        """Solve horizon ``h`` from ``guess`` (``X^1..X^Nh``; default the exported warm start)."""
        p = self.parameters(h)
        lbg, ubg = self.bounds_g(float(h["tc"]))
        x_init = np.asarray(h["initial_guess"] if guess is None else guess, dtype=float).ravel()
        args = {"x0": x_init, "p": p, "lbx": self._lbx, "ubx": self._ubx, "lbg": lbg, "ubg": ubg}
        t0 = time.perf_counter()
        sol = self.solver(**args)
        dt = time.perf_counter() - t0
        st = self.solver.stats()
        status = str(st.get("return_status", "unknown"))
        return IpoptResult(
            states=np.asarray(sol["x"]).reshape(self.nh, self.dim),
            objective=float(sol["f"]),
            status=status,
            success=status in IPOPT_OK,
            iterations=int(st.get("iter_count", -1)),
            solve_s=dt,
            function_s=sum(float(v) for k, v in st.items() if k.startswith("t_wall_nlp_")),
        )


# ---------------------------------------------------------------------------------------
# Comparison
# ---------------------------------------------------------------------------------------


# Cost gaps beyond this trigger the diagnostic re-solve from mmr's solution.
DIAG_GAP = 1e-6
# IPOPT options of that re-solve: a start on the central path's end (tiny barrier
# parameter, no push into the interior), so that IPOPT stays at a local minimum it is
# started from instead of following the central path from mu = 0.1 to another one.
DIAG_OPTIONS: dict[str, Any] = {
    "mu_init": 1e-6,
    "bound_push": 1e-9,
    "bound_frac": 1e-9,
    "slack_bound_push": 1e-9,
    "slack_bound_frac": 1e-9,
}
# Cost gaps within this count as the same optimum (the cross-check's tolerance).
AGREE_GAP = 1e-4


@dataclass
class HorizonRecord:
    """The comparison of one horizon."""

    index: int
    t: float
    mmr_status: str
    mmr_ms: float
    mmr_objective: float
    mmr_objective_recomputed: float  # evaluate() of mmr.states
    mmr_objective_rel_diff: float  # |recomputed - exported| / |exported|
    mmr_violation: float  # evaluate() max violation of mmr.states
    mmr_infeasibility: float  # as exported
    mmr_newton_iterations: int
    mmr_sqp_iterations: int
    ipopt_status: str
    ipopt_success: bool
    ipopt_iterations: int
    ipopt_ms: float  # wall clock around the solver call
    ipopt_function_ms: float  # of which CasADi function evaluations
    ipopt_objective: float
    ipopt_objective_recomputed: float  # evaluate() of IPOPT's solution
    ipopt_violation: float  # evaluate() max violation of IPOPT's solution
    cost_gap: float  # (f_mmr - f_ipopt) / max(1, |f_ipopt|), > 0: IPOPT lower
    comparable: bool  # mmr converged and IPOPT solved
    verdict: str  # see classify()
    ipopt_violation_by_group: dict[str, float] = field(default_factory=dict)
    # Diagnostic (only when |cost_gap| > DIAG_GAP): IPOPT (DIAG_OPTIONS) started from
    # mmr's solution.
    from_mmr_objective: float | None = None
    from_mmr_status: str | None = None
    from_mmr_step: float | None = None  # max |X_ipopt - X_mmr| of that solve


def cost_gap(f_mmr: float, f_ipopt: float) -> float:
    return (f_mmr - f_ipopt) / max(1.0, abs(f_ipopt))


def classify(r: HorizonRecord) -> str:
    """One word on how the two answers relate.

    ``agree``: ``|gap| <= AGREE_GAP``; ``ipopt-failed``; ``mmr-failed`` (mmr's status
    ``failed`` and IPOPT solved); ``ipopt-better-local-min`` / ``mmr-better-local-min``:
    the solvers went to different local minima (IPOPT started from mmr's solution with
    ``DIAG_OPTIONS`` converges there, within ``AGREE_GAP`` of mmr's cost);
    ``mmr-not-stationary``: IPOPT started from mmr's solution lowers the cost by more than
    ``AGREE_GAP`` (mmr stopped before a local minimum).
    """
    if not r.ipopt_success:
        return "ipopt-failed"
    if r.mmr_status == "failed":
        return "mmr-failed"
    if abs(r.cost_gap) <= AGREE_GAP:
        return "agree"
    if r.cost_gap < 0:
        return "mmr-better-local-min"
    if r.from_mmr_objective is not None and cost_gap(r.mmr_objective, r.from_mmr_objective) > AGREE_GAP:
        return "mmr-not-stationary"
    return "ipopt-better-local-min"


def structure(data: dict[str, Any]) -> tuple[int, int]:
    """``(fmax, ndyn)``: the largest face count of a step and obstacle count of the file."""
    hs = data["horizons"]
    fmax = max((len(fk) for h in hs for fk in h["faces"]), default=1)
    ndyn = max((len(h["dynamic"]) for h in hs), default=0)
    return max(fmax, 1), ndyn


def compare(
    data: dict[str, Any],
    limit: int | None = None,
    *,
    symbolic: str = "sx",
    tol: float | None = None,
    max_iter: int | None = None,
    diagnose: bool = True,
    progress: Any = None,
) -> tuple[list[HorizonRecord], dict[str, Any]]:
    """Solve the horizons of ``data`` (the first ``limit``) with IPOPT and compare.

    With ``diagnose``, a horizon whose cost gap exceeds ``DIAG_GAP`` is solved a second
    time, from mmr's solution with ``DIAG_OPTIONS`` (not in the statistics), to tell a
    different local minimum from a non-stationary mmr answer. ``progress(record)`` is called after each
    horizon. Returns the records and a summary.
    """
    team = data["team"]
    horizons = data["horizons"][: limit if limit is not None else None]
    fmax, ndyn = structure(data)
    nlps: dict[int, HorizonNlp] = {}
    diag: dict[int, HorizonNlp] = {}
    records: list[HorizonRecord] = []
    for idx, h in enumerate(horizons):
        nh = int(h["steps"])
        if nh not in nlps:
            nlps[nh] = HorizonNlp(team, nh, fmax, ndyn, symbolic=symbolic, tol=tol, max_iter=max_iter)
        nlp = nlps[nh]
        m = h["mmr"]
        ev_m = evaluate(team, h, m["states"])
        res = nlp.solve(h)
        ev_i = evaluate(team, h, res.states)
        f_m = float(m["objective"])
        rec = HorizonRecord(
            index=idx,
            t=float(h["t"]),
            mmr_status=str(m["status"]),
            mmr_ms=1e3 * float(m["solve_s"]),
            mmr_objective=f_m,
            mmr_objective_recomputed=ev_m.cost,
            mmr_objective_rel_diff=abs(ev_m.cost - f_m) / max(abs(f_m), 1e-300),
            mmr_violation=ev_m.max_violation,
            mmr_infeasibility=float(m["infeasibility"]),
            mmr_newton_iterations=int(m["newton_iterations"]),
            mmr_sqp_iterations=int(m["sqp_iterations"]),
            ipopt_status=res.status,
            ipopt_success=res.success,
            ipopt_iterations=res.iterations,
            ipopt_ms=1e3 * res.solve_s,
            ipopt_function_ms=1e3 * res.function_s,
            ipopt_objective=res.objective,
            ipopt_objective_recomputed=ev_i.cost,
            ipopt_violation=ev_i.max_violation,
            cost_gap=cost_gap(f_m, res.objective),
            comparable=(m["status"] == "converged" and res.success),
            verdict="",
            ipopt_violation_by_group={k: v for k, v in asdict(ev_i).items() if k != "cost"},
        )
        if diagnose and res.success and abs(rec.cost_gap) > DIAG_GAP:
            if nh not in diag:
                diag[nh] = HorizonNlp(
                    team, nh, fmax, ndyn, symbolic=symbolic, tol=tol, max_iter=max_iter, ipopt_options=DIAG_OPTIONS
                )
            xm = np.asarray(m["states"], dtype=float)[1:]
            again = diag[nh].solve(h, xm)
            rec.from_mmr_objective = again.objective
            rec.from_mmr_status = again.status
            rec.from_mmr_step = float(np.abs(again.states - xm).max())
        rec.verdict = classify(rec)
        records.append(rec)
        if progress is not None:
            progress(rec)
    build_s = {str(k): v.build_s for k, v in nlps.items()}
    rows = next(iter(nlps.values())).num_constraints if nlps else 0
    return records, summarize(records, team, fmax, ndyn, build_s, rows, symbolic)


def _stats(v: list[float]) -> dict[str, float | None]:
    if not v:
        return {"median": None, "mean": None, "max": None}
    return {"median": statistics.median(v), "mean": statistics.fmean(v), "max": max(v)}


def summarize(
    records: list[HorizonRecord],
    team: dict[str, Any],
    fmax: int,
    ndyn: int,
    build_s: dict[str, float],
    rows: int,
    symbolic: str,
) -> dict[str, Any]:
    mmr_ms = [r.mmr_ms for r in records]
    ip_ms = [r.ipopt_ms for r in records]
    comp = [r for r in records if r.comparable]
    gaps = [r.cost_gap for r in comp]
    sm, si = _stats(mmr_ms), _stats(ip_ms)
    ratio = si["median"] / sm["median"] if sm["median"] and si["median"] is not None else None
    return {
        "n": int(team["n"]),
        "horizons": len(records),
        "faces_per_step": fmax,
        "obstacle_slots": ndyn,
        "constraints": rows,
        "symbolic": symbolic,
        "build_s": build_s,
        "mmr_ms": sm,
        "ipopt_ms": si,
        "ratio_median_ipopt_over_mmr": ratio,
        "comparable": len(comp),
        "cost_gap_median": statistics.median(gaps) if gaps else None,
        "cost_gap_max_abs": max((abs(g) for g in gaps), default=None),
        "cost_gap_max": max(gaps, default=None),  # largest lead of IPOPT
        "cost_gap_min": min(gaps, default=None),  # largest lead of mmr
        "ipopt_failed": sum(1 for r in records if not r.ipopt_success),
        "mmr_not_converged": sum(1 for r in records if r.mmr_status != "converged"),
        "mmr_objective_rel_diff_max": max((r.mmr_objective_rel_diff for r in records), default=None),
        "ipopt_iterations_median": statistics.median([r.ipopt_iterations for r in records]) if records else None,
        "ipopt_function_share": (sum(r.ipopt_function_ms for r in records) / sum(ip_ms)) if sum(ip_ms) > 0 else None,
        "ipopt_violation_max": max((r.ipopt_violation for r in records if r.ipopt_success), default=None),
        "verdicts": dict(sorted(Counter(r.verdict for r in records).items())),
    }


# ---------------------------------------------------------------------------------------
# CLI
# ---------------------------------------------------------------------------------------

HEADER = (
    f"{'#':>3} {'t':>6} {'mmr_ms':>8} {'ipopt_ms':>8} {'f_mmr':>16} {'f_mmr_recomputed':>16} {'f_ipopt':>16} "
    f"{'gap':>9} {'viol_ipopt':>10} {'viol_mmr':>9} {'it':>3}  mmr / ipopt status: verdict"
)


def format_record(r: HorizonRecord) -> str:
    line = (
        f"{r.index:>3} {r.t:>6.2f} {r.mmr_ms:>8.1f} {r.ipopt_ms:>8.1f} {r.mmr_objective:>16.10e} "
        f"{r.mmr_objective_recomputed:>16.10e} {r.ipopt_objective:>16.10e} {r.cost_gap:>9.1e} "
        f"{r.ipopt_violation:>10.1e} {r.mmr_violation:>9.1e} {r.ipopt_iterations:>3}  "
        f"{r.mmr_status} / {r.ipopt_status}: {r.verdict}"
    )
    if r.from_mmr_objective is not None:
        line += (
            f"\n    IPOPT from mmr's solution: f {r.from_mmr_objective:.10e} ({r.from_mmr_status}), "
            f"moved max {r.from_mmr_step:.1e}, gap {cost_gap(r.mmr_objective, r.from_mmr_objective):.1e}"
        )
    return line


def _fmt(v: Any, spec: str) -> str:
    return "n/a" if v is None else format(v, spec)


def format_summary(s: dict[str, Any]) -> str:
    sm, si = s["mmr_ms"], s["ipopt_ms"]
    build = ", ".join(f"Nh={k}: {v:.2f} s" for k, v in s["build_s"].items())
    return "\n".join(
        [
            f"summary: n={s['n']}, {s['horizons']} horizons, {s['constraints']} constraint rows "
            f"({s['faces_per_step']} faces/step, {s['obstacle_slots']} obstacle slots), {s['symbolic']}; build {build}",
            f"  mmr   ms: median {_fmt(sm['median'], '.1f')}, mean {_fmt(sm['mean'], '.1f')}, max {_fmt(sm['max'], '.1f')}",
            f"  ipopt ms: median {_fmt(si['median'], '.1f')}, mean {_fmt(si['mean'], '.1f')}, max {_fmt(si['max'], '.1f')}"
            f"  (median iterations {_fmt(s['ipopt_iterations_median'], '.0f')}; "
            f"function evaluations {_fmt(None if s['ipopt_function_share'] is None else 100 * s['ipopt_function_share'], '.1f')} % of it)",
            f"  ratio of medians ipopt / mmr: {_fmt(s['ratio_median_ipopt_over_mmr'], '.3f')}",
            f"  cost gap (f_mmr - f_ipopt)/max(1,|f_ipopt|) over {s['comparable']} horizons with mmr converged and "
            f"IPOPT solved: median {_fmt(s['cost_gap_median'], '.2e')}, max |gap| {_fmt(s['cost_gap_max_abs'], '.2e')} "
            f"(max {_fmt(s['cost_gap_max'], '.2e')}, min {_fmt(s['cost_gap_min'], '.2e')})",
            f"  IPOPT failed: {s['ipopt_failed']}; mmr not converged: {s['mmr_not_converged']}; "
            f"mmr objective recomputed vs exported: max rel diff {_fmt(s['mmr_objective_rel_diff_max'], '.1e')}; "
            f"max violation of IPOPT's solutions {_fmt(s['ipopt_violation_max'], '.1e')}",
            "  verdicts: " + ", ".join(f"{k} {v}" for k, v in s["verdicts"].items()),
        ]
    )


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        description="Solve mmr's exported NMPC horizons (horizons.json) with CasADi + IPOPT and compare."
    )
    ap.add_argument("horizons", help="horizons.json of `mmr run SCENARIO --out DIR --export-horizons`")
    ap.add_argument("--limit", type=int, default=None, help="only the first N horizons")
    ap.add_argument("--json", dest="json_out", default=None, help="write per-horizon records and the summary as JSON")
    ap.add_argument(
        "--symbolic",
        choices=("sx", "mx", "mx-expand"),
        default="sx",
        help="CasADi expression type (default sx, the fastest)",
    )
    ap.add_argument("--tol", type=float, default=None, help="IPOPT tol (default IPOPT's 1e-8)")
    ap.add_argument("--max-iter", type=int, default=None, help="IPOPT max_iter (default IPOPT's 3000)")
    ap.add_argument(
        "--no-diagnose",
        action="store_true",
        help=f"skip the untimed re-solve from mmr's solution of horizons with |gap| > {DIAG_GAP:g}",
    )
    args = ap.parse_args(argv)
    if args.limit is not None and args.limit < 0:
        ap.error("--limit must be >= 0")
    try:
        data = load_export(args.horizons)
    except ExportFormatError as e:
        print(f"error: {args.horizons} is not a valid {FORMAT} export: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"error: cannot read {args.horizons}: {e}", file=sys.stderr)
        return 2
    try:
        import casadi  # noqa: F401
    except ImportError:
        print("error: casadi is not installed (pip install -r benches/requirements-casadi.txt)", file=sys.stderr)
        return 1

    print(HEADER, flush=True)
    records, summary = compare(
        data,
        args.limit,
        symbolic=args.symbolic,
        tol=args.tol,
        max_iter=args.max_iter,
        diagnose=not args.no_diagnose,
        progress=lambda r: print(format_record(r), flush=True),
    )
    print(format_summary(summary))
    if args.json_out:
        out = {"input": str(args.horizons), "summary": summary, "horizons": [asdict(r) for r in records]}
        with open(args.json_out, "w", encoding="utf-8") as f:
            json.dump(out, f, indent=1, allow_nan=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
