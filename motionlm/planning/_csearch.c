/* The A* loop of motionlm.planning.search, compiled: the same search over a model graph whose
 * states were enumerated once (motionlm/planning/csearch.py builds the arrays; docs/planning.md).
 *
 * It computes exactly what search._astar_run computes, in the same floating-point operations
 * (no -ffast-math): f = cost + h with h read from the Heuristic's H table (Heuristic.__call__'s
 * cell arithmetic, Python's float floor division included), ties broken by (f, -position,
 * insertion counter), constraints 2 and 3 (_AllowedLookup, hold limits with POSITION_TOL_M), the
 * slip limit (_extend_slip), the merge key (model state, token, position rounded to 9 decimals
 * as round(x, 9) rounds it, hold starts, slip intervals rounded), the goal test and the budgets.
 * CPython API and the buffer protocol only (no numpy headers). Positions must stay below 1e6 m
 * (the rounding's fast path; csearch.py checks the task's distance).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define TOL 1e-9 /* motionlm.planning.task.POSITION_TOL_M */
#define NO_HOLD (-1.0)
#define NO_SLIP INT64_MIN
#define KEEP_ITEMS (1 << 16) /* the most nodes / heap items / entries (4x slots) kept between calls */

typedef struct {
    double f, negpos;
    int64_t counter;
    int32_t node;
} HeapItem;

typedef struct {
    int32_t g, parent, si; /* graph node, parent search node (-1: start), successor entry (-1: start) */
    int32_t entry;         /* its merge key's Entry */
    double cost, pos, lp, pen;
    double hold[4];
    double slo[4], shi[4]; /* NaN: the limb is free */
} SNode;

typedef struct { /* a merge key and the least cost pushed under it */
    int32_t state, token;
    int64_t pos_r;
    double hold[4];
    int64_t slip_r[8];
    double best;
} Entry;

typedef struct { /* the open-addressing index of the entries */
    uint64_t hash;
    uint32_t idx, gen; /* gen: the search that wrote it (Table.gen); others' slots are empty */
} Slot;

typedef struct {
    /* graph */
    const int32_t *node_token, *node_state, *node_ctx, *edge_next;
    const int64_t *node_off, *tok_off;
    const double *edge_lp;
    /* the problem's successor entries */
    const double *s_t, *contact;
    const int32_t *s_mask, *s_keep, *s_begin;
    /* constraint 2 */
    const double *bps;
    const int32_t *at, *between;
    Py_ssize_t n_bps;
    int before;
    double max_hold[4], weight, max_slip;
    int has_slip;
    int32_t end_id;
    double D;
    /* heuristic */
    const double *H; /* (K + 1, NH): h of context i in cell row j at H[j * NH + i] */
    Py_ssize_t NH, K;
    double cell;
} Ctx;

/* ---- round(x, 9) as an integer count of 1e-9 (equal iff Python's round gives equal floats) */
static int64_t round9(double x) {
    double y = x * 1e9;
    if (fabs(y) < 1e12) {
        double fl = floor(y), fr = y - fl;
        if (fabs(fr - 0.5) > 1e-3) return (int64_t)(fr < 0.5 ? fl : fl + 1.0);
    }
    /* near a tie (or large): correctly rounded decimal, as CPython's round() (dtoa) gives it */
    char buf[64];
    snprintf(buf, sizeof buf, "%.9f", x);
    return (int64_t)llround(strtod(buf, NULL) * 1e9);
}

/* Python's float floor division (CPython's _float_div_mod) */
static double py_floordiv(double vx, double wx) {
    double mod = fmod(vx, wx);
    double div = (vx - mod) / wx;
    if (mod) {
        if ((wx < 0) != (mod < 0)) div -= 1.0;
    }
    double floordiv;
    if (div) {
        floordiv = floor(div);
        if (div - floordiv > 0.5) floordiv += 1.0;
    } else {
        floordiv = copysign(0.0, vx / wx);
    }
    return floordiv;
}

static int allowed_at(const Ctx *c, double p) {
    double q = p - TOL;
    Py_ssize_t lo = 0, hi = c->n_bps;
    while (lo < hi) { /* bisect_left */
        Py_ssize_t mid = (lo + hi) / 2;
        if (c->bps[mid] < q) lo = mid + 1;
        else hi = mid;
    }
    if (lo < c->n_bps && c->bps[lo] - p <= TOL) return c->at[lo];
    return lo == 0 ? c->before : c->between[lo - 1];
}

/* where h of context ctx (>= 0) at pos is in H (Heuristic.__call__'s cells) */
static inline const double *h_at(const Ctx *c, int32_t ctx, double pos) {
    double r = c->D - pos;
    if (r <= TOL) return c->H + ctx;
    double q = r / c->cell, fq = floor(q), fd;
    if (q - fq > 1e-6 && q - fq < 1.0 - 1e-6) fd = fq; /* far from an integer: every rounding floors alike */
    else fd = py_floordiv(r, c->cell);
    Py_ssize_t j = fd >= (double)(c->K - 1) ? c->K - 1 : (Py_ssize_t)fd;
    return c->H + (j + 1) * c->NH + ctx;
}

static double hval(const Ctx *c, int32_t ctx, double pos) { return ctx < 0 ? INFINITY : *h_at(c, ctx, pos); }

/* ---- the merge table: key -> the least cost pushed */
typedef struct {
    Slot *s;
    size_t cap;
    Entry *e;
    size_t n, ecap;
    uint32_t gen;
} Table;

static inline uint64_t mix(uint64_t h, uint64_t v) {
    h ^= v + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    return h;
}

static inline uint64_t dbits(double x) {
    uint64_t u;
    x += 0.0; /* -0.0 -> 0.0: equal floats hash alike */
    memcpy(&u, &x, 8);
    return u;
}

static uint64_t key_hash(const Entry *k, int has_slip) {
    uint64_t h = 1469598103934665603ULL;
    h = mix(h, (uint64_t)(uint32_t)k->state);
    h = mix(h, (uint64_t)(uint32_t)k->token);
    h = mix(h, (uint64_t)k->pos_r);
    for (int i = 0; i < 4; i++) h = mix(h, dbits(k->hold[i]));
    if (has_slip)
        for (int i = 0; i < 8; i++) h = mix(h, (uint64_t)k->slip_r[i]);
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33;
    return h;
}

static int key_eq(const Entry *a, const Entry *b) {
    if (a->state != b->state || a->token != b->token || a->pos_r != b->pos_r) return 0;
    for (int i = 0; i < 4; i++)
        if (a->hold[i] != b->hold[i]) return 0;
    for (int i = 0; i < 8; i++)
        if (a->slip_r[i] != b->slip_r[i]) return 0;
    return 1;
}

/* the slot of key k (hash h): its own, or the empty one where it goes */
static Slot *table_find(const Table *t, const Entry *k, uint64_t h) {
    size_t m = t->cap - 1, i = (size_t)h & m;
    for (;;) {
        Slot *s = &t->s[i];
        if (s->gen != t->gen || (s->hash == h && key_eq(&t->e[s->idx], k))) return s;
        i = (i + 1) & m;
    }
}

static int table_grow(Table *t) {
    size_t old = t->cap, cap = old ? old * 2 : 4096;
    Slot *os = t->s, *ns = (Slot *)calloc(cap, sizeof(Slot));
    if (!ns) return -1;
    for (size_t i = 0; i < old; i++) {
        if (os[i].gen != t->gen) continue;
        size_t j = (size_t)os[i].hash & (cap - 1);
        while (ns[j].gen == t->gen) j = (j + 1) & (cap - 1);
        ns[j] = os[i];
    }
    free(os);
    t->s = ns;
    t->cap = cap;
    return 0;
}

static void make_key(const Ctx *c, const SNode *n, Entry *k) {
    k->state = c->node_state[n->g];
    k->token = c->node_token[n->g];
    k->pos_r = round9(n->pos);
    for (int i = 0; i < 4; i++) {
        k->hold[i] = n->hold[i];
        if (c->has_slip && !isnan(n->slo[i])) {
            k->slip_r[2 * i] = round9(n->slo[i]);
            k->slip_r[2 * i + 1] = round9(n->shi[i]);
        } else {
            k->slip_r[2 * i] = k->slip_r[2 * i + 1] = NO_SLIP;
        }
    }
}

static int reserve(void **buf, size_t *cap, size_t n, size_t item);

/* n's merge key: its entry index, a new entry with best = cost when the key is new (*fresh = 1),
 * or the existing one (*fresh = 0; its best untouched); -1 when out of memory */
static int64_t table_get(const Ctx *c, Table *t, const SNode *n, int *fresh) {
    Entry k;
    make_key(c, n, &k);
    uint64_t h = key_hash(&k, c->has_slip);
    Slot *s = table_find(t, &k, h);
    if (s->gen == t->gen) {
        *fresh = 0;
        return s->idx;
    }
    if (reserve((void **)&t->e, &t->ecap, t->n, sizeof(Entry)) < 0) return -1;
    k.best = n->cost;
    t->e[t->n] = k;
    s->hash = h;
    s->idx = (uint32_t)t->n;
    s->gen = t->gen;
    *fresh = 1;
    int64_t idx = (int64_t)t->n++;
    if (t->n * 2 > t->cap && table_grow(t) < 0) return -1;
    return idx;
}

/* ---- the frontier: a binary heap ordered by (f, -position, counter) */
typedef struct {
    HeapItem *a;
    size_t n, cap;
} Heap;

static inline int item_lt(const HeapItem *x, const HeapItem *y) {
    if (x->f != y->f) return x->f < y->f;
    if (x->negpos != y->negpos) return x->negpos < y->negpos;
    return x->counter < y->counter;
}

/* room for one more item in the growing array *buf of *cap items, n used; -1 when out of memory */
static int reserve(void **buf, size_t *cap, size_t n, size_t item) {
    if (n < *cap) return 0;
    size_t c = *cap ? *cap * 2 : 1024;
    void *b = realloc(*buf, c * item);
    if (!b) return -1;
    *buf = b;
    *cap = c;
    return 0;
}

static int heap_push(Heap *h, HeapItem it) {
    if (reserve((void **)&h->a, &h->cap, h->n, sizeof(HeapItem)) < 0) return -1;
    size_t i = h->n++;
    while (i > 0) {
        size_t p = (i - 1) / 2;
        if (!item_lt(&it, &h->a[p])) break;
        h->a[i] = h->a[p];
        i = p;
    }
    h->a[i] = it;
    return 0;
}

static HeapItem heap_pop(Heap *h) {
    HeapItem top = h->a[0], last = h->a[--h->n];
    size_t i = 0, n = h->n;
    for (;;) {
        size_t l = 2 * i + 1, r = l + 1, m = i;
        const HeapItem *best = &last;
        if (l < n && item_lt(&h->a[l], best)) { m = l; best = &h->a[l]; }
        if (r < n && item_lt(&h->a[r], best)) { m = r; best = &h->a[r]; }
        if (m == i) break;
        h->a[i] = h->a[m];
        i = m;
    }
    if (n) h->a[i] = last;
    return top;
}

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

enum { GOAL = 0, EXHAUSTED = 1, OUT_OF_ITERATIONS = 2, OUT_OF_TIME = 3, OUT_OF_NODES = 4, NO_MEMORY = 5 };

typedef struct {
    SNode *v;
    size_t n, cap;
} Nodes;

static int32_t nodes_add(Nodes *ns, const SNode *x) {
    if (reserve((void **)&ns->v, &ns->cap, ns->n, sizeof(SNode)) < 0) return -1;
    ns->v[ns->n] = *x;
    return (int32_t)ns->n++;
}

typedef struct {
    int status;
    int32_t best;
    Py_ssize_t iterations, expansions, slip_rejected, states_expanded;
} Result;

static void run(const Ctx *c, const SNode *start, Py_ssize_t max_iterations, Py_ssize_t max_nodes, double time_left_s,
                uint8_t *state_seen,
                Nodes *ns, Table *t, Heap *h, Result *res) {
    double t0 = now_s();
    int64_t counter = 0;
    memset(res, 0, sizeof *res);
    res->best = -1;
    int fresh;
    if (t->cap == 0 && table_grow(t) < 0) { res->status = NO_MEMORY; return; }
    SNode st0 = *start;
    int64_t ent0 = table_get(c, t, &st0, &fresh);
    st0.entry = (int32_t)ent0;
    int32_t s0 = ent0 < 0 ? -1 : nodes_add(ns, &st0);
    if (s0 < 0) { res->status = NO_MEMORY; return; }
    HeapItem it0 = {start->cost + hval(c, c->node_ctx[start->g], start->pos), -start->pos, 0, s0};
    if (heap_push(h, it0) < 0) { res->status = NO_MEMORY; return; }
    for (;;) {
        if (h->n == 0) { res->status = EXHAUSTED; return; }
        if (res->iterations >= max_iterations) { res->status = OUT_OF_ITERATIONS; return; }
        if (now_s() - t0 > time_left_s) { res->status = OUT_OF_TIME; return; }
        HeapItem top = heap_pop(h);
        int32_t ni = top.node;
        SNode node = ns->v[ni];
        if (node.cost > t->e[node.entry].best) continue; /* a better path to the same state was expanded */
        res->best = ni;
        res->iterations++;
        int32_t a = c->node_token[node.g];
        if (a == c->end_id && node.pos >= c->D - TOL) { res->status = GOAL; return; }
        int32_t st = c->node_state[node.g];
        if (!state_seen[st]) { state_seen[st] = 1; res->states_expanded++; }
        int64_t e0 = c->node_off[node.g], s_first = c->tok_off[a];
        int64_t deg = c->node_off[node.g + 1] - e0;
        for (int64_t e = 0; e < deg; e++) { /* fetch the bound's cells of every child at once: misses overlap */
            int32_t nx = c->edge_next[e0 + e];
            if (nx >= 0 && c->node_ctx[nx] >= 0)
                __builtin_prefetch(h_at(c, c->node_ctx[nx], node.pos + c->s_t[s_first + e]));
        }
        for (int64_t e = 0; e < deg; e++) {
            double lp = c->edge_lp[e0 + e];
            if (lp == -INFINITY) continue;
            int64_t si = s_first + e;
            SNode ch;
            ch.pos = node.pos + c->s_t[si];
            int allowed = allowed_at(c, ch.pos);
            int mb = c->s_mask[si], keep = c->s_keep[si], begin = c->s_begin[si];
            if (mb & ~allowed) continue; /* constraint 2 */
            int ok = 1;
            for (int i = 0; i < 4; i++)
                if ((keep >> i & 1) && ch.pos - node.hold[i] > c->max_hold[i] + TOL) { ok = 0; break; } /* constraint 3 */
            if (!ok) continue;
            for (int i = 0; i < 4; i++) ch.slo[i] = ch.shi[i] = NAN;
            if (c->has_slip) {
                const double *off = c->contact + 4 * (int64_t)c->node_token[c->edge_next[e0 + e]];
                for (int i = 0; i < 4; i++) {
                    if (!(mb >> i & 1)) continue;
                    double x = ch.pos + off[i];
                    if (isnan(node.slo[i])) { ch.slo[i] = ch.shi[i] = x; continue; }
                    double lo = x < node.slo[i] ? x : node.slo[i], hi = x > node.shi[i] ? x : node.shi[i];
                    if (hi - lo > c->max_slip + TOL) { ok = 0; break; }
                    ch.slo[i] = lo;
                    ch.shi[i] = hi;
                }
                if (!ok) { res->slip_rejected++; continue; }
            }
            for (int i = 0; i < 4; i++)
                ch.hold[i] = (keep >> i & 1) ? node.hold[i] : (begin >> i & 1) ? ch.pos : NO_HOLD;
            ch.pen = c->weight * (double)__builtin_popcount((unsigned)(allowed & ~mb & 15));
            ch.cost = node.cost - lp + ch.pen;
            ch.lp = lp;
            ch.g = c->edge_next[e0 + e];
            ch.parent = ni;
            ch.si = (int32_t)si;
            res->expansions++;
            double hv = hval(c, c->node_ctx[ch.g], ch.pos);
            if (hv == INFINITY) continue;
            int64_t ei = table_get(c, t, &ch, &fresh);
            if (ei < 0) { res->status = NO_MEMORY; return; }
            if (!fresh) {
                if (ch.cost >= t->e[ei].best) continue;
                t->e[ei].best = ch.cost;
            }
            ch.entry = (int32_t)ei;
            if ((Py_ssize_t)ns->n >= max_nodes) { res->status = OUT_OF_NODES; return; }
            int32_t ci = nodes_add(ns, &ch);
            if (ci < 0) { res->status = NO_MEMORY; return; }
            HeapItem item = {ch.cost + hv, -ch.pos, ++counter, ci};
            if (heap_push(h, item) < 0) { res->status = NO_MEMORY; return; }
        }
    }
}

/* ---- argument parsing */
typedef struct {
    Py_buffer b;
    int held;
} Buf;

static int need(Buf *x, Py_ssize_t itemsize, Py_ssize_t n, const char *name) {
    if (x->b.len != itemsize * n) {
        PyErr_Format(PyExc_ValueError, "_csearch.astar: %s has %zd bytes, expected %zd", name, x->b.len, itemsize * n);
        return -1;
    }
    return 0;
}

static PyObject *py_astar(PyObject *self, PyObject *args) {
    (void)self;
    enum { NB = 20 };
    Buf bf[NB];
    memset(bf, 0, sizeof bf);
    int before, end_id, start_g;
    double weight, max_slip, D, cell, start_cost, start_lp, start_pen, time_left_s;
    Py_ssize_t NH, K, max_iterations, max_nodes, n_states;
    /* graph: node_token node_state node_ctx node_off edge_lp edge_next; successors: tok_off s_t
     * s_mask s_keep s_begin contact; constraint 2: bps at between before; max_hold weight
     * max_slip end_id D; bound: H NH K cell; start: g cost lp pen hold slip; budgets; n_states */
    if (!PyArg_ParseTuple(args, "y*y*y*y*y*y*y*y*y*y*y*y*y*y*y*iy*ddidy*nndidddy*y*nndn", &bf[0].b, &bf[1].b, &bf[2].b,
                          &bf[3].b, &bf[4].b, &bf[5].b, &bf[6].b, &bf[7].b, &bf[8].b, &bf[9].b, &bf[10].b, &bf[11].b,
                          &bf[12].b, &bf[13].b, &bf[14].b, &before, &bf[15].b, &weight, &max_slip, &end_id, &D,
                          &bf[16].b, &NH, &K, &cell, &start_g, &start_cost, &start_lp, &start_pen, &bf[17].b,
                          &bf[18].b, &max_iterations, &max_nodes, &time_left_s, &n_states))
        return NULL;
    for (int i = 0; i < 19; i++) bf[i].held = 1;
    PyObject *out = NULL;
    /* the search's workspace, kept between calls (fresh pages cost more than the search) */
    static Nodes ns;
    static Table t;
    static Heap h;
    ns.n = h.n = t.n = 0;
    if (++t.gen == 0) { /* wrapped: clear every stamp */
        if (t.s) memset(t.s, 0, t.cap * sizeof(Slot));
        t.gen = 1;
    }
    uint8_t *seen = NULL;
    Py_ssize_t N = bf[0].b.len / 4, E = bf[4].b.len / 8, S = bf[7].b.len / 8, nb = bf[12].b.len / 8;
    if (need(&bf[1], 4, N, "node_state") || need(&bf[2], 4, N, "node_ctx") || need(&bf[3], 8, N + 1, "node_off") ||
        need(&bf[5], 4, E, "edge_next") || need(&bf[8], 4, S, "s_mask") || need(&bf[9], 4, S, "s_keep") ||
        need(&bf[10], 4, S, "s_begin") || need(&bf[13], 4, nb, "at") || need(&bf[14], 4, nb, "between") ||
        need(&bf[15], 8, 4, "max_hold") || need(&bf[16], 8, (K + 1) * NH, "H") || need(&bf[17], 8, 4, "start_hold") ||
        need(&bf[18], 8, 8, "start_slip"))
        goto done;
    if (nb < 1 || K < 1 || start_g < 0 || start_g >= N || n_states < 1) {
        PyErr_SetString(PyExc_ValueError, "_csearch.astar: empty breakpoints, bound or graph");
        goto done;
    }
    { /* every index in range: the loop reads without bounds checks */
        const int32_t *tok = bf[0].b.buf, *st = bf[1].b.buf, *cx = bf[2].b.buf, *nx = bf[5].b.buf;
        const int64_t *off = bf[3].b.buf, *toff = bf[6].b.buf;
        Py_ssize_t V = bf[6].b.len / 8 - 1, ncontact = bf[11].b.len / 32;
        int bad = off[0] != 0 || off[N] != E || V < 1 || toff[0] != 0 || toff[V] != S;
        for (Py_ssize_t n = 0; n < N && !bad; n++) {
            bad = tok[n] < 0 || tok[n] >= V || st[n] < 0 || st[n] >= n_states || cx[n] < -1 || cx[n] >= NH ||
                  off[n + 1] - off[n] != toff[tok[n] + 1] - toff[tok[n]] || (max_slip >= 0 && tok[n] >= ncontact);
        }
        for (Py_ssize_t e = 0; e < E && !bad; e++) bad = nx[e] < -1 || nx[e] >= N;
        if (bad) {
            PyErr_SetString(PyExc_ValueError, "_csearch.astar: an index of the graph or the successor tables is out of range");
            goto done;
        }
    }
    Ctx c;
    c.node_token = bf[0].b.buf;
    c.node_state = bf[1].b.buf;
    c.node_ctx = bf[2].b.buf;
    c.node_off = bf[3].b.buf;
    c.edge_lp = bf[4].b.buf;
    c.edge_next = bf[5].b.buf;
    c.tok_off = bf[6].b.buf;
    c.s_t = bf[7].b.buf;
    c.s_mask = bf[8].b.buf;
    c.s_keep = bf[9].b.buf;
    c.s_begin = bf[10].b.buf;
    c.contact = bf[11].b.buf;
    c.bps = bf[12].b.buf;
    c.at = bf[13].b.buf;
    c.between = bf[14].b.buf;
    c.n_bps = nb;
    c.before = before;
    memcpy(c.max_hold, bf[15].b.buf, sizeof c.max_hold);
    c.weight = weight;
    c.has_slip = max_slip >= 0;
    c.max_slip = max_slip;
    if (c.has_slip && bf[11].b.len < 4 * 8) {
        PyErr_SetString(PyExc_ValueError, "_csearch.astar: a slip limit needs the contact offsets");
        goto done;
    }
    c.end_id = end_id;
    c.D = D;
    c.H = bf[16].b.buf;
    c.NH = NH;
    c.K = K;
    c.cell = cell;
    SNode start;
    start.g = start_g;
    start.parent = start.si = -1;
    start.cost = start_cost;
    start.pos = 0.0;
    start.lp = start_lp;
    start.pen = start_pen;
    memcpy(start.hold, bf[17].b.buf, sizeof start.hold);
    const double *sl = bf[18].b.buf;
    for (int i = 0; i < 4; i++) {
        start.slo[i] = sl[2 * i];
        start.shi[i] = sl[2 * i + 1];
    }
    seen = (uint8_t *)calloc((size_t)n_states, 1);
    if (!seen) { PyErr_NoMemory(); goto done; }
    Result res;
    run(&c, &start, max_iterations, max_nodes, time_left_s, seen, &ns, &t, &h, &res); /* the GIL held: one workspace */
    if (res.status == NO_MEMORY) { PyErr_NoMemory(); goto done; }
    PyObject *path = Py_None;
    Py_INCREF(path);
    if (res.best >= 0) {
        Py_ssize_t len = 0;
        for (int32_t i = res.best; i >= 0; i = ns.v[i].parent) len++;
        Py_DECREF(path);
        path = PyList_New(len);
        if (!path) goto done;
        Py_ssize_t j = len;
        for (int32_t i = res.best; i >= 0; i = ns.v[i].parent) {
            const SNode *n = &ns.v[i];
            PyObject *row = Py_BuildValue("(iidddd)", n->g, n->si, n->cost, n->pos, n->lp, n->pen);
            if (!row) { Py_DECREF(path); goto done; }
            PyList_SET_ITEM(path, --j, row);
        }
    }
    out = Py_BuildValue("(innnnN)", res.status, res.iterations, res.expansions, res.slip_rejected,
                        res.states_expanded, path);
done:
    for (int i = 0; i < NB; i++)
        if (bf[i].held) PyBuffer_Release(&bf[i].b);
    if (ns.cap > KEEP_ITEMS) { free(ns.v); ns.v = NULL; ns.cap = 0; } /* a big search's memory goes back */
    if (h.cap > KEEP_ITEMS) { free(h.a); h.a = NULL; h.cap = 0; }
    if (t.cap > 4 * KEEP_ITEMS) { free(t.s); t.s = NULL; t.cap = 0; }
    if (t.ecap > KEEP_ITEMS) { free(t.e); t.e = NULL; t.ecap = 0; }
    free(seen);
    return out;
}

static PyMethodDef methods[] = {
    {"astar", py_astar, METH_VARARGS,
     "astar(graph, successors, constraints, bound, start, budgets) -> (status, iterations, expansions, "
     "slip_rejected, states_expanded, path); status 0 goal, 1 exhausted, 2 iteration budget, 3 time budget, "
     "4 node budget; "
     "path: [(graph node, successor entry, cost, position_m, log10_prob, penalty)] from the start to the "
     "goal (or the last path expanded), None when none was. See motionlm/planning/csearch.py."},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {PyModuleDef_HEAD_INIT, "_csearch",
                                    "The planner's A* loop in C (motionlm/planning/csearch.py).", -1, methods};

PyMODINIT_FUNC PyInit__csearch(void) { return PyModule_Create(&module); }
