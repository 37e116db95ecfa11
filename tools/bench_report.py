#!/usr/bin/python3
"""Plots and a one-page summary of the "sweep" benchmark's Google Benchmark JSON.

    tools/bench_report.py RESULTS.json -o REPORT_DIR

RESULTS.json is the benchmark's --benchmark_out_format=json output. REPORT_DIR receives
README.md (the numbers, with the plots embedded), summary.json (the same numbers, for tests
and other programs) and the PNG plots. docs/benchmarks.md says how to read them.
Needs numpy and matplotlib (Debian: python3-numpy and python3-matplotlib, which
tools/setup.sh installs).
"""
import argparse
import json
import math
import re
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy

PROGRAM = "bench_report"
# sweep/<mesh>/<W>x<H>/<model>/threads:<n>/real_time; an aggregate appends "_<statistic>",
# and only the median is ever read. Numbers of up to 9 digits: any real one, and int() of
# them cannot fail.
NAME_PATTERN = re.compile(r"sweep/(?P<mesh>[^/]+)/(?P<width>\d{1,9})x(?P<height>\d{1,9})"
                          r"/(?P<model>[^/]+)/threads:(?P<threads>\d{1,9})(?:/real_time)?"
                          r"(?:_median)?")
MS_PER_TIME_UNIT = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}
STAGES = ["vertex_ms", "setup_bin_ms", "raster_ms", "shading_ms", "output_ms"]
# The tile pass's time outside its tiles (statistics.h); results from before it was split
# off have none, and their stage bars and tables go without it.
IDLE = "idle_ms"
# The counters the report reads; a run without one is left out of what needs it.
USED_COUNTERS = ["triangles", "vertices", "covered_pixels", "vs_invocations", "fs_invocations",
                 "helpers", *STAGES, "ns_per_vertex", "ns_per_fragment"]
# The sweep's own order; a model it does not know sorts after these, by name.
MODEL_ORDER = ["phong.per-vertex", "phong.per-fragment", "diffuse.per-vertex",
               "diffuse.per-fragment", "phong.per-vertex.flat", "phong.per-pixel-4x",
               "phong.per-sample-4x"]
# The two comparisons the report makes of a family's evaluations: (first, second), the
# crossover being where the second becomes cheaper than the first. Per pixel against per
# sample at 4 samples is the multisample version of per vertex against per fragment.
LIGHTING = ("per-vertex", "per-fragment")
SAMPLING = ("per-pixel-4x", "per-sample-4x")
# Per stage the linearity fit covers: the counters whose sum is x, and the one that is y.
FIT_COUNTERS = {"vertex": (["vs_invocations"], "vertex_ms"),
                "shading": (["fs_invocations", "helpers"], "shading_ms")}
# Below this many invocations the fixed per-frame costs dominate a stage, so the deviation
# from linear is judged only at and above it.
LINEARITY_MIN_INVOCATIONS = 10000
LINEARITY_TOLERANCE = 0.15  # the "within ±15 % of linear over the sweep"
# The lanes shaded in batches of quads from several triangles (statistics.h's
# multi_triangle_batch_lanes), which cost more per lane than a batch of one triangle's.
# Results from before the counter have none, and their fits go without the split by kind.
MULTI_TRIANGLE_LANES = "multi_triangle_lanes"
# The split by kind fits three numbers, so it needs a run more than that to have a
# deviation at all, and runs whose shares of the two kinds differ: with one share for
# every run, x1 and x2 are proportional and b1 and b2 cannot be told apart (and with
# shares a sliver apart, they rest on that sliver).
BATCH_KIND_MIN_RUNS = 4
BATCH_KIND_MIN_SHARE_SPAN = 0.1
EVALUATION_COLORS = {"per-vertex": "C0", "per-fragment": "C3"}


class ReportError(Exception):
    """A failure the user can act on: one line on stderr, exit status 1, no traceback."""


@dataclass
class Run:
    """One benchmark entry: one mesh, resolution, model and thread count."""
    name: str
    mesh: str
    width: int
    height: int
    model: str
    threads: int
    frame_ms: float
    counters: dict  # the entry's finite numeric fields, by name
    # Per stage time (STAGES), its minimum over the run's repetitions, for the linearity fit.
    stage_minima: dict

    @property
    def resolution(self):
        return f"{self.width}x{self.height}"

    @property
    def family(self):
        return self.model.split(".")[0]

    @property
    def evaluation(self):
        """The second part of the model's name: per-vertex (flat included) or per-fragment."""
        return (self.model.split(".") + [""])[1]

    @property
    def is_sphere(self):
        return self.mesh.startswith("sphere-")

    def per_covered_pixel(self, counter):
        """Triangles or vertices per covered pixel; None unless both counts are positive."""
        count, covered = self.counters.get(counter, 0), self.counters.get("covered_pixels", 0)
        return count / covered if count > 0 and covered > 0 else None


def finite_float(value):
    """A JSON number (not a boolean) as a float, or None where it is none or not finite."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    try:
        value = float(value)
    except OverflowError:  # an integer beyond the doubles
        return None
    return value if math.isfinite(value) else None


def load_runs(path, notes):
    """The context and the sweep runs of a Google Benchmark JSON file; what is left out is
    said in notes."""
    try:
        document = json.loads(Path(path).read_text(encoding="utf-8"))
    except OSError as error:
        raise ReportError(f"{path}: cannot read: {error.strerror}") from None
    except UnicodeDecodeError:
        raise ReportError(f"{path}: not JSON (not UTF-8 text)") from None
    except json.JSONDecodeError as error:
        raise ReportError(f"{path}: not JSON: {error.msg} at line {error.lineno}, "
                          f"column {error.colno}") from None
    except RecursionError:
        raise ReportError(f"{path}: not usable JSON: nested too deeply") from None
    except ValueError:  # what JSONDecodeError leaves: an integer of thousands of digits
        raise ReportError(f"{path}: not usable JSON: a number too long to read") from None
    entries = document.get("benchmarks") if isinstance(document, dict) else None
    if not isinstance(entries, list):
        raise ReportError(f'{path}: no "benchmarks" list, so not Google Benchmark JSON output')
    sweep = [entry for entry in entries if isinstance(entry, dict)
             and isinstance(entry.get("name"), str) and entry["name"].startswith("sweep/")]
    chosen = [entry for entry in sweep if entry.get("run_type", "iteration") == "iteration"]
    if not chosen:
        chosen = [entry for entry in sweep if entry.get("aggregate_name") == "median"
                  or entry["name"].endswith("_median")]
    if not chosen:
        raise ReportError(f"{path}: no sweep/ benchmark entries (iterations or medians)")

    repetitions = {}
    for entry in chosen:
        name, match = entry["name"], NAME_PATTERN.fullmatch(entry["name"])
        real_time = finite_float(entry.get("real_time"))
        unit_ms = MS_PER_TIME_UNIT.get(entry.get("time_unit"))
        if not match:
            notes.append(f"`{name}`: not sweep/<mesh>/<W>x<H>/<model>/threads:<n>; left out")
        elif entry.get("error_occurred"):
            message = " ".join(str(entry.get("error_message")).split())  # one line
            notes.append(f"`{name}`: failed ({message}); left out")
        elif unit_ms is None or real_time is None or real_time <= 0:
            notes.append(f"`{name}`: no positive real_time in a known time_unit; left out")
        else:
            counters = {key: number for key, number in
                        ((key, finite_float(value)) for key, value in entry.items())
                        if number is not None}
            run = Run(name, match["mesh"], int(match["width"]), int(match["height"]),
                      match["model"], int(match["threads"]), real_time * unit_ms, counters, {})
            repetitions.setdefault((run.mesh, run.resolution, run.model, run.threads),
                                   []).append(run)
    if not repetitions:
        raise ReportError(f"{path}: none of its {len(chosen)} sweep/ entries is usable "
                          f"({notes[0]})")
    # With --benchmark_repetitions, the repetition with the median frame time stands for the
    # run: one whole repetition, so its stage times and counters describe the same frames.
    runs = []
    for group in repetitions.values():
        run = sorted(group, key=lambda run: run.frame_ms)[(len(group) - 1) // 2]
        # The fit judges one stage at a time, by its fastest repetition. A shared machine's
        # noise adds time far more often than it takes any away: a slow spell, or an
        # interrupt in one of the batches the stage split samples, which moves a whole short
        # stage (seen: shading 0.73, 0.77 and 1.60 ms in three repetitions, the last the
        # median frame). The vertex stage does not depend on the resolution, so a mesh's four
        # resolutions measure one cost 4 x 3 times in a sweep of three repetitions: on the
        # EPYC VM the dragon's Phong per-vertex repetitions took 32.7 to 34.4 ns per vertex,
        # or 48.7 to 49.6 ns in a slow spell; and the median of 3 was a slow spell's (over
        # 40 ns) for 4 of the 8 meshes, at one resolution or more.
        for stage in STAGES:
            values = [member.counters[stage] for member in group if stage in member.counters]
            if len(values) == len(group):
                run.stage_minima[stage] = min(values)
        runs.append(run)
    for counter in USED_COUNTERS:
        lacking = [run.name for run in runs if counter not in run.counters]
        if lacking:
            notes.append(f"{len(lacking)} of {len(runs)} runs lack `{counter}` (first: "
                         f"`{lacking[0]}`); what needs it leaves them out")
    context = document.get("context")
    return context if isinstance(context, dict) else {}, sorted(runs, key=run_order)


def model_order(model):
    return (MODEL_ORDER.index(model) if model in MODEL_ORDER else len(MODEL_ORDER), model)


def run_order(run):
    """Resolution, thread count, mesh by triangle count, then the sweep's model order."""
    return (run.width * run.height, run.width, run.threads,
            run.counters.get("triangles", math.inf), run.mesh, model_order(run.model))


def largest_resolution(runs):
    return max(runs, key=lambda run: (run.width * run.height, run.width)).resolution


def sign_change(points):
    """The x past which r stays >= 0: the last change from r < 0 to r >= 0 with no negative r
    after it, by linear interpolation of r in log10(x) between its two points; points are
    (x, r) pairs, r = log10(per-vertex frame time) - log10(per-fragment frame time). r is
    linear in log10(x) exactly where both frame times are straight lines in log-log, as the
    cost plots draw them between the spheres, so its zero is where the plotted curves cross.
    Measurement noise can flip r back and forth where the two evaluations cost about the
    same (a coarse mesh, whose frame time is rasterization); the last change is where
    per-fragment lighting becomes and stays cheaper. None without such a change. Also
    returns how many times r changed sign."""
    points = sorted(points)
    changes = sum(1 for (_, r0), (_, r1) in zip(points, points[1:]) if (r0 < 0) != (r1 < 0))
    crossing = None
    for (x0, r0), (x1, r1) in zip(points, points[1:]):
        if r0 < 0 <= r1:
            fraction = r0 / (r0 - r1)
            crossing = 10 ** (math.log10(x0) + fraction * (math.log10(x1) - math.log10(x0)))
        elif r1 < 0:
            crossing = None  # negative again: an earlier change did not last
    return crossing, changes


def crossovers(runs, notes, evaluations=LIGHTING):
    """Per model family, resolution and thread count: the density at which the second of
    `evaluations` (per-fragment lighting) becomes cheaper than the first (per-vertex), over
    the sphere series; and the range of the second's frame time over the first's."""
    first_name, second_name = evaluations
    results = []
    groups = sorted({(run.family, run.width, run.height, run.threads) for run in runs},
                    key=lambda group: (model_order(f"{group[0]}.{first_name}"),
                                       group[1] * group[2], group[3]))
    for family, width, height, threads in groups:
        first, second = f"{family}.{first_name}", f"{family}.{second_name}"
        group = {(run.mesh, run.model): run for run in runs if run.family == family
                 and (run.width, run.height, run.threads) == (width, height, threads)}
        if not {first, second} <= {model for _, model in group}:
            continue  # nothing to compare in this family
        # Both runs of a mesh draw the same geometry, so the first run's counters serve.
        pairs = [(a, group[(mesh, second)]) for (mesh, model), a in group.items()
                 if model == first and a.is_sphere and (mesh, second) in group
                 and a.per_covered_pixel("triangles")]
        label = f"{family} at {width}x{height}, {threads_text(threads)}"
        if len(pairs) < 2:
            notes.append(f"{label}: fewer than 2 sphere meshes with both {first_name} and "
                         f"{second_name} and triangles and covered_pixels; no crossover")
            continue
        # The log of the ratio, not the difference: same sign, and its zero in log10(x) is
        # where the cost plot's log-log segments cross (sign_change).
        log_ratio = [math.log10(a.frame_ms) - math.log10(b.frame_ms) for a, b in pairs]
        triangles, sign_changes = sign_change([(a.per_covered_pixel("triangles"), r)
                                               for (a, _), r in zip(pairs, log_ratio)])
        vertex_points = [(a.per_covered_pixel("vertices"), r) for (a, _), r
                         in zip(pairs, log_ratio) if a.per_covered_pixel("vertices")]
        vertices = sign_change(vertex_points)[0] if len(vertex_points) == len(pairs) else None
        cheaper = None
        if triangles is None and max(log_ratio) < 0:
            cheaper = first_name
        elif triangles is None and min(log_ratio) > 0:
            cheaper = second_name
        ratios = [b.frame_ms / a.frame_ms for a, b in pairs]
        results.append({"family": family, "resolution": f"{width}x{height}", "threads": threads,
                        "evaluations": list(evaluations),
                        "triangles_per_pixel": triangles, "vertices_per_pixel": vertices,
                        "cheaper_everywhere": cheaper, "sign_changes": sign_changes,
                        "cost_ratio": [min(ratios), max(ratios)]})
    return results


def crossover_note(result):
    """What the crossover table says besides the numbers."""
    first, second = result.get("evaluations", LIGHTING)
    if result["cheaper_everywhere"]:
        return f"{result['cheaper_everywhere']} is cheaper over the whole sweep"
    if result["triangles_per_pixel"] is None:
        return f"{second} is cheaper at low density, {first} at high: no crossover"
    if result.get("sign_changes", 1) > 1:
        return (f"the difference changes sign {result['sign_changes']} times: below the "
                "crossover the two cost the same within the noise")
    return ""


def linearity(runs, notes):
    """y = a + b x per model and thread count (FIT_COUNTERS): vertex_ms against
    vs_invocations for per-vertex models, shading_ms against fs_invocations + helpers for
    per-fragment ones. Fitted to the runs the target judges (x >= LINEARITY_MIN_INVOCATIONS)
    by least squares on the relative residuals (y - a - b x) / y, i.e. weights 1 / y^2: the
    target is a relative deviation, and the sweep's stage times span four decades. Plain
    least squares is ruled by the largest runs (5 % of 100 ms outweighs 50 % of 0.5 ms), so
    its intercept took whatever value those needed, and runs at 16k vertices read -40 % at
    the same ns per vertex as the 4M-triangle sphere's. Each fit also has its narrowest
    band (narrowest_band), by which the target is judged.
    Each fit keeps all of the group's (x, y) points under "data" for the plot; summary.json
    leaves them out."""
    fits = []
    for model, threads in sorted({(run.model, run.threads) for run in runs},
                                 key=lambda key: (model_order(key[0]), key[1])):
        group = [run for run in runs if run.model == model and run.threads == threads]
        stage = {"per-vertex": "vertex", "per-fragment": "shading"}.get(group[0].evaluation)
        if stage is None:
            continue  # neither evaluation: no stage whose cost the model decides
        measured = [(run, point) for run, point in
                    ((run, stage_point(run, stage)) for run in group) if point]
        points = [point for _, point in measured]
        judged_runs = [(run, x, y) for run, (x, y) in measured
                       if x >= LINEARITY_MIN_INVOCATIONS and y > 0]
        judged = [(x, y) for _, x, y in judged_runs]
        if len({x for x, _ in judged}) < 2:
            invocations, milliseconds = FIT_COUNTERS[stage]
            notes.append(f"{model}, {threads_text(threads)}: fewer than 2 distinct invocation "
                         f"counts of at least {LINEARITY_MIN_INVOCATIONS} among the runs with "
                         f"{', '.join([*invocations, milliseconds])}; no linearity fit")
            continue
        # polyfit minimizes the sum of (w (y - fit))^2: w = 1 / y makes it relative.
        xs, ys = (numpy.array(values, dtype=float) for values in zip(*judged))
        slope, intercept = (float(c) for c in numpy.polyfit(xs, ys, 1, w=1 / ys))
        fitted = intercept + slope * xs
        largest = largest_relative_deviation(ys, fitted)
        if largest is None:
            notes.append(f"{model}, {threads_text(threads)}: the least-squares line is 0 or "
                         f"below at {int(numpy.count_nonzero(fitted <= 0))} of its runs; no "
                         "largest deviation for it")
        band = narrowest_band(xs, ys, largest)
        fits.append({"model": model, "stage": stage, "threads": threads,
                     "ns_per_invocation": slope * 1e6, "intercept_ms": intercept,
                     "max_relative_deviation": largest, "band": band,
                     "by_batch_kind": by_batch_kind(judged_runs, f"{model}, "
                                                    f"{threads_text(threads)}", notes)
                     if stage == "shading" else None,
                     "points": len(judged), "data": points})
    return fits


def largest_relative_deviation(ys, fitted):
    """max |y - fit| / fit over the points; None where the fit is 0 or below at one of them,
    where the relative deviation is unbounded, rather than the largest of the others."""
    return float(numpy.max(numpy.abs(ys - fitted) / fitted)) if numpy.all(fitted > 0) else None


def by_batch_kind(judged, label, notes):
    """A model of why the shading's cost per lane moves with the triangles' size
    (docs/benchmarks.md, "Shading by the kind of batch"): y = a + b1 x1 + b2 x2, x1 the
    lanes shaded in batches of one triangle's quads and x2 those in batches of several
    triangles' (MULTI_TRIANGLE_LANES), by least squares on the relative residuals as
    linearity's line, over the runs it judged: `judged`, (run, lanes, shading ms) each.
    {"ns_per_lane_one_triangle", "ns_per_lane_multi_triangle", "intercept_ms",
    "max_relative_deviation"}. None, silently, where a run lacks the counter (results from
    before it); None with a note where a run's counter is outside 0 to its lanes, or where
    the runs cannot tell the two kinds apart (fewer than BATCH_KIND_MIN_RUNS runs, or shares
    of x2 in the lanes that span less than BATCH_KIND_MIN_SHARE_SPAN). The largest
    deviation is None, with a note, where the fit is 0 or below at a run."""
    if not all(MULTI_TRIANGLE_LANES in run.counters for run, _, _ in judged):
        return None
    outside = [run.name for run, lanes, _ in judged
               if not 0 <= run.counters[MULTI_TRIANGLE_LANES] <= lanes]
    if outside:
        notes.append(f"{label}: `{MULTI_TRIANGLE_LANES}` is outside 0 to the run's lanes in "
                     f"{len(outside)} of its runs (first: `{outside[0]}`); no split of the "
                     "shading by kind of batch")
        return None
    multi, lanes, ys = (numpy.array(column, dtype=float) for column in
                        zip(*((run.counters[MULTI_TRIANGLE_LANES], lanes, y)
                              for run, lanes, y in judged)))
    one = lanes - multi
    span = float(numpy.ptp(multi / lanes))
    if len(judged) < BATCH_KIND_MIN_RUNS or span < BATCH_KIND_MIN_SHARE_SPAN:
        notes.append(f"{label}: {len(judged)} runs, whose shares of lanes in batches of several "
                     f"triangles span {span:.0%}; no split of the shading by kind of batch (it "
                     f"needs {BATCH_KIND_MIN_RUNS} runs whose shares span "
                     f"{BATCH_KIND_MIN_SHARE_SPAN:.0%} or more)")
        return None
    design = numpy.column_stack([numpy.ones_like(ys), one, multi]) / ys[:, None]
    (a, b_one, b_multi), *_ = numpy.linalg.lstsq(design, numpy.ones_like(ys), rcond=None)
    fitted = a + b_one * one + b_multi * multi
    largest = largest_relative_deviation(ys, fitted)
    if largest is None:
        notes.append(f"{label}: the split by kind of batch is 0 or below at "
                     f"{int(numpy.count_nonzero(fitted <= 0))} of its runs; no largest "
                     "deviation for it")
    return {"ns_per_lane_one_triangle": float(b_one) * 1e6,
            "ns_per_lane_multi_triangle": float(b_multi) * 1e6, "intercept_ms": float(a),
            "max_relative_deviation": largest}


def vertex_stage_spread(runs):
    """The machine's noise, read off the vertex stage, which does the same work at every
    resolution: per mesh, model and thread count with runs of at least
    LINEARITY_MIN_INVOCATIONS vertex invocations at two resolutions or more, how far its
    slowest resolution's fastest vertex stage (the time the fit reads) exceeds its fastest
    resolution's, max / min - 1. The median and the largest of those spreads, with where
    the largest was; None without such a group. Where the median exceeds the tolerance,
    the same work measured twice differs by more than the target allows, so the sweep
    cannot judge it (seen on a VM that ran at two speeds, docs/benchmarks.md)."""
    groups = {}
    for run in runs:
        point = stage_point(run, "vertex")
        if point and point[0] >= LINEARITY_MIN_INVOCATIONS and point[1] > 0:
            groups.setdefault((run.mesh, run.model, run.threads), []).append(point[1])
    spreads = sorted((max(times) / min(times) - 1, key) for key, times in groups.items()
                     if len(times) >= 2)
    if not spreads:
        return None
    largest, (mesh, model, threads) = spreads[-1]
    return {"median": float(numpy.median([spread for spread, _ in spreads])),
            "largest": largest, "largest_at": f"{mesh}, {model}, {threads_text(threads)}",
            "groups": len(spreads)}


def narrowest_band(xs, ys, upper=None):
    """The line a + b x whose largest relative deviation |y - fit| / fit over the points is
    the smallest of any line's (the relative Chebyshev fit): {"deviation", "ns_per_invocation",
    "intercept_ms"}. The target asks whether a stage's cost is within ±15 % of linear, that
    is whether some line has every run within ±15 % of it; the least-squares line is not
    that line (it weighs every run, not the farthest), so its largest deviation is never
    smaller. `upper`: a deviation some line reaches (the least-squares one's), or None.
    By bisection on the deviation t: a line is within t of every point when
    y / (1 + t) <= a + b x <= y / (1 - t) for each; for a given b the a that fits exists
    when g(b) = max(low - b x) - min(high - b x) <= 0, and g is convex (a maximum of lines
    less a minimum of lines), so a ternary search finds its minimum."""
    order = numpy.argsort(xs)
    xs, ys = xs[order], ys[order]
    span = xs[-1] - xs[0]

    def best_line(t):
        """(g's minimum, b, a) for deviation t: g <= 0 when a line is within t of all."""
        low, high = ys / (1 + t), ys / (1 - t)
        # Any line within t meets the smallest and the largest x's intervals.
        b_low, b_high = (low[-1] - high[0]) / span, (high[-1] - low[0]) / span
        gap = lambda b: numpy.max(low - b * xs) - numpy.min(high - b * xs)  # noqa: E731
        for _ in range(200):
            third = (b_high - b_low) / 3
            if gap(b_low + third) <= gap(b_high - third):
                b_high -= third
            else:
                b_low += third
        b = (b_low + b_high) / 2
        # The middle of the a that fit, so rounding cannot put the line outside.
        a = (numpy.max(low - b * xs) + numpy.min(high - b * xs)) / 2
        return gap(b), b, a

    failing = 0.0
    fitting = upper if upper is not None and upper < 1 and best_line(upper)[0] <= 0 else 0.999
    if best_line(fitting)[0] > 0:
        return None  # no line within 99.9 % of every point, so no band to speak of
    for _ in range(60):
        middle = (fitting + failing) / 2
        if best_line(middle)[0] <= 0:
            fitting = middle
        else:
            failing = middle
    _, b, a = best_line(fitting)
    fitted = a + b * xs
    return {"deviation": float(numpy.max(numpy.abs(ys - fitted) / fitted)),
            "ns_per_invocation": float(b) * 1e6, "intercept_ms": float(a)}


def stage_point(run, stage):
    """(invocations, stage ms) of a run for the linearity fit; None where a counter is missing."""
    invocations, milliseconds = FIT_COUNTERS[stage]
    if not all(counter in run.counters for counter in invocations) or \
            milliseconds not in run.stage_minima:
        return None
    return sum(run.counters[counter] for counter in invocations), run.stage_minima[milliseconds]


def load_figure_type():
    """matplotlib's Figure on the Agg backend: the report writes files only, no display is
    needed and none may exist. Figures made without pyplot are freed like any object."""
    try:
        import matplotlib
    except ImportError:
        raise ReportError(f"needs matplotlib, which {sys.executable} cannot import (Debian: "
                          "apt-get install python3-matplotlib, for /usr/bin/python3)") from None
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    return Figure


def plot_against_density(axes, runs, value, label, color, name_meshes=True):
    """The sphere runs as one line and the named meshes as markers, against triangles per
    covered pixel; value(run) is the y, or None to leave a run out. name_meshes=False leaves
    the markers unlabelled, for a series whose names another one already shows."""
    points = [(run.per_covered_pixel("triangles"), value(run), run) for run in runs]
    points = [point for point in points if point[0] and point[1] is not None]
    spheres = sorted((x, y) for x, y, run in points if run.is_sphere)
    if spheres:
        axes.plot(*zip(*spheres), marker="o", color=color, label=label)
        label = None  # one legend entry per series
    for x, y, run in points:
        if not run.is_sphere:
            axes.plot([x], [y], marker="D", linestyle="none", color=color, label=label)
            label = None
            if name_meshes:
                axes.annotate(run.mesh, (x, y), textcoords="offset points", xytext=(5, 4),
                              fontsize=8)


def plot_costs(figure_type, runs, results, out):
    """cost_vs_density_<family>_<W>x<H>_t<n>.png for every crossover group."""
    names = []
    for result in results:
        family, resolution, threads = result["family"], result["resolution"], result["threads"]
        evaluations = result.get("evaluations", LIGHTING)
        figure = figure_type(figsize=(8, 5.5))
        axes = figure.subplots()
        for evaluation, color in zip(evaluations, EVALUATION_COLORS.values()):
            plot_against_density(axes, [run for run in runs if run.resolution == resolution
                                        and run.threads == threads
                                        and run.model == f"{family}.{evaluation}"],
                                 lambda run: run.frame_ms, evaluation, color)
        if result["triangles_per_pixel"]:
            axes.axvline(result["triangles_per_pixel"], color="grey", linestyle="--",
                         label=f"crossover: {result['triangles_per_pixel']:.3g} tri/px")
        else:
            axes.plot([], [], " ", label=crossover_note(result))
        what = ("lighting" if tuple(evaluations) == LIGHTING else "shading")
        axes.set(xscale="log", yscale="log", xlabel="triangles per covered pixel",
                 ylabel="frame time (ms)",
                 title=f"{family}: {evaluations[0]} against {evaluations[1]} {what}, "
                       f"{resolution}, {threads_text(threads)}")
        kind = "" if tuple(evaluations) == LIGHTING else "samples_"
        name = f"cost_vs_density_{kind}{family}_{resolution}_t{threads}.png"
        names.append(save(figure, axes, out, name))
    return names


def plot_stages(figure_type, runs, resolution, threads, out):
    """Stacked stage times of every (mesh, model), the tile pass's idle time on top where
    the runs have it: milliseconds, then shares of the frame."""
    chosen = [run for run in runs if run.resolution == resolution and run.threads == threads
              and all(stage in run.counters for stage in STAGES)]
    if not chosen:
        return None
    parts = [*STAGES, IDLE] if any(IDLE in run.counters for run in chosen) else STAGES
    figure = figure_type(figsize=(max(8, 0.35 * len(chosen)), 10))
    absolute, share = figure.subplots(2, 1, sharex=True)
    positions = range(len(chosen))
    totals = [sum(run.counters.get(part, 0.0) for part in parts) or 1 for run in chosen]
    absolute_bottom, share_bottom = [0.0] * len(chosen), [0.0] * len(chosen)
    for index, stage in enumerate(parts):
        milliseconds = [run.counters.get(stage, 0.0) for run in chosen]
        shares = [100 * ms / total for ms, total in zip(milliseconds, totals)]
        absolute.bar(positions, milliseconds, bottom=absolute_bottom, color=f"C{index}",
                     label=stage.removesuffix("_ms"))
        share.bar(positions, shares, bottom=share_bottom, color=f"C{index}")
        absolute_bottom = [b + ms for b, ms in zip(absolute_bottom, milliseconds)]
        share_bottom = [b + s for b, s in zip(share_bottom, shares)]
    absolute.set(ylabel="stage time (ms)",
                 title=f"Stage times at {resolution}, {threads_text(threads)}")
    share.set(ylabel="share of the stage sum (%)", ylim=(0, 100))
    share.set_xticks(list(positions), [f"{run.mesh}  {run.model}" for run in chosen],
                     rotation=90, fontsize=7)
    return save(figure, absolute, out, f"stages_{resolution}_t{threads}.png")


def plot_thread_scaling(figure_type, runs, resolution, out, notes):
    """Speed-up over one thread against density, per model and thread count."""
    at_resolution = [run for run in runs if run.resolution == resolution]
    one_thread = {(run.mesh, run.model): run.frame_ms for run in at_resolution if run.threads == 1}
    thread_counts = sorted({run.threads for run in at_resolution} - {1})
    if not one_thread or not thread_counts:
        notes.append(f"{resolution}: not both 1-thread and multi-thread runs; "
                     "no thread_scaling.png")
        return None
    figure = figure_type(figsize=(8, 5.5))
    axes = figure.subplots()
    models = sorted({run.model for run in at_resolution}, key=model_order)
    for model_index, model in enumerate(models):
        for threads in thread_counts:
            plot_against_density(axes, [run for run in at_resolution if run.model == model
                                        and run.threads == threads],
                                 lambda run: one_thread[(run.mesh, run.model)] / run.frame_ms
                                 if (run.mesh, run.model) in one_thread else None,
                                 f"{model}, {threads_text(threads)}", f"C{model_index}",
                                 name_meshes=model_index == 0 and threads == thread_counts[0])
    for threads in thread_counts:
        axes.axhline(threads, color="grey", linestyle=":",
                     label=f"ideal for {threads_text(threads)}")
    axes.set(xscale="log", xlabel="triangles per covered pixel", ylabel="speed-up over 1 thread",
             title=f"Thread scaling at {resolution}")
    return save(figure, axes, out, "thread_scaling.png")


def plot_linearity(figure_type, fits, out):
    """Per stage and thread count, two panels: stage time against invocations with the
    narrowest band's line (solid, the one the target is judged by) and the least-squares one
    (dotted), on linear axes, where a line looks like one; and each point's deviation from
    the band's line (log x, so the small runs are visible) against the tolerance. The
    deviation axis spans twice the tolerance or the largest judged deviation, so the band
    stays legible however far the smallest, unjudged runs are off."""
    if not fits:
        return None
    thread_counts = sorted({fit["threads"] for fit in fits})
    models = sorted({fit["model"] for fit in fits}, key=model_order)  # as thread_scaling.png
    stages = [stage for stage in ("vertex", "shading") if any(f["stage"] == stage for f in fits)]
    figure = figure_type(figsize=(7 * len(thread_counts), 9 * len(stages)))
    grid = figure.subplots(2 * len(stages), len(thread_counts), squeeze=False)
    for row, stage in enumerate(stages):
        invocations = " + ".join(FIT_COUNTERS[stage][0])
        for column, threads in enumerate(thread_counts):
            data_axes, deviation_axes = grid[2 * row][column], grid[2 * row + 1][column]
            deviation_limit = 200 * LINEARITY_TOLERANCE
            for fit in fits:
                if fit["stage"] != stage or fit["threads"] != threads:
                    continue
                color = f"C{models.index(fit['model'])}"
                xs, ys = zip(*sorted(fit["data"]))
                judged_line = fit["band"] or fit  # no band: no line within 99.9 % of all
                line = [judged_line["intercept_ms"] + judged_line["ns_per_invocation"] * 1e-6 * x
                        for x in xs]
                least_squares = [fit["intercept_ms"] + fit["ns_per_invocation"] * 1e-6 * x
                                 for x in (xs[0], xs[-1])]
                band = fit["band"]["deviation"] if fit["band"] else None
                data_axes.plot(xs, ys, "o", color=color, label=(
                    f"{fit['model']}: b = {judged_line['ns_per_invocation']:.3g} ns, "
                    f"a = {judged_line['intercept_ms']:.3g} ms, within ±{number(band, '.1%')}; "
                    f"least squares: max deviation {number(fit['max_relative_deviation'], '.1%')}"))
                data_axes.plot([xs[0], xs[-1]], [line[0], line[-1]], "-", color=color)
                data_axes.plot([xs[0], xs[-1]], least_squares, ":", color=color)
                deviation_axes.plot(xs, [100 * (y - f) / f if f > 0 else math.nan
                                         for y, f in zip(ys, line)], "o", color=color)
                if band is not None:
                    deviation_limit = max(deviation_limit, 110 * band)
            data_axes.set(xlabel=invocations, ylabel=FIT_COUNTERS[stage][1],
                          title=f"{stage} stage, {threads_text(threads)}: y = a + b x "
                                "(dotted: least squares)")
            if data_axes.get_legend_handles_labels()[0]:  # a thread count may lack this stage
                data_axes.legend(fontsize=7)
            for bound in (-100 * LINEARITY_TOLERANCE, 100 * LINEARITY_TOLERANCE):
                deviation_axes.axhline(bound, color="grey", linestyle=":")
            deviation_axes.axvline(LINEARITY_MIN_INVOCATIONS, color="grey", linestyle="--")
            deviation_axes.set(xscale="log", xlabel=invocations, ylabel="(y − line) / line (%)",
                               ylim=(-deviation_limit, deviation_limit),
                               title="deviation from the narrowest band's line (judged right "
                                     "of the dashed line)")
    return save(figure, None, out, "linearity.png")


def save(figure, legend_axes, out, name):
    if legend_axes is not None:
        legend_axes.legend(fontsize=8)
    figure.tight_layout()
    figure.savefig(out / name, dpi=100)
    return name


def threads_text(threads):
    return "1 thread" if threads == 1 else f"{threads} threads"


def number(value, spec=".3g"):
    return "—" if value is None else format(value, spec)


def table(header, rows):
    if not rows:
        return ["None could be computed; *Left out* says why.", ""]
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header),
            *("| " + " | ".join(row) + " |" for row in rows), ""]


def crossover_sentences(results):
    """How each family's crossover moves with resolution, at the most threads and at 1."""
    sentences = []
    most_threads = max((result["threads"] for result in results), default=1)
    for family in dict.fromkeys(result["family"] for result in results):
        for threads in sorted({1, most_threads}, reverse=True):
            steps = [f"{result['triangles_per_pixel']:.3g} at {result['resolution']}"
                     for result in results if result["family"] == family
                     and result["threads"] == threads and result["triangles_per_pixel"]]
            if len(steps) >= 2:
                sentences.append(f"{family}, {threads_text(threads)}: the crossover moves from "
                                 f"{', '.join(steps[:-1])} to {steps[-1]} triangles per covered "
                                 "pixel.")
    return sentences


def readme(path, context, runs, results, sampling, fits, spread, images, notes):
    largest = largest_resolution(runs)
    machine = (f"{context.get('host_name', 'an unknown host')} ({context.get('num_cpus', '?')} "
               f"CPUs at {context.get('mhz_per_cpu', '?')} MHz)")
    lines = ["# Sweep benchmark report", "",
             f"From `{path}`: {len(runs)} runs, measured on {machine} on "
             f"{context.get('date', 'an unknown date')}; Google Benchmark's own build type "
             f"{context.get('library_build_type', 'unknown')} (not shadelab's); executable "
             f"`{context.get('executable', 'unknown')}`.", "",
             "## Crossover", "",
             "Triangles (and vertices) per covered pixel of the sphere series at which "
             "per-fragment lighting becomes cheaper than per-vertex lighting. Between the two "
             "spheres around it, both frame times are taken as straight lines in log-log (log "
             "frame time linear in log density), as the cost plots draw them: the crossover is "
             "where those two segments cross, the plots' dashed line.", ""]
    lines += table(["family", "resolution", "threads", "triangles/pixel", "vertices/pixel", "note"],
                   [[r["family"], r["resolution"], str(r["threads"]),
                     number(r["triangles_per_pixel"]), number(r["vertices_per_pixel"]),
                     crossover_note(r)] for r in results])
    lines += [*crossover_sentences(results), ""]
    if sampling:
        lines += ["## Per pixel against per sample (4 samples)", "",
                  "The same crossover for per-fragment Phong into a 4-sample framebuffer, "
                  "shaded once per pixel (per-pixel-4x) and once per covered sample "
                  "(per-sample-4x, min_sample_shading 1): the density at which shading per "
                  "sample would become the cheaper, and the range over the spheres of its "
                  "frame time over per-pixel shading's. As triangles shrink below a pixel, "
                  "each covers fewer of a pixel's samples and the two converge.", ""]
        lines += table(["family", "resolution", "threads", "triangles/pixel",
                        "per-sample / per-pixel", "note"],
                       [[r["family"], r["resolution"], str(r["threads"]),
                         number(r["triangles_per_pixel"]),
                         f"{r['cost_ratio'][0]:.2f} to {r['cost_ratio'][1]:.2f}",
                         crossover_note(r)] for r in sampling])
    lines += ["## Linearity", "",
              f"y = a + b x, y being each run's fastest repetition of the stage, over the runs "
              f"with x ≥ {LINEARITY_MIN_INVOCATIONS} invocations. The target (±"
              f"{LINEARITY_TOLERANCE:.0%} of linear) asks whether some line has every run "
              f"within ±{LINEARITY_TOLERANCE:.0%} of it, so it is judged by the narrowest band: "
              f"the line whose largest |y − line| / line is the smallest of any line's, and that "
              f"largest deviation. The least-squares line on the relative residuals "
              f"(y − fit) / y is shown beside it, with its own largest deviation, which is never "
              f"smaller: it weighs every run, not the farthest.", ""]

    def within(band):
        # No band: no line keeps every run within 99.9 % (narrowest_band), the worst case.
        return "yes" if band and band["deviation"] <= LINEARITY_TOLERANCE else "**no**"

    def band_number(band, key, form):
        return number(band[key] if band else None, form)

    if spread:
        lines += [f"Noise: the vertex stage does the same work at every resolution, yet a mesh's "
                  f"fastest vertex stage differs between its resolutions by a median of "
                  f"{spread['median']:.1%} (at most {spread['largest']:.1%}: "
                  f"{spread['largest_at']}) over {spread['groups']} meshes × models × thread "
                  f"counts. Deviations from linear up to about that are this machine's noise.",
                  ""]
        if spread["median"] > LINEARITY_TOLERANCE:
            lines += [f"**This sweep cannot judge ±{LINEARITY_TOLERANCE:.0%}**: in half of the "
                      f"groups or more, the same work measured at two resolutions differs by "
                      f"more than that, so a cost exactly linear would read as off the line. "
                      f"Run it again on a quieter machine (docs/benchmarks.md).", ""]
    lines += table(["model", "stage", "threads", "band: b (ns/invocation)", "band: a (ms)",
                    "narrowest band", f"within ±{LINEARITY_TOLERANCE:.0%}",
                    "least squares: b", "least squares: a", "its max deviation", "points"],
                   [[f["model"], f["stage"], str(f["threads"]),
                     band_number(f["band"], "ns_per_invocation", ".3g"),
                     band_number(f["band"], "intercept_ms", ".4f"),
                     ("±" if f["band"] else "") + band_number(f["band"], "deviation", ".1%"),
                     within(f["band"]),
                     number(f["ns_per_invocation"]), number(f["intercept_ms"], ".4f"),
                     number(f["max_relative_deviation"], ".1%"), str(f["points"])] for f in fits])

    kinds = [f for f in fits if f.get("by_batch_kind")]
    if kinds:
        lines += ["", "The shading's cost per lane by the kind of batch it was shaded in "
                  "(a batch of quads from several triangles reads each quad's triangle data "
                  "and spreads it over the quad's lanes; one of one triangle's quads reads it "
                  "once): y = a + b1 x1 + b2 x2, x1 and x2 the lanes of each kind "
                  f"(`{MULTI_TRIANGLE_LANES}`), fitted as the least-squares line is. Where b2 "
                  "exceeds b1, the cost per lane rises as the triangles shrink, which one line "
                  "cannot follow. A model, not a measurement of each kind: b2 − b1 also takes "
                  "whatever else grows with the number of small triangles. Its largest "
                  "deviation against the least-squares line's says how much of the deviation "
                  "from one line it accounts for (docs/benchmarks.md).", ""]
        lines += table(["model", "threads", "b1: one triangle (ns/lane)",
                        "b2: several (ns/lane)", "b2 / b1", "a (ms)", "max deviation",
                        "least-squares line's"],
                       [[f["model"], str(f["threads"]),
                         number(k["ns_per_lane_one_triangle"]),
                         number(k["ns_per_lane_multi_triangle"]),
                         number(k["ns_per_lane_multi_triangle"] / k["ns_per_lane_one_triangle"]
                                if k["ns_per_lane_one_triangle"] > 0 else None, ".2f"),
                         number(k["intercept_ms"], ".4f"),
                         number(k["max_relative_deviation"], ".1%"),
                         number(f["max_relative_deviation"], ".1%")]
                        for f in kinds for k in [f["by_batch_kind"]]])

    def helper_ratio(run):
        helpers, fragments = run.counters.get("helpers"), run.counters.get("fs_invocations")
        return number(helpers / fragments if helpers is not None and fragments else None, ".2f")

    per_run = [*STAGES, *([IDLE] if any(IDLE in run.counters for run in runs) else []),
               "ns_per_vertex", "ns_per_fragment"]
    lines += [f"## Runs at {largest}", ""]
    lines += table(["mesh", "model", "threads", "frame ms", *per_run, "helpers/fragments"],
                   [[run.mesh, run.model, str(run.threads), number(run.frame_ms),
                     *(number(run.counters.get(counter)) for counter in per_run),
                     helper_ratio(run)] for run in runs if run.resolution == largest])
    if notes:
        lines += ["## Left out", "", *(f"- {note}" for note in notes), ""]
    lines += ["## Plots", "", *(f"![{image}]({image})\n" for image in images)]
    return "\n".join(lines)


def write_report(path, out):
    """Reads path, writes the report into out; returns the plots' names and the notes."""
    notes = []
    context, runs = load_runs(path, notes)
    results = crossovers(runs, notes)
    sampling = crossovers(runs, notes, SAMPLING)
    fits = linearity(runs, notes)
    spread = vertex_stage_spread(runs)
    figure_type = load_figure_type()
    if out.exists() and not out.is_dir():
        raise ReportError(f"{out}: not a folder, so it cannot hold the report")
    try:
        out.mkdir(parents=True, exist_ok=True)
        images = plot_costs(figure_type, runs, results + sampling, out)
        largest = largest_resolution(runs)
        for resolution in dict.fromkeys([largest, "256x256"]):
            threads = [run.threads for run in runs if run.resolution == resolution]
            if threads:
                images.append(plot_stages(figure_type, runs, resolution, max(threads), out))
        images.append(plot_thread_scaling(figure_type, runs, largest, out, notes))
        images.append(plot_linearity(figure_type, fits, out))
        images = [image for image in images if image]
        summary = {"crossovers": results, "sample_crossovers": sampling,
                   "linearity": [{key: value for key, value in fit.items() if key != "data"}
                                 for fit in fits],
                   "vertex_stage_spread": spread, "runs": len(runs), "notes": notes}
        (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        (out / "README.md").write_text(readme(path, context, runs, results, sampling, fits,
                                              spread, images, notes),
                                       encoding="utf-8")
    except OSError as error:
        raise ReportError(f"{error.filename or out}: cannot write: {error.strerror}") from None
    return images, notes


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", help="Google Benchmark JSON output of the sweep benchmark")
    parser.add_argument("-o", "--output", required=True, type=Path, metavar="REPORT_DIR",
                        help="folder for README.md, summary.json and the plots (created)")
    arguments = parser.parse_args()
    try:
        images, notes = write_report(arguments.results, arguments.output)
    except ReportError as error:
        print(f"{PROGRAM}: {error}", file=sys.stderr)
        return 1
    left_out = f"; {len(notes)} things left out, listed in README.md" if notes else ""
    print(f"{PROGRAM}: wrote {arguments.output / 'README.md'}, summary.json and "
          f"{len(images)} plots{left_out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
