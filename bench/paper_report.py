#!/usr/bin/env python3
"""paper_report.py WORK OUT ROC_PROGRAM DATA — writes OUT/REPORT.md, the report of
`make paper` (bench/paper.sh runs it; docs/paper.md describes the experiments).

WORK holds what the experiment programs printed: resample.tsv (bench/paper_resample.c),
morph.tsv (bench/paper_morph.c), matrix_READING.tsv (`swkdd matrix --tsv`),
descriptors/*.json (`swkdd describe --json`) and, when ROC_PROGRAM (bench_roc) exists,
roc/roc_summary.tsv. Every figure of ours is computed here from those files; the paper's
are copied from its Tables 1-3. No timings, nothing random: one commit, one report.
Standard library only.
"""
import csv, json, math, os, statistics, sys

READINGS = ['spectrum', 'swkdd', 'wkdd_cdf', 'wkdd_svd']
SHOWN = {'spectrum': 'spectrum (default ranking)', 'swkdd': 'SWKDD',
         'wkdd_cdf': 'wkdd_cdf', 'wkdd_svd': 'wkdd_svd'}
FRACTIONS = [1.0, 0.44, 0.23, 0.12, 0.05]
MORPH_LABELS = ['R1', 'M0.2', 'M0.4', 'M0.6', 'M0.8', 'R2']

# The paper's Table 3 (one female skull resampled; Fig. 9's vertex counts).
PAPER_T3_VERTICES = [38223, 16998, 8621, 4713, 1924]
PAPER_T3 = [[1.000000, 0.9587798, 0.9056897, 0.861239, 0.813233],
            [0.9587798, 1.000000, 0.938345, 0.888456, 0.847811],
            [0.9056897, 0.938345, 1.000000, 0.922565, 0.908961],
            [0.861239, 0.888456, 0.922565, 1.000000, 0.981453],
            [0.813233, 0.847811, 0.908961, 0.981453, 1.000000]]
# The paper's Tables 1 (female) and 2 (male): R1, F1..F4 (a = 0.2..0.8), R2.
PAPER_T1 = [[1.000000, 0.819253, 0.711221, 0.697863, 0.695526, 0.677464],
            [0.819253, 1.000000, 0.973012, 0.951868, 0.953956, 0.932365],
            [0.711221, 0.973012, 1.000000, 0.991893, 0.991472, 0.980058],
            [0.697863, 0.951868, 0.991893, 1.000000, 0.999588, 0.997192],
            [0.695526, 0.953956, 0.991472, 0.999588, 1.000000, 0.996961],
            [0.677464, 0.932365, 0.980058, 0.997192, 0.996961, 1.000000]]
PAPER_T2 = [[1.000000, 0.998806, 0.997007, 0.991150, 0.973169, 0.819047],
            [0.998806, 1.000000, 0.998545, 0.988778, 0.967815, 0.826089],
            [0.997007, 0.998545, 1.000000, 0.982464, 0.957577, 0.842712],
            [0.991150, 0.988778, 0.982464, 1.000000, 0.993286, 0.748852],
            [0.973169, 0.967815, 0.957577, 0.993286, 1.000000, 0.690204],
            [0.819047, 0.826089, 0.842712, 0.748852, 0.690204, 1.000000]]

# What each repo skull is (data/skulls/ATTRIBUTION.md), for the tables.
WHAT = {
    'chimp_cranium': 'chimpanzee cranium (RRmorph)',
    'clayscan_skull': 'human skull object, phone photogrammetry',
    'ct_human_skull': 'human skull from CT (Arothron), 118 open borders',
    'howler_cranium': 'howler monkey cranium (RRmorph)',
    'myohub_skull': 'human skull of a musculoskeletal model, 33 pieces',
    'odedstein_skull': 'human skull model (Thingiverse), closed',
    'odedstein_skull_low': 'the same skull remeshed at 5k vertices',
    'openforge_skull_a': 'human skull model (MakerBot), 3 pieces',
    'openforge_skull_b': 'low-poly skull model, 11 pieces',
    'openforge_skull_c': 'skull model, closed',
    'openforge_skull_d': 'another skull model, closed',
    'openforge_skull_e': 'skull c with parts split off, open borders',
    'openforge_skull_f': 'stylised skull model, closed',
    'openforge_skull_g': '3D-scanned skull, hollow top',
    'rat_skull': 'rat skull from CT (Arothron)',
    'strixman_skull': 'human skull model, 30 pieces',
}


def stem(name):
    return os.path.splitext(os.path.basename(name))[0]


def read_tsv(path):
    with open(path, newline='') as f:
        return list(csv.DictReader(f, delimiter='\t'))


def f3(x):
    return 'n/a' if x is None or (isinstance(x, float) and math.isnan(x)) else '%.3f' % x


def f4(x):
    return '%.4f' % x


def table(header, rows):
    out = ['| ' + ' | '.join(header) + ' |', '|' + '---|' * len(header)]
    out += ['| ' + ' | '.join(str(c) for c in r) + ' |' for r in rows]
    return '\n'.join(out) + '\n'


def monotone_row(m, i):
    """Row i falls off on both sides of its diagonal: nearer morphs at least as similar."""
    left = [m[i][j] for j in range(i)]
    right = [m[i][j] for j in range(i + 1, len(m))]
    return all(a <= b for a, b in zip(left, left[1:])) and \
        all(a >= b for a, b in zip(right, right[1:]))


def matrices(rows, key, n):
    """{(config..., reading): n x n matrix} from long-format TSV rows."""
    out = {}
    for r in rows:
        m = out.setdefault(key(r) + (r['reading'],), [[None] * n for _ in range(n)])
        m[int(r['row'])][int(r['col'])] = float(r['similarity'])
    return out


def matrix_table(labels, m, digits=4):
    fmt = '%.' + str(digits) + 'f'
    return table([''] + labels, [[labels[i]] + [fmt % v for v in m[i]] for i in range(len(m))])


# ---- 1. resampling ---------------------------------------------------------------------

def resampling(work):
    rows = read_tsv(os.path.join(work, 'resample.tsv'))
    skulls = []
    for r in rows:
        if r['skull'] not in skulls:
            skulls.append(r['skull'])
    mats = matrices(rows, lambda r: (r['skull'],), len(FRACTIONS))
    verts = {}
    for r in rows:
        verts.setdefault(r['skull'], [0] * len(FRACTIONS))[int(r['row'])] = int(r['vertices_row'])
    out = ['## 1. Resampling (Table 3, §4.3)\n',
           'Every skull of `data/skulls` with at least 20,000 vertices (the paper\'s skull has '
           '38,223) is resampled by the pipeline\'s own quadric simplifier '
           '(`swkdd_mesh_simplify_to_vertices`, what `swkdd_describe` runs under its vertex '
           'budget) to the paper\'s vertex fractions 1, 0.44, 0.23, 0.12 and 0.05 (its 38,223, '
           '16,998, 8,621, 4,713 and 1,924 vertices), and each of the five is described with '
           'the default parameters **but the vertex budget switched off** (`max_vertices = 0`, '
           '`--max-vertices 0` on the command line). The default budget (20,000) simplifies '
           'every larger mesh to 20,000 vertices before its spectrum, so with it the fractions '
           '1 and 0.44 of a 50,000-vertex skull (and 1, 0.44 and 0.23 of the rat\'s 130,082) '
           'would reach the spectrum at the same 20,000 vertices, and the table would measure '
           'the simplifier twice instead of the resolution. Program: `bench/paper_resample.c`.\n',
           table(['skull', 'what', 'vertices at 1, 0.44, 0.23, 0.12, 0.05'],
                 [[stem(s), WHAT.get(stem(s), ''), ', '.join('{:,}'.format(v) for v in verts[s])]
                  for s in skulls]),
           'The similarity of the original to each resampled mesh (the first row of each 5 x 5 '
           'matrix), beside the paper\'s first row of Table 3:\n']
    head = ['skull'] + ['%g' % f for f in FRACTIONS[1:]] + ['falls with the fraction']
    for v in READINGS:
        body = [['**paper (Table 3, SWKDD)**'] +
                ['**%s**' % f3(x) for x in PAPER_T3[0][1:]] + ['yes']]
        for s in skulls:
            first = mats[(s, v)][0]
            body.append([stem(s)] + [f3(x) for x in first[1:]] +
                        ['yes' if monotone_row(mats[(s, v)], 0) else 'no'])
        columns = [[mats[(s, v)][0][j] for s in skulls] for j in range(1, len(FRACTIONS))]
        falls = sum(monotone_row(mats[(s, v)], 0) for s in skulls)
        body.append(['*median of %d*' % len(skulls)] +
                    ['*%s*' % f3(statistics.median(c)) for c in columns] +
                    ['%d of %d' % (falls, len(skulls))])
        body.append(['*lowest*'] + ['*%s*' % f3(min(c)) for c in columns] + [''])
        out += ['**%s**\n' % SHOWN[v], table(head, body)]
    out.append(resampling_summary(skulls, mats))
    out.append('<details><summary>The full 5 x 5 matrices</summary>\n')
    labels = ['%g' % f for f in FRACTIONS]
    out += ['**paper, Table 3** (vertices %s)\n' %
            ', '.join('{:,}'.format(v) for v in PAPER_T3_VERTICES),
            matrix_table(labels, PAPER_T3)]
    for s in skulls:
        for v in READINGS:
            out += ['**%s, %s**\n' % (stem(s), SHOWN[v]), matrix_table(labels, mats[(s, v)])]
    out.append('</details>\n')
    return '\n'.join(out)


def resampling_summary(skulls, mats):
    lines = ['What the rows say, reading by reading (the paper: every resampled mesh above 0.8 '
             'to its original, falling with the vertex count; SPEC §9\'s target for quadric '
             'decimation: at least 0.95 at every level):\n']
    for v in READINGS:
        firsts = [mats[(s, v)][0][1:] for s in skulls]
        above08 = sum(all(x > 0.8 for x in r) for r in firsts)
        above095 = sum(all(x >= 0.95 for x in r) for r in firsts)
        at_least_paper = sum(all(x >= p for x, p in zip(r, PAPER_T3[0][1:])) for r in firsts)
        falls = sum(monotone_row(mats[(s, v)], 0) for s in skulls)
        lowest = min(min(r) for r in firsts)
        worst = skulls[[min(r) for r in firsts].index(lowest)]
        at005 = [r[-1] for r in firsts]
        lines.append('- %s: %d of %d skulls above 0.8 at every fraction, %d at 0.95 or more, %d at '
                     'or above the paper\'s value at every fraction; the similarity falls '
                     'steadily with the fraction for %d; at 0.05 the median is %s; the lowest '
                     'figure is %s (%s).' % (SHOWN[v], above08, len(skulls), above095,
                                             at_least_paper, falls,
                                             f3(statistics.median(at005)), f3(lowest), stem(worst)))
    worst = {}
    for v in READINGS:
        lows = [min(mats[(s, v)][0][1:]) for s in skulls]
        worst.setdefault(skulls[lows.index(min(lows))], []).append(SHOWN[v])
    lines.append('\nWhy ours differ from the paper\'s row: its skull is a registered, '
                 'hole-filled CT surface resampled by a method the paper does not name; ours are '
                 'public meshes as published, simplified by quadric edge collapse, so each row '
                 'measures that skull\'s mesh as much as the descriptor. The lowest figure of '
                 'each reading belongs to %s.' % '; '.join(
                     '%s (%s) under %s' % (stem(k), WHAT.get(stem(k), 'see ATTRIBUTION.md'),
                                           ', '.join(vs)) for k, vs in worst.items()))
    return '\n'.join(lines) + '\n'


# ---- 2. morphing -----------------------------------------------------------------------

def morph_set(work, name):
    """(configs, info, mats) of one morph TSV; configs in the program's order."""
    rows = read_tsv(os.path.join(work, name))
    configs, info = [], {}
    for r in rows:
        c = (r['skull'], int(r['seed']))
        if c not in info:
            configs.append(c)
            info[c] = r
    return configs, info, matrices(rows, lambda r: (r['skull'], int(r['seed'])), 6)


def morphing(work):
    main = morph_set(work, 'morph.tsv')
    control = morph_set(work, 'morph_spectrum.tsv')
    configs, info, mats = main
    first = info[configs[0]]
    skulls = sorted({c[0] for c in configs}, key=[c[0] for c in configs].index)
    seeds = sorted({c[1] for c in configs})
    out = ['## 2. Morphing (Tables 1–2, Fig. 5, §4.1)\n',
           'The paper interpolates between two subjects\' skulls R1 and R2 in correspondence '
           '(its ref. [31]); we have no pair of skulls in dense correspondence, so R2 is a '
           'smooth deformation of R1 with R1\'s connectivity. R1 is the skull resampled to at '
           'most {:,} vertices (under the default budget, so the pipeline keeps every morph\'s '
           'connectivity); φ is a sum of six seeded Gaussian bumps (centres on seeded vertices, '
           'widths 0.25–0.5 of the RMS radius, seeded signs and weights) scaled to max |φ| = 1; '
           'R2 moves every vertex along the ray from the centroid to exp(A φ) times its '
           'distance (a radial stretch: both faces of a thin wall move alike, nothing folds '
           'through the centroid). A is found by bisection so that the **SWKDD** similarity '
           'S(R1, R2) is within {} of {} (the paper\'s male S(R1, R2) = 0.819). The morphs are '
           'M_a = (1 − a) R1 + a R2 at a = 0.2, 0.4, 0.6, 0.8, all described with the default '
           'parameters: {} skulls × {} seeds = {} morph sequences. As a control the same '
           'sequences are made again with R2 sized on the **spectrum**\'s S(R1, R2) = {} '
           'instead. Program: `bench/paper_morph.c`.\n'.format(
               max(int(info[c]['vertices']) for c in configs), first['tolerance'],
               first['target'], len(skulls), len(seeds), len(configs), first['target'])]
    out.append('A row is **monotone** when the similarity falls off on both sides of its '
               'diagonal: a morph nearer in a is at least as similar. The paper\'s male R2 '
               'row (0.819, 0.826, 0.843, 0.749, 0.690 from R1 to M0.8) is not: it should rise '
               'towards R2.\n')
    out.append(monotone_table(main, control))
    out.append(morph_findings(main, control))
    out.append('### R2 sized on SWKDD (the paper\'s design)\n')
    out.append(morph_configs(main, 'swkdd'))
    out.append(mean_matrices(main))
    out += ['**paper, Table 1 (female)**\n', matrix_table(MORPH_LABELS, PAPER_T1, 3),
            '**paper, Table 2 (male)**\n', matrix_table(MORPH_LABELS, PAPER_T2, 3)]
    out.append('### Control: R2 sized on the spectrum\n')
    out.append(morph_configs(control, 'spectrum'))
    out.append(mean_matrices(control))
    for title, (cs, _, ms) in (('sized on SWKDD', main), ('sized on the spectrum', control)):
        out.append('<details><summary>Every sequence\'s matrices, %s</summary>\n' % title)
        for c in cs:
            for v in READINGS:
                out += ['**%s seed %d, %s**\n' % (stem(c[0]), c[1], SHOWN[v]),
                        matrix_table(MORPH_LABELS, ms[c + (v,)])]
        out.append('</details>\n')
    return '\n'.join(out)


def morph_configs(mset, sized_on):
    configs, info, mats = mset
    body = []
    for c in configs:
        a = float(info[c]['amplitude'])
        on = info[c]['on_target'] == '1'
        body.append([stem(c[0]), c[1], '{:,}'.format(int(info[c]['vertices'])), '%.4f' % a,
                     '×%.3f' % math.exp(a)] +
                    [f3(mats[c + (v,)][0][5]) for v in READINGS] +
                    ['yes' if on else 'no: jumps %s → %s' % (f3(float(info[c]['s_lo'])),
                                                             f3(float(info[c]['s_hi'])))])
    return ('The deformation each sequence needed (A, and the peak stretch exp(A) at φ\'s '
            'largest bump) and S(R1, R2) under every reading:\n\n' +
            table(['skull', 'seed', 'vertices', 'A', 'peak stretch', 'S spectrum', 'S SWKDD',
                   'S wkdd_cdf', 'S wkdd_svd', '%s on target' % SHOWN[sized_on]], body))


def mean_matrices(mset):
    configs, _, mats = mset
    out = ['The mean matrix over the %d sequences, per reading (the paper\'s Tables 1–2 are '
           'one sequence each):\n' % len(configs)]
    for v in READINGS:
        mean = [[statistics.mean(mats[c + (v,)][i][j] for c in configs) for j in range(6)]
                for i in range(6)]
        out += ['**%s**\n' % SHOWN[v], matrix_table(MORPH_LABELS, mean, 3)]
    return '\n'.join(out)


def monotone_counts(mset, v):
    configs, _, mats = mset
    ms = [mats[c + (v,)] for c in configs]
    return (sum(monotone_row(m, i) for m in ms for i in range(6)), 6 * len(ms),
            sum(monotone_row(m, 0) for m in ms), sum(monotone_row(m, 5) for m in ms),
            sum(all(monotone_row(m, i) for i in range(6)) for m in ms), len(ms))


def monotone_table(main, control):
    body = []
    for title, mset in (('sized on SWKDD', main), ('sized on the spectrum', control)):
        for v in READINGS:
            rows, total, r1, r2, whole, n = monotone_counts(mset, v)
            body.append([title, SHOWN[v], '%d / %d' % (rows, total), '%d / %d' % (r1, n),
                         '%d / %d' % (r2, n), '%d / %d' % (whole, n)])
    for name, m in (('paper Table 1 (female)', PAPER_T1), ('paper Table 2 (male)', PAPER_T2)):
        body.append([name, 'SWKDD', '%d / 6' % sum(monotone_row(m, i) for i in range(6)),
                     '%d / 1' % monotone_row(m, 0), '%d / 1' % monotone_row(m, 5),
                     '%d / 1' % all(monotone_row(m, i) for i in range(6))])
    return 'Monotone rows:\n\n' + table(['R2', 'reading', 'all rows', 'R1 rows', 'R2 rows',
                                         'whole matrix'], body)


def morph_findings(main, control):
    """The sentences that say what the counts show, from the numbers."""
    configs, info, mats = main
    on = [c for c in configs if info[c]['on_target'] == '1']
    off = [c for c in configs if info[c]['on_target'] != '1']
    stretch = [math.exp(float(info[c]['amplitude'])) for c in on] or [float('nan')]
    s_spec = [mats[c + ('spectrum',)][0][5] for c in on] or [float('nan')]
    cc, ci, cm = control
    c_stretch = [math.exp(float(ci[c]['amplitude'])) for c in cc]
    c_swkdd = [cm[c + ('swkdd',)][0][5] for c in cc]
    count = {v: monotone_counts(main, v)[0] for v in READINGS}
    c_count = {v: monotone_counts(control, v)[0] for v in READINGS}
    total = 6 * len(configs)
    lines = ['What this shows:\n',
             '- SWKDD needs a large deformation to fall to 0.82: the sequences on target took a '
             'peak stretch of ×%.2f to ×%.2f (median ×%.2f), and the spectrum puts the same R2 '
             'at a median S(R1, R2) of %s (range %s–%s). Sized on the spectrum instead, R2 '
             'needs a peak stretch of only ×%.3f to ×%.3f, and SWKDD then gives S(R1, R2) = %s '
             'to %s. SWKDD reads the z-scored distribution of wave-kernel distances, which a '
             'smooth change of shape moves little, so its 0.82 stands for a far larger change '
             'than the spectrum\'s 0.82.' % (
                 min(stretch), max(stretch), statistics.median(stretch),
                 f3(statistics.median(s_spec)), f3(min(s_spec)), f3(max(s_spec)),
                 min(c_stretch), max(c_stretch), f3(min(c_swkdd)), f3(max(c_swkdd))),
             '- Monotone rows, R2 sized on SWKDD: spectrum %d, SWKDD %d, wkdd_cdf %d, wkdd_svd '
             '%d of %d; sized on the spectrum: %d, %d, %d, %d of %d. Along a morph linear in '
             'the vertex positions every row should be monotone; a reading whose rows are not '
             'orders near-identical shapes by noise of its own (which sample points are '
             'drawn, where the CDF\'s thresholds fall), as the paper\'s own tables do (%d and %d '
             'of 6 rows monotone).' % (
                 count['spectrum'], count['swkdd'], count['wkdd_cdf'], count['wkdd_svd'], total,
                 c_count['spectrum'], c_count['swkdd'], c_count['wkdd_cdf'],
                 c_count['wkdd_svd'], 6 * len(cc),
                 sum(monotone_row(PAPER_T1, i) for i in range(6)),
                 sum(monotone_row(PAPER_T2, i) for i in range(6)))]
    r1 = {v: monotone_counts(main, v)[2] for v in READINGS}
    c_r1 = {v: monotone_counts(control, v)[2] for v in READINGS}
    lines.append('- The paper\'s claim, that S(R1, ·) falls along the morph (its R1 rows are '
                 'monotone in both tables), holds for SWKDD in %d of our %d sequences sized on '
                 'SWKDD and %d of %d sized on the spectrum; for the spectrum in %d and %d.' % (
                     r1['swkdd'], len(configs), c_r1['swkdd'], len(cc), r1['spectrum'],
                     c_r1['spectrum']))
    for c in off:
        lines.append('- %s seed %d did not reach the target: SWKDD\'s S(R1, R2) jumps from %s '
                     'to %s within a change of A below 0.01 %% (A = %s). wkdd_cdf jumps with '
                     'it while the spectrum does not; the likely cause is that the CDF\'s '
                     'thresholds run up to the largest distance between sample points, an '
                     'extreme value that moves when farthest-point sampling picks another '
                     'point. The sequence is kept at the end nearer the target and counted '
                     'above.' % (stem(c[0]), c[1], f3(float(info[c]['s_lo'])),
                                 f3(float(info[c]['s_hi'])), info[c]['amplitude']))
    return '\n'.join(lines) + '\n'


# ---- 3. heat maps ----------------------------------------------------------------------

def identities(data):
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'identities.tsv')
    ids = {}
    if os.path.exists(path):
        with open(path) as f:
            for line in f:
                if line.startswith('#') or line.startswith('file\t'):
                    continue
                parts = line.rstrip('\n').split('\t')
                if len(parts) >= 2:
                    ids[stem(parts[0])] = parts[1]
    return ids


def read_matrix(path):
    with open(path) as f:
        lines = [l.rstrip('\n').split('\t') for l in f if l.strip()]
    labels = lines[0][1:]
    return labels, [[float(x) for x in l[1:]] for l in lines[1:]]


def heat_maps(work, data):
    descs = {}
    ddir = os.path.join(work, 'descriptors')
    for name in sorted(os.listdir(ddir)):
        with open(os.path.join(ddir, name)) as f:
            descs[stem(name)] = json.load(f)
    ids = identities(data)
    out = ['## 3. Similarity heat maps (Figs 7–8, §4.2)\n',
           'Every skull of `data/skulls`, described once with the default parameters (`swkdd '
           'describe --json`), and its similarity matrix under each reading drawn by `swkdd '
           'matrix --variant READING --png` (dark = least similar, yellow = most; the colour '
           'bar gives the range). The paper draws 5 male and 5 female skulls of one population '
           'beside their faces, to show that skull and face similarities change together; we '
           'have no faces, and our skulls are of four species and many scanning pipelines, so '
           'these maps show how each reading spreads different skulls apart and whether it '
           'finds the two pairs of files that show one skull (judged by geometry, '
           '`bench/identities.tsv`).\n']
    rows = []
    for i, (s, d) in enumerate(descs.items()):
        m = d['mesh']
        warn = ', '.join(w['code'] for w in d.get('warnings', [])) or '—'
        rows.append([i + 1, s, WHAT.get(s, ''), '{:,}'.format(m['vertices_in']),
                     '{:,}'.format(m['vertices']), warn])
    out.append(table(['#', 'skull', 'what', 'vertices', 'used by the spectrum', 'warnings'], rows))
    for v in READINGS:
        out.append('**%s**\n\n![%s heat map](heatmap_%s.png)\n' % (SHOWN[v], v, v))
    out.append(heat_summary(work, ids))
    out.append('<details><summary>The matrices</summary>\n')
    for v in READINGS:
        labels, m = read_matrix(os.path.join(work, 'matrix_%s.tsv' % v))
        nums = [str(i + 1) for i in range(len(labels))]
        out += ['**%s** (rows and columns numbered as the table above)\n' % SHOWN[v],
                table([''] + nums, [[nums[i]] + ['%.3f' % x for x in m[i]] for i in range(len(m))])]
    out.append('</details>\n')
    return '\n'.join(out)


def heat_summary(work, ids):
    pairs, body = None, []
    for v in READINGS:
        labels, m = read_matrix(os.path.join(work, 'matrix_%s.tsv' % v))
        n = len(labels)
        one = [(i, j) for i in range(n) for j in range(i + 1, n)
               if ids.get(labels[i]) is not None and ids.get(labels[i]) == ids.get(labels[j])]
        diff = [m[i][j] for i in range(n) for j in range(i + 1, n) if (i, j) not in one]
        rank = lambda i, j: 1 + sum(m[i][k] > m[i][j] for k in range(n) if k not in (i, j))
        pairs = [(labels[i], labels[j]) for i, j in one]
        body.append([SHOWN[v]] + ['%s (rank %d, %d)' % (f3(m[i][j]), rank(i, j), rank(j, i))
                                  for i, j in one] +
                    [f3(statistics.median(diff)), '%s–%s' % (f3(min(diff)), f3(max(diff)))])
    return ('The pairs of files that show one skull (by geometry), with the rank of each one '
            'in the other\'s row (1: the most similar of the other %d skulls), against every '
            'pair of different skulls:\n\n' % (len(labels) - 1) +
            table(['reading'] + ['%s / %s' % p for p in pairs] +
                  ['different skulls: median S', 'range'], body))


# ---- 4. ROC ----------------------------------------------------------------------------

def roc(work, program):
    path = os.path.join(work, 'roc', 'roc_summary.tsv')
    out = ['## 4. Sex classification ROC (Fig. 10, §4.4)\n',
           'The paper trains LIBSVM on the descriptors of its 70 male and 70 female subjects '
           'and reports that SWKDD\'s AUC is above wkdd_cdf\'s and wkdd_svd\'s, for faces and '
           'skulls (curves only, no AUC figures in the text).\n']
    status_path = os.path.join(work, 'roc_status')
    status = open(status_path).read().strip() if os.path.exists(status_path) else 'absent'
    if not os.path.exists(path) and status.startswith('failed'):
        out.append('**Not produced**: `%s` ran and %s (its output: `roc.log` in the work '
                   'folder), so there is no ROC figure or table here.\n' % (program, status))
        return '\n'.join(out)
    if not os.path.exists(path):
        out.append('**Not produced in this build**: `%s` does not exist, so the ROC program '
                   'could not run and there is no ROC figure or table here. A build that has '
                   'it (bench/bench_roc.c) writes this section: the estimator on a synthetic '
                   'labelled collection made from the repo\'s skulls, one curve per reading, '
                   'the AUC with its interval.\n' % program)
        return '\n'.join(out)
    rows = read_tsv(path)
    out.append('Our collection is synthetic (labelled skulls made from the repo\'s own by '
               'smooth random deformations, the two classes differing by a known regional '
               'shape difference at two strengths), so this measures whether a reading carries '
               'a known shape difference through the estimator, not sexual dimorphism.\n')
    out.append('![ROC curves](roc.png)\n')
    out.append(table(['strength', 'reading', 'AUC', '95 % interval', 'female', 'male', 'C',
                      'γ'],
                     [[r['strength'], r['reading'], f3(float(r['auc'])),
                       '%s–%s' % (f3(float(r['auc_lo'])), f3(float(r['auc_hi']))),
                       r['n_female'], r['n_male'], r['chosen_C'], r['chosen_gamma']]
                      for r in rows]))
    claims = []
    for strength in sorted({r['strength'] for r in rows}):
        auc = {r['reading']: r for r in rows if r['strength'] == strength}
        if not all(k in auc for k in ('swkdd', 'wkdd_cdf', 'wkdd_svd')):
            continue
        s = auc['swkdd']
        parts = []
        for k in ('wkdd_cdf', 'wkdd_svd'):
            o = auc[k]
            if float(s['auc_lo']) > float(o['auc_hi']):
                parts.append('above %s %s, its interval clear of it' % (k, f3(float(o['auc']))))
            elif float(s['auc_hi']) < float(o['auc_lo']):
                parts.append('below %s %s, its interval clear of it' % (k, f3(float(o['auc']))))
            else:
                parts.append('%s %s %s, the intervals overlapping (no order established)' % (
                    'above' if float(s['auc']) > float(o['auc']) else 'not above', k,
                    f3(float(o['auc']))))
        claims.append('- %s: SWKDD\'s AUC %s is %s.' % (strength, f3(float(s['auc'])),
                                                     '; '.join(parts)))
    if claims:
        out += ['The paper\'s claim (SWKDD above wkdd_cdf and wkdd_svd), on our collection:\n',
                '\n'.join(claims) + '\n']
    return '\n'.join(out)


# ---- the report ------------------------------------------------------------------------

def limits(work):
    descs = []
    ddir = os.path.join(work, 'descriptors')
    for name in sorted(os.listdir(ddir)):
        with open(os.path.join(ddir, name)) as f:
            descs.append(json.load(f)['mesh']['vertices_in'])
    resampled = []
    for r in read_tsv(os.path.join(work, 'resample.tsv')):
        if stem(r['skull']) not in resampled:
            resampled.append(stem(r['skull']))
    return '\n'.join([
        '## What the public-skull figures do and do not show\n',
        '- The paper\'s data are private: CT scans of 140 volunteers (70 male, 70 female, mostly '
        'Han Chinese, Xianyang Hospital), registered and hole-filled into one coordinate frame and '
        'scale. Ours are the %d public meshes of `data/skulls`: human skulls and models, a '
        'chimpanzee, a howler monkey and a rat, from CT, 3D scans, photogrammetry and '
        'modelling tools, at {:,} to {:,} vertices, some in many pieces or with open '
        'borders. No figure here is a re-measurement of the paper\'s; each is the paper\'s '
        'design run on different data.'.format(min(descs), max(descs)) % len(descs),
        '- Resampling shows how each reading holds up when the same surface is given with '
        'fewer vertices, on real meshes of many kinds; it does not show the paper\'s value for '
        'a registered CT skull, and the skulls that qualify (20,000 vertices or more) are '
        'only %d (%s), not all of them human.' % (len(resampled), ', '.join(resampled)),
        '- Morphing shows whether a reading orders a known, smooth, one-parameter family of '
        'shapes; our R2 is a synthetic deformation of R1, not another person, so it does not '
        'show how similar two people\'s skulls are, and the amplitude that gives 0.82 says '
        'how sensitive SWKDD is, not how different people are.',
        '- The heat maps show the spread each reading gives to different skulls and whether '
        'it finds the two one-skull pairs; they cannot show the paper\'s skull-face agreement '
        '(no faces) and mix species, so their contrast is larger than within one population.',
        '- The ROC (when present) is on a synthetic collection with a known regional '
        'difference: it tests the estimator and the readings, not sex estimation on real '
        'skulls, which needs a documented reference collection.',
    ]) + '\n'


def header(work):
    ddir = os.path.join(work, 'descriptors')
    params = {}
    for name in sorted(os.listdir(ddir)):
        with open(os.path.join(ddir, name)) as f:
            params = json.load(f)['params']
        break
    shown = ', '.join('%s = %s' % (k, params[k]) for k in params if k != 'version')
    return '\n'.join([
        '# The paper\'s experiments on public skulls\n',
        'Written by `make paper` (bench/paper.sh; the design of each experiment: '
        '[docs/paper.md](../docs/paper.md)). The paper is Wang et al., "Synthetic wave kernel '
        'distance distribution for 3D skull similarity measurement" (Mathematical Problems in '
        'Engineering; [docs/method.md](../docs/method.md)); its data are private, so each '
        'experiment is its design '
        'run on the repo\'s public skulls, with the paper\'s figures beside ours. Descriptor '
        'format %s; default parameters: %s. Every step is seeded or free of randomness: the '
        'same commit writes the same report.\n' % (params.get('version', '?'), shown)])


def main():
    if len(sys.argv) != 5:
        sys.exit('usage: paper_report.py WORK OUT ROC_PROGRAM DATA')
    work, out, program, data = sys.argv[1:]
    text = '\n'.join([header(work), resampling(work), morphing(work), heat_maps(work, data),
                      roc(work, program), limits(work)])
    tmp = os.path.join(out, 'REPORT.md.tmp')
    with open(tmp, 'w') as f:
        f.write(text)
    os.replace(tmp, os.path.join(out, 'REPORT.md'))


if __name__ == '__main__':
    main()
