"""The controller interface shared by offline simulation and the ROS nodes.

A controller is an outer loop that turns measurements and the reference into a motor-angle
reference theta_rm, plus the motor inner loop (:class:`~flexarm_core.control.motor.MotorPD`)
that turns theta_rm into the motor command V.  In ``digital`` mode (ROS graph, hardware) the
inner loop runs at the sample time inside the controller; in ``analog`` mode (offline
idealisation of the thesis' continuous inner loop) the simulator closes it inside the plant.

Batched shapes: measurements are ``(B,)`` arrays, the reference a ``(5,)`` or ``(B, 5)``
array of position..snap, outputs ``(B,)``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, Callable, ClassVar, TypeVar

import numpy as np
from numpy.typing import NDArray

from flexarm_core.errors import ConfigError

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Measurement:
    """One sample of the sensors.

    Attributes
    ----------
    t : float
        Sample time (s).
    theta_m : ndarray, shape (B,)
        Encoder motor angle, link side (rad).
    g_coup : ndarray, shape (B,)
        Coupling torque from the strain gauges (N m).
    theta_t : ndarray, shape (B,), optional
        Tip angle from an external sensor (the thesis' camera system), offline only; None on
        the ROS graph and the rig.
    """

    t: float
    theta_m: Array
    g_coup: Array
    theta_t: Array | None = None


class Controller(ABC):
    """Outer loop plus motor inner loop.

    Subclasses set :attr:`name` (or are registered under one), implement
    :meth:`motor_reference` and a classmethod ``from_config(cfg, context)`` (``cfg`` the
    scenario's ``controller`` mapping, ``context`` the scenario's build context: platform,
    sample time, payload), and may override :meth:`reset`, :meth:`status`,
    :meth:`set_payload` and ``configure(config)`` (new gains without a state reset).  What
    the ROS node and the study need of a kind is class data: :attr:`node_defaults`,
    :attr:`tunable`, :attr:`uses_payload_estimate`, :attr:`study`.
    """

    name: ClassVar[str] = ''
    #: the controller mapping a node runs when its scenario's controller is another kind
    #: (every key but ``type`` becomes a ROS parameter)
    node_defaults: ClassVar[dict[str, Any]] = {}
    #: keys declared as parameters even where the scenario's mapping leaves them out (their
    #: defaults from :attr:`node_defaults`)
    tunable: ClassVar[tuple[str, ...]] = ()
    #: tunable keys whose core default is the sample time (s): so taken where the
    #: scenario's mapping of this kind leaves them out, as flexarm simulate runs it
    sample_time_keys: ClassVar[tuple[str, ...]] = ()
    #: whether the node feeds it the payload estimator's ``payload`` (:meth:`set_payload`)
    uses_payload_estimate: ClassVar[bool] = False
    #: the mapping ``flexarm compare`` runs it with (designed at the nominal payload), None
    #: to leave it out of the study
    study: ClassVar[dict[str, Any] | None] = None

    def __init__(self, inner: 'Any') -> None:
        self.inner = inner
        self.batch = 1
        self.last_theta_rm: Array | None = None

    def reset(self, batch: int = 1) -> None:
        """Clear the internal state for ``batch`` parallel runs."""
        self.batch = int(batch)
        self.inner.reset(batch)

    @abstractmethod
    def motor_reference(self, meas: Measurement, ref: Array) -> Array:
        """Motor-angle reference theta_rm (rad), shape (B,)."""

    def command(self, meas: Measurement, ref: Array) -> Array:
        """Motor command V (volts), shape (B,), digital inner loop."""
        theta_rm = self.motor_reference(meas, ref)
        self.last_theta_rm = theta_rm
        return self.inner.command(theta_rm, meas)

    def status(self) -> dict[str, Any]:
        """Values worth publishing (gains in use, estimates); JSON-serialisable."""
        return {}

    def set_payload(self, payload: float) -> None:
        """A payload estimate (kg) arrived; the default ignores it."""

    @classmethod
    def node_config(cls, scenario_cfg: dict[str, Any] | None,
                    sample_time: float) -> dict[str, Any]:
        """The controller mapping a node of this kind runs on a scenario.

        The scenario's own mapping when it is of this kind, with the :attr:`tunable` keys
        it leaves out at their :attr:`node_defaults`; else :attr:`node_defaults`.
        """
        if scenario_cfg is None or scenario_cfg.get('type') != cls.name:
            return {**cls.node_defaults, 'type': cls.name}
        out = dict(scenario_cfg)
        for key in cls.tunable:
            out.setdefault(key, float(sample_time) if key in cls.sample_time_keys
                           else cls.node_defaults[key])
        return out

    def reference_delay(self) -> float:
        """How long after the reference's end the controller's own move ends (s).

        0 for a controller that follows the reference as given; an input shaper stretches
        it by its last impulse's time (:class:`flexarm_core.control.shaped.ShapedController`),
        so a residual vibration is measured from the end of the move it actually makes.
        """
        return 0.0


C = TypeVar('C', bound=type)
CONTROLLERS: dict[str, type[Controller]] = {}
"""Controller name -> class; filled by :func:`register` and :func:`load_plugins`."""
ENTRY_POINTS = 'flexarm.controllers'
"""The entry-point group of controller kinds: ``NAME = package.module:Class``."""
_plugins_loaded = False


def load_plugins(force: bool = False) -> dict[str, type[Controller]]:
    """Register every controller of the :data:`ENTRY_POINTS` group; returns the registry.

    The built-in kinds are in the group too (this package's own entry points); a package
    installed beside flexarm adds its kinds by naming them there.  A plugin that cannot be
    imported or is no :class:`Controller` raises ConfigError naming its entry point.
    """
    global _plugins_loaded
    if _plugins_loaded and not force:
        return CONTROLLERS
    from importlib.metadata import entry_points
    for ep in entry_points(group=ENTRY_POINTS):
        try:
            cls = ep.load()
        except Exception as exc:                  # the plugin's own import failing
            raise ConfigError(f'controller plugin {ep.name} = {ep.value} cannot be loaded: '
                              f'{exc}', key=ENTRY_POINTS) from exc
        if not (isinstance(cls, type) and issubclass(cls, Controller)):
            raise ConfigError(f'controller plugin {ep.name} = {ep.value} is no '
                              'flexarm_core.control.Controller subclass', key=ENTRY_POINTS)
        if not hasattr(cls, 'from_config'):
            raise ConfigError(f'controller plugin {ep.name} = {ep.value} has no '
                              'from_config(cfg, context)', key=ENTRY_POINTS)
        if CONTROLLERS.get(ep.name, cls) is not cls:
            raise ConfigError(f'controller plugin {ep.name} = {ep.value}: the name is taken '
                              f'by {CONTROLLERS[ep.name].__module__}', key=ENTRY_POINTS)
        cls.name = ep.name
        CONTROLLERS[ep.name] = cls
    _plugins_loaded = True
    return CONTROLLERS


def register(name: str) -> Callable[[C], C]:
    """Class decorator adding a controller to :data:`CONTROLLERS` under ``name``."""
    def deco(cls: C) -> C:
        cls.name = name
        CONTROLLERS[name] = cls
        return cls
    return deco


def build_controller(cfg: dict[str, Any], context: 'Any', source: str | None = None
                     ) -> Controller:
    """Build the controller named by ``cfg['type']`` with its ``from_config``."""
    load_plugins()
    kind = cfg.get('type')
    if kind not in CONTROLLERS:
        raise ConfigError(f'unknown controller {kind!r} (known: {", ".join(sorted(CONTROLLERS))})',
                          source, 'controller.type')
    try:
        return CONTROLLERS[kind].from_config(cfg, context)  # type: ignore[attr-defined]
    except ConfigError as exc:
        if exc.source is None and source is not None:
            raise ConfigError(str(exc), source) from None
        raise
