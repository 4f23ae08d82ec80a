"""From a trajectory and its scene to what people look at: meshcat animation and plots.

Every robot's link shapes are posed from the joint values stored in the trajectory
(``q``, base frame) through the kinematic model, so what is drawn is what was validated.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..geometry import ShapeKind, derive_geometry, obstacle_shape
from ..scene import Scene, rest_configuration
from .meshcat_html import record_scene, write_html
from .plots import plot_margins
from .visuals import Keyframes, VisualShape

_FRAME_AXIS = 0.05  # [fraction of the robot's characteristic length] length of the frame triads


def _visual(shape, path: str, color) -> VisualShape:
    k = shape.kind
    if k is ShapeKind.BOX:
        return VisualShape.box(path, shape.size, color)
    if k is ShapeKind.CYLINDER:
        return VisualShape.cylinder(path, shape.size[0], shape.size[1], color)
    if k is ShapeKind.CAPSULE:
        return VisualShape.capsule(path, shape.size[0], shape.size[1], color)
    if k is ShapeKind.SPHERE:
        return VisualShape.sphere(path, shape.size[0], color)
    return VisualShape.mesh(path, np.asarray(shape.mesh.vertices), np.asarray(shape.mesh.faces), color)


def scene_visuals(scene: Scene, traj: dict | None = None, *, paths: bool = True):
    """Shapes, static poses and keyframes of a scene, animated by trajectory ``traj`` if given.

    Returns:
        (shapes, static_poses, keyframes or None).
    """
    shapes: list[VisualShape] = []
    static: dict[str, np.ndarray] = {}
    for o in scene.obstacles:
        v = _visual(obstacle_shape(o), f"obstacles/{o.name}", o.color)
        shapes.append(v)
        static[v.path] = o.T_world_obstacle
    entries = {r["name"]: r for r in (traj or {}).get("robots", [])}
    times = None
    animated: dict[str, np.ndarray] = {}
    for sr in scene.robots:
        g = derive_geometry(sr)
        m = sr.robot.model
        L = sr.robot.mechanism.length_scale() * sr.scale
        names = [f"robots/{sr.name}/{ls.shape.name.split('/', 1)[1].replace('/', '_')}" for ls in g.shapes]
        for ls, path in zip(g.shapes, names, strict=True):
            shapes.append(_visual(ls.shape, path, sr.color))
        base_frame = f"robots/{sr.name}/frames/base"
        shapes.append(VisualShape.frame(base_frame, _FRAME_AXIS * L))
        static[base_frame] = sr.T_world_base
        mobile = [v for v in m.variables if v.kind.value == "operational"]
        platform = mobile[0].link if mobile else None
        plat_frame = f"robots/{sr.name}/frames/{platform}" if platform else None
        if plat_frame:
            shapes.append(VisualShape.frame(plat_frame, _FRAME_AXIS * L))
        if sr.name in entries:
            e = entries[sr.name]
            var_names = [v.name for v in m.variables]
            qs = np.array([[s["q"][n] for n in var_names] for s in e["steps"]])
            t = np.array([s["t"] for s in e["steps"]])
            times = t if times is None else times
            poses = np.array([g.poses(sr.T_world_base, m.transforms_numeric(q)) for q in qs])
            for j, path in enumerate(names):
                animated[path] = poses[:, j]
            if plat_frame:
                Tp = np.array([_scaled(m.transforms_numeric(q)[platform], sr.scale) for q in qs])
                animated[plat_frame] = sr.T_world_base @ Tp
                if paths:
                    pts = animated[plat_frame][:, :3, 3]
                    margin = np.array([min(s["sigma"][k] / max(e["thresholds"][k], 1e-12) for k in "NAB")
                                       for s in e["steps"]])
                    shapes.append(VisualShape.line(f"paths/{sr.name}", pts, sr.color, _margin_colors(margin)))
                    static[f"paths/{sr.name}"] = np.eye(4)
        else:
            lp = m.transforms_numeric(rest_configuration(sr))
            P = g.poses(sr.T_world_base, lp)
            for j, path in enumerate(names):
                static[path] = P[j]
            if plat_frame:
                static[plat_frame] = sr.T_world_base @ _scaled(lp[platform], sr.scale)
    keyframes = None
    if animated and times is not None and len(times) >= 2:
        keyframes = Keyframes(times, animated)
    elif animated:  # a single-state trajectory is drawn still
        static.update({k: v[0] for k, v in animated.items()})
    return shapes, static, keyframes


def _scaled(T: np.ndarray, s: float) -> np.ndarray:
    T = T.copy()
    T[:3, 3] *= s
    return T


def _margin_colors(margin: np.ndarray) -> np.ndarray:
    """Red where the path is at its singularity threshold, green from twice the threshold on."""
    u = np.clip(margin - 1.0, 0.0, 1.0)
    return np.column_stack([1.0 - u, u, np.zeros_like(u)])


def write_animation_html(traj: dict, scene: Scene, path: str | Path, fps: float = 30.0) -> Path:
    """Write the self-contained HTML animation of ``traj`` (atomically)."""
    shapes, static, keyframes = scene_visuals(scene, traj)
    html = record_scene(shapes, static, keyframes, fps=fps, title=f"parakin - {scene.name}")
    return write_html(path, html)


def write_outputs(
    traj: dict, scene: Scene, trajectory_path: Path, *, html: bool = True, plots: bool = True
) -> list[Path]:
    """HTML animation and plots beside the trajectory file; returns the paths written."""
    stem = trajectory_path.name.removesuffix(".json").removesuffix(".trajectory")
    out = []
    if html:
        out.append(write_animation_html(traj, scene, trajectory_path.with_name(f"{stem}.html")))
    if plots:
        out.append(plot_margins(traj, trajectory_path.with_name(f"{stem}_margins.png")))
    return out
