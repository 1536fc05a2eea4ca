"""The documentation's Sphinx extension (docs/_ext/flapsim_docs): the API pages document every
public name once, where it is defined; the included tables are flapsim's data; the gallery's
scraper takes the figures an example makes."""

from __future__ import annotations

import importlib
import re
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "docs" / "_ext"))

from flapsim_docs import _no_type_docstring  # noqa: E402
from flapsim_docs import api, scraper, snippets  # noqa: E402

DIRECTIVE = re.compile(r"^\.\. auto(class|exception|function|data):: (\S+)$", re.M)


@pytest.fixture(scope="module")
def pages():
    return api.api_pages()


def test_every_module_has_a_section(pages):
    """Every module of flapsim and of the derivation but the command line, the generated
    code and ``__main__`` is on a page, so a new module cannot be left out."""
    import pkgutil

    found = {m for text in pages.values()
             for m in re.findall(r"^\.\. automodule:: (\S+)$", text, re.M)}
    expected = {"flapsim", "flapsim.derive"}
    for root in ("flapsim", "flapsim.derive"):
        package = importlib.import_module(root)
        expected |= {i.name for i in pkgutil.walk_packages(package.__path__, root + ".")}
    expected = {m for m in expected if not m.endswith("__main__")
                and not m.startswith(("flapsim.cli", "flapsim.generated"))}
    assert found == expected
    assert "flapsim.cli" not in found and "flapsim.derive.model" in found


def test_every_public_name_is_documented_once_where_it_is_defined(pages):
    """Each name of each module's ``__all__`` has exactly one autodoc directive across the
    pages, under the module whose source defines it; re-exports link there."""
    targets = [t for text in pages.values() for _, t in DIRECTIVE.findall(text)]
    duplicated = sorted({t for t in targets if targets.count(t) > 1})
    assert not duplicated, duplicated
    documented = set(targets)
    modules = api.public_modules()
    for name in modules:
        module = importlib.import_module(name)
        for member in api.members(name, modules):
            assert member.target in documented, f"{name}.{member.name} -> {member.target}"
            home = importlib.import_module(member.home)
            assert getattr(home, member.name) is getattr(module, member.name)
    assert api.members("flapsim.forcing", modules)[0].home != "flapsim.forcing"


def test_reexports_resolve_through_imports(tmp_path, monkeypatch):
    """A constant and a function re-exported by a package are documented in the module
    that defines them; the package documents only what it defines itself."""
    package = tmp_path / "demo_pkg"
    package.mkdir()
    (package / "__init__.py").write_text(textwrap.dedent('''\
        """A package."""
        from .alpha import LIMIT, scale
        __all__ = ["LIMIT", "OWN", "scale"]
        #: defined here
        OWN = (1, 2)
        '''))
    (package / "alpha.py").write_text(textwrap.dedent('''\
        """Where things are defined."""
        __all__ = ["LIMIT", "scale"]
        #: a limit (m)
        LIMIT = 0.2
        def scale(x):
            """Twice ``x`` (m)."""
            return 2 * x
        '''))
    (package / "beta.py").write_text(textwrap.dedent('''\
        """A module that passes a constant on."""
        from .alpha import LIMIT
        __all__ = ["LIMIT"]
        '''))
    (package / "gamma.py").write_text(textwrap.dedent('''\
        """A helper module without __all__: its public functions are its API."""
        from .alpha import LIMIT
        def helper():
            """Nothing (s)."""
        def _private():
            """Not public."""
        '''))
    monkeypatch.syspath_prepend(str(tmp_path))
    modules = ["demo_pkg", "demo_pkg.alpha", "demo_pkg.beta", "demo_pkg.gamma"]
    assert [(m.name, m.home) for m in api.members("demo_pkg.gamma", modules)] == \
        [("helper", "demo_pkg.gamma")]
    homes = {m.name: (m.kind, m.home) for m in api.members("demo_pkg", modules)}
    assert homes == {"LIMIT": ("data", "demo_pkg.alpha"), "OWN": ("data", "demo_pkg"),
                     "scale": ("function", "demo_pkg.alpha")}
    assert [(m.name, m.home) for m in api.members("demo_pkg.beta", modules)] == \
        [("LIMIT", "demo_pkg.alpha")]
    assert api.summary("demo_pkg.alpha") == "Where things are defined."
    section = "\n".join(api.module_section("demo_pkg.beta", modules))
    assert ".. autodata::" not in section and "~demo_pkg.alpha.LIMIT" in section


def test_index_lists_every_page(pages):
    index = pages["index"]
    listed = set(re.findall(r"^   (flapsim\S*)$", index, re.M))
    assert listed == set(pages) - {"index"}


def test_parameter_table_is_the_parameters():
    """One row per parameter, with its SI unit and the hawkmoth's value."""
    from flapsim.parameters import UNITS, hawkmoth

    rows = [line.split(" | ") for line in snippets.parameter_table().splitlines()[2:]]
    assert [r[0].strip("| `") for r in rows] == list(UNITS)
    base = hawkmoth()
    for name, unit, value, _ in rows:
        name = name.strip("| `")
        assert unit == ("—" if UNITS[name] == "1" else UNITS[name])
        expected = getattr(base, name)
        assert (value == "unset") if expected is None else float(value) == pytest.approx(expected)


def test_formulation_and_metric_tables_follow_the_data():
    from flapsim.metrics import METRICS
    from flapsim.options import FORMULATIONS

    lines = snippets.formulation_table().splitlines()
    assert lines[0] == "| assumption | " + " | ".join(f"`{n}`" for n in FORMULATIONS) + " |"
    for line in lines[2:]:
        cells = [c.strip(" `") for c in line.strip("|").split("|")]
        assert cells[1:] == [FORMULATIONS[n][cells[0]] for n in FORMULATIONS]
    metric_rows = snippets.metric_table().splitlines()[2:]
    assert [r.split(" | ")[0].strip("| `") for r in metric_rows] == list(METRICS)
    assert "\\|" in snippets.metric_table()  # |dx/dt| escaped, not a column break


def test_command_output_is_the_command_line():
    text = snippets.command_output(["steady"])
    assert "rigid wings (RWS)" in text and "input energy per wingbeat" in text
    with pytest.raises(RuntimeError, match="exited with status 2"):
        snippets.command_output(["steady", "--set", "frequency=-1"])


def test_new_figures_finds_each_figure_once():
    from matplotlib.figure import Figure

    one, two, three = Figure(), Figure(), Figure()
    namespace = {"figure": one, "figures": {"a": two, "b": one}, "pair": (three,), "n": 3}
    assert scraper.new_figures(namespace) == [one, two, three]
    setattr(two, scraper._SCRAPED, True)
    assert scraper.new_figures(namespace) == [one, three]


def test_figure_scraper_saves_the_figures(tmp_path):
    pytest.importorskip("sphinx_gallery")
    from matplotlib.figure import Figure

    figure = Figure(figsize=(2, 1))
    figure.subplots().plot([0, 1], [1, 0])
    paths = iter([tmp_path / "image_001.png", tmp_path / "image_002.png"])
    rst = scraper.figure_scraper(None, {"example_globals": {"figure": figure},
                                        "image_path_iterator": paths},
                                 {"src_dir": str(tmp_path)})
    assert (tmp_path / "image_001.png").stat().st_size > 0
    assert "image_001.png" in rst and not (tmp_path / "image_002.png").exists()
    assert scraper.figure_scraper(None, {"example_globals": {"figure": figure},
                                         "image_path_iterator": paths},
                                  {"src_dir": str(tmp_path)}) == ""


def test_a_constant_without_a_doc_comment_gets_no_type_docstring():
    lines = dict.__doc__.splitlines()
    _no_type_docstring(None, "data", "x", {}, {}, lines)
    assert lines == []
    own = ["The one place units live."]
    _no_type_docstring(None, "data", "x", {}, {}, own)
    assert own == ["The one place units live."]
