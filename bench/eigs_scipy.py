#!/usr/bin/python3
"""eigs_scipy.py: `make bench-scipy`, the describe time of a mesh against SciPy's eigen step
alone on the same operator, measured side by side.

build/bench/write_operator writes the eigenproblem swkdd_describe solves for the mesh (the
stiffness L and lumped mass M of the prepared mesh, k and the shift sigma); SciPy then solves
it as a Python user would: scipy.sparse.linalg.eigsh(L, k, M, sigma, which='LM'), ARPACK in
shift-invert mode on a SuperLU factorisation of L - sigma M. Only that call is timed (not the
file reading). The describe time is `swkdd describe --json`'s timings_ms.total (reading,
cleaning, simplifying, the Laplacian, the eigenpairs and the descriptor: everything). The two
alternate, --rounds times; the medians and their ratio are printed, in wall time and in CPU
time (the process's user + system, all threads), since a shared machine disturbs wall time.
The eigenvalues SciPy finds are checked against the ones swkdd reports (on the pipeline's
own operator).

Two operators: the one the pipeline solves (the mesh simplified to the 20,000-vertex budget)
and, with --full, also the unsimplified mesh's (what "SciPy needs about 6 s for the eigenpairs
of the 50k mesh" measured). BLAS runs one thread on both sides (OPENBLAS_NUM_THREADS=1, as the
daemon's workers do; --threads N to change): on a shared machine spinning BLAS threads turn
wall time into noise.

usage: bench/eigs_scipy.py [--rounds N] [--bin build] [--threads N] [--full] [MESH]   (default: the 50k skull)
Needs Debian's python3-scipy (scripts/deps.sh installs it).
"""
import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

# Before numpy loads OpenBLAS; swkdd describe inherits it.
_t = sys.argv.index("--threads") + 1 if "--threads" in sys.argv else 0
os.environ["OPENBLAS_NUM_THREADS"] = sys.argv[_t] if 0 < _t < len(sys.argv) else "1"
import numpy as np
import scipy
import scipy.io
import scipy.sparse as sp
import scipy.sparse.linalg as sla


def read_problem(folder):
    L = scipy.io.mmread(os.path.join(folder, "L.mtx")).tocsc()
    mass = np.loadtxt(os.path.join(folder, "mass.txt"))
    info = dict(line.split() for line in open(os.path.join(folder, "problem.txt")))
    return L, sp.diags(mass).tocsc(), int(info["k"]), float(info["sigma"])


def child_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def describe(swkdd, mesh):
    cpu0 = child_cpu()
    out = subprocess.run([swkdd, "describe", "--json", mesh], check=True, capture_output=True)
    d = json.loads(out.stdout)
    return d["timings_ms"]["total"] / 1000.0, child_cpu() - cpu0, d["eigenvalues"]


def operator(a, max_vertices):
    with tempfile.TemporaryDirectory() as folder:
        cmd = [os.path.join(a.bin, "bench", "write_operator"), a.mesh, folder]
        if max_vertices is not None:
            cmd[1:1] = ["--max-vertices", str(max_vertices)]
        subprocess.run(cmd, check=True)
        return read_problem(folder)


def scipy_eigs(L, M, k, sigma):
    t0, c0 = time.perf_counter(), time.process_time()
    vals = sla.eigsh(L, k=k, M=M, sigma=sigma, which="LM", return_eigenvectors=False)
    return time.perf_counter() - t0, time.process_time() - c0, np.sort(vals)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mesh", nargs="?", default="data/skulls/odedstein_skull.obj")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--bin", default="build")
    ap.add_argument("--threads", default="1")
    ap.add_argument("--full", action="store_true")
    a = ap.parse_args()
    swkdd = os.path.join(a.bin, "swkdd")
    problems = [("pipeline's operator", operator(a, None))]
    if a.full:
        problems.append(("unsimplified mesh's operator", operator(a, 0)))
    print(f"describe against SciPy's eigen step: {a.mesh}, SciPy {scipy.__version__}, "
          f"{os.cpu_count()} cores, BLAS threads {os.environ['OPENBLAS_NUM_THREADS']}, {a.rounds} alternating rounds")
    rows = {name: [] for name, _ in problems}
    for r in range(a.rounds):
        dw, dc, ours = describe(swkdd, a.mesh)
        print(f"  round {r + 1}: describe {dw:6.3f} s wall {dc:6.3f} s CPU", flush=True)
        for name, (L, M, k, sigma) in problems:
            sw, sc, theirs = scipy_eigs(L, M, k, sigma)
            rows[name].append((dw, dc, sw, sc))
            diff = ""
            if len(theirs) == len(ours) and name == problems[0][0]:
                rel = np.max(np.abs(np.asarray(ours) - theirs)) / np.max(np.abs(theirs))
                diff = f"  eigenvalues differ by {rel:.1e} of the largest"
            print(f"           SciPy eigsh, {name} (n = {L.shape[0]}, k = {k}): {sw:6.3f} s "
                  f"wall {sc:6.3f} s CPU{diff}", flush=True)
    for name, _ in problems:
        dw, dc, sw, sc = (statistics.median(c) for c in zip(*rows[name]))
        print(f"  median, {name}: describe {dw:.3f} s against SciPy {sw:.3f} s: ratio "
              f"{dw / sw:.3f} (wall); {dc:.3f} s against {sc:.3f} s: ratio {dc / sc:.3f} (CPU); "
              f"goal <= 0.1")
    return 0


if __name__ == "__main__":
    sys.exit(main())
