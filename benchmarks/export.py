"""Cost of the exporters per library robot: writing MJCF and URDF, and checking the MJCF in MuJoCo.

Prints medians of repeats (milliseconds): writing each format, MuJoCo's compile, one
``set_configuration`` + residuals + poses check, and 0.5 s of holding simulation.
Run: ``python benchmarks/export.py [--repeats N]``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

# this folder holds a kinematics.py script: keep it from shadowing the package
sys.path[:] = [p for p in sys.path if Path(p or ".").resolve() != Path(__file__).resolve().parent]

from kinematics import Robot, library_names  # noqa: E402
from planner.export import robot_mjcf, robot_urdf  # noqa: E402


def _median_ms(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def robot_row(name: str, repeats: int) -> list[float]:
    """The medians [ms] of one robot: MJCF write, URDF write, MuJoCo load, one state's check, 0.5 s of holding."""
    from planner.export import LoadedModel  # imports MuJoCo

    robot = Robot.load(name)
    x = robot.analysis.x  # the analysis is not what is measured
    exported = robot_mjcf(robot)
    loaded = LoadedModel(exported)

    def check() -> None:
        loaded.set_configuration({robot.name: x})
        loaded.equality_residuals()
        for link in robot.mechanism.link_names:
            loaded.body_pose(robot.name, link)

    def hold() -> None:
        loaded.set_configuration({robot.name: x})
        loaded.hold(0.5)

    return [_median_ms(lambda: robot_mjcf(robot), repeats), _median_ms(lambda: robot_urdf(robot), repeats),
            _median_ms(lambda: LoadedModel(exported), repeats), _median_ms(check, repeats),
            _median_ms(hold, repeats)]


def main(repeats: int = 5) -> None:
    """Print the table."""
    print(f"{'robot':20s} {'MJCF write':>11s} {'URDF write':>11s} {'MuJoCo load':>12s} {'check 1 state':>14s} "
          f"{'hold 0.5 s':>11s}  [ms, median of {repeats}]")
    for name in library_names():
        row = robot_row(name, repeats)
        print(f"{name:20s} {row[0]:11.1f} {row[1]:11.1f} {row[2]:12.1f} {row[3]:14.3f} {row[4]:11.1f}")


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    main(parser.parse_args().repeats)
