#!/usr/bin/env python3
"""readings.py VECTORS [IDENTITIES] — other readings of the stored spectrum, measured offline
(docs/benchmarks.md, "Partial views and other readings", format 3).

VECTORS is `bench_accuracy data/skulls --dump-vectors VECTORS`: every gallery skull's and
every perturbed copy's readings and statistics. IDENTITIES defaults to bench/identities.tsv.
For each reading below, prints the top-1 over the perturbed copies (the bench's "all
perturbed" NN; ties by gallery name, as the bench's index order) and the perturbations it
changes against the default (the spectrum, mean L1 distance, as swkdd_compare reads it).

The readings, all of the stored 64-bin spectrum vector unless named:
- L2 instead of L1; trimmed L1 (the largest 5 / 10 / 20 % of the bin differences left out);
  the median bin difference;
- the first m bins only, z-scored again (the low modes; z-scoring a prefix of a z-scored
  vector is z-scoring that prefix of the log spectrum, since z-scoring is affine);
- resolution-aware: the bins of the modes i <= n / c only, n the smaller of the two
  meshes' vertex counts (the discretisation error of mode i grows with i / n);
- hubness-corrected (CSLS, Lample et al. 2018) and locally scaled distances (Zelnik-Manor
  and Perona 2004): each gallery skull's distance less half, or over, the mean distance to
  its K nearest other gallery skulls.
- for a query with a long open border only (length / sqrt(area) >= 0.5, as
  `bench_accuracy --views` gates): the stored (lumped) log eigenvalues without the zero
  mode, centred but not divided by their spread, mean L1; every other query the default.
Pure Python 3, no numpy.
"""
import collections, math, sys

SCALE = 20.0  # SWKDD_SPECTRUM_SCALE
S = 'spectrum'


def load(path):
    gallery, queries, rows = collections.OrderedDict(), [], {}
    for line in open(path):
        f = line.rstrip('\n').split('\t')
        role, src, pert, seed, reading = f[:5]
        key = (role, src, pert, seed)
        if key not in rows:
            rows[key] = {}
            if role == 'gallery':
                gallery[src] = rows[key]
            elif role == 'query':
                queries.append((src, pert, rows[key]))
        rows[key][reading] = [float(x) for x in f[5:]]
    return gallery, queries


def identities(path):
    ids = {}
    for line in open(path):
        f = line.rstrip('\n').split('\t')
        if len(f) >= 2 and not f[0].startswith('#') and f[0] != 'file':
            ids[f[0].strip()] = f[1].strip()
    return ids


def l1(a, b):
    return sum(abs(x - y) for x, y in zip(a, b)) / len(a)


def l2(a, b):
    return math.sqrt(sum((x - y) ** 2 for x, y in zip(a, b)) / len(a))


def zscore(v):
    m = sum(v) / len(v)
    s = math.sqrt(sum((x - m) ** 2 for x in v) / len(v))
    return [(x - m) / s * SCALE for x in v]


def trimmed(frac):
    def d(a, b):
        diffs = sorted(abs(x - y) for x, y in zip(a, b))
        keep = diffs[:int(len(diffs) * (1 - frac))]
        return sum(keep) / len(keep)
    return d


def prefix(m):
    return lambda a, b: l1(zscore(a[:m]), zscore(b[:m]))


def resolution_aware(c, bins, modes):
    def dist(q, g):
        trusted = min(q['stats'][0], g['stats'][0]) / c  # modes i <= n / c
        m = max(8, min(bins, int((trusted - 1) * (bins - 1) / (modes - 1)) + 1))
        return l1(q[S], g[S]) if m >= bins else prefix(m)(q[S], g[S])
    return dist


def long_border(q):
    st = q['stats']  # vertices, faces, loops, border length, area, ...
    return st[4] > 0 and st[3] / math.sqrt(st[4]) >= 0.5


def centred_log(v):
    logs = [math.log(x) for x in v[1:]]
    m = sum(logs) / len(logs)
    return [x - m for x in logs]


def centred_for_partial(q, g, name):
    if not long_border(q):
        return l1(q[S], g[S])
    return l1(centred_log(q['eigenvalues']), centred_log(g['eigenvalues']))


def top1(gallery, queries, ids, dist):
    names = sorted(gallery)
    per = collections.defaultdict(lambda: [0, 0])
    for src, pert, q in queries:
        best = min(names, key=lambda g: (dist(q, gallery[g], g), g))
        per[pert][0] += ids[best] == ids[src]
        per[pert][1] += 1
    return per


def main():
    gallery, queries = load(sys.argv[1])
    ids = identities(sys.argv[2] if len(sys.argv) > 2 else 'bench/identities.tsv')
    bins = len(next(iter(gallery.values()))[S])
    modes = len(next(iter(gallery.values()))['eigenvalues']) - 1  # without the zero mode
    vec = lambda f: (lambda q, g, name: f(q[S], g[S]))
    readings = [('spectrum, L1 (the default)', vec(l1)), ('L2', vec(l2))]
    readings += [('trimmed L1, %d %% left out' % (f * 100), vec(trimmed(f)))
                 for f in (0.05, 0.10, 0.20)]
    readings += [('median bin difference',
                  vec(lambda a, b: sorted(abs(x - y) for x, y in zip(a, b))[len(a) // 2]))]
    readings += [('first %d bins, z-scored again' % m, vec(prefix(m))) for m in (32, 48, 56)]
    for c in (3, 10, 30):
        d = resolution_aware(c, bins, modes)
        readings.append(('resolution-aware, modes <= n / %d' % c, lambda q, g, name, d=d: d(q, g)))
    names = list(gallery)
    near = {a: sorted(l1(gallery[a][S], gallery[b][S]) for b in names if b != a) for a in names}
    for k in (1, 3, 5):
        r = {a: sum(near[a][:k]) / k for a in names}
        readings.append(('CSLS, K = %d' % k, lambda q, g, n, r=r: l1(q[S], g[S]) - 0.5 * r[n]))
        readings.append(('local scaling, K = %d' % k, lambda q, g, n, r=r: l1(q[S], g[S]) / r[n]))
    readings.append(('partial queries: centred log eigenvalues', centred_for_partial))
    base = None
    for label, dist in readings:
        per = top1(gallery, queries, ids, dist)
        hits, total = sum(a for a, n in per.values()), sum(n for a, n in per.values())
        base = base or per
        changed = ['%s %d->%d' % (p, base[p][0], per[p][0]) for p in per if per[p][0] != base[p][0]]
        print('%-40s %3d / %d  %5.1f %%  %s' % (label, hits, total, 100.0 * hits / total,
                                               ', '.join(changed)))


if __name__ == '__main__':
    main()
