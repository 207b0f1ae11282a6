"""Scenarios: one YAML file describes one run (or a batch of runs).

Keys (all SI)::

    platform: carbon_fibre          # name in config/platforms or a path
    km: platform                    # plant motor constant: platform | thesis | N m/V
    v_max: 2.0                      # optional override of the command range (V)
    payload: 0.06082                # kg, or nominal (the default): the platform's nominal
    model: {type: single_mass}      # see flexarm_core.models.MODEL_TYPES
    sample_time: 0.002              # s
    duration: 3.0                   # s
    reference: {type: ramp, target: 1.0, slope: 1.0, t0: 0.1}
    controller: {type: motor_pd, a: 0.02, km: thesis, inner_loop: digital}
    noise: {strain_std: 0.0, seed: 0}   # gauge noise as torque (N m), RNG seed
    sensors: {encoder: true, gauge_offset: 0.0}
    initial: {deflection: 0.0}      # initial tip deflection theta_t - theta_m (rad)
    batch: 1                        # runs with independent noise
    payloads: [0.02, 0.06]          # optional sweep: len(payloads) x batch runs
    hold: zoh                       # zoh | exact (analog inner loop, open-loop controller)
    command_delay: 0                # samples before the plant applies a digital command

``--set KEY=VALUE`` (dotted keys) overrides any field; values are parsed as YAML.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any

import yaml

from flexarm_core.control import build_controller
from flexarm_core.control.base import Controller
from flexarm_core.errors import ConfigError
from flexarm_core.metrics import compute_metrics
from flexarm_core.models import build_model
from flexarm_core.models.base import PlantModel
from flexarm_core.paths import config_dir
from flexarm_core.platforms import load_platform, load_yaml, Platform
from flexarm_core.sensors import Encoder, StrainCalibration, StrainGauge
from flexarm_core.simulation import SensorSetup, simulate, SimulationResult
from flexarm_core.trajectory.reference import Reference, reference_from_config
from flexarm_core.validate import as_float, check_keys, non_negative, positive

TOP_KEYS = {'name', 'description', 'platform', 'km', 'payload', 'model', 'sample_time',
            'duration', 'reference', 'controller', 'noise', 'sensors', 'initial', 'batch',
            'hold', 'payloads', 'v_max', 'command_delay'}
REQUIRED = {'platform', 'duration', 'reference', 'controller'}


@dataclass(frozen=True)
class ControllerContext:
    """What a controller's ``from_config`` may use."""

    platform: Platform
    payload: float
    dt: float
    plant: PlantModel
    reference: Reference
    source: str | None = None
    gauge_noise: float = 0.0
    """N m: the standard deviation of the gauge noise the scenario simulates (0: none)."""
    model_spec: dict[str, Any] | None = None
    """The scenario's ``model`` mapping (a design for the plant's modes builds it again)."""


@dataclass(frozen=True)
class Scenario:
    """A validated scenario.  Build with :func:`load_scenario` or :func:`scenario_from_dict`."""

    data: dict[str, Any]
    platform: Platform
    payload: float
    sample_time: float
    duration: float
    noise_std: float
    seed: int | None
    batch: int
    encoder: bool
    gauge_offset: float
    initial_deflection: float
    source: str | None = None
    name: str = ''
    batch_payloads: tuple[float, ...] = ()

    @property
    def runs(self) -> int:
        """Runs simulated: batch, or len(payloads) x batch for a payload sweep."""
        return self.batch * max(1, len(self.batch_payloads))

    def run_payloads(self) -> list[float]:
        """True payload of every run (kg), payload-major."""
        if not self.batch_payloads:
            return [self.payload] * self.batch
        return [m for m in self.batch_payloads for _ in range(self.batch)]

    def build_plants(self) -> list[PlantModel]:
        """One plant per run of a payload sweep."""
        cache: dict[float, PlantModel] = {}
        out = []
        for m in self.run_payloads():
            if m not in cache:
                cache[m] = self.build_plant(m)
            out.append(cache[m])
        return out

    @property
    def model_spec(self) -> dict[str, Any]:
        """The ``model`` mapping."""
        spec = self.data.get('model', {'type': 'single_mass'})
        return {'type': spec} if isinstance(spec, str) else dict(spec)

    def build_plant(self, payload: float | None = None) -> PlantModel:
        """Plant model for ``payload`` (kg), default the scenario's."""
        return build_model(self.platform, self.payload if payload is None else payload,
                           self.model_spec, self.source)

    def build_reference(self) -> Reference:
        """The tip reference."""
        return build_reference(self.data['reference'], self, self.source)

    def build_controller(self, plant: PlantModel | None = None,
                         reference: Reference | None = None,
                         config: dict[str, Any] | None = None) -> Controller:
        """A fresh controller (same object type the ROS node wraps).

        ``config``: a controller mapping instead of the scenario's (a node's parameters).
        """
        plant = self.build_plant() if plant is None else plant
        ref = self.build_reference() if reference is None else reference
        ctx = ControllerContext(self.platform, self.payload, self.sample_time, plant, ref,
                                self.source, float(self.noise_std), self.model_spec)
        cfg = dict(self.data['controller']) if config is None else dict(config)
        return build_controller(cfg, ctx, self.source)

    def sensors(self) -> SensorSetup:
        """Encoder, gauge and the controller's calibration (exact, tared)."""
        enc = Encoder(self.platform.sensors.encoder_resolution if self.encoder else 0.0)
        gauge = StrainGauge.for_platform(self.platform, self.noise_std, self.gauge_offset)
        return SensorSetup(enc, gauge, StrainCalibration(gauge.gain, gauge.offset), self.seed)

    @property
    def inner_loop(self) -> str:
        """``digital`` or ``analog``."""
        return str(self.data['controller'].get('inner_loop', 'digital'))

    def run(self, command_age: Any = None) -> tuple[SimulationResult, dict[str, Any]]:
        """Simulate; return the result and the metrics (arrays of shape (B,)).

        ``command_age`` (shape (N,)): the age of the command applied at each sample, -1 for
        0 V (a realtime record replayed, see :func:`~flexarm_core.simulation.simulate`).
        """
        plant = self.build_plant()
        ref = self.build_reference()
        ctrl = self.build_controller(plant, ref)
        x0 = None
        if self.initial_deflection:
            x0 = plant.initial_state(ref.start, ref.start + self.initial_deflection)
        act = self.platform.actuator
        res = simulate(self.build_plants() if self.batch_payloads else plant, ctrl, ref,
                       self.duration, self.sample_time, self.sensors(),
                       act.v_max, batch=self.runs, inner_loop=self.inner_loop,
                       coulomb_torque=act.coulomb * act.nr, x0=x0,
                       log=getattr(ctrl, 'log_values', None),
                       hold=str(self.data.get('hold', 'zoh')),
                       command_delay=self.data.get('command_delay', 0),
                       command_age=command_age)
        res.info.update({'platform': self.platform.name, 'payload': self.payload,
                         'scenario': self.name})
        metrics = compute_metrics(res.t, res.theta_t, res.reference[:, 0], res.command,
                                  res.outputs['omega_m'], ref.target, ref.start,
                                  ref.end_time, act.torque_gain)
        return res, metrics


REFERENCE_BUILDERS: dict[str, Any] = {}
"""Reference types beyond :func:`reference.reference_from_config`'s: name ->
callable(cfg, scenario, source) -> Reference.  ``polynomial`` (trajectory_scenario) and
``identification`` (identification) are entered on first use, imported here; the builders
never import this module (no import circle); a caller may register its own."""


def build_reference(cfg: dict[str, Any], scenario: Scenario, source: str | None) -> Reference:
    """Build a reference from its mapping, via :data:`REFERENCE_BUILDERS` when registered."""
    if not isinstance(cfg, dict):
        raise ConfigError('expected a mapping', source, 'reference')
    kind = cfg.get('type', 'step')
    # registered here too: a Scenario unpickled in another process (the planner's delay
    # margin) never ran scenario_from_dict there
    _register_references()
    if kind in REFERENCE_BUILDERS:
        return REFERENCE_BUILDERS[kind](cfg, scenario, source)
    return reference_from_config(cfg, source)


def set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    """Set ``data['a']['b'] = value`` for ``key = 'a.b'``, creating mappings as needed."""
    parts = key.split('.')
    cur = data
    for p in parts[:-1]:
        nxt = cur.get(p)
        if nxt is None:
            nxt = cur[p] = {}
        elif not isinstance(nxt, dict):
            raise ConfigError(f'cannot set a sub-key of a non-mapping ({p} = {nxt!r})',
                              key=key)
        cur = nxt
    cur[parts[-1]] = value


def parse_override(text: str) -> tuple[str, Any]:
    """Split ``KEY=VALUE`` and parse VALUE as YAML."""
    if '=' not in text:
        raise ConfigError(f'expected KEY=VALUE, got {text!r}', key='--set')
    key, _, raw = text.partition('=')
    key = key.strip()
    if not key:
        raise ConfigError(f'empty key in {text!r}', key='--set')
    try:
        return key, yaml.safe_load(raw)
    except yaml.YAMLError as exc:
        raise ConfigError(f'cannot parse value {raw!r}: {exc}', key=key) from None


def scenario_from_dict(data: dict[str, Any], source: str | None = None,
                       overrides: list[str] | None = None) -> Scenario:
    """Validate a scenario mapping (after applying ``KEY=VALUE`` overrides)."""
    import copy
    _register_references()
    if not isinstance(data, dict):
        raise ConfigError('expected a mapping at the top level', source)
    data = copy.deepcopy(data)
    for ov in overrides or []:
        k, v = parse_override(ov)
        set_dotted(data, k, v)
    check_keys(data, TOP_KEYS, REQUIRED, '', source)
    try:
        platform = load_platform(data['platform'])
    except ConfigError as exc:
        raise ConfigError(str(exc), source if exc.source is None else None) from None
    km_sel = data.get('km', 'platform')
    if km_sel == 'thesis':
        platform = platform.with_km(platform.actuator.km_thesis)
    elif km_sel != 'platform':
        platform = platform.with_km(positive(km_sel, 'km', source))
    if 'v_max' in data:
        from dataclasses import replace as _replace
        platform = _replace(platform, actuator=_replace(
            platform.actuator, v_max=positive(data['v_max'], 'v_max', source)))
    hold = data.get('hold', 'zoh')
    if hold not in ('zoh', 'exact'):
        raise ConfigError(f"must be 'zoh' or 'exact', got {hold!r}", source, 'hold')
    delay = data.get('command_delay', 0)
    if not isinstance(delay, int) or isinstance(delay, bool) or delay < 0:
        raise ConfigError(f'must be an integer >= 0 (samples), got {delay!r}', source,
                          'command_delay')
    payload = data.get('payload', 'nominal')
    # 'nominal' (or no key): the platform's nominal payload (an identified file's: the
    # identified one)
    payload = positive(platform.payload.nominal if payload == 'nominal' else payload,
                       'payload', source)
    dt = positive(data.get('sample_time', 0.002), 'sample_time', source)
    duration = positive(data.get('duration'), 'duration', source)
    if duration < dt:
        raise ConfigError(f'must be >= sample_time = {dt}', source, 'duration')
    if not isinstance(data.get('controller'), dict) or 'type' not in data['controller']:
        raise ConfigError('expected a mapping with a type', source, 'controller')
    noise = data.get('noise', {}) or {}
    check_keys(noise, {'strain_std', 'strain_variance', 'seed'}, set(), 'noise', source)
    if 'strain_std' in noise and 'strain_variance' in noise:
        raise ConfigError('give strain_std or strain_variance, not both', source,
                          'noise.strain_std')
    std = non_negative(noise.get('strain_std', 0.0), 'noise.strain_std', source)
    if 'strain_variance' in noise:
        std = math.sqrt(non_negative(noise['strain_variance'], 'noise.strain_variance',
                                     source))
    seed = noise.get('seed', 0)
    if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool) or seed < 0):
        raise ConfigError(f'must be a non-negative integer or null, got {seed!r}', source,
                          'noise.seed')
    sens = data.get('sensors', {}) or {}
    check_keys(sens, {'encoder', 'gauge_offset'}, set(), 'sensors', source)
    init = data.get('initial', {}) or {}
    check_keys(init, {'deflection'}, set(), 'initial', source)
    batch = data.get('batch', 1)
    if not isinstance(batch, int) or isinstance(batch, bool) or batch < 1:
        raise ConfigError(f'must be an integer >= 1, got {batch!r}', source, 'batch')
    sweep = data.get('payloads') or []
    if not isinstance(sweep, list):
        raise ConfigError('expected a list of payloads (kg)', source, 'payloads')
    sweep_t = tuple(positive(m, f'payloads[{i}]', source) for i, m in enumerate(sweep))
    sc = Scenario(data=data, platform=platform, payload=payload, sample_time=dt,
                  duration=duration, noise_std=std, seed=seed, batch=batch,
                  encoder=bool(sens.get('encoder', True)),
                  gauge_offset=as_float(sens.get('gauge_offset', 0.0), 'sensors.gauge_offset',
                                        source),
                  initial_deflection=as_float(init.get('deflection', 0.0),
                                              'initial.deflection', source),
                  source=source, name=str(data.get('name', Path(source).stem if source
                                                   else '')), batch_payloads=sweep_t)
    # build everything once so that a bad model, reference or controller fails now
    plant = sc.build_plant()
    ref = sc.build_reference()
    sc.build_controller(plant, ref)
    return sc


def default_scenario_path() -> Path:
    """``config/scenarios/default.yaml``."""
    return config_dir() / 'scenarios' / 'default.yaml'


def _register_references() -> None:
    """Enter the core's own reference builders into :data:`REFERENCE_BUILDERS`."""
    from flexarm_core.identification.experiment import identification_reference
    from flexarm_core.trajectory.scenario import polynomial_reference
    REFERENCE_BUILDERS.setdefault('polynomial', polynomial_reference)
    REFERENCE_BUILDERS.setdefault('identification', identification_reference)


def load_scenario(path: str | Path | None = None, overrides: list[str] | None = None
                  ) -> Scenario:
    """Load and validate a scenario file (default: the default scenario)."""
    p = Path(path) if path is not None else default_scenario_path()
    if not p.suffix and not p.exists():
        cand = config_dir() / 'scenarios' / f'{p}.yaml'
        if cand.exists():
            p = cand
    data = load_yaml(p)
    return scenario_from_dict(data, str(p), overrides)
