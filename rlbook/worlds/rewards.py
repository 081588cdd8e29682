"""Reward functions for grid worlds: one number per kind of transition.

The thesis (section 3.2, Appendix A) lets the user set "the scalar reward for each type of state".
Here that becomes a small, immutable :class:`Rewards` object. The reward of a transition is decided
by **what the move did**, in this order:

1. the move was blocked (the target is a wall, the outer boundary, a gap between two walls that
   a diagonal move would squeeze through, or - with the topology dimension - a slope steeper than
   ``max_gradient``): the agent stays where it is and gets ``wall``;
2. otherwise it gets the reward of the **cell type it enters**:

   ========  =========================  ==============================================
   field     cell entered               what happens
   ========  =========================  ==============================================
   goal      ``G`` goal                 episode ends
   subgoal   ``g`` second goal type     episode ends (a sub-optimal goal)
   abyss     ``A`` abyss                episode ends (the thesis's cliff, chapter 5)
   cliff     ``C`` cliff                sent back to the start, episode goes on (S&B)
   obstacle  ``o`` penetrative obstacle  crossable, but it hurts
   step      ``.``, ``S``, slides       an ordinary step
   ========  =========================  ==============================================

3. with the topology dimension on, a move that was not blocked also earns
   ``gradient * arctan(z(s) - z(s'))``: downhill (z falls) is rewarded, uphill punished
   (see :mod:`rlbook.worlds.grid`).

Presets (``Rewards.preset(name)`` or the class methods):

``"binary"``
    The thesis's "binary"/"red" reward (sections 3.2-3.3, 4.2): 1 for entering the goal,
    0 for everything else (gradient term off too).
``"standard"``
    The thesis's "standard"/"green" reward (fig 3.7): goal 1, every step -1, wall bumps and
    obstacles -1 (punished *equally*, the configuration the thesis kept), abyss and cliff -100.
    The extracted text prints "Goal = 1, Step = -1, Obstacle = -1, Wall = -1" for green and the same
    goal text for the binary reward, which section 4.2 calls "a reward of 1"; we read all of these
    literally. With it almost every Q-value is negative, which is what makes Boltzmann exploration
    struggle in chapter 4. (A reading "Goal = 100" is possible too; it does not change which path is
    optimal.) The thesis pairs it with gamma = 0.99 and alpha = 0.2 ("standard settings").
``"walls-harder"``
    Fig 3.7's cyan/magenta configurations: like standard, but bumping into a wall and entering an
    obstacle cost -10 (the text lost the digit; -10 is our reading of "punished harder").
``"sutton"``
    Sutton & Barto's cliff walking (Example 6.6): -1 for every transition including the one into the
    goal, -100 for stepping into the cliff (which sends the agent back to the start).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from .._validate import check_real

FIELDS = ("goal", "subgoal", "step", "obstacle", "wall", "abyss", "cliff", "gradient")


@dataclass(frozen=True)
class Rewards:
    """The reward per kind of transition; every field a finite number (see the module docstring).

    ``goal``      entering a goal ``G`` (terminal)
    ``subgoal``   entering a second-type goal ``g`` (terminal)
    ``step``      entering a free cell, the start, or a slide cell
    ``obstacle``  entering a penetrative obstacle ``o``
    ``wall``      a blocked move (the agent stays put)
    ``abyss``     entering an abyss ``A`` (terminal)
    ``cliff``     entering a cliff ``C`` (back to the start)
    ``gradient``  the scale of the topology term ``gradient * arctan(z(s) - z(s'))``
    """

    goal: float = 1.0
    subgoal: float = 0.0
    step: float = -1.0
    obstacle: float = -1.0
    wall: float = -1.0
    abyss: float = -100.0
    cliff: float = -100.0
    gradient: float = 1.0

    def __post_init__(self):
        # Store plain floats so that the tables and the repr never carry numpy scalars.
        for f in FIELDS:
            object.__setattr__(self, f, check_real(f"rewards.{f}", getattr(self, f)))

    # -- presets -----------------------------------------------------------------------------
    @classmethod
    def binary(cls) -> Rewards:
        """1 for reaching the goal, 0 for everything else (thesis sections 3.2, 4.2)."""
        return cls(goal=1.0, subgoal=0.0, step=0.0, obstacle=0.0, wall=0.0, abyss=0.0, cliff=0.0, gradient=0.0)

    @classmethod
    def standard(cls) -> Rewards:
        """The thesis's standard (green) reward: goal 1, step/wall/obstacle -1, abyss/cliff -100."""
        return cls()

    @classmethod
    def walls_harder(cls) -> Rewards:
        """Fig 3.7's cyan/magenta: the standard reward with walls and obstacles at -10."""
        return cls(wall=-10.0, obstacle=-10.0)

    @classmethod
    def sutton(cls) -> Rewards:
        """Sutton & Barto's cliff walking: -1 for every transition, -100 into the cliff."""
        return cls(
            goal=-1.0, subgoal=-1.0, step=-1.0, obstacle=-1.0, wall=-1.0, abyss=-100.0, cliff=-100.0, gradient=0.0
        )

    @classmethod
    def preset(cls, name: str) -> Rewards:
        """The preset called ``name``; one of :data:`PRESETS`."""
        if name not in PRESETS:
            raise ValueError(
                f"rewards must be one of the presets {', '.join(map(repr, PRESETS))}, "
                f"a dict of fields or a Rewards object, got {name!r}"
            )
        return getattr(cls, PRESETS[name])()

    @classmethod
    def of(cls, value, default: Rewards | None = None) -> Rewards:
        """Turn what a user passes as ``rewards=`` into a Rewards object.

        ``None`` gives ``default`` (the standard reward if none is given); a string names a preset;
        a dict changes only the fields it names, starting from ``default``; a Rewards is kept.
        """
        base = cls.standard() if default is None else default
        if value is None:
            return base
        if isinstance(value, Rewards):
            return value
        if isinstance(value, str):
            return cls.preset(value)
        if isinstance(value, dict):
            unknown = [k for k in value if k not in FIELDS]
            if unknown:
                raise ValueError(f"rewards has unknown field(s) {unknown}; the fields are {', '.join(FIELDS)}")
            return dataclasses.replace(base, **value)
        raise TypeError(
            f"rewards must be None, a preset name ({', '.join(map(repr, PRESETS))}), a dict "
            f"or a Rewards object, got {value!r} of type {type(value).__name__}"
        )

    def replace(self, **changes) -> Rewards:
        """A copy with the named fields changed."""
        return Rewards.of(changes, default=self)

    def as_dict(self) -> dict:
        return {f: getattr(self, f) for f in FIELDS}

    def __repr__(self):
        inner = ", ".join(f"{f}={getattr(self, f):g}" for f in FIELDS)
        return f"Rewards({inner})"


# preset name -> class method that builds it
PRESETS = {"binary": "binary", "standard": "standard", "walls-harder": "walls_harder", "sutton": "sutton"}
