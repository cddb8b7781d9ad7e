"""Controllers: the laws of the C core by name, and the protocol a law
written in Python follows to run in the same loop.

A Python controller is an object with

``init() -> state``
    the initial controller state (any Python object);
``step(state, meas, ref, dt) -> (state, out)``
    one sample: ``meas`` is a :class:`Measurement`, ``ref`` a :class:`Reference`,
    ``dt`` the controller period [s]; ``out`` is either the torque, shape (3,)
    [N m], or a :class:`ControlOutput` carrying telemetry too.

This is the same explicit-state protocol as the C core's ``tt_*_init`` /
``tt_*_step``: nothing changes behind the caller's back.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from . import _core
from .scenario import Scenario

__all__ = ["CORE_CONTROLLERS", "PAPER_CONTROLLERS", "Controller", "ControlOutput", "Measurement", "Reference"]

#: The laws of the C core, by name, in the order of its registry (tt_registry.h).
CORE_CONTROLLERS: tuple[str, ...] = _core.LAWS
#: The paper's three laws (its Tables 1 and 2), as the registry marks them.
PAPER_CONTROLLERS: tuple[str, ...] = _core.PAPER_LAWS


@dataclass(frozen=True)
class Measurement:
    Z: np.ndarray      #: attitude [phi, theta, psi], shape (3,) [rad]
    Omega: np.ndarray  #: body rate, shape (3,) [rad/s]


@dataclass(frozen=True)
class Reference:
    yd: np.ndarray       #: commanded attitude, shape (3,) [rad]
    yd_dot: np.ndarray   #: its derivative, shape (3,) [rad/s]
    yd_ddot: np.ndarray  #: its second derivative, shape (3,) [rad/s^2]


def _zeros3() -> np.ndarray:
    return np.zeros(3)


@dataclass(frozen=True)
class ControlOutput:
    u: np.ndarray                                             #: torque, shape (3,) [N m]
    e1: np.ndarray = field(default_factory=_zeros3)      #: attitude error [rad]
    e2: np.ndarray = field(default_factory=_zeros3)      #: rate error [rad/s]
    v: np.ndarray = field(default_factory=_zeros3)       #: robust term [rad/s^2]
    th1_hat: float = 0.0
    th2_hat: float = 0.0
    r: float = 0.0
    theta_norm: float = 0.0


@runtime_checkable
class Controller(Protocol):
    def init(self) -> Any: ...

    def step(self, state: Any, meas: Measurement, ref: Reference, dt: float) -> tuple[Any, Any]: ...


def core_controller(name: str, scenario: Scenario):
    """A factory for _core.run that builds law ``name`` of the core's registry from the scenario."""
    if name not in CORE_CONTROLLERS:
        raise ValueError(f"unknown controller {name!r}; choose one of {', '.join(CORE_CONTROLLERS)}")

    def make(core: _core.Core):
        return core.setup_law(name, scenario)

    return make


def python_controller(controller: Controller):
    """A factory for _core.run that calls a Python controller from the C loop.

    An exception raised by the controller stops the run and is re-raised by
    :func:`tiltri.simulate` (kept in ``box['error']`` meanwhile).
    """
    box: dict[str, Any] = {"state": controller.init(), "error": None}

    def make(core: _core.Core):
        T = core.T

        def step(_params, _state, m, ref, dt, out):
            try:
                mm, rr = m.contents, ref.contents
                meas = Measurement(np.array(mm.Z[:]), np.array(mm.Omega[:]))
                r = Reference(np.array(rr.yd[:]), np.array(rr.yd_dot[:]), np.array(rr.yd_ddot[:]))
                box["state"], res = controller.step(box["state"], meas, r, float(dt))
                o = res if isinstance(res, ControlOutput) else ControlOutput(u=np.asarray(res, float))
                oc = out.contents
                for name in ("u", "e1", "e2", "v"):
                    vec = np.asarray(getattr(o, name), float)
                    if vec.shape != (3,):
                        raise ValueError(f"controller output {name} must have shape (3,), got {vec.shape}")
                    getattr(oc, name)[:] = tuple(vec)
                oc.th1_hat, oc.th2_hat, oc.r, oc.theta_norm = o.th1_hat, o.th2_hat, o.r, o.theta_norm
                return _core.Status.OK
            except BaseException as exc:  # noqa: BLE001 - carried across the C frame, re-raised there
                box["error"] = exc
                return _core.Status.ERR_CALLBACK

        cb = T.StepFn(step)
        ctrl = T.Controller(cb, None, None, None, 0)
        ctrl._keep = (cb,)
        return ctrl, 0

    return make, box
