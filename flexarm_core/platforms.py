"""Typed, frozen, validated platform parameter sets (thesis section 2.6, Tables 2.1-2.6).

A platform file ``config/platforms/NAME.yaml`` has the sections ``actuator``, ``link``,
``payload``, ``sensors`` and optionally ``nonlinear``.  Every value is SI.  Loading refuses
an unknown key, a missing key or a value outside its bound, naming the file, the dotted key
and the bound.

Conventions
-----------
Angles and torques inside flexarm are link side (after the gear).  The actuator constants
``jm`` and ``nu`` are stored motor side, as Table 2.4 gives them; a file may give them link
side with ``inertia_side: link`` (Table 2.3 is read that way, see docs/platforms.md).
Link-side values are ``jm nr^2`` and ``nu nr^2`` (from (2.1)-(2.2)).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
import math
from pathlib import Path
from typing import Any

import yaml

from flexarm_core.errors import ConfigError
from flexarm_core.paths import config_dir
from flexarm_core.validate import check_keys, non_negative, positive


@dataclass(frozen=True)
class Actuator:
    """Geared DC motor with current amplifier, eq. (2.1)-(2.7).

    Attributes
    ----------
    jm : float
        Motor inertia, motor side (kg m^2).
    nu : float
        Viscous friction, motor side (N m s).
    km : float
        Motor constant of the platform (N m / V).
    km_thesis : float
        Motor constant that reproduces the thesis' gains (N m / V); equals ``km`` unless
        the platform file says otherwise (composite rig: 0.226, see THESIS-NOTES).
    nr : float
        Gear reduction ratio (-).
    v_max : float
        Command range, |V| <= v_max (V).
    coulomb : float
        Coulomb friction torque, motor side (N m), (2.1).
    """

    jm: float
    nu: float
    km: float
    nr: float
    v_max: float
    km_thesis: float = 0.0
    coulomb: float = 0.0

    def __post_init__(self) -> None:
        for key in ('jm', 'km', 'nr', 'v_max'):
            positive(getattr(self, key), f'actuator.{key}')
        non_negative(self.nu, 'actuator.nu')
        non_negative(self.coulomb, 'actuator.coulomb')
        if self.km_thesis == 0.0:
            object.__setattr__(self, 'km_thesis', self.km)
        positive(self.km_thesis, 'actuator.km_thesis')

    @property
    def j_link(self) -> float:
        """Motor inertia seen from the link side, ``jm nr^2`` (kg m^2)."""
        return self.jm * self.nr ** 2

    @property
    def nu_link(self) -> float:
        """Viscous friction seen from the link side, ``nu nr^2`` (N m s)."""
        return self.nu * self.nr ** 2

    @property
    def torque_gain(self) -> float:
        """Link-side torque per volt, ``km nr`` (N m / V)."""
        return self.km * self.nr


@dataclass(frozen=True)
class Link:
    """Slender beam (Tables 2.1, 2.2, 2.5, 2.6).

    Attributes
    ----------
    youngs_modulus : float
        E (Pa).
    iz : float
        Cross-section second moment of area (m^4).
    length : float
        l (m).
    mass : float
        Beam mass m_b (kg).
    diameter : float
        Outer diameter used for the surface strain (m); solid round rod by default,
        ``(64 Iz / pi)^(1/4)``.
    yield_strength : float
        Tensile yield strength sigma_e (Pa), 0 if unknown.
    """

    youngs_modulus: float
    iz: float
    length: float
    mass: float
    diameter: float = 0.0
    yield_strength: float = 0.0

    def __post_init__(self) -> None:
        for key in ('youngs_modulus', 'iz', 'length', 'mass'):
            positive(getattr(self, key), f'link.{key}')
        non_negative(self.yield_strength, 'link.yield_strength')
        if self.diameter == 0.0:
            object.__setattr__(self, 'diameter', (64.0 * self.iz / math.pi) ** 0.25)
        positive(self.diameter, 'link.diameter')

    @property
    def ei(self) -> float:
        """Flexural rigidity E Iz (N m^2)."""
        return self.youngs_modulus * self.iz

    @property
    def stiffness(self) -> float:
        """Massless-beam stiffness c = 3 E Iz / l (N m / rad), eq. (2.38)."""
        return 3.0 * self.ei / self.length


@dataclass(frozen=True)
class PayloadRange:
    """Tip payload (kg) and its rotational inertia (kg m^2)."""

    nominal: float
    min: float
    max: float
    inertia: float = 0.0

    def __post_init__(self) -> None:
        for key in ('nominal', 'min', 'max'):
            positive(getattr(self, key), f'payload.{key}')
        non_negative(self.inertia, 'payload.inertia')
        if not self.min <= self.nominal <= self.max:
            raise ConfigError(
                f'must satisfy min <= nominal <= max, got {self.min} <= {self.nominal} '
                f'<= {self.max}', key='payload.nominal')


@dataclass(frozen=True)
class Sensors:
    """Encoder and strain-gauge bridge.

    Attributes
    ----------
    encoder_resolution : float
        Motor-angle quantum, link side (rad); 0 disables quantisation.
    gauge_factor : float
        Strain-gauge factor (-).
    bridge_excitation : float
        Wheatstone bridge excitation (V).
    amplifier_gain : float
        Strain amplifier gain (V/V).
    strain_noise_std : float
        Standard deviation of the gauge noise, expressed as coupling torque (N m).
    """

    encoder_resolution: float = 0.0
    gauge_factor: float = 2.0
    bridge_excitation: float = 2.0
    amplifier_gain: float = 1000.0
    strain_noise_std: float = 0.0

    def __post_init__(self) -> None:
        non_negative(self.encoder_resolution, 'sensors.encoder_resolution')
        for key in ('gauge_factor', 'bridge_excitation', 'amplifier_gain'):
            positive(getattr(self, key), f'sensors.{key}')
        non_negative(self.strain_noise_std, 'sensors.strain_noise_std')


@dataclass(frozen=True)
class NonlinearParams:
    """Identified large-deflection parameters of (2.65)-(2.67), Table 2.6.

    ``alpha`` (1/s^2) and ``beta`` (1/(s^2 rad^2)) are already divided by m l^2; ``xi``
    (1/s) is the damping; ``gamma`` (-) shapes the tip radius (2.66).  ``payload`` is the
    mass (kg) they were identified with; other payloads scale alpha and beta by
    ``payload / m``.
    """

    alpha: float
    beta: float
    xi: float
    gamma: float
    payload: float

    def __post_init__(self) -> None:
        positive(self.alpha, 'nonlinear.alpha')
        non_negative(self.beta, 'nonlinear.beta')
        non_negative(self.xi, 'nonlinear.xi')
        non_negative(self.gamma, 'nonlinear.gamma')
        positive(self.payload, 'nonlinear.payload')


@dataclass(frozen=True)
class SafetyLimits:
    """Divergence limits of the plant and the bridge (section ``limits`` of a platform file).

    Attributes
    ----------
    motor_angle : float
        Largest magnitude of the motor angle, link side (rad); default one turn.
    deflection : float
        Largest magnitude of the beam deflection theta_m - theta_t, from the gauge as
        G / c (rad); default 0.5 rad: 2.5 times the design bound of the material limit
        (3.26), 2.3 times the largest deflection of the shipped manoeuvres (0.22 rad, the
        robust carbon move).
    saturation_time : float
        Longest uninterrupted time the command may stay saturated (s).
    tracking_error : float
        Largest distance of the tip (theta_m - deflection) from the reference (rad); default
        0.5 rad, the deflection bound: a loop that follows a feasible reference lags it by
        less than the beam may deflect (the shipped manoeuvres: at most 0.27 rad).
    motor_speed : float
        Largest motor speed, link side (rad/s); 0 (the default) = half the no-load speed
        km v_max / (nu nr) of the actuator (2.1)-(2.2): the speed the full command holds
        against the viscous friction, twice what the fastest shipped manoeuvre needs.
    """

    motor_angle: float = 2.0 * math.pi
    deflection: float = 0.5
    saturation_time: float = 0.5
    tracking_error: float = 0.5
    motor_speed: float = 0.0

    def __post_init__(self) -> None:
        for key in ('motor_angle', 'deflection', 'saturation_time', 'tracking_error'):
            positive(getattr(self, key), f'limits.{key}')
        if not (math.isfinite(self.motor_speed) and self.motor_speed >= 0.0):
            raise ConfigError(f'must be >= 0 rad/s (0: derived), got {self.motor_speed!r}',
                              key='limits.motor_speed')


@dataclass(frozen=True)
class Platform:
    """One rig: actuator, link, payload range, sensors, optional nonlinear parameters."""

    name: str
    actuator: Actuator
    link: Link
    payload: PayloadRange
    sensors: Sensors = field(default_factory=Sensors)
    nonlinear: NonlinearParams | None = None
    limits: SafetyLimits = field(default_factory=SafetyLimits)
    description: str = ''
    source: str = ''

    def with_km(self, km: float) -> 'Platform':
        """Return a copy whose motor constant is ``km`` (N m / V)."""
        return replace(self, actuator=replace(self.actuator, km=positive(km, 'km')))

    def safety_limits(self) -> SafetyLimits:
        """The platform's :class:`SafetyLimits` with the derived defaults filled in."""
        lim = self.limits
        if lim.motor_speed > 0:
            return lim
        act = self.actuator
        no_load = act.km * act.v_max / (act.nu * act.nr)
        return replace(lim, motor_speed=0.5 * no_load)

    def omega0(self, payload: float | None = None) -> float:
        """Natural frequency of the massless-beam model (rad/s), eq. (2.41)."""
        m = self.payload.nominal if payload is None else positive(payload, 'payload')
        return math.sqrt(self.link.stiffness / (m * self.link.length ** 2))


_SECTIONS = {
    'actuator': ({'jm', 'nu', 'km', 'km_thesis', 'nr', 'v_max', 'coulomb', 'inertia_side'},
                 {'jm', 'nu', 'km', 'nr', 'v_max'}),
    'link': ({'youngs_modulus', 'iz', 'length', 'mass', 'density', 'diameter',
              'yield_strength'}, {'youngs_modulus', 'iz', 'length'}),
    'payload': ({'nominal', 'min', 'max', 'inertia'}, {'nominal', 'min', 'max'}),
    'sensors': ({'encoder_resolution', 'gauge_factor', 'bridge_excitation', 'amplifier_gain',
                 'strain_noise_std'}, set()),
    'nonlinear': ({'alpha', 'beta', 'xi', 'gamma', 'payload'},
                  {'alpha', 'beta', 'xi', 'gamma'}),
    'limits': ({'motor_angle', 'deflection', 'saturation_time', 'tracking_error',
                'motor_speed'}, set()),
}
_TOP = {'name', 'description', 'source', 'variant_of', 'identification'} | set(_SECTIONS)
"""Top-level keys; ``identification`` (what ``flexarm identify`` found) is kept for the
reader and not used."""


def platform_from_dict(data: dict[str, Any], source: str | None = None) -> Platform:
    """Build a :class:`Platform` from a mapping, validating every key.

    Raises
    ------
    ConfigError
        Naming ``source``, the dotted key and the bound.
    """
    check_keys(data, _TOP, {'name', 'actuator', 'link', 'payload'}, '', source)
    sections: dict[str, dict[str, Any]] = {}
    for sec, (allowed, required) in _SECTIONS.items():
        if sec not in data:
            continue
        check_keys(data[sec], allowed, required, sec, source)
        sections[sec] = dict(data[sec])
    try:
        act = sections['actuator']
        side = act.pop('inertia_side', 'motor')
        if side not in ('motor', 'link'):
            raise ConfigError("must be 'motor' or 'link'", key='actuator.inertia_side')
        nr = positive(act['nr'], 'actuator.nr')
        if side == 'link':
            act['jm'] = positive(act['jm'], 'actuator.jm') / nr ** 2
            act['nu'] = non_negative(act['nu'], 'actuator.nu') / nr ** 2
        actuator = Actuator(**{k: float(v) for k, v in act.items()})
        lk = sections['link']
        if ('mass' in lk) == ('density' in lk):
            raise ConfigError('give exactly one of link.mass and link.density', key='link.mass')
        if 'density' in lk:
            rho = positive(lk.pop('density'), 'link.density')
            iz = positive(lk['iz'], 'link.iz')
            d = float(lk.get('diameter', (64.0 * iz / math.pi) ** 0.25))
            lk['mass'] = rho * math.pi * d ** 2 / 4.0 * positive(lk['length'], 'link.length')
        link = Link(**{k: float(v) for k, v in lk.items()})
        payload = PayloadRange(**{k: float(v) for k, v in sections['payload'].items()})
        sensors = Sensors(**{k: float(v) for k, v in sections.get('sensors', {}).items()})
        limits = SafetyLimits(**{k: float(v) for k, v in sections.get('limits', {}).items()})
        nonlinear = None
        if 'nonlinear' in sections:
            nl = {k: float(v) for k, v in sections['nonlinear'].items()}
            nl.setdefault('payload', payload.nominal)
            nonlinear = NonlinearParams(**nl)
    except ConfigError as exc:
        raise ConfigError(str(exc), source) from None
    except (TypeError, ValueError) as exc:
        raise ConfigError(str(exc), source) from None
    return Platform(name=str(data['name']), actuator=actuator, link=link, payload=payload,
                    sensors=sensors, nonlinear=nonlinear, limits=limits,
                    description=str(data.get('description', '')),
                    source=str(data.get('source', '')))


def load_yaml(path: Path) -> Any:
    """Read a YAML file, turning parse errors into :class:`ConfigError`."""
    try:
        with open(path, encoding='utf-8') as fh:
            return yaml.safe_load(fh)
    except OSError as exc:
        raise ConfigError(f'cannot read: {exc.strerror}', str(path)) from None
    except yaml.YAMLError as exc:
        raise ConfigError(f'invalid YAML: {exc}', str(path)) from None


def available_platforms() -> list[str]:
    """Names of the platforms shipped in ``config/platforms``."""
    return sorted(p.stem for p in (config_dir() / 'platforms').glob('*.yaml'))


def load_platform(name_or_path: str | Path) -> Platform:
    """Load a platform by name (``carbon_fibre``) or by path to a YAML file."""
    path = Path(name_or_path)
    if path.suffix not in ('.yaml', '.yml'):
        path = config_dir() / 'platforms' / f'{name_or_path}.yaml'
        if not path.is_file():
            raise ConfigError(
                f'unknown platform {str(name_or_path)!r} (available: '
                f'{", ".join(available_platforms())})', key='platform')
    data = load_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError('expected a mapping at the top level', str(path))
    return platform_from_dict(data, str(path))
