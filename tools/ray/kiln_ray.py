#!/usr/bin/env python3
"""Runs a kiln bake as shards on a Ray cluster and merges them: the same bytes as `kiln bake`.

    kiln_ray.py IN -o OUT.glb --shards N [--address ADDR] [--kiln PATH] -- BAKE_ARGS

Without --address it starts a local Ray cluster (--workers CPUs, default every core). A bake
runs in rounds (docs/distributed.md): each round is N Ray tasks, each running
`kiln bake IN --shard I/N --ledger L` on a worker (the input and the ledger travel through
Ray's object store; the shard file comes back the same way), then `kiln merge` here either
writes OUT.glb or a new ledger for the next round. A task that fails (kiln exits non-zero, or
its worker dies) is retried by Ray, up to --retries times.

The kiln binary: --kiln, else $KILN_BIN, else the repository's target/release/kiln, else
target/debug/kiln. On a real cluster it must exist at that path on every node, as must the
input when it is a .gltf (a .glb is shipped to the workers).
"""

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import ray

REPO = Path(__file__).resolve().parents[2]


def default_kiln():
    if os.environ.get("KILN_BIN"):
        return os.environ["KILN_BIN"]
    for profile in ("release", "debug"):
        p = REPO / "target" / profile / "kiln"
        if p.exists():
            return str(p)
    return "kiln"


def last_line(text):
    lines = [l for l in text.decode("utf-8", "replace").splitlines() if l.strip()]
    return lines[-1] if lines else "(no message)"


@ray.remote
def bake_shard(kiln, input_name, input_bytes, ledger_bytes, index, count, bake_args, threads, fail_marker):
    """One shard of one round: kiln bake --shard index/count, its shard file's bytes back."""
    with tempfile.TemporaryDirectory(prefix="kiln-shard-") as d:
        d = Path(d)
        if input_bytes is not None:
            source = d / input_name
            source.write_bytes(input_bytes)
        else:
            source = Path(input_name)
        cmd = [kiln, "bake", str(source), "-o", str(d / "shard.part"), "--shard", f"{index}/{count}", "-j", str(threads)]
        if ledger_bytes is not None:
            (d / "ledger").write_bytes(ledger_bytes)
            cmd += ["--ledger", str(d / "ledger")]
        cmd += bake_args
        # A test hook: the first task to find no marker file makes one and fails, so that the
        # tests see Ray retry it.
        if fail_marker and index == 1 and not os.path.exists(fail_marker):
            Path(fail_marker).write_text("failed once\n")
            raise RuntimeError(f"shard {index}/{count}: failing once on purpose (KILN_RAY_FAIL_ONCE)")
        p = subprocess.run(cmd, capture_output=True)
        if p.returncode != 0:
            raise RuntimeError(f"shard {index}/{count}: kiln bake failed: {last_line(p.stderr)}")
        return (d / "shard.part").read_bytes()


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("input", help="the glTF scene to bake (.glb shipped to the workers; .gltf read from the same path)")
    ap.add_argument("-o", "--output", required=True, help="the baked .glb to write")
    ap.add_argument("--shards", type=int, required=True, help="shards per round (N)")
    ap.add_argument("--address", help="a running Ray cluster's address (default: start a local one)")
    ap.add_argument("--workers", type=int, help="CPUs of the local cluster (default: every core)")
    ap.add_argument("--threads", type=int, default=1, help="kiln threads (and Ray CPUs) per shard task (default 1)")
    ap.add_argument("--kiln", default=default_kiln(), help="the kiln binary (default: $KILN_BIN, else target/release or debug)")
    ap.add_argument("--retries", type=int, default=3, help="times Ray retries a failed shard task (default 3)")
    ap.epilog = "Everything after -- goes to kiln bake (e.g. -- --quality final --sky 0.4,0.45,0.5)."
    argv = sys.argv[1:]
    ours, bake_args = (argv[: argv.index("--")], argv[argv.index("--") + 1 :]) if "--" in argv else (argv, [])
    a = ap.parse_args(ours)
    if a.shards < 1:
        sys.exit("kiln_ray: --shards must be at least 1")
    for flag in ("-o", "--output", "--shard", "--ledger"):
        if flag in bake_args:
            sys.exit(f"kiln_ray: {flag} is kiln_ray's to give, not a bake flag here")
    source = Path(a.input)
    if not source.is_file():
        sys.exit(f"kiln_ray: {a.input}: no such file")
    started = time.time()
    if a.address:
        ray.init(address=a.address, log_to_driver=False)
    else:
        ray.init(num_cpus=a.workers or os.cpu_count(), include_dashboard=False, log_to_driver=False)
    print(f"kiln_ray: Ray up in {time.time() - started:.1f} s, {ray.cluster_resources().get('CPU', 0):.0f} CPUs", file=sys.stderr)
    glb = source.suffix.lower() == ".glb"
    input_ref = ray.put(source.read_bytes()) if glb else None
    input_name = source.name if glb else str(source.resolve())
    task = bake_shard.options(num_cpus=a.threads, max_retries=a.retries, retry_exceptions=True)
    fail_marker = os.environ.get("KILN_RAY_FAIL_ONCE", "")
    with tempfile.TemporaryDirectory(prefix="kiln-ray-") as d:
        d = Path(d)
        ledger = d / "ledger"
        rounds = 0
        while True:
            t = time.time()
            ledger_ref = ray.put(ledger.read_bytes()) if ledger.exists() else None
            refs = [
                task.remote(a.kiln, input_name, input_ref, ledger_ref, i, a.shards, bake_args, a.threads, fail_marker)
                for i in range(1, a.shards + 1)
            ]
            try:
                parts = ray.get(refs)
            except Exception as e:  # the last retry failed too
                sys.exit(f"kiln_ray: round {rounds + 1}: {str(e).strip().splitlines()[-1]}")
            paths = []
            for i, part in enumerate(parts, 1):
                paths.append(d / f"round{rounds + 1}-shard{i}.part")
                paths[-1].write_bytes(part)
            gathered = time.time() - t
            cmd = [a.kiln, "merge", *map(str, paths), "--ledger", str(ledger), "--input", str(source), "-o", a.output]
            p = subprocess.run(cmd, capture_output=True)
            if p.returncode != 0:
                sys.exit(f"kiln_ray: merge of round {rounds + 1} failed: {last_line(p.stderr)}")
            rounds += 1
            answer = p.stdout.decode().strip()
            print(f"kiln_ray: round {rounds}: shards {gathered:.2f} s, merge {time.time() - t - gathered:.2f} s", file=sys.stderr)
            for stale in paths:
                stale.unlink()
            if answer.startswith("done"):
                break
            if not answer.startswith("round"):
                sys.exit(f"kiln_ray: kiln merge said {answer!r}, expected 'done' or 'round N'")
    print(f"kiln_ray: {a.shards} shards, {rounds} rounds in {time.time() - started:.1f} s; wrote {a.output}", file=sys.stderr)
    ray.shutdown()


if __name__ == "__main__":
    main()
