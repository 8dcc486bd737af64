"""The wing as a named continuous state space (Eq. 7) and its loaders.

    ẋ = A x + B [u_cmd; w_G],   [y; p] = C x + D [u_cmd; w_G]

with the flap transport delay kept as a number (`delay_s`): exact in the discrete plant,
a Padé approximation for synthesis. A user's own model loads from `.mat` or `.npz` with
the same names; it is validated (shapes, names, stability) before use.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.io
from scipy.signal import cont2discrete

from sewt.errors import UserError
from sewt.host.wing.params import DEFAULT_FILE, WingParams, load_params
from sewt.host.wing.strip_model import build_matrices

INPUTS = ["flap1_cmd_rad", "flap2_cmd_rad", "flap3_cmd_rad", "flap4_cmd_rad", "gust_m_s"]
MEASURED = ["mx_wt_nm", "acc1_m_s2", "acc2_m_s2", "acc3_m_s2", "acc4_m_s2"]
PERFORMANCE = ["m_wr_x_nm", "m_wr_y_nm"]
OUTPUTS = MEASURED + PERFORMANCE
# bump when strip_model.py changes what a parameter file means
STRIP_MODEL_VERSION = "sewt-strip-wing/1"


@dataclass
class WingModel:
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    delay_s: float
    source: str
    states: list[str] = field(default_factory=list)
    params: WingParams | None = None
    inputs: list[str] = field(default_factory=lambda: list(INPUTS))
    outputs: list[str] = field(default_factory=lambda: list(OUTPUTS))
    variant: str = ""  # set by perturbed(): part of the digest

    @property
    def n_states(self) -> int:
        return int(self.a.shape[0])

    @property
    def gust_amplitude_m_s(self) -> float:
        return self.params.gust.harmonic_amplitude_m_s if self.params else 0.5

    def digest(self) -> str:
        """The 'plant hash' of a design file. For a wing built from a parameter file: sha256
        of the model version and the parameters (machine-independent: the matrices may
        differ in the last bit between BLAS builds); for a user's state space: sha256 of the
        matrices and the delay as loaded."""
        h = hashlib.sha256()
        if self.params is not None:
            h.update(f"{STRIP_MODEL_VERSION}\n{self.params.model_dump_json()}\n".encode())
            h.update(f"{self.variant}\n{self.delay_s!r}".encode())
            return h.hexdigest()
        for m in (self.a, self.b, self.c, self.d):
            h.update(np.ascontiguousarray(m, dtype="<f8").tobytes())
        h.update(np.float64(self.delay_s).tobytes())
        return h.hexdigest()

    def freqresp(self, omega_rad_s: np.ndarray, delay: bool = True) -> np.ndarray:
        """G(jω), shape (n_omega, n_out, n_in), including the flap delay on the flap inputs."""
        eye = np.eye(self.n_states)
        out = np.empty((len(omega_rad_s), self.c.shape[0], self.b.shape[1]), dtype=complex)
        for k, w in enumerate(omega_rad_s):
            g = self.c @ np.linalg.solve(1j * w * eye - self.a, self.b) + self.d
            if delay:
                g[:, :4] *= np.exp(-1j * w * self.delay_s)
            out[k] = g
        return out

    def dc_gain(self) -> np.ndarray:
        return self.d - self.c @ np.linalg.solve(self.a, self.b)

    def with_pade(self, order: int = 1) -> tuple[np.ndarray, ...]:
        """Continuous (A, B, C, D) with a Padé delay of `order` in front of each flap input."""
        if self.delay_s <= 0 or order == 0:
            return self.a, self.b, self.c, self.d
        pa, pb, pc, pd = _pade_ss(self.delay_s, order)
        k = pa.shape[0]
        n = self.n_states
        a = np.zeros((n + 4 * k, n + 4 * k))
        b = np.zeros((n + 4 * k, 5))
        a[:n, :n] = self.a
        b[:n, 4] = self.b[:, 4]
        for i in range(4):
            s = slice(n + i * k, n + (i + 1) * k)
            a[s, s] = pa
            b[s, i] = pb[:, 0]
            a[:n, s] = np.outer(self.b[:, i], pc[0])
            b[:n, i] += self.b[:, i] * pd[0, 0]
        c = np.hstack([self.c, np.zeros((self.c.shape[0], 4 * k))])
        for i in range(4):
            c[:, n + i * k : n + (i + 1) * k] += np.outer(self.d[:, i], pc[0])
        d = self.d.copy()
        d[:, :4] *= pd[0, 0]
        return a, b, c, d

    def perturbed(self, flap_gain: float = 1.0, delay_s: float | None = None) -> WingModel:
        """The same wing with every flap input scaled by `flap_gain` (servo gain / flap
        effectiveness error) and another transport delay: for robustness checks."""
        b = self.b.copy()
        b[:, :4] *= flap_gain
        return WingModel(self.a, b, self.c, self.d,
                         self.delay_s if delay_s is None else delay_s,
                         f"{self.source} (flap gain {flap_gain:g}, delay "
                         f"{(self.delay_s if delay_s is None else delay_s) * 1e3:g} ms)",
                         list(self.states), self.params,
                         variant=f"{self.variant}flap_gain={flap_gain!r};")

    def discretize(self, dt_s: float) -> tuple[np.ndarray, ...]:
        """Exact zero-order-hold discretisation (delay not included)."""
        ad, bd, cd, dd, _ = cont2discrete((self.a, self.b, self.c, self.d), dt_s, "zoh")
        return ad, bd, cd, dd


def _pade_ss(tau: float, order: int) -> tuple[np.ndarray, ...]:
    if order == 1:  # (1 − sτ/2) / (1 + sτ/2)
        return (np.array([[-2.0 / tau]]), np.array([[1.0]]), np.array([[4.0 / tau]]),
                np.array([[-1.0]]))
    if order == 2:  # (1 − sτ/2 + s²τ²/12) / (1 + sτ/2 + s²τ²/12)
        a1, a0 = 6.0 / tau, 12.0 / tau**2
        a = np.array([[0.0, 1.0], [-a0, -a1]])
        return a, np.array([[0.0], [1.0]]), np.array([[0.0, -2 * a1]]), np.array([[1.0]])
    raise ValueError("Padé order must be 1 or 2")


def from_params(w: WingParams, source: str) -> WingModel:
    a, b, c, d, states = build_matrices(w)
    model = WingModel(a, b, c, d, w.flaps.delay_s, source, states, w)
    _check_stable(model, source)
    return model


def load_wing(path: str | Path | None = None) -> WingModel:
    """The shipped default wing, a parameter file (.toml) or a user's model (.mat / .npz)."""
    if path is None:
        return from_params(load_params(DEFAULT_FILE), str(DEFAULT_FILE))
    p = Path(path)
    suffix = p.suffix.lower()
    if suffix == ".toml":
        return from_params(load_params(p), str(p))
    if suffix in (".mat", ".npz"):
        return load_user_model(p)
    raise UserError(f"{p}: wing model must be a .toml parameter file, a .mat or an .npz file")


def load_user_model(path: str | Path) -> WingModel:
    """A user's wing: arrays A, B, C, D, input_names, output_names and optionally delay_s.

    The names must be exactly INPUTS and OUTPUTS (any order; they are re-ordered here).
    """
    p = Path(path)
    if not p.is_file():
        raise UserError(f"{p}: wing model file not found")
    try:
        if p.suffix.lower() == ".mat":
            raw = {k: v for k, v in scipy.io.loadmat(str(p)).items() if not k.startswith("__")}
        else:
            with np.load(p, allow_pickle=False) as z:
                raw = {k: z[k] for k in z.files}
    except Exception as exc:  # scipy / numpy raise many types for a corrupt file
        raise UserError(f"{p}: cannot read the model file: {exc}") from None

    def need(key: str) -> np.ndarray:
        if key not in raw:
            raise UserError(f"{p}: missing array '{key}' (expected A, B, C, D, input_names, "
                            "output_names, optional delay_s)")
        return np.asarray(raw[key])

    mats = {}
    for key in "ABCD":
        try:
            m = np.atleast_2d(need(key).astype(float))
        except ValueError:
            raise UserError(f"{p}: '{key}' must be a numeric matrix") from None
        if m.ndim != 2 or not np.all(np.isfinite(m)):
            raise UserError(f"{p}: '{key}' must be a finite 2-D matrix")
        mats[key] = m
    ins, outs = _names(p, need("input_names")), _names(p, need("output_names"))
    n = mats["A"].shape[0]
    shapes = {"A": (n, n), "B": (n, len(ins)), "C": (len(outs), n), "D": (len(outs), len(ins))}
    for key, shape in shapes.items():
        if mats[key].shape != shape:
            raise UserError(f"{p}: '{key}' has shape {mats[key].shape}, expected {shape} "
                            f"({n} states, {len(ins)} inputs, {len(outs)} outputs)")
    if sorted(ins) != sorted(INPUTS):
        raise UserError(f"{p}: input_names must be {INPUTS} (any order), got {ins}")
    if sorted(outs) != sorted(OUTPUTS):
        raise UserError(f"{p}: output_names must be {OUTPUTS} (any order), got {outs}")
    ii = [ins.index(k) for k in INPUTS]
    oi = [outs.index(k) for k in OUTPUTS]
    delay = float(np.asarray(raw.get("delay_s", 0.0)).reshape(-1)[0])
    if not 0.0 <= delay <= 0.02:
        raise UserError(f"{p}: delay_s must be within [0, 0.02] s, got {delay}")
    model = WingModel(
        mats["A"], mats["B"][:, ii], mats["C"][oi, :], mats["D"][np.ix_(oi, ii)], delay, str(p),
        [f"x{i}" for i in range(n)],
    )
    _check_stable(model, str(p))
    return model


def _names(p: Path, arr: np.ndarray) -> list[str]:
    flat = [str(s).strip() for s in np.asarray(arr).reshape(-1)]
    if any(not s for s in flat):
        raise UserError(f"{p}: signal names must be non-empty strings")
    return flat


def _check_stable(model: WingModel, source: str) -> None:
    eig = np.linalg.eigvals(model.a)
    worst = float(np.max(eig.real))
    if worst >= 0:
        raise UserError(f"{source}: the wing model is not stable (eigenvalue with real part "
                        f"{worst:.3g} >= 0); expected an asymptotically stable open-loop wing")
