"""``mrsfd reproduce`` (issue 9, item 1): the article's whole study written as a report.

The full study (not ``--quick``: Table 2 over six phases, 101 response speeds, a 25 × 25 map)
runs once, through the command line in a subprocess (module fixture, about 20 s on two cores);
the tests then check the files it promises, the links of its report, that the numbers in
results.json are what the API gives for the same case, and that report.html opens in a real
headless Chromium. The quick study runs in test_readme.py (the README's first command) and for
another rotor here, with ``--formats svg``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import mrsfd
import numpy as np
import pytest
from mrsfd.study import steps
from mrsfd.study.output import MANIFEST, FolderInUseError, OutputFolder

FIGURES = (
    "schedules",
    "radial",
    "orbits",
    "yz",
    "table1_search",
    "table2",
    "phase_independent",
    "run_down",
    "frequency_response",
    "waterfall",
)
#: Every file the study with --html promises (the quick study writes the same names).
PROMISED = [
    "report.md",
    "report.html",
    "results.json",
    *(f"figures/{name}.{fmt}" for name in FIGURES for fmt in ("png", "pdf")),
    "tables/critical_speeds.csv",
    "tables/table1.csv",
    "tables/table1_evaluations.csv",
    "tables/run_up.csv",
    "tables/contour.csv",
    "tables/table2.csv",
    "tables/phase_independent.csv",
    "tables/run_down.csv",
    "tables/run_down_search.csv",
    "tables/frequency_response.csv",
    "tables/frequency_response_envelope.csv",
    "tables/waterfall_constant_0A.csv",
    "tables/waterfall_constant_1A.csv",
    "tables/waterfall_optimized_drop.csv",
    "tables/comparison.csv",
    "tables/steps.csv",
    "tables/parameters.csv",
    "histories/run_up_constant_0A.csv",
    "histories/run_up_constant_1A.csv",
    "histories/run_up_switch_off.csv",
    "histories/run_up_optimized_drop.csv",
    "histories/phase_independent_reference.csv",
    "histories/phase_independent_check.csv",
    "histories/run_down_constant_0A.csv",
    "histories/run_down_constant_1A.csv",
    "histories/run_down_optimized_rise.csv",
]
#: What the Chromium test adds to the folder.
SCREENSHOT = "report-screenshot.png"


def _mrsfd(*args: str, **kwargs) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k != "MRSFD_TRACEBACK"}
    return subprocess.run(
        [sys.executable, "-m", "mrsfd", *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
        **kwargs,
    )


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> tuple[Path, subprocess.CompletedProcess]:
    out = tmp_path_factory.mktemp("reproduce") / "report"
    done = _mrsfd("reproduce", "--html", "--out", str(out))
    assert done.returncode == 0, done.stderr
    assert done.stderr == "", done.stderr  # no warning, no progress display off a terminal
    return out, done


@pytest.fixture(scope="module")
def results(study) -> dict:
    out, _ = study
    return json.loads((out / "results.json").read_text(encoding="utf-8"))


def test_every_promised_file_is_written(study, results):
    out, _ = study
    missing = [name for name in PROMISED if not (out / name).is_file()]
    assert not missing, missing
    empty = [name for name in PROMISED if (out / name).stat().st_size == 0]
    assert not empty, empty
    on_disk = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()} - {SCREENSHOT}
    assert on_disk == {*PROMISED, MANIFEST}  # nothing unlisted, no temporary left behind
    manifest = json.loads((out / MANIFEST).read_text(encoding="utf-8"))
    assert sorted(manifest["files"]) == sorted(PROMISED)  # what a later study will remove
    assert set(results["files"]) == set(PROMISED)
    assert results["complete"] is True and results["quick"] is False and results["article"] is True


def test_the_command_prints_the_report_and_the_headline(study, results):
    out, done = study
    lines = done.stdout.splitlines()
    assert lines[0] == f"report: {out / 'report.md'} and {out / 'report.html'}"
    h = results["headline"]
    for key in ("R_constant_1A_um", "R_switch_off_um", "R_optimum_um"):
        assert f"{h[key]:.3f}" in lines[1], (key, lines[1])


def _markdown_targets(text: str) -> list[str]:
    return re.findall(r"\]\(([^)\s]+)\)", text)


def test_report_links_only_files_that_exist_and_shows_every_figure(study):
    out, _ = study
    text = (out / "report.md").read_text(encoding="utf-8")
    targets = _markdown_targets(text)
    assert len(targets) > 50
    broken = [t for t in targets if not (out / t).is_file()]
    assert not broken, broken
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    figures = sorted(p.relative_to(out).as_posix() for p in (out / "figures").glob("*.png"))
    assert sorted(images) == figures
    page = (out / "report.html").read_text(encoding="utf-8")
    hrefs = re.findall(r'href="([^"]+)"', page)
    assert hrefs and not [h for h in hrefs if not (out / h).is_file()]
    for heading in ("Table 1", "Table 2", "Comparison with the article", "Steps and wall times"):
        assert heading in text
    assert "1122 μm" in text  # the sentence on the 0 A case, with the model's value
    assert mrsfd.__version__ in text


def test_report_html_is_self_contained(study):
    out, _ = study
    page = (out / "report.html").read_text(encoding="utf-8")
    assert "<script" not in page and "<link" not in page
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", page)
    assert not re.search(r"url\(", page)
    sources = re.findall(r'<img src="([^"]+)"', page)
    assert len(sources) == 10
    assert all(s.startswith("data:image/png;base64,") for s in sources)


def test_results_json_holds_what_the_api_gives(results):
    model = mrsfd.Model.article()
    run_up = results["run_up"]
    one_amp = mrsfd.simulate(current=mrsfd.ConstantCurrent(1.0))
    assert (
        run_up["constant_1A"]["max_radial_displacement_um"]
        == one_amp.max_radial_displacement_m * 1e6
    )
    assert results["headline"]["R_constant_1A_um"] == one_amp.max_radial_displacement_m * 1e6
    switch_off = mrsfd.simulate(current=mrsfd.LinearCurrentRamp.drop(10.67, 0.0))
    assert run_up["switch_off"]["max_radial_displacement_um"] == (
        switch_off.max_radial_displacement_m * 1e6
    )
    assert run_up["switch_off"]["time_of_max_s"] == switch_off.time_of_max_s

    best = mrsfd.optimize(psi_deg=240.0)
    table1 = results["table1"]
    assert (table1["T_s"], table1["dT_s"], table1["R_um"]) == (best.T_s, best.dT_s, best.R_um)
    assert table1["iterations"] == best.to_json_dict()["iterations"]
    assert results["headline"]["R_optimum_um"] == best.R_um
    drop = mrsfd.simulate(current=mrsfd.LinearCurrentRamp.drop(best.T_s, best.dT_s))
    assert run_up["optimized_drop"]["max_radial_displacement_um"] == (
        drop.max_radial_displacement_m * 1e6
    )
    # Table 2: the article's six phases; ψ = 240° is Table 1's search, and ψ = 0° its own.
    rows = {row["psi_deg"]: row for row in results["table2"]}
    assert list(rows) == [0.0, 60.0, 120.0, 180.0, 240.0, 300.0]
    zero = mrsfd.optimize(psi_deg=0.0)
    for psi, theirs in ((240.0, best), (0.0, zero)):
        row = rows[psi]
        assert (row["T_s"], row["dT_s"], row["R_um"]) == (theirs.T_s, theirs.dT_s, theirs.R_um)
    assert len({(row["T_s"], row["dT_s"]) for row in rows.values()}) == 6  # each its own search

    speeds = mrsfd.critical_speeds(model)
    assert results["critical_speeds"] == speeds.to_dict()

    # The phase-independent control starts from Table 2's phase with the smallest R.
    reference = min(rows.values(), key=lambda row: row["R_um"])["psi_deg"]
    check = mrsfd.phase_independent(model, reference_psi_deg=reference, check_psi_deg=90.0)
    assert results["phase_independent"] == check.to_json_dict()

    rise = mrsfd.optimize(psi_deg=240.0, run_down=True)
    search = results["run_down"]["search"]
    assert (search["T_s"], search["dT_s"], search["R_um"]) == (rise.T_s, rise.dT_s, rise.R_um)

    # The frequency response: 5 currents × 101 speeds, each way; each current's sweeps are
    # their own continuation, so 0 A and 1 A alone (half the cost) give the same curves.
    settings = results["settings"]
    assert settings["response_currents_a"] == [0.0, 0.25, 0.5, 0.75, 1.0]
    assert settings["response_speeds_rad_s"] == np.linspace(150.0, 250.0, 101).tolist()
    response = mrsfd.frequency_response(
        model, currents=(0.0, 1.0), speeds=np.array(settings["response_speeds_rad_s"])
    )
    written = results["frequency_response"]
    assert written["low_high_crossing"] == {
        "currents_a": [0.0, 1.0],
        "speed_rad_s": response.crossing_speed_rad_s,
    }
    assert [(c["current_a"], c["direction"]) for c in written["curves"]] == [
        (a, d) for a in settings["response_currents_a"] for d in ("up", "down")
    ]
    curves = {(c["current_a"], c["direction"]): c for c in written["curves"]}
    for theirs in response.curves:
        ours = curves[(theirs.current_a, theirs.direction)]
        assert ours["max_radial_displacement_um"] == theirs.max_radial_displacement_um.tolist()
        assert ours["stable"] == theirs.stable.tolist()
        assert len(ours["max_radial_displacement_um"]) == 101
    start = mrsfd.phase.ramp_speed(mrsfd.CosineRamp.article_run_up(), best.T_s)
    assert written["drop_start_speed_rad_s"] == start


def test_the_comparison_puts_the_model_beside_the_article(results):
    rows = {r["key"]: r for r in results["comparison"]}
    h = results["headline"]
    assert rows["R_constant_1A_um"]["article"] == 453.0
    assert rows["R_constant_1A_um"]["model"] == h["R_constant_1A_um"]
    assert rows["R_constant_0A_um"]["article"] == 864.0
    assert (
        rows["R_constant_0A_um"]["model"]
        == results["run_up"]["constant_0A"]["max_radial_displacement_um"]
    )
    assert rows["reduction_percent"]["model"] == h["reduction_percent"]
    assert rows["table1_optimum_T_s"]["model"] == results["table1"]["T_s"]
    assert rows["critical_speed_free_rad_s"]["model"] == results["critical_speeds"]["free_rad_s"]
    for r in rows.values():
        assert r["difference"] == pytest.approx(r["model"] - r["article"], abs=1e-12)
    # docs/validation.md §1: within 1 % of 453 μm, about 40 % lower, 0 A near 1120 μm
    assert abs(rows["R_constant_1A_um"]["difference_percent"]) < 1.0
    assert 35.0 < h["reduction_percent"] < 45.0
    assert rows["R_constant_0A_um"]["model"] == pytest.approx(1120.0, rel=0.01)


def test_the_full_study_is_not_the_quick_one(study, results):
    """Six phases in Table 2, 101 response speeds (above), the 25 × 25 map of R(T, ΔT)."""
    import pandas as pd

    out, _ = study
    assert results["settings"]["quick"] is False
    assert results["settings"]["phases_deg"] == [0.0, 60.0, 120.0, 180.0, 240.0, 300.0]
    assert results["settings"]["contour_points"] == 25
    contour = pd.read_csv(out / "tables/contour.csv")
    assert len(contour) == 25 * 25 and (contour["status"] == 0).all()
    assert len(pd.read_csv(out / "tables/table2.csv")) == 6
    text = (out / "report.md").read_text(encoding="utf-8")
    assert "full study" in text and "25 × 25" in text


def test_the_csv_tables_hold_the_json_numbers(study, results):
    import pandas as pd

    out, _ = study
    table2 = pd.read_csv(out / "tables/table2.csv")
    assert table2["R_um"].tolist() == pytest.approx(
        [r["R_um"] for r in results["table2"]], rel=1e-11
    )
    history = pd.read_csv(out / "histories/run_up_constant_1A.csv")
    one_amp = mrsfd.simulate()
    assert len(history) == one_amp.t_s.size
    assert history["radial_m"].max() == pytest.approx(one_amp.radial_m.max(), rel=1e-11)


def _find_chromium() -> Path | None:
    """A Chromium to drive: ``MRSFD_CHROMIUM``, one on the PATH, or Playwright's own."""
    named = os.environ.get("MRSFD_CHROMIUM")
    if named:
        return Path(named)
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return Path(found)
    return _playwright_chromium()


def _playwright_chromium() -> Path | None:
    """The browser ``python -m playwright install chromium`` puts in place, if it did."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        bundled = Path(pw.chromium.executable_path)
    return bundled if bundled.is_file() else None


def _ensure_chromium() -> Path:
    """A Chromium for the HTML report test. The CI (``make test`` as root on Debian, see
    .ci/run) has none at first: Debian's ``chromium`` package is installed then. Where that
    cannot be done the test fails with one message saying what to install, not apt's output."""
    found = _find_chromium()
    if found is not None:
        if not (found.is_file() and os.access(found, os.X_OK)):
            pytest.fail(f"MRSFD_CHROMIUM={found} is not an executable file", pytrace=False)
        return found
    why = _install_debian_chromium()
    found = None if why else _find_chromium()
    if found is None:
        pytest.fail(
            "the HTML report test needs Chromium and none was found (MRSFD_CHROMIUM unset, no "
            f"chromium on the PATH, no Playwright browser) or could be installed: "
            f"{why or 'the chromium package installed no chromium command'}. "
            "Install one (apt-get install chromium, or python -m playwright install chromium) "
            "or set MRSFD_CHROMIUM to its path.",
            pytrace=False,
        )
    return found


def _install_debian_chromium() -> str | None:
    """Install Debian's chromium (as root with apt-get); None, or what went wrong in a line."""
    if shutil.which("apt-get") is None:
        return "there is no apt-get here"
    if os.geteuid() != 0:
        return "apt-get needs root and the suite does not run as root"
    for command in (["apt-get", "update"], ["apt-get", "install", "-y", "chromium"]):
        env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
        try:
            done = subprocess.run(command, capture_output=True, text=True, timeout=900, env=env)
        except subprocess.TimeoutExpired:
            return f"'{' '.join(command)}' took more than 15 minutes"
        if done.returncode != 0:
            errors = [line for line in done.stderr.splitlines() if line.startswith(("E:", "W:"))]
            last = (errors or done.stderr.strip().splitlines() or ["no message"])[-1]
            return f"'{' '.join(command)}' exited {done.returncode} ({last.strip()})"
    return None


@pytest.mark.parametrize(
    "apt_get, root, reason",
    [
        (False, True, "there is no apt-get here"),
        (True, False, "apt-get needs root and the suite does not run as root"),
        (True, True, "'apt-get install -y chromium' exited 100 (E: Unable to locate package)"),
    ],
)
def test_no_chromium_is_one_clear_failure(monkeypatch, tmp_path, apt_get, root, reason):
    """Without a Chromium that can be found or installed, the HTML test fails with what to
    do, not with apt's output."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    if apt_get:  # an apt-get whose update works and whose install cannot find the package
        fake = bin_dir / "apt-get"
        fake.write_text(
            '#!/bin/sh\n[ "$1" = update ] && exit 0\n'
            'echo "Reading package lists..." >&2\necho "E: Unable to locate package" >&2\n'
            "exit 100\n",
            encoding="utf-8",
        )
        fake.chmod(0o755)
    monkeypatch.setenv("PATH", str(bin_dir))
    monkeypatch.delenv("MRSFD_CHROMIUM", raising=False)
    monkeypatch.setattr(sys.modules[__name__], "_playwright_chromium", lambda: None)
    monkeypatch.setattr(os, "geteuid", lambda: 0 if root else 1000)
    with pytest.raises(pytest.fail.Exception) as failure:
        _ensure_chromium()
    message = str(failure.value)
    assert message.startswith("the HTML report test needs Chromium and none was found")
    assert f"could be installed: {reason}. Install one" in message
    assert "Reading package lists" not in message and "\n" not in message


def test_the_html_report_opens_in_headless_chromium(study, results):
    """Every image loads, nothing is fetched from the network, no console error, and the
    headline is there as Chromium renders it: the sentence with the R of results.json, visible
    on the first screen (rendered text: a wrong encoding or a hidden paragraph would fail);
    the screenshot is kept beside the report."""
    from playwright.sync_api import sync_playwright

    out, _ = study
    h = results["headline"]
    headline = (
        f"Headline (ψ = 240°): R = {h['R_constant_1A_um']:.3f} μm at a constant 1 A, "
        f"{h['R_switch_off_um']:.3f} μm after the sudden switch-off at 10.67 s, "
        f"{h['R_optimum_um']:.3f} μm with the optimized drop: "
        f"{h['reduction_percent']:.1f} % below the switch-off."
    )
    chromium = _ensure_chromium()
    errors: list[str] = []
    requests: list[str] = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=str(chromium))
        try:
            page = browser.new_page(viewport={"width": 1100, "height": 1400})
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.on("request", lambda r: requests.append(r.url))
            page.goto((out / "report.html").as_uri(), wait_until="load")
            images = page.evaluate(
                "Array.from(document.images, i => [i.complete, i.naturalWidth, i.naturalHeight])"
            )
            rendered = page.inner_text("body")  # the text as laid out: hidden parts left out
            shown = page.get_by_text(headline, exact=True)
            count, visible = shown.count(), shown.first.is_visible()
            box = shown.first.bounding_box() if count else None
            headings = page.locator("h1, h2, h3, h4").all_inner_texts()
            page.screenshot(path=str(out / SCREENSHOT), full_page=True)
        finally:
            browser.close()
    assert len(images) == 10
    assert all(complete and width > 0 and height > 0 for complete, width, height in images)
    assert not errors, errors
    assert all(url.startswith(("file://", "data:")) for url in requests), requests
    assert headline in rendered, rendered[:600]
    assert count == 1 and visible, (count, visible)
    assert box is not None and box["width"] > 100 and box["height"] > 10 and box["y"] < 1400
    for heading in ("Table 1", "Table 2", "Comparison with the article"):
        assert any(heading in text for text in headings), headings
    assert (out / SCREENSHOT).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_ctrl_c_stops_the_study_with_one_line_and_keeps_what_was_written(tmp_path, sigint_child):
    out = tmp_path / "stopped"
    process = sigint_child(
        [sys.executable, "-m", "mrsfd", "reproduce", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.monotonic() + 60
    while not (out / "results.json").exists():  # the first step is done
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.05)
    time.sleep(0.5)  # inside the evolution search or the map of R(T, ΔT)
    assert process.poll() is None, "the study ended before the signal"
    sent = time.perf_counter()
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=30)
    elapsed = time.perf_counter() - sent
    assert process.returncode == 130, stderr
    assert elapsed < 1.0, f"{elapsed:.2f} s from SIGINT to exit"
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("mrsfd: interrupted during "), stderr
    assert "Traceback" not in stderr and stdout == ""
    data = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert data["complete"] is False and data["steps"]
    text = (out / "report.md").read_text(encoding="utf-8")
    assert "interrupted" in text
    assert not [t for t in _markdown_targets(text) if not (out / t).is_file()]
    assert not [p for p in out.rglob(".*") if p.is_file()]  # no temporary file left
    on_disk = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    manifest = json.loads((out / MANIFEST).read_text(encoding="utf-8"))
    assert on_disk - {MANIFEST} <= set(manifest["files"])  # a later study removes them all


OTHER_ROTOR = """
[rotor]
disc_mass_kg = 300.0
unbalance_eccentricity_m = 40.0e-6

[speed]
kind = "cosine_ramp"
from_rad_s = 120.0
to_rad_s = 240.0
start_s = 5.0
duration_s = 1.5

[simulation]
t_end_s = 8.0
"""


def test_another_rotor_runs_the_same_study_without_the_comparison(study, tmp_path):
    """The tutorial's rotor from a file: the article's choices scale with its run-up
    (mrsfd.study.steps), and the comparison with the article is left out; ``--formats svg``
    writes every figure as SVG (XML, nothing else), which the report shows. It is written
    into a copy of the full study's folder: none of that study's files (PNG and PDF figures,
    the comparison, ...) is left beside the new report."""
    from xml.etree import ElementTree

    config = tmp_path / "my_rotor.toml"
    config.write_text(OTHER_ROTOR, encoding="utf-8")
    out = tmp_path / "report"
    shutil.copytree(study[0], out, ignore=shutil.ignore_patterns(SCREENSHOT))
    assert (out / "tables/comparison.csv").is_file() and list(out.rglob("*.pdf"))
    done = _mrsfd(
        "reproduce", "--config", str(config), "--quick", "--formats", "svg", "--out", str(out)
    )
    assert done.returncode == 0, done.stderr
    data = json.loads((out / "results.json").read_text(encoding="utf-8"))
    assert data["article"] is False and "comparison" not in data
    assert data["model"]["rotor"]["disc_mass_kg"] == 300.0
    s = data["settings"]
    assert s["start_s"] == pytest.approx([5.75, 0.6]) and s["edges_s"] == pytest.approx([0.6, 0.6])
    assert s["accuracy_s"] == pytest.approx(0.0375) and s["switch_off_s"] == pytest.approx(5.705)
    assert (s["response_speeds_rad_s"][0], s["response_speeds_rad_s"][-1]) == (120.0, 240.0)
    assert data["table1"]["iterations"][0]["centre"][:2] == pytest.approx([5.75, 0.6])
    assert not (out / "tables/comparison.csv").exists()
    figures = sorted(p.relative_to(out).as_posix() for p in (out / "figures").iterdir())
    assert figures == sorted(f"figures/{name}.svg" for name in FIGURES)
    for name in figures:
        root = ElementTree.parse(out / name).getroot()
        assert root.tag == "{http://www.w3.org/2000/svg}svg", (name, root.tag)
        assert len(root) > 0  # not an empty drawing
    text = (out / "report.md").read_text(encoding="utf-8")
    assert "Comparison with the article" not in text and "864" not in text
    assert not [t for t in _markdown_targets(text) if not (out / t).is_file()]
    assert sorted(re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)) == figures
    on_disk = {p.relative_to(out).as_posix() for p in out.rglob("*") if p.is_file()}
    assert on_disk == {*data["files"], MANIFEST}  # the earlier study's files are gone
    assert not (out / "report.html").exists() and not list(out.rglob("*.png"))
    assert {p.name for p in out.iterdir() if p.is_dir()} == {"figures", "tables", "histories"}


def test_only_the_article_case_is_compared_and_a_run_down_is_refused(tmp_path):
    article = mrsfd.Config.article()
    assert steps.is_article(mrsfd.load_config(mrsfd.config.ARTICLE_PATH))
    assert not steps.is_article(article.replace(model=article.model.replace(disc_mass_kg=300.0)))
    assert not steps.is_article(
        article.replace(options=article.options.__class__(unbalance_phase_deg=90.0))
    )
    a = steps.StudySettings.for_config(article)
    assert (a.start_s, a.edges_s, a.accuracy_s, a.switch_off_s) == (
        (10.7, 0.4),
        (0.4, 0.4),
        0.025,
        10.67,
    )
    assert len(a.phases_deg) == 6 and len(a.response_speeds_rad_s) == 101
    assert a.contour_points > steps.StudySettings.for_config(article, quick=True).contour_points
    run_down = article.replace(speed=article.speed.mirrored())
    with pytest.raises(mrsfd.InvalidInputError, match="run-up"):
        mrsfd.reproduce(run_down, out_dir=tmp_path / "never")
    assert not (tmp_path / "never").exists()


def test_bad_formats_are_a_usage_error(tmp_path):
    done = _mrsfd("reproduce", "--formats", "png,gif", "--out", str(tmp_path / "x"))
    assert done.returncode == 2
    assert done.stderr.startswith("mrsfd: error: invalid formats: 'gif'")
    assert len(done.stderr.splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_a_folder_that_cannot_be_made_is_a_one_line_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    done = _mrsfd("reproduce", "--quick", "--out", str(blocker / "report"))
    assert done.returncode == 1
    assert done.stderr.startswith("mrsfd: error: cannot write the report to ")
    assert len(done.stderr.splitlines()) == 1


# ---- an existing output folder ---------------------------------------------------------------


def _files(folder: Path) -> dict[str, bytes]:
    return {
        p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()
    }


def test_a_folder_with_other_files_is_refused_before_anything_runs(tmp_path):
    """A report.md and figures/radial.png of the user's: refused by name, with --force
    suggested, and nothing in the folder changed (no manifest, no figure)."""
    out = tmp_path / "mine"
    (out / "figures").mkdir(parents=True)
    (out / "report.md").write_text("my notes\n", encoding="utf-8")
    (out / "figures/radial.png").write_bytes(b"my figure")
    before = _files(out)
    done = _mrsfd("reproduce", "--quick", "--out", str(out))
    assert done.returncode == 2, done.stderr
    (line,) = done.stderr.splitlines()
    assert line.startswith(f"mrsfd: error: --out {out}: holds files that are not an earlier ")
    assert "(figures/radial.png, report.md)" in line and "--force" in line
    assert _files(out) == before and done.stdout == ""
    with pytest.raises(FolderInUseError, match="force=True") as error:
        mrsfd.reproduce(out_dir=out, quick=True)
    assert isinstance(error.value, mrsfd.InvalidInputError)
    assert error.value.others == ["figures/radial.png", "report.md"]
    assert _files(out) == before


def test_an_empty_out_is_refused_by_name(tmp_path):
    done = _mrsfd("reproduce", "--quick", "--out", "", cwd=tmp_path)
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        "mrsfd: error: --out is empty: give the report's folder, e.g. --out mrsfd-report"
    ]
    with pytest.raises(mrsfd.InvalidInputError, match="invalid out_dir: ''"):
        mrsfd.reproduce(out_dir="", quick=True)
    assert list(tmp_path.iterdir()) == []


def _earlier_study(folder: Path, files: list[str]) -> None:
    """A folder as a study leaves it: its files and the manifest that lists them."""
    for name in files:
        (folder / name).parent.mkdir(parents=True, exist_ok=True)
        (folder / name).write_text(name, encoding="utf-8")
    manifest = {"written_by": "mrsfd reproduce", "version": mrsfd.__version__, "files": files}
    (folder / MANIFEST).write_text(json.dumps(manifest), encoding="utf-8")


def test_an_earlier_studys_files_and_only_they_are_removed(tmp_path):
    """The files its manifest lists and the temporaries a killed study left go, with the
    folders they leave empty; a file of the user's is refused without force and kept with it;
    a manifest's entry outside the folder or through a link is never removed."""
    out = tmp_path / "study"
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "x.png").write_text("keep", encoding="utf-8")
    (tmp_path / "escape.txt").write_text("keep", encoding="utf-8")
    _earlier_study(out, ["report.md", "figures/radial.svg", "tables/table2.csv"])
    (out / "figures/.radial.svg.a1b2c3d4.tmp").write_text("half", encoding="utf-8")
    out_manifest = json.loads((out / MANIFEST).read_text(encoding="utf-8"))
    out_manifest["files"] += ["../escape.txt", "link/x.png", str(outside / "x.png")]
    (out / MANIFEST).write_text(json.dumps(out_manifest), encoding="utf-8")

    clean = OutputFolder(out, ("png",), False)  # only the earlier study's files: taken
    (out / "link").symlink_to(outside, target_is_directory=True)
    (out / "tables/mine.csv").write_text("mine", encoding="utf-8")
    (out / ".report.md.notes123").write_text("mine", encoding="utf-8")  # not a temporary
    with pytest.raises(FolderInUseError) as error:
        OutputFolder(out, ("png",), False)
    assert error.value.others == [".report.md.notes123", "link", "tables/mine.csv"]

    forced = OutputFolder(out, ("png",), False, force=True)
    forced.prepare()  # the temporary goes; the earlier files wait for the study to complete
    assert not (out / "figures/.radial.svg.a1b2c3d4.tmp").exists()
    assert (out / "report.md").read_text() == "report.md"
    listed = json.loads((out / MANIFEST).read_text(encoding="utf-8"))["files"]
    assert set(listed) == {"report.md", "figures/radial.svg", "tables/table2.csv"}
    forced.write_text("report.md", "new")
    forced.finish()
    assert _files(out) == {  # (rglob does not follow the link)
        ".report.md.notes123": b"mine",
        "report.md": b"new",
        "tables/mine.csv": b"mine",
        MANIFEST: (out / MANIFEST).read_bytes(),
    }
    assert not (out / "figures").exists()  # emptied, removed; tables/ keeps the user's file
    assert json.loads((out / MANIFEST).read_text(encoding="utf-8"))["files"] == ["report.md"]
    assert (outside / "x.png").read_text() == "keep" and (tmp_path / "escape.txt").exists()
    assert clean._earlier  # (built before the user's files: it had found only the study's)


def test_a_folder_without_a_study_manifest_is_not_an_earlier_study(tmp_path):
    """A manifest.json that mrsfd did not write, or none, makes nothing removable."""
    out = tmp_path / "other"
    out.mkdir()
    (out / MANIFEST).write_text('{"files": ["data.csv"]}', encoding="utf-8")
    (out / "data.csv").write_text("1,2\n", encoding="utf-8")
    with pytest.raises(FolderInUseError) as error:
        OutputFolder(out, ("png",), False)
    assert error.value.others == ["data.csv", MANIFEST]
    OutputFolder(out, ("png",), False, force=True).prepare()
    assert (out / "data.csv").read_text() == "1,2\n"
    OutputFolder(tmp_path / "new", ("png",), False).prepare()  # a new folder: made
    assert _files(tmp_path / "new").keys() == {MANIFEST}
    OutputFolder(tmp_path / "new", ("png",), False)  # and then an earlier study's


def test_a_study_that_fails_removes_none_of_the_earlier_studys_files(tmp_path, monkeypatch):
    """The earlier study's files go only once the new study is complete: a study that fails
    (here its first step) leaves them, still listed, so the folder is taken again."""
    out = tmp_path / "study"
    _earlier_study(out, ["report.md", "figures/radial.svg", "tables/table2.csv"])
    before = {k: v for k, v in _files(out).items() if k != MANIFEST}

    def fails(*args, **kwargs):
        raise mrsfd.SolverError("the first step failed")

    monkeypatch.setattr(steps, "critical_speeds", fails)
    with pytest.raises(mrsfd.SolverError, match="the first step failed"):
        mrsfd.reproduce(out_dir=out, quick=True)
    after = _files(out)
    assert {k: after[k] for k in before} == before
    OutputFolder(out, ("png",), False)  # still an earlier study's folder


def test_a_folder_of_a_study_before_the_manifest_is_an_earlier_study(tmp_path):
    """A folder that a version without ``manifest.json`` wrote: its ``results.json`` lists
    the files (``software.mrsfd`` says who wrote it), so it is taken and its files replaced."""
    out = tmp_path / "old"
    (out / "figures").mkdir(parents=True)
    (out / "report.md").write_text("old", encoding="utf-8")
    (out / "figures/radial.png").write_bytes(b"old")
    results = {"software": {"mrsfd": "0.1.0"}, "files": ["report.md", "figures/radial.png"]}
    (out / "results.json").write_text(json.dumps(results), encoding="utf-8")
    folder = OutputFolder(out, ("png",), False)
    folder.prepare()
    folder.write_text("report.md", "new")
    folder.finish()
    assert _files(out).keys() == {"report.md", MANIFEST}
    (out / "results.json").write_text(json.dumps({"files": ["report.md"]}), encoding="utf-8")
    (out / MANIFEST).unlink()
    with pytest.raises(FolderInUseError):  # a results.json that no study wrote
        OutputFolder(out, ("png",), False)


def test_a_refusal_stops_looking_after_the_files_it_names(tmp_path):
    out = tmp_path / "full"
    for i in range(3):
        sub = out / f"d{i}"
        sub.mkdir(parents=True)
        for j in range(50):
            (sub / f"f{j:02d}").write_text("x", encoding="utf-8")
    with pytest.raises(FolderInUseError, match=r"and more\)") as error:
        OutputFolder(out, ("png",), False)
    assert len(error.value.others) < 60  # one folder's worth at most, not all 150
