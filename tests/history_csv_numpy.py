"""history.csv of `platalign run-one` loads as all numbers with numpy.loadtxt (Debian's
python3-numpy), and holds what run.json says.   python3 history_csv_numpy.py DIR
DIR holds run.json and history.csv. Exit 0 when every check holds, 1 otherwise (each
failed check printed), 2 on a usage error. Checked the same way by history_csv_octave.m."""
import json
import re
import sys

import numpy

RTOL = 1e-9  # history.csv has 10 significant digits; run.json is exact


def main(d):
    failures = []

    def check(ok, what):
        print(("ok    " if ok else "FAIL  ") + what)
        if not ok:
            failures.append(what)

    def close(a, b):
        return abs(a - b) <= RTOL * abs(b)

    csv = d + "/history.csv"
    with open(csv) as f:
        header = f.readline().rstrip("\n").split(",")
    x = numpy.loadtxt(csv, delimiter=",", skiprows=1)  # raises on any text field
    run = json.load(open(d + "/run.json"))
    col = {name: i for i, name in enumerate(header)}
    timing = run["case"]["timing"]
    step = run["case"]["coarse"]["history_step_s"]
    n_coarse = round(timing["coarse_duration_s"] / step)
    n_fine = round((timing["total_duration_s"] - timing["coarse_duration_s"]) /
                   timing["filter_period_s"])
    print(f"loaded {csv}: shape {x.shape}; expected {n_coarse} coarse + {n_fine} fine epochs")
    check(x.ndim == 2 and x.shape == (n_coarse + n_fine, len(header)),
          f"shape {x.shape} == ({n_coarse + n_fine}, {len(header)})")
    check(header[0] == "phase_id" and header[1] == "t_s", "header starts phase_id,t_s")
    phase = x[:, col["phase_id"]]
    check(bool(numpy.all(phase[:n_coarse] == 0)) and bool(numpy.all(phase[n_coarse:] == 1)),
          "phase_id: 0 for the coarse rows, then 1 for the fine rows")
    t = x[:, col["t_s"]]
    t_expected = numpy.concatenate([
        step * numpy.arange(1, n_coarse + 1),
        timing["coarse_duration_s"] + timing["filter_period_s"] * numpy.arange(1, n_fine + 1)
    ])
    check(bool(numpy.allclose(t, t_expected, rtol=RTOL, atol=0)), "t_s: every epoch time")
    check(close(t[n_coarse - 1], run["coarse"]["t_s"]) and close(t[-1], run["fine"]["t_s"]),
          "t_s of the last coarse and fine rows == run.json coarse.t_s, fine.t_s")
    filter_cols = list(range(5, len(header)))  # after phase_id, t_s, alpha, beta, gamma
    check(bool(numpy.all(numpy.isnan(x[:n_coarse][:, filter_cols]))),
          "coarse rows: every filter column nan")
    check(not bool(numpy.any(numpy.isnan(x[n_coarse:]))), "fine rows: no nan")
    last_coarse, last = x[n_coarse - 1], x[-1]
    for a in ("alpha", "beta", "gamma"):
        k = a + "_arcsec"
        check(close(last_coarse[col[k]], run["coarse"]["error"][k]),
              f"last coarse {k} {last_coarse[col[k]]} == run.json coarse.error.{k}")
        check(close(last[col[k]], run["fine"]["error"][k]),
              f"last fine {k} {last[col[k]]} == run.json fine.error.{k}")
        check(close(last[col["sigma_" + k]], run["fine"]["filter_sigma"][k]),
              f"last fine sigma_{k} == run.json fine.filter_sigma.{k}")
    check(close(last[col["nees"]], run["fine"]["nees"]), "last fine nees == run.json fine.nees")
    blocks = 0
    for key, values in run["fine"].items():
        m = re.fullmatch(r"([a-z0-9]+)_error_(.+)", key)
        if not m or not isinstance(values, list):
            continue
        blocks += 1
        for axis, v in zip("xyz", values):
            name = f"{m.group(1)}_error_{axis}_{m.group(2)}"
            check(name in col and close(last[col[name]], v), f"last fine {name} == run.json fine.{key}")
    check(blocks >= 2, f"run.json has the state error blocks ({blocks})")
    print(f"{len(failures)} check(s) failed")
    return 1 if failures else 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__)
        sys.exit(2)
    sys.exit(main(sys.argv[1]))
