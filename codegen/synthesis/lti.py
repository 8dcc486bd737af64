"""Small state-space helpers on plain numpy matrices (no python-control objects in the loop)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class SS:
    """x' = A x + B u, y = C x + D u (continuous, or discrete when dt > 0)."""

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d: np.ndarray
    dt: float = 0.0

    @property
    def n(self) -> int:
        return int(self.a.shape[0])

    @property
    def shape(self) -> tuple[int, int]:
        return int(self.d.shape[0]), int(self.d.shape[1])

    def freqresp(self, omega: np.ndarray) -> np.ndarray:
        """(n_omega, n_out, n_in) complex."""
        eye = np.eye(self.n)
        out = np.empty((len(omega), *self.shape), dtype=complex)
        for k, w in enumerate(omega):
            s = np.exp(1j * w * self.dt) if self.dt else 1j * w
            out[k] = (self.c @ np.linalg.solve(s * eye - self.a, self.b) if self.n else 0) + self.d
        return out

    def poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.a) if self.n else np.zeros(0)

    def is_stable(self) -> bool:
        p = self.poles()
        if not p.size:
            return True
        return bool(np.max(np.abs(p)) < 1.0) if self.dt else bool(np.max(p.real) < 0.0)

    def hinf_norm(self, omega: np.ndarray) -> float:
        """Peak singular value over a grid (a lower bound of the H∞ norm; dense grid)."""
        return float(max(np.linalg.svd(g, compute_uv=False)[0] for g in self.freqresp(omega)))


def tf_ss(num: list[float], den: list[float]) -> SS:
    """SISO proper transfer function (coefficients highest power first) → controllable form."""
    num = np.atleast_1d(np.asarray(num, dtype=float))
    den = np.atleast_1d(np.asarray(den, dtype=float))
    n = len(den) - 1
    num = np.concatenate([np.zeros(len(den) - len(num)), num]) / den[0]
    den = den / den[0]
    if n == 0:
        return SS(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[num[0]]]))
    d = num[0]
    rem = num[1:] - d * den[1:]
    a = np.zeros((n, n))
    a[0, :] = -den[1:]
    a[1:, :-1] = np.eye(n - 1)
    b = np.zeros((n, 1))
    b[0, 0] = 1.0
    return SS(a, b, rem.reshape(1, n), np.array([[d]]))


def append(*systems: SS) -> SS:
    """Block-diagonal stacking (inputs and outputs appended)."""
    n = sum(s.n for s in systems)
    ni = sum(s.shape[1] for s in systems)
    no = sum(s.shape[0] for s in systems)
    a, b, c, d = np.zeros((n, n)), np.zeros((n, ni)), np.zeros((no, n)), np.zeros((no, ni))
    i = j = k = 0
    for s in systems:
        o, m = s.shape
        a[i:i + s.n, i:i + s.n] = s.a
        b[i:i + s.n, j:j + m] = s.b
        c[k:k + o, i:i + s.n] = s.c
        d[k:k + o, j:j + m] = s.d
        i, j, k = i + s.n, j + m, k + o
    return SS(a, b, c, d)


def series(first: SS, second: SS) -> SS:
    """second ∘ first."""
    n1, n2 = first.n, second.n
    a = np.block([[first.a, np.zeros((n1, n2))], [second.b @ first.c, second.a]])
    b = np.vstack([first.b, second.b @ first.d])
    c = np.hstack([second.d @ first.c, second.c])
    return SS(a, b, c, second.d @ first.d)


def lft_lower(p: SS, k: SS, nmeas: int, ncon: int) -> SS:
    """F_l(P, K) with u = K y; P's last `ncon` inputs are u, last `nmeas` outputs are y.
    Requires D22 = 0."""
    nw = p.shape[1] - ncon
    nz = p.shape[0] - nmeas
    b1, b2 = p.b[:, :nw], p.b[:, nw:]
    c1, c2 = p.c[:nz], p.c[nz:]
    d11, d12 = p.d[:nz, :nw], p.d[:nz, nw:]
    d21, d22 = p.d[nz:, :nw], p.d[nz:, nw:]
    if np.any(np.abs(d22) > 0):
        raise ValueError("lft_lower needs D22 = 0")
    a = np.block([[p.a + b2 @ k.d @ c2, b2 @ k.c], [k.b @ c2, k.a]])
    b = np.vstack([b1 + b2 @ k.d @ d21, k.b @ d21])
    c = np.hstack([c1 + d12 @ k.d @ c2, d12 @ k.c])
    d = d11 + d12 @ k.d @ d21
    return SS(a, b, c, d, p.dt)


def tustin(sys: SS, ts: float) -> SS:
    """Bilinear (Tustin) discretisation, no prewarping."""
    n = sys.n
    eye = np.eye(n)
    m = np.linalg.inv(eye - sys.a * ts / 2)
    ad = m @ (eye + sys.a * ts / 2)
    bd = m @ sys.b * ts
    cd = sys.c @ m
    dd = sys.d + sys.c @ m @ sys.b * ts / 2
    # scale to the symmetric form: B → B/√ts·…; keep the plain form (C, D as above) with B·1
    return SS(ad, bd, cd, dd, ts)
