"""Tests of `parakin map`: a PNG map of a singularity measure over a workspace slice."""

import matplotlib.image as mpimg
import numpy as np

from planner.commands.cli import main


def test_map_writes_a_png_with_the_singular_locus(tmp_path, capsys):
    """A map of sigma(A) of the 3-SPS at z = 1 is written as a PNG whose pixels vary (a real picture)."""
    out = tmp_path / "map.png"
    assert main(["map", "3sps-paper", "--slice", "z=1", "--grid", "x=0:40", "y=5:45",
                 "--measure", "A", "--n", "12", "--out", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    img = mpimg.imread(out)
    assert img.ndim == 3 and img.shape[0] > 100 and float(np.std(img[..., :3])) > 0.05


def test_map_rejects_an_unknown_coordinate(capsys):
    """An unknown coordinate name is a one-line error listing the accepted ones."""
    assert main(["map", "3sps-paper", "--slice", "w=1"]) == 2
    assert "'w' is not an operational coordinate; accepted: ['platform.x'" in capsys.readouterr().err
