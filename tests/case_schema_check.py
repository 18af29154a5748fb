#!/usr/bin/python3
"""docs/case.schema.json checked by an independent implementation (python3-jsonschema).

It is a valid JSON Schema of draft 2020-12 (the meta-schema check), every case file of
the project (cases/*.json, tests/cases/*.json) is valid against it, and documents the
loader rejects for a key's type, range or name are invalid. Usage:
case_schema_check.py REPO. Exit 0 ok, 1 failed, 77 skipped (no python3-jsonschema).
"""
import copy
import glob
import json
import os
import sys

try:
    import jsonschema
except ImportError:
    print("SKIP: python3-jsonschema is not installed for /usr/bin/python3 (scripts/setup installs it)")
    sys.exit(77)


def main(root):
    with open(os.path.join(root, "docs", "case.schema.json"), encoding="utf-8") as f:
        schema = json.load(f)
    jsonschema.Draft202012Validator.check_schema(schema)
    validator = jsonschema.Draft202012Validator(schema)
    failures = 0

    files = sorted(glob.glob(os.path.join(root, "cases", "*.json")) +
                   glob.glob(os.path.join(root, "tests", "cases", "*.json")))
    if len(files) < 6:
        print("expected at least 6 case files, found", len(files))
        return 1
    for path in files:
        with open(path, encoding="utf-8") as f:
            errors = list(validator.iter_errors(json.load(f)))
        for e in errors:
            print(f"{path}: /{'/'.join(map(str, e.absolute_path))}: {e.message}")
        failures += len(errors)
        print(f"{path}: {'valid' if not errors else 'INVALID'}")

    with open(os.path.join(root, "cases", "paper_baseline.json"), encoding="utf-8") as f:
        base = json.load(f)

    def mutant(change):
        doc = copy.deepcopy(base)
        change(doc)
        return doc

    invalid = {
        "an unknown top-level key": lambda d: d.update(no_such_key=1),
        "an unknown key in /site": lambda d: d["site"].update(no_such_key=1),
        "an unknown key in a ledger entry": lambda d: d["assumptions"][0].update(no_such_key=1),
        "a claim without its bound": lambda d: d.update(claims=[
            {"id": "c", "phase": "fine", "quantity": "level", "by_time_s": 480.0}]),
        "a latitude as a string": lambda d: d["site"].update(latitude_deg="28.2"),
        "a rate out of range": lambda d: d["schedule"]["fine"].update(rate_deg_per_s=1e6),
        "a zero rate (the range excludes 0)": lambda d: d["schedule"]["fine"].update(rate_deg_per_s=0),
        "a multi_axis key in a single_axis schedule":
            lambda d: d["schedule"]["fine"].update(segment_s=60.0),
        "an unknown preset": lambda d: d["schedule"].update(fine={"preset": "spin"}),
        "a multi_axis schedule without axes":
            lambda d: d["schedule"].update(fine={"preset": "multi_axis", "rate_deg_per_s": 6.0,
                                                 "segment_s": 60.0}),
        "a bias sigma of 4 numbers": lambda d: d.update(
            accelerometer={"bias_ug": {"sigma": [1, 2, 3, 4]}}),
        "a fractional run count": lambda d: d["monte_carlo"].update(runs=10.5),
        "a negative seed": lambda d: d["monte_carlo"].update(seed=-1),
        "an unknown solver": lambda d: d["coarse"].update(solver="nearest"),
        "a name with a slash": lambda d: d.update(name="a/b"),
        "a name '..'": lambda d: d.update(name=".."),
        "no name": lambda d: d.pop("name"),
        "a bias with sigma and three_sigma": lambda d: d.update(
            accelerometer={"bias_ug": {"sigma": 10.0, "three_sigma": 30.0}}),
        "a gyro noise as ARW and as sigma": lambda d: d.update(
            gyro={"noise": {"arw_deg_per_sqrt_h": 0.01, "sigma_deg_per_h": 0.01,
                            "bandwidth_hz": 10.0}}),
        "a gyro noise sigma without its bandwidth": lambda d: d.update(
            gyro={"noise": {"sigma_deg_per_h": 0.01}}),
        "an accelerometer noise bandwidth alone": lambda d: d.update(
            accelerometer={"noise": {"bandwidth_hz": 10.0}}),
        "an unknown grade": lambda d: d.update(grade="consumer"),
        "a tuning value as another string": lambda d: d.update(
            fine={"R": {"sigma_ug": "from_sensor"}}),
        "from_sensors for a sensor key": lambda d: d["site"].update(height_m="from_sensors"),
        "an unknown reference": lambda d: d.update(reference="textbook"),
    }
    for what, change in invalid.items():
        ok = validator.is_valid(mutant(change))
        print(f"{what}: {'accepted (WRONG)' if ok else 'rejected'}")
        failures += 1 if ok else 0

    valid = {
        "a broadcast vector": lambda d: d.update(accelerometer={"bias_ug": {"sigma": 10.0}}),
        "a segments schedule": lambda d: d["schedule"].update(
            fine={"preset": "segments", "repeat": False,
                  "segments": [{"duration_s": 60.0, "rate_deg_per_s": 6.0, "axis": "y"},
                               {"duration_s": 60.0, "rate_deg_per_s": [6.0, 0.0, 0.0]}]}),
        "a null epoch": lambda d: d["coarse"].update(epoch_a_s=None),
        "a bias as three_sigma": lambda d: d.update(
            accelerometer={"bias_ug": {"three_sigma": 50.0}}),
        "a gyro noise as ARW": lambda d: d.update(gyro={"noise": {"arw_deg_per_sqrt_h": 0.001}}),
        "an accelerometer noise as sigma with its bandwidth": lambda d: d.update(
            accelerometer={"noise": {"sigma_ug": 0.1, "bandwidth_hz": 10.0}}),
        "a noise switched off, its form kept": lambda d: d.update(gyro={"noise": {"enabled": False}}),
        "a grade": lambda d: d.update(grade="navigation"),
        "P0 from_sensors as a whole": lambda d: d.update(fine={"P0": "from_sensors"}),
        "a tuning vector as 3 numbers": lambda d: d.update(
            fine={"P0": {"drift_sigma_deg_per_h": [0.01, 0.01, 0.01]}}),
        "a fine requirement with its time": lambda d: d.update(
            requirements={"fine": {"level_arcsec": 5.0, "by_time_s": 480.0}}, claims=None),
    }
    for what, change in valid.items():
        errors = list(validator.iter_errors(mutant(change)))
        print(f"{what}: {'valid' if not errors else 'INVALID: ' + errors[0].message}")
        failures += 1 if errors else 0

    print(f"{failures} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
