"""Golden pages compared at the precision they print, not byte for byte.

A regenerated page must have the committed page's lines and words; its numbers may differ
from the committed ones only within one unit of the last digit either prints (a value on a
rounding edge flips its last digit on another numpy/scipy/BLAS build: 2.44 -> 2.43,
0.0241 -> 0.024), or by 1e-13 absolute (quantities at round-off level, 2.9e-15 against
2.6e-15).  Integers (counts, sample numbers, years) must be equal.  A status that changes
("reproduced" -> "differs") is a word and fails the comparison.  The message names the page,
the line and both values.
"""

import re

NUMBER = re.compile(r'(?<![\w.])[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?(?![\w.])')
ROUND_OFF = 1e-13


def _unit(text):
    """One unit of the last printed digit of a number's text."""
    mant, _, exp = text.lower().partition('e')
    decimals = len(mant.split('.')[1]) if '.' in mant else 0
    return 10.0 ** (int(exp or 0) - decimals)


def _is_integer(text):
    return re.fullmatch(r'[-+]?\d+', text) is not None


def compare_pages(new, old, name):
    """Assert that page text ``new`` equals ``old`` at the printed precision."""
    new_lines, old_lines = new.splitlines(), old.splitlines()
    assert len(new_lines) == len(old_lines), (
        f'{name}: {len(new_lines)} lines, committed {len(old_lines)}: run flexarm to regenerate')
    for i, (a, b) in enumerate(zip(new_lines, old_lines), start=1):
        if a == b:
            continue
        words_a, words_b = NUMBER.split(a), NUMBER.split(b)
        nums_a, nums_b = NUMBER.findall(a), NUMBER.findall(b)
        assert words_a == words_b and len(nums_a) == len(nums_b), (
            f'{name} line {i} changed:\n  new: {a}\n  old: {b}')
        for x, y in zip(nums_a, nums_b):
            if x == y:
                continue
            if _is_integer(x) and _is_integer(y):
                raise AssertionError(f'{name} line {i}: {y} became {x}\n  {b}')
            tol = max(_unit(x), _unit(y)) + ROUND_OFF
            assert abs(float(x) - float(y)) <= tol * (1 + 1e-9), (
                f'{name} line {i}: {y} became {x} (by {float(x) - float(y):.3g}, tolerance '
                f'{tol:.3g})\n  {b}')
