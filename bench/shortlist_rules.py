#!/usr/bin/env python3
"""shortlist_rules.py DUMP [N] — the verification shortlist's candidate rules, measured
offline (docs/benchmarks.md, "The verification shortlist", format 3).

DUMP is `bench_accuracy data/skulls --verify 20 --dump DUMP`: with 20 every gallery skull is
aligned to every copy, so its verified20 rows hold each (query, candidate)'s alignment score
1 + 1/(1 + 100 median_rel), and the verified top-1 of any shortlist S of N is the best
score within S (ties against the query), exactly as a run with that shortlist would give
(alignments do not depend on one another). The dump's last column (the query's warnings)
gives the open_border-gated variants. Prints, per rule: fragments verified first, recall@N
and verified top-1 over the perturbed copies, the fused ranking's own top-1, and every
perturbation where recall or verified top-1 is lower than with the spectrum's top N.
Ranking ties by gallery name, as the bench's index order.
"""
import sys, collections, itertools

OPEN = 2  # SWKDD_WARNING_OPEN_BORDER
dump = sys.argv[1]
N = int(sys.argv[2]) if len(sys.argv) > 2 else 10
READ = ['spectrum', 'logeig_z', 'swkdd', 'wkdd_cdf', 'wkdd_svd']

sim = collections.defaultdict(dict)  # (ranking, qkey) -> {cand: sim}
gen = collections.defaultdict(dict)  # qkey -> {cand: genuine}
warn = {}
pert = {}
for i, line in enumerate(open(dump)):
    if i == 0:
        continue
    r, q, p, c, g, s, rank, seed, w = line.rstrip('\n').split('\t')
    k = (q, p, seed)
    if r.startswith('verified'):
        r = 'verified'
    sim[(r, k)][c] = float(s)
    gen[k][c] = int(g)
    warn[k] = int(w)
    pert[k] = p

queries = [k for k in gen if any(gen[k].values())]  # those with a partner


def order(r, k):
    """Candidates by descending similarity, ties by name (the gallery's index order)."""
    d = sim[(r, k)]
    return sorted(d, key=lambda c: (-d[c], c))


def rrf(k, readings, kk=60):
    score = collections.Counter()
    for r in readings:
        for i, c in enumerate(order(r, k)):
            score[c] += 1.0 / (kk + i + 1)
    base = {c: i for i, c in enumerate(order('spectrum', k))}
    return sorted(score, key=lambda c: (-score[c], base[c]))


def union(k, readings, n=N):
    """The top ceil(n/len) of each reading, then filled from the readings in turn."""
    lists = [order(r, k) for r in readings]
    per = -(-n // len(readings))
    out = []
    for l in lists:
        for c in l[:per]:
            if c not in out and len(out) < n:
                out.append(c)
    return interleave_fill(out, lists, n)


def interleave_fill(out, lists, n):
    out = list(out)
    for tup in itertools.zip_longest(*lists):
        for c in tup:
            if c is not None and c not in out and len(out) < n:
                out.append(c)
    return out


def interleave(k, readings, n=N):
    return interleave_fill([], [order(r, k) for r in readings], n)


def gated(rule):
    return lambda k: rule(k) if warn[k] & OPEN else order('spectrum', k)


def top1_verified(k, short):
    v = sim[('verified', k)]
    s = short[:N]
    g = gen[k]
    best = max(v[c] for c in s)
    tied = [c for c in s if v[c] == best]
    return all(g[c] for c in tied)  # ties against the query


def measure(name, rule, fused_default=True):
    perq = collections.defaultdict(lambda: [0, 0, 0, 0])  # n, recall, verified, fused top1
    for k in queries:
        full = rule(k)
        short = full[:N]
        row = perq[pert[k]]
        row[0] += 1
        row[1] += any(gen[k][c] for c in short)
        row[2] += top1_verified(k, short)
        row[3] += gen[k][full[0]]
    return perq


def main():
    rules = [('spectrum (now)', lambda k: order('spectrum', k))]
    for r in READ[1:]:
        rules.append((r + ' alone', lambda k, r=r: order(r, k)))
    combos = [('spectrum', x) for x in READ[1:]] + [
        ('spectrum', 'logeig_z', 'wkdd_svd'), ('spectrum', 'wkdd_svd', 'swkdd'),
        ('spectrum', 'swkdd', 'wkdd_cdf', 'wkdd_svd'), tuple(READ)]
    for c in combos:
        nm = '+'.join(x.replace('spectrum', 'spec') for x in c)
        rules.append(('RRF60 ' + nm, lambda k, c=c: rrf(k, c)))
        rules.append(('union ' + nm, lambda k, c=c: union(k, c) + [x for x in order('spectrum', k) if x not in union(k, c)]))
        rules.append(('interleave ' + nm, lambda k, c=c: interleave(k, c, 99)))
    out = []
    for nm, rule in list(rules):
        out.append((nm, rule))
        if nm != 'spectrum (now)' and not nm.endswith('alone'):
            out.append(('gated ' + nm, gated(rule)))
    base = measure('base', rules[0][1])
    perts = sorted(base, key=lambda p: (p != 'leave-one-out', p))
    print('N =', N, ' queries with a partner:', len(queries))
    print('%-44s %8s %9s %9s %9s  %s' % ('rule', 'frag ver', 'recall', 'verified', 'fused t1', 'losses vs now (recall / verified) per perturbation'))
    for nm, rule in out:
        pq = measure(nm, rule)
        tot = [sum(pq[p][i] for p in pq if p != 'leave-one-out') for i in range(4)]
        fr = pq['fragment -25% plane']
        loss = []
        for p in perts:
            dr = pq[p][1] - base[p][1]
            dv = pq[p][2] - base[p][2]
            if dr < 0 or dv < 0:
                loss.append('%s %+d/%+d' % (p, dr, dv))
        print('%-44s %3d/%-4d %4d/%-4d %4d/%-4d %5.1f%%   %s' % (
            nm, fr[2], fr[0], tot[1], tot[0], tot[2], tot[0], 100.0 * tot[3] / tot[0],
            '; '.join(loss) if loss else '-'))


if __name__ == '__main__':
    main()
