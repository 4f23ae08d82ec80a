"""Why a search rejected what it rejected: states and motions counted by reason, blocking pairs counted by name.

The fast checkers add to these counters on their rejection paths only (a dictionary
increment per rejected state), so a failed plan can say what stood in its way.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np

STATE_REASONS = ("closure", "working_mode", "limits", "singular_N", "singular_A", "singular_B", "collision",
                 "clearance")
"""Why one robot's state is refused, in the order the checks run (singular: by matrix)."""

MOTION_REASONS = ("state", "singularity_crossed", "branch_jump", "collision", "clearance", "not_certified",
                  "time", "speed")
"""Why a motion between two valid states is refused."""

WORDS = {
    "closure": "closure equations not solved (out of reach)",
    "working_mode": "outside the working mode",
    "limits": "joint limit (stroke, range or cone)",
    "singular_N": "near-singular N (passive/constraint)",
    "singular_A": "near-singular A (type II, parallel)",
    "singular_B": "near-singular B (type I, serial)",
    "collision": "collision",
    "clearance": "closer than the clearance",
    "state": "a state along it is invalid",
    "singularity_crossed": "det A or det B changes sign (a singularity crossed)",
    "branch_jump": "the joint solution jumps to another branch",
    "not_certified": "cannot be certified free between checked states",
    "time": "time does not increase",
    "speed": "too fast",
}
"""Each reason in words, for people."""


@dataclass
class Rejections:
    """Counts of what a search refused.

    States are counted once, under the first reason found (the order of
    :data:`STATE_REASONS`), per robot; collisions and clearance violations also by the
    pair of shapes that touched. Motions are counted under :data:`MOTION_REASONS`.
    """

    states: Counter = field(default_factory=Counter)
    """(robot, reason) -> rejected states."""
    named_pairs: Counter = field(default_factory=Counter)
    """(shape a, shape b) -> states rejected because these two touched (or came too close)."""
    index_pairs: Counter = field(default_factory=Counter)
    """The same, counted on the hot path by the two shapes' indices in :attr:`names`."""
    names: list[str] = field(default_factory=list)
    """Shape names by index, for :attr:`index_pairs`."""
    motions: Counter = field(default_factory=Counter)
    """Reason -> rejected motions."""
    motion_pairs: Counter = field(default_factory=Counter)
    """(shape a, shape b) -> motions rejected because these two touched between checked states."""
    examples: dict[tuple[str, str], np.ndarray] = field(default_factory=dict)
    """(robot, reason) -> the first rejected state (that robot's operational coordinates)."""

    def state(self, robot: str, reason: str, x_op: np.ndarray | None = None) -> None:
        """Count one state of ``robot`` rejected for ``reason`` (keeping the first as the example)."""
        key = (robot, reason)
        states = self.states
        states[key] += 1
        if states[key] == 1 and x_op is not None:
            self.examples[key] = np.array(x_op, dtype=float)

    def pair(self, a: str, b: str, *, motion: bool = False) -> None:
        """Count one rejection caused by shapes ``a`` and ``b`` (sorted, so a pair has one key)."""
        (self.motion_pairs if motion else self.named_pairs)[(a, b) if a <= b else (b, a)] += 1

    @property
    def pairs(self) -> Counter:
        """(shape a, shape b), sorted -> states rejected because these two touched or came too close."""
        out = Counter(self.named_pairs)
        names = self.names
        for (i, j), n in self.index_pairs.items():
            a, b = names[i], names[j]
            out[(a, b) if a <= b else (b, a)] += n
        return out

    def motion(self, reason: str) -> None:
        """Count one motion rejected for ``reason``."""
        self.motions[reason] += 1

    def clear(self) -> None:
        """Forget every count (a new search starts)."""
        for c in (self.states, self.named_pairs, self.index_pairs, self.motions, self.motion_pairs):
            c.clear()
        self.examples.clear()

    def merge(self, other: Rejections) -> None:
        """Add ``other``'s counts to these."""
        self.states.update(other.states)
        self.named_pairs.update(other.pairs)
        self.motions.update(other.motions)
        self.motion_pairs.update(other.motion_pairs)
        for k, v in other.examples.items():
            self.examples.setdefault(k, v)

    def as_dict(self, *, top: int = 5) -> dict:
        """Rejected states by robot and reason, rejected motions by reason, the ``top`` blocking pairs."""
        by_robot: dict[str, dict[str, int]] = {}
        for (robot, reason), n in sorted(self.states.items(), key=lambda kv: -kv[1]):
            if n:
                by_robot.setdefault(robot, {})[reason] = n
        return {
            "states": by_robot,
            "motions": dict(self.motions.most_common()),
            "blocking_pairs": [{"pair": list(p), "states": n} for p, n in self.pairs.most_common(top)],
            "blocking_pairs_in_motions": [{"pair": list(p), "motions": n}
                                          for p, n in self.motion_pairs.most_common(top)],
        }
