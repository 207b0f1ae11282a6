"""The ROS 2 launch YAML frontend, the subset flexarm's launch files use (no ROS needed).

``ros2 launch flexarm_ros sim.launch.yaml`` (launch_yaml) and ``flexarm launch`` read the
same files.  Supported::

    launch:
    - arg: {name: controller, default: robust, description: ...}
    - node:
        pkg: flexarm_ros
        exec: $(var controller)_controller
        name: ...                 # optional
        namespace: $(var namespace)
        if: $(var rviz)           # optional (or unless:): true/false, 1/0 after substitution
        on_exit: shutdown         # optional: the launch ends when this node ends
        param:
        - from: $(find-pkg-share flexarm_ros)/config/params/plant_sim.yaml
        - {name: scenario, value: $(var scenario)}
        remap:
        - {from: goal, to: target}
        ros_args: ...             # optional, extra --ros-args text

Substitutions: ``$(var NAME)``, ``$(find-pkg-share PKG)``, ``$(env NAME [DEFAULT])``,
``$(dirname)``, ``$(command 'CMD ARGS')`` (the command's output; only for a node that is
started), innermost first.  A parameter value given as text is read as YAML after
substitution (what launch_ros does), so ``'0.5'`` is a double and ``'true'`` a bool.
Anything outside the subset is refused with the key that is not understood, never skipped.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import os
from pathlib import Path
import re
import shlex
from typing import Any

import yaml

from flexarm_core.errors import ConfigError

_SUBST = re.compile(r'\$\(([a-z-]+)((?:\s+[^)\s$]+)*)\s*\)')
NODE_KEYS = {'pkg', 'exec', 'name', 'namespace', 'param', 'remap', 'on_exit', 'output',
             'ros_args', 'args', 'if', 'unless'}
ARG_KEYS = {'name', 'default', 'description'}


@dataclass(frozen=True)
class NodeSpec:
    """One ``node`` of a launch file, substitutions resolved."""

    pkg: str
    executable: str
    name: str | None = None
    namespace: str | None = None
    params: tuple[tuple[str, Any], ...] = ()       # ('file', path) or (name, value), in order
    remaps: tuple[tuple[str, str], ...] = ()
    shutdown_on_exit: bool = False
    ros_args: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        """The node's name in the launcher's log (its name, else its executable)."""
        return self.name or self.executable

    def ros_arguments(self) -> list[str]:
        """``--ros-args ...`` of this node: name, namespace, params (in order), remaps."""
        out = ['--ros-args']
        if self.name:
            out += ['-r', f'__node:={self.name}']
        if self.namespace:
            out += ['-r', f'__ns:={self.namespace}']
        for key, value in self.params:
            if key == 'file':
                out += ['--params-file', str(value)]
            else:
                out += ['-p', f'{key}:={param_text(value)}']
        for src, dst in self.remaps:
            out += ['-r', f'{src}:={dst}']
        return out + list(self.ros_args)


@dataclass(frozen=True)
class LaunchPlan:
    """A parsed launch file: its declared arguments (resolved) and nodes."""

    path: Path
    args: dict[str, str] = field(default_factory=dict)
    nodes: tuple[NodeSpec, ...] = ()


def param_text(value: Any) -> str:
    """A parameter value as ``-p name:=TEXT`` wants it (YAML flow, quoted where needed)."""
    text = yaml.safe_dump(value, default_flow_style=True, width=1 << 20).strip()
    return text.removesuffix('...').strip()


def find_pkg_share(pkg: str) -> Path:
    """``$(find-pkg-share PKG)``: the ament index; flexarm_ros also from its source tree."""
    if pkg == 'flexarm_ros':
        from flexarm_core.paths import share_dir
        return share_dir()
    try:
        from ament_index_python.packages import get_package_share_directory
        return Path(get_package_share_directory(pkg))
    except Exception as exc:        # PackageNotFoundError, no ament_index_python
        raise ConfigError(f'$(find-pkg-share {pkg}): package not found ({exc})') from exc


def substitute(text: str, args: dict[str, str], where: str, path: Path) -> str:
    """Resolve the substitutions of one string."""
    def one(m: re.Match[str]) -> str:
        kind, rest = m.group(1), m.group(2).split()
        if kind == 'var':
            if len(rest) != 1:
                raise ConfigError(f'{path}: {where}: $(var NAME) takes one name')
            if rest[0] not in args:
                raise ConfigError(f'{path}: {where}: launch argument {rest[0]!r} is not '
                                  f'declared (declared: {", ".join(args) or "none"})')
            return args[rest[0]]
        if kind == 'find-pkg-share' and len(rest) == 1:
            return str(find_pkg_share(rest[0]))
        if kind == 'env' and len(rest) in (1, 2):
            value = os.environ.get(rest[0], rest[1] if len(rest) == 2 else None)
            if value is None:
                raise ConfigError(f'{path}: {where}: environment variable {rest[0]} not set')
            return value
        if kind == 'dirname' and not rest:
            return str(path.parent)
        if kind == 'command' and rest:
            import subprocess
            # $(command 'CMD ARGS'): the quoted text is the command line
            words = shlex.split(' '.join(shlex.split(' '.join(rest))))
            try:
                done = subprocess.run(words, capture_output=True, text=True, timeout=60)
            except (OSError, subprocess.TimeoutExpired) as exc:
                raise ConfigError(f'{path}: {where}: $(command {" ".join(words)}): {exc}') \
                    from exc
            if done.returncode != 0:
                raise ConfigError(f'{path}: {where}: $(command {" ".join(words)}) exited '
                                  f'{done.returncode}: {done.stderr.strip()[-200:]}')
            return done.stdout
        raise ConfigError(f'{path}: {where}: substitution $({m.group(1)}{m.group(2)}) is not '
                          'supported (var, find-pkg-share, env, dirname, command)')
    out = str(text)
    for _ in range(8):                   # innermost first: an argument holds no $(
        nxt = _SUBST.sub(one, out)
        if nxt == out:
            break
        out = nxt
    return out


def _condition(body: dict[str, Any], args: dict[str, str], where: str, path: Path) -> bool:
    """Whether a node's ``if`` / ``unless`` lets it start (launch's true/false, 1/0)."""
    start = True
    for key, want in (('if', True), ('unless', False)):
        if key not in body:
            continue
        text = substitute(str(body[key]), args, f'{where}.{key}', path).strip().lower()
        if text not in ('true', 'false', '1', '0'):
            raise ConfigError(f'{path}: {where}.{key}: expected true or false, got {text!r}')
        start = start and ((text in ('true', '1')) == want)
    return start


def _value(raw: Any, args: dict[str, str], where: str, path: Path) -> Any:
    if isinstance(raw, str):
        text = substitute(raw, args, where, path)
        try:
            return yaml.safe_load(text) if text.strip() else text
        except yaml.YAMLError:
            return text
    if isinstance(raw, list):
        return [_value(v, args, where, path) for v in raw]
    return raw


def _check_keys(entry: Any, allowed: set[str], where: str, path: Path) -> dict[str, Any]:
    if not isinstance(entry, dict):
        raise ConfigError(f'{path}: {where}: expected a mapping, got {entry!r}')
    unknown = sorted(set(entry) - allowed)
    if unknown:
        raise ConfigError(f'{path}: {where}: unsupported key(s) {", ".join(unknown)} '
                          f'(supported: {", ".join(sorted(allowed))})')
    return entry


def load_launch(path: str | Path, overrides: dict[str, str] | None = None) -> LaunchPlan:
    """Parse a ``*.launch.yaml`` file with ``overrides`` (``name:=value`` of the command line).

    Raises :class:`~flexarm_core.errors.ConfigError` naming the file and the entry for
    anything outside the subset, an undeclared argument or an argument without a value.
    """
    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f'{path}: cannot read launch file: {exc}') from exc
    if not isinstance(doc, dict) or not isinstance(doc.get('launch'), list):
        raise ConfigError(f'{path}: expected a mapping with a list under launch:')
    overrides = dict(overrides or {})
    args: dict[str, str] = {}
    nodes = []
    for i, item in enumerate(doc['launch']):
        where = f'launch[{i}]'
        if not isinstance(item, dict) or len(item) != 1:
            raise ConfigError(f'{path}: {where}: expected one of arg:, node:')
        (kind, body), = item.items()
        if kind == 'arg':
            body = _check_keys(body, ARG_KEYS, f'{where}.arg', path)
            name = str(body.get('name', ''))
            if not name:
                raise ConfigError(f'{path}: {where}.arg: name is required')
            if name in overrides:
                args[name] = str(overrides.pop(name))
            elif 'default' in body:
                args[name] = substitute(str(body['default']), args, f'{where}.arg', path)
            else:
                raise ConfigError(f'{path}: launch argument {name!r} has no default: give '
                                  f'{name}:=VALUE')
        elif kind == 'node':
            body = _check_keys(body, NODE_KEYS, f'{where}.node', path)
            if _condition(body, args, f'{where}.node', path):
                nodes.append(_node(body, args, f'{where}.node', path))
        else:
            raise ConfigError(f'{path}: {where}: unsupported action {kind!r} (arg, node)')
    if overrides:
        raise ConfigError(f'{path}: unknown launch argument(s) {", ".join(sorted(overrides))} '
                          f'(declared: {", ".join(args) or "none"})')
    return LaunchPlan(path, args, tuple(nodes))


def _node(body: dict[str, Any], args: dict[str, str], where: str, path: Path) -> NodeSpec:
    def text(key: str) -> str | None:
        return substitute(str(body[key]), args, f'{where}.{key}', path) if key in body \
            else None
    pkg, exe = text('pkg'), text('exec')
    if not pkg or not exe:
        raise ConfigError(f'{path}: {where}: pkg and exec are required')
    params: list[tuple[str, Any]] = []
    for j, p in enumerate(body.get('param') or []):
        w = f'{where}.param[{j}]'
        if isinstance(p, dict) and set(p) == {'from'}:
            params.append(('file', substitute(str(p['from']), args, w, path)))
        elif isinstance(p, dict) and set(p) == {'name', 'value'}:
            params.append((str(p['name']), _value(p['value'], args, w, path)))
        else:
            raise ConfigError(f'{path}: {w}: expected {{name, value}} or {{from}}, got {p!r}')
    remaps = []
    for j, r in enumerate(body.get('remap') or []):
        w = f'{where}.remap[{j}]'
        if not (isinstance(r, dict) and set(r) == {'from', 'to'}):
            raise ConfigError(f'{path}: {w}: expected {{from, to}}, got {r!r}')
        remaps.append((substitute(str(r['from']), args, w, path),
                       substitute(str(r['to']), args, w, path)))
    on_exit = text('on_exit')
    if on_exit not in (None, 'shutdown'):
        raise ConfigError(f'{path}: {where}.on_exit: only shutdown is supported, got '
                          f'{on_exit!r}')
    extra = shlex.split(text('ros_args') or '')
    return NodeSpec(pkg, exe, text('name'), text('namespace'), tuple(params), tuple(remaps),
                    on_exit == 'shutdown', tuple(extra))


def resolve_launch_file(first: str, second: str | None) -> Path:
    """``flexarm launch FILE`` or ``flexarm launch PKG FILE`` (as ``ros2 launch``)."""
    if second is None:
        return Path(first)
    share = find_pkg_share(first)
    cand = share / 'launch' / second
    if not cand.is_file():
        found = sorted(p.name for p in (share / 'launch').glob('*.launch.yaml'))
        raise ConfigError(f'launch file {second!r} not found in {share / "launch"} '
                          f'(found: {", ".join(found) or "none"})')
    return cand


def launch_text(nodes: list[dict[str, Any]], namespace: str = '/flexarm') -> str:
    """A launch YAML of simple node descriptions.

    A launch YAML of ``nodes``: each ``{'exec': name, 'params': {...}, 'shutdown': bool}``
    (``flexarm demo`` and the tests write their graphs this way).
    """
    items = []
    for n in nodes:
        node: dict[str, Any] = {'pkg': 'flexarm_ros', 'exec': n['exec'],
                                'namespace': n.get('namespace', namespace)}
        if n.get('shutdown'):
            node['on_exit'] = 'shutdown'
        node['param'] = [{'name': k, 'value': v} for k, v in (n.get('params') or {}).items()]
        items.append({'node': node})
    return yaml.safe_dump({'launch': items}, sort_keys=False)
