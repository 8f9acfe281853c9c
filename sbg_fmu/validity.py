"""Validity ranges of the inputs n_s, T_m and T_l (used by the FMU slave; no FMI here).

- **Load** (T_m, T_l): the loaded-TCA polynomials are trusted up to the data
  set's ``forward_valid_torque`` / ``reverse_valid_torque`` [N m gear torque]
  (README, "Valid range of the polynomials"); beyond, the force law is the
  documented linear extension. A load past that range is accepted with a
  warning; past :data:`HARD_LOAD_FACTOR` times it, where the static
  deflection is many times anything the tables describe, it is refused. The
  mesh load of an input is its gear-side torque: ``T_m r_g / r_p`` and ``T_l``,
  on the forward flank when positive and on the backside when negative.
- **Speed** (n_s in prescribed mode, the pinion speed in free mode): one
  second of simulated time must fit in one doStep's budget of internal steps
  at the model's minimum resolution, ``|n| <= budget * 60 / (N_p M)`` rpm
  with ``M = steps_per_mesh_period`` (36 by default: 6.9e5 rpm, omega_m/omega_n
  = 44 for the paper's gear, 12 times the top of the paper's range 3.5).
  In free mode a pinion speed past it is a runaway (an unbalanced load).
"""
from __future__ import annotations

import math

HARD_LOAD_FACTOR = 10.0
"""A mesh load more than this many times the tables' valid torque is refused (assumed: an order of
magnitude past the data, where the linear extension is the only thing left of the tables)."""


def speed_limit(model, step_budget: int) -> float:
    """Largest pinion speed magnitude [rpm] whose one second of simulated time fits ``step_budget``
    internal steps at ``steps_per_mesh_period`` steps per mesh period."""
    return step_budget * 60.0 / (model.gear.teeth_pinion * model.config.steps_per_mesh_period)


def load_range(model) -> tuple[float, float] | None:
    """Trusted gear-side torque range ``(reverse, forward)`` [N m] of the tables (None for an analytic mesh)."""
    data = model.data
    if data.mesh_type != "tca":
        return None
    return -float(data["reverse_valid_torque"]), float(data["forward_valid_torque"])


def check_load(model, T_m: float, T_l: float) -> tuple[list[str], list[str]]:
    """``(warnings, errors)`` for the inputs ``T_m`` [N m pinion] and ``T_l`` [N m gear]."""
    trusted = load_range(model)
    if trusted is None:
        return [], []
    warnings, errors = [], []
    ratio = model.gear.r_g / model.gear.r_p
    for name, load in (("T_m", T_m * ratio), ("T_l", T_l)):
        limit = trusted[1] if load >= 0.0 else trusted[0]
        flank = "forward" if load >= 0.0 else "reverse"
        where = f"input `{name}` puts {load:.6g} N m on the gear"
        if abs(load) > HARD_LOAD_FACTOR * abs(limit):
            errors.append(f"{where}, more than {HARD_LOAD_FACTOR:g} x the {flank} tables' valid torque"
                          f" {abs(limit):g} N m (limit {HARD_LOAD_FACTOR * abs(limit):g} N m)")
        elif abs(load) > abs(limit):
            warnings.append(f"{where}, past the {flank} tables' valid torque {abs(limit):g} N m: the force law"
                            f" there is the linear extension of the tables")
    return warnings, errors


def check_speed(model, n_s: float, step_budget: int, what: str = "input `n_s`") -> str | None:
    """The problem with a pinion speed ``n_s`` [rpm] (None: within :func:`speed_limit`)."""
    limit = speed_limit(model, step_budget)
    if not abs(n_s) <= limit:
        return (f"{what} = {n_s:.6g} rpm exceeds the speed limit {limit:.6g} rpm (one second of simulated"
                f" time in one doStep's budget of {step_budget} internal steps at"
                f" {model.config.steps_per_mesh_period} steps per mesh period)")
    return None


def pinion_rpm(omega: float) -> float:
    """Pinion speed [rpm] of ``omega`` [rad/s]."""
    return omega * 60.0 / (2.0 * math.pi)
