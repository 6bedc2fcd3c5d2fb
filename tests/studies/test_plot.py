"""``symbio plot`` and figure formats (issue 12): a results file drawn against time; every
figure PNG, PDF or SVG; legends beside the axes, never over the curves."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from symbio.model import load_model
from symbio.solve import solve_motion
from symbio.studies.figures import figure_axes, figure_format, save_figure
from symbio.studies.plot import PlotError, plot_results, read_results


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plot")
    res = solve_motion(load_model("upper_limb"), "synthetic")
    res.save(folder / "r.csv")
    return res, folder / "r.csv"


def test_read_results_gives_the_solution_back(results):
    res, path = results
    cols, meta = read_results(path)
    np.testing.assert_array_equal(cols["F_m4"], res.force[:, 3])
    np.testing.assert_array_equal(cols["time"], res.time)
    assert meta["muscles"]["m4"]["F_max"] == pytest.approx(load_model("upper_limb")
                                                          .muscle("m4").force_max)


@pytest.mark.parametrize("suffix,magic", [(".png", b"\x89PNG"), (".pdf", b"%PDF"),
                                          (".svg", b"<?xml")])
def test_plot_writes_each_format(results, tmp_path, suffix, magic):
    out = plot_results(results[1], tmp_path / f"f{suffix}")
    assert out == tmp_path / f"f{suffix}" and out.read_bytes().startswith(magic)


def test_plot_draws_forces_activations_and_reactions(results, tmp_path):
    """The SVG holds one line per muscle in the force and activation panels and one per
    joint reaction (their legend entries name them)."""
    out = plot_results(results[1], tmp_path / "f.svg")
    text = out.read_text(encoding="utf-8")
    for label in ("muscle force F [N]", "activation F / F_max", "joint reaction |R| [N]",
                  "|R_S|", "|R_E|", "SYNTHETIC"):
        assert label in text, label


def test_plot_errors(results, tmp_path):
    with pytest.raises(PlotError, match="figures are written as png, pdf, svg"):
        plot_results(results[1], tmp_path / "f.xlsx")
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\n")
    with pytest.raises(PlotError, match="expected a results CSV"):
        plot_results(bad, tmp_path / "f.png")
    done = subprocess.run([sys.executable, "-m", "symbio.cli", "plot", str(bad)],
                          capture_output=True, text=True)
    assert done.returncode == 2 and "Traceback" not in done.stderr


def test_the_command_writes_beside_the_results(results):
    done = subprocess.run([sys.executable, "-m", "symbio.cli", "plot", str(results[1])],
                          capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert Path(str(results[1])[:-4] + ".png").read_bytes().startswith(b"\x89PNG")


def test_figure_format_changes_the_suffix(tmp_path):
    fig, (ax,) = figure_axes(1)
    ax.plot([0, 1], [0, 1], label="a")
    with figure_format("pdf"):
        out = save_figure(fig, tmp_path / "x.png", "t")
    assert out.name == "x.pdf" and out.read_bytes().startswith(b"%PDF")
    with pytest.raises(ValueError, match="expected one of png, pdf, svg"):
        with figure_format("jpg"):
            pass


def test_legends_stand_beside_the_axes(tmp_path):
    """Every legend's box lies right of its axes' box: it cannot cover a curve."""
    fig, axes = figure_axes(2)
    t = np.linspace(0, 1, 50)
    for ax in axes:
        for k in range(8):
            ax.plot(t, np.sin(t * k), label=f"m{k}")
        ax.legend(ncol=4, fontsize=7)  # as the studies ask, inside by default
    save_figure(fig, tmp_path / "x.png", "t")
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    renderer = FigureCanvasAgg(fig).get_renderer()
    for ax in axes:
        box = ax.get_window_extent(renderer)
        legend = ax.get_legend().get_window_extent(renderer)
        assert legend.x0 >= box.x1, (legend, box)
        assert len(ax.get_legend().get_texts()) == 8
