"""Reproduction of the reference paper's Figs. 2-11 from the scene files in campaigns/paper.

Each figure scene is a TOML file:

    [figure]  kind = "history" | "spectrum" | "shapes" | "sweep", title
    [beam]    length, E, I, rho, hub_radius          (optional; default: paper Table 1),
              or a span-varying blade as in a campaign scene (:mod:`bladestrike.scene`)
    [model]   every key of a campaign scene's [model] (modes, direction, impact and its
              parameters, damping, peak_rtol, linear_limit, recontact...), parsed by
              :func:`bladestrike.scene.parsing.parse_model` and honoured by every strike
    [strike]  time, omega, location, mass, restitution, window  (all but the swept one)
    [sweep]   parameter, and either values = [...] or low, high, count, spacing = "linear"|"log"
    [plot]    history: t_end, samples; shapes: shape_times, samples;
              spectrum: ratio; sweep: outputs

:func:`reproduce` validates every scene and computes every table before it writes
anything; each table (CSV) and picture (PNG) is then written atomically.
"""

import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import validation
from ..atomic import atomic_path
from ..model.beam import Beam
from ..model.rotating import rotating_solution
from ..outputs import COLUMNS
from ..scene.parsing import Model, parse_beam, parse_model
from ..scene.shipped import shipped_scene
from ..strikes.single import strike

KINDS = ("history", "spectrum", "shapes", "sweep")
SWEEP_PARAMETERS = ("omega", "location", "mass", "restitution")
SWEEP_OUTPUTS = ("beam_velocity", "particle_velocity", "impulse", "energy",
                 "max_tip_deflection", "max_root_moment")
_STRIKE_KEYS = ("time", "omega", "location", "mass", "restitution", "window")
#: The [plot] keys of each kind of figure and their defaults.
_PLOT_DEFAULTS = {"history": {"t_end": 10.0, "samples": 2001},
                  "shapes": {"shape_times": [1.001, 3.0], "samples": 201},
                  "spectrum": {"ratio": False}, "sweep": {"outputs": ["max_tip_deflection"]}}
_PLOT_KEYS = {kind: tuple(keys) for kind, keys in _PLOT_DEFAULTS.items()}
#: Most samples of a history or a shape, and most values of a sweep.
MAX_SAMPLES = 100_000
MAX_SWEEP = 10_000
_LABELS = {"omega": ("hub speed", "rad/s"), "location": ("impact location a", "m"),
           "mass": ("particle mass m", "kg"), "restitution": ("coefficient of restitution e", "1")}

#: The paper's scene files, shipped with the package (campaigns/paper in a checkout).
SCENES_DIR = shipped_scene("paper")


@dataclass(frozen=True)
class FigureScene:
    """A validated figure scene (see the module docstring)."""

    name: str
    kind: str
    title: str
    beam: Beam
    model: Model
    strike: dict
    parameter: str
    values: np.ndarray
    plot: dict = field(default_factory=dict)

    def strikes(self):
        """Yield (sweep value, StrikeResult) for every value of the sweep, each computed
        with every option of the scene's [model] (impact model, damping, ...)."""
        for v in self.values:
            p = dict(self.strike, **{self.parameter: float(v)})
            sol = rotating_solution(self.beam, self.model.modes, p["omega"],
                                    self.model.direction)
            yield float(v), strike(sol, p["location"], p["mass"], p["restitution"],
                                   time=p["time"], window=p["window"], options=self.model)


def load_figure_scene(path):
    """Read and validate a figure scene file.

    Raises
    ------
    ValueError
        Naming the file and the offending key.
    """
    path = Path(path)
    try:
        with open(path, "rb") as f:
            doc = tomllib.load(f)
        return _parse(path.stem, doc, path.parent)
    except (tomllib.TOMLDecodeError, ValueError) as exc:
        raise ValueError(f"{path}: {exc}") from None


def _parse(name, doc, base=None):
    validation.known_keys("scene", doc, ("figure", "beam", "model", "strike", "sweep", "plot"))
    fig = validation.known_keys("[figure]", doc.get("figure", {}), ("kind", "title"))
    kind = validation.choice("[figure].kind", fig.get("kind"), KINDS)
    title = fig.get("title", name)
    if not isinstance(title, str):
        raise ValueError(f"[figure].title must be a string, got {title!r}")
    beam = parse_beam(doc.get("beam", {}), base)
    model = parse_model(doc.get("model", {}))
    if kind == "spectrum" and model.recontact is not None:
        raise ValueError("[model].recontact must be false in a spectrum figure: a re-contact "
                         "sequence is not one free response, so it has no modal energies")
    strike_t = validation.known_keys("[strike]", doc.get("strike", {}), _STRIKE_KEYS)
    sweep = validation.known_keys("[sweep]", doc.get("sweep", {}),
                                  ("parameter", "values", "low", "high", "count", "spacing"))
    parameter = validation.choice("[sweep].parameter", sweep.get("parameter"), SWEEP_PARAMETERS)
    values = _sweep_values(sweep)
    params = {"time": validation.DEFAULT_TIME, "window": validation.DEFAULT_WINDOW, **strike_t}
    missing = [k for k in SWEEP_PARAMETERS if k != parameter and k not in params]
    if missing:
        raise ValueError(f"[strike].{missing[0]} is required (it is not swept)")
    if parameter in strike_t:
        raise ValueError(f"[strike].{parameter} is also the swept parameter; give it once")
    plot = _plot(kind, validation.known_keys("[plot]", doc.get("plot", {}), _PLOT_KEYS[kind]))
    # Validate every strike of the sweep now, before anything is computed or written.
    for v in values:
        p = dict(params, **{parameter: float(v)})
        omega = validation.hub_speed(p["omega"], beam.time_scale, "[strike].omega")
        validation.in_range("[strike].location", p["location"], 0.0, beam.length, "m")
        validation.mass("[strike].mass", p["mass"], beam, model.impact.max_mass_ratio)
        validation.in_range("[strike].restitution", p["restitution"],
                            model.impact.min_restitution, 1.0)
        validation.non_negative("[strike].time", p["time"], "s")
        with validation.section("[strike].omega"):
            sol = rotating_solution(beam, model.modes, omega, model.direction)
        fastest = float(sol.frequencies[-1])
        validation.window(p["window"], fastest, model.modes, "[strike].window")
        # The responses drawn after the strike obey the window's limit too.
        ends = {"t_end": [plot["t_end"]] if "t_end" in plot else [],
                "shape_times": plot.get("shape_times", [])}
        for key, times in ends.items():
            for t in times:
                if t > p["time"]:
                    validation.window(t - p["time"], fastest, model.modes,
                                      f"[plot].{key} - [strike].time")
    params = {k: float(v) for k, v in params.items()}
    return FigureScene(name, kind, title, beam, model, params, parameter, values, plot)


def _plot(kind, table):
    # The [plot] table of a figure of this kind, validated, with its defaults filled in.
    plot = {**_PLOT_DEFAULTS[kind], **table}
    if "t_end" in table:
        plot["t_end"] = validation.positive("[plot].t_end", plot["t_end"], "s")
    if "samples" in table:
        plot["samples"] = validation.integer("[plot].samples", plot["samples"], 2, MAX_SAMPLES)
    if "shape_times" in table:
        times = plot["shape_times"]
        if not isinstance(times, list) or not 1 <= len(times) <= 10:
            raise ValueError(f"[plot].shape_times must be a list of 1 to 10 times [s], got "
                             f"{times!r}")
        plot["shape_times"] = [validation.non_negative("[plot].shape_times", t, "s")
                               for t in times]
    if "ratio" in table:
        validation.flag("[plot].ratio", plot["ratio"])
    if "outputs" in table:
        outs = plot["outputs"]
        if not isinstance(outs, list) or not 1 <= len(outs) <= 2:
            raise ValueError("[plot].outputs must be a list of one or two output names")
        for o in outs:
            validation.choice("[plot].outputs", o, SWEEP_OUTPUTS)
    return plot


def _sweep_values(sweep):
    if "values" in sweep:
        if set(sweep) & {"low", "high", "count", "spacing"}:
            raise ValueError("[sweep] takes either values or low/high/count, not both")
        values = sweep["values"]
        if not isinstance(values, list) or not 1 <= len(values) <= MAX_SWEEP:
            raise ValueError(f"[sweep].values must be a list of 1 to {MAX_SWEEP} numbers, got "
                             f"{values!r}")
        values = np.array([validation.finite("[sweep].values", v) for v in values])
    else:
        low = validation.finite("[sweep].low", sweep.get("low", math.nan))
        high = validation.finite("[sweep].high", sweep.get("high", math.nan))
        count = validation.integer("[sweep].count", sweep.get("count", 51), 2, MAX_SWEEP)
        spacing = validation.choice("[sweep].spacing", sweep.get("spacing", "linear"),
                                    ("linear", "log"))
        if spacing == "log":
            validation.positive("[sweep].low", low)
            values = np.geomspace(low, high, count)
        else:
            values = np.linspace(low, high, count)
    if values.ndim != 1 or values.size == 0:
        raise ValueError("[sweep].values must be a non-empty list of numbers")
    return values


def compute_table(scene):
    """The figure's data as a pandas DataFrame (long format, SI units)."""
    import pandas as pd

    par = scene.parameter
    rows = []
    for v, r in scene.strikes():
        if scene.kind == "history":
            t = np.linspace(0.0, scene.plot["t_end"], scene.plot["samples"])
            rows.append(pd.DataFrame({par: v, "time": t, "tip_deflection": r.tip_deflection(t)}))
        elif scene.kind == "spectrum":
            e = r.modal_energy()
            total = e.sum()          # 0 when nothing struck the beam: then no share either
            ratio = e / total if total > 0.0 else np.zeros_like(e)
            rows.append(pd.DataFrame({par: v, "mode": np.arange(1, e.size + 1),
                                      "frequency_hz": r.solution.frequencies_hz, "energy": e,
                                      "energy_ratio": ratio}))
        elif scene.kind == "shapes":
            x = np.linspace(0.0, scene.beam.length, scene.plot["samples"])
            for t in scene.plot["shape_times"]:
                rows.append(pd.DataFrame({par: v, "time": float(t), "x": x,
                                          "deflection": r.shape(x, t)}))
        else:
            rows.append(pd.DataFrame({par: [v], **{o: [getattr(r, o)] for o in SWEEP_OUTPUTS}}))
    return pd.concat(rows, ignore_index=True)


def _label(name):
    col = COLUMNS.get(name)
    if name in _LABELS:
        text, unit = _LABELS[name]
    else:
        text, unit = name.replace("_", " "), col.unit if col else ""
    return f"{text} [{unit}]"


def plot_table(scene, table, path):
    """Draw the figure of ``table`` into the PNG file ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    par = scene.parameter
    unit = _LABELS[par][1]
    styles = ["-", ":", "-."]
    if scene.kind == "shapes":
        times = sorted(table["time"].unique())
        fig, axes = plt.subplots(1, len(times), figsize=(6.5 * len(times), 4.8), squeeze=False)
        for ax, t in zip(axes[0], times):
            for i, (v, g) in enumerate(table[table["time"] == t].groupby(par)):
                ax.plot(g["x"], g["deflection"], styles[i % 3], label=f"{par} = {v:g} {unit}")
            ax.set_title(f"t = {t:g} s")
            ax.set_xlabel("position x [m]")
            ax.set_ylabel("deflection u2 [m]")
            ax.grid(alpha=0.3)
            ax.legend()
    else:
        fig, ax = plt.subplots(figsize=(7, 4.2))
        if scene.kind == "history":
            for i, (v, g) in enumerate(table.groupby(par)):
                ax.plot(g["time"], g["tip_deflection"], styles[i % 3], lw=1,
                        label=f"{par} = {v:g} {unit}")
            ax.set_xlabel("time t [s]")
            ax.set_ylabel("tip deflection u2(L, t) [m]")
            ax.legend()
        elif scene.kind == "spectrum":
            y = "energy_ratio" if scene.plot["ratio"] else "energy"
            markers = ["o", "s", "^"]
            for i, (v, g) in enumerate(table.groupby(par)):
                ax.vlines(g["frequency_hz"], 0, g[y], colors=f"C{i}", lw=1.5)
                ax.plot(g["frequency_hz"], g[y], markers[i % 3], color=f"C{i}",
                        label=f"{par} = {v:g} {unit}")
            ax.set_xlabel("rotating natural frequency [Hz]")
            ax.set_ylabel("energy share of the mode [1]" if y == "energy_ratio"
                          else "energy of the mode [J]")
            ax.set_ylim(bottom=0)
            ax.legend()
        else:
            outs = scene.plot["outputs"]
            ax.plot(table[par], table[outs[0]], "-", color="C0", label=_label(outs[0]))
            ax.set_ylabel(_label(outs[0]), color="C0")
            if par == "mass" and outs[0] == "particle_velocity":
                s = scene.strike
                limit = ((1 + s["restitution"]) * s["omega"]
                         * (scene.beam.hub_radius + s["location"]))
                ax.axhline(limit, color="k", ls="--", lw=0.8,
                           label=f"m -> 0 limit (eq. 17): {limit:g} m/s")
                ax.legend()
            if len(outs) == 2:
                ax2 = ax.twinx()
                ax2.plot(table[par], table[outs[1]], ":o", color="C1", lw=2, markevery=5,
                         label=_label(outs[1]))
                ax2.set_ylabel(_label(outs[1]), color="C1")
                lines = ax.get_lines() + ax2.get_lines()
                ax.legend(lines, [ln.get_label() for ln in lines], loc="upper left")
            if par == "mass":
                ax.set_xscale("log")
            ax.set_xlabel(_label(par))
        ax.grid(alpha=0.3)
    fig.suptitle(f"{scene.title}\n({scene.model.modes} modes, {scene.model.direction}, "
                 f"{_fixed_text(scene)})", fontsize=9)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)


def _fixed_text(scene):
    units = {"time": "s", "omega": "rad/s", "location": "m", "mass": "kg", "restitution": "",
             "window": "s"}
    short = {"time": "t_I", "omega": "omega", "location": "a", "mass": "m", "restitution": "e",
             "window": "window"}
    return ", ".join(f"{short[k]} = {v:g} {units[k]}".strip() for k, v in scene.strike.items()
                     if k != scene.parameter)


def key_numbers(beam=None, modes=validation.DEFAULT_MODES):
    """Headline numbers of the paper's case (chordwise, 7 modes unless told).

    Returns a dict: rotating frequencies [Hz] at omega = 1, 5, 10 rad/s; and, for
    a = 5 m, t_I = 1 s, omega = 5 rad/s, 5 s window, the particle velocity [m/s] and
    maximum tip deflection [m] against mass (e = 1) and against e (m = 0.1 kg).
    """
    beam = beam or Beam()
    out = {"frequencies_hz": {}}
    for w in (1.0, 5.0, 10.0):
        out["frequencies_hz"][f"{w:g}"] = rotating_solution(beam, modes, w).frequencies_hz.tolist()
    sol = rotating_solution(beam, modes, 5.0)
    out["vs_mass"] = [{"mass": m, **_pair(strike(sol, 5.0, m, 1.0))}
                      for m in (0.001, 0.01, 0.1, 1.0, 10.0, 100.0)]
    out["vs_restitution"] = [{"restitution": e, **_pair(strike(sol, 5.0, 0.1, e))}
                             for e in (0.0, 0.25, 0.5, 0.75, 1.0)]
    return out


def _pair(r):
    return {"particle_velocity": r.particle_velocity, "max_tip_deflection": r.max_tip_deflection}


def reproduce(out_dir, scenes_dir=None):
    """Write the tables and pictures of every figure scene in ``scenes_dir`` to ``out_dir``.

    Returns
    -------
    list of Path
        The files written.
    """
    scenes_dir = Path(scenes_dir) if scenes_dir is not None else SCENES_DIR
    if not scenes_dir.is_dir():
        raise ValueError(f"scenes directory {scenes_dir} does not exist; pass --scenes DIR "
                         f"(the campaigns/paper folder of a bladestrike checkout)")
    files = sorted(scenes_dir.glob("*.toml"))
    if not files:
        raise ValueError(f"no figure scenes (*.toml) in {scenes_dir}")
    scenes = [load_figure_scene(f) for f in files]
    tables = [compute_table(s) for s in scenes]
    numbers = key_numbers()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for scene, table in zip(scenes, tables):
        csv = out_dir / f"{scene.name}.csv"
        with atomic_path(csv) as tmp:
            table.to_csv(tmp, index=False, float_format="%.10g")
        png = out_dir / f"{scene.name}.png"
        plot_table(scene, table, png)
        written += [csv, png]
    path = out_dir / "key_numbers.json"
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(numbers, indent=2) + "\n")
    written.append(path)
    return written
