"""The README's commands and example work as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def test_python_example_runs():
    """The README's Python block runs as it stands, and gives the numbers it describes."""
    code = re.search(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S).group(1)
    namespace = {}
    exec(compile(code, str(README), "exec"), namespace)
    assert namespace["run"].states.shape[0] == 5001  # the transient returns the times asked
    loop = namespace["previous"]  # the loop's last orbit, from the secant of the two before
    assert loop.params.frequency == 23.0 and loop.iterations == 2
    assert namespace["ds"]["energy_input"].shape == (81, 2)
    assert len(namespace["studies"]) == 2


def test_first_lines_are_the_two_setup_commands():
    """Install-and-run, then test: the two commands a new user types first."""
    lines = [line.strip() for line in README.read_text(encoding="utf-8").splitlines()[:6]
             if line.strip()]
    assert lines[1] == "pip install -e '.[test]' && flapsim steady"
    assert lines[2] == "make test"


def test_optimal_example_runs():
    """The README's optimal-drive block runs as it stands: the optimum meets its target and
    its deflection bound, and CVODES confirms it."""
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(encoding="utf-8"), re.S)
    code = next(block for block in blocks if "DriveProblem" in block)
    namespace = {}
    exec(compile(code, str(README), "exec"), namespace)
    solution, verification = namespace["solution"], namespace["verification"]
    assert verification.passed
    assert verification.transient_aero_force >= 0.018 * (1 - 1e-5)
    assert verification.transient_peak_deflection <= 0.0095 * (1 + 1e-3)
    assert solution.design["thorax_stiffness"] != namespace["params"].thorax_stiffness
