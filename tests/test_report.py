"""tiltri report: the manifests and series the studies write, the page built from them, and the
page in a real headless Chromium (Debian's chromium and chromium-driver, driven by Selenium):
no console error, every figure drawn, no request leaving the file."""

from __future__ import annotations

import base64
import csv
import hashlib
import io
import json
import os
import re
import shutil
import textwrap
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

import tiltri
from tiltri import studies
from tiltri.campaign import load_campaign, run_campaign
from tiltri.cli import main
from tiltri.contest import run_contest
from tiltri.export import read_result
from tiltri.report import MAX_POINTS, build_report, decimate, find_outputs
from tiltri.tune import load_contest

from helpers import PAPER

CHROMIUM, CHROMEDRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    """Short runs of every kind of output under one folder, as ``make paper`` leaves out/: the
    paper's study on a 12 s scenario, case 1, one vehicle airframe, the paper plant with two
    sensings, a 3-sample campaign, a small contest and another folder of tables."""
    root = tmp_path_factory.mktemp("report") / "out"
    root.mkdir()
    short = root.parent / "short_paper.toml"
    short.write_text(f'extends = "{PAPER}"\n[simulation]\nduration_s = 12.0\n')
    paper_results, _ = studies.run_paper(short, root / "paper")
    studies.run_cases(root / "cases", cases=("case1",))
    studies.run_vehicle(root / "vehicle", airframes=("tilt_all",), conditions=("healthy", "tail_rotor_eta0.6"))
    studies.run_sensing(root / "sensing", plants=("paper",), conditions=("perfect", "mpu6000"))
    (root.parent / "short.toml").write_text(f'extends = "{PAPER}"\n[simulation]\nduration_s = 0.5\n')
    (root.parent / "campaign.toml").write_text(textwrap.dedent("""\
        name = "tiny"
        base = "short.toml"
        controllers = ["rastc", "smc"]
        samples = 3
        seed = 1
        chunk_size = 2

        [[parameter]]
        path = "actuator_fault.effectiveness[0]"
        distribution = "uniform"
        low = 0.5
        high = 1.0
        """))
    run_campaign(load_campaign(root.parent / "campaign.toml"), root / "campaign" / "tiny", workers=1, progress=False)
    (root.parent / "contest.toml").write_text(textwrap.dedent("""\
        name = "tiny"
        laws = ["rastc", "pid"]
        budget = 8
        effort_weights = [0.0]
        [[train]]
        scenario = "short.toml"
        [[test]]
        campaign = "campaign.toml"
        samples = 3
        [bounds.rastc]
        "control.attitude_gain_1_s[0]" = [5.0, 60.0]
        [bounds.pid]
        "control.pid.rate_p_1_s[0]" = [5.0, 80.0]
        """))
    run_contest(load_contest(root.parent / "contest.toml"), root / "contest", workers=1, progress=False)
    other = root / "other"  # any folder of tables, as another tool may write
    other.mkdir()
    (other / "leaderboard.csv").write_text("rank,controller,score\n1,rastc,0.25\n2,smc,1.5\n")
    (other / "leaderboard.md").write_text("Leaderboard: the tuned laws\n\n| rank | controller | score [-] |\n")
    (other / "tuned.json").write_text('{"rastc": {"k1": [20, 20, 10]}}\n')
    report = build_report(root)
    return {"root": root, "short": short, "paper_results": paper_results, "report": report,
            "html": report.path.read_text(encoding="utf-8")}


# --- what the studies write ----------------------------------------------------------------------------

STUDIES = ("paper", "cases", "vehicle", "sensing")


@pytest.mark.parametrize("name", STUDIES)
def test_manifest_hashes_match_the_files(outputs, name):
    folder = outputs["root"] / name
    m = json.loads((folder / "manifest.json").read_text())
    assert m["study"] == name and m["tiltri"] == tiltri.__version__
    entries = [t[k] for t in m["tables"] for k in ("csv", "md")] + m["figures"] + [r["series"] for r in m["runs"]]
    assert len(m["figures"]) >= 2 and all("series" in r for r in m["runs"])
    for e in entries:
        assert _sha256(folder / e["path"]) == e["sha256"], e["path"]
    for e in m["inputs"]:
        assert _sha256(Path(e["path"])) == e["sha256"], e["path"]
    written = {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()} - {"manifest.json"}
    assert written == {e["path"] for e in entries}, "the manifest lists every file the study wrote"


def test_manifest_inputs_follow_extends_and_presets(outputs):
    paper = json.loads((outputs["root"] / "paper" / "manifest.json").read_text())
    assert {e["path"] for e in paper["inputs"]} == {str(outputs["short"].resolve()), str(PAPER.resolve())}
    assert paper["scenarios"][next(iter(paper["scenarios"]))]["simulation"]["duration_s"] == 12.0
    vehicle = json.loads((outputs["root"] / "vehicle" / "manifest.json").read_text())
    names = {Path(e["path"]).name for e in vehicle["inputs"]}
    assert {"vehicle_paper.toml", "tilt_all.toml"} <= names, names  # the airframe preset is an input too
    sensing = json.loads((outputs["root"] / "sensing" / "manifest.json").read_text())
    assert "mpu6000.toml" in {Path(e["path"]).name for e in sensing["inputs"]}
    assert [(r["plant"], r["controller"], r["sensing"]) for r in sensing["runs"]][:2] == \
        [("paper", "rastc", "perfect"), ("paper", "rastc", "mpu6000")]
    assert {r["scenario"] for r in sensing["runs"]} == set(sensing["scenarios"])


def test_series_hold_the_runs_numbers(outputs):
    res = outputs["paper_results"]["smc"]
    df = read_result(outputs["root"] / "paper" / "series" / "smc.parquet")
    assert len(df) == len(res.t) == 12001
    np.testing.assert_array_equal(df["u_roll"].to_numpy(), res.u[:, 0])
    np.testing.assert_array_equal(df["Z_yaw"].to_numpy(), res.Z[:, 2])
    assert df.attrs["metadata"]["controller"] == "smc" and df.attrs["units"]["u_roll"] == "N m"


def test_studies_without_series_write_a_manifest_only(tmp_path):
    studies.run_cases(tmp_path, cases=("case2",), series=False)
    m = json.loads((tmp_path / "manifest.json").read_text())
    assert not (tmp_path / "series").exists() and len(m["runs"]) == 3 and "series" not in m["runs"][0]
    html = build_report(tmp_path).path.read_text()
    assert "no figures" in html and html.count('class="figure"') == 0


def test_the_study_commands_skip_the_series_on_request(tmp_path, capsys):
    assert main(["paper", "--scenario", str(PAPER), "--out", str(tmp_path / "p"), "--no-series"]) == 0
    assert (tmp_path / "p" / "table1.csv").is_file() and (tmp_path / "p" / "manifest.json").is_file()
    assert not (tmp_path / "p" / "series").exists()
    assert "series/" not in capsys.readouterr().out


# --- decimation -----------------------------------------------------------------------------------------

def test_decimate_keeps_every_span_extremes_within_the_limit():
    rng = np.random.default_rng(3)
    t = np.arange(20001) * 1e-3
    y = np.sin(t) + rng.normal(0, 0.1, t.size)
    y[12345] = 9.0  # a single-sample spike survives
    y[777] = np.nan  # a gap does not hide its span's other samples
    td, yd = decimate(t, y)
    assert len(td) <= MAX_POINTS and np.all(np.diff(td) > 0)
    idx = np.searchsorted(t, td)
    np.testing.assert_array_equal(t[idx], td)
    np.testing.assert_array_equal(y[idx], yd)  # only samples of the curve, none invented
    assert yd.max() == 9.0 and np.nanmin(yd) == np.nanmin(y)
    per = -(-len(t) // (MAX_POINTS // 2))
    for k in (0, 1, 500, (len(t) - 1) // per):  # the last span that holds samples
        span = slice(k * per, min((k + 1) * per, len(t)))
        assert np.nanmax(y[span]) in yd and np.nanmin(y[span]) in yd
    short_t, short_y = decimate(t[:100], y[:100])
    np.testing.assert_array_equal(short_y, y[:100])


# --- the page -------------------------------------------------------------------------------------------

class _Tables(HTMLParser):
    """Every table.data of a page as {data-source: rows of cell text}, and every element's URL
    attributes (src, href) by tag."""

    def __init__(self):
        super().__init__()
        self.tables, self.urls, self._rows, self._cell = {}, [], None, None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for key in ("src", "href"):
            if key in a:
                self.urls.append((tag, a[key]))
        if tag == "table" and "data" in (a.get("class") or "").split():
            self._rows = self.tables.setdefault(a["data-source"], [])
        elif self._rows is not None and tag == "tr":
            self._rows.append([])
        elif self._rows is not None and tag in ("td", "th"):
            self._cell = []

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._rows[-1].append("".join(self._cell))
            self._cell = None
        elif tag == "table":
            self._rows = None


def _parsed(html: str) -> _Tables:
    p = _Tables()
    p.feed(html)
    return p


def test_tables_in_the_page_equal_the_csvs(outputs):
    root, tables = outputs["root"], _parsed(outputs["html"]).tables
    csvs = sorted(p.relative_to(root).as_posix() for p in root.rglob("*.csv"))
    assert sorted(tables) == csvs and "contest/leaderboard.csv" in csvs and "campaign/tiny/summary.csv" in csvs
    for source, rows in tables.items():
        with open(root / source, newline="") as fh:
            assert rows == list(csv.reader(fh)), source
    assert "Leaderboard: the tuned laws" in outputs["html"] and "Table 1: performance of the three controllers" \
        in outputs["html"]


def test_the_page_refers_to_nothing_outside_itself(outputs):
    html, urls = outputs["html"], _parsed(outputs["html"]).urls
    assert urls, "the page has its favicon and in-page links"
    for tag, url in urls:
        assert url.startswith(("#", "data:")), (tag, url[:80])
    assert not re.search(r"<(script|link|img|iframe|source|object|embed)\b[^>]*\s(src|href)\s*=\s*[\"']?(https?:)?//",
                         html, re.I)
    assert html.count("<script>") == 2 + outputs["report"].figures  # plotly.js once, the config, one per figure
    assert html.count("* plotly.js v") == 1


def test_the_page_names_version_scenarios_and_input_hashes(outputs):
    html, root = outputs["html"], outputs["root"]
    assert f"tiltri {tiltri.__version__}" in html
    for name in STUDIES:
        m = json.loads((root / name / "manifest.json").read_text())
        for e in m["inputs"]:
            assert e["sha256"] in html and e["path"] in html
        assert _sha256(root / name / "manifest.json") in html  # the files the report read, hashed
    assert "simulation.duration_s" in html and "vehicle.faults[0].effectiveness" in html  # a variant's difference
    assert "Drawn from at most 2000 points per curve" in html


def _figure_specs(html: str) -> list[dict]:
    return [json.loads(m) for m in re.findall(r"var f = (\{.*?\}); Plotly\.newPlot", html)]


def _array(a) -> np.ndarray:
    return np.frombuffer(base64.b64decode(a["bdata"]), dtype=np.dtype(a["dtype"])) if isinstance(a, dict) else \
        np.asarray(a)


def test_figures_draw_the_series(outputs):
    specs = _figure_specs(outputs["html"])
    # cases 2, paper 4, sensing 2, vehicle 2 (one airframe), campaign 2, contest 2
    assert len(specs) == outputs["report"].figures == 14
    front = next(s for s in specs if s["layout"]["title"]["text"].startswith("Median ISE against median energy"))
    board = {(r["law"], r["gains"]): r for r in csv.DictReader(open(outputs["root"] / "contest" / "leaderboard.csv"))}
    for tr in front["data"]:
        law, gains = tr["name"].split(" ")
        r = board[(law, gains)]
        assert _array(tr["x"])[0] == np.float32(float(r["energy_median"]))
        assert _array(tr["y"])[0] == np.float32(float(r["ise_median_deg2s"]))
    roll = next(s for s in specs if s["layout"]["title"]["text"].startswith("Attitude of the three laws"))
    trace = next(tr for tr in roll["data"] if tr["name"] == "rastc" and tr.get("yaxis", "y") == "y")
    df = read_result(outputs["root"] / "paper" / "series" / "rastc.parquet")
    t, y = decimate(df["t"].to_numpy(), np.rad2deg(df["Z_roll"].to_numpy()))
    np.testing.assert_array_equal(_array(trace["x"]), t.astype(np.float32))
    np.testing.assert_array_equal(_array(trace["y"]), y.astype(np.float32))
    for s in specs:
        assert all(len(_array(tr["x"])) <= MAX_POINTS for tr in s["data"])


def test_a_changed_output_is_flagged(outputs, tmp_path):
    copy = tmp_path / "cases"
    shutil.copytree(outputs["root"] / "cases", copy)
    with open(copy / "table2.md", "a") as fh:
        fh.write("\nedited by hand\n")
    html = build_report(copy, tmp_path / "r.html").path.read_text()
    assert "table2.md has changed since the study wrote it" in html
    assert "has changed since" not in outputs["html"]


def test_find_outputs_one_section_per_folder(outputs):
    kinds = [(k, p.relative_to(outputs["root"]).as_posix()) for k, p in find_outputs(outputs["root"])]
    assert kinds == [("campaign", "campaign/tiny"), ("study", "cases"), ("contest", "contest"), ("tables", "other"),
                     ("study", "paper"), ("study", "sensing"), ("study", "vehicle")]
    assert find_outputs(outputs["root"] / "paper") == [("study", outputs["root"] / "paper")]


def test_cli_writes_the_default_file_and_bad_folders_exit_2(outputs, tmp_path, capsys):
    folder = tmp_path / "paper"
    shutil.copytree(outputs["root"] / "paper", folder)
    assert main(["report", str(folder)]) == 0
    assert (folder / "report.html").is_file() and f"wrote {folder / 'report.html'}" in capsys.readouterr().out
    assert main(["report", str(folder), "--output", str(tmp_path / "x" / "r.html")]) == 0
    assert (tmp_path / "x" / "r.html").is_file()

    assert main(["report", str(tmp_path / "nowhere")]) == 2
    assert capsys.readouterr().err == f"error: {tmp_path / 'nowhere'}: no such folder\n"
    empty = tmp_path / "empty"
    (empty / "sub").mkdir(parents=True)
    (empty / "sub" / "notes.txt").write_text("nothing a report reads\n")
    assert main(["report", str(empty)]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: {empty}: holds no tiltri outputs") and "manifest.json" in err
    assert not (empty / "report.html").exists()
    (folder / "series" / "rastc.parquet").unlink()
    assert main(["report", str(folder)]) == 2
    assert "rastc.parquet: missing (the manifest lists it)" in capsys.readouterr().err
    (folder / "manifest.json").write_text('{"study": "paper", "runs": [')
    assert main(["report", str(folder)]) == 2
    assert "manifest.json: is not valid JSON" in capsys.readouterr().err


# --- in a real browser ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def browser():
    if not (CHROMIUM.is_file() and CHROMEDRIVER.is_file()):
        if os.environ.get("CI"):
            pytest.fail("Debian's chromium and chromium-driver are missing: `make browser` installs them")
        pytest.skip("needs /usr/bin/chromium and /usr/bin/chromedriver (`make browser`)")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    opts = webdriver.ChromeOptions()
    opts.binary_location = str(CHROMIUM)  # with the driver's path too: Selenium Manager is never asked
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu",
                "--window-size=1280,1000", "--hide-scrollbars"):
        opts.add_argument(arg)
    opts.set_capability("goog:loggingPrefs", {"browser": "ALL", "performance": "ALL"})
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=opts)
    driver.set_page_load_timeout(120)
    yield driver
    driver.quit()


def test_the_page_in_chromium(outputs, browser):
    from PIL import Image
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    url = outputs["report"].path.resolve().as_uri()
    browser.get(url)
    figures = browser.find_elements(By.CSS_SELECTOR, "div.figure")
    assert len(figures) == outputs["report"].figures == 14
    WebDriverWait(browser, 60).until(
        lambda d: all(f.find_elements(By.CSS_SELECTOR, ".main-svg") for f in figures))

    severe = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
    assert severe == [], severe

    requested = []
    for entry in browser.get_log("performance"):
        msg = json.loads(entry["message"])["message"]
        if msg["method"] == "Network.requestWillBeSent":
            requested.append(msg["params"]["request"]["url"])
    assert url in requested
    assert all(u == url or u.startswith("data:") for u in requested), [u[:80] for u in requested]

    specs = _figure_specs(outputs["html"])
    for fig, spec in zip(figures, specs, strict=True):
        drawn = fig.find_elements(By.CSS_SELECTOR, ".scatterlayer .trace")
        assert len(drawn) == len(spec["data"]), fig.get_attribute("data-title")
        browser.execute_script("arguments[0].scrollIntoView(true);", fig)
        img = Image.open(io.BytesIO(fig.screenshot_as_png)).convert("RGB")
        pixels = np.asarray(img).reshape(-1, 3)
        colours, counts = np.unique(pixels, axis=0, return_counts=True)
        assert img.width > 600 and img.height > 250, (fig.get_attribute("data-title"), img.size)
        assert len(colours) > 1 and counts.max() < 0.99 * len(pixels), fig.get_attribute("data-title")
        coloured = np.ptp(pixels.astype(int), axis=1) > 60  # saturated pixels: curves, not text or grid
        assert coloured.sum() >= 50, fig.get_attribute("data-title")
