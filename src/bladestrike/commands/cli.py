"""The ``bladestrike`` command line (docs/cli.md).

Subcommands: ``modes``, ``strike``, ``run``, ``summary``, ``sensitivity``,
``probability``, ``report``, ``paper``, ``bench``, ``compile``. Bad input
is reported on stderr as ``bladestrike: error: ...`` naming the parameter and its range,
with exit status 2 and no traceback; heavy imports (pandas, matplotlib) are made only by
the commands that need them.
"""

import argparse
import contextlib
import json
import re
import sys
import warnings

import numpy as np

from .. import validation
from .._version import __version__
from ..model.beam import Beam
from ..strikes.mode_count import AUTO, DEFAULT_MODE_TOLERANCE, MAX_MODE_TOLERANCE
from ..validation import (
    DEFAULT_DAMPING,
    DEFAULT_DIRECTION,
    DEFAULT_IMPACT,
    DEFAULT_LINEAR_LIMIT,
    DEFAULT_MAX_CONTACTS,
    DEFAULT_MODES,
    DEFAULT_PARTICLE_VELOCITY,
    DEFAULT_PEAK_RTOL,
    DEFAULT_RECONTACT_ANGLE,
    DEFAULT_TIME,
    DEFAULT_WINDOW,
    SERIES_SAMPLES_PER_PERIOD,
)

EXIT_USAGE = 2
#: Most strikes timed per kernel row by ``bladestrike bench``.
MAX_BENCH_STRIKES = 10**7


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"bladestrike: error: {message}\n")


#: The uniform beam's flags (the Beam fields they set).
_BEAM_FLAGS = ("length", "E", "I", "rho", "hub_radius")


def _beam_flags(p, defaults=True):
    # ``defaults`` False: the flags default to None, filled from a --scene or the defaults
    # (_strike_setup), so that a flag given always overrides.
    g = p.add_argument_group("beam (defaults: the paper's Table 1)")
    d = Beam()

    def default(value):
        return value if defaults else None

    g.add_argument("--length", type=float, default=default(d.length),
                   help="beam length L [m] (> 0)")
    g.add_argument("--E", type=float, default=default(d.E), help="Young's modulus [Pa] (> 0)")
    g.add_argument("--I", type=float, default=default(d.I),
                   help="area moment of inertia [m^4] (> 0)")
    g.add_argument("--rho", type=float, default=default(d.rho),
                   help="mass per length [kg/m] (> 0)")
    g.add_argument("--hub-radius", type=float, default=default(d.hub_radius),
                   help="hub radius r [m]")
    g.add_argument("--direction", default=default(DEFAULT_DIRECTION),
                   choices=validation.DIRECTIONS,
                   help=f"bending direction (default {DEFAULT_DIRECTION}: in the plane of "
                        f"rotation)")
    g.add_argument("--modes", type=_modes_flag, default=default(DEFAULT_MODES),
                   help=f"number of modes, 1..{validation.MAX_MODES} (default {DEFAULT_MODES}, "
                        f"as the paper); strike: or auto, the smallest of 10, 20, 40, 80 at "
                        f"which its outputs converge to --mode-tolerance (not for the rigid "
                        f"restitution impact)")


def _modes_flag(text):
    # --modes: an integer, or "auto" (strike).
    if text == AUTO:
        return AUTO
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer or auto, got {text!r}") from None


@contextlib.contextmanager
def _warnings_to_stderr():
    # The block's warnings printed as "bladestrike: warning: ..." lines after it.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        yield
    for w in caught:
        print(f"bladestrike: warning: {w.message}", file=sys.stderr)


def _beam(args):
    return Beam(**{k: getattr(args, k) for k in _BEAM_FLAGS})


def build_parser():
    parser = _Parser(prog="bladestrike", description="Impact analysis of rotating beams "
                     "struck by a particle: closed-form modal response after a rigid "
                     "(restitution) or contact-spring impact.")
    parser.add_argument("--version", action="version", version=f"bladestrike {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    _add_modes(sub)
    _add_strike(sub)
    _add_run(sub)
    _add_summary(sub)
    _add_sensitivity(sub)
    _add_probability(sub)
    _add_report(sub)
    _add_paper(sub)
    _add_bench(sub)
    _add_compile(sub)
    return parser


def _add_modes(sub):
    p = sub.add_parser("modes", help="rotating natural frequencies at one or more hub speeds")
    p.add_argument("--omega", type=float, nargs="+", required=True, metavar="W",
                   help="hub speed(s) [rad/s] (>= 0)")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--plot", default=None, metavar="FILE.png",
                   help="also write a Campbell picture: the frequencies against hub speed "
                        "from 0 to the largest --omega, with the 1P, 2P, 3P lines")
    g = p.add_argument_group("span-varying blade (instead of the uniform beam flags)")
    g.add_argument("--scene", default=None, metavar="FILE",
                   help="the [beam] (a uniform beam or a blade) and the [model] modes and "
                        "direction of a scene file; --modes and --direction override them")
    g.add_argument("--elastodyn", default=None, metavar="FILE",
                   help="an OpenFAST ElastoDyn blade file (with --length and --hub-radius)")
    g.add_argument("--table", default=None, metavar="FILE.csv",
                   help="a blade table: span [m] or span_fraction, mass [kg/m], "
                        "EI_chordwise, EI_flapwise [N m^2] (with --length, --hub-radius)")
    _beam_flags(p)
    # None: not given (the scene's, or the uniform defaults of Table 1).
    p.set_defaults(func=_cmd_modes, length=None, E=None, I=None, rho=None, hub_radius=None,
                   modes=None, direction=None)


def _add_strike(sub):
    p = sub.add_parser("strike", help="one strike: impulse, energy and maxima of the response")
    p.add_argument("--scene", default=None, metavar="FILE.toml",
                   help="take the beam or blade, [model] and constant or profile [rotor].omega "
                        "of a scene file; the flags given override them")
    speed = p.add_mutually_exclusive_group()
    speed.add_argument("--omega", type=float, help="hub speed [rad/s] (>= 0)")
    speed.add_argument("--spin-up", type=float, nargs=2, metavar=("FINAL", "DURATION"),
                       help="hub spins up from rest to FINAL rad/s in DURATION s (Kane, Ryan "
                            "& Banerjee 1987); the beam is at rest at t = 0")
    speed.add_argument("--ramp", type=float, nargs="+", metavar="T W",
                       help="piecewise linear hub speed through the points T W [T W ...] "
                            "([s] [rad/s], first T = 0)")
    p.add_argument("--step-tol", type=float, default=None,
                   help="relative step tolerance of the changing-speed integrator "
                        f"(default {validation.DEFAULT_STEP_TOL:g})")
    p.add_argument("--location", type=float, required=True,
                   help="impact location a from the root [m], in [0, L]")
    p.add_argument("--mass", type=float, required=True, help="particle mass [kg] (> 0)")
    p.add_argument("--restitution", type=float, required=True,
                   help="coefficient of restitution e, in [0, 1]")
    p.add_argument("--time", type=float, default=DEFAULT_TIME,
                   help=f"strike time t_I [s] (default {DEFAULT_TIME:g})")
    p.add_argument("--window", type=float, default=None,
                   help=f"window after impact over which maxima are taken [s] (default: the "
                        f"--scene's [window].duration, else {DEFAULT_WINDOW:g}; its peak "
                        f"search may screen at most "
                        f"{validation.MAX_WINDOW_WORK:g} modes x grid intervals)")
    p.add_argument("--particle-velocity", type=float, default=DEFAULT_PARTICLE_VELOCITY,
                   help=f"particle velocity before impact along the bending direction [m/s] "
                        f"(default {DEFAULT_PARTICLE_VELOCITY:g}, as the paper)")
    low, high = validation.PEAK_RTOL_RANGE
    p.add_argument("--peak-rtol", type=float, default=None,
                   help=f"relative tolerance of the maxima, in [{low:g}, {high:g}] (default "
                        f"{DEFAULT_PEAK_RTOL:g})")
    p.add_argument("--impact", default=None, choices=validation.IMPACT_MODELS,
                   help=f"impact model: the paper's rigid impact, a contact spring and "
                        f"dashpot, or a soft-body force pulse (default {DEFAULT_IMPACT}; the "
                        f"last two converge in modes)")
    p.add_argument("--contact-stiffness", type=float, default=None,
                   help=f"contact spring k_c [N/m] of --impact contact (> 0, default "
                        f"{validation.DEFAULT_CONTACT_STIFFNESS:g})")
    p.add_argument("--pulse-shape", default=None, choices=validation.PULSE_SHAPES,
                   help=f"force pulse of --impact pulse (default {validation.DEFAULT_PULSE_SHAPE})")
    p.add_argument("--pulse-duration", type=float, default=None,
                   help="pulse duration [s] (> 0; default: the length of a substitute bird "
                        "of the given mass over the approach speed)")
    p.add_argument("--mode-tolerance", type=float, default=None,
                   help=f"relative tolerance of --modes auto, in (0, {MAX_MODE_TOLERANCE:g}] "
                        f"(default: the scene's, else {DEFAULT_MODE_TOLERANCE:g})")
    p.add_argument("--linear-limit", type=float, default=None,
                   help=f"warn when the max tip deflection exceeds this fraction of L, in "
                        f"(0, 1] (default {DEFAULT_LINEAR_LIMIT:g})")
    p.add_argument("--damping", type=float, nargs="+", default=None,
                   metavar="ZETA",
                   help=f"modal damping ratio of every mode, or one per mode, in [0, "
                        f"{validation.MAX_DAMPING:g}] (default {DEFAULT_DAMPING:g}, as the "
                        f"paper)")
    p.add_argument("--recontact", action="store_true",
                   help="follow the particle after the impact: re-contacts, and sticking "
                        "for small e (not with --impact pulse); JSON adds contacts and "
                        "contact_times")
    p.add_argument("--recontact-angle", type=float, default=None,
                   help="hub rotation [rad] after the first impact for which the particle "
                        f"is followed, in (0, pi/2] (default {DEFAULT_RECONTACT_ANGLE:g})")
    p.add_argument("--max-contacts", type=int, default=None,
                   help=f"most contacts followed, 1..{validation.MAX_CONTACTS} (default "
                        f"{DEFAULT_MAX_CONTACTS})")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--series", default=None, metavar="FILE.csv",
                   help="write t, tip deflection and root moment over the window, "
                        f"{SERIES_SAMPLES_PER_PERIOD} samples per period of the fastest mode")
    p.add_argument("--plot", default=None, metavar="FILE.png",
                   help="draw the tip deflection and root moment over the window, maxima "
                        "marked")
    _beam_flags(p, defaults=False)
    p.set_defaults(func=_cmd_strike)


def _add_run(sub):
    p = sub.add_parser("run", help="run a Monte Carlo strike campaign into a Parquet dataset")
    p.add_argument("scene", help="scene file (TOML)")
    p.add_argument("--out", required=True, help="output directory (a Parquet dataset)")
    p.add_argument("--strikes", type=int, default=None, help="number of strikes (default: scene)")
    p.add_argument("--seed", type=int, default=None, help="random seed (default: scene)")
    p.add_argument("--chunk-size", type=int, default=None,
                   help="strikes per chunk file (default 65536, or the existing run's on resume)")
    p.add_argument("--resume", action="store_true",
                   help="continue an interrupted run in --out: keep its complete chunks")
    p.add_argument("--quiet", action="store_true", help="no progress display")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="run the chunks on a Dask cluster: a scheduler address "
                        "(tcp://host:8786), or local[:N] for a LocalCluster of N workers "
                        "(needs pip install -e \".[distributed]\")")
    p.add_argument("--worker-threads", type=int, default=1,
                   help="numba threads per Dask worker (default 1: one worker per core)")
    p.set_defaults(func=_cmd_run)


def _reader_scheduler_flag(p):
    # summary's and report's --scheduler: the workers read the campaign's files.
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="read the campaign's files on a Dask cluster (same numbers): a "
                        "scheduler address or local[:N]")


def _add_summary(sub):
    p = sub.add_parser("summary", help="statistics and exceedance probabilities of a campaign")
    p.add_argument("dir", help="campaign directory written by `bladestrike run`")
    p.add_argument("--threshold", action="append", default=[], metavar="COLUMN=VALUE",
                   help="exceedance probability P(COLUMN > VALUE); may be repeated")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--plot", default=None, metavar="FILE.png",
                   help="write histograms and exceedance curves to FILE.png")
    _reader_scheduler_flag(p)
    p.set_defaults(func=_cmd_summary)


def _add_report(sub):
    p = sub.add_parser("report", help="a campaign as one self-contained HTML page: "
                                      "provenance, summary, exceedance curves, sensitivity")
    p.add_argument("dir", help="campaign directory written by `bladestrike run`")
    p.add_argument("--out", required=True, metavar="FILE.html",
                   help="the HTML file to write (its directory must exist)")
    p.add_argument("--threshold", action="append", default=[], metavar="COLUMN=VALUE",
                   help="exceedance probability P(COLUMN > VALUE); may be repeated")
    p.add_argument("--sensitivity", action="append", default=[], metavar="FILE.json",
                   help="a result of `bladestrike sensitivity --json` to show; may be "
                        "repeated")
    p.add_argument("--probability", action="append", default=[], metavar="FILE.json",
                   help="a result of `bladestrike probability --json` (or the _result.json "
                        "of its --out directory) to show; may be repeated")
    _reader_scheduler_flag(p)
    p.set_defaults(func=_cmd_report)


def _add_paper(sub):
    p = sub.add_parser("paper", help="reproduce the paper's Figs. 2-11 (CSV tables and PNGs)")
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--scenes", default=None,
                   help="directory of figure scenes (default: campaigns/paper of the checkout)")
    p.set_defaults(func=_cmd_paper)


def _add_bench(sub):
    p = sub.add_parser("bench", help="error against run time: peak tolerance, modes, numpy "
                                     "and solve_ivp baselines")
    p.add_argument("--json", action="store_true", help="print JSON instead of tables")
    p.add_argument("--out", default=None,
                   help="also write bench.json, bench.md and error_vs_time.png to this directory")
    p.add_argument("--scene", default=None,
                   help="scene with a constant omega (default: campaigns/bench.toml of the "
                        "checkout)")
    p.add_argument("--strikes", type=int, default=None,
                   help="strikes timed per kernel row (default 50000; --quick 2000)")
    p.add_argument("--quick", action="store_true",
                   help="small sizes and fewer rows (seconds): checks that it runs, measures "
                        "little")
    p.set_defaults(func=_cmd_bench)


def _add_compile(sub):
    from .precompile import PARTS
    p = sub.add_parser("compile", help="compile every kernel ahead of time into numba's cache "
                       "(NUMBA_CACHE_DIR), for cluster images and CI")
    p.add_argument("--parts", nargs="+", choices=PARTS, default=list(PARTS),
                   help="what to compile: impact models' strike kernels, the sequence kernel, "
                   "the time histories, the spanwise search, summary's column sweeps "
                   "(default: all)")
    p.add_argument("--json", action="store_true", help="print seconds per part as JSON")
    p.set_defaults(func=_cmd_compile)


#: Hub speeds of a Campbell picture (``modes --plot``), from 0 to the largest --omega.
CAMPBELL_SPEEDS = 61


def _modes_beam(args):
    # (beam, modes, direction) of the modes command: a scene's, a blade file's with
    # --length and --hub-radius, or the uniform beam of the flags (Table 1 by default).
    from ..model.blade import read_elastodyn, read_table
    from ..scene.parsing import load_beam

    sources = [f for f in ("scene", "elastodyn", "table") if getattr(args, f) is not None]
    if len(sources) > 1:
        raise ValueError(f"--{sources[0]} and --{sources[1]} both give the beam; give one")
    uniform = [f for f in ("E", "I", "rho") if getattr(args, f) is not None]
    if sources and uniform:
        raise ValueError(f"--{uniform[0]} is a uniform beam's flag; the beam of "
                         f"--{sources[0]} has its own properties")
    modes, direction = args.modes, args.direction
    if not sources:
        d = Beam()
        beam = Beam(**{k: getattr(d, k) if getattr(args, k) is None else getattr(args, k)
                       for k in ("length", "E", "I", "rho", "hub_radius")})
    elif sources == ["scene"]:
        for flag in ("length", "hub_radius"):
            if getattr(args, flag) is not None:
                raise ValueError(f"--{flag.replace('_', '-')} is the scene's ([beam]); not "
                                 f"with --scene")
        beam, model = load_beam(args.scene)
        modes = model.modes if modes is None else modes
        direction = model.direction if direction is None else direction
    else:
        if args.length is None:
            raise ValueError(f"--length [m] (root to tip) is required with --{sources[0]}")
        read = read_elastodyn if sources == ["elastodyn"] else read_table
        beam = read(getattr(args, sources[0]), validation.positive("length", args.length, "m"),
                    0.0 if args.hub_radius is None else args.hub_radius)
    if modes == AUTO:
        raise ValueError('modes: the modes command needs a number of modes (--modes N); "auto" '
                         "is chosen from a strike's outputs, by strike and run")
    return (beam, DEFAULT_MODES if modes is None else modes,
            DEFAULT_DIRECTION if direction is None else direction)


def _cmd_modes(args):
    from ..model.rotating import rotating_solution

    with _warnings_to_stderr():
        beam, modes, direction = _modes_beam(args)
    if args.plot is not None and not max(args.omega) > 0.0:
        raise ValueError("omega: --plot draws the frequencies from 0 to the largest --omega, "
                         "which must be > 0")
    freqs = [rotating_solution(beam, modes, w, direction).frequencies_hz.tolist()
             for w in args.omega]
    if args.plot is not None:
        speeds = np.linspace(0.0, max(args.omega), CAMPBELL_SPEEDS)
        campbell = [rotating_solution(beam, modes, w, direction).frequencies_hz
                    for w in speeds]
        _plot_campbell(args.plot, speeds, np.array(campbell), args.omega,
                       f"{direction}, {modes} modes")
    if args.json:
        print(json.dumps({"omega": args.omega, "frequencies_hz": freqs}))
        return
    print(f"rotating natural frequencies [Hz], {direction}, {modes} modes, "
          f"gamma = omega * {beam.time_scale:.6g} s")
    head = "omega [rad/s]".rjust(14) + "".join(f"{'mode ' + str(k + 1):>12}"
                                              for k in range(modes))
    print(head)
    for w, f in zip(args.omega, freqs):
        print(f"{w:14.6g}" + "".join(f"{v:12.6g}" for v in f))
    if args.plot is not None:
        print(f"wrote the Campbell picture {args.plot}")


def _plot_campbell(path, speeds, freqs, marked, title):
    # Frequencies [Hz] (speeds x modes) against hub speed [rad/s], the per-revolution lines
    # k omega / (2 pi), k = 1, 2, 3, and the requested speeds.
    from ..risk.figures import pyplot, save_png

    fig, ax = pyplot().subplots(figsize=(6.4, 4.8))
    top = freqs.max()
    ax.plot(speeds, freqs, color="C0", lw=1.2)
    for k in (1, 2, 3):
        ax.plot(speeds, k * speeds / (2.0 * np.pi), color="0.5", ls="--", lw=0.8)
        ax.annotate(f"{k}P", (speeds[-1], k * speeds[-1] / (2.0 * np.pi)), fontsize=8,
                    color="0.4", xytext=(2, 0), textcoords="offset points")
    for w in marked:
        ax.axvline(w, color="k", ls=":", lw=0.8)
    ax.set_xlim(0.0, speeds[-1])
    ax.set_ylim(0.0, 1.05 * top)
    ax.set_xlabel("hub speed omega [rad/s]")
    ax.set_ylabel("rotating natural frequency [Hz]")
    ax.set_title(f"Campbell picture: {title}", fontsize=10)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    save_png(fig, path)


def _speed_profile(args):
    # The --spin-up or --ramp profile, or None for a constant --omega.
    from ..model.speed_profiles import ramp, spin_up

    if args.spin_up is not None:
        return spin_up(*args.spin_up, name="spin_up")
    if args.ramp is not None:
        if len(args.ramp) % 2:
            raise ValueError(f"ramp takes pairs T W (time [s], speed [rad/s]), got "
                             f"{len(args.ramp)} numbers")
        return ramp(args.ramp[0::2], args.ramp[1::2], name="ramp")
    return None


#: The strike flags a --scene's [model] gives where they are not given, and their defaults.
_MODEL_FLAGS = {"modes": DEFAULT_MODES, "direction": DEFAULT_DIRECTION,
                "peak_rtol": DEFAULT_PEAK_RTOL, "linear_limit": DEFAULT_LINEAR_LIMIT,
                "damping": [DEFAULT_DAMPING], "step_tol": validation.DEFAULT_STEP_TOL,
                "mode_tolerance": None}
#: The impact flags (the ImpactModel fields they set).
_IMPACT_FLAGS = {"impact": "kind", "contact_stiffness": "contact_stiffness",
                 "pulse_shape": "pulse_shape", "pulse_duration": "pulse_duration"}


def _scene_rotor(path):
    # A scene file's [rotor].omega as a constant speed [rad/s], a SpeedProfile, or None
    # (drawn at random: not one strike's speed); and its [window].duration or None.
    import tomllib

    from ..model.speed_profiles import parse_profile

    with open(path, "rb") as f:
        doc = tomllib.load(f)
    omega = doc.get("rotor", {}).get("omega")
    window = doc.get("window", {}).get("duration")
    if isinstance(omega, (int, float)) and not isinstance(omega, bool):
        return float(omega), window
    if isinstance(omega, dict) and "profile" in omega:
        return parse_profile("[rotor].omega", omega), window
    return None, window


def _strike_setup(args):
    # Fill the strike flags not given from --scene ([beam], [model], [rotor].omega) or the
    # defaults: args.beam (a Beam or Blade), args.impact_model, args.profile (None: constant
    # args.omega), and the [model] flags.
    from dataclasses import asdict, replace

    from ..model.impact import ImpactModel

    given = {k: getattr(args, k) for k in _BEAM_FLAGS if getattr(args, k) is not None}
    beam, model, rotor, window = Beam(), None, None, None
    if args.scene is not None:
        from ..scene.parsing import load_beam

        beam, model = load_beam(args.scene)
        rotor, window = _scene_rotor(args.scene)
        if given and not isinstance(beam, Beam):
            raise ValueError(f"{'--' + next(iter(given)).replace('_', '-')}: the blade of "
                             f"scene {args.scene} has its own properties (a uniform beam's "
                             f"flags do not apply)")
    args.beam = replace(beam, **given) if given else beam
    if args.window is None:
        args.window = DEFAULT_WINDOW if window is None else window
    for k, default in _MODEL_FLAGS.items():
        if getattr(args, k) is None:
            value = default if model is None else getattr(model, k)
            if k == "damping" and model is not None:
                # One ratio for all modes stays one, whatever --modes says.
                value = [value[0]] if len(set(value)) == 1 else list(value)
            setattr(args, k, value)
    fields = asdict(ImpactModel() if model is None else model.impact)
    fields.update({_IMPACT_FLAGS[k]: getattr(args, k) for k in _IMPACT_FLAGS
                   if getattr(args, k) is not None})
    args.impact_model = ImpactModel(**fields)
    args.impact = args.impact_model.kind
    if model is not None and model.recontact is not None and not args.recontact:
        args.recontact = True
        args.recontact_angle = args.recontact_angle or model.recontact.angle
        args.max_contacts = args.max_contacts or model.recontact.max_contacts
    args.profile = _speed_profile(args)
    if args.omega is None and args.profile is None:
        if isinstance(rotor, float):
            args.omega = rotor
        elif rotor is not None:
            args.profile = rotor
        else:
            raise ValueError("one of --omega, --spin-up or --ramp is required"
                             + ("" if args.scene is None else
                                f" (scene {args.scene} draws [rotor].omega at random)"))
    from ..atomic import writable

    for name in ("series", "plot"):
        if getattr(args, name) is not None:
            writable(name, getattr(args, name))


def _write_series(args, r):
    # --series (CSV: t, tip deflection, root moment) and --plot (PNG) of one strike.
    if args.series is None and args.plot is None:
        return
    s = r.series()
    if args.series is not None:
        from ..atomic import atomic_path

        with atomic_path(args.series) as tmp:
            np.savetxt(tmp, np.column_stack([s["t"], s["tip_deflection"], s["root_moment"]]),
                       delimiter=",", header="t [s],tip_deflection [m],root_moment [N m]",
                       comments="", fmt="%.17g")
    if args.plot is not None:
        _strike_picture(r, s, args.plot)


def _strike_picture(r, s, path):
    # Tip deflection and root moment over the window, their certified maxima marked.
    from ..risk.figures import pyplot, save_png

    fig, axes = pyplot().subplots(2, 1, figsize=(8.0, 5.6), sharex=True)
    for ax, key, peak, when, label in (
            (axes[0], "tip_deflection", r.max_tip_deflection, r.time_of_max,
             "tip deflection [m]"),
            (axes[1], "root_moment", r.max_root_moment, r.time_of_max_root_moment,
             "root bending moment [N m]")):
        ax.plot(s["t"], s[key], color="C0", lw=0.8)
        sign = np.sign(np.interp(when, s["t"], s[key])) or 1.0
        ax.plot([when], [sign * peak], "o", color="C3", ms=5,
                label=f"max |.| = {peak:.4g} at t = {when:.4g} s")
        if r.contact_duration > 0:
            ax.axvspan(r.time, r.time + r.contact_duration, color="0.85", lw=0,
                       label=f"contact {r.contact_duration:.3g} s")
        ax.set_ylabel(label)
        # Above the panel, clear of the trace and its maximum.
        ax.legend(fontsize=8, loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=2,
                  frameon=False, borderaxespad=0.2)
        ax.grid(alpha=0.3)
    axes[1].set_xlabel("time t [s]")
    fig.suptitle(f"strike at t_I = {r.time:g} s, a = {r.location:g} m, m = {r.mass:g} kg, "
                 f"e = {r.restitution:g} ({r.impact.kind}; {r.solution.n} modes)", fontsize=9,
                 x=0.02, ha="left")
    fig.tight_layout(h_pad=1.8)
    save_png(fig, path)


def _cmd_profile_strike(args, profile):
    # `strike` under a speed profile: the changing-speed integrator (restitution only).
    from ..model.rotating import rotating_solution
    from ..outputs import COLUMNS, STRIKE_JSON_KEYS
    from ..strikes.changing_speed import profile_strike_many

    if args.impact != "restitution" or args.recontact or any(args.damping):
        raise ValueError("impact must be restitution, without --recontact or --damping, "
                         "with --spin-up or --ramp (the changing-speed integrator's model)")
    if args.series is not None or args.plot is not None:
        raise ValueError("series and plot are drawn at a constant speed (--omega) only")
    beam = args.beam
    r = profile_strike_many(beam, args.modes, profile, args.location, args.mass,
                            args.restitution, args.particle_velocity, time=args.time,
                            direction=args.direction, window=args.window,
                            peak_rtol=args.peak_rtol, step_tol=args.step_tol,
                            linear_limit=args.linear_limit,
                            columns=("omega_at_impact", "tip_before_impact"))
    omega = float(r["omega_at_impact"][0])
    sol = rotating_solution(beam, args.modes, omega, args.direction)
    values = {"frequencies_hz": sol.frequencies_hz.tolist(),
              **{key: float(r[key][0]) for key in STRIKE_JSON_KEYS[1:]},
              "omega_at_impact": omega, "tip_before_impact": float(r["tip_before_impact"][0])}
    if args.json:
        print(json.dumps(values))
        return
    print(f"strike on a {args.direction} beam, {args.modes} modes, hub speed "
          f"{profile.describe()} (omega(t_I) = {omega:g} rad/s), restitution impact: "
          f"a = {args.location:g} m, m = {args.mass:g} kg, e = {args.restitution:g}, "
          f"t_I = {args.time:g} s, window {args.window:g} s, step_tol {args.step_tol:g}")
    print(f"  {'frequencies [Hz]':22s} " + " ".join(f"{v:.6g}" for v in values["frequencies_hz"])
          + "  (at omega(t_I))")
    for key in STRIKE_JSON_KEYS[1:] + ("omega_at_impact", "tip_before_impact"):
        col = COLUMNS[key]
        print(f"  {key:22s} {values[key]:14.8g} {col.unit:6s} {col.description}")


def _auto_modes(args, run):
    # --modes auto of one strike: the count of strikes.mode_count on its own outputs, set
    # into args.modes; returns the record (pilot_rows 1).
    from ..strikes.mode_count import converged_modes, mode_tolerance, refuse_rigid

    refuse_rigid(args.impact, "--modes")
    if args.recontact:
        raise ValueError("--modes auto: not with --recontact (give a number of modes)")
    tolerance = mode_tolerance(DEFAULT_MODE_TOLERANCE if args.mode_tolerance is None
                               else args.mode_tolerance, "--mode-tolerance")
    keys = ("impulse", "energy", "particle_velocity", "max_tip_deflection", "max_root_moment")

    def evaluate(n):
        r = run(n)[1]
        return {k: np.array([getattr(r, k)]) for k in keys}

    args.modes, record = converged_modes(evaluate, tolerance)
    return {**record, "pilot_rows": 1, "columns": list(keys)}


def _cmd_strike(args):
    from ..model.impact import Recontact
    from ..model.rotating import rotating_solution
    from ..outputs import COLUMNS, STRIKE_JSON_KEYS
    from ..strikes.single import strike

    with _warnings_to_stderr():
        _strike_setup(args)
    profile = args.profile
    if profile is not None and not profile.is_constant:
        _cmd_profile_strike(args, profile)
        return
    if profile is not None:
        args.omega = profile.final       # a constant profile is a constant speed
    impact = args.impact_model
    validation.recontact(args.recontact, impact.kind,
                         (args.recontact_angle, args.max_contacts) != (None, None))
    angle = DEFAULT_RECONTACT_ANGLE if args.recontact_angle is None else args.recontact_angle
    most = DEFAULT_MAX_CONTACTS if args.max_contacts is None else args.max_contacts
    follow = Recontact(angle, most) if args.recontact else False
    damping = args.damping[0] if len(args.damping) == 1 else args.damping

    def run(n):
        sol = rotating_solution(args.beam, n, args.omega, args.direction)
        with _warnings_to_stderr():
            return sol, strike(sol, args.location, args.mass, args.restitution, time=args.time,
                               window=args.window, particle_velocity=args.particle_velocity,
                               peak_rtol=args.peak_rtol, linear_limit=args.linear_limit,
                               impact=impact, damping=damping, recontact=follow)

    if args.mode_tolerance is not None and args.modes != AUTO:
        raise ValueError("--mode-tolerance applies to --modes auto only")
    record = _auto_modes(args, run) if args.modes == AUTO else None
    sol, r = run(args.modes)
    _write_series(args, r)
    values = {"frequencies_hz": sol.frequencies_hz.tolist(),
              **{key: getattr(r, key) for key in STRIKE_JSON_KEYS[1:]}}
    if record is not None:
        values["mode_count"] = record
    if args.recontact:
        values["contacts"] = r.contacts
        values["contact_times"] = list(r.contact_times)
    if args.json:
        print(json.dumps(values))
        return
    print(f"strike on a {args.direction} beam, {args.modes} modes, omega = {args.omega:g} rad/s, "
          f"{args.impact} impact"
          + (f" (k_c = {impact.contact_stiffness:g} N/m, contact {r.contact_duration:.6g} s)"
             if args.impact == "contact" else "")
          + (f" ({impact.pulse_shape} pulse of {r.contact_duration:.6g} s)"
             if args.impact == "pulse" else "") + ": "
          f"a = {args.location:g} m, m = {args.mass:g} kg, e = {args.restitution:g}, "
          f"t_I = {args.time:g} s, window {args.window:g} s")
    if record is not None:
        from ..risk.summary import mode_count_line

        print("  " + mode_count_line(record))
    print(f"  {'frequencies [Hz]':22s} " + " ".join(f"{v:.6g}" for v in values["frequencies_hz"]))
    for key in STRIKE_JSON_KEYS[1:]:
        col = COLUMNS[key]
        print(f"  {key:22s} {values[key]:14.8g} {col.unit:6s} {col.description}")
    if args.recontact:
        print(f"  {'contacts':22s} {r.contacts:14d}        at t = "
              + ", ".join(f"{t:.6g}" for t in r.contact_times) + " s")
        if r.recontact_truncated:
            print(f"  note: the particle was still in reach of the beam when it was dropped "
                  f"({angle:g} rad of rotation or {most} contacts)")
    print(f"  {'max_root_moment time':22s} {r.time_of_max_root_moment:14.8g} s      "
          f"absolute time of max_root_moment")
    if r.impulse == 0.0:
        print("  note: the impact point does not approach the particle (v_b <= v_m): no impact")
    if args.impact == "restitution":
        print("  note: restitution-model results depend on the number of modes (G grows with "
              "n); see docs/model.md, 'Mode count'")


def _cmd_run(args):
    from ..campaign import run_campaign
    from ..scene.parsing import load_scene

    scene = load_scene(args.scene)
    info = run_campaign(scene, args.out, strikes=args.strikes, seed=args.seed,
                        chunk_size=args.chunk_size, resume=args.resume, progress=not args.quiet,
                        scheduler=args.scheduler, worker_threads=args.worker_threads)
    if not args.quiet:
        if info["mode_count"] is not None:
            from ..risk.summary import mode_count_line

            print(mode_count_line(info["mode_count"]))
        rate = (info["strikes"] * info["computed"] / max(info["chunks"], 1)) / max(
            info["seconds"], 1e-9)
        print(f"{info['strikes']:,} strikes in {info['chunks']} chunks in {args.out} "
              f"({info['computed']} computed now, {info['seconds']:.2f} s, ~{rate:,.0f} strikes/s)")


def _cmd_summary(args):
    from ..risk.summary import campaign_summary, format_summary

    s = campaign_summary(args.dir, args.threshold, args.plot, args.scheduler)
    print(json.dumps(s) if args.json else format_summary(s))


def _cmd_report(args):
    from ..risk.report import campaign_report

    r = campaign_report(args.dir, args.out, args.threshold, args.sensitivity, args.scheduler,
                        args.probability)
    print(f"wrote {r['path']} ({r['bytes'] / 1024:,.0f} KiB, {r['seconds']:.2f} s)")


def _add_sensitivity(sub):
    from ..risk.sensitivity import DEFAULT_BOOTSTRAP, DEFAULT_SAMPLES

    p = sub.add_parser("sensitivity", help="Sobol' first-order and total indices of an output "
                                           "with respect to a scene's random inputs")
    p.add_argument("scene", help="scene file (TOML) without [flock]")
    p.add_argument("--output", required=True, metavar="COLUMN",
                   help="the output column whose variance is apportioned")
    p.add_argument("--strikes", dest="samples", type=int, default=DEFAULT_SAMPLES, metavar="N",
                   help=f"base points n, a power of two (n (d + 2) strikes for d random "
                        f"inputs; default {DEFAULT_SAMPLES})")
    p.add_argument("--seed", type=int, default=None, help="seed (default: the scene's)")
    p.add_argument("--bootstrap", type=int, default=DEFAULT_BOOTSTRAP,
                   help=f"bootstrap resamples of the intervals (default {DEFAULT_BOOTSTRAP})")
    p.add_argument("--json", action="store_true", help="print JSON instead of a table")
    p.add_argument("--plot", default=None, metavar="FILE.png",
                   help="write the indices as bars with their intervals to FILE.png")
    p.set_defaults(func=_cmd_sensitivity)


def _cmd_sensitivity(args):
    from ..risk.sensitivity import format_sensitivity, plot_sensitivity, scene_sensitivity
    from ..scene.parsing import load_scene

    s = scene_sensitivity(load_scene(args.scene), args.output, args.samples, args.seed,
                          args.bootstrap)
    if args.plot is not None:
        plot_sensitivity(s, args.plot)
    print(json.dumps(s) if args.json else format_sensitivity(s))


def _add_probability(sub):
    from ..risk.probability import (
        DEFAULT_LEVEL_SIZE,
        DEFAULT_MAX_STRIKES,
        DEFAULT_METHOD,
        DEFAULT_PILOT_RUNS,
        DEFAULT_TARGET_COV,
        METHODS,
    )

    p = sub.add_parser("probability", help="probability per strike that an output exceeds a "
                                           "value: subset simulation, importance sampling, MC")
    p.add_argument("scene", help="scene file (TOML) without [flock]")
    p.add_argument("--event", required=True, metavar="COLUMN>VALUE",
                   help="the exceedance, e.g. \"max_root_moment>5e4\"; conditions joined "
                        "by | are their union")
    p.add_argument("--method", default=DEFAULT_METHOD, choices=METHODS,
                   help=f"estimator (default {DEFAULT_METHOD})")
    p.add_argument("--target-cov", type=float, default=DEFAULT_TARGET_COV, metavar="C",
                   help=f"coefficient of variation to reach (default {DEFAULT_TARGET_COV})")
    p.add_argument("--max-strikes", type=int, default=DEFAULT_MAX_STRIKES, metavar="N",
                   help=f"most strikes evaluated (default {DEFAULT_MAX_STRIKES:,})")
    p.add_argument("--seed", type=int, default=None, help="seed (default: the scene's)")
    sizes = ", ".join(f"{k} {v:,}" for k, v in DEFAULT_LEVEL_SIZE.items())
    p.add_argument("--level-size", dest="size", type=int, default=None, metavar="N",
                   help=f"points per subset level, importance stage or batch, crude batch "
                        f"(default {sizes})")
    p.add_argument("--pilot-runs", type=int, default=DEFAULT_PILOT_RUNS, metavar="R",
                   help=f"subset: independent runs that fix how many runs the target cov "
                        f"needs, and the interval's degrees of freedom + 1 (default "
                        f"{DEFAULT_PILOT_RUNS})")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="write every evaluated strike, with its level, to this directory "
                        "(Parquet chunks), and the result")
    p.add_argument("--resume", action="store_true",
                   help="continue the interrupted run in --out (same scene, event, method, "
                        "seed and options)")
    p.add_argument("--chunk-size", type=int, default=None, metavar="K",
                   help="least strikes per chunk file of --out (default 65536, or the "
                        "run's on resume)")
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.set_defaults(func=_cmd_probability)


def _cmd_probability(args):
    from ..risk.probability import format_probability, scene_probability
    from ..scene.parsing import load_scene

    r = scene_probability(load_scene(args.scene), args.event, args.method, args.target_cov,
                          args.max_strikes, args.seed, args.size, args.out, args.resume,
                          args.chunk_size, args.pilot_runs)
    print(json.dumps(r) if args.json else format_probability(r))


def _cmd_paper(args):
    from ..strikes.result import LinearValidityWarning
    from .paper import reproduce

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", LinearValidityWarning)
        files = reproduce(args.out, args.scenes)
    print(f"wrote {len(files)} files to {args.out}:")
    for f in files:
        print(f"  {f.name}")
    flagged = sum(issubclass(w.category, LinearValidityWarning) for w in caught)
    if flagged:
        print(f"note: {flagged} strikes behind these figures deflect the tip by more than "
              f"{100 * DEFAULT_LINEAR_LIMIT:g} % of L, "
              f"beyond the linear model's validity (the paper warns of this at omega = 10 rad/s)")


def _cmd_bench(args):
    from ..scene.parsing import load_scene
    from .bench import BENCH_SCENE, format_tables, run_bench, write_bench

    scene = load_scene(args.scene if args.scene is not None else BENCH_SCENE)
    strikes = None if args.strikes is None else validation.integer("strikes", args.strikes,
                                                                     1, MAX_BENCH_STRIKES)
    verbose = sys.stderr.isatty()
    result = run_bench(scene, quick=args.quick, strikes=strikes,
                       progress=(lambda t: print(f"bench: {t} ...", file=sys.stderr))
                       if verbose else None)
    if args.out is not None:
        write_bench(result, args.out)
    print(json.dumps(result) if args.json else format_tables(result))


def _cmd_compile(args):
    from .precompile import compile_kernels

    def report(part, seconds):
        if not args.json:
            print(f"  {part:12s} {seconds:8.2f} s")

    if not args.json:
        print("compiling the kernels into numba's cache (a kernel already cached loads):")
    times = compile_kernels(args.parts, report)
    if args.json:
        print(json.dumps(times))


#: A parameter's name in a message: the message's first word (followed by a space), or
#: any word with an underscore (a parameter, never prose); not a scene key
#: (``[model].damping``) nor a part of a path (``my_runs/strikes.toml: ...``).
_NAME = re.compile(r"(^[A-Za-z]\w*(?= )|(?<![\w.\[/-])[A-Za-z]\w*_\w*(?![\w\]./]))")


def flag_names(parser, message):
    """``message`` with the Python parameter names it starts with (or that hold an
    underscore) written as the flags of ``parser`` that set them: ``worker_threads must
    be ...`` becomes ``--worker-threads must be ...``. Names without a flag stay."""
    flags = {a.dest: max(a.option_strings, key=len) for a in parser._actions
             if a.option_strings and a.dest != "help"}
    return _NAME.sub(lambda m: flags.get(m.group(1), m.group(1)), message)


def main(argv=None):
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        args.func(args)
    except ValueError as exc:
        sub = parser._subparsers._group_actions[0].choices[args.command]
        print(f"bladestrike: error: {flag_names(sub, str(exc))}", file=sys.stderr)
        return EXIT_USAGE
    return 0
