/*
 * chol_split.c — cutting the supernodal elimination tree in two for the two-thread solve.
 *
 * Why: the block solve (chol_solve.c) is memory-bound on reading the factor. Splitting
 * the right-hand sides between threads makes each thread read the whole factor; splitting
 * the tree makes each read half of it. Disjoint subtrees can be solved independently
 * (forward: leaves up; backward: root down); only their common ancestors, the "top", need
 * both, and are done by one thread.
 *
 * The plan: start with the roots as the hanging subtrees; deal them to two bins largest
 * first; while the bins are unbalanced, move the heaviest hanging subtree's root into the
 * top and hang its children instead. On meshes the top ends up a few separator supernodes
 * (5-15% of the work) and the bins within ~10% of each other.
 */
#include "chol_internal.h"

#include <stdlib.h>
#include <string.h>

#define MAX_EXPANSIONS 32   /* subtree roots moved into the top at most */
#define TOP_SHARE_MAX 0.3   /* give up if the serial top would exceed this share */
#define BALANCE_GOAL 0.53   /* stop once the larger bin holds at most this share */
#define SPLIT_MIN_WORK 2e5  /* factor entries below which one thread is better anyway */

void swkdd_chol_split_free(swkdd_chol_split *sp)
{
    free(sp->ranges);
    free(sp->top);
    free(sp->top_row);
    memset(sp, 0, sizeof *sp);
}

typedef struct {
    int ns;
    int *parent, *first; /* parent supernode (-1: root), first supernode of the subtree */
    int *child_ptr, *child; /* children lists (CSR) */
    double *work, *subtree; /* entries of the supernode, of its subtree */
} tree;

static void tree_free(tree *t)
{
    free(t->parent);
    free(t->first);
    free(t->child_ptr);
    free(t->child);
    free(t->work);
    free(t->subtree);
}

/* Parent of s = the supernode holding its first off-diagonal row. Postorder is checked:
 * every child before its parent, every subtree contiguous. Returns -1 on OOM, 1 if the
 * tree is not in postorder (no split then), 0 otherwise. */
static int tree_build(const cholmod_factor *f, tree *t)
{
    const int *super = f->super, *pi = f->pi, *ls = f->s;
    int ns = (int)f->nsuper, n = (int)f->n;
    memset(t, 0, sizeof *t);
    t->ns = ns;
    int *col_super = malloc((size_t)n * sizeof *col_super);
    t->parent = malloc((size_t)ns * sizeof *t->parent);
    t->first = malloc((size_t)ns * sizeof *t->first);
    t->child_ptr = calloc((size_t)ns + 2, sizeof *t->child_ptr);
    t->child = malloc((size_t)ns * sizeof *t->child);
    t->work = malloc((size_t)ns * sizeof *t->work);
    t->subtree = malloc((size_t)ns * sizeof *t->subtree);
    if (!col_super || !t->parent || !t->first || !t->child_ptr || !t->child || !t->work ||
        !t->subtree) {
        free(col_super);
        return -1;
    }
    for (int s = 0; s < ns; s++)
        for (int j = super[s]; j < super[s + 1]; j++)
            col_super[j] = s;
    int postorder = 1;
    for (int s = 0; s < ns; s++) {
        int nc = super[s + 1] - super[s], nr = pi[s + 1] - pi[s];
        t->work[s] = (double)nc * nr - 0.5 * nc * (nc - 1);
        t->parent[s] = nr > nc ? col_super[ls[pi[s] + nc]] : -1;
        postorder &= t->parent[s] < 0 || t->parent[s] > s;
        t->first[s] = s;
        t->subtree[s] = t->work[s];
    }
    free(col_super);
    if (!postorder)
        return 1;
    for (int s = 0; s < ns; s++) /* children precede parents */
        if (t->parent[s] >= 0) {
            int p = t->parent[s];
            t->subtree[p] += t->subtree[s];
            if (t->first[s] < t->first[p])
                t->first[p] = t->first[s];
            t->child_ptr[p + 2]++;
        }
    for (int s = 0; s < ns; s++)
        t->child_ptr[s + 2] += t->child_ptr[s + 1];
    for (int s = 0; s < ns; s++)
        if (t->parent[s] >= 0)
            t->child[t->child_ptr[t->parent[s] + 1]++] = s;
    /* Contiguity: subtree(s) has exactly s - first(s) + 1 members. */
    int *size = calloc((size_t)ns, sizeof *size);
    if (!size)
        return -1;
    for (int s = 0; s < ns; s++) {
        size[s]++;
        if (t->parent[s] >= 0)
            size[t->parent[s]] += size[s];
        postorder &= size[s] == s - t->first[s] + 1;
    }
    free(size);
    return postorder ? 0 : 1;
}

/* Largest-first dealing of the hanging subtrees to two bins; returns the larger bin's
 * share and writes each subtree's bin. */
static double deal(const tree *t, const int *hang, int nh, int *bin)
{
    double load[2] = {0.0, 0.0};
    char *done = calloc((size_t)nh + 1, 1);
    if (!done)
        return 1.0;
    for (int step = 0; step < nh; step++) {
        int best = -1;
        for (int i = 0; i < nh; i++)
            if (!done[i] && (best < 0 || t->subtree[hang[i]] > t->subtree[hang[best]]))
                best = i;
        done[best] = 1;
        bin[best] = load[0] <= load[1] ? 0 : 1;
        load[bin[best]] += t->subtree[hang[best]];
    }
    free(done);
    double total = load[0] + load[1];
    return total > 0.0 ? (load[0] > load[1] ? load[0] : load[1]) / total : 1.0;
}

static int cmp_int(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

/* Writes the ranges, top list and top-row map from the final hanging set. */
static int write_plan(const cholmod_factor *f, const tree *t, int *hang, int nh, const int *bin,
                      int *top, int ntop, swkdd_chol_split *sp)
{
    const int *super = f->super;
    sp->ranges = malloc(2 * (size_t)nh * sizeof *sp->ranges);
    sp->top_row = malloc(f->n * sizeof *sp->top_row);
    sp->top = malloc(((size_t)ntop + 1) * sizeof *sp->top);
    if (!sp->ranges || !sp->top_row || !sp->top)
        return -1;
    int at = 0; /* hang is ascending, so each bin's ranges are too */
    for (int b = 0; b < 2; b++)
        for (int i = 0; i < nh; i++)
            if (bin[i] == b) {
                sp->ranges[2 * at] = t->first[hang[i]];
                sp->ranges[2 * at + 1] = hang[i] + 1;
                at++;
                sp->nranges[b]++;
            }
    qsort(top, (size_t)ntop, sizeof *top, cmp_int);
    memcpy(sp->top, top, (size_t)ntop * sizeof *top);
    sp->ntop = ntop;
    for (size_t r = 0; r < f->n; r++)
        sp->top_row[r] = -1;
    for (int i = 0; i < ntop; i++)
        for (int j = super[top[i]]; j < super[top[i] + 1]; j++)
            sp->top_row[j] = sp->ntop_rows++;
    return 0;
}

/* Moves the heaviest hanging subtree's root into the top, hanging its children. */
static void expand_heaviest(const tree *t, int *hang, int *nh, int *top, int *ntop)
{
    int best = 0;
    for (int i = 1; i < *nh; i++)
        if (t->subtree[hang[i]] > t->subtree[hang[best]])
            best = i;
    int h = hang[best];
    top[(*ntop)++] = h;
    hang[best] = hang[--*nh];
    for (int c = t->child_ptr[h]; c < t->child_ptr[h + 1]; c++)
        hang[(*nh)++] = t->child[c];
}

int swkdd_chol_split_plan(const cholmod_factor *f, swkdd_chol_split *sp)
{
    memset(sp, 0, sizeof *sp);
    tree t;
    int rc = tree_build(f, &t);
    int ns = t.ns, *hang = malloc(((size_t)ns + 1) * sizeof *hang);
    int *bin = malloc(((size_t)ns + 1) * sizeof *bin), *top = malloc(((size_t)ns + 1) * sizeof *top);
    if (rc < 0 || !hang || !bin || !top) {
        rc = -1;
        goto done;
    }
    double total = 0.0, top_work = 0.0;
    int nh = 0, ntop = 0;
    for (int s = 0; s < ns; s++)
        if (t.parent[s] < 0) {
            hang[nh++] = s;
            total += t.subtree[s];
        }
    if (rc == 1 || total < SPLIT_MIN_WORK) {
        rc = 0; /* no split: not postordered, or too small to be worth a thread */
        goto done;
    }
    double balance = deal(&t, hang, nh, bin);
    for (int e = 0; e < MAX_EXPANSIONS && balance > BALANCE_GOAL && nh > 0; e++) {
        int heaviest = hang[0];
        for (int i = 1; i < nh; i++)
            if (t.subtree[hang[i]] > t.subtree[heaviest])
                heaviest = hang[i];
        if (top_work + t.work[heaviest] > TOP_SHARE_MAX * total)
            break;
        top_work += t.work[heaviest];
        expand_heaviest(&t, hang, &nh, top, &ntop);
        balance = deal(&t, hang, nh, bin);
    }
    if (nh < 2 || balance > 0.7) {
        rc = 0;
        goto done;
    }
    /* Deal again on the ascending list, so that each bin's ranges come out in order. */
    qsort(hang, (size_t)nh, sizeof *hang, cmp_int);
    sp->balance = deal(&t, hang, nh, bin);
    sp->top_share = top_work / total;
    rc = write_plan(f, &t, hang, nh, bin, top, ntop, sp);
    sp->ok = rc == 0;
done:
    if (rc < 0 || !sp->ok) {
        int keep_rc = rc;
        swkdd_chol_split_free(sp);
        rc = keep_rc;
    }
    tree_free(&t);
    free(hang);
    free(bin);
    free(top);
    return rc < 0 ? -1 : 0;
}
