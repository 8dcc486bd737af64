"""The chained step written plainly in numpy: the baseline a Python user would write.

Same equations as codegen/blocks/*.py (checked against CasADi to 1e-9 by the benchmark
before it is timed); scalars as Python floats, the controller as numpy matrix products.
"""

from __future__ import annotations

import math

import numpy as np


class NumpyChain:
    def __init__(self, defs) -> None:  # defs: sewt.codegen.chain.Definitions
        p = {q.name: q.value for q in defs.model.params}
        self.p, self.ts = p, defs.config.timing.ts_s
        d = defs.design
        self.a, self.b, self.c, self.d = d.a, d.b, d.c, d.d
        self.gla_mask = np.array([n in d.gla_inputs for n in
                                  ("acc1_m_s2", "acc2_m_s2", "acc3_m_s2", "acc4_m_s2")])
        self.reset()

    def reset(self) -> None:
        self.phi = self.rate = self.phi_int = self.phi_ref = self.rate_ref = 0.0
        self.z = self.e_rate_prev = 0.0
        self.k = np.zeros(self.a.shape[0])
        self.flaps = np.zeros(4)

    def step(self, u: np.ndarray) -> np.ndarray:
        p, ts = self.p, self.ts
        stick_in, ctrl, gla = u[0], u[1], u[2]
        scale = np.array([p["balance_mx_scale"], p["acc1_scale"], p["acc2_scale"],
                          p["acc3_scale"], p["acc4_scale"]])
        offset = np.array([p["balance_mx_offset"], p["acc1_offset"], p["acc2_offset"],
                           p["acc3_offset"], p["acc4_offset"]])
        phys = u[3:8] * scale + offset
        mx_wt, acc = phys[0], phys[1:]
        # roll simulation outputs (state), simulation interface, Eq. 5
        phi, rate = self.phi, self.rate
        mx_ac = p["n_wings"] * p["moment_scale_wt_to_ac"] * mx_wt
        mx = mx_ac + p["roll_damping_nms_rad"] * rate + p["m_other_nm"]
        jxx, jzz, jzx = p["jxx_kgm2"], p["jzz_kgm2"], p["jzx_kgm2"]
        pdot = (jzz * mx) / (jxx * jzz - jzx * jzx)
        # pilot command model
        rmax, rcah, bank = p["stick_rate_limit_rad_s"], p["rcah_limit_rad"], p["bank_limit_rad"]
        stick = min(max(stick_in, -rmax), rmax)
        w = min(max((abs(phi) - rcah) / p["blend_band_rad"], 0.0), 1.0)
        side = 1.0 if phi >= 0 else -1.0
        target = min(max(side * rcah + (bank - rcah) * stick / rmax, -bank), bank)
        lag = p["omega0_rad_s"] / (2 * p["zeta"])
        phi_cmd, phi_dot_cmd = self.phi_int, (1 - w) * stick
        self.phi_int = min(max(self.phi_int + ts * ((1 - w) * stick + w * lag *
                                                    (target - self.phi_int)), -bank), bank)
        # reference model
        w0, zeta = p["omega0_rad_s"], p["zeta"]
        acc_ref = w0 * w0 * (phi_cmd - self.phi_ref) + 2 * zeta * w0 * (phi_dot_cmd - self.rate_ref)
        phi_ref, rate_ref = self.phi_ref, self.rate_ref
        self.rate_ref = rate_ref + ts * acc_ref
        self.phi_ref = phi_ref + ts * self.rate_ref
        # error controller
        e_angle, e_rate = phi_ref - phi, rate_ref - rate
        lim = p["integrator_limit_rad_s2"]
        inc = ts * (p["k_int_1_s3"] * e_angle + p["k_angle_1_s2"] * e_rate) + p["k_rate_1_s"] * (
            e_rate - self.e_rate_prev)
        self.z = min(max(self.z + inc, -lim), lim)
        self.e_rate_prev = e_rate
        pdot_cmd = acc_ref + self.z
        # control interface, Eq. 8
        mx_cmd = 0.5 * p["jxx_wt_kgm2"] * p["k_wt_ac"] * pdot_cmd
        # inner loop
        enabled = ctrl > 0.5
        g = 1.0 if gla > 0.5 else 0.0
        uc = np.concatenate([[mx_cmd, mx_wt], np.where(self.gla_mask, g * acc, acc)])
        raw = self.c @ self.k + self.d @ uc
        self.k = self.a @ self.k + self.b @ uc if enabled else np.zeros_like(self.k)
        step = p["flap_rate_limit_rad_s"] * ts
        flim = p["flap_limit_rad"]
        target_f = raw if enabled else np.zeros(4)
        self.flaps = np.clip(self.flaps + np.clip(target_f - self.flaps, -step, step), -flim, flim)
        # roll simulation update
        self.rate = rate + ts * pdot
        self.phi = phi + ts * self.rate
        return self.flaps.copy()


def check_against(chain: NumpyChain, model_fn, u: np.ndarray, x0, p) -> float:
    """Largest difference of the flap outputs from CasADi's evaluation over a profile."""
    x, worst = np.asarray(x0, dtype=float), 0.0
    for row in u:
        x_next, y = model_fn(x, row, p)
        x = np.asarray(x_next).ravel()
        worst = max(worst, float(np.max(np.abs(chain.step(row) - np.asarray(y).ravel()[:4]))))
    return worst if math.isfinite(worst) else math.inf
