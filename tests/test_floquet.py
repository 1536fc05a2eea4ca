"""Floquet multipliers: against CVODES's monodromy, against closed forms, their precision
estimate, and where they reach the outputs (steady --json, the table, sweeps)."""

import csv
import json

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

import flapsim
from flapsim.cli import main
from flapsim.floquet import (Floquet, cvodes_monodromy, floquet_of, floquet_of_maps, interval_maps,
                             monodromy_of)


def _matched(a, b):
    """|a_j - b_π(j)| for the pairing π of least total distance."""
    cost = np.abs(np.asarray(a)[:, None] - np.asarray(b)[None, :])
    rows, cols = linear_sum_assignment(cost)
    return cost[rows, cols]


@pytest.fixture(scope="module", params=[0, 1], ids=["rigid", "flexible"])
def baseline(request):
    model = flapsim.model(request.param)
    return flapsim.steady_state(model, flapsim.hawkmoth())


def test_baseline_multipliers_agree_with_cvodes(baseline):
    """The multipliers of the product of the interval maps are those of CVODES's
    variational equations over one period from the orbit, to 1e-6 (rigid and flexible
    baselines); the drag damps every direction, so the orbit is stable."""
    (found,) = floquet_of([baseline])
    reference = np.linalg.eigvals(cvodes_monodromy(baseline))
    assert found.multipliers.size == baseline.model.n_states
    assert _matched(found.multipliers, reference).max() < 1e-6
    assert found.stable and 0 < found.largest < 1
    assert found.largest == pytest.approx(np.abs(reference).max(), abs=1e-6)


def test_the_newton_monodromy_has_the_same_multipliers_within_the_rounding_estimate():
    """Newton's monodromy (the same interval maps multiplied in another order, by a prefix
    scan) differs from this module's product by rounding alone: by no more than twice the
    estimated rounding error of each multiplier (two modes, whose weakest multipliers are
    ~1e-17, far below that error: they are reported as unresolved)."""
    orbit = flapsim.steady_state(flapsim.model(2), flapsim.hawkmoth(), monodromy=True)
    (found,) = floquet_of([orbit])
    newton = np.linalg.eigvals(orbit.monodromy)
    cost = np.abs(found.multipliers[:, None] - newton[None, :])
    rows, cols = linear_sum_assignment(cost)
    assert np.all(cost[rows, cols] <= 2 * found.errors[rows])
    assert np.all(found.errors > 0) and np.all(found.errors < 1e-6)
    assert found.resolved[:4].all() and not found.resolved[4:].any()
    assert found.norm_product > 1e30  # the classical bound k ε Π‖T_i‖ would say nothing


def test_closed_form_product_of_rotations():
    """k equal maps r·R(φ) (a damped rotation): the multipliers are r^k e^{±ikφ}, sorted
    by modulus with the positive imaginary part first; r > 1 is unstable."""
    k, phi = 40, 0.3
    for r, stable in ((0.9, True), (1.02, False)):
        rotation = r * np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])
        damped = np.zeros((k, 3, 3))
        damped[:, :2, :2] = rotation
        damped[:, 2, 2] = 0.1  # a strongly damped direction: 1e-40 after k intervals
        found = floquet_of_maps(damped)
        expected = r**k * np.exp(1j * abs(np.angle(np.exp(1j * k * phi))))  # Im > 0
        assert found.multipliers[0] == pytest.approx(expected, rel=1e-12)
        assert found.multipliers[1] == pytest.approx(np.conj(expected), rel=1e-12)
        assert abs(found.multipliers[2]) == pytest.approx(1e-40, rel=1e-10)
        assert found.stable is stable
        assert found.largest == pytest.approx(r**k, rel=1e-12)


def test_interval_maps_multiply_to_the_newton_monodromy():
    """The maps' product, taken back to SI states, is the orbit's monodromy matrix that
    Newton forms (Orbit.monodromy), to rounding; so is :func:`monodromy_of`'s."""
    model = flapsim.model(1)
    params = flapsim.hawkmoth()
    orbit = flapsim.steady_state(model, params, monodromy=True)
    (maps,) = interval_maps([orbit])
    product = np.eye(model.n_states)
    for t in maps:
        product = t @ product
    scale = flapsim.state_scale(model, params)
    scaled = orbit.monodromy * scale[None, :] / scale[:, None]  # SI back to scaled states
    assert np.abs(product - scaled).max() < 1e-12 * np.abs(scaled).max()
    (formed,) = monodromy_of([orbit])
    assert np.abs(formed - scaled).max() < 1e-12 * np.abs(scaled).max()


def test_steady_json_and_table_report_the_multipliers(capsys):
    """steady --json: the multipliers as [re, im] pairs sorted by modulus, `stable`, the
    method and its precision; the table has a line for the largest |μ|."""
    assert main(["steady", "--json", "--rigid"]) == 0
    out = json.loads(capsys.readouterr().out)
    pairs = np.array(out["floquet_multipliers"])
    assert pairs.shape == (2, 2)
    moduli = np.hypot(pairs[:, 0], pairs[:, 1])
    assert np.all(np.diff(moduli) <= 0)
    assert out["largest_multiplier"] == pytest.approx(moduli[0], rel=1e-12)
    assert out["stable"] is True
    assert "FloquetQaD" in out["floquet_method"]
    precision = out["floquet_precision"]
    assert len(precision["errors"]) == 2 and precision["intervals"] == out["mesh"]["intervals"]
    assert main(["steady", "--rigid"]) == 0
    line = [t for t in capsys.readouterr().out.splitlines()
            if t.startswith("largest Floquet multiplier")]
    assert line and f"{moduli[0]:.4g} (stable)" in line[0]


def test_sweep_has_stable_and_largest_multiplier(tmp_path):
    """Every sweep point has `stable` (bool, False where no orbit) and
    `largest_multiplier`; the CSV has both columns; a failed point is NaN and False."""
    grid = [flapsim.Axis("frequency", (24.0, 25.0))]
    ds = flapsim.sweep(grid, systems=("rigid",), workers=1, progress=False)
    assert ds["stable"].dtype == bool and bool(ds["stable"].all())
    largest = ds["largest_multiplier"].sel(system="rigid").values
    orbit = flapsim.steady_state(flapsim.model(0), flapsim.hawkmoth().replace(frequency=25.0))
    assert largest[1] == pytest.approx(floquet_of([orbit])[0].largest, rel=1e-6)
    out = tmp_path / "s.csv"
    flapsim.sweep(grid, systems=("rigid",), workers=1, progress=False, out=out)
    rows = list(csv.DictReader(line for line in out.open() if not line.startswith("#")))
    assert [r["stable"] for r in rows] == ["True", "True"]
    assert float(rows[1]["largest_multiplier"]) == pytest.approx(largest[1], rel=1e-12)


def test_floquet_is_a_plain_record():
    """to_dict is JSON-safe and round-trips the numbers."""
    f = Floquet(np.array([0.5 + 0.1j, 0.5 - 0.1j]), np.array([1e-15, 1e-15]), 3.0, 40)
    d = json.loads(json.dumps(f.to_dict()))
    assert d["floquet_multipliers"] == [[0.5, 0.1], [0.5, -0.1]] and d["stable"] is True
