"""The tree speaks of the project as it is: no account of the work periods that made it.

What changed is told in CHANGELOG.rst and in commit messages; the README, the docs, the code
and the tests state today's facts.  The words are built from parts so that this file does
not match itself.
"""

from pathlib import Path
import re
import subprocess

import pytest

ROOT = Path(__file__).resolve().parent.parent
HISTORY = re.compile('|'.join((
    r'\bsess' + r'ions? [0-9]+',             # a numbered work period
    r'\b(this|last|previous|earlier) sess' + r'ion\b',
    r'\bthis ' + 'VM' + r'\b',
    r'\bnoisy ' + 'hours' + r'\b',
    r'\blast ' + r'stop\b',
)), re.I)
EXEMPT = {'CHANGELOG.rst'}


def test_no_tracked_file_tells_the_history_of_its_own_making():
    listed = subprocess.run(['git', 'ls-files', '-z'], cwd=ROOT, capture_output=True)
    if listed.returncode != 0:          # a source tree outside git (a colcon build's copy)
        pytest.skip('not a git checkout: no tracked files to read')
    files = listed.stdout.decode().split('\0')
    found = []
    for name in filter(None, files):
        path = ROOT / name
        if name in EXEMPT or name.startswith('.ci/') or not path.is_file():
            continue
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            continue                          # pictures, bags
        for no, line in enumerate(text.splitlines(), 1):
            if HISTORY.search(line):
                found.append(f'{name}:{no}: {line.strip()[:100]}')
    assert not found, 'history in the tree:\n' + '\n'.join(found)
