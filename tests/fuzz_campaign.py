"""The long fuzz campaign of issue 23: every fuzz surface's tests with ``CRANE_FUZZ=long``, one pytest
process per surface, and a table of what each fed in and what came out.

    .venv/bin/python tests/fuzz_campaign.py --out fuzz-campaign [--jobs 2] [--only NAME ...]

A surface passes when its pytest run ends with status 0 within its time bound (a hang is a failure
named as such); the tests themselves assert no crash, no traceback and no silent accept per input.
The counts come from Hypothesis's statistics (passing test cases per test) and from the ``FUZZ``
lines tests print through ``fuzz_budget.report``. Writes OUT/campaign.json and OUT/campaign.md
(the table for BENCHMARKS.md) and the log of each surface; exits 1 when a surface failed."""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

# name, pytest node ids, time bound [s]
SURFACES: list[tuple[str, list[str], float]] = [
    ("sweep files", ["tests/crane_model/sea/test_input_fuzz.py::test_fuzz_sweep_files"], 1800),
    ("RAO CSV files", ["tests/crane_model/sea/test_input_fuzz.py::test_fuzz_rao_csv"], 1800),
    ("RAO TOML files", ["tests/crane_model/sea/test_input_fuzz.py::test_fuzz_rao_toml"], 1800),
    ("sweep and operability flags",
     ["tests/crane_model/sea/test_input_fuzz.py::test_fuzz_sweep_and_operability_flags"], 3600),
    ("every subcommand's flags", ["tests/crane_model/apps/test_subcommand_flags_fuzz.py",
                                  "tests/crane_model/apps/test_cli_fuzz.py"], 7200),
    ("spec files, parameters, states, steps, runs", ["tests/crane_model/test_fuzz.py"], 3600),
    ("scatter and metocean files",
     ["tests/crane_model/apps/sweep/test_annual.py::test_generated_files_give_a_result_or_one_error_line"], 1800),
    ("state-byte flips on every FMU",
     ["tests/fmu/test_fmu_checks.py::test_defect6_every_flipped_bit_of_a_serialized_state_is_refused"], 3600),
    ("vessel FMU call sequences", ["tests/fmu/test_fuzz_vessel_calls.py"], 5400),
    ("crane FMU call sequences (pythonfmu, native)",
     ["tests/fmu/test_fuzz_calls.py", "tests/fmu/native_calls/test_native_fmi_calls.py::test_fuzz_fmi_call_sequences"],
     3600),
    # 10,000 requests: about 41 min on a quiet machine, over an hour at load 8 (3600 s cut it there)
    ("node parameter service", ["tests/ros2_node/test_node_param_fuzz.py"], 7200),
    ("live view WebSocket frames",
     ["tests/ros2_node/test_live_clients.py::test_fuzzed_frames_never_stop_the_live_view"], 5400),
    ("MCAP logs into replay and recover", ["tests/ros2_node/test_replay_fuzz.py"], 5400),
]

STAT_TEST = re.compile(r"^(tests/\S+::\S+):\s*$")
STAT_CASES = re.compile(r"(\d+) passing, (\d+) failing, and (\d+) invalid test cases")
STAT_STOP = re.compile(r"^\s*- Stopped because (.+)$")


def parse(output: str) -> dict:
    """Hypothesis's per-test counts and the ``FUZZ`` lines of ``output``."""
    tests: dict[str, dict] = {}
    current = None
    figures = []
    for line in output.splitlines():
        if line.startswith("FUZZ {"):
            figures.append(json.loads(line[5:]))
            continue
        if m := STAT_TEST.match(line):
            current = tests.setdefault(m.group(1), {"passing": 0, "failing": 0, "invalid": 0, "stopped": ""})
        elif current is not None and (m := STAT_CASES.search(line)):
            current["passing"] += int(m.group(1))
            current["failing"] += int(m.group(2))
            current["invalid"] += int(m.group(3))
        elif current is not None and (m := STAT_STOP.match(line)):
            current["stopped"] = m.group(1)
    outcome = re.findall(r"^=*\s*(\d+ (?:passed|failed|error).*?) in [\d.]+s", output, re.M)
    return {"tests": tests, "figures": figures, "summary": outcome[-1] if outcome else ""}


def run_surface(name: str, nodes: list[str], bound: float, out: Path) -> dict:
    missing = [n for n in nodes if not (ROOT / n.split("::")[0]).exists()]
    if missing:
        return {"surface": name, "status": "missing", "missing": missing, "wall": 0.0, "tests": {}, "figures": []}
    stem = re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_")
    log, counts = out / f"{stem}.log", out / f"{stem}.fuzz"
    counts.unlink(missing_ok=True)
    env = {**os.environ, "CRANE_FUZZ": "long", "PYTHONPATH": str(ROOT), "CRANE_FUZZ_REPORT": str(counts)}
    start = time.monotonic()
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "--hypothesis-show-statistics", *nodes]
    with open(log, "w") as f:
        proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=f, stderr=subprocess.STDOUT, start_new_session=True)
        try:
            code = proc.wait(timeout=bound)
            status = "passed" if code == 0 else f"failed (status {code})"
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, 9)
            proc.wait()
            status = f"hang: killed after {bound:g} s"
    wall = time.monotonic() - start
    own = counts.read_text() if counts.exists() else ""  # the FUZZ lines of fuzz_budget.report
    result = {"surface": name, "status": status, "wall": round(wall, 1), "log": str(log),
              **parse(log.read_text() + "\n" + own)}
    print(f"{name}: {status} in {wall:.0f} s ({result['summary']})", file=sys.stderr, flush=True)
    return result


def inputs(result: dict) -> int:
    return sum(t["passing"] + t["failing"] for t in result["tests"].values())


def table(results: list[dict], commit: str) -> str:
    lines = [f"Commit {commit}, `CRANE_FUZZ=long`, `python tests/fuzz_campaign.py`.", "",
             "| surface | generated inputs (Hypothesis) | the tests' own counts | outcome | wall time |",
             "|---|---|---|---|---|"]
    for r in results:
        own = "; ".join(", ".join(f"{k} {v:,}" if isinstance(v, int) else f"{k} {v}"
                                  for k, v in f.items() if k != "surface") + f" ({f['surface']})"
                        for f in r["figures"]) or "-"
        lines.append(f"| {r['surface']} | {inputs(r):,} | {own} | {r['status']}: {r.get('summary', '')} "
                     f"| {r['wall']:.0f} s |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="fuzz-campaign", help="where the logs and the table go")
    parser.add_argument("--jobs", type=int, default=1, help="surfaces run at once (default 1)")
    parser.add_argument("--only", action="append", default=None, metavar="NAME",
                        help="run the surfaces whose name contains NAME (repeatable)")
    parser.add_argument("--list", action="store_true", help="list the surfaces and exit")
    args = parser.parse_args(argv)
    if args.list:
        for name, nodes, bound in SURFACES:
            print(f"{name}: {' '.join(nodes)} (bound {bound:g} s)")
        return 0
    chosen = [s for s in SURFACES if not args.only or any(o.lower() in s[0].lower() for o in args.only)]
    if not chosen:
        parser.error(f"--only {args.only}: no surface matches; see --list")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True,
                            text=True).stdout.strip() or "unknown"
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        results = list(pool.map(lambda s: run_surface(*s, out), chosen))
    (out / "campaign.json").write_text(json.dumps({"commit": commit, "results": results}, indent=1))
    (out / "campaign.md").write_text(table(results, commit))
    print(table(results, commit))
    return 0 if all(r["status"] == "passed" for r in results) else 1


if __name__ == "__main__":
    sys.exit(main())
