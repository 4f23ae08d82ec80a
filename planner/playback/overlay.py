"""What a view shows besides the 3-D scene: its camera, robot name labels, a legend, the grid's scale, a clock.

A :class:`ViewSpec` travels to the page inside the scene itself (a ``set_property`` on the
node ``/parakin``), so the live viewer and the self-contained HTML page read it the same
way. :data:`OVERLAY_JS`, included in both pages, applies the camera once per spec (then
the user orbits freely), draws the labels at their nodes' projected positions every
frame (they follow the animation), the legend, and a time / step readout while an
animation plays. Everything is plain DOM over meshcat's canvas: no network, no texture.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .framing import Camera

FIELD_OF_VIEW = 45.0
"""Vertical field of view of the camera [deg] (meshcat's 75 deg distorts close objects)."""
GRID_CELL_OF_MESHCAT = 0.5
"""meshcat's own grid: 20 units wide, 40 cells, so 0.5 unit per cell before scaling."""


@dataclass(frozen=True)
class Label:
    """A name drawn beside a node of the scene."""

    text: str
    """The name."""
    node: str
    """Path of the node below the meshcat root, e.g. ``"robots/tripod_a/frames/platform"``."""
    color: str
    """CSS colour, e.g. ``"#2f6fbf"``."""
    detail: str = ""
    """A second line (e.g. why the robot is invalid)."""
    alarm: bool = False
    """Draw the detail as a warning."""


@dataclass(frozen=True)
class LegendEntry:
    """One line of the legend: a colour swatch (or none) and its meaning."""

    text: str
    color: str | None = None


@dataclass(frozen=True)
class ViewSpec:
    """The camera, labels, legend and clock of one view."""

    camera: Camera
    title: str
    length_unit: str
    grid_cell: float
    """Spacing of the grid lines [scene unit]."""
    labels: tuple[Label, ...] = ()
    legend: tuple[LegendEntry, ...] = ()
    notes: tuple[str, ...] = ()
    step_times: tuple[float, ...] | None = None
    """Times of the trajectory's steps [s] (for the step readout), or None for a still view."""
    floor: float = 0.0
    """Height of the grid [scene unit]."""

    def grid_transform(self) -> np.ndarray:
        """Pose and scale of meshcat's grid (and axes): cells of :attr:`grid_cell`, centred under the target."""
        s = self.grid_cell / GRID_CELL_OF_MESHCAT
        T = np.diag([s, s, s, 1.0])
        cx, cy = (round(float(v) / self.grid_cell) * self.grid_cell for v in self.camera.target[:2])
        T[:3, 3] = [cx, cy, self.floor]
        return T

    def as_dict(self) -> dict:
        """The spec as the page reads it (plain lists and numbers)."""
        cam = self.camera
        unit = "" if self.length_unit == "unit" else f" {self.length_unit}"
        return {
            "version": 1,
            "title": self.title,
            "fov": FIELD_OF_VIEW,
            "camera": {"target": [float(v) for v in cam.target], "direction": [float(v) for v in cam.direction],
                       "distance": None if cam.distance is None else float(cam.distance),
                       "fixed_target": cam.fixed_target,
                       "corners": [[float(v) for v in c] for c in cam.corners],
                       "azimuth_deg": math.degrees(cam.azimuth), "elevation_deg": math.degrees(cam.elevation)},
            "grid": f"grid: {self.grid_cell:g}{unit or ' unit'} squares",
            "labels": [{"text": lb.text, "node": lb.node, "color": lb.color, "detail": lb.detail,
                        "alarm": lb.alarm} for lb in self.labels],
            "legend": [{"text": e.text, "color": e.color} for e in self.legend],
            "notes": list(self.notes),
            "times": None if self.step_times is None else [float(t) for t in self.step_times],
        }


def css_color(rgba) -> str:
    """``#rrggbb`` of an RGB(A) colour in [0, 1]."""
    r, g, b = (int(round(255 * float(c))) for c in tuple(rgba)[:3])
    return f"#{r:02x}{g:02x}{b:02x}"


OVERLAY_JS = r"""
(function () {
  "use strict";
  var FIT = 0.9;  // the framed box fills this fraction of the window's half-height / half-width
  var state = {spec: null, applied: false, labels: [], legend: null, clock: null};
  window.parakinOverlay = state;

  function currentSpec() {
    var v = window.viewer;
    if (!v || !v.scene_tree || !v.scene_tree.children) { return null; }
    var node = v.scene_tree.children["parakin"];
    return node && node.object && node.object.parakin_view ? node.object.parakin_view : null;
  }
  function find(path) {
    var node = viewer.scene_tree.children["meshcat"];
    var parts = path.split("/");
    for (var i = 0; i < parts.length && node; i++) { node = node.children[parts[i]]; }
    return node ? node.object : null;
  }
  // meshcat's world (z up) as three.js sees it (y up): the scene is turned -90 deg about x
  function three(p) { return [p[0], p[2], -p[1]]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function unit(a) { var n = Math.sqrt(dot(a, a)); return n > 1e-12 ? [a[0] / n, a[1] / n, a[2] / n] : null; }

  // the camera's axes when it looks along -back: right, up
  function axes(back) {
    var right = unit(cross([0, 1, 0], back)) || [1, 0, 0];
    return [right, cross(back, right)];
  }
  // the smallest distance from t at which every corner of the framed box is in the window
  function fitDistance(corners, t, back, camera) {
    var ax = axes(back), right = ax[0], up = ax[1];
    var tanV = Math.tan(camera.fov * Math.PI / 360), tanH = tanV * (camera.aspect || 1);
    var dist = 0;
    corners.forEach(function (p) {
      var v = [p[0] - t[0], p[1] - t[1], p[2] - t[2]];
      var x = Math.abs(dot(v, right)), y = Math.abs(dot(v, up)), z = dot(v, back);
      dist = Math.max(dist, z + x / (FIT * tanH), z + y / (FIT * tanV), z + 1e-6);
    });
    return dist;
  }
  // the look-at point moved across the view until the corners' picture is centred (perspective)
  function centre(corners, t, back, dist, camera) {
    var ax = axes(back), right = ax[0], up = ax[1];
    var tanV = Math.tan(camera.fov * Math.PI / 360), tanH = tanV * (camera.aspect || 1);
    var lo = [Infinity, Infinity], hi = [-Infinity, -Infinity];
    corners.forEach(function (p) {
      var v = [p[0] - t[0], p[1] - t[1], p[2] - t[2]], depth = dist - dot(v, back);
      var sx = dot(v, right) / (depth * tanH), sy = dot(v, up) / (depth * tanV);
      lo = [Math.min(lo[0], sx), Math.min(lo[1], sy)];
      hi = [Math.max(hi[0], sx), Math.max(hi[1], sy)];
    });
    var cx = (lo[0] + hi[0]) / 2 * dist * tanH, cy = (lo[1] + hi[1]) / 2 * dist * tanV;
    return [t[0] + cx * right[0] + cy * up[0], t[1] + cx * right[1] + cy * up[1], t[2] + cx * right[2] + cy * up[2]];
  }
  function applyCamera(spec) {
    var cam = spec.camera, camera = viewer.camera, controls = viewer.controls;
    camera.fov = spec.fov || camera.fov;
    camera.updateProjectionMatrix();
    var t = three(cam.target), d = three(cam.direction), corners = cam.corners.map(three);
    var dist = cam.distance || fitDistance(corners, t, d, camera);
    if (!cam.distance && !cam.fixed_target) {
      for (var i = 0; i < 4; i++) {
        t = centre(corners, t, d, dist, camera);
        dist = fitDistance(corners, t, d, camera);
      }
    }
    camera.position.set(t[0] + dist * d[0], t[1] + dist * d[1], t[2] + dist * d[2]);
    camera.near = dist / 1000;
    camera.far = dist * 50;
    camera.updateProjectionMatrix();
    controls.target.set(t[0], t[1], t[2]);
    controls.update();
    viewer.set_dirty();
    state.distance = dist;
    state.target = t;
  }

  function box(css) {
    var el = document.createElement("div");
    el.style.cssText = "position:absolute;pointer-events:none;font:12px/1.35 sans-serif;color:#111;" + css;
    document.body.appendChild(el);
    return el;
  }
  function text(el, s, css) {
    var line = document.createElement("div");
    line.textContent = s;
    if (css) { line.style.cssText = css; }
    el.appendChild(line);
    return line;
  }
  function build(spec) {
    state.labels.forEach(function (l) { l.el.remove(); });
    if (state.legend) { state.legend.remove(); }
    if (state.clock) { state.clock.remove(); }
    state.labels = spec.labels.map(function (l) {
      var el = box("padding:1px 5px;background:rgba(255,255,255,0.85);border-left:4px solid " + l.color +
                   ";white-space:nowrap;transform:translate(8px,-50%);");
      el.className = "parakin-label";
      text(el, l.text, "font-weight:bold");
      if (l.detail) { text(el, l.detail, l.alarm ? "color:#b00000" : "color:#444"); }
      return {el: el, node: l.node};
    });
    var legend = box("left:8px;bottom:8px;max-width:46%;padding:6px 8px;background:rgba(255,255,255,0.88);" +
                     "border-radius:4px;");
    legend.className = "parakin-legend";
    text(legend, spec.title, "font-weight:bold;font-size:13px");
    spec.legend.forEach(function (e) {
      var line = text(legend, e.text);
      if (e.color) {
        var sw = document.createElement("span");
        sw.style.cssText = "display:inline-block;width:10px;height:10px;margin-right:6px;background:" + e.color;
        line.insertBefore(sw, line.firstChild);
      }
    });
    spec.notes.forEach(function (n) { text(legend, n, "color:#333"); });
    text(legend, spec.grid, "color:#333");
    state.legend = legend;
    state.clock = box("left:8px;top:8px;padding:3px 8px;background:rgba(255,255,255,0.88);border-radius:4px;" +
                      "font:13px monospace;display:none;");
    state.clock.className = "parakin-clock";
  }
  function place() {
    var canvas = viewer.renderer.domElement, rect = canvas.getBoundingClientRect();
    var camera = viewer.camera, p = camera.position.clone();
    viewer.scene.updateMatrixWorld(true);
    state.labels.forEach(function (l) {
      var obj = find(l.node);
      if (!obj) { l.el.style.display = "none"; return; }
      obj.getWorldPosition(p);
      p.project(camera);
      var visible = p.z < 1 && Math.abs(p.x) <= 1.05 && Math.abs(p.y) <= 1.05;
      l.el.style.display = visible ? "block" : "none";
      l.el.style.left = (rect.left + (p.x + 1) / 2 * rect.width) + "px";
      l.el.style.top = (rect.top + (1 - p.y) / 2 * rect.height) + "px";
    });
    declutter();
  }
  // labels that would overlap are pushed down, below the one they meet, top to bottom
  function declutter() {
    var shown = state.labels.filter(function (l) { return l.el.style.display !== "none"; });
    shown.sort(function (a, b) { return parseFloat(a.el.style.top) - parseFloat(b.el.style.top); });
    var placed = [];
    shown.forEach(function (l) {
      var r = l.el.getBoundingClientRect();
      placed.forEach(function (q) {
        if (r.left < q.right && q.left < r.right && r.top < q.bottom && q.top < r.bottom) {
          var dy = q.bottom - r.top + 2;
          l.el.style.top = (parseFloat(l.el.style.top) + dy) + "px";
          r = l.el.getBoundingClientRect();
        }
      });
      placed.push(r);
    });
  }
  function tick() {
    var a = viewer.animator, clock = state.clock, spec = state.spec;
    if (!clock) { return; }
    if (!a || !a.actions || !a.actions.length) { clock.style.display = "none"; return; }
    var t = a.actions[0].time, line = "t = " + t.toFixed(2) + " / " + a.duration.toFixed(2) + " s";
    var times = spec.times;
    if (times && times.length) {
      var k = 0;
      while (k + 1 < times.length && times[k + 1] - times[0] <= t + 1e-9) { k++; }
      line += "   step " + k + " / " + (times.length - 1);
    }
    clock.textContent = line;
    clock.style.display = "block";
  }
  function frame() {
    requestAnimationFrame(frame);
    var spec = currentSpec();
    if (!spec || !viewer.camera || !viewer.controls) { return; }
    if (spec !== state.spec) {
      state.spec = spec;
      build(spec);
      applyCamera(spec);
      state.applied = true;
    }
    place();
    tick();
  }
  requestAnimationFrame(frame);
})();
"""
"""The page script of the overlay (read the module docstring)."""
