"""PNG figures analogous to the paper's Figs. 11–14 (degrees at the edge)."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from scipy import signal

from sewt import atomic
from sewt.codegen.blocks.error_controller import ideal_reference
from sewt.codegen.config import Config
from sewt.codegen.design_file import load_design
from sewt.host.sil.metrics import gla_windows
from sewt.host.sil.runner import Trace
from sewt.host.sil.scenarios import Scenario

# A quiet flight's axis read "+1.983e1" under matplotlib's offset notation: never (issue 14).
plt.rcParams["axes.formatter.useoffset"] = False

D = 180.0 / math.pi
FLAP_STYLE = [("flap 1 (inner)", "-"), ("flap 2 (inner)", "--"), ("flap 3 (outer)", "-"),
              ("flap 4 (outer)", "--")]


def _flaps(ax: plt.Axes, t: np.ndarray, tr: Trace, sel: slice | np.ndarray = slice(None)) -> None:
    for i, (label, ls) in enumerate(FLAP_STYLE):
        ax.plot(t[sel], tr[f"flap{i + 1}_cmd_rad"][sel] * D, ls, label=label,
                color=f"C{i // 2}" if i < 2 else f"C{2 + i // 3}")
    ax.set_ylabel("flap command δ [°]")
    ax.legend(loc="upper right", fontsize=8, ncol=2)
    ax.grid(True, alpha=0.3)


def ideal_moment(tr: Trace, cfg: Config) -> tuple[np.ndarray, str]:
    """The paper's ideal reference r_id = W_ref·r (§5.2, Fig. 10): the commanded moment
    through the inner loop's second-order tracking filter, and its legend label."""
    omega, zeta = ideal_reference(cfg, load_design(cfg.inner_loop.design_file,
                                                   cfg.timing.ts_s))
    w_ref = signal.lti([omega * omega], [1.0, 2.0 * zeta * omega, omega * omega])
    _, y, _ = signal.lsim(w_ref, tr["mx_cmd_wt_nm"], tr.t_s)
    return y, f"M_x,ideal = W_ref·M_x,cmd (ω {omega:g} rad/s, ζ {zeta:g})"


def _label(sc: Scenario, source: str | None) -> str:
    """The title's head: "SIL scenario N", or what the caller says the data is (a live
    recording: "live NAME DATE, scenario N")."""
    return f"SIL scenario {sc.number}" if source is None else f"{source}, scenario {sc.number}"


def _save(fig: plt.Figure, path: Path) -> None:
    """The figure as PNG, whole or not at all; kept elsewhere (and said where) when `path`
    cannot be written any more after the run (sewt.atomic.write_kept)."""
    try:
        atomic.write_kept(path, lambda fh: fig.savefig(fh, format=path.suffix.lstrip(".")
                                                       or "png", dpi=110), "figure")
    finally:
        plt.close(fig)


def tracking_figure(tr: Trace, sc: Scenario, cfg: Config, path: Path,
                    source: str | None = None) -> None:
    """Figs. 11 / 12: roll angle, roll rate, roll moment, flap commands."""
    t = tr.t_s
    fig, ax = plt.subplots(4, 1, figsize=(9, 11), sharex=True)
    ax[0].plot(t, tr["phi_cmd_rad"] * D, "k", label="Φ_cmd,pilot")
    ax[0].plot(t, tr["phi_ref_rad"] * D, "C0", label="Φ_ref")
    ax[0].plot(t, tr["phi_rad"] * D, "C1", label="Φ")
    ax[0].set_ylabel("roll angle [°]")
    ax[1].plot(t, tr.stick_rad_s * D, "k", label="p_stick")
    ax[1].plot(t, tr["phi_dot_ref_rad_s"] * D, "C0", label="p_ref")
    ax[1].plot(t, tr["p_rad_s"] * D, "C1", label="p")
    ax[1].set_ylabel("roll rate [°/s]")
    ideal, label = ideal_moment(tr, cfg)
    ax[2].plot(t, tr["mx_cmd_wt_nm"], "k", label="M_x,cmd (reference)")
    ax[2].plot(t, ideal, "C0", label=label)
    ax[2].plot(t, tr["mx_wt_nm"], "C1", label="M_x,WT (balance)")
    ax[2].set_ylabel("roll moment [N·m]")
    for a in ax[:3]:
        a.legend(loc="upper right", fontsize=8)
        a.grid(True, alpha=0.3)
    _flaps(ax[3], t, tr)
    ax[3].set_xlabel("time [s]")
    fig.suptitle(f"{_label(sc, source)}: {sc.title}")
    fig.tight_layout()
    _save(fig, path)


def gla_figures(tr: Trace, sc: Scenario, path13: Path, path14: Path,
                source: str | None = None) -> None:
    """Fig. 13: roll moment over time, controller switched on; Fig. 14: excerpts off/on."""
    t = tr.t_s
    fig, ax = plt.subplots(figsize=(9, 4.5))
    ax.plot(t, tr["mx_wt_nm"], "C0", lw=0.8, label="M_x,WT (balance)")
    ax.axvline(sc.t_switch_s, color="k", ls="--", label="controller on")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("roll moment [N·m]")
    ax.set_title(f"{_label(sc, source)}: {sc.title}")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.tight_layout()
    _save(fig, path13)

    (a0, _), (b0, _) = gla_windows(sc)
    span = 4.0 / sc.gust_frequency_hz if sc.gust_frequency_hz else 0.5
    # excerpts start at the same gust phase
    period = 1.0 / sc.gust_frequency_hz if sc.gust_frequency_hz else span
    b0 = a0 + math.ceil((b0 - a0) / period) * period
    off = (t >= a0) & (t < a0 + span)
    on = (t >= b0) & (t < b0 + span)
    fig, ax = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    ax[0].plot(t[off] - a0, tr["mx_wt_nm"][off], "C3", label="GLA off")
    ax[0].plot(t[on] - b0, tr["mx_wt_nm"][on], "C0", label="GLA on")
    ax[0].set_ylabel("roll moment [N·m]")
    ax[0].legend(loc="upper right", fontsize=8)
    ax[0].grid(True, alpha=0.3)
    tt = t - b0
    _flaps(ax[1], tt, tr, on)
    ax[1].set_xlabel("time within excerpt [s]")
    fig.suptitle(f"{_label(sc, source)}: roll moment and flap commands, GLA off vs on")
    fig.tight_layout()
    _save(fig, path14)


def engagement_figure(tr: Trace, sc: Scenario, cfg: Config, path: Path) -> None:
    """Scenario 4: flaps, commanded moment and roll rate around engagement."""
    t = tr.t_s - sc.t_engage_s
    sel = (t >= -1.0) & (t < 4.0)
    fig, ax = plt.subplots(3, 1, figsize=(9, 8), sharex=True)
    _flaps(ax[0], t, tr, sel)
    ax[1].plot(t[sel], tr["mx_cmd_wt_nm"][sel], "k", label="M_x,cmd")
    ax[1].plot(t[sel], tr["mx_wt_nm"][sel], "C1", lw=0.8, label="M_x,WT (balance, biased)")
    ax[1].set_ylabel("roll moment [N·m]")
    ax[2].plot(t[sel], tr.stick_rad_s[sel] * D, "k", label="p_stick")
    ax[2].plot(t[sel], tr["phi_dot_ref_rad_s"][sel] * D, "C0", label="p_ref")
    ax[2].plot(t[sel], tr["p_rad_s"][sel] * D, "C1", label="p")
    ax[2].set_ylabel("roll rate [°/s]")
    ax[2].set_xlabel("time after engagement [s]")
    for a in ax:
        a.axvline(0.0, color="k", ls="--", lw=0.8)
        a.legend(loc="upper right", fontsize=8)
        a.grid(True, alpha=0.3)
    fig.suptitle(f"SIL scenario 4: {sc.title}")
    fig.tight_layout()
    _save(fig, path)


def write(tr: Trace, sc: Scenario, cfg: Config, out_dir: Path) -> list[Path]:
    if sc.number == 4:
        p = out_dir / "sil_scenario4_engage.png"
        engagement_figure(tr, sc, cfg, p)
        return [p]
    if sc.number in (1, 2):
        p = out_dir / f"sil_scenario{sc.number}_fig{10 + sc.number}.png"
        tracking_figure(tr, sc, cfg, p)
        return [p]
    p13, p14 = out_dir / "sil_scenario3_fig13.png", out_dir / "sil_scenario3_fig14.png"
    gla_figures(tr, sc, p13, p14)
    return [p13, p14]
