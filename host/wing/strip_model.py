"""Strip-theory aeroelastic wing from the parameter file: modal structure + lagged aerodynamics.

Structure: assumed clamped-root modes q (bending: uniform-cantilever shapes, torsion: sine
shapes), modal mass from the strip masses, stiffness and damping from the given frequency
and damping ratio:  M q̈ + C q̇ + K q = Q.

Aerodynamics per strip j (chord c_j, width Δy, dynamic pressure q∞):
    α_qs = θ − ḣ/V + (¾ − x_ea) c θ̇ / V                (¾-chord downwash)
    L_qs = q∞ c Δy (c_Lα α_qs + c_Lδ δ)                  (quasi-steady circulatory lift)
    L    = W(s) L_qs + K(s) q∞ c Δy c_Lα w_G / V         (Wagner lag, Küssner gust lag)
    M_ea = (x_ea − x_ac) c L + q∞ c² Δy c_mδ δ − π ρ V b³ (½ − a) θ̇
W and K are Jones' two-lag rational approximations with the reduced time 2Vt/c̄. Because
they are the same for every strip, they are applied to the few load combinations that are
needed (generalised forces, root bending, root torsion): two lag states per combination.

Outputs by force summation at the root (what the balance carries):
    M_WR,x = Σ y_j (L_j − m_j ḧ_j),   M_WR,y = Σ (M_ea,j − I_j θ̈_j),   M_x,WT = −M_WR,x
and accelerometers z̈ = ḧ(y_s) − (x_s − x_ea) c θ̈(y_s). Flaps: δ̇ = (u − δ)/τ_a; the
transport delay is kept apart (exact in the discrete plant, Padé for synthesis).
"""

from __future__ import annotations

import math

import numpy as np

from sewt.host.wing.params import WingParams

BETA = [1.87510407, 4.69409113, 7.85475744]


def bending_shape(xi: np.ndarray, index: int) -> np.ndarray:
    """Uniform clamped-free beam mode `index` (1-based), tip value +1."""
    b = BETA[index - 1]
    sigma = (math.cosh(b) + math.cos(b)) / (math.sinh(b) + math.sin(b))
    f = lambda s: np.cosh(b * s) - np.cos(b * s) - sigma * (np.sinh(b * s) - np.sin(b * s))  # noqa: E731
    return f(xi) / f(np.array(1.0))


def torsion_shape(xi: np.ndarray, index: int) -> np.ndarray:
    return np.sin((2 * index - 1) * math.pi * xi / 2.0)


def build_matrices(w: WingParams) -> tuple[np.ndarray, ...]:
    """Continuous (A, B, C, D) with inputs [flap1..4 cmd, w_G] and outputs
    [M_x,WT, acc1..4, M_WR,x, M_WR,y]; plus the state names."""
    g, ae, st, fl, se = w.geometry, w.aero, w.structure, w.flaps, w.sensors
    v, rho = w.flow.velocity_m_s, w.flow.density_kg_m3
    qd = 0.5 * rho * v * v
    span, n = g.semispan_m, g.n_strips
    dy = span / n
    y = (np.arange(n) + 0.5) * dy
    xi = y / span
    chord = g.root_chord_m + (g.tip_chord_m - g.root_chord_m) * xi
    c_mean = float(np.mean(chord))
    mass = (st.mass_per_span_root_kg_m + (st.mass_per_span_tip_kg_m - st.mass_per_span_root_kg_m)
            * xi) * dy
    inertia = mass * (st.radius_of_gyration_c * chord) ** 2
    x_ea, x_ac = g.elastic_axis_x_c, g.aero_center_x_c

    def shapes(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        h = np.zeros((len(s), len(st.modes)))
        t = np.zeros_like(h)
        for i, m in enumerate(st.modes):
            if m.kind == "bending":
                h[:, i] = bending_shape(s, m.index)
            else:
                t[:, i] = torsion_shape(s, m.index)
        return h, t

    hs, ts = shapes(xi)  # (n, nm)
    nm = len(st.modes)
    mm = hs.T @ (mass[:, None] * hs) + ts.T @ (inertia[:, None] * ts)
    omega = np.array([2 * math.pi * m.frequency_hz for m in st.modes])
    zeta = np.array([m.damping_ratio for m in st.modes])
    # assumed modes are orthogonal here (CG on the elastic axis): mm is diagonal
    mdiag = np.diag(mm)
    kk = np.diag(omega**2 * mdiag)
    cc = np.diag(2 * zeta * omega * mdiag)

    # flap coverage per strip (fraction of each strip's width covered by flap f)
    cover = np.zeros((n, 4))
    for f in range(4):
        lo, hi = fl.y_start_m[f], fl.y_end_m[f]
        cover[:, f] = np.clip((np.minimum(y + dy / 2, hi) - np.maximum(y - dy / 2, lo)) / dy, 0, 1)

    # load-combination matrix P: rows = [Q_1..Q_nm, M_root_bending, M_root_torsion],
    # applied to strip lifts (lift acting at the aerodynamic centre)
    arm = (x_ea - x_ac) * chord  # lift ahead of the elastic axis → nose-up moment
    p_lift = np.vstack([hs.T + ts.T * arm[None, :], y[None, :], arm[None, :]])  # (nm+2, n)
    n_loads = nm + 2

    # quasi-steady circulatory strip lift as a function of (q, q̇, δ)
    k_strip = qd * chord * dy  # N per unit coefficient
    lqs_q = (k_strip * ae.cl_alpha_per_rad)[:, None] * ts  # from θ
    lqs_qd = (k_strip * ae.cl_alpha_per_rad)[:, None] * (
        -hs / v + ((0.75 - x_ea) * chord / v)[:, None] * ts
    )
    lqs_d = (k_strip * fl.cl_delta_per_rad)[:, None] * cover
    gqs_q, gqs_qd, gqs_d = p_lift @ lqs_q, p_lift @ lqs_qd, p_lift @ lqs_d
    gust_gain = p_lift @ (k_strip * ae.cl_alpha_per_rad / v)  # per m/s

    # direct (not lagged) moments about the elastic axis: flap c_mδ and pitch damping
    m_d = (qd * chord**2 * dy * fl.cm_delta_per_rad)[:, None] * cover
    b_half = chord / 2
    a_ea = 2 * x_ea - 1
    m_qd = (-math.pi * rho * v * b_half**3 * (0.5 - a_ea) * dy)[:, None] * ts
    p_mom = np.vstack([ts.T, np.zeros((1, n)), np.ones((1, n))])  # moments enter Q via θ shapes
    gdir_d, gdir_qd = p_mom @ m_d, p_mom @ m_qd

    # state: [q (nm), q̇ (nm), wagner (2 n_loads), kussner (2), δ (4)]
    iq, iqd = 0, nm
    iw = 2 * nm
    ik = iw + 2 * n_loads
    idl = ik + 2
    nx = idl + 4
    beta_w = [b * 2 * v / c_mean for b in ae.wagner_b]
    beta_k = [b * 2 * v / c_mean for b in ae.kussner_b]
    a_mat = np.zeros((nx, nx))
    b_mat = np.zeros((nx, 5))

    # total loads g (n_loads) = G_x x + (no direct input)
    gx = np.zeros((n_loads, nx))
    w0 = 1.0 - sum(ae.wagner_a)  # direct part of s·Φ(s): 0.5 for Jones
    gx[:, iq:iq + nm] += w0 * gqs_q
    gx[:, iqd:iqd + nm] += w0 * gqs_qd
    gx[:, idl:idl + 4] += w0 * gqs_d
    for k in range(2):
        cols = slice(iw + k * n_loads, iw + (k + 1) * n_loads)
        gx[:, cols] += ae.wagner_a[k] * beta_w[k] * np.eye(n_loads)
        gx[:, ik + k] += ae.kussner_a[k] * beta_k[k] * gust_gain
    gx[:, idl:idl + 4] += gdir_d
    gx[:, iqd:iqd + nm] += gdir_qd

    # wagner lag states: ż_k = −β_k z_k + g_qs
    for k in range(2):
        rows = slice(iw + k * n_loads, iw + (k + 1) * n_loads)
        a_mat[rows, rows] = -beta_w[k] * np.eye(n_loads)
        a_mat[rows, iq:iq + nm] += gqs_q
        a_mat[rows, iqd:iqd + nm] += gqs_qd
        a_mat[rows, idl:idl + 4] += gqs_d
    # küssner: ż = −γ z + w_G
    for k in range(2):
        a_mat[ik + k, ik + k] = -beta_k[k]
        b_mat[ik + k, 4] = 1.0
    # actuators
    tau = fl.actuator_time_constant_s
    a_mat[idl:idl + 4, idl:idl + 4] = -np.eye(4) / tau
    b_mat[idl:idl + 4, 0:4] = np.eye(4) / tau
    # structure: q̈ = M⁻¹ (Q − C q̇ − K q)
    minv = np.diag(1.0 / mdiag)
    qdd_x = minv @ gx[:nm]
    qdd_x[:, iq:iq + nm] -= minv @ kk
    qdd_x[:, iqd:iqd + nm] -= minv @ cc
    a_mat[iq:iq + nm, iqd:iqd + nm] = np.eye(nm)
    a_mat[iqd:iqd + nm, :] = qdd_x

    # outputs
    hsens, tsens = shapes(np.array(se.y_m) / span)
    c_s = g.root_chord_m + (g.tip_chord_m - g.root_chord_m) * np.array(se.y_m) / span
    sens = hsens - ((np.array(se.x_c) - x_ea) * c_s)[:, None] * tsens  # (4, nm)
    acc = sens @ qdd_x
    inert_b = (mass * y) @ hs  # Σ m y h_i
    inert_t = inertia @ ts
    m_wr_x = gx[nm] - inert_b @ qdd_x
    m_wr_y = gx[nm + 1] - inert_t @ qdd_x
    c_mat = np.vstack([-m_wr_x, acc, m_wr_x, m_wr_y])
    d_mat = np.zeros((7, 5))
    states = [f"q_{m.name}" for m in st.modes] + [f"qdot_{m.name}" for m in st.modes]
    loads = [f"Q_{m.name}" for m in st.modes] + ["M_root_bending", "M_root_torsion"]
    states += [f"wagner{k + 1}_{ld}" for k in range(2) for ld in loads]
    states += ["kussner1", "kussner2"] + [f"flap{i}_rad" for i in range(1, 5)]
    return a_mat, b_mat, c_mat, d_mat, states
