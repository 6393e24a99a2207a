"""report.html, report.pdf and briefing.pdf from a real (small, numpy) study result: content and integrity.

Acceptance 3 of issue 6: the report opens in headless Chromium without missing images, and the PDFs convert to
PNG pages that are not empty. Chromium and pdftoppm are system tools (Debian: chromium, poppler-utils); `.ci/run`
installs them. Without them the test skips, except under SYSID_REQUIRE_SHARED=1 (CI), where it fails.
"""

from __future__ import annotations

import base64
import io
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest
from test_report_fixture import TRUTH, build_report

from toolkit.report.briefing import write_briefing
from toolkit.report.cards import input_runs
from toolkit.report.content import Mode
from toolkit.report.html import render_html, write_html
from toolkit.report.pdf import write_pdf

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
# A rendered page or figure is "non-empty" when its pixels are not all one colour: the standard deviation of the
# grey level must exceed 1 % of full scale (a blank white page gives 0; text and lines give several %).
MIN_PIXEL_STD = 0.01


def _tool(name: str) -> str:
    path = shutil.which(name)
    if path is None:
        msg = f"system tool '{name}' is not installed (Debian: apt-get install chromium poppler-utils)"
        if os.environ.get("SYSID_REQUIRE_SHARED") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    return path


def _pixels_vary(png: bytes) -> bool:
    img = matplotlib.image.imread(io.BytesIO(png), format="png")
    grey = img[..., :3].mean(axis=-1) if img.ndim == 3 else img
    return float(grey.std()) > MIN_PIXEL_STD


@pytest.fixture(scope="module")
def report():
    return build_report()


def test_fixture_is_a_real_identification(report) -> None:
    """Truth recovery on the fixture itself: output error without process noise is within 3σ(CRB)."""
    card = report.scorecards[0]
    assert [r.name for r in card.rows] == list(TRUTH)
    for r in card.rows:
        assert abs(r.estimate - TRUTH[r.name]) < 3 * r.std, r.name
    assert card.primary_within(3.0)


def test_html_is_self_contained_with_every_figure(report, tmp_path: Path) -> None:
    path = write_html(report, tmp_path / "report.html")
    html = path.read_text(encoding="utf-8")
    srcs = re.findall(r'<img[^>]*src="([^"]*)"', html)
    # per fit: responses, convergence + cost, residuals; plus input spectra, estimate-vs-truth, one validation
    assert len(srcs) == 3 * len(report.fits) + 3
    for src in srcs:  # vector figures: SVG documents with drawn paths
        assert src.startswith("data:image/svg+xml;base64,")
        svg = base64.b64decode(src.split(",", 1)[1])
        assert b"<svg" in svg[:2000] and svg.count(b"<path") > 10
    numbers = [int(n) for n in re.findall(r"<figcaption>Figure (\d+)\.", html)]
    assert numbers == list(range(1, len(srcs) + 1))  # numbered in the order shown, each with a caption
    assert not re.search(r'(href|src)="(http|file|/)', html), "report must not reference external files"
    # summary first, then tables with every derivative, truth and prediction
    assert html.index("Summary") < html.index("Flight condition")
    for name, value in TRUTH.items():
        assert f"<td class=\"l\">{name}</td>" in html
        assert f"{value:.4g}" in html
    assert "ACCEPT — longitudinal / OEM" in html
    assert "Theil U" in html


def test_html_renders_in_headless_chromium(report, tmp_path: Path) -> None:
    chromium = _tool("chromium")
    page = write_html(report, tmp_path / "report.html")
    shot = tmp_path / "shot.png"
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             f"--user-data-dir={tempfile.mkdtemp(dir=tmp_path)}"]
    dom = subprocess.run([chromium, *flags, "--dump-dom", page.as_uri()], capture_output=True, text=True,
                         timeout=120)
    assert dom.returncode == 0, dom.stderr[-2000:]
    imgs = re.findall(r"<img[^>]*>", dom.stdout)
    assert len(imgs) == 3 * len(report.fits) + 3
    assert all('src="data:image/svg+xml;base64,' in i for i in imgs)
    res = subprocess.run([chromium, *flags, f"--screenshot={shot}", "--window-size=1200,3000", page.as_uri()],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    assert shot.stat().st_size > 0 and _pixels_vary(shot.read_bytes())


def _pdf_pages_to_png(pdf: Path, out: Path) -> list[Path]:
    res = subprocess.run([_tool("pdftoppm"), "-png", "-r", "40", str(pdf), str(out / pdf.stem)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    return sorted(out.glob(f"{pdf.stem}*.png"))


def test_report_pdf_converts_to_non_empty_pages(report, tmp_path: Path) -> None:
    pdf = write_pdf(report, tmp_path / "report.pdf")
    pages = _pdf_pages_to_png(pdf, tmp_path)
    assert len(pages) >= 3
    assert all(_pixels_vary(p.read_bytes()) for p in pages)


# Two words overprint when their boxes share more than this fraction of the smaller one's area (pdftotext boxes
# of neighbouring words on one line touch but do not overlap; overprinted table cells share most of a box).
OVERPRINT_FRACTION = 0.2


def _overprints(words: list[tuple[int, float, float, float, float, str]]) -> list[tuple[int, str, str]]:
    out = []
    for page in {w[0] for w in words}:
        box = np.array([w[1:5] for w in words if w[0] == page])
        text = [w[5] for w in words if w[0] == page]
        x0, y0, x1, y1 = box.T
        ix = np.clip(np.minimum(x1[:, None], x1[None]) - np.maximum(x0[:, None], x0[None]), 0, None)
        iy = np.clip(np.minimum(y1[:, None], y1[None]) - np.maximum(y0[:, None], y0[None]), 0, None)
        area = (x1 - x0) * (y1 - y0)
        frac = ix * iy / np.maximum(np.minimum(area[:, None], area[None]), 1e-9)
        np.fill_diagonal(frac, 0)
        for i, j in zip(*np.nonzero(np.triu(frac) > OVERPRINT_FRACTION), strict=True):
            out.append((page, text[i], text[j]))
    return out


def test_report_pdf_decision_first_one_page_size_numbers_no_overprint(report, tmp_path: Path) -> None:
    """Issue 24, acceptance 1: page 1 carries GO / NO-GO and its reasons; every page one size (A4) and numbered;
    no two words of any page overprint (pdftotext -bbox boxes)."""
    pdf = write_pdf(report, tmp_path / "report.pdf")
    info = subprocess.run([_tool("pdfinfo"), "-f", "1", "-l", "999", str(pdf)], capture_output=True, text=True,
                          check=True).stdout
    sizes = set(re.findall(r"Page\s+\d+ size:\s+([\d.]+ x [\d.]+)", info))
    n = int(re.search(r"Pages:\s+(\d+)", info).group(1))
    assert sizes == {"595.276 x 841.89"}, sizes  # A4 in points
    text = subprocess.run([_tool("pdftotext"), "-layout", str(pdf), "-"], capture_output=True, text=True,
                          check=True).stdout.split("\f")
    assert re.search(r"\b(NO-GO|GO) for the flight as briefed", text[0])
    assert "Why not" in text[0] or "What holds" in text[0]
    assert "How the rehearsal differs" in text[0]
    for k in range(1, n + 1):
        assert f"page {k} of {n}" in text[k - 1], k
    assert "Contents" in text[1] and "Summary" in text[1]
    words = _boxes(pdf)
    assert len(words) > 200
    assert _overprints(words) == []
    # the check itself finds overprint: the same words drawn twice, shifted by a fraction of their size
    assert _overprints(words[:5] + [(w[0], w[1] + 1, w[2] + 1, w[3] + 1, w[4] + 1, w[5]) for w in words[:5]])


def _boxes(pdf: Path) -> list[tuple[int, float, float, float, float, str]]:
    """(page, xMin, yMin, xMax, yMax, text) of every word, from ``pdftotext -bbox`` (points)."""
    xml = subprocess.run([_tool("pdftotext"), "-bbox", str(pdf), "-"], capture_output=True, text=True,
                         check=True).stdout
    out, page = [], 0
    for line in xml.splitlines():
        if "<page " in line:
            page += 1
        m = re.search(r'xMin="([\d.]+)" yMin="([\d.]+)" xMax="([\d.]+)" yMax="([\d.]+)">([^<]*)<', line)
        if m:
            out.append((page, *(float(m.group(k)) for k in range(1, 5)), m.group(5)))
    return out


def _height_of_a_word_at(size_pt: float, tmp_path: Path) -> float:
    """The bbox height pdftotext gives a word set at ``size_pt`` by the same renderer and font (calibration)."""
    from matplotlib.backends.backend_pdf import PdfPages
    from matplotlib.figure import Figure

    fig = Figure(figsize=(3, 1))
    fig.text(0.1, 0.5, "Calibration", fontsize=size_pt)
    path = tmp_path / "calibration.pdf"
    with PdfPages(path) as pdf:
        pdf.savefig(fig)
    (_, _, y0, _, y1, _), = _boxes(path)
    return y1 - y0


def test_briefing_cards_are_legible_and_say_stick_directions(report, tmp_path: Path) -> None:
    """Issue 24, acceptance 3: every text on every card >= 11 pt (word boxes of the PDF against an 11 pt word of
    the same font), each maneuver card names PUSH/PULL or LEFT/RIGHT, a set-up and a line-up card exist."""
    from toolkit.report.briefing import BODY_PT, card_count

    pdf = write_briefing(report, tmp_path / "briefing.pdf")
    pages = _pdf_pages_to_png(pdf, tmp_path)
    assert len(pages) >= card_count(report) and all(_pixels_vary(p.read_bytes()) for p in pages)
    h11 = _height_of_a_word_at(BODY_PT, tmp_path)
    h10 = _height_of_a_word_at(BODY_PT - 1, tmp_path)
    assert h10 < h11  # the calibration resolves one point
    words = _boxes(pdf)
    small = [(pg, t, round(y1 - y0, 2)) for pg, _, y0, _, y1, t in words if y1 - y0 < h11 * (1 - 1e-3)]
    assert small == [], f"text below {BODY_PT} pt: {small[:10]}"
    text = subprocess.run([_tool("pdftotext"), str(pdf), "-"], capture_output=True, text=True).stdout.split("\f")
    assert "SET-UP" in text[0] and "LOG_BITMASK" in text[0]
    lineup = next(t for t in text if "LINE-UP" in t)
    for m in report.maneuvers:
        assert m.spec.name in lineup
    cards = [t for t in text if "KNOCK-IT-OFF: RELEASE" in t]
    assert len(cards) == len(report.maneuvers)
    for t, m in zip(cards, report.maneuvers, strict=True):
        assert ("PUSH" in t and "PULL" in t) if m.spec.surface == "elevator" else ("LEFT" in t and "RIGHT" in t)
        assert "build-up 50 %" in t and "% of throw" in t and "α (AoA)" in t and "β (sideslip)" in t


def test_input_steps_recover_the_3211_counts(report) -> None:
    m = report.maneuver("elevator_3211")
    runs = input_runs(m)
    counts = [round(d / m.step_s) * int(np.sign(v)) for d, v in runs]
    assert counts == [3, -2, 1, -1]
    assert all(abs(abs(v) - m.spec.amplitude_rad) < 1e-12 for _, v in runs)


def test_failed_render_leaves_no_file(report, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Atomic output: an exception while writing leaves neither the target nor a temporary file."""
    import weasyprint.document

    def boom(*_args, **_kw):
        raise RuntimeError("renderer failed")

    monkeypatch.setattr(weasyprint.document.Document, "write_pdf", boom)
    with pytest.raises(RuntimeError):
        write_pdf(report, tmp_path / "report.pdf")
    assert list(tmp_path.iterdir()) == []
    assert "<html" in render_html(report)


def test_monte_carlo_table_when_the_spec_asks(report) -> None:
    from dataclasses import replace

    row = {"model": "longitudinal", "method": "oem", "name": "Mq", "truth": -2.04, "runs": 3, "mean": -2.05,
           "bias": -0.01, "std": 0.02, "rmse": 0.022, "mean_crb": 0.018, "std_over_crb": 1.11, "coverage_2sigma": 1.0}
    html = render_html(replace(report, monte_carlo={"runs": 3, "rows": [row]}))
    assert "Monte Carlo (3 runs" in html and "<td>1.11</td>" in html
    assert "Monte Carlo (" not in render_html(report)


# ---------------------------------------------------------------------------------------------- issue 8
PRIOR_MQ_STD = 1.0  # wide prior on Mq: the data narrow it (σ_post/σ_prior ≪ 0.9)
PRIOR_MDX_STD = 0.2  # prior on a derivative of an input that never moves: the data add nothing (ratio 1)


@pytest.fixture(scope="module")
def identified():
    """A real estimation with priors (toolkit output error, short period with an unexcited input) and its
    validation report (whiteness, modes, signs) on a maneuver not used for estimation."""
    from toolkit.estimation import Maneuver, build_problem, linear_model, output_error, validation
    from toolkit.estimation.simulate import simulate_outputs

    spec = {"A": {"w": ["Zw", 1.0], "q": ["Mw", "Mq"]}, "B": {"w": ["Zde", "Zdx"], "q": ["Mde", "Mdx"]},
            "C": {"w": [1, 0], "q": [0, 1]}}
    model = linear_model("sp", ["w", "q"], ["de", "dx"], ["w", "q"], spec)
    truth = {"Zw": -0.867, "Mw": -3.49, "Mq": -2.04, "Zde": -0.11, "Zdx": 0.0, "Mde": -5.09, "Mdx": 0.5}
    th = np.array([truth[n] for n in model.parameters])
    rng = np.random.default_rng(11)
    mans = []
    for name, k in (("est", 1.0), ("val", -1.0)):
        t = np.arange(600) * 0.02
        de = k * 0.05 * (((t > 1) & (t < 2)).astype(float) - ((t > 2) & (t < 3)).astype(float))
        u = np.column_stack([de, np.zeros_like(t)])
        y = simulate_outputs(model, t, u, np.zeros((1, 2)), th[None])[0]
        mans.append(Maneuver(name, t, u, y + rng.normal(size=y.shape) * [0.002, 0.004], [0.0, 0.0]))
    table = {n: {"start": 0.8 * v} for n, v in truth.items()}
    table["Zdx"] = {"start": 0.0, "free": False}
    problem = build_problem(model, mans[:1], table, priors={"Mq": (-2.5, PRIOR_MQ_STD), "Mdx": (0.3, PRIOR_MDX_STD)})
    res = output_error(problem)
    a = np.array([[truth["Zw"], 1.0], [truth["Mw"], truth["Mq"]]])
    lam = np.linalg.eigvals(a)[0]
    ref = Mode("short_period", float(abs(lam)), float(-lam.real / abs(lam)), "truth")
    return res, validation.validate(res, problem, mans[1:], reference_modes=[ref])


def test_priors_table_in_html_and_pdf(report, identified, tmp_path: Path) -> None:
    from dataclasses import replace

    from toolkit.report import tables as tb

    res, _ = identified
    rows = res.prior_table()
    by = {r["name"]: r for r in rows}
    assert by["Mdx"]["std_ratio"] > tb.PRIOR_DOMINATED and by["Mq"]["std_ratio"] < tb.PRIOR_DOMINATED
    rep = replace(report, priors={("longitudinal", "oem"): rows})
    html = render_html(rep)
    assert "A priori information" in html
    for h in tb.PRIOR_HEADER:
        assert f">{h}</th>" in html, h
    for r in rows:  # every constrained parameter with its prior, prior σ, estimate, posterior σ and ratio
        cells = tb.prior_cells(r)
        left = ' class="l"'
        assert "".join(f"<td{left if i in (0, 7) else ''}>{c}</td>" for i, c in enumerate(cells)) in html
    assert tb.prior_cells(by["Mdx"])[-1] == "prior-dominated" and tb.prior_cells(by["Mq"])[-1] == "—"
    assert "prior-dominated (σ_post/σ_prior &gt; 0.9): Mdx" in html  # the summary line
    # the spec's own priors (CLq, CLadot, Cmadot) are not parameters of this fixture's fit: listed as not applied
    assert "not applied (no predicted value,\nor held fixed): CLq, CLadot, Cmadot" in html
    assert "A priori information" not in render_html(report)  # no priors: no section
    none = render_html(replace(report, priors={("longitudinal", "oem"): []}))  # asked for, none applied
    assert "A priori information" in none and 'class="priors"' not in none and ": CLq, CLadot, Cmadot." in none
    text = _pdf_text(write_pdf(rep, tmp_path / "report.pdf"))
    assert "A priori information" in text and "prior-dominated" in text and "posterior σ (CRB)" in text
    assert f"{tb.prior_cells(by['Mq'])[5]}" in text


def test_checks_section_in_pdf(report, identified, tmp_path: Path) -> None:
    from dataclasses import replace

    _, vrep = identified
    rep = replace(report, checks={("longitudinal", "oem"): vrep})
    html = render_html(rep)
    text = _pdf_text(write_pdf(rep, tmp_path / "report.pdf"))
    head = "Residuals, modes and signs of the identified models"
    assert head in html and head in text
    assert "Ljung-Box Q" in text and vrep.verdict().split(":")[0] in text
    for w in vrep.whiteness:  # one row per output, as in report.html
        assert f"{w.q:.1f}" in text
    flat = " ".join(text.split())  # table headers wrap inside their cells
    assert "identified ωn [rad/s] | λ" in flat and "short period" in flat
    assert head not in _pdf_text(write_pdf(report, tmp_path / "plain.pdf"))


def _pdf_text(pdf: Path) -> str:
    res = subprocess.run([_tool("pdftotext"), str(pdf), "-"], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    return res.stdout


def test_estimate_vs_truth_plots_the_ratio_to_the_signed_truth(report) -> None:
    """A negative derivative close to its truth lies near 1, inside the window, like a positive one (the plot
    divided by |truth| drew every negative derivative at −1, outside its window)."""
    from toolkit.report.figures import RATIO_WINDOW, estimate_vs_truth_figure

    fig = estimate_vs_truth_figure(report.scorecards)
    ax = fig.axes[0]
    rows = [r for c in report.scorecards for r in c.rows if r.truth]
    assert any(r.truth < 0 for r in rows)
    points = np.concatenate([line.get_xdata() for line in ax.lines if line.get_marker() == "o"])
    expected = [r.estimate / r.truth for r in rows if RATIO_WINDOW[0] <= r.estimate / r.truth <= RATIO_WINDOW[1]]
    assert np.allclose(np.sort(points), np.sort(expected))
    assert all(abs(x - 1) < 0.2 for x in points)  # the fixture's estimates are within a few % of the truth


def test_missing_pdf_engine_is_one_clear_error(report, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Without WeasyPrint's system libraries (Pango) report.pdf is one PdfEngineMissingError naming them, and no
    file is left (the study then writes every other artefact and says so)."""
    import builtins

    from toolkit.report.pdf import PdfEngineMissingError

    real = builtins.__import__

    def no_pango(name, *args, **kw):
        if name == "weasyprint":
            raise OSError("cannot load library 'libpango-1.0-0'")
        return real(name, *args, **kw)

    monkeypatch.setattr(builtins, "__import__", no_pango)
    with pytest.raises(PdfEngineMissingError, match="Pango"):
        write_pdf(report, tmp_path / "report.pdf")
    assert list(tmp_path.iterdir()) == []
