"""The wing as a fixed-step plant for SIL and the virtual wind tunnel.

Exact zero-order-hold discretisation at `dt_s` (≥ 3 kHz), the flap transport delay as a
whole number of samples (a FIFO of past commands), named outputs.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from sewt.errors import UserError
from sewt.host.wing.model import WingModel


@dataclass(frozen=True)
class WingOutputs:
    mx_wt_nm: float
    acc_m_s2: np.ndarray  # acc1..acc4
    m_wr_x_nm: float
    m_wr_y_nm: float

    def measured(self) -> np.ndarray:
        """[M_x,WT, acc1..4] in the order of the DAQ channels."""
        return np.concatenate([[self.mx_wt_nm], self.acc_m_s2])


class WingPlant:
    """`step(flap_cmd_rad[4], gust_m_s)` advances one `dt_s` and returns the outputs at the
    end of the step. The flaps see the command given `delay_samples` steps earlier."""

    def __init__(self, model: WingModel, dt_s: float = 1.0 / 3000.0) -> None:
        if not 0 < dt_s <= 1.0 / 3000.0 + 1e-12:
            raise UserError(f"wing plant step {dt_s} s: expected 0 < dt_s <= 1/3000 s (>= 3 kHz)")
        self.model = model
        self.dt_s = dt_s
        self.ad, self.bd, self.cd, self.dd = model.discretize(dt_s)
        self.delay_samples = round(model.delay_s / dt_s)
        self.reset()

    def reset(self) -> None:
        self.x = np.zeros(self.model.n_states)
        self._fifo: deque[np.ndarray] = deque(
            [np.zeros(4) for _ in range(self.delay_samples)], maxlen=self.delay_samples or None
        )
        self.t_s = 0.0

    def _delayed(self, flap_cmd_rad: np.ndarray) -> np.ndarray:
        if not self.delay_samples:
            return flap_cmd_rad
        out = self._fifo[0]
        self._fifo.append(flap_cmd_rad)
        return out

    def step(self, flap_cmd_rad: np.ndarray, gust_m_s: float) -> WingOutputs:
        u = np.empty(5)
        u[:4] = self._delayed(np.asarray(flap_cmd_rad, dtype=float).copy())
        u[4] = gust_m_s
        self.x = self.ad @ self.x + self.bd @ u
        self.t_s += self.dt_s
        y = self.cd @ self.x + self.dd @ u
        return WingOutputs(float(y[0]), y[1:5].copy(), float(y[5]), float(y[6]))
