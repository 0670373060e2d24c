"""The campaign report (bladestrike report) and the figure it shares with summary --plot:
the page's tables read back equal to summary's JSON, the drawn bands equal to Wilson
intervals from scipy's binomtest and to Student t intervals over the scrambles computed
here, the page self-contained and rendered by headless Chromium, bad input refused."""

import html
import json
import re
import shutil
import subprocess
from datetime import datetime
from html.parser import HTMLParser

import numpy as np
import pytest
from scipy import stats

from bladestrike.campaign import campaign_provenance, read_campaign, run_campaign
from bladestrike.commands.cli import main
from bladestrike.risk.figures import campaign_figure
from bladestrike.risk.scan import TAIL
from bladestrike.risk.sensitivity import scene_sensitivity
from bladestrike.risk.summary import campaign_summary, load_summary
from bladestrike.scene.parsing import parse_scene
from bladestrike.scene.sampling import BLOCK

SCENE = """
[model]
modes = 3
[rotor]
omega = 5.0
[window]
duration = 0.3
[strikes]
count = {count}
seed = 23
sampler = "{sampler}"
time = 0.0
location = {{ dist = "uniform", low = 0.5, high = 5.0 }}
mass = {{ dist = "lognormal", median = 0.1, sigma = 0.5 }}
restitution = {{ dist = "uniform", low = 0.0, high = 1.0 }}
[outputs]
columns = ["impulse", "max_tip_deflection", "linear_validity_exceeded"]
"""
THRESHOLDS = ["max_tip_deflection=0.3", "impulse=4"]


@pytest.fixture(scope="module")
def campaigns(tmp_path_factory):
    # A random campaign, and a Sobol' one of 3 complete blocks and a partial one.
    root = tmp_path_factory.mktemp("report")
    dirs = {}
    for sampler, count in (("random", 4000), ("sobol", 3 * BLOCK + 100)):
        dirs[sampler] = root / sampler
        run_campaign(parse_scene(SCENE.format(count=count, sampler=sampler)), dirs[sampler],
                     chunk_size=5000)
    s = scene_sensitivity(parse_scene(SCENE.format(count=10, sampler="random")),
                          "max_tip_deflection", samples=64, bootstrap=100)
    (root / "sens.json").write_text(json.dumps(s))
    return root, dirs, s


class Tables(HTMLParser):
    """Cells of every table of a page by its id: (text, data-value or None) per cell."""

    def __init__(self):
        super().__init__()
        self.tables, self.table, self.cell, self.refs = {}, None, None, []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.refs += [v for k, v in attrs if k in ("src", "href")]
        if tag == "table":
            self.table = self.tables.setdefault(a["id"], [])
        elif tag == "tr" and self.table is not None:
            self.table.append([])
        elif tag in ("td", "th") and self.table is not None:
            self.cell = ["", a.get("data-value")]

    def handle_data(self, data):
        if self.cell is not None:
            self.cell[0] += data

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self.cell is not None:
            self.table[-1].append(tuple(self.cell))
            self.cell = None
        elif tag == "table":
            self.table = None


def _report(tmp_path, directory, *extra):
    page = tmp_path / "report.html"
    assert main(["report", str(directory), "--out", str(page), *extra]) == 0
    parser = Tables()
    parser.feed(page.read_text())
    return page, parser


def _values(row):
    return [float(v) for _, v in row[1:] if v is not None]


@pytest.mark.parametrize("sampler", ["random", "sobol"])
def test_report_tables_are_the_summary_json(campaigns, tmp_path, capsys, sampler):
    root, dirs, _ = campaigns
    flags = [x for t in THRESHOLDS for x in ("--threshold", t)]
    page, parsed = _report(tmp_path, dirs[sampler], *flags, "--sensitivity",
                           str(root / "sens.json"))
    capsys.readouterr()
    assert main(["summary", str(dirs[sampler]), *flags, "--json"]) == 0
    s = json.loads(capsys.readouterr().out)
    keys = ["count", "mean", "std", "q1", "q5", "q50", "q95", "q99", "q99.9"]
    rows = {r[0][0]: r for r in parsed.tables["summary"][1:]}
    assert list(rows) == ["impulse", "max_tip_deflection"]
    for c, row in rows.items():
        assert row[1][0] == s["columns"][c]["unit"]
        assert _values(row) == [s["columns"][c][k] for k in keys]      # exactly
    for row, t in zip(parsed.tables["thresholds"][1:], s["thresholds"], strict=True):
        assert row[0][0] == t["column"]
        assert _values(row) == [t[k] for k in ("value", "exceedances", "probability",
                                               "std_error", "ci95_low", "ci95_high")]
    (flag,) = parsed.tables["flags"][1:]
    f = s["columns"]["linear_validity_exceeded"]
    assert _values(flag) == [f[k] for k in ("true", "count", "fraction", "ci95_low",
                                            "ci95_high")]
    (sens,) = [v for k, v in parsed.tables.items() if k.startswith("sensitivity")]
    ref = json.loads((root / "sens.json").read_text())["inputs"]
    assert {r[0][0]: _values(r) for r in sens[1:]} == {
        k: [v["first_order"], *v["first_order_ci"], v["total"], *v["total_ci"]]
        for k, v in ref.items()}
    prov = {r[0][0]: r[1][0] for r in parsed.tables["provenance"]}
    manifest = campaign_provenance(dirs[sampler])["manifest"]
    assert prov["sampler"] == sampler and prov["seed"] == "23"
    assert prov["scene SHA-256"] == manifest["scene_sha256"]
    for key in ("started", "finished"):     # the manifest's UTC times, shown as stored
        assert prov[f"{key} (UTC)"] == manifest[key]
        assert datetime.fromisoformat(manifest[key]).utcoffset().total_seconds() == 0
    assert manifest["started"] <= manifest["finished"]
    scene = campaign_provenance(dirs[sampler])["metadata"]["scene"]
    assert f'sampler = "{sampler}"' in scene and html.escape(scene) in page.read_text()


def test_report_shows_probability_results_with_their_interval_kind(campaigns, tmp_path,
                                                                    capsys):
    # Two results of `bladestrike probability --json` on the campaign's scene: the table
    # holds each one's numbers exactly, its interval kind and replicates.
    root, dirs, _ = campaigns
    scene = tmp_path / "s.toml"
    scene.write_text(SCENE.format(count=10, sampler="random"))
    files = []
    for method in ("subset", "importance"):
        assert main(["probability", str(scene), "--event", "impulse>10", "--method", method,
                     "--target-cov", "0.3", "--json"]) == 0
        files.append(tmp_path / f"{method}.json")
        files[-1].write_text(capsys.readouterr().out)
    page, parsed = _report(tmp_path, dirs["random"],
                           *[x for f in files for x in ("--probability", str(f))])
    rows = parsed.tables["probability"][1:]
    for row, f in zip(rows, files, strict=True):
        r = json.loads(f.read_text())
        assert [c[0] for c in row[:2]] == [r["event"], r["method"]]
        assert [float(c[1]) for c in row[2:6]] == [r[k] for k in ("probability", "cov",
                                                                  "ci95_low", "ci95_high")]
        assert row[6][0] == r["interval"] and int(row[7][1]) == r["replicates"]
    assert [r[6][0] for r in rows] == ["replicate-t", "normal"]
    assert "Stein" in page.read_text()
    bad = tmp_path / "bad.json"
    bad.write_text('{"probability": 1e-3}')
    assert main(["report", str(dirs["random"]), "--out", str(tmp_path / "x.html"),
                 "--probability", str(bad)]) == 2
    assert "--probability" in capsys.readouterr().err
    assert not (tmp_path / "x.html").exists()


def test_report_is_one_self_contained_file(campaigns, tmp_path):
    root, dirs, _ = campaigns
    page, parsed = _report(tmp_path, dirs["random"], "--sensitivity", str(root / "sens.json"))
    assert [p.name for p in tmp_path.iterdir()] == ["report.html"]      # nothing beside it
    assert len(parsed.refs) == 2 and all(r.startswith("data:image/png;base64,")
                                         for r in parsed.refs)
    text = re.sub(r"data:image/png;base64,[A-Za-z0-9+/=]+", "", page.read_text())
    assert not re.search(r"(?i)(https?:|//[a-z]|url\(|<script|<link|<iframe)", text)


def _band(ax):
    # (x, low, high) of the band fill_between drew: its path is (x0, high0), the lower
    # edge forwards, (x_last, high_last), the upper edge backwards, and (x0, high0) again.
    (poly,) = [c for c in ax.collections if c.get_label().startswith("95 %")]
    v = poly.get_paths()[0].vertices
    n = (len(v) - 3) // 2
    low, high = v[1:n + 1], v[n + 2:2 * n + 2][::-1]
    assert np.array_equal(low[:, 0], high[:, 0])
    return low[:, 0], low[:, 1], high[:, 1]


def test_the_drawn_band_is_the_wilson_interval_and_the_marker_the_summary(campaigns):
    _, dirs, _ = campaigns
    df = read_campaign(dirs["random"])
    s = campaign_summary(dirs["random"], ["max_tip_deflection=0.3"])
    scan, parsed, _ = load_summary(dirs["random"], ["max_tip_deflection=0.3"], figure=True)
    fig = campaign_figure(scan, parsed)
    assert len(fig.axes) == 4      # a row of two per floating-point column
    ax = fig.axes[3]
    assert ax.get_yscale() == "log"
    x, lo, hi = _band(ax)
    data = df["max_tip_deflection"].to_numpy()
    # The points run from the lowest values to the last one below the maximum (P > 0),
    # and among the TAIL largest values they are those values themselves.
    ordered = np.unique(data)
    assert x[0] <= np.quantile(data, 0.01) and x[-1] == ordered[-2]
    assert np.isin(x[x >= ordered[-TAIL]], ordered[-TAIL:]).all()
    assert np.all(np.diff(x) > 0) and x.size >= 300
    for i in np.linspace(0, x.size - 1, 25).astype(int):
        k = int((data > x[i]).sum())
        ci = stats.binomtest(k, data.size).proportion_ci(method="wilson")
        assert (lo[i], hi[i]) == (ci.low, ci.high)
    (marker,) = ax.containers                                   # the threshold's error bar
    (segment,) = marker.lines[2][0].get_segments()
    t = s["thresholds"][0]
    assert segment[:, 0].tolist() == [0.3, 0.3]
    assert segment[:, 1].tolist() == pytest.approx([t["ci95_low"], t["ci95_high"]],
                                                   rel=4 * np.finfo(float).eps)


def test_under_sobol_the_band_is_the_t_interval_over_the_scrambles(campaigns):
    _, dirs, _ = campaigns
    df = read_campaign(dirs["sobol"])
    block = df["strike_id"].to_numpy() // BLOCK
    blocks = [np.flatnonzero(block == b) for b in np.unique(block)
              if np.count_nonzero(block == b) == BLOCK]
    assert len(blocks) == 3
    fig = campaign_figure(load_summary(dirs["sobol"], figure=True)[0])
    x, lo, hi = _band(fig.axes[1])
    data = df["impulse"].to_numpy()
    for i in np.linspace(0, x.size - 1, 25).astype(int):
        est = [(data[b] > x[i]).mean() for b in blocks]
        mean, sem = np.mean(est), stats.sem(est)
        ref = stats.t.interval(0.95, len(est) - 1, loc=mean, scale=sem) if sem > 0 \
            else (mean, mean)
        assert lo[i] == pytest.approx(max(ref[0], 1e-300), rel=1e-12, abs=1e-15)
        assert hi[i] == pytest.approx(min(ref[1], 1.0), rel=1e-12, abs=1e-15)


@pytest.mark.skipif(shutil.which("chromium") is None,
                    reason="headless Chromium (Debian package chromium) is not installed")
def test_the_report_renders_in_headless_chromium(campaigns, tmp_path):
    import matplotlib.image

    root, dirs, _ = campaigns
    page, _ = _report(tmp_path, dirs["random"], "--threshold", THRESHOLDS[0],
                      "--sensitivity", str(root / "sens.json"))
    shot = tmp_path / "shot.png"
    done = subprocess.run(["chromium", "--headless", "--no-sandbox", "--disable-gpu",
                           "--hide-scrollbars", "--window-size=1200,2600",
                           f"--screenshot={shot}", page.as_uri()],
                          capture_output=True, text=True, timeout=120)
    assert shot.exists(), done.stderr
    img = matplotlib.image.imread(shot)
    assert img.shape[:2] == (2600, 1200)
    # Drawn, not blank: dark text on most bands of the page, and colour (the figures).
    ink = (img[..., :3].mean(axis=2) < 0.5).reshape(26, 100, 1200).any(axis=(1, 2))
    assert ink.mean() > 0.5
    assert (np.ptp(img[..., :3], axis=2) > 0.3).any()


@pytest.mark.parametrize("case", ["missing", "empty", "probability", "file"])
def test_report_of_what_is_not_a_campaign_exit_2(campaigns, tmp_path, capsys, case):
    _, dirs, _ = campaigns
    target = {"missing": tmp_path / "nosuch", "empty": tmp_path / "empty",
              "probability": tmp_path / "prob", "file": tmp_path / "f.txt"}[case]
    if case == "empty":
        target.mkdir()
    elif case == "probability":
        target.mkdir()
        (target / "_probability.json").write_text("{}")
    elif case == "file":
        target.write_text("x")
    page = tmp_path / "out" / "r.html"
    page.parent.mkdir()
    assert main(["report", str(target), "--out", str(page)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.startswith("bladestrike: error: dir ") and "Traceback" not in err
    assert ("does not exist" if case == "missing" else "not a campaign directory") in err
    assert list(page.parent.iterdir()) == []


def test_report_bad_options_exit_2_and_write_nothing(campaigns, tmp_path, capsys):
    _, dirs, _ = campaigns
    bad = tmp_path / "bad.json"
    bad.write_text('{"output": "impulse"}')
    out = tmp_path / "o"
    out.mkdir()
    page = out / "r.html"
    for extra, words in ((["--sensitivity", str(bad)], "--sensitivity"),
                         (["--sensitivity", str(tmp_path / "none.json")], "cannot read"),
                         (["--threshold", "nosuch=1"], "--threshold")):
        assert main(["report", str(dirs["random"]), "--out", str(page), *extra]) == 2
        assert words in capsys.readouterr().err
    assert main(["report", str(dirs["random"]), "--out", str(tmp_path / "no" / "r.html")]) == 2
    assert "--out" in capsys.readouterr().err
    assert main(["report", str(dirs["random"]), "--out", str(out)]) == 2
    assert "is a directory" in capsys.readouterr().err
    assert list(out.iterdir()) == []


def test_summary_plot_is_the_grid_of_the_report(campaigns, tmp_path, capsys):
    import matplotlib.image

    _, dirs, _ = campaigns
    png = tmp_path / "s.png"
    assert main(["summary", str(dirs["random"]), "--plot", str(png)]) == 0
    capsys.readouterr()
    img = matplotlib.image.imread(png)
    assert img.shape[1] == 1100 and img.shape[0] == int(100 * (3.1 * 2 + 0.5))  # 2 rows
    assert [p.name for p in tmp_path.iterdir()] == ["s.png"]
