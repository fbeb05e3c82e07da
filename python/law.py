"""pamctl.Law and pamctl.Param: a control law of your own in pamctl's loop (docs/own-law.md).

This file is compiled into the module (python/CMakeLists.txt); its names are pamctl's.

    class PdGravity(pamctl.Law):
        '''PD with gravity compensation.'''
        name = "pd-gravity"
        parameters = [pamctl.Param("kp", "N m/rad", default=[400, 200], range=(0, None)),
                      pamctl.Param("kd", "N m s/rad", default=[60, 30], range=(0, None))]
        def update(self, t, dt, m, r):
            return -(self.kp * (m.q - r.q) + self.kd * (m.dq - r.dq))

    pamctl.run("paper-steps", law=PdGravity)
"""

import copy as _copy

import numpy as _np


class Param:
    """One declared parameter of a law.

    key      the YAML key in the scenario's controller section (controller.<key>), and the
             attribute the law reads (self.<key>)
    unit     SI unit as text ("N m/rad"; "" for dimensionless)
    default  a number, a list (one value per joint: a numpy array on the law; one value is
             repeated for every joint), a bool, or one of `choices`
    range    (lo, hi), closed; None is unbounded. Checked for numbers and per-joint values
    help     one line for `controllers` and config.yaml readers
    choices  the allowed words of a text parameter
    """

    def __init__(self, key, unit="", default=0.0, range=(None, None), help="", choices=None):
        self.key, self.unit, self.default, self.help = key, unit, default, help
        self.range = (None, None) if range is None else tuple(range)
        self.choices = None if choices is None else list(choices)
        if len(self.range) != 2:
            raise ValueError(f"Param {key!r}: range is (lo, hi) with None for unbounded (got {range!r})")

    def __repr__(self):
        return f"Param({self.key!r}, {self.unit!r}, default={self.default!r}, range={self.range!r})"


class Law:
    """A control law for pamctl's loop: subclass it, declare `parameters` (and `signals`, the
    names of extra log columns ctrl.<name>), and write update(t, dt, m, r) -> u.

    m.q, m.dq (and m.p, chamber pressures on the PAM rig) are the measurement after the
    scenario's sensing chain; r.q, r.dq, r.ddq the reference. They are read-only arrays, valid
    during the call (copy them to keep them). u is one number per joint: torque [N m] (on the
    rig the valve drive turns it into volts) or, with controller.drive: volts, valve volts. With
    `signals`, return (u, values) with one value per signal.

    Law(**params) sets each declared parameter's attribute from the keyword or its default.
    """

    name = None
    parameters = ()
    signals = ()

    def __init__(self, **params):
        declared = {p.key: p for p in type(self).parameters}
        unknown = sorted(set(params) - set(declared))
        if unknown:
            raise TypeError(f"{type(self).__name__}: unknown parameter(s) {', '.join(unknown)} "
                            f"(declared: {', '.join(declared) or 'none'})")
        for key, p in declared.items():
            value = params.get(key, p.default)
            if isinstance(value, (list, tuple)):
                value = _np.array(value, dtype=float)
            setattr(self, key, _copy.deepcopy(value))

    def reset(self, m, r):
        """Called once before the first update of a run (m, r: the run's first sample)."""

    def update(self, t, dt, m, r):
        raise NotImplementedError(f"{type(self).__name__}.update(t, dt, m, r) -> u")

