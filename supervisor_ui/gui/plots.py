"""The tablet's two live plots, defined once for the Plots tab and the end-of-session summary.

Session minutes on the x axis (uPlot would read the numbers as UNIX time and print dates), a fixed
height so both plots fit on a 768 px screen under the proposal card, and room at the top so the
highest tick label is not cut.
"""

from __future__ import annotations

import numpy as np
import viser
import viser.uplot

PlotData = tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
#: Height of each plot (px): two of them and their titles fit under the card at 768 px.
PLOT_HEIGHT_PX = 150
_PADDING = (14, 10, 0, 0)  # top, right, bottom, left (px)


def _x() -> dict[str, viser.uplot.Scale]:
    return {"x": viser.uplot.Scale(time=False, auto=True)}


def _axes(y_label: str) -> tuple[viser.uplot.Axis, ...]:
    return (
        viser.uplot.Axis(label="session minutes", labelSize=18, size=30),
        viser.uplot.Axis(label=y_label, labelSize=18, size=40),
    )


def add_plots(
    gui: viser.GuiApi, data: PlotData | None = None
) -> tuple[viser.GuiUplotHandle, viser.GuiUplotHandle]:
    """The acceptance and the interventions plots, in the current GUI container."""
    empty = (np.zeros(1), np.zeros(1))
    acceptance = gui.add_uplot(
        data[0] if data is not None else empty,
        (viser.uplot.Series(label="minutes"),
         viser.uplot.Series(label="accepted", stroke="#2f9e44", width=2)),
        title="Acceptance (last 10 proposals)", height=PLOT_HEIGHT_PX, padding=_PADDING,
        scales={**_x(), "y": viser.uplot.Scale(auto=False, range=(0.0, 1.0))},
        axes=_axes("accepted"),
    )  # fmt: skip
    interventions = gui.add_uplot(
        data[1] if data is not None else empty,
        (viser.uplot.Series(label="minutes"),
         viser.uplot.Series(label="per min", stroke="#e8590c", width=2)),
        title="Interventions per minute (last 60 s)", height=PLOT_HEIGHT_PX, padding=_PADDING,
        scales=_x(), axes=_axes("per minute"),
    )  # fmt: skip
    return acceptance, interventions
