/* The planner's admissible bound, compiled: the dynamic programme of search.Heuristic over
 * (context, cell of remaining distance) rows (search.py, _dp_rows, Heuristic).
 *
 * A small CPython extension (no numpy C API: arrays come in through the buffer protocol), built by
 * pip with the package (pyproject.toml, [tool.setuptools] ext-modules). It computes what the numpy
 * DP it replaced computed, bit for bit: every value is c + min(G[cells, b]) and G = MP + H in
 * float64, the same additions on the same operands; only the order of the (exact) minima differs.
 * Rows where an edge lands in its own row are iterated to their fixed point in place
 * (Gauss-Seidel) rather than pass by pass (Jacobi): both reach the greatest fixed point below the
 * first pass, because every update is monotone (a float addition of a non-negative cost), so the
 * values are the same. Compile without -ffast-math.
 *
 * Why C: a row is a few thousand gathers and a scattered minimum per edge, ~800 rows per task;
 * numpy pays its per-call overhead several times per row and cannot keep the fixed-point rows'
 * in-place updates (docs/planning.md, "The bound in C").
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    Py_buffer v;
    int held;
} View;

static int get_view(PyObject *obj, View *out, char kind, int writable, Py_ssize_t n, const char *what) {
    /* a C-contiguous float64 ('f') or int64 ('i') buffer of n items (n < 0: any length) */
    int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
    if (PyObject_GetBuffer(obj, &out->v, flags) < 0) return -1;
    out->held = 1;
    const char *f = out->v.format ? out->v.format : "B";
    if (*f == '<' || *f == '=' || *f == '@') f++;
    int ok = out->v.itemsize == 8 && (kind == 'f' ? *f == 'd' : strchr("qln", *f) != NULL);
    if (ok && n >= 0) ok = out->v.len / 8 == n;
    if (!ok) {
        PyErr_Format(PyExc_TypeError, "_cbound.dp_rows: %s must be a contiguous %s array%s", what,
                     kind == 'f' ? "float64" : "int64", n >= 0 ? " of the expected size" : "");
        return -1;
    }
    return 0;
}

/* the landing cells of a step of translation t from remaining-distance cell k, as the numpy DP
 * computed them: [k cell_m - t, (k + 1) cell_m - t] -> cells jlo..jhi (-1: the done row), and
 * jmid = min(jlo + 1, jhi); returned as G rows (j + 1) */
static inline __attribute__((always_inline)) void landing(int64_t k, double t, double cell_m, double tol, int64_t *r0, int64_t *r1, int64_t *r2) {
    double r_lo = (double)k * cell_m - t, r_hi = (double)(k + 1) * cell_m - t;
    int64_t jlo = r_lo <= tol ? -1 : (int64_t)floor(r_lo / cell_m);
    int64_t jhi = r_hi <= tol ? -1 : (int64_t)(ceil(r_hi / cell_m) - 1.0);
    if (jhi < jlo) jhi = jlo;
    int64_t jmid = jlo + 1 < jhi ? jlo + 1 : jhi;
    *r0 = jlo + 1; *r1 = jmid + 1; *r2 = jhi + 1;
}

static inline __attribute__((always_inline)) double min3(const double *g, const int64_t *s) {
    double x = g[s[1]] < g[s[0]] ? g[s[1]] : g[s[0]];
    return g[s[2]] < x ? g[s[2]] : x;
}

/* dp_rows(H, MPt, last, t_u, tgt_dst, tgt_tu, e_start, e_tgt, e_c, cell_m, tol, first, last_row)
 *   H: (K + 1, N) float64, rows below ``first`` final, rows first..last_row at their initial value
 *   (written in place); MPt: (K + 1, V) the smallest penalty of each pose per row; last: (N,) the
 *   pose each context ends in (the penalty of context i in row r is MPt[r, last[i]]); t_u: the
 *   distinct translations; a target is a (destination context, translation) pair: tgt_dst,
 *   tgt_tu (index into t_u); the edges, grouped by source context (those of context i are
 *   e_start[i]..e_start[i + 1] - 1): target e_tgt, cost e_c. Fills row 0
 *   (when first == 0) and rows max(first, 1)..last_row. G = MP + H is kept for the rows an edge
 *   can land in only: a ring of the W rows below the current one, row 0 and an inf slot, stored
 *   per context (S = W + 2 slots each), so a target's landing cells, adjacent rows, share a cache
 *   line and the targets, in context order, walk the ring in one direction. */
static PyObject *dp_rows(PyObject *self, PyObject *args) {
    PyObject *oH, *oMP, *olast, *otu, *otd, *ott, *oes, *oet, *oec;  /* oes: e_start */
    double cell_m, tol;
    long long first, last;
    if (!PyArg_ParseTuple(args, "OOOOOOOOOddLL", &oH, &oMP, &olast, &otu, &otd, &ott, &oes, &oet, &oec, &cell_m, &tol,
                          &first, &last))
        return NULL;
    View vH = {0}, vMP = {0}, vl = {0}, vtu = {0}, vtd = {0}, vtt = {0}, ves = {0}, vet = {0}, vec = {0};
    View *all[] = {&vH, &vMP, &vl, &vtu, &vtd, &vtt, &ves, &vet, &vec};
    PyObject *ret = NULL;
    double *L = NULL, *ring = NULL, *mp = NULL;
    int64_t *rows = NULL, *intra = NULL, *slot = NULL;
    unsigned char *tin = NULL;
    if (get_view(oH, &vH, 'f', 1, -1, "H") < 0 || get_view(oMP, &vMP, 'f', 0, -1, "MPt") < 0
        || get_view(olast, &vl, 'i', 0, -1, "last") < 0 || get_view(otu, &vtu, 'f', 0, -1, "t_u") < 0
        || get_view(otd, &vtd, 'i', 0, -1, "tgt_dst") < 0 || get_view(ott, &vtt, 'i', 0, vtd.v.len / 8, "tgt_tu") < 0
        || get_view(oes, &ves, 'i', 0, -1, "e_start") < 0 || get_view(oet, &vet, 'i', 0, -1, "e_tgt") < 0
        || get_view(oec, &vec, 'f', 0, vet.v.len / 8, "e_c") < 0)
        goto done;
    if (vH.v.ndim != 2 || vMP.v.ndim != 2 || vMP.v.shape[0] != vH.v.shape[0] || vl.v.len / 8 != vH.v.shape[1]) {
        PyErr_SetString(PyExc_TypeError, "_cbound.dp_rows: H (K + 1, N), MPt (K + 1, V) and last (N,) expected");
        goto done;
    }
    {
        double *H = vH.v.buf;
        const double *MPt = vMP.v.buf, *t_u = vtu.v.buf, *e_c = vec.v.buf;
        const int64_t *lastp = vl.v.buf, *tgt_dst = vtd.v.buf, *tgt_tu = vtt.v.buf, *e_start = ves.v.buf,
                      *e_tgt = vet.v.buf;
        int64_t R = vH.v.shape[0], N = vH.v.shape[1], V = vMP.v.shape[1];
        int64_t U = vtu.v.len / 8, T = vtd.v.len / 8, E = vet.v.len / 8;
        if (last >= R || first < 0 || first > last + 1 || U == 0) {
            PyErr_SetString(PyExc_ValueError, "_cbound.dp_rows: rows out of range (or no translation)");
            goto done;
        }
        for (int64_t i = 0; i < N; i++)
            if (lastp[i] < 0 || lastp[i] >= V) {
                PyErr_SetString(PyExc_ValueError, "_cbound.dp_rows: a context's pose is out of range");
                goto done;
            }
        int ok = ves.v.len / 8 == N + 1 && e_start[0] == 0 && e_start[N] == E;
        for (int64_t i = 0; ok && i < N; i++) ok = e_start[i] <= e_start[i + 1];
        for (int64_t e = 0; ok && e < E; e++) ok = e_tgt[e] >= 0 && e_tgt[e] < T;
        if (!ok) {
            PyErr_SetString(PyExc_ValueError, "_cbound.dp_rows: e_start must be the N + 1 offsets of the edges by "
                                              "source, and every target in range");
            goto done;
        }
        for (int64_t d = 0; d < T; d++)
            if (tgt_dst[d] < 0 || tgt_dst[d] >= N || tgt_tu[d] < 0 || tgt_tu[d] >= U) {
                PyErr_SetString(PyExc_ValueError, "_cbound.dp_rows: a target is out of range");
                goto done;
            }
        /* W: the deepest row below the current one a step can land in is that of the longest
           translation (the landing cells fall as t grows), over every row */
        double t_max = t_u[0];
        for (int64_t u = 1; u < U; u++) if (t_u[u] > t_max) t_max = t_u[u];
        int64_t W = 2;
        for (int64_t row = 1; row <= last; row++) {
            int64_t r0, r1, r2;
            landing(row - 1, t_max, cell_m, tol, &r0, &r1, &r2);
            if (r0 > 0 && row - r0 + 2 > W) W = row - r0 + 2;
        }
        if (W > R) W = R;
        L = malloc(sizeof(double) * (T ? T : 1));
        rows = malloc(sizeof(int64_t) * 3 * U);
        slot = malloc(sizeof(int64_t) * 3 * U);
        intra = malloc(sizeof(int64_t) * 2 * (E ? E : 1));
        tin = malloc(T ? T : 1);
        int64_t S = W + 2;  /* per context: W ring rows, row 0, inf */
        ring = malloc(sizeof(double) * S * N);
        mp = malloc(sizeof(double) * N);
        if (!L || !rows || !slot || !intra || !tin || !ring || !mp) {
            PyErr_NoMemory();
            goto done;
        }
        int failed = 0;
        Py_BEGIN_ALLOW_THREADS
        for (int64_t i = 0; i < N; i++) {
            ring[i * S + W + 1] = INFINITY;
            ring[i * S + W] = MPt[lastp[i]] + H[i];
        }
        for (int64_t r = first - W > 1 ? first - W : 1; r < first && r < R; r++)  /* final rows below first */
            for (int64_t i = 0; i < N; i++) ring[i * S + r % W] = MPt[r * V + lastp[i]] + H[r * N + i];
        int64_t start = first > 1 ? first : 1;
        for (int64_t row = first == 0 ? 0 : start; row <= last; row = row == 0 ? start : row + 1) {
            int own = 0;
            double *Hr = H + row * N;
            int64_t me = row == 0 ? W : row % W;  /* this row's slot */
            for (int64_t i = 0; i < N; i++) mp[i] = MPt[row * V + lastp[i]];
            if (row == 0) {
                for (int64_t u = 0; u < 3 * U; u++) rows[u] = 0;
                own = 1;
            } else {
                for (int64_t u = 0; u < U; u++) {
                    int64_t *r = rows + 3 * u;
                    landing(row - 1, t_u[u], cell_m, tol, r, r + 1, r + 2);
                    if (r[2] >= row) own = 1;
                }
            }
            if (own) for (int64_t i = 0; i < N; i++) ring[i * S + me] = mp[i] + Hr[i];
            for (int64_t u = 0; u < 3 * U; u++) {
                int64_t r = rows[u];
                /* a row above this one is not known yet (a negative translation, or rounding past
                   the top row): it adds nothing to the minimum */
                int64_t x = me - (row - r);  /* r's ring slot, (r mod W), from this row's */
                slot[u] = r > row ? W + 1 : r == 0 ? W : x < 0 ? x + W : x;
                if (r > 0 && r <= row && row - r >= W) failed = 2;  /* cannot happen: W covers t_max */
            }
            if (failed) break;
            for (int64_t d = 0; d < T; d++) L[d] = min3(ring + tgt_dst[d] * S, slot + 3 * tgt_tu[d]);
            for (int64_t a = 0; a < N; a++) {
                double m = Hr[a];
                for (int64_t e = e_start[a]; e < e_start[a + 1]; e++) {
                    double v = e_c[e] + L[e_tgt[e]];
                    m = v < m ? v : m;
                }
                Hr[a] = m;
            }
            for (int64_t i = 0; i < N; i++) ring[i * S + me] = mp[i] + Hr[i];
            if (!own) continue;
            /* the edges landing in this row, to their fixed point */
            for (int64_t d = 0; d < T; d++) {
                const int64_t *r = rows + 3 * tgt_tu[d];
                tin[d] = r[0] == row || r[1] == row || r[2] == row;
            }
            int64_t n_in = 0;
            for (int64_t a = 0; a < N; a++)
                for (int64_t e = e_start[a]; e < e_start[a + 1]; e++)
                    if (tin[e_tgt[e]]) {
                        intra[2 * n_in] = e;
                        intra[2 * n_in++ + 1] = a;
                    }
            int64_t pass = 0, changed = 1;
            for (; changed && pass <= N + 1; pass++) {
                changed = 0;
                for (int64_t i = 0; i < n_in; i++) {
                    int64_t e = intra[2 * i], d = e_tgt[e], a = intra[2 * i + 1];
                    double v = e_c[e] + min3(ring + tgt_dst[d] * S, slot + 3 * tgt_tu[d]);
                    if (v < Hr[a]) {
                        Hr[a] = v;
                        ring[a * S + me] = mp[a] + v;
                        changed = 1;
                    }
                }
            }
            if (changed) {
                failed = 1;  /* did not converge: reported below */
                break;
            }
        }
        Py_END_ALLOW_THREADS
        if (failed) {
            PyErr_SetString(PyExc_RuntimeError, failed == 1 ? "Heuristic: value iteration did not converge (a negative cost?)"
                                                            : "_cbound.dp_rows: a landing row outside the kept rows");
            goto done;
        }
    }
    Py_INCREF(Py_None);
    ret = Py_None;
done:
    for (size_t i = 0; i < sizeof(all) / sizeof(all[0]); i++)
        if (all[i]->held) PyBuffer_Release(&all[i]->v);
    free(L);
    free(rows);
    free(slot);
    free(intra);
    free(tin);
    free(ring);
    free(mp);
    return ret;
}

static PyMethodDef module_methods[] = {
    {"dp_rows", dp_rows, METH_VARARGS,
     "dp_rows(H, MPt, last, t_u, tgt_dst, tgt_tu, e_start, e_tgt, e_c, cell_m, tol, first, last_row): the "
     "bound's DP rows, in place (search._dp_rows)"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef cbound_module = {
    PyModuleDef_HEAD_INIT, "_cbound", "The planner's admissible bound, compiled (C; see _cbound.c and search.py)", -1,
    module_methods,
};

PyMODINIT_FUNC PyInit__cbound(void) { return PyModule_Create(&cbound_module); }
