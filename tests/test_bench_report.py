#!/usr/bin/env python3
"""tools/bench_report.py, run as a program on tests/data/bench/sweep_small.json and on
variants of it: every plot is a PNG; summary.json's crossovers and linearity fits equal the
values computed here, independently, from the JSON's own numbers; aggregates and missing
counters are handled; bad input is a one-line error naming the file, with exit status 1.
On a sparse sweep, its cost plot (drawn by the script loaded as a module) has the crossover's
dashed line where the two evaluations' plotted curves cross.

Run with the interpreter that has matplotlib (Debian: /usr/bin/python3 with
python3-matplotlib); the script is run with the same interpreter as this test.
"""
import importlib.util
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCRIPT = ROOT / "tools" / "bench_report.py"
SAMPLE = ROOT / "tests" / "data" / "bench" / "sweep_small.json"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
RELATIVE_TOLERANCE = 1e-9

# What the sample holds, so which plots the report must draw.
FAMILIES = ["phong", "diffuse"]
RESOLUTIONS = ["256x256", "1920x1080"]
THREADS = [1, 2]
EXPECTED_PLOTS = [f"cost_vs_density_{family}_{resolution}_t{threads}.png"
                  for family in FAMILIES for resolution in RESOLUTIONS for threads in THREADS] + [
    "stages_1920x1080_t2.png", "stages_256x256_t2.png", "thread_scaling.png", "linearity.png"]


def report_command(results, out):
    return [sys.executable, str(SCRIPT), str(results), "-o", str(out)]


def report_environment(folder):
    """matplotlib keeps its font cache in this test's folder: a HOME that cannot be written
    (as under some ctest runs) would otherwise add a warning to the stderr checked here."""
    return dict(os.environ, MPLCONFIGDIR=str(folder / "matplotlib"))


def sweep_iterations(document):
    """The sweep entries the report must read: (mesh, resolution, model, threads, entry)."""
    runs = []
    for entry in document["benchmarks"]:
        if entry["name"].startswith("sweep/") and entry["run_type"] == "iteration":
            _, mesh, resolution, model, threads, _ = entry["name"].split("/")
            runs.append((mesh, resolution, model, int(threads.removeprefix("threads:")), entry))
    return runs


def loglog_crossing(x0, x1, first, second):
    """The x where two straight segments in log-log space over [x0, x1] cross, as the cost
    plots draw them between two spheres: first and second are each (y at x0, y at x1). Each
    segment is ln y = m ln x + c; the crossing solves m1 u + c1 = m2 u + c2 for u = ln x."""
    u0, u1 = math.log(x0), math.log(x1)
    slopes = [(math.log(y1) - math.log(y0)) / (u1 - u0) for y0, y1 in (first, second)]
    intercepts = [math.log(y0) - m * u0 for (y0, _), m in zip((first, second), slopes)]
    return math.exp((intercepts[1] - intercepts[0]) / (slopes[0] - slopes[1]))


def expected_crossover(runs, family, resolution, threads, count):
    """The crossover (docs/benchmarks.md) written again: spheres sorted by count / covered pixels,
    the last change from per-vertex slower to per-fragment slower with per-vertex never faster
    after it, where the two frame times' straight log-log segments cross. Returns (x or None,
    the sorted x of the spheres)."""
    frame = {(mesh, model): entry for mesh, res, model, t, entry in runs
             if mesh.startswith("sphere-") and res == resolution and t == threads}
    series = []
    for mesh in {mesh for mesh, _ in frame}:
        per_vertex = frame[(mesh, family + ".per-vertex")]
        per_fragment = frame[(mesh, family + ".per-fragment")]
        series.append((per_vertex[count] / per_vertex["covered_pixels"],
                       per_vertex["real_time"], per_fragment["real_time"]))
    series.sort()
    last_negative = max((i for i, (_, v, f) in enumerate(series) if v < f), default=None)
    if last_negative is None or last_negative + 1 == len(series):
        return None, [x for x, _, _ in series]
    (x0, v0, f0), (x1, v1, f1) = series[last_negative], series[last_negative + 1]
    return loglog_crossing(x0, x1, (v0, v1), (f0, f1)), [x for x, _, _ in series]


def expected_fit(points):
    """y = a + b x by the weighted normal equations, weights 1 / y^2 (least squares on the
    relative residuals), over the points with x >= 10000; the largest |y - fit| / fit over
    those points; and how many there are."""
    judged = [(x, y) for x, y in points if x >= 10000 and y > 0]
    w = [1 / (y * y) for _, y in judged]
    sum_w = sum(w)
    sum_x = sum(wi * x for wi, (x, _) in zip(w, judged))
    sum_y = sum(wi * y for wi, (_, y) in zip(w, judged))
    sum_xx = sum(wi * x * x for wi, (x, _) in zip(w, judged))
    sum_xy = sum(wi * x * y for wi, (x, y) in zip(w, judged))
    b = (sum_w * sum_xy - sum_x * sum_y) / (sum_w * sum_xx - sum_x * sum_x)
    a = (sum_y - b * sum_x) / sum_w
    deviation = max(abs(y - (a + b * x)) / (a + b * x) for x, y in judged)
    return a, b, deviation, len(judged)


def line_within(judged, deviation):
    """Whether some line a + b x has every judged (x, y) within the relative deviation:
    y / (1 + deviation) <= a + b x <= y / (1 - deviation). The lines that do form a convex
    polygon in (a, b), bounded since the x differ, so it has a corner where two of the
    constraints' boundaries cross when it is not empty: every crossing is tried."""
    bounds = [(x, y / (1 + deviation), y / (1 - deviation)) for x, y in judged]
    boundaries = [(x, value) for x, low, high in bounds for value in (low, high)]
    for i, (x1, c1) in enumerate(boundaries):
        for x2, c2 in boundaries[i + 1:]:
            if x1 == x2:
                continue
            b = (c2 - c1) / (x2 - x1)
            a = c1 - b * x1
            if all(low * (1 - 1e-12) <= a + b * x <= high * (1 + 1e-12) for x, low, high in bounds):
                return True
    return False


def scaled_per_fragment_times(document, factor):
    """A copy of the sample with every per-fragment frame time multiplied by factor."""
    copy = json.loads(json.dumps(document))
    for entry in copy["benchmarks"]:
        if ".per-fragment/" in entry["name"]:
            entry["real_time"] *= factor
    return copy


STAGE_COUNTERS = ["vertex_ms", "setup_bin_ms", "raster_ms", "shading_ms", "output_ms"]


def scaled_stages(entry, factor):
    return {stage: entry[stage] * factor for stage in STAGE_COUNTERS if stage in entry}


def with_repetitions(document):
    """The sample as --benchmark_repetitions=3 would write it, each entry the median of its
    three repetitions by frame time, slower then faster around it (the other way round for
    per-fragment, so that reading any other repetition moves the crossover), then aggregates
    that are wrong on purpose, since the report must not read them when there are iterations.
    The median frame's stage times are 3 times the entry's, and the others' once and twice
    them: the linearity fit must take each stage's minimum, which is the entry's (its
    median is twice the entry's)."""
    copy = json.loads(json.dumps(document))
    entries = []
    for entry in copy["benchmarks"]:
        scales = (0.8, 1.3) if ".per-fragment/" in entry["name"] else (1.3, 0.8)
        entries += [dict(entry, real_time=entry["real_time"] * scales[0], repetition_index=0),
                    dict(entry, **scaled_stages(entry, 3.0), repetition_index=1),
                    dict(entry, **scaled_stages(entry, 2.0),
                         real_time=entry["real_time"] * scales[1], repetition_index=2)]
        for statistic, scale in [("median", 5.0), ("mean", 7.0)]:
            entries.append(dict(entry, name=f"{entry['name']}_{statistic}", run_type="aggregate",
                                aggregate_name=statistic, real_time=entry["real_time"] * scale))
    copy["benchmarks"] = entries
    return copy


def aggregates_only(document):
    """The sample as --benchmark_report_aggregates_only would write it: a _median equal to the
    entry and a _mean that is wrong on purpose."""
    copy = json.loads(json.dumps(document))
    copy["benchmarks"] = [
        dict(entry, name=f"{entry['name']}_{statistic}", run_type="aggregate",
             aggregate_name=statistic, real_time=entry["real_time"] * scale)
        for entry in copy["benchmarks"] for statistic, scale in [("median", 1.0), ("mean", 7.0)]]
    return copy


def with_one_slow_run(document):
    """The sample with the bunny's diffuse per-fragment shading at 256x256 made slower, 1.2
    times on 1 thread and 1.45 times on 2: a run off the line in the middle of the sweep, as
    the dragon's levels are in a real one. On 1 thread the least-squares line misses it by
    20 % and the narrowest band is 12 %; on 2 threads both are over 15 % (36 % and 18 %)."""
    copy = json.loads(json.dumps(document))
    for entry in copy["benchmarks"]:
        if entry["name"].startswith("sweep/bunny/256x256/diffuse.per-fragment/"):
            entry["shading_ms"] *= 1.2 if "/threads:1/" in entry["name"] else 1.45
    return copy


def with_noisy_vertex_stage(document):
    """The sample with every vertex stage at 1920x1080 taking 1.4 times as long: the same work
    at two resolutions then differs by about 40 %, more than the ±15 % the target allows,
    as on a machine whose speed changes between runs."""
    copy = json.loads(json.dumps(document))
    for entry in copy["benchmarks"]:
        if "/1920x1080/" in entry["name"]:
            entry["vertex_ms"] *= 1.4
    return copy


# The per-fragment shading of with_batch_kinds: a ms, b1 and b2 ms per lane in batches of
# one triangle and of several.
BATCH_KIND_COSTS = (0.01, 4e-6, 6e-6)


def with_batch_kinds(document):
    """The sample with multi_triangle_lanes on every entry (the share of lanes shaded in
    batches of several triangles growing as the mesh's triangles shrink on screen) and the
    per-fragment shading times made a + b1 x1 + b2 x2 (BATCH_KIND_COSTS) over each run's
    lanes of the two kinds, times 0.94 to 1.06 in turn (per-fragment run by run) so that no
    fit is exact."""
    copy = json.loads(json.dumps(document))
    a, b_one, b_multi = BATCH_KIND_COSTS
    per_fragment = 0
    for entry in copy["benchmarks"]:
        if not entry["name"].startswith("sweep/"):
            continue  # the sample's one other benchmark, which the report does not read
        lanes = entry["fs_invocations"] + entry["helpers"]
        pixels_per_triangle = entry["covered_pixels"] / entry["triangles"]
        entry["multi_triangle_lanes"] = float(round(lanes / (1 + pixels_per_triangle / 8)))
        if ".per-fragment/" in entry["name"]:
            multi = entry["multi_triangle_lanes"]
            entry["shading_ms"] = (a + b_one * (lanes - multi) + b_multi * multi) * \
                (1 + 0.03 * (per_fragment % 5 - 2))
            per_fragment += 1
    return copy


def with_one_share_of_batch_kinds(document):
    """with_batch_kinds with half of every run's lanes in batches of several triangles: the
    two kinds are proportional in every run, so they cannot be told apart and there is no
    split by kind."""
    copy = with_batch_kinds(document)
    for entry in copy["benchmarks"]:
        if entry["name"].startswith("sweep/"):
            entry["multi_triangle_lanes"] = (entry["fs_invocations"] + entry["helpers"]) / 2
    return copy


def with_batch_kind_lanes_out_of_range(document):
    """with_batch_kinds with the bunny's diffuse per-fragment run at 1920x1080 on 1 thread
    counting more lanes in batches of several triangles than it shaded in all."""
    copy = with_batch_kinds(document)
    for entry in copy["benchmarks"]:
        if entry["name"].startswith("sweep/bunny/1920x1080/diffuse.per-fragment/threads:1/"):
            entry["multi_triangle_lanes"] = entry["fs_invocations"] + entry["helpers"] + 4
    return copy


def expected_batch_kind_fit(rows):
    """y = a + b1 x1 + b2 x2 over rows (x1, x2, y) by the normal equations, weights 1 / y^2,
    solved by Cramer's rule; with the largest |y - fit| / fit."""
    columns = [lambda r: 1.0, lambda r: r[0], lambda r: r[1]]
    normal = [[sum(f(r) * g(r) / r[2] ** 2 for r in rows) for g in columns] for f in columns]
    right = [sum(f(r) * r[2] / r[2] ** 2 for r in rows) for f in columns]

    def determinant(m):
        return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))

    whole = determinant(normal)
    a, b_one, b_multi = (determinant([[right[i] if j == k else normal[i][j] for j in range(3)]
                                      for i in range(3)]) / whole for k in range(3))
    deviation = max(abs(y - (a + b_one * x1 + b_multi * x2)) / (a + b_one * x1 + b_multi * x2)
                    for x1, x2, y in rows)
    return a, b_one, b_multi, deviation


def expected_vertex_stage_spread(runs):
    """The vertex stage's spread between resolutions written again: per mesh, model and thread
    count with at least 10000 vertex invocations, max / min - 1 of its vertex_ms over the
    resolutions; returns the sorted spreads."""
    groups = {}
    for mesh, _, model, threads, entry in runs:
        if entry["vs_invocations"] >= 10000:
            groups.setdefault((mesh, model, threads), []).append(entry["vertex_ms"])
    return sorted(max(times) / min(times) - 1 for times in groups.values() if len(times) > 1)


def without_counters(document):
    """The sample without covered_pixels for the bunny and without helpers anywhere, and
    without idle_ms, as results from before the tile pass's idle time was split off."""
    copy = json.loads(json.dumps(document))
    for entry in copy["benchmarks"]:
        entry.pop("helpers", None)
        entry.pop("idle_ms", None)
        if entry["name"].startswith("sweep/bunny/"):
            entry.pop("covered_pixels", None)
    return copy


# A sweep as sparse as a new user's first one: Phong at 1280x720 on 2 threads, the sweep's
# spheres of 16, 64, 256 and 1024 subdivisions (480, 8k, 131k and 2.1M triangles), with
# (mesh, subdivisions, covered pixels, per-vertex ms, per-fragment ms) each. Between the 8k
# and the 131k sphere the frame times differ by 4 and 8 ms but by factors of 3 and 1.67, so
# interpolating the difference and following the plotted log-log segments disagree widely.
SPARSE_SPHERES = [("sphere-480", 16, 318000, 1.6, 5.5), ("sphere-8k", 64, 329000, 2.0, 6.0),
                  ("sphere-131k", 256, 329800, 20.0, 12.0),
                  ("sphere-2m", 1024, 329850, 250.0, 95.0)]


def sparse_sweep():
    """SPARSE_SPHERES as Google Benchmark JSON: frame times and the counts the crossover
    reads (a UV sphere of n x n has 2 n (n - 1) triangles and n (n - 1) + 2 vertices)."""
    entries = []
    for mesh, n, covered, per_vertex, per_fragment in SPARSE_SPHERES:
        triangles = 2 * n * (n - 1)
        for evaluation, frame_ms in [("per-vertex", per_vertex), ("per-fragment", per_fragment)]:
            entries.append({"name": f"sweep/{mesh}/1280x720/phong.{evaluation}/threads:2/"
                                    "real_time",
                            "run_type": "iteration", "real_time": frame_ms, "time_unit": "ms",
                            "triangles": triangles, "vertices": n * (n - 1) + 2,
                            "covered_pixels": covered})
    return {"context": {"host_name": "synthetic-sparse-sweep",
                        "executable": "invented numbers for tests/test_bench_report.py"},
            "benchmarks": entries}


# The same spheres into 4 samples, per pixel and per sample (ms): per sample costs 3.1 times
# per pixel on the coarsest sphere and 1.2 times on the finest, and never less.
SAMPLED_SPHERES = [(4.0, 12.4), (5.0, 12.0), (30.0, 45.0), (300.0, 360.0)]


def sampled_sweep():
    """sparse_sweep() with SAMPLED_SPHERES' per-pixel-4x and per-sample-4x runs added."""
    document = sparse_sweep()
    for (mesh, n, covered, _, _), times in zip(SPARSE_SPHERES, SAMPLED_SPHERES):
        for evaluation, frame_ms in zip(("per-pixel-4x", "per-sample-4x"), times):
            document["benchmarks"].append(
                {"name": f"sweep/{mesh}/1280x720/phong.{evaluation}/threads:2/real_time",
                 "run_type": "iteration", "real_time": frame_ms, "time_unit": "ms",
                 "triangles": 2 * n * (n - 1), "vertices": n * (n - 1) + 2,
                 "covered_pixels": covered})
    return document


def load_report_module():
    """tools/bench_report.py as a module, to look at the figures it draws."""
    spec = importlib.util.spec_from_file_location("bench_report", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def loglog_value(polyline, x):
    """The y of a polyline drawn on log-log axes at x: straight there between its points."""
    (x0, y0), (x1, y1) = next(pair for pair in zip(polyline, polyline[1:])
                              if pair[0][0] <= x <= pair[1][0])
    fraction = (math.log(x) - math.log(x0)) / (math.log(x1) - math.log(x0))
    return math.exp(math.log(y0) + fraction * (math.log(y1) - math.log(y0)))


class BenchReportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.folder = tempfile.TemporaryDirectory()
        folder = Path(cls.folder.name)
        cls.document = json.loads(SAMPLE.read_text())
        cls.runs = sweep_iterations(cls.document)
        inputs = {"sample": SAMPLE}
        variants = {"per_fragment_cheaper": scaled_per_fragment_times(cls.document, 0.01),
                    "per_vertex_cheaper": scaled_per_fragment_times(cls.document, 100.0),
                    "repetitions": with_repetitions(cls.document),
                    "aggregates_only": aggregates_only(cls.document),
                    "one_slow_run": with_one_slow_run(cls.document),
                    "noisy_vertex_stage": with_noisy_vertex_stage(cls.document),
                    "batch_kinds": with_batch_kinds(cls.document),
                    "one_share_of_batch_kinds": with_one_share_of_batch_kinds(cls.document),
                    "batch_kind_lanes_out_of_range":
                        with_batch_kind_lanes_out_of_range(cls.document),
                    "missing_counters": without_counters(cls.document),
                    "sparse_sweep": sparse_sweep(),
                    "sampled_sweep": sampled_sweep()}
        cls.documents = {"sample": cls.document, **variants}
        cls.inputs = inputs
        for name, variant in variants.items():
            inputs[name] = folder / f"{name}.json"
            inputs[name].write_text(json.dumps(variant))
        # The reports are independent, so they run side by side.
        processes = {name: subprocess.Popen(report_command(path, folder / name),
                                            env=report_environment(folder), text=True,
                                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
                     for name, path in inputs.items()}
        cls.results = {}
        for name, process in processes.items():
            stdout, stderr = process.communicate(timeout=600)
            cls.results[name] = (process.returncode, stdout, stderr, folder / name)

    @classmethod
    def tearDownClass(cls):
        cls.folder.cleanup()

    def report(self, name):
        """summary.json and README.md of one report, after checking that it succeeded."""
        returncode, stdout, stderr, out = self.results[name]
        self.assertEqual(returncode, 0, f"{name}: {stderr}")
        self.assertEqual(stderr, "")
        return json.loads((out / "summary.json").read_text()), (out / "README.md").read_text()

    def test_sample_matches_its_description(self):
        self.assertTrue(all(entry["time_unit"] == "ms" for *_, entry in self.runs))
        self.assertEqual(len(self.runs), 6 * 5 * len(RESOLUTIONS) * len(THREADS))
        self.assertEqual(self.report("sample")[0]["runs"], len(self.runs))

    def test_every_plot_is_a_png_and_embedded(self):
        _, readme = self.report("sample")
        out = self.results["sample"][3]
        for name in EXPECTED_PLOTS:
            with self.subTest(plot=name):
                data = (out / name).read_bytes()
                self.assertEqual(data[:8], PNG_SIGNATURE)
                self.assertGreater(len(data), 10000)
                self.assertEqual(data[12:16], b"IHDR")
                width, height = (int.from_bytes(data[offset:offset + 4], "big")
                                 for offset in (16, 20))
                self.assertGreaterEqual(min(width, height), 300)
                self.assertIn(f"]({name})", readme)

    def test_crossovers_equal_the_formula(self):
        summary, readme = self.report("sample")
        crossovers = {(c["family"], c["resolution"], c["threads"]): c
                      for c in summary["crossovers"]}
        self.assertEqual(len(crossovers), len(FAMILIES) * len(RESOLUTIONS) * len(THREADS))
        for family in FAMILIES:
            for resolution in RESOLUTIONS:
                for threads in THREADS:
                    with self.subTest(family=family, resolution=resolution, threads=threads):
                        result = crossovers[(family, resolution, threads)]
                        self.assertIsNone(result["cheaper_everywhere"])
                        for count, key in [("triangles", "triangles_per_pixel"),
                                           ("vertices", "vertices_per_pixel")]:
                            expected, sphere_x = expected_crossover(self.runs, family, resolution,
                                                                    threads, count)
                            # The sample is made so that the crossover lies inside the sweep.
                            self.assertIsNotNone(expected)
                            self.assertTrue(sphere_x[0] < expected < sphere_x[-1])
                            self.assertLessEqual(abs(result[key] - expected),
                                                 RELATIVE_TOLERANCE * expected)
                        self.assertIn(f"| {family} | {resolution} | {threads} | "
                                      f"{result['triangles_per_pixel']:.3g} |", readme)

    def test_crossover_is_where_the_log_log_segments_cross(self):
        summary, readme = self.report("sparse_sweep")
        runs = sweep_iterations(self.documents["sparse_sweep"])
        (result,) = summary["crossovers"]
        for count, key in [("triangles", "triangles_per_pixel"),
                           ("vertices", "vertices_per_pixel")]:
            with self.subTest(count=count):
                expected, sphere_x = expected_crossover(runs, "phong", "1280x720", 2, count)
                self.assertTrue(sphere_x[1] < expected < sphere_x[2])
                self.assertLessEqual(abs(result[key] - expected), RELATIVE_TOLERANCE * expected)
        # Interpolating the difference of the frame times in log x would be far off here.
        (_, n0, c0, v0, f0), (_, n1, c1, v1, f1) = SPARSE_SPHERES[1:3]
        u0, u1 = math.log10(2 * n0 * (n0 - 1) / c0), math.log10(2 * n1 * (n1 - 1) / c1)
        by_difference = 10 ** (u0 + (u1 - u0) * (v0 - f0) / ((v0 - f0) - (v1 - f1)))
        self.assertGreater(result["triangles_per_pixel"], 2 * by_difference)
        self.assertIn("straight lines in log-log", readme)

    def test_crossover_line_is_where_the_plotted_curves_cross(self):
        summary, _ = self.report("sparse_sweep")
        module, figures = load_report_module(), []

        class RecordedFigure(module.load_figure_type()):
            def __init__(self, *args, **kwargs):
                super().__init__(*args, **kwargs)
                figures.append(self)

        notes = []
        _, runs = module.load_runs(self.inputs["sparse_sweep"], notes)
        with tempfile.TemporaryDirectory() as out:
            module.plot_costs(RecordedFigure, runs, module.crossovers(runs, notes), Path(out))
        (axes,) = figures[0].axes
        self.assertEqual((axes.get_xscale(), axes.get_yscale()), ("log", "log"))
        lines = {line.get_label(): line for line in axes.get_lines()}
        crossover = summary["crossovers"][0]["triangles_per_pixel"]
        dashed = lines[f"crossover: {crossover:.3g} tri/px"]
        self.assertEqual((dashed.get_linestyle(), list(dashed.get_xdata())),
                         ("--", [crossover, crossover]))
        per_vertex, per_fragment = (loglog_value(lines[evaluation].get_xydata().tolist(),
                                                 crossover)
                                    for evaluation in ("per-vertex", "per-fragment"))
        self.assertLessEqual(abs(per_vertex - per_fragment), RELATIVE_TOLERANCE * per_fragment)

    def test_no_sign_change_names_the_cheaper_evaluation(self):
        for name, cheaper in [("per_fragment_cheaper", "per-fragment"),
                              ("per_vertex_cheaper", "per-vertex")]:
            summary, readme = self.report(name)
            for result in summary["crossovers"]:
                with self.subTest(variant=name, result=result):
                    self.assertEqual(result["cheaper_everywhere"], cheaper)
                    self.assertIsNone(result["triangles_per_pixel"])
                    self.assertIsNone(result["vertices_per_pixel"])
            self.assertIn(f"{cheaper} is cheaper over the whole sweep", readme)

    def test_per_pixel_against_per_sample(self):
        summary, readme = self.report("sampled_sweep")
        (result,) = summary["sample_crossovers"]
        self.assertEqual(result["evaluations"], ["per-pixel-4x", "per-sample-4x"])
        self.assertEqual(result["cheaper_everywhere"], "per-pixel-4x")
        self.assertIsNone(result["triangles_per_pixel"])
        ratios = [sample / pixel for pixel, sample in SAMPLED_SPHERES]
        self.assertAlmostEqual(result["cost_ratio"][0], min(ratios))
        self.assertAlmostEqual(result["cost_ratio"][1], max(ratios))
        self.assertIn(f"| phong | 1280x720 | 2 | — | {min(ratios):.2f} to {max(ratios):.2f} | "
                      "per-pixel-4x is cheaper over the whole sweep |", readme)
        self.assertIn("cost_vs_density_samples_phong_1280x720_t2.png", readme)
        # The lighting crossover is the sparse sweep's, whatever the multisample runs.
        (lighting,) = summary["crossovers"]
        (sparse,) = self.report("sparse_sweep")[0]["crossovers"]
        self.assertEqual(lighting["triangles_per_pixel"], sparse["triangles_per_pixel"])
        # A sweep without them has no such section.
        self.assertEqual(self.report("sparse_sweep")[0]["sample_crossovers"], [])
        self.assertNotIn("Per pixel against per sample", self.report("sparse_sweep")[1])

    def test_linearity_fits_equal_closed_form_relative_least_squares(self):
        summary, _ = self.report("sample")
        fits = {(fit["model"], fit["threads"]): fit for fit in summary["linearity"]}
        models = {model for _, _, model, _, _ in self.runs}
        self.assertEqual(set(fits), {(model, t) for model in models for t in THREADS})
        for (model, threads), fit in fits.items():
            with self.subTest(model=model, threads=threads):
                per_vertex = model.split(".")[1] == "per-vertex"
                points = [(entry["vs_invocations"], entry["vertex_ms"]) if per_vertex else
                          (entry["fs_invocations"] + entry["helpers"], entry["shading_ms"])
                          for _, _, m, t, entry in self.runs if m == model and t == threads]
                a, b, deviation, judged = expected_fit(points)
                self.assertEqual(fit["stage"], "vertex" if per_vertex else "shading")
                self.assertEqual(fit["points"], judged)
                self.assertLessEqual(abs(fit["ns_per_invocation"] - b * 1e6),
                                     RELATIVE_TOLERANCE * abs(b * 1e6))
                self.assertLessEqual(abs(fit["intercept_ms"] - a), 1e-9 * max(abs(a), 1e-3))
                self.assertLessEqual(abs(fit["max_relative_deviation"] - deviation),
                                     RELATIVE_TOLERANCE * deviation)

    def test_narrowest_band_is_the_smallest_any_line_reaches(self):
        for name in ["sample", "one_slow_run"]:
            summary, _ = self.report(name)
            runs = sweep_iterations(self.documents[name])
            for fit in summary["linearity"]:
                with self.subTest(variant=name, model=fit["model"], threads=fit["threads"]):
                    per_vertex = fit["stage"] == "vertex"
                    judged = [(x, y) for x, y in (
                        (entry["vs_invocations"], entry["vertex_ms"]) if per_vertex else
                        (entry["fs_invocations"] + entry["helpers"], entry["shading_ms"])
                        for _, _, m, t, entry in runs
                        if m == fit["model"] and t == fit["threads"]) if x >= 10000]
                    band = fit["band"]
                    a, b = band["intercept_ms"], band["ns_per_invocation"] * 1e-6
                    reached = max(abs(y - (a + b * x)) / (a + b * x) for x, y in judged)
                    self.assertLessEqual(abs(reached - band["deviation"]),
                                         RELATIVE_TOLERANCE * band["deviation"])
                    self.assertTrue(line_within(judged, band["deviation"] * (1 + 1e-6)))
                    self.assertFalse(line_within(judged, band["deviation"] * (1 - 1e-6)))
                    self.assertLessEqual(band["deviation"], fit["max_relative_deviation"])

    def test_verdict_is_the_narrowest_band(self):
        summary, readme = self.report("one_slow_run")
        fits = {fit["threads"]: fit for fit in summary["linearity"]
                if fit["model"] == "diffuse.per-fragment"}
        self.assertGreater(fits[1]["max_relative_deviation"], 0.15)
        self.assertLess(fits[1]["band"]["deviation"], 0.15)
        self.assertGreater(fits[2]["band"]["deviation"], 0.15)
        for threads, verdict in [(1, "yes"), (2, "**no**")]:
            fit = fits[threads]
            self.assertIn(f"| diffuse.per-fragment | shading | {threads} | "
                          f"{fit['band']['ns_per_invocation']:.3g} | "
                          f"{fit['band']['intercept_ms']:.4f} | "
                          f"±{fit['band']['deviation']:.1%} | {verdict} |", readme)

    def test_shading_by_batch_kind_equals_the_normal_equations(self):
        summary, readme = self.report("batch_kinds")
        runs = sweep_iterations(self.documents["batch_kinds"])
        shading = [fit for fit in summary["linearity"] if fit["stage"] == "shading"]
        self.assertEqual(len(shading), 4)
        for fit in shading:
            with self.subTest(model=fit["model"], threads=fit["threads"]):
                rows = [(entry["fs_invocations"] + entry["helpers"] -
                         entry["multi_triangle_lanes"], entry["multi_triangle_lanes"],
                         entry["shading_ms"]) for _, _, model, threads, entry in runs
                        if model == fit["model"] and threads == fit["threads"]
                        and entry["fs_invocations"] + entry["helpers"] >= 10000]
                a, b_one, b_multi, deviation = expected_batch_kind_fit(rows)
                kind = fit["by_batch_kind"]
                for key, expected in [("intercept_ms", a),
                                      ("ns_per_lane_one_triangle", b_one * 1e6),
                                      ("ns_per_lane_multi_triangle", b_multi * 1e6),
                                      ("max_relative_deviation", deviation)]:
                    self.assertLessEqual(abs(kind[key] - expected), 1e-7 * abs(expected) + 1e-12,
                                         key)
                # Near the costs the variant was made of, which one line fits worse.
                self.assertLess(abs(kind["ns_per_lane_one_triangle"] - 4.0), 0.5)
                self.assertLess(abs(kind["ns_per_lane_multi_triangle"] - 6.0), 0.5)
                self.assertGreater(fit["max_relative_deviation"], deviation + 0.05)
                self.assertIn(f"| {fit['model']} | {fit['threads']} | "
                              f"{kind['ns_per_lane_one_triangle']:.3g} | "
                              f"{kind['ns_per_lane_multi_triangle']:.3g} | ", readme)
                self.assertIn(f"| {kind['max_relative_deviation']:.1%} | "
                              f"{fit['max_relative_deviation']:.1%} |", readme)
        # Results without the counter have no split by kind, and no table of it, silently;
        # results whose runs all have one share of each kind have none either, and a note
        # says why, once per shading fit.
        for name, notes in [("sample", 0), ("one_share_of_batch_kinds", 4)]:
            with self.subTest(variant=name):
                summary, readme = self.report(name)
                self.assertTrue(all(fit["by_batch_kind"] is None for fit in summary["linearity"]))
                self.assertNotIn("b1: one triangle", readme)
                self.assertEqual(sum("no split of the shading by kind of batch" in note
                                     for note in summary["notes"]), notes)

    def test_batch_kind_lanes_out_of_range_are_said_and_not_fitted(self):
        summary, _ = self.report("batch_kind_lanes_out_of_range")
        kinds = {(fit["model"], fit["threads"]): fit["by_batch_kind"]
                 for fit in summary["linearity"] if fit["stage"] == "shading"}
        self.assertIsNone(kinds.pop(("diffuse.per-fragment", 1)))
        self.assertTrue(all(kind is not None for kind in kinds.values()))
        self.assertEqual([note for note in summary["notes"] if "outside 0 to" in note],
                         ["diffuse.per-fragment, 1 thread: `multi_triangle_lanes` is outside 0 "
                          "to the run's lanes in 1 of its runs (first: "
                          "`sweep/bunny/1920x1080/diffuse.per-fragment/threads:1/real_time`); no "
                          "split of the shading by kind of batch"])

    def test_vertex_stage_spread_is_the_noise_and_says_when_it_is_too_large(self):
        for name, too_noisy in [("sample", False), ("noisy_vertex_stage", True)]:
            with self.subTest(variant=name):
                summary, readme = self.report(name)
                spreads = expected_vertex_stage_spread(sweep_iterations(self.documents[name]))
                spread = summary["vertex_stage_spread"]
                median = (spreads[(len(spreads) - 1) // 2] + spreads[len(spreads) // 2]) / 2
                self.assertEqual(spread["groups"], len(spreads))
                self.assertLessEqual(abs(spread["median"] - median), RELATIVE_TOLERANCE * median)
                self.assertLessEqual(abs(spread["largest"] - spreads[-1]),
                                     RELATIVE_TOLERANCE * spreads[-1])
                self.assertEqual(median > 0.15, too_noisy)
                self.assertIn(f"by a median of {median:.1%} (at most {spreads[-1]:.1%}: ", readme)
                self.assertEqual("**This sweep cannot judge ±15%**" in readme, too_noisy)

    def test_median_repetition_or_median_aggregate_stands_for_a_run(self):
        sample, _ = self.report("sample")
        for name in ["repetitions", "aggregates_only"]:
            with self.subTest(variant=name):
                summary, _ = self.report(name)
                self.assertEqual(summary["crossovers"], sample["crossovers"])
                self.assertEqual(summary["linearity"], sample["linearity"])
                self.assertEqual(summary["runs"], sample["runs"])
                self.assertEqual(summary["notes"], [])

    def test_missing_counters_are_left_out_and_said(self):
        sample, _ = self.report("sample")
        summary, readme = self.report("missing_counters")
        # The bunny is no sphere, so the crossovers do not need its covered pixels.
        self.assertEqual(summary["crossovers"], sample["crossovers"])
        self.assertEqual({fit["stage"] for fit in summary["linearity"]}, {"vertex"})
        self.assertTrue(any("`helpers`" in note for note in summary["notes"]))
        self.assertTrue(any("`covered_pixels`" in note for note in summary["notes"]))
        self.assertIn("## Left out", readme)
        # idle_ms is optional: no note, and the runs table goes without its column.
        self.assertFalse(any("idle_ms" in note for note in summary["notes"]))
        self.assertNotIn("idle_ms", readme)

    def test_runs_table_shows_the_idle_time(self):
        _, readme = self.report("sample")
        header = next(line for line in readme.splitlines() if line.startswith("| mesh | model"))
        columns = [cell.strip() for cell in header.strip("|").split("|")]
        idle = columns.index("idle_ms")
        for mesh, resolution, model, threads, entry in self.runs:
            if resolution != "1920x1080":
                continue
            with self.subTest(mesh=mesh, model=model, threads=threads):
                row = next(line for line in readme.splitlines()
                           if line.startswith(f"| {mesh} | {model} | {threads} |"))
                cells = [cell.strip() for cell in row.strip("|").split("|")]
                self.assertEqual(cells[idle], format(entry["idle_ms"], ".3g"))

    def test_bad_input_is_one_line_naming_the_file(self):
        with tempfile.TemporaryDirectory() as folder:
            folder = Path(folder)
            not_json = folder / "not_json.json"
            not_json.write_text("sweep/sphere-6k: 3.2 ms\n")
            not_text = folder / "not_text.json"
            not_text.write_bytes(b"\xff\xfe\x00garbage")
            no_sweep = folder / "no_sweep.json"
            no_sweep.write_text(json.dumps({"context": {}, "benchmarks": [
                {"name": "BM_DragonFrame/threads:2/real_time", "run_type": "iteration",
                 "real_time": 12.5, "time_unit": "ms"}]}))
            not_benchmark = folder / "not_benchmark.json"
            not_benchmark.write_text("[1, 2, 3]")
            missing = folder / "missing.json"
            for path in [not_json, not_text, no_sweep, not_benchmark, missing]:
                with self.subTest(input=path.name):
                    out = folder / f"report_{path.stem}"
                    result = subprocess.run(report_command(path, out), capture_output=True,
                                            env=report_environment(folder), text=True,
                                            timeout=120)
                    self.assertEqual(result.returncode, 1)
                    self.assertEqual(result.stdout, "")
                    self.assertEqual(len(result.stderr.strip().splitlines()), 1, result.stderr)
                    self.assertIn(str(path), result.stderr)
                    self.assertNotIn("Traceback", result.stderr)
                    self.assertFalse(out.exists())


if __name__ == "__main__":
    unittest.main()
