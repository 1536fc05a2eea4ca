"""`flapsim explore` without a browser: the state model (flapsim.explore.state), its sliders,
its text and files, its frequency response, and the command's bad input."""

import socket

import numpy as np
import pytest

import flapsim
from flapsim.cli import main
from flapsim.explore import Design, Explorer, FrequencyResponse, controls, headline
from flapsim.explore.controls import SLIDERS, SPAN, STEPS, control
from flapsim.explore.shown import DIGITS, parameters_toml, wingbeat_csv
from flapsim.parameters import UNITS, Parameters
from flapsim.steady import steady_state
from flapsim.units import display, engineering
from flapsim.waveform_files import waveform_columns

BASE = flapsim.hawkmoth()


@pytest.fixture(scope="module")
def explorer():
    return Explorer(Design(BASE))


def cold(system, params, n_modes=1, formulation="paper"):
    """The orbit flapsim.steady_state finds from rest (what `flapsim steady` does)."""
    return steady_state(flapsim.model(0 if system == "rigid" else n_modes, formulation), params)


def test_a_change_gives_the_energy_of_steady_state(explorer):
    """Moving two sliders gives, for each system, the input energy of a steady state solved
    from rest at those parameters, to Newton's precision, and the saving of the two."""
    result = explorer.update(frequency=26.3, thorax_stiffness=3110.0)
    assert result.ok, result.message
    params = BASE.replace(frequency=26.3, thorax_stiffness=3110.0)
    assert result.design.params == params
    energies = {}
    for system in ("rigid", "flexible"):
        energies[system] = cold(system, params).metrics().energy_input
        assert result.systems[system].metrics.energy_input == pytest.approx(energies[system],
                                                                            rel=1e-9)
    assert result.saving == pytest.approx(1 - energies["flexible"] / energies["rigid"],
                                          rel=1e-8)
    shown = headline(result)
    assert shown["energy_input", "rigid"] == engineering(energies["rigid"], "J", digits=DIGITS)


def test_a_change_of_model_is_solved_on_its_own_equations(explorer):
    """Two modes of the exact formulation: the same energy as steady_state gives them."""
    result = explorer.update(formulation="exact", n_modes=2, frequency=25.0,
                             thorax_stiffness=BASE.thorax_stiffness)
    assert result.ok and result.systems["flexible"].n_modes == 2
    expected = cold("flexible", BASE, 2, "exact").metrics().energy_input
    assert result.systems["flexible"].metrics.energy_input == pytest.approx(expected, rel=1e-9)
    assert explorer.update(formulation="paper", n_modes=1).ok


@pytest.mark.parametrize("change, words", [
    (dict(set="transmission_ratio=1e300"), "no periodic orbit found"),
    (dict(set="thorax_stiffness=-1"), "thorax_stiffness = -1.0 is out of range"),
    (dict(set="thorax_stifness=3000"), "unknown parameter 'thorax_stifness'"),
    (dict(n_modes=7), "n_modes = 7 is out of range"),
    (dict(systems=()), "systems = ()"),
])
def test_an_impossible_setting_gives_the_message(explorer, change, words):
    """No orbit, or an input out of range: a result with flapsim's own message, no exception,
    no orbit; the next valid change is solved as before."""
    result = explorer.update(**change)
    assert not result.ok and result.systems == {}
    assert words in result.message
    assert set(headline(result).values()) == {"—"}
    back = explorer.update(set="transmission_ratio=0.0008")
    assert back.ok, back.message
    expected = cold("rigid", back.design.params).metrics().energy_input
    assert back.systems["rigid"].metrics.energy_input == pytest.approx(expected, rel=1e-9)


def test_reset_returns_to_the_start(explorer):
    explorer.update(frequency=30.0, set="thorax_loss_factor=0.1")
    result = explorer.reset()
    assert result.design == Design(BASE)
    assert result.systems["flexible"].metrics.energy_input == pytest.approx(
        cold("flexible", BASE).metrics().energy_input, rel=1e-9)


def test_the_toml_download_round_trips(tmp_path):
    """The parameters file the page hands out is read back by flapsim's loader to the same
    parameters, set ones (a slider's, an extension's) included."""
    explorer = Explorer(Design(BASE, systems=("rigid",)))
    result = explorer.update(frequency=27.4, set="thorax_loss_factor=0.05")
    assert result.ok, result.message
    path = tmp_path / "mine.toml"
    path.write_text(parameters_toml(result), encoding="utf-8")
    assert Parameters.load(path) == BASE.replace(frequency=27.4, thorax_loss_factor=0.05)


def test_the_csv_download_is_the_waveform_file_of_flapsim_steady(tmp_path):
    """The wingbeat CSV has the columns of flapsim's waveform writer, in order, and the same
    samples as `flapsim steady --waveforms` writes for those parameters."""
    explorer = Explorer(Design(BASE))
    result = explorer.update(frequency=24.0)
    text = wingbeat_csv(result)
    runs = [(s, one.orbit.waveforms()) for s, one in result.systems.items()]
    names, _ = waveform_columns(runs)
    assert text.splitlines()[0] == ",".join(names)
    ours = tmp_path / "explore.csv"
    ours.write_text(text, encoding="utf-8")
    theirs = tmp_path / "steady.csv"
    assert main(["steady", "--set", "frequency=24", "--waveforms", str(theirs)]) == 0
    assert theirs.read_text(encoding="utf-8").splitlines()[0] == ",".join(names)
    a, b = (np.genfromtxt(p, delimiter=",", names=True, comments="#", dtype=None,
                          encoding="utf-8") for p in (ours, theirs))
    assert a.shape == b.shape == (800,)
    assert list(a["system"]) == list(b["system"])
    for name in names[1:]:
        if np.all(np.isnan(b[name])):
            assert np.all(np.isnan(a[name]))
            continue
        scale = np.nanmax(np.abs(b[name]))
        np.testing.assert_allclose(a[name], b[name], rtol=0, atol=1e-7 * scale, err_msg=name)


def test_no_csv_without_an_orbit():
    """With Γ = 1e300 the rigid wings decouple and keep an orbit; the flexible ones have
    none, and no file is written: the error says why."""
    explorer = Explorer(Design(BASE))
    result = explorer.update(set="transmission_ratio=1e300")
    with pytest.raises(ValueError, match="no wingbeat to write: FWS: no periodic orbit"):
        wingbeat_csv(result)


def test_every_slider_reads_in_its_parameters_display_unit():
    """Each slider's unit is the parameter's display unit, its range 1/3 to 3 times the
    starting value (to a step), with the start on a step and at least STEPS round steps
    (the next round size up would make fewer), and it converts back to SI."""
    robot = BASE.replace(wing_length=0.015, thorax_stiffness=812.5, frequency=120.0)
    for params in (BASE, robot):
        for c in controls(params):
            label, factor = display(UNITS[c.name])
            assert c.factor == factor and (c.label == label or UNITS[c.name] == "1")
            value = getattr(params, c.name)
            assert c.to_si(c.start) == pytest.approx(value, rel=1e-12)
            assert c.low <= c.start <= c.high
            assert (c.start - c.low) / c.step == pytest.approx(round((c.start - c.low) / c.step),
                                                               abs=1e-6)
            assert c.start / SPAN <= c.low < c.start / SPAN + c.step
            assert c.start * SPAN - c.step < c.high <= c.start * SPAN * (1 + 1e-12)
            assert STEPS - 2 <= (c.high - c.low) / c.step < 2.5 * STEPS
    assert [c.name for c in controls(BASE)] == list(SLIDERS)
    assert control("thorax_stiffness", 2850.0).title == "thorax stiffness (N/m)"
    assert control("transmission_ratio", 0.8e-3).title == "transmission ratio (mm/rad)"
    with pytest.raises(ValueError, match="'thorax_damping' has no slider"):
        control("thorax_damping", 0.1)


def test_the_frequency_response_is_the_steady_states_at_each_frequency():
    """Each point of the sweep, warm-started from its neighbour, is the steady state solved
    from rest at that frequency; the points below the design's are walked down from it."""
    explorer = Explorer(Design(BASE))
    response = FrequencyResponse(explorer.result, 20.0, 30.0, 5)
    order = []
    while not response.finished:
        order.append(response.step())
    assert order == [2, 3, 4, 1, 0]  # up from 25 Hz, then down
    with pytest.raises(StopIteration):
        response.step()
    for i, f in enumerate(response.frequencies):
        for system in ("rigid", "flexible"):
            expected = cold(system, BASE.replace(frequency=float(f))).metrics()
            got = response.values[system]
            assert got["energy_input"][i] == pytest.approx(expected.energy_input, rel=1e-8)
            assert got["largest_multiplier"][i] == pytest.approx(expected.largest_multiplier,
                                                                 rel=1e-6)
    assert response.failures == {}


@pytest.mark.parametrize("low, high, points, words", [(30.0, 20.0, 5, "expected 0 < low < high"),
                                                      (20.0, 30.0, 1, "points = 1")])
def test_a_bad_frequency_range_is_refused(low, high, points, words):
    explorer = Explorer(Design(BASE, systems=("rigid",)))
    with pytest.raises(ValueError, match=words):
        FrequencyResponse(explorer.result, low, high, points)


@pytest.mark.parametrize("args, words", [
    (["--port", "70000"], "argument --port: 70000 is out of range: expected an integer from 0 "
                          "to 65535"),
    (["--port", "x"], "argument --port: 'x' is not an integer"),
    (["--modes", "0"], "argument --modes: 0 is out of range: expected an integer from 1 to 4 "
                       "or auto"),
    (["--set", "frequency=-3"], "--set frequency=-3: frequency = -3.0 is out of range"),
    (["--formulation", "exakt"], "argument --formulation: invalid choice: 'exakt'"),
])
def test_bad_input_to_the_command_is_one_line(capsys, args, words):
    """Each bad option: one line naming it and what is accepted, exit status 2, nothing
    served."""
    try:
        status = main(["explore", "--no-browser", *args])
    except SystemExit as stop:  # argparse's usage errors
        status = stop.code
    captured = capsys.readouterr()
    assert status == 2
    assert words in captured.err and len(captured.err.strip().splitlines()) == 1, captured.err
    assert "serving" not in captured.out


def test_a_port_in_use_is_one_line(capsys):
    """The port taken: one line naming the address and port, exit status 2, after the
    starting design was solved (nothing served)."""
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        assert main(["explore", "--no-browser", "--port", str(port)]) == 2
    captured = capsys.readouterr()
    assert captured.err.strip().count("\n") == 0
    assert f"flapsim explore: error: cannot listen on 127.0.0.1:{port}" in captured.err
    assert "serving" not in captured.out
