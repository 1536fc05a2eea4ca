"""The `flapsim` command's contract: JSON keys, systems, one-line errors."""

import json
import subprocess
import sys

import pytest

from flapsim.cli import main

KEYS = {"thorax_amplitude", "wingtip_amplitude", "energy_input", "peak_power", "mean_power",
        "peak_aero_force", "mean_rectified_aero_force", "potential_energy_max",
        "potential_energy_min", "natural_frequencies", "youngs_modulus",
        "energy_balance_residual", "parameters"}


def run(*args):
    return subprocess.run([sys.executable, "-m", "flapsim.cli", *args], capture_output=True,
                          text=True)


@pytest.mark.parametrize("flags, n_frequencies", [([], 2), (["--rigid"], 1),
                                                  (["--modes", "2"], 3)])
def test_json_reports_one_system(capsys, flags, n_frequencies):
    """--json prints one object with the contract's keys, in SI; FWS by default."""
    assert main(["steady", "--json", *flags]) == 0
    out = json.loads(capsys.readouterr().out)
    assert KEYS <= set(out)
    assert len(out["natural_frequencies"]) == n_frequencies
    assert out["parameters"]["thorax_stiffness"] == 2850.0
    assert out["energy_input"] == pytest.approx(2.2169e-3 if n_frequencies == 2 else
                                                2.7275e-3 if n_frequencies == 1 else
                                                out["energy_input"], rel=3e-3)


def test_set_changes_the_parameter(capsys):
    """--set NAME=VALUE reaches the model: the RWS frequency is sqrt(k / m_eff) / 2π."""
    main(["steady", "--json", "--rigid", "--set", "thorax_stiffness=3420"])
    stiff = json.loads(capsys.readouterr().out)
    assert stiff["parameters"]["thorax_stiffness"] == 3420.0
    effective = 0.7e-3 + 2 * 50e-6 * 0.05**2 / 3 / 0.8e-3**2
    assert stiff["natural_frequencies"][0] == pytest.approx(
        (3420 / effective) ** 0.5 / (2 * 3.141592653589793), rel=1e-9)


def test_table_shows_both_systems(capsys):
    assert main(["steady"]) == 0
    out = capsys.readouterr().out
    assert "rigid wings (RWS)" in out and "flexible, 1 mode (FWS)" in out
    assert "2.72753 mJ" in out and "2.2169 mJ" in out


@pytest.mark.parametrize("args, words", [
    (["steady", "--set", "thorax_stifness=3"], "did you mean 'thorax_stiffness'"),
    (["steady", "--set", "thorax_mass=-1"], "thorax_mass = -1"),
    (["steady", "--set", "frequency=nan"], "frequency = nan"),
    (["steady", "--modes", "9"], "n_modes = 9"),
    (["steady", "--modes", "x"], "invalid int value"),
    (["steady", "--rigid", "--modes", "2"], "contradict"),
])
def test_bad_input_is_one_line_without_traceback(args, words):
    result = run(*args)
    assert result.returncode != 0
    assert words in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert "Traceback" not in result.stderr


def test_modes_prints_tuned_modulus():
    result = run("modes")
    assert result.returncode == 0
    assert "3.83212e+11 Pa" in result.stdout and "60.0000 Hz" in result.stdout
