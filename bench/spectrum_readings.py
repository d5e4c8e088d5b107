#!/usr/bin/env python3
"""spectrum_readings.py VECTORS [IDENTITIES] — how the spectrum vector reads its modes,
measured offline (docs/benchmarks.md, "Why one mode per entry", format 7).

VECTORS is `bench_accuracy data/skulls --dump-vectors VECTORS`: its `spectrum_modes` rows
hold the values each descriptor's spectrum read (the mixed-mass quotients by default,
swkdd_descriptor_spectrum_modes). IDENTITIES defaults to bench/identities.tsv. Each
reading below turns the K non-zero modes into a vector, z-scores it, and ranks the
gallery by mean L1 distance, as swkdd_compare does; it prints top-1, mAP and ROC AUC over
the perturbed copies (ties by gallery name, as the bench's index order; AP and AUC as
bench/retrieval_metrics.h defines them, ties in AUC counted half).

The readings:
- interp64: all K modes at 64 points t_j = j (K - 1) / 63 by linear interpolation
  (formats 2 to 6);
- firstN: the first N modes, one per entry; first64 is format 7 and must reproduce the
  stored vector (checked: the script stops if it does not);
- interpP, P > 64: all K modes at P interpolated points;
- box64: 64 means of the interpolated modes over equal spans of the mode index.
Pure Python 3, no numpy.
"""
import bisect
import math
import sys

sys.path.insert(0, __file__.rsplit('/', 1)[0] if '/' in __file__ else '.')
from readings import identities, l1, load, zscore  # noqa: E402

ZERO_MODE_RATIO = 1e-7  # SWKDD_ZERO_MODE_RATIO


def log_modes(values):
    top = max(abs(x) for x in values)
    return [math.log(x) for x in values if abs(x) > ZERO_MODE_RATIO * top]


def at(logs, t):
    i = min(int(t), len(logs) - 2)
    f = t - i
    return (1 - f) * logs[i] + f * logs[i + 1]


def interp(points):
    def f(logs):
        return [at(logs, j * (len(logs) - 1) / (points - 1)) for j in range(points)]
    return f


def first(n):
    return lambda logs: logs[:n]


def box(bins, sub=64):
    def f(logs):
        span = (len(logs) - 1) / bins
        return [sum(at(logs, span * (j + (s + 0.5) / sub)) for s in range(sub)) / sub
                for j in range(bins)]
    return f


def evaluate(gallery, queries, ids, reading):
    vec = lambda r: zscore(reading(log_modes(r['spectrum_modes'])))
    names = sorted(gallery)
    g = {n: vec(gallery[n]) for n in names}
    top, aps, genuine, impostor = 0, [], [], []
    for src, _pert, q in queries:
        v = vec(q)
        ranked = sorted((l1(v, g[n]), n) for n in names)
        rel = [ids[n] == ids[src] for _, n in ranked]
        top += rel[0]
        hits, ap = 0, 0.0
        for i, r in enumerate(rel):
            if r:
                hits += 1
                ap += hits / (i + 1)
        aps.append(ap / hits)
        for (d, _n), r in zip(ranked, rel):
            (genuine if r else impostor).append(d)
    impostor.sort()
    auc = sum(len(impostor) - bisect.bisect_right(impostor, d) +
              0.5 * (bisect.bisect_right(impostor, d) - bisect.bisect_left(impostor, d))
              for d in genuine) / (len(genuine) * len(impostor))
    return top, sum(aps) / len(aps), auc


def main():
    gallery, queries = load(sys.argv[1])
    ids = identities(sys.argv[2] if len(sys.argv) > 2 else 'bench/identities.tsv')
    everything = list(gallery.values()) + [q for _, _, q in queries]
    if any('spectrum_modes' not in r or not r['spectrum_modes'] for r in everything):
        sys.exit('%s: no spectrum_modes rows (a bench_accuracy from before format 7?)'
                 % sys.argv[1])
    worst = max(max(abs(a - b) for a, b in zip(zscore(log_modes(r['spectrum_modes'])[:64]),
                                                  r['spectrum']))
                for r in everything)
    if worst > 1e-6:
        sys.exit('first64 does not reproduce the stored spectrum (worst %.3g)' % worst)
    readings = [('interp64 (formats 2-6)', interp(64))]
    readings += [('first%d%s' % (n, ' (format 7)' if n == 64 else ''), first(n))
                 for n in (32, 40, 48, 56, 64, 72, 80, 90, 99)]
    readings += [('interp%d' % p, interp(p)) for p in (100, 128, 1024)]
    readings += [('box64', box(64))]
    print('first64 reproduces the stored spectrum (worst %.2g); %d copies' %
          (worst, len(queries)))
    print('%-24s %8s %7s %7s %7s' % ('reading', 'top-1', '%', 'mAP', 'AUC'))
    for name, reading in readings:
        top, m, auc = evaluate(gallery, queries, ids, reading)
        print('%-24s %8d %6.1f%% %7.4f %7.4f' % (name, top, 100.0 * top / len(queries), m, auc))


if __name__ == '__main__':
    main()
