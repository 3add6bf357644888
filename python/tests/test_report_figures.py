"""The figures of heli_cosim.report, drawn from constructed runs (no FMU, fast).

Oracle: the constructed data itself. Each trajectory is a closed form chosen so that the property
under test is known: a start-up spike of a known height, a disturbance response of a known
amplitude, a case whose onset and stop time differ from the paper's (so nothing can be hard-coded
to them), and FMU defaults that differ from the shipped ones (so the limits must be read).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np
import pytest
import matplotlib.pyplot as plt
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.text import Text

from heli_cosim import cases, metrics, report
from heli_cosim.cases import EXPERIMENTS, Case, Disturbance, Run
from heli_cosim.cosim import Trajectory

STEP = 0.01


def _trajectory(case: Case, t_stop: float, tau: float, bump: float, spike: float) -> Trajectory:
    """First-order step responses with time constant ``tau``; from the disturbance onset on, an
    error bump of height ``bump`` (rad) on both axes; voltages with a start-up spike of height
    ``spike`` (V) over a steady 6 V (pitch) / -2 V (yaw), 1 V lower from the onset on."""
    t = np.round(np.arange(0.0, t_stop + STEP / 2, STEP), 10)
    d = case.disturbance
    since = np.zeros_like(t) if d is None else np.clip(t - d.onset, 0.0, None)
    after = np.zeros_like(t) if d is None else np.where(t >= d.onset, 1.0, 0.0)
    shape = 4.0 * since * np.exp(1.0 - 4.0 * since)  # 0 at the onset, peak 1 at 0.25 s after it
    signals = {}
    for (_, angle, volt), ref, steady in zip(report.AXES, case.reference, (6.0, -2.0)):
        signals[angle] = ref * (1.0 - np.exp(-t / tau)) - bump * shape
        signals[f"controller.{volt}"] = steady + spike * np.exp(-t / 0.02) - after
    return Trajectory(time=t, signals=signals)


def _runs(
    case: Case,
    plant: str = "nonlinear",
    t_stop: float = 4.0,
    bumps: Sequence[float] = (0.02, 0.3, 0.008, 0.012),
    spike: float = 100.0,
) -> list[Run]:
    """One run per controller of cases.toml (bump i for controller i)."""
    runs = []
    for i, (controller, bump) in enumerate(zip(EXPERIMENTS.controller_names, bumps)):
        tr = _trajectory(case, t_stop, tau=0.05 + 0.05 * i, bump=bump, spike=spike * (1 - 0.2 * i))
        runs.append(Run(case, plant, controller, tr, cases.run_metrics(tr, case)))
    return runs


@pytest.fixture()
def close_figures() -> Iterator[list[report.GroupFigure]]:
    """The figures a test draws, closed after it."""
    drawn: list[report.GroupFigure] = []
    yield drawn
    for g in drawn:
        plt.close(g.figure)


def _draw(
    drawn: list[report.GroupFigure],
    plant: str,
    case: Case,
    runs: Sequence[Run],
    nominal: Sequence[Run] = (),
    defaults: report.FmuDefaults | None = None,
) -> report.GroupFigure:
    g = report.draw_group(plant, case, runs, nominal=nominal, defaults=defaults)
    drawn.append(g)
    return g


def _lines(ax: Axes, gid: str) -> list[Line2D]:
    return [line for line in ax.get_lines() if line.get_gid() == gid]


def _x0(line: Line2D) -> float:
    """The first x of a line (an axvline's position)."""
    return float(np.asarray(line.get_xdata(), dtype=float)[0])


def _y0(line: Line2D) -> float:
    """The first y of a line (an axhline's level, a marker's height)."""
    return float(np.asarray(line.get_ydata(), dtype=float)[0])


def _legend_texts(g: report.GroupFigure) -> list[str]:
    return [t.get_text() for legend in g.figure.legends for t in legend.get_texts()]


#: A disturbance case with an onset, a value and a stop time that are not the paper's.
SHIFTED = dataclasses.replace(
    EXPERIMENTS.case("disturbance"), key="shifted", disturbance=Disturbance((0.5, -0.25), onset=1.7)
)


def test_error_panels_cover_the_disturbance_window(close_figures: list[report.GroupFigure]) -> None:
    runs = _runs(SHIFTED, t_stop=4.2)
    g = _draw(close_figures, "nonlinear", SHIFTED, runs)
    assert SHIFTED.disturbance is not None
    onset = SHIFTED.disturbance.onset
    for j, (axis, angle, _) in enumerate(report.AXES):
        ax = g.panels[f"error_{axis}"]
        assert ax.get_xlim() == pytest.approx((onset, 4.2))
        lines = _lines(ax, "error")
        assert len(lines) == len(runs)
        for line, run in zip(lines, runs):
            t = np.asarray(line.get_xdata(), dtype=float)
            e = np.asarray(line.get_ydata(), dtype=float)
            inside = run.trajectory.time >= onset
            np.testing.assert_array_equal(t, run.trajectory.time[inside])
            np.testing.assert_array_equal(e, SHIFTED.reference[j] - run.trajectory[angle][inside])
        # The smallest rejection (8 mrad) is readable next to the largest (0.3 rad): the view is
        # limited to a few settling bands, and the smallest error fills a fair part of it.
        band = metrics.SETTLING_BAND * abs(SHIFTED.reference[j])
        lo, hi = ax.get_ylim()
        assert hi == pytest.approx(-lo) and hi <= report.ERROR_VIEW_BANDS * band + 1e-12
        assert 0.008 / hi > 0.1
        # every controller's max |e| is written, and the run off the panel is named
        title = ax.get_title()
        for run in runs:
            assert run.controller_kind in title
        # the run with the 0.3 rad bump (the second controller) is off the panel
        off_panel = EXPERIMENTS.controller_names[1]
        assert "beyond" in title and off_panel in title.split("beyond")[1]
    # The onset is a labelled line in every time panel, at the case's onset.
    for name, ax in g.panels.items():
        onset_lines = _lines(ax, "onset")
        if name.startswith("error_"):
            assert not onset_lines
        else:
            assert [_x0(line) for line in onset_lines] == [onset]
            assert ax.get_xlim() == pytest.approx((0.0, 4.2))
    labels = [t.get_text() for t in g.panels["response_pitch"].texts if isinstance(t, Text)]
    assert any(f"t = {onset:g} s" in label for label in labels)
    assert any(f"from t = {onset:g} s" in t and "[0.5, -0.25] V" in t for t in _legend_texts(g))


def test_no_error_panel_without_a_disturbance(close_figures: list[report.GroupFigure]) -> None:
    case = EXPERIMENTS.case("nominal")
    g = _draw(close_figures, "nonlinear", case, _runs(case))
    rows = ("response", "voltage", "iae")
    assert sorted(g.panels) == sorted(f"{row}_{axis}" for row in rows for axis in ("pitch", "yaw"))
    assert not any(_lines(ax, "onset") for ax in g.panels.values())


def test_voltage_view_clips_the_start_up_spike(close_figures: list[report.GroupFigure]) -> None:
    runs = _runs(SHIFTED, t_stop=4.2, spike=100.0)
    g = _draw(close_figures, "nonlinear", SHIFTED, runs)
    for (axis, _, volt), steady in zip(report.AXES, (6.0, -2.0)):
        ax = g.panels[f"voltage_{axis}"]
        lo, hi = ax.get_ylim()
        # the steady state before and after the 1 V step is inside the view, the spike is not
        assert lo < steady - 1.0 and steady < hi < 0.5 * (steady + 60.0)
        assert hi - lo < 5.0
        # each clipped peak is marked on the edge and written with its value
        markers = _lines(ax, "off_scale")
        assert len(markers) == len(runs)
        assert all(_y0(m) == hi for m in markers)
        for run in runs:
            peak = float(np.max(run.trajectory[f"controller.{volt}"]))
            assert f"{run.controller_kind} {peak:.1f}" in ax.get_title()
        assert not _lines(ax, "limit")
        assert "deviation" not in ax.get_title() and ax.get_ylabel() == f"{volt} (V)"


def test_voltage_view_without_clipping_needs_no_markers(close_figures: list[report.GroupFigure]) -> None:
    case = EXPERIMENTS.case("nominal")
    g = _draw(close_figures, "nonlinear", case, _runs(case, spike=0.0))
    for axis, _, _ in report.AXES:
        ax = g.panels[f"voltage_{axis}"]
        assert not _lines(ax, "off_scale")
        assert "the view" not in ax.get_title()
        assert ax.get_ylim()[1] - ax.get_ylim()[0] >= report.MIN_VOLTAGE_SPAN


def _with_controller_defaults(defaults: report.FmuDefaults, **values: float) -> report.FmuDefaults:
    controller = dataclasses.replace(defaults.controller, values={**defaults.controller.values, **values})
    return dataclasses.replace(defaults, controller=controller)


def test_limit_lines_in_the_saturated_case(close_figures: list[report.GroupFigure]) -> None:
    case = EXPERIMENTS.case("hardware_step_saturated")
    defaults = report.read_defaults()
    shipped = (float(defaults.controller.values["V_p_max"]), float(defaults.controller.values["V_y_max"]))
    # Defaults that differ from the shipped ones: the lines must follow them.
    changed = _with_controller_defaults(defaults, V_p_max=shipped[0] - 3.0, V_y_max=shipped[1] - 2.0)
    for fmu_defaults, limits in ((defaults, shipped), (changed, (shipped[0] - 3.0, shipped[1] - 2.0))):
        runs = _runs(case, spike=0.0)
        g = _draw(close_figures, "nonlinear", case, runs, defaults=fmu_defaults)
        for (axis, _, _), limit in zip(report.AXES, limits):
            ax = g.panels[f"voltage_{axis}"]
            levels = sorted(_y0(line) for line in _lines(ax, "limit"))
            assert levels == [-limit, limit]
            lo, hi = ax.get_ylim()
            assert lo < -limit and hi > limit
            assert f"±{limit:g} V" in ax.get_title()
        assert any(f"±V_p_max = ±{limits[0]:g} V" in t for t in _legend_texts(g))
    # No limit lines where the limits are off.
    g = _draw(close_figures, "nonlinear", EXPERIMENTS.case("nominal"), _runs(EXPERIMENTS.case("nominal")))
    assert not any(_lines(ax, "limit") for ax in g.panels.values())


def test_voltage_setting_follows_the_start_values() -> None:
    defaults = report.read_defaults()
    saturated = EXPERIMENTS.case("hardware_step_saturated")
    runs = _runs(saturated)
    assert report.voltage_setting("nonlinear", saturated, runs, defaults).limits == (
        defaults.controller.values["V_p_max"],
        defaults.controller.values["V_y_max"],
    )
    # A case that sets a limit overrides the default.
    tighter = dataclasses.replace(saturated, controller_start={**saturated.controller_start, "V_y_max": 7.5})
    limits = report.voltage_setting("nonlinear", tighter, runs, defaults).limits
    assert limits == (defaults.controller.values["V_p_max"], 7.5)
    nominal = EXPERIMENTS.case("nominal")
    assert report.voltage_setting("nonlinear", nominal, runs, defaults) == report.VoltageSetting(None, False)
    assert report.voltage_setting("linear", nominal, runs, defaults) == report.VoltageSetting(None, True)


def test_linear_plant_voltages_are_labelled_as_deviations(close_figures: list[report.GroupFigure]) -> None:
    case = EXPERIMENTS.case("nominal")
    g = _draw(close_figures, "linear", case, _runs(case, plant="linear"))
    for axis, _, volt in report.AXES:
        ax = g.panels[f"voltage_{axis}"]
        assert "deviation from the gravity feed-forward" in ax.get_title()
        assert "u_ff" in ax.get_ylabel()


def test_uncertainty_figure_overlays_the_nominal_runs(close_figures: list[report.GroupFigure]) -> None:
    nominal_case = EXPERIMENTS.case("nominal")
    plus = EXPERIMENTS.case("uncertainty_plus20")
    nominal_runs = _runs(nominal_case)
    plus_runs = _runs(plus, bumps=(0.0, 0.0, 0.0))
    all_groups = report.groups(nominal_runs + plus_runs)
    counterpart = report.nominal_counterpart("nonlinear", plus, all_groups)
    assert len(counterpart) == len(nominal_runs) and all(a is b for a, b in zip(counterpart, nominal_runs))
    assert report.nominal_counterpart("nonlinear", nominal_case, all_groups) == []
    assert report.nominal_counterpart("linear", plus, all_groups) == []
    assert report.nominal_counterpart("nonlinear", plus, report.groups(plus_runs)) == []
    g = _draw(close_figures, "nonlinear", plus, plus_runs, nominal=nominal_runs)
    for (axis, angle, volt) in report.AXES:
        for panel in ("response", "voltage", "iae"):
            overlays = _lines(g.panels[f"{panel}_{axis}"], "nominal")
            assert len(overlays) == len(nominal_runs)
            for line in overlays:
                assert line.get_linestyle() == "--"
                alpha = line.get_alpha()
                assert alpha is not None and alpha < 1.0
        drawn = _lines(g.panels[f"response_{axis}"], "nominal")
        for line, run in zip(drawn, nominal_runs):
            np.testing.assert_array_equal(np.asarray(line.get_ydata(), dtype=float), run.trajectory[angle])
    assert any("nominal plant" in t and nominal_case.title in t for t in _legend_texts(g))
    # without nominal runs there is no overlay and no legend entry for it
    g = _draw(close_figures, "nonlinear", plus, plus_runs)
    assert not any(_lines(ax, "nominal") for ax in g.panels.values())
    assert not any("nominal plant" in t for t in _legend_texts(g))


def test_legend_names_the_controllers(close_figures: list[report.GroupFigure]) -> None:
    case = EXPERIMENTS.case("nominal")
    g = _draw(close_figures, "nonlinear", case, _runs(case))
    texts = _legend_texts(g)
    for controller in EXPERIMENTS.controllers:
        assert f"{controller.name}: {controller.title}" in texts
    assert len(g.figure.legends) == 1
    assert not any(ax.get_legend() for ax in g.panels.values())


def test_plot_group_writes_a_png(tmp_path: Path) -> None:
    path = tmp_path / "figure.png"
    report.plot_group("nonlinear", SHIFTED, _runs(SHIFTED), path)
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_defaults_of_the_fmus_are_those_of_their_model_descriptions(controller_fmu: Path) -> None:
    """The fallback (modelDescription/*.xml) gives what the packaged FMUs declare."""
    from_fmus = report.read_defaults(controller_fmu.parent)
    from_sources = report.read_defaults()
    assert dict(from_fmus.controller.values) == dict(from_sources.controller.values)
    assert dict(from_fmus.plant.values) == dict(from_sources.plant.values)
    assert from_fmus.plant.units["K_yy"] == from_sources.plant.units["K_yy"] == "N.m/V"
    assert isinstance(from_fmus.controller.values["saturation"], bool)
    assert from_fmus.controller.values["mode"] == "pi_sfb_pio"
