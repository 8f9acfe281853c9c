"""Equations of the companion models (no FMI here): motor, shaft, load.

Each inertia is integrated by the classical 4th-order Runge-Kutta method over
``n = ceil(H / max_substep)`` equal sub-steps of a communication step ``H``
(time ``t0 + k h``, never a running sum). Its input torque is held over the
step (the co-simulation's zero-order hold).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

RK4_A = (0.5, 0.5, 1.0)
RK4_B = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)


def substeps(interval: float, max_substep: float) -> int:
    """Number of equal RK4 sub-steps for ``interval`` [s]."""
    return max(1, math.ceil(interval / max_substep - 1e-9))


def rk4(rhs, t0: float, y: list, interval: float, n: int) -> list:
    """Integrate ``y' = rhs(t, y)`` from ``t0`` over ``interval`` in ``n`` RK4 steps; return the new ``y``."""
    h = interval / n
    for k in range(n):
        t = t0 + k * h
        k1 = rhs(t, y)
        k2 = rhs(t + RK4_A[0] * h, [a + RK4_A[0] * h * b for a, b in zip(y, k1)])
        k3 = rhs(t + RK4_A[1] * h, [a + RK4_A[1] * h * b for a, b in zip(y, k2)])
        k4 = rhs(t + RK4_A[2] * h, [a + RK4_A[2] * h * b for a, b in zip(y, k3)])
        y = [a + h * (RK4_B[0] * p + RK4_B[1] * q + RK4_B[2] * r + RK4_B[3] * s)
             for a, p, q, r, s in zip(y, k1, k2, k3, k4)]
    return y


@dataclass(frozen=True)
class MotorParameters:
    """Motor with torque ripple and optional PI speed controller (see :func:`motor_torque`)."""

    J: float
    T0: float
    ripple: float
    ripple_order: float
    ripple_frequency: float
    controller: int
    Kp: float
    Ki: float
    w_ref0: float
    w_ref_rate: float
    w_ref_end: float


def speed_reference(p: MotorParameters, t: float) -> float:
    """Ramp ``w_ref0 + rate t`` that stops at ``w_ref_end`` [rad/s] (constant when the rate is 0)."""
    if p.w_ref_rate == 0.0:
        return p.w_ref0
    w = p.w_ref0 + p.w_ref_rate * t
    return min(w, p.w_ref_end) if p.w_ref_rate > 0.0 else max(w, p.w_ref_end)


def motor_torque(p: MotorParameters, t: float, phi: float, w: float, e_int: float) -> float:
    """Drive torque [N m]: ``T_base (1 + r sin(k phi))`` or ``T_base (1 + r sin(Omega t))``.

    ``T_base = T0`` without controller, ``T0 + Kp (w_ref - w) + Ki e_int`` with it.
    """
    base = p.T0
    if p.controller:
        base += p.Kp * (speed_reference(p, t) - w) + p.Ki * e_int
    arg = p.ripple_frequency * t if p.ripple_frequency > 0.0 else p.ripple_order * phi
    return base * (1.0 + p.ripple * math.sin(arg))


def motor_rhs(p: MotorParameters, tau_shaft: float):
    """Right-hand side over ``y = [phi, w, E_drive, e_int]`` with the shaft torque held."""
    def rhs(t, y):
        phi, w, _, e_int = y
        torque = motor_torque(p, t, phi, w, e_int)
        return [w, (torque - tau_shaft) / p.J, torque * w, speed_reference(p, t) - w]
    return rhs


def shaft_torque(c: float, d: float, phi_a: float, w_a: float, phi_b: float, w_b: float,
                 lead: float = 0.0) -> float:
    """SpringDamper torque from flange a to b [N m]; ``lead`` [s] extrapolates the twist by ``lead (w_a - w_b)``."""
    dw = w_a - w_b
    return c * (phi_a - phi_b + lead * dw) + d * dw


def drag_torque(c0: float, c2: float, w_smooth: float, w: float) -> float:
    """Rotor drag ``c0 tanh(w / w_smooth) + c2 w |w|`` [N m] (opposes the rotation)."""
    return c0 * math.tanh(w / w_smooth) + c2 * w * abs(w)


def load_rhs(J: float, c0: float, c2: float, w_smooth: float, tau: float):
    """Right-hand side over ``y = [phi, w, E_drag]`` with the shaft torque held."""
    def rhs(t, y):
        w = y[1]
        drag = drag_torque(c0, c2, w_smooth, w)
        return [w, (tau - drag) / J, drag * w]
    return rhs
