"""The explorer's frequency-response panel: the range, the button, the progress and the plots of
a :class:`~.response.FrequencyResponse` as its points come in.

Each point is one job on the page's solver thread (``page.solver``, :data:`.app.SOLVER`), queued after the
previous one is shown, so a slider moved during a sweep is answered between two points.  The
sweep is of the design at the moment the button was pressed; when the design moves on, the
panel says so (the current frequency is marked on the plots all the same).
"""

from __future__ import annotations

import functools
import html
import math
import sys
import traceback

import numpy as np
from bokeh.layouts import column, row
from bokeh.models import Button, ColumnDataSource, Div, RangeSlider, Span, Spinner
from bokeh.plotting import figure

from ..options import SYSTEM_LABELS, SYSTEMS
from ..plots.style import axis_label, display_scale
from .controls import Control
from .response import POINTS, FrequencyResponse
from .state import Design

__all__ = ["COLOURS", "MAX_POINTS", "ResponsePanel"]

#: The most points a sweep takes from the page.
MAX_POINTS = 401
#: Each system's colour, as in the wingbeat plots.
COLOURS = {"rigid": "#1f77b4", "flexible": "#d62728"}


class ResponsePanel:
    """The frequency-response panel of a :class:`~.app.Page`.

    Parameters
    ----------
    page : Page
        The page it belongs to (its document, explorer and solver).
    frequency : Control
        The frequency slider's control: the range offered to start with.
    """

    def __init__(self, page, frequency: Control):
        self.page, self._token, self._sweep = page, 0, None
        self.range = RangeSlider(start=frequency.low, end=frequency.high,
                                 value=(frequency.low, frequency.high), step=frequency.step,
                                 format=frequency.format, title="frequency range (Hz)",
                                 name="response_range", width=420)
        self.points = Spinner(title="points", low=2, high=MAX_POINTS, step=1, value=POINTS,
                              name="response_points", width=90)
        self.sweep_button = Button(label="sweep the frequency", button_type="primary",
                                   name="sweep", width=200)
        self.stop_button = Button(label="stop", name="stop_sweep", width=80, disabled=True)
        self.sweep_button.on_click(self.start)
        self.stop_button.on_click(self.stop)
        self.progress = Div(text="press the button to sweep the current design over the "
                            "range", name="sweep_progress", width=760)
        columns = ["frequency", "saving"] + [f"{s}{tail}" for s in SYSTEMS
                                             for tail in ("", "_unstable")]
        self.source = ColumnDataSource(data={c: [] for c in columns}, name="response")
        self.energy = figure(width=385, height=230, title="input energy per wingbeat",
                             toolbar_location=None, name="response_energy")
        self.saving = figure(width=385, height=230, title="FWS's saving, 1 − E_FWS/E_RWS",
                             toolbar_location=None, name="response_saving")
        for system in SYSTEMS:
            self.energy.line("frequency", system, source=self.source, color=COLOURS[system],
                             line_width=2, legend_label=SYSTEM_LABELS[system])
            self.energy.scatter("frequency", system, source=self.source, size=4,
                                color=COLOURS[system])
            self.energy.scatter("frequency", f"{system}_unstable", source=self.source, size=9,
                                marker="x", color="black", legend_label="unstable")
        self.saving.line("frequency", "saving", source=self.source, color="#2ca02c",
                         line_width=2)
        self.saving.scatter("frequency", "saving", source=self.source, size=4, color="#2ca02c")
        self.saving.yaxis.axis_label = "saving (%)"
        self.energy.legend.location = "top_right"
        self.energy.legend.label_text_font_size = "10px"
        self.marks = []
        for fig in (self.energy, self.saving):
            fig.xaxis.axis_label = "frequency (Hz)"
            mark = Span(location=frequency.start, dimension="height", line_dash="dashed",
                        line_color="#888")
            fig.add_layout(mark)
            self.marks.append(mark)
        self.plots = row(self.energy, self.saving, visible=False)  # drawn once swept
        self.layout = column(Div(text="<b>frequency response</b>"),
                             row(self.range, self.points),
                             row(self.sweep_button, self.stop_button), self.progress,
                             self.plots)

    def moved(self, design: Design) -> None:
        """The design changed: mark its frequency, and say if the sweep shown is of another.

        Parameters
        ----------
        design : Design
            The design now shown.
        """
        for mark in self.marks:
            mark.location = design.params.frequency
        sweep = self._sweep
        if sweep is None or not sweep.finished:
            return
        same = design.changed(frequency=sweep.design.params.frequency) == sweep.design
        self.progress.text = self._done_text(sweep) + ("" if same else
                                                       " <b>The design has changed since: "
                                                       "sweep again.</b>")

    def start(self) -> None:
        """Start a sweep of the current design over the range (the button)."""
        result = self.page.explorer.result
        low, high = self.range.value
        try:
            sweep = FrequencyResponse(result, low, high, int(self.points.value))
        except ValueError as error:
            self.progress.text = f"<span style='color:#a00'>{html.escape(str(error))}</span>"
            return
        self._token += 1
        self._sweep = sweep
        energies = [one.metrics.energy_input for one in result.systems.values()]
        self._unit = display_scale(energies, "J")
        self.energy.yaxis.axis_label = axis_label("E_in", self._unit[0])
        self._draw(sweep)
        self.plots.visible = True
        self.sweep_button.disabled, self.stop_button.disabled = True, False
        self.sweep_button.label = "sweeping…"
        self.progress.text = f"sweeping: 0 of {sweep.frequencies.size} points"
        self._next(sweep, self._token)

    def stop(self) -> None:
        """Stop the sweep after the point being solved (the button; or the page closed)."""
        self._token += 1
        self.sweep_button.disabled, self.stop_button.disabled = False, True
        self.sweep_button.label = "sweep the frequency"
        if self._sweep is not None and not self._sweep.finished:
            self.progress.text = (f"stopped after {self._sweep.done} of "
                                  f"{self._sweep.frequencies.size} points")

    def _next(self, sweep: FrequencyResponse, token: int) -> None:
        self.page.solver.submit(self._step, sweep, token)

    def _step(self, sweep: FrequencyResponse, token: int) -> None:
        """On the solver's thread: one point, then shown on the page's."""
        if token != self._token:
            return
        try:
            sweep.step()
        except Exception as error:  # a bug: say it, stop the sweep
            traceback.print_exc(file=sys.stderr)
            sweep.failures[math.nan] = f"internal error: {error!r}"
            self.page.doc.add_next_tick_callback(self.stop)
            return
        self.page.doc.add_next_tick_callback(functools.partial(self._stepped, sweep, token))

    def _stepped(self, sweep: FrequencyResponse, token: int) -> None:
        if token != self._token:
            return
        self._draw(sweep)
        if sweep.finished:
            self.stop()
            self.progress.text = self._done_text(sweep)
            return
        self.progress.text = f"sweeping: {sweep.done} of {sweep.frequencies.size} points"
        self._next(sweep, token)

    def _draw(self, sweep: FrequencyResponse) -> None:
        factor = self._unit[1]
        data = {"frequency": sweep.frequencies}
        for system in SYSTEMS:
            values = sweep.values.get(system)
            if values is None:
                data[system] = data[f"{system}_unstable"] = np.full(sweep.frequencies.size,
                                                                    np.nan)
                continue
            energy = values["energy_input"] * factor
            data[system] = energy
            data[f"{system}_unstable"] = np.where(values["largest_multiplier"] >= 1, energy,
                                                  np.nan)
        if set(sweep.values) == set(SYSTEMS):
            data["saving"] = 100 * (1 - sweep.values["flexible"]["energy_input"]
                                    / sweep.values["rigid"]["energy_input"])
        else:
            data["saving"] = np.full(sweep.frequencies.size, np.nan)
        self.source.data = data

    @staticmethod
    def _done_text(sweep: FrequencyResponse) -> str:
        f = sweep.frequencies
        text = (f"{f.size} points from {f[0]:g} to {f[-1]:g} Hz, each warm-started from its "
                f"neighbour")
        if sweep.failures:
            first = next(iter(sweep.failures.items()))
            text += (f"; no orbit at {len(sweep.failures)} of them (gaps), e.g. at {first[0]:g}"
                     f" Hz: {html.escape(first[1][:300])}")
        return text
