"""`sewt plot` of a live recording (issue 14): the figures say "live <recording> <date>",
not "SIL scenario N", and no axis uses offset notation (a quiet flight read "+1.983e1")."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sewt.host.cli import main
from sewt.host.recording import COUNTER, Recording, write_mf4

SIGNALS = ["phi_cmd_rad", "phi_ref_rad", "phi_rad", "phi_dot_ref_rad_s", "p_rad_s",
           "mx_cmd_wt_nm", "mx_wt_nm", "stick_roll_rate_rad_s", "ctrl_enable", "gla_enable",
           *(f"flap{i}_cmd_rad" for i in range(1, 5)), *(f"tm.flap{i}_rad" for i in range(1, 5))]


def test_live_plot_titles_name_the_recording_and_date_without_offset_axes(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import matplotlib.figure

    n = 2000
    data = {name: np.full(n, 0.01) for name in SIGNALS}
    data["mx_wt_nm"] = 19.83 + 1e-4 * np.sin(np.arange(n) / 50.0)  # a quiet flight
    data[COUNTER] = np.arange(n, dtype=float) + 1000.0
    rec = Recording([*SIGNALS, COUNTER], {}, data,
                    {"date": "2026-12-20T12:00:00+00:00", "scenario": "1"})
    write_mf4(rec, tmp_path / "quiet.mf4")
    titles: list[str] = []
    offsets: list[str] = []
    real_savefig = matplotlib.figure.Figure.savefig

    def savefig(fig: matplotlib.figure.Figure, *a: object, **k: object) -> None:
        titles.append(fig._suptitle.get_text() if fig._suptitle else "")
        fig.canvas.draw()
        offsets.extend(ax.yaxis.get_offset_text().get_text() for ax in fig.axes)
        real_savefig(fig, *a, **k)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", savefig)
    assert main(["plot", str(tmp_path / "quiet.mf4"), "--out", str(tmp_path / "png")]) == 0
    assert titles and titles[0].startswith("live quiet.mf4 2026-12-20"), titles
    assert "SIL" not in titles[0]
    assert offsets and not any(offsets), offsets
