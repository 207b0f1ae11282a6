"""Mutation testing of the core's safety, metrics, shaping and estimation modules (cosmic-ray).

Each module is mutated by cosmic-ray (PyPI ``cosmic-ray``: operators replacing comparisons,
arithmetic, constants, ``break``/``continue`` ...) in a scratch copy of the tree, one
mutant at a time, and its tests run against each; a mutant is killed when a test fails.
Prints, per module, the kill rate and every surviving mutant (file, line, operator), for
the README.  cosmic-ray runs from its own environment (``--cosmic-ray``, default: a venv
made in the scratch directory); the tests run with this interpreter.

    python benchmarks/mutation.py [--modules metrics safety ...] [--json]
"""

import argparse
import json
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
import venv

ROOT = Path(__file__).resolve().parent.parent

#: module -> the tests that speak for it (fast ones: each mutant runs them)
TARGETS = {
    'metrics': ('flexarm_core/metrics.py', ['test/test_metrics.py', 'test/test_mutants.py']),
    'safety': ('flexarm_core/safety.py', ['test/test_safety.py', 'test/test_fail_safe.py',
                                          'test/test_mutants.py',
                                          'test/test_deadline.py::test_the_age_rule_never_'
                                          'lets_an_older_command_drive_and_counts_every_sample',
                                          'test/test_deadline.py::test_a_growing_swing_trips_'
                                          'on_its_amplitude_before_its_deflection_reaches_the_'
                                          'limit',
                                          'test/test_deadline.py::test_the_motor_speed_limit_'
                                          'is_half_the_no_load_speed_and_trips_a_runaway',
                                          'test/test_deadline.py::test_a_tip_that_leaves_its_'
                                          'reference_trips_but_a_lag_within_the_window_does_'
                                          'not']),
    'shaping': ('flexarm_core/shaping.py', ['test/test_shaping.py', 'test/test_mutants.py']),
    'estimation': ('flexarm_core/estimation.py', ['test/test_payload.py']),
}


def cosmic_ray(scratch: Path) -> Path:
    """A venv with cosmic-ray in it; its ``cosmic-ray`` executable."""
    env_dir = scratch / 'cr-venv'
    venv.EnvBuilder(with_pip=True).create(env_dir)
    subprocess.run([str(env_dir / 'bin' / 'python'), '-m', 'pip', 'install', '-q',
                    'cosmic-ray>=8.3'], check=True)
    return env_dir / 'bin' / 'cosmic-ray'


def run(module: str, cr: Path, scratch: Path) -> dict:
    """Mutate one module in a copy of the tree; the kill rate and the survivors."""
    path, tests = TARGETS[module]
    tree = scratch / f'tree-{module}'
    shutil.copytree(ROOT, tree, ignore=shutil.ignore_patterns(
        '.venv', '.git', 'build', 'install', 'log', '__pycache__', 'docs'))
    cmd = (f'{sys.executable} -m pytest -x -q -p no:cacheprovider -p no:randomly '
           + ' '.join(tests))
    cfg = tree / 'cosmic-ray.toml'
    cfg.write_text(f'[cosmic-ray]\nmodule-path = "{path}"\ntimeout = 300.0\n'
                   f'excluded-modules = []\ntest-command = "{cmd}"\n\n'
                   '[cosmic-ray.distributor]\nname = "local"\n')
    session = tree / 'session.sqlite'
    subprocess.run([str(cr), 'init', str(cfg), str(session)], check=True, cwd=tree)
    subprocess.run([str(cr), 'exec', str(cfg), str(session)], check=True, cwd=tree)
    dump = subprocess.run([str(cr), 'dump', str(session)], check=True, cwd=tree,
                          capture_output=True, text=True).stdout
    total = killed = 0
    survivors = []
    for line in dump.splitlines():
        job, result = json.loads(line)
        if not result or result.get('test_outcome') is None:
            continue
        total += 1
        if result['test_outcome'] == 'killed':
            killed += 1
        else:
            m = job['mutations'][0]
            survivors.append({'line': m['start_pos'][0], 'operator': m['operator_name'],
                              'occurrence': m['occurrence']})
    return {'module': path, 'mutants': total, 'killed': killed,
            'kill_rate': killed / total if total else float('nan'),
            'survivors': sorted(survivors, key=lambda s: s['line'])}


def main() -> None:
    """Run the chosen modules and print the figures."""
    ap = argparse.ArgumentParser()
    ap.add_argument('--modules', nargs='*', default=list(TARGETS), choices=list(TARGETS))
    ap.add_argument('--cosmic-ray', help='the cosmic-ray executable (default: a new venv)')
    ap.add_argument('--json', action='store_true')
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        scratch = Path(d)
        cr = Path(args.cosmic_ray) if args.cosmic_ray else cosmic_ray(scratch)
        out = [run(m, cr, scratch) for m in args.modules]
    if args.json:
        print(json.dumps(out, indent=2))
        return
    for r in out:
        print(f"{r['module']}: {r['killed']} of {r['mutants']} mutants killed "
              f"({100 * r['kill_rate']:.1f} %)")
        for s in r['survivors']:
            print(f"  survived: line {s['line']} {s['operator']} #{s['occurrence']}")


if __name__ == '__main__':
    main()
