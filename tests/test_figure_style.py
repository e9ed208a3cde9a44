"""Every figure dpexp writes is journal-ready (dpexp.apps.report.style): its PDF embeds no Type 3 font
(TrueType / Type 42 only), its PNG is 300 dpi and one (3.5 in) or two (7.2 in) journal columns wide. The
report's figures come from the shared short report (``report_dir``); the capability plot and the sweep
plots from small synthetic tables. Fonts are read with ``pdffonts`` when it is installed, else from the
PDF's font dictionaries (matplotlib writes them uncompressed)."""

from __future__ import annotations

import csv
import re
import shutil
import subprocess
from pathlib import Path

import pandas as pd
import pytest
from PIL import Image

from dpexp.apps.capability_plot import write_plot
from dpexp.apps.report import style
from dpexp.apps.report.sweep_plots import plot_sweep

# on one pytest-xdist worker: the session's short report (conftest.report_dir) is made once
pytestmark = pytest.mark.xdist_group("report")

WIDTHS = {round(style.ONE_COLUMN * style.PNG_DPI), round(style.TWO_COLUMN * style.PNG_DPI)}  # pixels


def font_types(pdf: Path) -> list[str]:
    """The type of every font embedded in ``pdf`` (``Type 3``, ``CID TrueType``, ``TrueType`` ...)."""
    if shutil.which("pdffonts"):
        out = subprocess.run(["pdffonts", str(pdf)], capture_output=True, text=True, check=True).stdout
        return [re.split(r"\s{2,}", line.strip())[1] for line in out.splitlines()[2:] if line.strip()]
    data = pdf.read_bytes()
    kinds = re.findall(rb"/Subtype\s*/(Type3|Type1|TrueType|CIDFontType2|CIDFontType0|Type0)", data)
    names = {b"Type3": "Type 3", b"CIDFontType2": "CID TrueType", b"TrueType": "TrueType",
             b"Type1": "Type 1", b"CIDFontType0": "CID Type 0", b"Type0": "Type 0"}
    return [names[k] for k in kinds if k != b"Type0"]  # Type0: the wrapper of a CID font, not a font


def assert_journal_ready(directory: Path, pattern: str = "*") -> int:
    """Every ``pattern``.pdf in ``directory`` embeds fonts, none of Type 3; every PNG is 300 dpi and one or
    two columns wide; returns how many files were checked."""
    pdfs, pngs = sorted(directory.glob(f"{pattern}.pdf")), sorted(directory.glob(f"{pattern}.png"))
    assert pdfs and pngs
    for pdf in pdfs:
        types = font_types(pdf)
        assert types and "Type 3" not in types, (pdf.name, types)
    for png in pngs:
        with Image.open(png) as im:
            assert im.info["dpi"] == pytest.approx((300, 300), abs=0.01), png.name
            assert im.size[0] in WIDTHS, (png.name, im.size)
    return len(pdfs) + len(pngs)


def test_the_checker_sees_type3_fonts(tmp_path: Path) -> None:
    """matplotlib's own default (pdf.fonttype 3) is caught: the test can fail."""
    import matplotlib

    plt = style.pyplot()
    with matplotlib.rc_context({"pdf.fonttype": 3}):
        fig, ax = plt.subplots()
        ax.set_xlabel(r"$\tau_1$ (kN)")
        fig.savefig(tmp_path / "type3.pdf")
        plt.close(fig)
    assert "Type 3" in font_types(tmp_path / "type3.pdf")


def test_every_report_figure_is_journal_ready(report_dir: Path) -> None:
    assert assert_journal_ready(report_dir, "fig*") >= 2 * (2 + 2 * 5 + 3)  # fig1/2, their panels, 3 more
    for n in (1, 2):
        assert all((report_dir / f"fig{n}_{key}.pdf").is_file() for key in "ABCDE")  # a vector file per panel


def test_capability_and_sweep_plots_are_journal_ready(tmp_path: Path) -> None:
    table = pd.DataFrame([{"law": law, "direction": d, "static_wind_speed": 20.0 + d / 90,
                           "dynamic_wind_speed": (10.0 if law == "pid" else 12.0) + d / 180}
                          for law in ("pid", "proposed") for d in (0.0, 90.0, 180.0, 270.0)])
    write_plot(tmp_path / "cap", table, "DP capability: test\nheld: excursion ≤ 5 m")
    assert assert_journal_ready(tmp_path / "cap") == 2
    rows = [{"job": i, "run_dir": str(i), "status": "ok", "controller": law, "sim.seed": seed,
             "settling_time": 100.0 + seed, "mean_abs_north": 0.1 * seed}
            for i, (law, seed) in enumerate((law, s) for law in ("proposed", "baseline") for s in range(3))]
    (tmp_path / "sweep").mkdir()
    with open(tmp_path / "sweep" / "metrics.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    plot_sweep(tmp_path / "sweep")
    assert assert_journal_ready(tmp_path / "sweep" / "plots") == 4
