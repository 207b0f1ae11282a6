"""Mutation testing of the core's safety, metrics, shaping and estimation modules.

Each module is mutated in a scratch copy of the tree, one mutant at a time, and its tests
run against each; a mutant is killed when a test fails.  Two tools from PyPI:
``--tool cosmic-ray`` (default: operators replacing comparisons, arithmetic, constants,
``break``/``continue`` ...; a new pytest process per mutant, 5-25 s each here) and
``--tool mutmut`` (mutmut 3: every mutant compiled into the module behind a switch, the
tests forked from one warm process and only those that cover the mutated function run:
0.5-2 s a mutant, what makes shaping's and estimation's thousand-odd mutants an hour's run
on this machine).
Prints, per module, the kill rate and every surviving mutant (file, line, operator), for
the README.  Mutants inside type annotations of a module with ``from __future__ import
annotations`` are equivalent (the annotation is a string nobody evaluates): they are marked
skipped before the run and counted apart.  cosmic-ray runs from its own environment
(``--cosmic-ray``, default: a venv made in the scratch directory); the tests run with this
interpreter.

    python benchmarks/mutation.py [--modules metrics safety ...] [--tool mutmut]
                                  [--max-children 2] [--json]

mutmut's figures: "survived" mutants are listed with their diff; "no tests" (a function no
selected test calls) are counted as survivors.
"""

import argparse
import json
import os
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
    'shaping': ('flexarm_core/shaping.py', ['test/test_shaping.py', 'test/test_mutants.py',
                                            'test/test_shaping_edges.py']),
    'estimation': ('flexarm_core/estimation.py', ['test/test_payload.py',
                                                  'test/test_estimation.py']),
}


#: Run in cosmic-ray's interpreter after ``init``: marks SKIPPED every mutant inside a type
#: annotation of a module that has ``from __future__ import annotations`` (its annotations
#: are strings, never evaluated: ``float | None`` made ``float & None`` is the same program).
#: argv: session, module path.
ANNOTATION_FILTER = r"""
import ast, sys
from pathlib import Path
from cosmic_ray.work_db import use_db, WorkDB
from cosmic_ray.work_item import WorkResult, WorkerOutcome
session, module = sys.argv[1], sys.argv[2]
tree = ast.parse(Path(module).read_text())
lazy = any(isinstance(n, ast.ImportFrom) and n.module == '__future__'
           and any(a.name == 'annotations' for a in n.names) for n in tree.body)
spans = []
for node in ast.walk(tree):
    anns = []
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and node.returns:
        anns.append(node.returns)
    if isinstance(node, ast.arg) and node.annotation:
        anns.append(node.annotation)
    if isinstance(node, ast.AnnAssign):
        anns.append(node.annotation)
    spans += [((a.lineno, a.col_offset), (a.end_lineno, a.end_col_offset)) for a in anns]
n = 0
with use_db(session, WorkDB.Mode.open) as db:
    for item in list(db.work_items) if lazy else []:
        m = item.mutations[0]
        start, end = tuple(m.start_pos), tuple(m.end_pos)
        if any(lo <= start and end <= hi for lo, hi in spans):
            db.set_result(item.job_id, WorkResult(worker_outcome=WorkerOutcome.SKIPPED))
            n += 1
print(n)
"""


def tool_venv(scratch: Path, tool: str, requirement: str, see_here: bool = False) -> Path:
    """A venv in ``scratch`` with ``requirement`` installed; its ``tool`` executable.

    ``see_here``: the venv also sees this interpreter's packages (mutmut runs the tests in
    its own process, so it needs the project's dependencies; cosmic-ray runs them with this
    interpreter).
    """
    env_dir = scratch / f'{tool}-venv'
    venv.EnvBuilder(with_pip=True).create(env_dir)
    if see_here:
        site = next((env_dir / 'lib').glob('python*/site-packages'))
        here = [p for p in sys.path if p.endswith('site-packages')]
        (site / 'zz_flexarm.pth').write_text('\n'.join(here) + '\n')
    subprocess.run([str(env_dir / 'bin' / 'python'), '-m', 'pip', 'install', '-q',
                    requirement], check=True)
    return env_dir / 'bin' / tool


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
    annotation = int(subprocess.run(
        [str(cr.parent / 'python'), '-c', ANNOTATION_FILTER, str(session), path],
        check=True, cwd=tree, capture_output=True, text=True).stdout)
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
                              'occurrence': m['occurrence'], 'diff': result.get('diff')})
    return {'module': path, 'mutants': total, 'killed': killed, 'annotation': annotation,
            'kill_rate': killed / total if total else float('nan'),
            'survivors': sorted(survivors, key=lambda s: s['line'])}


def run_mutmut(module: str, mm: Path, scratch: Path, children: int = 1) -> dict:
    """:func:`run` with mutmut 3 (survivors with their diffs), ``children`` mutants at once."""
    path, tests = TARGETS[module]
    tree = scratch / f'mm-{module}'
    files = subprocess.run(['git', 'ls-files'], cwd=ROOT, check=True, capture_output=True,
                           text=True).stdout.split()
    for f in files:
        dst = tree / f
        dst.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / f, dst)
    with open(tree / 'setup.cfg', 'a') as cfg:
        cfg.write('\n[mutmut]\nsource_paths = flexarm_core\n'
                  f'only_mutate = {path}\n'
                  'pytest_add_cli_args_test_selection =\n'
                  + ''.join(f'    {t}\n' for t in tests)
                  + 'pytest_add_cli_args = -p no:cacheprovider -p no:randomly\n'
                  'also_copy =\n    docs\n    config\n    flexarm_ros\n    launch\n')
    env = dict(os.environ, FLEXARM_SHARE=str(tree))
    done = subprocess.run([str(mm), 'run', '--max-children', str(children)], cwd=tree, env=env,
                          capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f'mutmut run failed ({done.returncode}):\n' + done.stdout[-3000:]
                 + done.stderr[-3000:])
    out = subprocess.run([str(mm), 'results', '--all', 'true'], cwd=tree, env=env,
                         check=True, capture_output=True, text=True).stdout
    total = killed = not_run = 0
    survivors = []
    for line in out.splitlines():
        name, _, status = line.strip().rpartition(': ')
        if not name or status == 'skipped':
            continue
        if status == 'not checked':             # an interrupted run: counted apart
            not_run += 1
            continue
        total += 1
        if status in ('killed', 'timeout', 'segfault'):
            killed += 1
            continue
        diff = subprocess.run([str(mm), 'show', name], cwd=tree, env=env, capture_output=True,
                              text=True).stdout
        # the changed lines (a signature's default too: "-def f(x=1)" has no space)
        survivors.append({'name': name, 'status': status,
                          'diff': '\n'.join(x for x in diff.splitlines()
                                            if x[:1] in '-+' and x[:3] not in ('---', '+++'))})
    return {'module': path, 'mutants': total, 'killed': killed, 'annotation': 0,
            'not_run': not_run,
            'kill_rate': killed / total if total else float('nan'), 'survivors': survivors}


def main() -> None:
    """Run the chosen modules and print the figures."""
    ap = argparse.ArgumentParser()
    ap.add_argument('--modules', nargs='*', default=list(TARGETS), choices=list(TARGETS))
    ap.add_argument('--tool', choices=('cosmic-ray', 'mutmut'), default='cosmic-ray')
    ap.add_argument('--cosmic-ray', help='the cosmic-ray executable (default: a new venv)')
    ap.add_argument('--mutmut', help='the mutmut executable (default: a new venv)')
    ap.add_argument('--max-children', type=int, default=1,
                    help='mutmut: mutants run at once (default 1; a timeout counts as killed, '
                    'so more than the idle cores inflates the rate)')
    ap.add_argument('--json', action='store_true')
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        scratch = Path(d)
        if args.tool == 'mutmut':
            mm = (Path(args.mutmut) if args.mutmut else
                  tool_venv(scratch, 'mutmut', 'mutmut>=3.3', see_here=True))
            out = [run_mutmut(m, mm, scratch, args.max_children) for m in args.modules]
        else:
            cr = (Path(args.cosmic_ray) if args.cosmic_ray else
                  tool_venv(scratch, 'cosmic-ray', 'cosmic-ray>=8.3'))
            out = [run(m, cr, scratch) for m in args.modules]
    if args.json:
        print(json.dumps(out, indent=2))
        return
    for r in out:
        print(f"{r['module']}: {r['killed']} of {r['mutants']} mutants killed "
              f"({100 * r['kill_rate']:.1f} %; {r['annotation']} more in type annotations, "
              'never evaluated, not run)')
        if r.get('not_run'):
            print(f"  {r['not_run']} mutants not run (an interrupted run): the rate is partial")
        for s in r['survivors']:
            if 'line' in s:
                print(f"  survived: line {s['line']} {s['operator']} #{s['occurrence']}")
            else:
                print(f"  {s['status']}: {s['name']}\n    " + s['diff'].replace('\n', '\n    '))


if __name__ == '__main__':
    main()
