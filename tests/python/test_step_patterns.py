"""The closed loop of the two FMUs under the communication steps real importers make: each
pattern runs in its own process (step_patterns.py), so an abort fails its test only. For both
fractional approximations every call returns OK, u stays finite and within 3x the
constant-step run's largest |u|, a step shorter than 1e-6 s moves u by at most 1e-6, and
sequences that reach the same times give the same u."""

import functools
import json
import pathlib
import subprocess
import sys

import pytest

HERE = pathlib.Path(__file__).resolve().parent
PATTERNS = ["a", "a2", "b", "c", "d", "e", "f", "g"]
# The patterns with a step below 1e-6 s (b's last step is what is left of t += 0.2).
TINY_STEPS = ["c", "d"]


@functools.lru_cache(maxsize=None)
def run(pattern, approximation):
    out = subprocess.run(
        [sys.executable, str(HERE / "step_patterns.py"), pattern, str(approximation)],
        capture_output=True,
        text=True,
        cwd=HERE,
        timeout=300,
    )
    assert out.returncode == 0, f"pattern {pattern} exited {out.returncode}: {out.stderr[-2000:]}"
    return json.loads(out.stdout)


@pytest.mark.parametrize("approximation", [0, 1], ids=["oustaloup", "grunwald-letnikov"])
@pytest.mark.parametrize("pattern", PATTERNS)
def test_pattern_is_harmless(pattern, approximation):
    r = run(pattern, approximation)
    # Each pattern against a constant-step run other than itself: (a) itself against (a2),
    # the 0.2 s steps, so no bound holds by construction.
    base = run("a2" if pattern == "a" else "a", approximation)
    assert r["finite"]
    assert r["max_abs_u"] <= 3 * base["max_abs_u"], (r["max_abs_u"], base["max_abs_u"])
    if pattern in TINY_STEPS:
        assert r["tiny_step_du"], f"pattern {pattern} has a step below 1e-6 s to check"
    assert all(du <= 1e-6 for du in r["tiny_step_du"]), r["tiny_step_du"]


def at_times(r, times, tol):
    """u of run r at each of `times` (matched within tol)."""
    index = {round(t / tol): u for t, u in zip(r["times"], r["u"])}
    return [index.get(round(t / tol)) for t in times]


@pytest.mark.parametrize("approximation", [0, 1], ids=["oustaloup", "grunwald-letnikov"])
def test_accumulated_time_equals_exact_time(approximation):
    # (b) t += 0.2 with a tiny last step against (a2) t = k 0.2: the same u within 1e-9.
    exact, accumulated = run("a2", approximation), run("b", approximation)
    n = len(exact["u"])
    assert len(accumulated["u"]) in (n, n + 1)
    for k in range(n):
        assert abs(accumulated["times"][k] - exact["times"][k]) < 1e-9
        assert abs(accumulated["u"][k] - exact["u"][k]) <= 1e-9, k


@pytest.mark.parametrize("approximation", [0, 1], ids=["oustaloup", "grunwald-letnikov"])
def test_a_tiny_step_in_the_middle_changes_nothing_after_it(approximation):
    # (d) steps 0.05 with a 1e-9 s step at 15 s: afterwards the points are 1e-9 s late; the
    # controller takes the same samples, so u equals (a)'s up to the plant's motion in 1e-9 s.
    a, d = run("a", approximation), run("d", approximation)
    for k in range(301, len(d["u"])):
        j = k - 1
        assert abs(d["times"][k] - a["times"][j] - 1e-9) < 1e-12
        assert abs(d["u"][k] - a["u"][j]) <= 1e-6, k
