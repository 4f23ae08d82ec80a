"""The geometry room: collision shapes, robot link shapes derived from a mechanism, the FCL world, the broad phase."""

from .poses import segment_transform, segment_transforms
from .robot_shapes import LinkShape, RobotGeometry, derive_geometry, obstacle_shape
from .shapes import (
    MESH_EXTENSIONS,
    CollisionShape,
    ShapeKind,
    box,
    capsule,
    cylinder,
    load_mesh,
    mesh_shape,
    sphere,
)
from .world import Clearance, CollisionWorld

__all__ = [
    "MESH_EXTENSIONS", "Clearance", "CollisionShape", "CollisionWorld", "LinkShape", "RobotGeometry",
    "ShapeKind", "box", "capsule", "cylinder", "derive_geometry", "load_mesh", "mesh_shape",
    "obstacle_shape", "segment_transform", "segment_transforms", "sphere",
]
