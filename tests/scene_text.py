"""Scene-file text shared by the planning tests."""


def tripod_robot(name: str, start: str, goal: str, base: str = "") -> str:
    """A 3-SPS tripod of the paper (cm as scene metres x 0.01, strokes [25, 50]) with a task, as TOML.

    ``start`` and ``goal`` are the inline tables' contents, ``base`` an optional ``base = {...}`` line.
    """
    return f"""[[robots]]
name = "{name}"
model = "3sps-paper"
scale = 0.01
{base + chr(10) if base else ""}thresholds = {{ N = 0.05, A = 0.05, B = 0.05 }}
limits = {{ "leg1_p.z" = [25, 50], "leg2_p.z" = [25, 50], "leg3_p.z" = [25, 50] }}
[robots.bounds]
"platform.x" = [-5, 40]
"platform.y" = [5, 45]
"platform.z" = [15, 45]
[robots.task]
start = {{ {start} }}
goal = {{ {goal} }}
"""
