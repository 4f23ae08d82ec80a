"""Python API to describe a mechanism; it yields the same Mechanism as a robot file."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

from ..exceptions import RobotDefinitionError
from .topology import (
    MOBILE_COMPONENTS,
    Constraint,
    ConstraintKind,
    Joint,
    JointKind,
    JointLimits,
    Link,
    LinkGeometry,
    Mechanism,
    MobileLink,
    Placement,
    SerialLink,
)

LENGTH_UNITS = ("m", "cm", "mm", "um", "in", "ft", "unit")
"""Accepted length units; "unit" is a dimensionless unit such as the paper's."""


def _vector3(value: object, key: str, what: str) -> tuple[float, float, float]:
    """Check a 3-vector of finite numbers."""
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != 3:
        n = len(value) if isinstance(value, Sequence) and not isinstance(value, str) else None
        got = f"{n} values" if n is not None else repr(value)
        raise RobotDefinitionError(
            f"{what} must be 3 numbers [x, y, z], got {got}: {value!r}", key=key
        )
    return tuple(_finite(v, f"{key}[{i}]", what) for i, v in enumerate(value))  # type: ignore[return-value]


def _finite(value: object, key: str, what: str) -> float:
    """Check a finite real number."""
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise RobotDefinitionError(f"{what} must be a number, got {value!r}", key=key)
    if not math.isfinite(value):
        raise RobotDefinitionError(f"{what} must be finite, got {value!r}", key=key)
    return float(value)


def _placement(offset, rotation, key: str) -> Placement:
    """A placement of the parts given (not None), checked; the others held by the topology."""
    return Placement(
        (0.0, 0.0, 0.0) if offset is None else _vector3(offset, f"{key}.offset", "offset"),
        (0.0, 0.0, 0.0) if rotation is None else _vector3(rotation, f"{key}.rotation", "rotation"),
        given=tuple(k for k, v in (("translation", offset), ("rotation", rotation)) if v is not None),
    )


class MechanismBuilder:
    """Describe a mechanism link by link, then :meth:`build` it.

    Example (the first leg of the paper's 3-SPS)::

        b = MechanismBuilder("demo", length_unit="unit")
        b.serial("leg1_s", father="base", joint="S")
        b.serial("leg1_p", father="leg1_s", joint="P", active=True, stroke=(20, 80))
        b.mobile("platform", operational=("x", "y", "z"))
        b.point("leg1_p", "platform")
        mechanism = b.build()

    Every method checks its arguments at once; :meth:`build` checks the whole
    (fathers, cycles, constraint links) and raises :class:`RobotDefinitionError`
    with the key path (``links[2].father``) of the offending entry.
    """

    def __init__(
        self,
        name: str,
        *,
        base: str = "base",
        length_unit: str = "m",
        description: str = "",
        characteristic_length: float | None = None,
        parameters: Mapping[str, float] | None = None,
        source: str | None = None,
    ) -> None:
        if length_unit not in LENGTH_UNITS:
            raise RobotDefinitionError(
                f"unknown length unit {length_unit!r}; accepted: {', '.join(LENGTH_UNITS)}",
                key="length_unit",
            )
        if characteristic_length is not None:
            _finite(characteristic_length, "characteristic_length", "characteristic_length")
            if characteristic_length <= 0:
                raise RobotDefinitionError(
                    f"characteristic_length must be > 0, got {characteristic_length}",
                    key="characteristic_length",
                )
        self._name = name
        self._base = base
        self._unit = length_unit
        self._description = description
        self._char_length = characteristic_length
        self._parameters = dict(parameters or {})
        self._source = source
        self._links: list[Link] = []
        self._constraints: list[Constraint] = []
        self._reference: dict[str, float] = {}
        self.reference_is_approximate = False
        """The reference is a rough guess (the robot file's ``reference_is_approximate``)."""
        self.angle_unit = "deg"
        """Unit of the angles of the robot file (for reports)."""

    # -- links -------------------------------------------------------------------------
    def serial(
        self,
        name: str,
        *,
        father: str,
        joint: str | JointKind,
        offset: Sequence[float] | None = None,
        rotation: Sequence[float] | None = None,
        active: bool | Iterable[str] = False,
        lower: Sequence[float | None] | None = None,
        upper: Sequence[float | None] | None = None,
        cone: float | None = None,
        radius: float | None = None,
        mesh: str | None = None,
    ) -> MechanismBuilder:
        """Add a serial link attached to ``father`` through ``joint``.

        Args:
            name: unique link name.
            father: the base, or a link declared before or after this one.
            joint: "R", "P", "U" or "S".
            offset: joint frame origin in the father's frame [length unit]; None (not given):
                held at the father's origin by the topology.
            rotation: Euler X-Y-Z angles of the joint frame in the father's frame [rad]; None
                (not given): held at the father's orientation by the topology. A given part is
                geometry: it can change without regenerating compiled code.
            active: True to actuate every component, or the actuated components.
            lower, upper: bounds per component (None: unbounded) [length unit, rad].
            cone: U/S joints, maximal tilt of the outgoing z axis [rad].
            radius: body radius for collision and display [length unit].
            mesh: mesh file replacing the derived body.
        """
        key = f"links[{len(self._links)}]"
        kind = self._joint_kind(joint, f"{key}.joint")
        act = self._active_components(active, kind, f"{key}.active")
        limits = self._joint_limits(lower, upper, cone, kind, key)
        if radius is not None and (_finite(radius, f"{key}.radius", "radius") <= 0):
            raise RobotDefinitionError(f"radius must be > 0, got {radius}", key=f"{key}.radius")
        link = SerialLink(
            name=self._new_name(name, f"{key}.name"),
            father=father,
            joint=Joint(kind=kind, active=act, limits=limits),
            placement=_placement(offset, rotation, key),
            geometry=LinkGeometry(radius=radius, mesh=mesh),
        )
        self._links.append(link)
        return self

    def mobile(
        self,
        name: str,
        *,
        operational: Iterable[str] = (),
        variables: Iterable[str] = MOBILE_COMPONENTS,
        radius: float | None = None,
        mesh: str | None = None,
    ) -> MechanismBuilder:
        """Add a mobile link placed by absolute variables relative to the base.

        Args:
            name: unique link name.
            operational: outputs among ``variables`` (rx, ry, rz, x, y, z).
            variables: which absolute variables exist (others stay 0; a planar
                platform may use ("x", "y", "rz")).
            radius: plate radius for collision and display [length unit].
            mesh: mesh file replacing the derived plate.
        """
        key = f"links[{len(self._links)}]"
        var = tuple(variables)
        for v in var:
            if v not in MOBILE_COMPONENTS:
                raise RobotDefinitionError(
                    f"unknown mobile-link variable {v!r}; accepted: {', '.join(MOBILE_COMPONENTS)}",
                    key=f"{key}.variables",
                )
        if len(set(var)) != len(var):
            raise RobotDefinitionError(f"duplicate variables in {list(var)}", key=f"{key}.variables")
        var = tuple(c for c in MOBILE_COMPONENTS if c in var)  # canonical order
        op = tuple(operational)
        for v in op:
            if v not in var:
                raise RobotDefinitionError(
                    f"operational variable {v!r} is not a variable of mobile link {name!r}; "
                    f"accepted: {', '.join(var)}",
                    key=f"{key}.operational",
                )
        if radius is not None and (_finite(radius, f"{key}.radius", "radius") <= 0):
            raise RobotDefinitionError(f"radius must be > 0, got {radius}", key=f"{key}.radius")
        self._links.append(
            MobileLink(
                name=self._new_name(name, f"{key}.name"),
                variables=var,
                operational=tuple(c for c in var if c in op),
                geometry=LinkGeometry(radius=radius, mesh=mesh),
            )
        )
        return self

    # -- constraints -------------------------------------------------------------------
    def point(
        self,
        first: str,
        second: str,
        a: Sequence[float] | None = None,
        b: Sequence[float] | None = None,
        *,
        name: str = "",
    ) -> MechanismBuilder:
        """Point ``a`` of ``first`` coincides with point ``b`` of ``second`` (eq. 1).

        A point left out (None) is the link's origin, held by the topology.
        """
        return self._constraint(ConstraintKind.POINT, first, second, a, b, Placement(), name)

    def parallel(
        self,
        first: str,
        second: str,
        a: Sequence[float] | None = None,
        b: Sequence[float] | None = None,
        *,
        name: str = "",
    ) -> MechanismBuilder:
        """Vector ``a`` of ``first`` equals vector ``b`` of ``second`` in the base frame (eq. 4).

        A vector left out (None) is the link's z axis, held by the topology.
        """
        key = f"constraints[{len(self._constraints)}]"
        for vec, k in ((a, "a"), (b, "b")):
            if vec is not None and math.hypot(*_vector3(vec, f"{key}.{k}", "vector")) < 1e-12:
                raise RobotDefinitionError(f"vector must be non-zero, got {list(vec)}", key=f"{key}.{k}")
        return self._constraint(ConstraintKind.PARALLEL, first, second, a, b, Placement(), name)

    def coincide(
        self,
        first: str,
        second: str,
        offset: Sequence[float] | None = None,
        rotation: Sequence[float] | None = None,
        *,
        name: str = "",
    ) -> MechanismBuilder:
        """``second`` is welded to ``first`` at the constant placement ``T_c`` (eq. 6-7).

        A part left out (None) is held by the topology: no offset, no rotation.
        """
        placement = _placement(offset, rotation, f"constraints[{len(self._constraints)}]")
        return self._constraint(ConstraintKind.LINK, first, second, None, None, placement, name)

    def reference(self, values: Mapping[str, float], *, approximate: bool = False) -> MechanismBuilder:
        """Set approximate values of variables ("link.component" labels) [unit, rad].

        ``approximate``: the values are a rough guess, so assembly may move them beyond the
        refusal limit (the robot file's ``reference_is_approximate``).
        """
        self.reference_is_approximate = self.reference_is_approximate or approximate
        for label, value in values.items():
            self._reference[label] = _finite(value, f"reference.{label}", "reference value")
        return self

    # -- build -------------------------------------------------------------------------
    def build(self) -> Mechanism:
        """Check the whole description and return the :class:`Mechanism`."""
        names = {self._base} | {link.name for link in self._links}
        self._check_fathers(names)
        self._check_no_cycle()
        self._check_constraints(names)
        mech = Mechanism(
            name=self._name,
            links=tuple(self._links),
            constraints=tuple(self._constraints),
            base=self._base,
            length_unit=self._unit,
            reference=tuple(self._reference.items()),
            characteristic_length=self._char_length,
            parameters=tuple(self._parameters.items()),
            description=self._description,
            source=self._source,
            reference_is_approximate=self.reference_is_approximate,
            angle_unit=self.angle_unit,
        )
        self._check_reference(set(mech.variable_labels()))
        if not any(
            isinstance(link, SerialLink) and link.joint.active for link in self._links
        ):
            raise RobotDefinitionError(
                "no joint is actuated: mark at least one joint `active = true`", key="links"
            )
        return mech

    # -- checks of the whole -----------------------------------------------------------
    def _check_fathers(self, names: set[str]) -> None:
        """Every serial link's father exists."""
        for i, link in enumerate(self._links):
            if isinstance(link, SerialLink) and link.father not in names:
                raise RobotDefinitionError(
                    f"father {link.father!r} of link {link.name!r} does not exist; "
                    f"available: {', '.join(sorted(names - {link.name}))}",
                    key=f"links[{i}].father",
                )

    def _check_no_cycle(self) -> None:
        """Following fathers from any serial link ends at the base or a mobile link."""
        serial = {link.name: link for link in self._links if isinstance(link, SerialLink)}
        for i, link in enumerate(self._links):
            if isinstance(link, SerialLink):
                seen = [link.name]
                father = link.father
                while father in serial:
                    if father in seen:
                        cycle = " -> ".join([*seen[seen.index(father):], father])
                        raise RobotDefinitionError(
                            f"serial links form a cycle ({cycle}); every chain must end at the "
                            f"base {self._base!r} or a mobile link; close loops with constraints",
                            key=f"links[{i}].father",
                        )
                    seen.append(father)
                    father = serial[father].father

    def _check_constraints(self, names: set[str]) -> None:
        """Every constraint joins two different, existing links."""
        for i, c in enumerate(self._constraints):
            for _k, ref in (("first", c.first), ("second", c.second)):
                if ref not in names:
                    raise RobotDefinitionError(
                        f"constraint {c.label} names link {ref!r}, which does not exist; "
                        f"available: {', '.join(sorted(names))}",
                        key=f"constraints[{i}].between",
                    )
            if c.first == c.second:
                raise RobotDefinitionError(
                    f"constraint joins link {c.first!r} to itself", key=f"constraints[{i}].between"
                )

    def _check_reference(self, labels: set[str]) -> None:
        """Every reference value names a variable of X."""
        for label in self._reference:
            if label not in labels:
                raise RobotDefinitionError(
                    f"reference names {label!r}, which is not a variable; "
                    f"variables are link.component, e.g. {', '.join(sorted(labels)[:6])}, ...",
                    key=f"reference.{label}",
                )

    # -- helpers -----------------------------------------------------------------------
    def _constraint(self, kind, first, second, a, b, placement, name) -> MechanismBuilder:
        key = f"constraints[{len(self._constraints)}]"
        what = "point" if kind is ConstraintKind.POINT else "vector"
        default = (0.0, 0.0, 1.0) if kind is ConstraintKind.PARALLEL else (0.0, 0.0, 0.0)
        self._constraints.append(
            Constraint(
                kind=kind,
                first=first,
                second=second,
                a=default if a is None else _vector3(a, f"{key}.a", what),
                b=default if b is None else _vector3(b, f"{key}.b", what),
                placement=placement,
                name=name,
                given=tuple(k for k, v in (("a", a), ("b", b)) if v is not None),
            )
        )
        return self

    def _new_name(self, name: str, key: str) -> str:
        if not isinstance(name, str) or not name.isidentifier():
            raise RobotDefinitionError(
                f"link name must be an identifier (letters, digits, _), got {name!r}", key=key
            )
        if name == self._base or any(link.name == name for link in self._links):
            raise RobotDefinitionError(f"duplicate link name {name!r}", key=key)
        return name

    @staticmethod
    def _joint_kind(joint: str | JointKind, key: str) -> JointKind:
        if isinstance(joint, JointKind):
            return joint
        try:
            return JointKind(str(joint).upper())
        except ValueError:
            raise RobotDefinitionError(
                f"unknown joint type {joint!r}; accepted: R (revolute), P (prismatic), "
                f"U (universal), S (spherical)",
                key=key,
            ) from None

    @staticmethod
    def _active_components(active: bool | Iterable[str], kind: JointKind, key: str) -> tuple[str, ...]:
        """The actuated components: all (True), none (False) or the listed ones, checked."""
        comps = kind.components
        if active is True:
            return comps
        if active is False or active is None:
            return ()
        act = tuple(active)
        for c in act:
            if c not in comps:
                raise RobotDefinitionError(
                    f"active component {c!r} is not a variable of a {kind.value} joint; "
                    f"accepted: {', '.join(comps)} or true",
                    key=key,
                )
        return act

    @classmethod
    def _joint_limits(cls, lower, upper, cone: float | None, kind: JointKind, key: str) -> JointLimits:
        """Bounds (one per component, lower <= upper) and the cone angle (U and S joints, in (0, pi])."""
        comps = kind.components
        lo = cls._bounds(lower, len(comps), f"{key}.lower", kind)
        hi = cls._bounds(upper, len(comps), f"{key}.upper", kind)
        for i, (a, b) in enumerate(zip(lo, hi, strict=True)):
            if a is not None and b is not None and a > b:
                raise RobotDefinitionError(
                    f"lower bound {a} of {comps[i]} exceeds upper bound {b}", key=f"{key}.limits"
                )
        if cone is not None:
            _finite(cone, f"{key}.cone", "cone angle")
            if kind not in (JointKind.U, JointKind.S) or not 0 < cone <= math.pi:
                raise RobotDefinitionError(
                    f"a cone angle applies to U and S joints and lies in (0, 180] deg; "
                    f"got {math.degrees(cone):g} deg on a {kind.value} joint",
                    key=f"{key}.cone",
                )
        return JointLimits(lo, hi, cone)

    @staticmethod
    def _bounds(values, n: int, key: str, kind: JointKind) -> tuple[float | None, ...]:
        if values is None:
            return (None,) * n
        if isinstance(values, str) or not isinstance(values, Sequence) or len(values) != n:
            raise RobotDefinitionError(
                f"a {kind.value} joint has {n} variable(s) ({', '.join(kind.components)}): "
                f"give {n} bound(s), got {values!r}",
                key=key,
            )
        return tuple(None if v is None else _finite(v, f"{key}[{i}]", "bound") for i, v in enumerate(values))
