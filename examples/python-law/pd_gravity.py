"""PD control with gravity compensation, as a pamctl law written in Python (docs/own-law.md).

    tau = G_hat(q) - Kp (q - q_d) - Kd (dq - dq_d)

G_hat is the gravity torque of the two-link arm with point masses at the link tips (the model
pamctl's two-link plant uses, src/model/rigid_arm.cpp), from the law's own estimates P1_hat =
m1 l^2, P2_hat = m2 l^2 and l; with the plant's gravity off (the paper's horizontal arm) set
gravity=False and the law is a PD. The law logs G_hat as ctrl.g1, ctrl.g2.

    python3 pd_gravity.py                      # paper-steps with gravity on: PD+G against PD
"""

import math

import numpy as np

import pamctl


class PdGravity(pamctl.Law):
    """PD with gravity compensation (a Python example law)"""

    name = "pd-gravity"
    parameters = [
        pamctl.Param("kp", "N m/rad", default=[400.0, 200.0], range=(0, None), help="position gain"),
        pamctl.Param("kd", "N m s/rad", default=[60.0, 30.0], range=(0, None), help="velocity gain"),
        pamctl.Param("gravity", "", default=True, help="add the estimated gravity torque G_hat(q)"),
        pamctl.Param("P1_hat", "kg m^2", default=1.0, range=(0, None), help="estimated m1 l^2"),
        pamctl.Param("P2_hat", "kg m^2", default=2.0, range=(0, None), help="estimated m2 l^2"),
        pamctl.Param("length", "m", default=1.0, range=(1e-3, None), help="estimated link length l"),
        pamctl.Param("g", "m/s^2", default=9.81, range=(0, None), help="gravitational acceleration"),
    ]
    signals = ["g1", "g2"]

    def gravity_torque(self, q):
        if not self.gravity:
            return np.zeros(2)
        m1gl = self.P1_hat * self.g / self.length
        m2gl = self.P2_hat * self.g / self.length
        c1, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
        return np.array([(m1gl + m2gl) * c1 + m2gl * c12, m2gl * c12])

    def update(self, t, dt, m, r):
        g = self.gravity_torque(m.q)
        u = g - self.kp * (m.q - r.q) - self.kd * (m.dq - r.dq)
        return u, g


# paper-steps (every key not given is the built-in default) with the arm in a vertical plane
VERTICAL = {"name": "paper-steps-vertical", "plant": {"gravity": True}}

if __name__ == "__main__":
    for label, law in (("PD + gravity", PdGravity()), ("PD alone", PdGravity(gravity=False))):
        r = pamctl.run(VERTICAL, law=law)
        rmse = ", ".join(f"{x:.4f}" for x in r.metrics["rmse"])
        print(f"{label:13s} on the vertical arm: RMSE [rad] {rmse}  aborted: {r.aborted}")
