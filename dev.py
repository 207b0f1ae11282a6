#!/usr/bin/env python3
"""Create the environment (once) and run the main job or the tests.

    python3 dev.py demo     # .venv, then the main job: flexarm demo (node graph, bags, report)
    python3 dev.py test     # .venv, then the whole test suite (pytest)
    python3 dev.py lock     # refresh constraints.txt from the newest releases (see below)

The environment is ``.venv`` beside this file, with ``pip install -e .[ros,test] -c
constraints.txt``: the package's own requirements are ranges (setup.py), the development
environment is pinned (constraints.txt, every distribution at the version the suite was
last run with), so every fresh machine tests the same numbers.  It is rebuilt only when
setup.py, setup.cfg, package.xml or constraints.txt change (a hash is kept in .venv).
``lock`` builds a scratch environment from the ranges alone (the newest releases the
registry serves), writes its ``pip freeze`` to constraints.txt and leaves .venv to be
rebuilt on the next run: run the suite then, and commit the file when it is green.
Only Python >= 3.11 and pip (with access to PyPI) are needed.
"""

import hashlib
import json
import os
from pathlib import Path
import subprocess
import sys
import venv

ROOT = Path(__file__).resolve().parent
VENV = Path(os.environ.get('FLEXARM_VENV', ROOT / '.venv'))
PY = VENV / 'bin' / 'python'
STAMP = VENV / '.flexarm-env'
CONSTRAINTS = ROOT / 'constraints.txt'


def _hash() -> str:
    h = hashlib.sha256()
    for name in ('setup.py', 'setup.cfg', 'package.xml', 'constraints.txt'):
        if (ROOT / name).exists():
            h.update((ROOT / name).read_bytes())
    return h.hexdigest()


def ensure_env() -> None:
    """Create .venv and install the package unless it is already up to date."""
    if sys.version_info < (3, 11):
        sys.exit('flexarm needs Python >= 3.11')
    want = _hash()
    if PY.exists() and STAMP.exists() and STAMP.read_text().strip() == want:
        return
    if not PY.exists():
        print(f'creating {VENV}', flush=True)
        venv.EnvBuilder(with_pip=True).create(VENV)
    pins = ['-c', str(CONSTRAINTS)] if CONSTRAINTS.exists() else []
    print('installing flexarm and its dependencies (pip install -e .[ros,test]'
          f'{" -c constraints.txt" if pins else ""})', flush=True)
    subprocess.run([str(PY), '-m', 'pip', 'install', '-q', '--disable-pip-version-check',
                    '-e', f'{ROOT}[ros,test]', *pins], check=True, cwd=ROOT)
    STAMP.write_text(want + '\n')


def lock() -> int:
    """Write constraints.txt from a scratch environment of the newest allowed releases."""
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        scratch = Path(d) / 'venv'
        venv.EnvBuilder(with_pip=True).create(scratch)
        py = scratch / 'bin' / 'python'
        subprocess.run([str(py), '-m', 'pip', 'install', '-q', '--disable-pip-version-check',
                        f'{ROOT}[ros,test,sweep]'], check=True, cwd=ROOT)
        frozen = subprocess.run([str(py), '-m', 'pip', 'freeze', '--exclude-editable'],
                                check=True, capture_output=True, text=True).stdout
    keep = [line for line in frozen.splitlines()
            if line and not line.startswith(('flexarm', '#', '-e '))]
    CONSTRAINTS.write_text('# The development environment, pinned (python3 dev.py lock writes '
                           "it;\n# the package's own requirements are the ranges of "
                           'setup.py).\n' + '\n'.join(keep) + '\n')
    print(f'{CONSTRAINTS.name}: {len(keep)} pins; .venv is rebuilt on the next run')
    return 0


def _skipped(report: Path) -> int:
    """Skipped tests in a pytest JUnit XML report."""
    import xml.etree.ElementTree as ET
    try:
        root = ET.parse(report).getroot()
    except (OSError, ET.ParseError):
        return 0
    suites = [root] if root.tag == 'testsuite' else list(root)
    return sum(int(s.get('skipped', 0)) for s in suites)


def main(argv: list) -> int:
    """Run ``demo`` or ``test`` (extra arguments go to the tool)."""
    if not argv or argv[0] not in ('demo', 'test', 'env', 'lock'):
        print(__doc__)
        return 2
    if argv[0] == 'lock':
        return lock()
    ensure_env()
    cmd, rest = argv[0], argv[1:]
    env = dict(os.environ)
    env.setdefault('MPLBACKEND', 'Agg')
    env['FLEXARM_FULL_SUITE'] = '1'      # every test module (a bare pytest or colcon test:
    #                                      lint, core, in-process nodes; test/conftest.py)
    if cmd == 'env':
        return 0
    if cmd == 'test':
        report = ROOT / '.pytest-report.xml'
        # under CI: the core's line coverage, one line after the run (pytest-cov, the test
        # process; the node processes the graph tests start are not measured); a table of
        # 45 modules would push a failure's report out of the tail a CI log shows
        cov_json = ROOT / '.coverage.json'
        cov = (['--cov=flexarm_core', f'--cov-report=json:{cov_json}']
               if os.environ.get('CI') and not any(a.startswith('--cov') for a in rest) else [])
        # -rsfE: skipped, failed and errored tests named in the summary, the last lines
        rc = subprocess.run([str(PY), '-m', 'pytest', '-q', '-rsfE', f'--junitxml={report}',
                             *cov, *rest], cwd=ROOT, env=env).returncode
        if cov and cov_json.is_file():
            totals = json.loads(cov_json.read_text())['totals']
            print(f"line coverage of flexarm_core: {totals['percent_covered']:.0f} % of "
                  f"{totals['num_statements']} statements "
                  f"({totals['missing_lines']} missed)")
        if rc == 5:
            print('pytest collected no tests: failing', file=sys.stderr)
            return 1
        if rc == 0 and os.environ.get('CI') and _skipped(report):
            # CI has every dependency: a skipped test there hides a missing install step
            print(f'{_skipped(report)} test(s) skipped under CI: failing', file=sys.stderr)
            return 1
        return rc
    flexarm = VENV / 'bin' / 'flexarm'
    args = rest or ['demo']
    return subprocess.run([str(flexarm), *args], cwd=ROOT, env=env).returncode


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
