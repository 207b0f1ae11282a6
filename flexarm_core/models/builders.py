"""Build a plant model from a scenario's ``model`` mapping."""

from __future__ import annotations

from typing import Any, Callable

from flexarm_core.errors import ConfigError
from flexarm_core.models.base import PlantModel
from flexarm_core.models.distributed import distributed_model
from flexarm_core.models.lumped import lumped_model, single_mass_model, two_mass_model
from flexarm_core.models.nonlinear import nonlinear_chain_model, nonlinear_model
from flexarm_core.platforms import Platform
from flexarm_core.validate import check_keys

_COMMON = {'type', 'damping', 'damping_mode'}
MODEL_TYPES: dict[str, tuple[set[str], Callable[..., PlantModel]]] = {
    'single_mass': (_COMMON | {'stiffness'}, single_mass_model),
    'two_mass': (_COMMON | {'tip_inertia'}, two_mass_model),
    'lumped': (_COMMON | {'n', 'tip_inertia'}, lumped_model),
    'distributed': (_COMMON | {'modes', 'tip_inertia'}, distributed_model),
    'nonlinear': ({'type', 'damping_mode', 'substeps', 'alpha', 'beta', 'xi', 'gamma'},
                  nonlinear_model),
    'nonlinear_chain': ({'type', 'damping_mode', 'substeps', 'k_a', 'j_a'},
                        nonlinear_chain_model),
}
"""Model name -> (allowed keys, builder)."""


def build_model(platform: Platform, payload: float, spec: dict[str, Any] | str,
                source: str | None = None) -> PlantModel:
    """Build the plant named by ``spec['type']`` for ``payload`` (kg).

    ``spec`` may be a bare type name.  Other keys are the builder's keyword arguments.
    """
    if isinstance(spec, str):
        spec = {'type': spec}
    kind = spec.get('type', 'single_mass') if isinstance(spec, dict) else None
    if kind not in MODEL_TYPES:
        raise ConfigError(f'unknown model {kind!r} (known: {", ".join(MODEL_TYPES)})',
                          source, 'model.type')
    allowed, builder = MODEL_TYPES[kind]
    check_keys(spec, allowed, set(), 'model', source)
    kwargs = {k: v for k, v in spec.items() if k != 'type'}
    try:
        return builder(platform, payload, **kwargs)
    except ConfigError as exc:
        raise ConfigError(str(exc), source) from None
