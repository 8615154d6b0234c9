"""Sensor axes -> probe frame: the axis order and signs of the PX6D as mounted. Pure.

The authors did not verify the sensor's axis order or signs, so they are a parameter here, a
string of three signed axis names, one per probe axis, saying which sensor axis it is::

    'x,y,z'     probe x = sensor x, probe y = sensor y, probe z = sensor z (identity)
    '-y,x,z'    probe x = -sensor y, probe y = sensor x, probe z = sensor z (90 deg about z)
    'x,-y,-z'   180 deg about x (a sensor whose +z points out of the tissue)

The same map applies to the force and the torque. Both frames are right-handed, so the map must
be a rotation (determinant +1): a reflection such as 'x,y,-z' would turn torques into the wrong
handedness and is refused; a sensor whose documented axes are left-handed needs a fix in the
codec, not here. Convention to check on the cart: with the probe in the air and tared, pressing
it onto the table must read **+z** on ``ft/wrench`` (docs/architecture.md section 2).
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from dataclasses import dataclass

AXES = 'xyz'


@dataclass(frozen=True)
class AxisMap:
    """probe[i] = signs[i] * sensor[index[i]], for force and torque alike."""

    index: tuple[int, int, int]
    signs: tuple[int, int, int]

    def __post_init__(self) -> None:
        if sorted(self.index) != [0, 1, 2]:
            raise ValueError(f'axes: every sensor axis exactly once, got {self}')
        if any(s not in (-1, 1) for s in self.signs):
            raise ValueError('axes: signs are +1 or -1')
        if self.determinant() != 1:
            raise ValueError(f"axes '{self}': a reflection (determinant -1); the map between two "
                             'right-handed frames is a rotation')

    @classmethod
    def parse(cls, text: str) -> AxisMap:
        """``'x,y,z'``, ``'-y,x,z'``, ... (spaces and a leading '+' allowed)."""
        parts = [p.strip().lower() for p in str(text).split(',')]
        if len(parts) != 3:
            raise ValueError(f"axes '{text}': three comma-separated axes, e.g. 'x,y,z' or "
                             "'-y,x,z'")
        index, signs = [], []
        for p in parts:
            sign = -1 if p.startswith('-') else 1
            name = p.lstrip('+-')
            if name not in AXES or len(name) != 1 or len(p) - len(name) > 1:
                raise ValueError(f"axes '{text}': '{p}' is not one of x, y, z with an "
                                 'optional sign')
            index.append(AXES.index(name))
            signs.append(sign)
        if sorted(index) != [0, 1, 2]:
            raise ValueError(f"axes '{text}': every sensor axis exactly once")
        return cls(tuple(index), tuple(signs))

    @classmethod
    def identity(cls) -> AxisMap:
        return cls((0, 1, 2), (1, 1, 1))

    @classmethod
    def all_rotations(cls) -> list[AxisMap]:
        """The 24 axis-aligned rotations."""
        out = []
        for index in itertools.permutations(range(3)):
            for signs in itertools.product((1, -1), repeat=3):
                m = cls.__new__(cls)
                object.__setattr__(m, 'index', tuple(index))
                object.__setattr__(m, 'signs', tuple(signs))
                if m.determinant() == 1:
                    out.append(cls(tuple(index), tuple(signs)))
        return out

    def __str__(self) -> str:
        return ','.join(('-' if s < 0 else '') + AXES[i] for i, s in zip(self.index, self.signs,
                                                                          strict=True))

    def matrix(self) -> list[list[int]]:
        """R with probe = R @ sensor (rows: probe axes)."""
        rows = [[0, 0, 0] for _ in range(3)]
        for r, (i, s) in enumerate(zip(self.index, self.signs, strict=True)):
            rows[r][i] = s
        return rows

    def determinant(self) -> int:
        (a, b, c), (d, e, f), (g, h, i) = self.matrix()
        return a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g)

    def vector(self, v: Sequence[float]) -> tuple[float, float, float]:
        """A sensor-frame 3-vector in the probe frame."""
        (i0, i1, i2), (s0, s1, s2) = self.index, self.signs
        return (s0 * v[i0], s1 * v[i1], s2 * v[i2])

    def wrench(self, w: Sequence[float]) -> tuple[float, ...]:
        """(Fx, Fy, Fz, Mx, My, Mz) of the sensor in the probe frame."""
        return (*self.vector(w[:3]), *self.vector(w[3:6]))

    def inverse(self) -> AxisMap:
        """probe -> sensor (what the emulator uses to make a sensor reading from a probe load)."""
        index, signs = [0, 0, 0], [1, 1, 1]
        for r, (i, s) in enumerate(zip(self.index, self.signs, strict=True)):
            index[i], signs[i] = r, s
        return AxisMap(tuple(index), tuple(signs))

    def then(self, other: AxisMap) -> AxisMap:
        """``other`` applied after this map."""
        index = tuple(self.index[j] for j in other.index)
        signs = tuple(other.signs[r] * self.signs[j] for r, j in enumerate(other.index))
        return AxisMap(index, signs)
