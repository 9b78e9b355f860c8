"""Figures: clipped peaks are stated, steady parts get an inset, legends stay off the data."""

import matplotlib
import numpy as np
import pytest

matplotlib.use("Agg")
import matplotlib.pyplot as plt

import fosmc
from fosmc import control, plots, robots, scenarios


@pytest.fixture(scope="module")
def runs():
    sc = scenarios.paper_case(2, 1.5)
    r = robots.Puma560()
    return {name: fosmc.simulate(r, control.get(name).paper(), sc)
            for name in ("AFoFxNTSM", "ATDENTSM", "FoFxNTSM", "FxNTSM")}  # fmt: skip


def _texts(fig):
    return [t.get_text() for ax in fig.axes for t in ax.texts]


def test_clipping_says_what_it_cut(runs):
    fig = plots.overlay(runs, "tau", "torque (N m)", clip_percentile=99, unit="N m")
    peak = max(float(np.max(np.abs(r.tau[:, 0]))) for r in runs.values())
    notes = [t for t in _texts(fig) if t.startswith("clipped")]
    assert len(notes) == 3 and f"{peak:.4g} N m" in notes[0]
    hi = fig.axes[0].get_ylim()[1]
    assert hi < peak
    plt.close(fig)
    fig = plots.overlay(runs, "q", "q (rad)", clip_percentile=99)  # nothing to cut
    assert not [t for t in _texts(fig) if t.startswith("clipped")]
    plt.close(fig)


def test_zoom_adds_a_column_of_the_steady_part_and_the_legend_is_off_the_axes(runs):
    fig = plots.overlay(runs, "error", "error (rad)", symlog=1e-4, zoom=(1.0, 1.5))
    grid = np.array(fig.axes).reshape(3, 2)
    for ax in grid[:, 1]:
        lo, hi = ax.get_xlim()
        assert 0.9 < lo and hi < 1.6 and ax.get_yscale() == "linear"
        assert len(ax.lines) == len(runs)
    assert all(ax.get_yscale() == "symlog" for ax in grid[:, 0])
    assert all(ax.get_legend() is None for ax in fig.axes) and len(fig.legends) == 1
    assert len(fig.legends[0].get_texts()) == len(runs)
    plt.close(fig)


def test_small_multiples_give_each_run_a_column(runs):
    fig = plots.small_multiples(runs, "tau", "torque (N m)", clip_percentile=99, unit="N m")
    grid = np.array(fig.axes).reshape(3, len(runs))
    assert [ax.get_title() for ax in grid[0]] == list(runs)
    assert all(len(ax.lines) == 1 for ax in fig.axes)
    plt.close(fig)
