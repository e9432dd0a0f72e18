"""Runs FMPy on the jobs of tests/it/fmu.rs: `python fmpy_jobs.py JOBS.json RESULTS.json`.

Each job is one of
  {"kind": "validate", "fmu": PATH}                 -> {"problems": [...]}
  {"kind": "describe", "fmu": PATH}                 -> {"variables": [{name, causality, unit,
                                                        description, start}], "units": [...]}
  {"kind": "simulate", "fmu": PATH, "fmi_type": "CoSimulation" | "ModelExchange",
   "inputs": [NAME...], "time": [...], "values": [[...] per sample], "hold": BOOL,
   "outputs": [NAME...], "step": H, "stop_time": T, "rtol": RTOL or null,
   "start_values": {NAME: VALUE} (optional)}
                                                    -> {"time": [...], NAME: [...], ...}
With "hold", the input is a staircase (each sample held until the next one, the steps FMPy
sees as input events); otherwise FMPy interpolates linearly between the samples.
"""
import json
import sys

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu


def simulate(job):
    t = np.array(job["time"], dtype=float)
    values = np.array(job["values"], dtype=float).reshape(len(t), len(job["inputs"]))
    if job["hold"]:
        t = np.repeat(t, 2)[1:]
        values = np.repeat(values, 2, axis=0)[:-1]
    signals = np.zeros(len(t), dtype=[("time", float)] + [(n, float) for n in job["inputs"]])
    signals["time"] = t
    for j, name in enumerate(job["inputs"]):
        signals[name] = values[:, j]
    result = simulate_fmu(
        job["fmu"],
        fmi_type=job["fmi_type"],
        input=signals,
        output=job["outputs"],
        output_interval=job["step"],
        stop_time=job["stop_time"],
        relative_tolerance=job["rtol"],
        record_events=False,
        start_values=job.get("start_values", {}),
    )
    out = {"time": result["time"].tolist()}
    for name in job["outputs"]:
        out[name] = result[name].tolist()
    return out


def describe(job):
    md = read_model_description(job["fmu"])
    variables = [
        {
            "name": v.name,
            "causality": v.causality,
            "unit": v.unit,
            "description": v.description,
            "start": v.start,
        }
        for v in md.modelVariables
    ]
    return {
        "variables": variables,
        "units": [u.name for u in md.unitDefinitions],
        "description": md.description,
    }


def main():
    with open(sys.argv[1]) as f:
        jobs = json.load(f)
    results = []
    for job in jobs:
        if job["kind"] == "validate":
            results.append({"problems": validate_fmu(job["fmu"])})
        elif job["kind"] == "describe":
            results.append(describe(job))
        else:
            results.append(simulate(job))
    with open(sys.argv[2], "w") as f:
        json.dump(results, f)


main()
