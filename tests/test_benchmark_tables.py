"""The tables of the scripts in ``benchmarks/``, made by ``agents.tables.markdown_table``
from small hand-made results (the benchmarks themselves take minutes): read back
(``tests/markdown_rows.py``), their headers and cells are those the scripts' former
hand-built rows gave for the same results."""

import functools
import importlib.util
import math
import pathlib

import numpy as np
import pytest

from tests.markdown_rows import table_rows

pytest.importorskip("pandas")
pytest.importorskip("tabulate")

ROOT = pathlib.Path(__file__).resolve().parent.parent


@functools.cache
def _script(name: str):
    """``benchmarks/<name>.py`` as a module (the scripts are no package)."""
    spec = importlib.util.spec_from_file_location(f"benchmarks_{name}",
                                                  ROOT / "benchmarks" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _one_table(text: str) -> None:
    """``text`` is one pipe table (every line a row or the rule), with no trailing
    newline."""
    lines = text.split("\n")
    assert all(line.startswith("|") and line.endswith("|") for line in lines), text
    assert set(lines[1]) <= set("|-: "), text


# ---------------------------------------------------------------- baselines_table
def test_baselines_table():
    """Each metric under its one header (``agents.metrics.COLUMNS``) and its change
    against passive; a metric the car lacks is "-", an env that ended early is named."""
    mod = _script("baselines_table")
    passive = {"a_w": 1.234, "pitch_acc_rms": 0.5, "travel_rms": 0.0123,
               "dynamic_tire_load_ratio": 0.21, "terminated": 0.0}
    sky = {"a_w": 0.987, "pitch_acc_rms": 0.61, "travel_rms": 0.0151,
           "dynamic_tire_load_ratio": 0.19, "terminated": 1 / 3}
    quarter = {"a_w": 2.0, "pitch_acc_rms": math.nan, "travel_rms": 0.02,
               "dynamic_tire_load_ratio": 0.3, "terminated": 0.0}
    quarter_sky = {**quarter, "a_w": 1.5, "dynamic_tire_load_ratio": 0.27}
    results = {"HalfCarMR-v0": {"passive": passive, "skyhook": sky},
               "QuarterCarMR-v0": {"passive": quarter, "skyhook": quarter_sky}}
    text = mod.markdown(results)
    _one_table(text)
    rows = table_rows(text)
    assert rows[0] == ["env", "baseline", "a_w [m/s^2]", "vs passive", "pitch acc [rad/s^2]",
                       "vs passive", "travel r.m.s. [mm]", "vs passive",
                       "dynamic tire load ratio", "vs passive"]
    assert rows[2] == ["HalfCarMR-v0", "skyhook (ended early)", "0.987",
                       f"{100 * (0.987 / 1.234 - 1):+.0f} %", "0.610",
                       f"{100 * (0.61 / 0.5 - 1):+.0f} %", "15.1",
                       f"{100 * (0.0151 / 0.0123 - 1):+.0f} %", "0.190",
                       f"{100 * (0.19 / 0.21 - 1):+.0f} %"]
    assert rows[4][:2] == ["QuarterCarMR-v0", "skyhook"] and rows[4][4:6] == ["-", "-"]
    assert rows[1][3] == "+0 %"


# ---------------------------------------------------------------- bench_envs
def test_bench_envs_tables():
    mod = _script("bench_envs")
    single = [{"env": "HalfCarMR-v0", "actions": "zero", "rate": 23456.7,
               "pendulum": 19876.5, "reset_s": 1.234e-4},
              {"env": "HalfCarMR-v0", "actions": "random", "rate": 1234.5,
               "pendulum": 20001.0, "reset_s": 3.5e-4}]
    text = mod.single_table(single)
    _one_table(text)
    assert table_rows(text) == [
        ["env", "actions", "env steps/s", "Pendulum-v1 steps/s", "ratio", "reset [us]"],
        *([r["env"], r["actions"], f"{r['rate']:,.0f}", f"{r['pendulum']:,.0f}",
           f"{r['rate'] / r['pendulum']:.2f}", f"{r['reset_s'] * 1e6:.0f}"] for r in single)]

    batched = [{"env": "HalfCarMR-v0", "actions": "zero", "rate": 1.23456e6,
                "car_reset_s": 4.2e-5, "both": 9.87654e5, "reset_s": 0.123},
               {"env": "HalfCarMR-v0, physics_dt=0.01", "actions": "random",
                "rate": 4.5e6, "car_reset_s": 3.9e-5, "both": 4.1e6, "reset_s": 0.456}]
    text = mod.vector_table(batched, 4096, 1000)
    _one_table(text)
    assert table_rows(text) == [
        ["vector env, N = 4096", "actions", "car-steps/s (no autoresets)",
         "per-car reset [us]", "car-steps/s incl. resets, 1000-step episodes",
         "vector reset [s]"],
        *([r["env"], r["actions"], f"{r['rate']:,.0f}", f"{r['car_reset_s'] * 1e6:.0f}",
           f"{r['both']:,.0f}", f"{r['reset_s']:.2f}"] for r in batched)]


def test_bench_envs_summary():
    mod = _script("bench_envs")
    targets = mod.TARGETS
    ratios = {"HalfCarMR-v0": 1.234, "QuarterCarMR-v0": 0.987}
    resets_ms = {"HalfCarMR-v0": 0.123, "QuarterCarMR-v0": 0.456}
    rate, both = 0.61e6, 0.38e6
    text = mod.summary(ratios, resets_ms, {"rate": (rate, both)}, 4096)

    def per_id(figures):
        return ", ".join(f"{k.removesuffix('-v0')} {v:.2f}" for k, v in figures.items())

    _one_table(text)
    assert table_rows(text) == [
        ["measure", "target", "measured (worst over zero and random actions)", ""],
        ["single env steps/s / Pendulum-v1, every id (resets included)",
         f">= {targets['ratio']:.1f}", per_id(ratios), "**not met**"],
        ["`reset()`, new parameter draw, ISO road [ms]", f"<= {targets['reset_ms']}",
         per_id(resets_ms), "met"],
        ["vector env, N = 4096, `HalfCarMR-v0`, 300 steps with refills",
         f">= {targets['vector'] / 1e6:.1f} M car-steps/s", f"{rate / 1e6:.2f} M", "met"],
        ["the same with the autoresets of 10-s episodes",
         f">= {targets['vector_resets'] / 1e6:.1f} M car-steps/s", f"{both / 1e6:.2f} M",
         "**not met**"]]
    # only the vector env measured (--skip-single): its two rows
    assert [r[0] for r in table_rows(mod.summary({}, {}, {"rate": (rate, both)}, 8))[1:]] \
        == ["vector env, N = 8, `HalfCarMR-v0`, 300 steps with refills",
            "the same with the autoresets of 10-s episodes"]


# ---------------------------------------------------------------- bench_mpc
def test_bench_mpc_table():
    mod = _script("bench_mpc")
    rows = [{"env": "HalfCarMR-v0", "policy": "lqr", "one": 123456.7, "many": 234567.8},
            {"env": "HalfCarMR-v0", "policy": "mpc (DAQP, default horizon)", "one": 2345.6,
             "many": 3456.4}]
    text = mod.table(rows, 16)
    _one_table(text)
    assert table_rows(text) == [
        ["env", "policy", "steps/s, one car", "steps/s per car, batch of 16"],
        *([r["env"], r["policy"], f"{r['one']:,.0f}", f"{r['many']:,.0f}"] for r in rows)]


# ---------------------------------------------------------------- bench_param_draw
def test_bench_param_draw_table():
    mod = _script("bench_param_draw")
    rng = np.random.default_rng(0)
    timings = [("TARGET <= 200 us: seed000_halfcar_mr: sample + build + ZOH",
                rng.uniform(100, 300, 50)),
               ("  of which: sample the uncertain parameters", rng.uniform(5, 20, 50)),
               ("reference: python-control ct.ss(named) + .sample(dt, 'zoh')",
                rng.uniform(1e3, 3e3, 7))]
    text = mod.table(timings)
    _one_table(text)
    # (the old rows padded the label and the numbers to fixed widths; the cells are the
    # same text without the padding)
    assert table_rows(text) == [
        ["what (times in microseconds)", "median", "p10", "p90"],
        *([label.strip(), f"{np.median(us):8.1f}".strip(),
           f"{np.percentile(us, 10):8.1f}".strip(), f"{np.percentile(us, 90):8.1f}".strip()]
          for label, us in timings)]


# ---------------------------------------------------------------- bench_threads
def _ppo_out(letter, rate, others, steps=4096, capped=False):
    return {"letter": letter, "steps": steps, "rate": rate, "others_cores": others,
            "own_cores": 1.9, "capped": capped, "warmup_s": 2.34, "torch_threads": 1,
            "numba_threads": 2, "layer": "workqueue", "env_threads": 1}


def test_bench_threads_ppo_tables():
    mod = _script("bench_threads")
    res = {"a": [_ppo_out("a", 1234.5, 0.12), _ppo_out("a", 1300.2, None, 3072, True)],
           "b": [_ppo_out("b", 1250.0, None), _ppo_out("b", 1180.9, None)]}
    text = mod.ppo_table(res)
    _one_table(text)
    a, b = [o["rate"] for o in res["a"]], [o["rate"] for o in res["b"]]
    ma, mb = np.median(a), np.median(b)
    assert table_rows(text) == [
        ["setting", "steps/s, median", "range over rounds", "spread", "steps timed",
         "warm-up [s]", "own CPU [cores]", "others' CPU [cores]", "torch threads",
         "numba threads", "numba layer", "env num_threads"],
        [f"(a) {mod.SETTINGS['a'][0]}", f"{ma:,.0f}", f"{min(a):,.0f} - {max(a):,.0f}",
         f"{(max(a) - min(a)) / ma:.0%}", "3072-4096 (capped)", "2.3", "1.90", "0.12", "1",
         "2", "workqueue", "1"],
        [f"(b) {mod.SETTINGS['b'][0]}", f"{mb:,.0f}", f"{min(b):,.0f} - {max(b):,.0f}",
         f"{(max(b) - min(b)) / mb:.0%}", "4096", "2.3", "1.90", "nan", "1", "2",
         "workqueue", "1"]]

    text = mod.rounds_table(res, 2)
    _one_table(text)
    assert table_rows(text) == [
        ["setting", "round 1", "round 2"],
        ["(a)", f"{a[0]:,.0f} (0.12)", f"{a[1]:,.0f}"],
        ["(b)", f"{b[0]:,.0f}", f"{b[1]:,.0f}"]]


def test_bench_threads_vector_table():
    mod = _script("bench_threads")
    one, two = [1.0e6, 1.2e6, 0.9e6], [1.5e6, 1.1e6, 1.6e6]
    row = {"N": 256, "default": 2, "steps": 64, "make_s": 0.1, "dones": 0,
           "rates": {"adapter/default": [2.0e6, 2.1e6, 1.9e6], "adapter/1": one,
                     "adapter/2": two, "vector/default": [1.0, 2.0, 3.0], "vector/1": one,
                     "vector/2": one},
           "others": {"adapter/default": [0.0] * 3, "adapter/1": [0.0, 0.5, None],
                      "adapter/2": [0.1, 0.0, 0.0], "vector/default": [0.0] * 3,
                      "vector/1": [0.9] * 3, "vector/2": [0.0] * 3}}
    text = mod.vector_table([row], "adapter", 0.25)
    _one_table(text)
    quiet = [two[0] / one[0], two[2] / one[2]]  # round 2 is loaded (0.5 cores)
    assert table_rows(text) == [
        ["cars", "default uses", "default", "num_threads=1", "num_threads=2", "2 / 1",
         "2 / 1, quiet rounds", "2 / 1, loaded rounds", "range 1", "range 2"],
        ["256", "2", f"{np.median(row['rates']['adapter/default']):,.0f}",
         f"{np.median(one):,.0f}", f"{np.median(two):,.0f}",
         f"{np.median(two) / np.median(one):.2f}", f"{np.median(quiet):.2f} (n=2)",
         f"{two[1] / one[1]:.2f} (n=1)", f"{min(one):,.0f} - {max(one):,.0f}",
         f"{min(two):,.0f} - {max(two):,.0f}"]]
    # every round loaded: no quiet ratio, "-"
    assert table_rows(mod.vector_table([row], "vector", 0.25))[1][6:8] == ["-", "1.00 (n=3)"]


# ---------------------------------------------------------------- design_search
def test_design_search_markdown():
    mod = _script("design_search")
    score = {"return": -123.456, "a_w": 0.98765, "ended": 0, "screen_ended": 2,
             "seconds": 3.0}
    rows = [("lqr", {"comfort": "wk", "effort_scale": 100.0}, score),
            ("mpc", {"effort_scale": 1e4, "horizon": 20, "road": "iso:D"},
             {**score, "return": -99.5, "ended": 1, "screen_ended": 0})]
    chosen = {"lqr": {"comfort": "wk", "effort_scale": 100.0}}
    text = mod.markdown({"HalfCarMR-v0": (rows, chosen), "QuarterCarMR-v0": (rows[:1], chosen)},
                        6, 4, 10.0)
    header = ["baseline", "options", "return", "a_w", "ended", "ended at the corners"]
    cells = [[n, mod._fmt(o), f"{s['return']:.2f}", f"{s['a_w']:.4f}", f"{s['ended']}",
              f"{s['screen_ended']}"] for n, o, s in rows]
    assert cells[1][1] == "effort_scale=10000, horizon=20, road=iso:D"
    assert table_rows(text) == [header, *cells, header, cells[0]]
    # the text around each table as it was: the summary line, a blank line, the table, a
    # blank line and the end of the folded block
    lines = text.split("\n")
    assert lines[0].startswith("Validation episodes: 6 plants drawn") and lines[1] == ""
    start = lines.index("<details><summary>HalfCarMR-v0: lqr comfort=wk, effort_scale=100"
                        "</summary>")
    assert lines[start + 1] == "" and lines[start + 2].startswith("| baseline ")
    assert lines[start + 6:start + 9] == ["", "</details>", ""]
    assert text.endswith("</details>\n")


# ---------------------------------------------------------------- episode_length
def test_episode_length_table():
    mod = _script("episode_length")
    rng = np.random.default_rng(1)
    results = [(10.0, rng.uniform(0.8, 0.95, 5)), (30.0, rng.uniform(0.85, 0.9, 5))]
    text = mod.table(results, 5)
    _one_table(text)
    expected = [["episode [s]", "ratio mean", "std, single episodes", "range over pairs",
                 "95 % CI of the mean over the 5 seeds"]]
    for s, r in results:
        pairs = r[:4].reshape(-1, 2).mean(axis=1)
        ci = 1.96 * r.std(ddof=1) / np.sqrt(len(r))
        expected.append([f"{s:g}", f"{r.mean():.3f}", f"{r.std(ddof=1):.3f}",
                         f"{pairs.min():.3f}-{pairs.max():.3f}", f"+-{ci:.3f}"])
    assert table_rows(text) == expected and expected[1][0] == "10"


# ---------------------------------------------------------------- ray_overhead
def test_ray_overhead_table():
    mod = _script("ray_overhead")
    times = {"local (serial, one process)": 100.04, "ray, 1 CPU (serial)": 123.46,
             "ray, 2 CPUs": 70.55}
    text = mod.table(times, 4)
    _one_table(text)
    base = times["local (serial, one process)"]
    assert table_rows(text) == [["path", "wall [s]", "vs local", "per run [s]"],
                                *([name, f"{t:.1f}", f"{t / base:.2f}", f"{t / 4:.1f}"]
                                  for name, t in times.items())]


# ---------------------------------------------------------------- reward_gap
def test_reward_gap_table():
    mod = _script("reward_gap")
    terms = dict(zip(mod.TERMS, (-1234.5, -0.4, 0.0, -56789.0, -12.5, -3.0)))
    rows = [{"env": "QuarterCarSharp-v0", "controller": "passive", "return": -98765.4,
             "terms": terms},
            {"env": "QuarterCarSharp-v0", "controller": "lqr (x100)", "return": -54321.0,
             "terms": {k: v / 2 for k, v in terms.items()}}]
    text = mod.table(rows)
    _one_table(text)
    assert table_rows(text) == [
        ["env", "controller", "return", *mod.TERMS],
        *([r["env"], r["controller"], f"{r['return']:,.0f}",
           *(f"{r['terms'][k]:,.0f}" for k in mod.TERMS)] for r in rows)]
    # tests/test_env_contract.py reads the printed table by splitting its lines at "|"
    split = [r.split("|") for r in text.splitlines()[2:]]
    assert {r[2].strip().split()[0]: float(r[3].replace(",", "")) for r in split} == {
        "passive": -98765.0, "lqr": -54321.0}


# ---------------------------------------------------------------- time_to_bar
def test_time_to_bar_table():
    mod = _script("time_to_bar")
    rows = [{"steps": 128, "wall_s": 12.345, "ratio": np.array([3.21, -1.25, 10.0]),
             "won": 1, "corners": 3, "mean_ratio": 2.345},
            {"steps": 256, "wall_s": 24.69, "ratio": np.array([-0.5, -2.0, -0.04]),
             "won": 3, "corners": 3, "mean_ratio": -0.96}]
    text = mod.table(rows, "skyhook")
    _one_table(text)
    assert table_rows(text) == [
        ["steps", "training wall time [s]", "a_w vs best baseline, per corner",
         "corners won", "mean a_w vs skyhook"],
        *([f"{r['steps']}", f"{r['wall_s']:.0f}",
           f"{r['ratio'].min():+.1f} to {r['ratio'].max():+.1f} %",
           f"{r['won']} of {r['corners']}", f"{r['mean_ratio']:+.1f} %"] for r in rows)]
    assert table_rows(text)[2][2] == "-2.0 to -0.0 %"
