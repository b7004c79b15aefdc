"""Live plots (viser's uPlot) of C, A, the eigenvalues of the rule's loop matrix, |xi| and E,
speed, and the matrix a rule keeps beyond C and A (Sox's S, DEP's C_u); plus the current
matrices as small colour tables, like LpzRobots' guilogger and matrixviz.

The charts are made once; when the controller's shape changes (a sensor switch, a new world)
or the shown sphere's rule does, they get new titles and series and start again from one
point. They are fed from the lab's bounded ``History``, so their cost does not grow with the
length of the run. Positions and lengths are in diameters of the sphere.
"""

from __future__ import annotations

import colorsys
import html

import numpy as np
import viser
from numpy.typing import NDArray
from viser import uplot

from ..core.controllers.registry import DEFAULT_RULE, RULES
from .history import PlotData

MOTOR_HUES = (0.0, 0.36, 0.62)  # red, green, blue: the colours of the x, y and z masses
ROBOT_HUES = (0.08, 0.78, 0.5, 0.9)
TWIN_STROKE = "rgb(120,120,130)"  # the frozen twin's lines: grey, as its sphere
X_SCALE = {"x": uplot.Scale(time=False, auto=True)}  # viser 1.1: seconds, not dates
# viser 1.1's client never draws a chart that was created, or updated, without points, whatever
# data comes later; so every chart starts with one point and is never sent an empty series.
START = np.zeros(1)


def colour(hue: float, lightness: float = 0.45) -> str:
    r, g, b = colorsys.hls_to_rgb(hue, lightness, 0.75)
    return f"rgb({int(255 * r)},{int(255 * g)},{int(255 * b)})"


def shade(index: int, count: int) -> float:
    """Lightness of the ``index``-th of ``count`` lines that share a hue."""
    return 0.3 + 0.4 * index / max(count - 1, 1)


def time_series(label: str = "t (s)") -> uplot.Series:
    return uplot.Series(label=label)


def line(label: str, stroke: str, dash: tuple[float, ...] | None = None, scale: str = "y"):
    series = uplot.Series(label=label, stroke=stroke, width=1.5, scale=scale)
    if dash is not None:
        series["dash"] = dash
    return series


def matrix_table(name: str, matrix: NDArray[np.float64], rows: str, cols: str) -> str:
    """An HTML table of ``matrix`` with each cell coloured blue (<0) to red (>0), full colour
    at the largest magnitude, which the scale states; the cells carry as many decimals as
    show two significant digits of it, so a coloured cell never reads 0.00."""
    largest = float(np.abs(matrix).max()) if matrix.size else 0.0
    scale = largest if largest > 0 else 1.0
    places = int(min(max(2, 1 - np.floor(np.log10(scale))), 8))
    cells = []
    for i, row in enumerate(matrix):
        tds = []
        for value in row:
            level = int(255 * (1 - min(abs(value) / scale, 1.0)))
            rgb = (255, level, level) if value >= 0 else (level, level, 255)
            ink = "#fff" if level < 110 else "#000"  # white on the dark cells, black on light
            tds.append(
                f'<td style="background:rgb{rgb};color:{ink};padding:2px 5px;text-align:right;'
                f'font-family:monospace;font-size:11px">{value:+.{places}f}</td>'
            )
        cells.append(f"<tr><th style='font-size:11px;padding-right:4px'>{rows}{i}</th>")
        cells[-1] += "".join(tds) + "</tr>"
    header = "".join(f"<th style='font-size:11px'>{cols}{j}</th>" for j in range(matrix.shape[1]))
    legend = f"colour scale ±{largest:.2g}" if largest > 0 else "all zero"
    return (
        f"<div style='margin:2px 0 8px 0'><b>{html.escape(name)}</b> "
        f"<span style='font-size:11px;color:#777'>({legend})</span>"
        f"<table style='border-collapse:collapse;margin-top:3px'><tr><th></th>{header}</tr>"
        f"{''.join(cells)}</table></div>"
    )


PATH_SIZE = (400, 300)  # pixels of the x-y path view


def sphere_names(robots: int, twins: int) -> list[str]:
    """What the plots call each sphere: the learner(s), then the frozen twin('s spheres)."""
    if not twins:
        return [f"robot {r}" for r in range(robots)]
    learners = ["learner"] if robots == 1 else [f"robot {r}" for r in range(robots)]
    return learners + (["frozen twin"] if twins == 1 else [f"twin {r}" for r in range(twins)])


def sphere_stroke(r: int, robots: int) -> str:
    """Sphere ``r``'s line colour; the spheres from ``robots`` on are the twin's (grey)."""
    return TWIN_STROKE if r >= robots else colour(ROBOT_HUES[r % len(ROBOT_HUES)], 0.45)


def path_svg(x: NDArray[np.float64], y: NDArray[np.float64], robots: int | None = None) -> str:
    """The x-y path of every sphere (K, R, in diameters) over the plot window as an inline
    SVG, equal scales, north up, a dot where each path ends (as the paper's Figs. 2 to 4);
    the spheres from ``robots`` on are a frozen twin's, drawn grey and dashed."""
    width, height = PATH_SIZE
    margin = 14
    title = "<div style='font-size:12px;text-align:center'><b>x-y path, last 3 minutes</b>"
    if len(x) < 2:
        return title + " (no path yet)</div>"
    low = np.array([x.min(), y.min()])
    span = max(float(np.max([x.max(), y.max()] - low)), 1.0)
    scale = min(width - 2 * margin, height - 2 * margin) / span
    centre = (np.array([x.max(), y.max()]) + low) / 2

    def pixels(px: NDArray[np.float64], py: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.stack(
            [width / 2 + (px - centre[0]) * scale, height / 2 - (py - centre[1]) * scale], axis=1
        )

    parts = []
    learners = x.shape[1] if robots is None else robots
    for r in range(x.shape[1]):
        stroke = sphere_stroke(r, learners)
        dash = " stroke-dasharray='4 3'" if r >= learners else ""
        points = pixels(x[:, r], y[:, r])
        path = " ".join(f"{u:.1f},{v:.1f}" for u, v in points)
        end_u, end_v = points[-1]
        parts.append(
            f"<polyline points='{path}' fill='none' stroke='{stroke}' stroke-width='1.5'{dash}/>"
            f"<circle cx='{end_u:.1f}' cy='{end_v:.1f}' r='3' fill='{stroke}'/>"
        )
    bar = max(1.0, 10.0 ** np.floor(np.log10(span / 2)))  # a scale bar of a round length
    scale_bar = (
        f"<line x1='{margin}' y1='{height - 6}' x2='{margin + bar * scale:.1f}' "
        f"y2='{height - 6}' stroke='#555' stroke-width='2'/><text x='{margin}' "
        f"y='{height - 9}' font-size='10' fill='#555'>{bar:g} "
        f"diameter{'' if bar == 1 else 's'}</text>"
    )
    return (
        f"{title}<br><svg width='{width}' height='{height}' "
        f"style='background:#fafafa;border:1px solid #ddd'>{''.join(parts)}{scale_bar}</svg>"
        "</div>"
    )


def retitle(chart: viser.GuiUplotHandle, title: str, series: tuple) -> bool:
    """Give ``chart`` this title and these series if it has others; True if it had.

    viser 1.1's client builds a new uPlot whenever a chart's options arrive anew (uPlot
    marks up the series objects it is given, so even the same series compare unequal), and
    it carries each chart's x range over as a share of the data's span, read from the old
    uPlot. A new uPlot that gets its first data in the same render reads a range never
    applied: after a snapshot's upload the charts kept ending at about 0.8 t. So unchanged
    options are not sent again, and after a change the data waits for the next render
    (``Plots.series_changed``)."""
    if chart.title == title and tuple(chart.series) == series:
        return False
    chart.title, chart.series = title, series
    return True


class Plots:
    """The uPlot charts and matrix tables of one layout (robots, sensors, motors)."""

    def __init__(self, gui: viser.GuiApi, plots_tab: viser.GuiTabHandle, matrices_tab) -> None:
        self.gui, self.plots_tab, self.matrices_tab = gui, plots_tab, matrices_tab
        self.handles: list = []
        self.shape: tuple[int, int, int] = (0, 0, 0)
        self.rule = DEFAULT_RULE
        self.diameter = 1.0  # positions are shown in diameters of the sphere
        self.robot = 0
        self.learners = 0  # spheres of the learner; those after them in the data are a twin's

    def build(
        self,
        robots: int,
        n_sensors: int,
        n_motors: int,
        rule: str = DEFAULT_RULE,
        diameter: float = 1.0,
        twins: int = 0,
    ) -> None:
        """Show the charts for R robots with n sensors and m motors, the shown sphere running
        ``rule``, and the ``twins`` spheres of a frozen twin in the speed and path plots
        (the data holds R + twins spheres). The charts are made once and then given new
        titles, series and a first point: a chart removed while its last data is on the way
        makes viser's client log 'Tried to update non-existent component'."""
        self.series_changed = False  # a chart's series or title changed: see ``retitle``
        self.shape = (robots + twins, n_sensors, n_motors)
        self.learners = robots
        names = sphere_names(robots, twins)
        self.rule, self.diameter = rule, diameter
        entry = RULES[rule]
        extra = entry.extra_matrix
        self.extra_shape = (
            (0, 0)
            if extra is None
            else extra.read(
                np.zeros(entry.state_size(n_sensors, n_motors, entry.config())), n_sensors, n_motors
            ).shape
        )
        self.c_count = n_sensors * n_motors
        n, m = n_sensors, n_motors
        c_series = [
            line(f"C{i}{j}", colour(MOTOR_HUES[i], shade(j, n))) for i in range(m) for j in range(n)
        ]
        a_series = [
            line(f"A{i}{j}", colour(MOTOR_HUES[j], shade(i, n))) for i in range(n) for j in range(m)
        ]
        eig_series = [line(f"Re λ{k}", colour(MOTOR_HUES[k])) for k in range(m)]
        eig_series += [line(f"|λ{k}|", colour(MOTOR_HUES[k], 0.6), (5, 4)) for k in range(m)]
        speed_series = [line(name, sphere_stroke(r, robots)) for r, name in enumerate(names)]
        position_series = [
            line(f"{axis} {name}", sphere_stroke(r, robots), None if axis == "x" else (5, 4))
            for axis in ("x", "y")
            for r, name in enumerate(names)
        ]
        rows, cols = self.extra_shape
        extra_series = [
            line(f"{extra.name}{i}{j}", colour(MOTOR_HUES[i % 3], shade(j, cols)))
            for i in range(rows)
            for j in range(cols)
        ] if extra is not None else [line("-", colour(0.0))]  # fmt: skip
        c_title, a_title = entry.c_title, entry.a_title
        charts = {
            "c": (f"{c_title}; colour = motor x/y/z", c_series),
            "a": (f"{a_title}; colour = motor x/y/z", a_series),
            "eig": (f"Eigenvalues of {entry.loop_matrix} ({rule})", eig_series),
            "extra": ("" if extra is None else f"{extra.name} ({extra.what})", extra_series),
            "speed": (
                "Speed (diameters/s), learner against its frozen twin"
                if twins
                else "Speed (diameters/s)",
                speed_series,
            ),
            "position": ("x(t) solid, y(t) dashed, in diameters (as Fig. 5)", position_series),
        }
        if not self.handles:
            self._make(charts)
        else:
            for key, (title, series) in charts.items():  # the caller makes this atomic
                chart = self._charts[key]
                self.series_changed |= retitle(chart, title, (time_series(), *series))
                chart.data = tuple(START for _ in range(len(series) + 1))
            self.error_plot.data = (START, START, START)
            self.path_view.content = path_svg(np.zeros((0, robots)), np.zeros((0, robots)))
            self.matrices.content = ""
        self._charts["extra"].visible = extra is not None

    @property
    def extra_plot(self) -> viser.GuiUplotHandle | None:
        """The chart of the rule's extra matrix, or None when the shown rule keeps none."""
        return self._charts["extra"] if self.extra_shape != (0, 0) else None

    def _make(self, charts: dict[str, tuple[str, list]]) -> None:
        """Create every chart once (in the order they are shown)."""
        compact = uplot.Legend(show=False)
        robots = self.shape[0]
        with self.plots_tab:
            self._charts = {
                key: self._plot(title, series, None if key in ("eig", "speed") else compact)
                for key, (title, series) in charts.items()
                if key not in ("speed", "position")
            }
            self.error_plot = self.gui.add_uplot(
                (START, START, START),
                (time_series(), line("|ξ|", colour(0.6)), line("E", colour(0.0), scale="E")),
                title="|ξ| (left) and E (right)",
                scales=X_SCALE | {"y": uplot.Scale(auto=True), "E": uplot.Scale(auto=True)},
                axes=(uplot.Axis(), uplot.Axis(scale="y"), uplot.Axis(scale="E", side=1)),
                aspect=2.0,
            )
            for key in ("speed", "position"):
                title, series = charts[key]
                self._charts[key] = self._plot(title, series)
            self.path_view = self.gui.add_html(
                path_svg(np.zeros((0, robots)), np.zeros((0, robots)))
            )
        with self.matrices_tab:
            self.matrices = self.gui.add_html("")
        self.c_plot, self.a_plot = self._charts["c"], self._charts["a"]
        self.eig_plot = self._charts["eig"]
        self.speed_plot, self.position_plot = self._charts["speed"], self._charts["position"]
        self.handles = [
            self.c_plot,
            self.a_plot,
            self.eig_plot,
            self.error_plot,
            self.speed_plot,
            self.position_plot,
            self.path_view,
            self.matrices,
            self._charts["extra"],
        ]

    def _plot(self, title: str, series: list, legend: uplot.Legend | None = None):
        return self.gui.add_uplot(
            tuple(START for _ in range(len(series) + 1)),
            (time_series(), *series),
            title=title,
            scales=X_SCALE,
            legend=legend,
            aspect=2.0,
        )

    def show(self, data: PlotData, robot: int) -> None:
        """Push the plotted series of ``robot`` (series with no points yet are left as they
        are: a chart once sent no points is never drawn again by viser 1.1's client)."""
        r = min(robot, self.learners - 1)
        t, K = data.learn_t, len(data.learn_t)
        if K:
            self.c_plot.data = (t, *data.C[:, r].reshape(K, self.c_count).T)
            self.a_plot.data = (t, *data.A[:, r].reshape(K, self.c_count).T)
            eig = data.eigenvalues[:, r]
            self.eig_plot.data = (t, *eig.real.T, *np.abs(eig).T)
            if self.extra_plot is not None:
                rows, cols = self.extra_shape
                extra = data.extra[:, r, :rows, :cols].reshape(K, rows * cols)
                self.extra_plot.data = (t, *extra.T)
        if len(data.row_t):
            self.error_plot.data = (data.row_t, data.xi_norm[:, r], data.error[:, r])
            self.speed_plot.data = (data.row_t, *data.speed.T)
            x, y = data.x / self.diameter, data.y / self.diameter
            self.position_plot.data = (data.row_t, *x.T, *y.T)
            self.path_view.content = path_svg(x, y, self.learners)

    def payload_bytes(self, data: PlotData) -> int:
        """About what ``show`` sends for ``data``: every charted number as float64 (viser's
        type) and the x-y path's text (about 14 characters a point)."""
        K, rows = len(data.learn_t), len(data.row_t)
        robots, _, m = self.shape
        arrays = 2 * (1 + self.c_count) + (1 + 2 * m)  # C, A and the eigenvalues, K long
        if self.extra_plot is not None:
            arrays += 1 + self.extra_shape[0] * self.extra_shape[1]
        timed = 3 + (1 + robots) + (1 + 2 * robots)  # |xi| and E, speed, x(t) and y(t)
        return 8 * (K * arrays + rows * timed) + 14 * rows * robots

    def show_matrices(
        self,
        C: NDArray[np.float64],
        A: NDArray[np.float64],
        robot: int,
        extra: NDArray[np.float64] | None = None,
    ) -> None:
        """The current C (m x n), A (n x m) and the rule's extra matrix (top-left of ``extra``)
        of ``robot`` as coloured tables."""
        tables = matrix_table(f"C of robot {robot} ({self.rule})", C, "y", "x")
        tables += matrix_table(f"A of robot {robot}", A, "x", "y")
        matrix = RULES[self.rule].extra_matrix
        if matrix is not None and extra is not None:
            rows, cols = self.extra_shape
            labels = ("x", "x") if rows == cols else ("y", "x")
            tables += matrix_table(f"{matrix.name} of robot {robot}", extra[:rows, :cols], *labels)
        self.matrices.content = tables
