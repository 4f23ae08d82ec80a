"""The margins plot: legends beside the curves, thresholds told apart, the clearance minimum named."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from planner.playback.plots import clearance_panel, plot_margins, sigma_panel  # noqa: E402


def _robot(thresholds: dict, name: str = "r") -> dict:
    steps = [{"t": t, "sigma": {"N": 0.5, "A": 0.2 + 0.1 * t, "B": 1.0}, "clearance": 0.05 - 0.01 * t,
              "closest": ["r/platform", "wall"] if t == 2 else ["r/base", "floor"]} for t in (0, 1, 2, 3)]
    steps[3]["clearance"] = 0.04
    return {"name": name, "thresholds": thresholds, "clearance": 0.01, "steps": steps}


def test_equal_thresholds_are_one_labelled_line_and_the_legend_is_outside():
    """Three equal thresholds: one dashed line labelled N = A = B; the legend is beside the axes, not over sigma(B)."""
    fig, ax = plt.subplots()
    sigma_panel(ax, _robot({"N": 0.05, "A": 0.05, "B": 0.05}))
    labels = ax.get_legend_handles_labels()[1]
    assert labels == ["sigma(N)", "sigma(A)", "sigma(B)", "threshold N = A = B = 0.05"]
    fig.canvas.draw()
    legend = ax.get_legend().get_window_extent()
    assert legend.x0 >= ax.get_window_extent().x1  # entirely right of the plotting area
    plt.close(fig)


def test_different_thresholds_are_one_line_each():
    """Different thresholds are three lines, each labelled with its matrix and value."""
    fig, ax = plt.subplots()
    sigma_panel(ax, _robot({"N": 0.05, "A": 0.02, "B": 0.01}))
    labels = ax.get_legend_handles_labels()[1]
    assert labels[3:] == ["threshold N = 0.05", "threshold A = 0.02", "threshold B = 0.01"]
    plt.close(fig)


def test_the_clearance_panel_names_the_closest_pair_and_the_required_clearance(tmp_path):
    """The minimum (3 cm at t = 2) is marked with its pair, the required 1 cm is a labelled line, the file written."""
    traj = {"scene": "s.toml", "length_unit": "m", "robots": [_robot({"N": 0.05, "A": 0.05, "B": 0.05})]}
    fig, ax = plt.subplots()
    clearance_panel(ax, traj)
    labels = ax.get_legend_handles_labels()[1]
    assert "required 0.01 m" in labels
    assert any(lab.startswith("min 0.03 m") and "r/platform -\nwall" in lab for lab in labels)
    plt.close(fig)
    assert plot_margins(traj, tmp_path / "m.png").stat().st_size > 10_000
