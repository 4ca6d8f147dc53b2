"""The batched spherical-triangle check gives the one-by-one answers (issue 12: the bake checks
all triangles at once)."""

import numpy as np
import pytest

from litsphere.core.geometry import capture


def _cases(seed: int, count: int) -> list[np.ndarray]:
    """Front-facing random triangles, each bent towards one of the checks' edges."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        n = rng.normal(size=(3, 3))
        n[:, 2] = np.abs(n[:, 2]) + 0.1
        kind = rng.integers(0, 7)
        if kind == 1:  # vertices (nearly) coincide
            n[1] = n[0] * (1.0 + rng.normal() * 10.0 ** rng.uniform(-16, -9))
        elif kind == 2:  # (nearly) on one great circle
            n[2] = n[0] * rng.uniform(0.1, 2) + n[1] * rng.uniform(0.1, 2)
            n[2] += rng.normal(size=3) * 10.0 ** rng.uniform(-14, -6)
        elif kind == 3:  # z about the back-facing limit
            n[rng.integers(0, 3), 2] = rng.normal() * 1e-6
        elif kind == 4:  # antipodal
            n[1] = -n[0] * (1.0 + rng.normal() * 1e-13)
        elif kind == 5:  # about the zero-normal limit
            n[rng.integers(0, 3)] *= 10.0 ** rng.uniform(-14, -10)
        elif kind == 6:  # not finite
            n[rng.integers(0, 3), rng.integers(0, 3)] = rng.choice([np.nan, np.inf, -np.inf])
        out.append(n)
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_batched_check_gives_the_one_by_one_answers(seed):
    cases = _cases(seed, 3000)
    batch = capture.spherical_problems(cases)
    single = [capture.spherical_problem(c) for c in cases]
    assert batch == single
    # the cases reach every kind of answer, so the comparison means something
    kinds = {s.split(" ")[0] if s else None for s in single}
    assert None in kinds and len(kinds) >= 4


def test_batched_check_of_odd_shapes_answers_one_by_one():
    cases = [np.zeros((3, 3)), np.ones((2, 3)), np.eye(3)]
    assert capture.spherical_problems(cases) == [capture.spherical_problem(c) for c in cases]
