/* The language models' compiled kernels: token strings to ids (scoring.py), and the n-gram
 * model's queries: scoring a whole text, one word given a state, candidate sets (ngram/model.py).
 *
 * A small CPython extension (no numpy C API: arrays come in through the buffer protocol), built by
 * pip with the package (pyproject.toml, [tool.setuptools] ext-modules). It reads the tables that
 * model.py builds and keeps -- the hash index of every order's keys (index.py), the log10
 * probabilities with NaN where an n-gram has none, the back-off weights -- and
 * does in one C loop what model.py did level by level in numpy, with the same float32 arithmetic
 * in the same order (SRILM's wordProbBO), so every value is bit for bit the numpy one. The
 * semantics are documented on the Python side (NgramLM.flat_log10_probs, logprob, logprobs);
 * compile without -ffast-math (float additions must stay float32 and in order).
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <string.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#define MAX_ORDER 16
#define HASH_MULT 0x9E3779B97F4A7C15ULL

typedef struct {
    const int64_t *keys;   /* sorted keys parent_row * B + word */
    const void *slots;     /* open-addressing table of rows, -1 empty (int32 or int64) */
    Py_ssize_t n_slots;
    int slot64;            /* slots are int64 */
    unsigned shift;        /* home slot = (key * HASH_MULT) >> shift */
    const float *lp;       /* log10 p, NaN where the n-gram has none (one entry per row) */
} Order;

typedef struct {
    PyObject_HEAD
    int64_t base;          /* vocabulary size B */
    int order;             /* N */
    int64_t bos, unk;
    int closed;            /* closed vocabulary: <unk> is a non-event and cuts the history */
    const float *uni;      /* (B,) unigram log10 p, -inf where none */
    const float *bow[MAX_ORDER];  /* bow[k]: order k's back-off weights, k = 1..N-1 */
    Py_ssize_t n_rows[MAX_ORDER + 1];
    Order ord[MAX_ORDER + 1];     /* ord[k], k = 2..N */
    Py_buffer views[4 * MAX_ORDER + 4];
    int n_views;
} Model;

static inline int64_t probe(const Order *o, int64_t key) {
    /* the row of key in o, -1 where absent; linear probing up to an empty slot (the table always
       ends in one) */
    if (key < 0 || o->n_slots == 0) return -1;
    Py_ssize_t s = (Py_ssize_t)(((uint64_t)key * HASH_MULT) >> o->shift);
    for (;;) {
        int64_t r = o->slot64 ? ((const int64_t *)o->slots)[s] : ((const int32_t *)o->slots)[s];
        if (r < 0) return -1;
        if (o->keys[r] == key) return r;
        if (++s >= o->n_slots) return -1;
    }
}

static int take_view(Model *m, PyObject *obj, char kind, Py_ssize_t itemsize, Py_buffer **out, const char *what) {
    Py_buffer *v = &m->views[m->n_views];
    if (PyObject_GetBuffer(obj, v, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return -1;
    m->n_views++;
    const char *f = v->format ? v->format : "B";
    if (*f == '<' || *f == '=' || *f == '@') f++;
    int ok = v->itemsize == itemsize && v->ndim <= 1;
    if (kind == 'i') ok = ok && strchr("qlni", *f) != NULL && (*f != 'i' || itemsize == 4) && (*f == 'i' || itemsize == 8);
    if (kind == 'f') ok = ok && *f == 'f';
    if (!ok) {
        PyErr_Format(PyExc_TypeError, "_kernels.Model: %s must be a contiguous %s array", what,
                     kind == 'f' ? "float32" : (itemsize == 8 ? "int64" : "int32"));
        return -1;
    }
    *out = v;
    return 0;
}

static void Model_dealloc(Model *m) {
    for (int i = 0; i < m->n_views; i++) PyBuffer_Release(&m->views[i]);
    Py_TYPE(m)->tp_free((PyObject *)m);
}

/* Model(base, order, bos, unk, closed, uni, bows, orders):
 *   bows: [bow of order 1, ..., order N-1] float32;
 *   orders: [(keys int64, slots int32|int64, shift, lp float32) for k = 2..N] */
static int Model_init(Model *m, PyObject *args, PyObject *kw) {
    long long base, bos, unk;
    int order, closed;
    PyObject *uni, *bows, *orders;
    if (!PyArg_ParseTuple(args, "LiLLpOOO", &base, &order, &bos, &unk, &closed, &uni, &bows, &orders)) return -1;
    if (m->n_views) return PyErr_Format(PyExc_RuntimeError, "_kernels.Model: initialised twice"), -1;
    if (order < 1 || order > MAX_ORDER || !PyList_Check(bows) || !PyList_Check(orders)
        || PyList_GET_SIZE(bows) != order - 1 || PyList_GET_SIZE(orders) != order - 1) {
        PyErr_SetString(PyExc_ValueError, "_kernels.Model: expected order - 1 bow arrays and order - 1 order tuples");
        return -1;
    }
    m->base = base; m->order = order; m->bos = bos; m->unk = unk; m->closed = closed;
    Py_buffer *v;
    if (take_view(m, uni, 'f', 4, &v, "uni") < 0) return -1;
    if (v->len / 4 != base) return PyErr_Format(PyExc_ValueError, "_kernels.Model: uni must have %lld entries", base), -1;
    m->uni = v->buf;
    m->n_rows[1] = base;
    for (int k = 1; k < order; k++) {
        if (take_view(m, PyList_GET_ITEM(bows, k - 1), 'f', 4, &v, "bow") < 0) return -1;
        m->bow[k] = v->buf;
        if (k == 1 && v->len / 4 < base) return PyErr_Format(PyExc_ValueError, "_kernels.Model: short bow"), -1;
    }
    for (int k = 2; k <= order; k++) {
        PyObject *t = PyList_GET_ITEM(orders, k - 2);
        PyObject *keys, *slots, *lp;
        unsigned shift;
        if (!PyArg_ParseTuple(t, "OOIO", &keys, &slots, &shift, &lp)) return -1;
        Order *o = &m->ord[k];
        if (take_view(m, keys, 'i', 8, &v, "keys") < 0) return -1;
        o->keys = v->buf;
        m->n_rows[k] = v->len / 8;
        Py_buffer probe_view;
        if (PyObject_GetBuffer(slots, &probe_view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) < 0) return -1;
        Py_ssize_t isz = probe_view.itemsize;
        PyBuffer_Release(&probe_view);
        if (take_view(m, slots, 'i', isz == 8 ? 8 : 4, &v, "slots") < 0) return -1;
        o->slots = v->buf; o->slot64 = isz == 8; o->n_slots = v->len / isz; o->shift = shift;
        if (take_view(m, lp, 'f', 4, &v, "lp") < 0) return -1;
        o->lp = v->buf;
        if (v->len / 4 < m->n_rows[k]) return PyErr_Format(PyExc_ValueError, "_kernels.Model: short lp"), -1;
        if (shift < 1 || shift > 63) return PyErr_Format(PyExc_ValueError, "_kernels.Model: bad hash shift"), -1;
    }
    return 0;
}

/* ------------------------------------------------------------------ whole texts */
/* score(seq, is_tgt, out): seq int64 (n,) = <s> w1 .. </s> <s> ..., is_tgt bool (n,), out float64
 * (n - 1,) receives log10 p of seq[1:] as flat_log10_probs computes it before its masks. */
static PyObject *Model_score(Model *m, PyObject *args) {
    Py_buffer s, t, o;
    if (!PyArg_ParseTuple(args, "y*y*w*", &s, &t, &o)) return NULL;
    PyObject *res = NULL;
    Py_ssize_t n = s.len / 8;
    if (s.len % 8 || t.len != n || o.len != (n > 0 ? n - 1 : 0) * 8) {
        PyErr_SetString(PyExc_ValueError, "_kernels.Model.score: seq (n,) int64, is_tgt (n,) bool, out (n-1,) float64");
        goto done;
    }
    const int64_t *seq = s.buf;
    const char *is_tgt = t.buf;
    double *out = o.buf;
    const int N = m->order;
    const int64_t B = m->base;
    for (Py_ssize_t p = 0; p < n; p++)
        if (seq[p] < 0 || seq[p] >= B) {
            PyErr_Format(PyExc_IndexError, "token id %lld is outside the vocabulary (0..%lld)", (long long)seq[p],
                         (long long)B - 1);
            goto done;
        }
    const Py_ssize_t T = n > 0 ? n - 1 : 0;  /* targets: position i + 1 for i = 0..T-1 */
    /* level by level over the whole text (as the numpy code did), so that the hash probes of
       neighbouring positions overlap their cache misses; slots, then keys and values, are
       prefetched a few positions ahead. ctx[i]: the row of the j-gram ending at position i (the
       context of target i), -1 where none is usable; dead[i]: target i is a cut (a sentence start or a
       closed-vocabulary OOV), where no n-gram ends. Every level is probed: estimation's compacted
       tables need not be closed under suffixes, so a missing k-gram does not rule out a (k+1)-gram. */
    int64_t *ctx = PyMem_Malloc(sizeof(int64_t) * (T + 1)), *nxt = PyMem_Malloc(sizeof(int64_t) * (T + 1));
    float *lp = PyMem_Malloc(sizeof(float) * (T + 1)), *acc = PyMem_Malloc(sizeof(float) * (T + 1));
    char *dead = PyMem_Malloc(T + 1);
    if (!ctx || !nxt || !lp || !acc || !dead) {
        PyMem_Free(ctx); PyMem_Free(nxt); PyMem_Free(lp); PyMem_Free(acc); PyMem_Free(dead);
        PyErr_NoMemory();
        goto done;
    }
    Py_BEGIN_ALLOW_THREADS
    for (Py_ssize_t i = 0; i < T; i++) {
        const int64_t w = seq[i + 1], c = seq[i];
        lp[i] = m->uni[w];
        acc[i] = 0.0f;
        dead[i] = !is_tgt[i + 1] || (m->closed && w == m->unk);  /* a cut: no n-gram ends here */
        ctx[i] = (i > 0 && m->closed && c == m->unk) ? -1 : c;  /* closed OOVs cut the history */
    }
    enum { AHEAD = 16 };
    for (int j = 1; j < N; j++) {
        const Order *o = &m->ord[j + 1];
        const float *bow = m->bow[j];
        for (Py_ssize_t i = 0; i < T; i++) {
            if (i + AHEAD < T) {  /* stage 1: the home slot of target i + AHEAD */
                const int64_t c2 = ctx[i + AHEAD];
                if (c2 >= 0) {
                    __builtin_prefetch(&bow[c2]);
                    if (!dead[i + AHEAD]) {
                        const uint64_t h = ((uint64_t)(c2 * B + seq[i + AHEAD + 1]) * HASH_MULT) >> o->shift;
                        __builtin_prefetch(o->slot64 ? (const void *)((const int64_t *)o->slots + h)
                                                     : (const void *)((const int32_t *)o->slots + h));
                    }
                }
            }
            if (i + AHEAD / 2 < T) {  /* stage 2: the key and value that slot points to */
                const int64_t c3 = ctx[i + AHEAD / 2];
                if (c3 >= 0 && !dead[i + AHEAD / 2]) {
                    const uint64_t h = ((uint64_t)(c3 * B + seq[i + AHEAD / 2 + 1]) * HASH_MULT) >> o->shift;
                    const int64_t r = o->slot64 ? ((const int64_t *)o->slots)[h] : ((const int32_t *)o->slots)[h];
                    if (r >= 0) {
                        __builtin_prefetch(&o->keys[r]);
                        __builtin_prefetch(&o->lp[r]);
                    }
                }
            }
            const int64_t c = ctx[i];
            int64_t g = -1;
            if (c >= 0) {
                acc[i] = acc[i] + bow[c];
                if (!dead[i]) {
                    g = probe(o, c * B + seq[i + 1]);
                    if (g >= 0) {
                        const float v = o->lp[g];
                        if (v == v) { lp[i] = v; acc[i] = 0.0f; }  /* NaN: a row without a probability */
                    }
                }
            }
            nxt[i + 1] = g;  /* the (j+1)-gram ending at target i is the context of target i + 1 */
        }
        nxt[0] = -1;
        int64_t *tmp = ctx; ctx = nxt; nxt = tmp;
    }
    for (Py_ssize_t i = 0; i < T; i++) out[i] = (double)(float)(lp[i] + acc[i]);
    Py_END_ALLOW_THREADS
    PyMem_Free(ctx); PyMem_Free(nxt); PyMem_Free(lp); PyMem_Free(acc); PyMem_Free(dead);
    res = Py_None; Py_INCREF(res);
done:
    PyBuffer_Release(&s); PyBuffer_Release(&t); PyBuffer_Release(&o);
    return res;
}

/* ------------------------------------------------------------------ one state */
typedef struct {
    int cnt;                     /* m: the state's last order-1 ids */
    int64_t rows[MAX_ORDER];     /* rows[j]: the row of the state's last j ids, -1 where absent, j = 1..m */
    float tails[MAX_ORDER];      /* tails[k]: float32 sum of the bows of levels k+1..m, left to right */
} Levels;

static int64_t row_of(const Model *m, const int64_t *ids, int k) {
    /* row of the k-gram ids[0..k-1] (oldest first), -1 where absent */
    int64_t r = ids[0];
    for (int i = 1; i < k && r >= 0; i++) r = probe(&m->ord[i + 1], r * m->base + ids[i]);
    return r;
}

/* the levels of a state: ids (its last order-1 token ids, oldest first), cnt of them (each suffix
   looked up on its own: the tables need not be closed under suffixes) */
static void levels_of(const Model *m, const int64_t *ids, int cnt, Levels *lv) {
    lv->cnt = cnt;
    float bows[MAX_ORDER];
    for (int j = 1; j <= cnt; j++) {
        lv->rows[j] = row_of(m, ids + cnt - j, j);
        bows[j] = lv->rows[j] >= 0 ? m->bow[j][lv->rows[j]] : 0.0f;
    }
    for (int k = 0; k <= cnt; k++) {
        float acc = 0.0f;
        for (int j = k + 1; j <= cnt; j++) acc = acc + bows[j];
        lv->tails[k] = acc;
    }
}

static inline float word_lp(const Model *m, const Levels *lv, int64_t w) {
    for (int j = lv->cnt; j >= 1; j--) {
        if (lv->rows[j] < 0) continue;
        const int64_t g = probe(&m->ord[j + 1], lv->rows[j] * m->base + w);
        if (g >= 0) {
            const float v = m->ord[j + 1].lp[g];
            if (v == v) return v + lv->tails[j];
        }
    }
    return m->uni[w] + lv->tails[0];
}

static int state_ids(const Model *m, PyObject *state, int64_t *ids, int *cnt) {
    /* the last order-1 ids of the tuple (or sequence) state, checked to be vocabulary ids */
    PyObject *seq = PySequence_Fast(state, "a state is a tuple of token ids");
    if (!seq) return -1;
    Py_ssize_t n = PySequence_Fast_GET_SIZE(seq), keep = m->order - 1;
    Py_ssize_t from = n > keep ? n - keep : 0;
    PyObject **items = PySequence_Fast_ITEMS(seq);
    *cnt = (int)(n - from);
    for (Py_ssize_t i = from; i < n; i++) {
        long long v = PyLong_AsLongLong(items[i]);
        if (v == -1 && PyErr_Occurred()) { Py_DECREF(seq); return -1; }
        if (v < 0 || v >= m->base) {
            Py_DECREF(seq);
            PyErr_Format(PyExc_IndexError, "state token id %lld is outside the vocabulary (0..%lld)", v, (long long)m->base - 1);
            return -1;
        }
        ids[i - from] = v;
    }
    Py_DECREF(seq);
    return 0;
}

/* logprob(state, token) -> float: the float32 value of logprobs([state])[0, token] */
static PyObject *Model_logprob(Model *m, PyObject *const *args, Py_ssize_t nargs) {
    if (nargs != 2) return PyErr_Format(PyExc_TypeError, "logprob(state, token)"), NULL;
    long long w = PyLong_AsLongLong(args[1]);
    if (w == -1 && PyErr_Occurred()) return NULL;
    if (w < 0 || w >= m->base)
        return PyErr_Format(PyExc_IndexError, "token id %lld is outside the vocabulary (0..%lld)", w, (long long)m->base - 1);
    int64_t ids[MAX_ORDER];
    int cnt;
    if (state_ids(m, args[0], ids, &cnt) < 0) return NULL;
    if (w == m->bos || (m->closed && w == m->unk)) return PyFloat_FromDouble(-INFINITY);
    Levels lv;
    levels_of(m, ids, cnt, &lv);
    return PyFloat_FromDouble((double)word_lp(m, &lv, w));
}

/* candidates(states, cands, out): out float64 (S, C) gets logprob(states[i], cands[c]) (bos and a
 * closed <unk> are the caller's to mask) */
static PyObject *Model_candidates(Model *m, PyObject *args) {
    PyObject *states;
    Py_buffer c, o;
    if (!PyArg_ParseTuple(args, "Oy*w*", &states, &c, &o)) return NULL;
    PyObject *res = NULL, *seq = PySequence_Fast(states, "states must be a sequence");
    if (!seq) goto done;
    Py_ssize_t S = PySequence_Fast_GET_SIZE(seq), C = c.len / 8;
    if (c.len % 8 || o.len != S * C * 8) {
        PyErr_SetString(PyExc_ValueError, "_kernels.Model.candidates: cands (C,) int64, out (S, C) float64");
        goto done;
    }
    const int64_t *cand = c.buf;
    for (Py_ssize_t i = 0; i < C; i++)
        if (cand[i] < 0 || cand[i] >= m->base) {
            PyErr_Format(PyExc_IndexError, "candidate token ids must be in 0..%lld", (long long)m->base - 1);
            goto done;
        }
    double *out = o.buf;
    for (Py_ssize_t s = 0; s < S; s++) {
        int64_t ids[MAX_ORDER];
        int cnt;
        if (state_ids(m, PySequence_Fast_GET_ITEM(seq, s), ids, &cnt) < 0) goto done;
        Levels lv;
        levels_of(m, ids, cnt, &lv);
        for (Py_ssize_t i = 0; i < C; i++) out[s * C + i] = (double)word_lp(m, &lv, cand[i]);
    }
    res = Py_None; Py_INCREF(res);
done:
    Py_XDECREF(seq);
    PyBuffer_Release(&c); PyBuffer_Release(&o);
    return res;
}

static PyMethodDef Model_methods[] = {
    {"score", (PyCFunction)Model_score, METH_VARARGS, "score(seq, is_tgt, out): log10 p of seq[1:] into out"},
    {"logprob", (PyCFunction)(void (*)(void))Model_logprob, METH_FASTCALL, "logprob(state, token) -> float"},
    {"candidates", (PyCFunction)Model_candidates, METH_VARARGS, "candidates(states, cands, out): (S, C) log10 p"},
    {NULL, NULL, 0, NULL},
};

static PyTypeObject ModelType = {
    PyVarObject_HEAD_INIT(NULL, 0)
    .tp_name = "motionlm.lm._ckernels.Model",
    .tp_basicsize = sizeof(Model),
    .tp_flags = Py_TPFLAGS_DEFAULT,
    .tp_doc = "The query kernels over one n-gram model's tables (see model.py, NgramLM._kernel)",
    .tp_new = PyType_GenericNew,
    .tp_init = (initproc)Model_init,
    .tp_dealloc = (destructor)Model_dealloc,
    .tp_methods = Model_methods,
};

/* ------------------------------------------------------------------ token ids */
/* encode(sentences, index, unk, eos, out): out int64 (total words + one per sentence) receives
 * every sentence's token ids (index[word], unk where the word is absent), each followed by eos;
 * returns the number written (the caller sized out from the sentences' lengths). */
static PyObject *encode(PyObject *self, PyObject *args) {
    PyObject *sents, *index;
    long long unk, eos;
    Py_buffer o;
    if (!PyArg_ParseTuple(args, "OO!LLw*", &sents, &PyDict_Type, &index, &unk, &eos, &o)) return NULL;
    PyObject *res = NULL, *outer = PySequence_Fast(sents, "sentences must be a sequence");
    if (!outer) goto done;
    int64_t *out = o.buf;
    const Py_ssize_t cap = o.len / 8;
    Py_ssize_t k = 0;
    for (Py_ssize_t s = 0; s < PySequence_Fast_GET_SIZE(outer); s++) {
        PyObject *sent = PySequence_Fast(PySequence_Fast_GET_ITEM(outer, s), "a sentence must be a sequence of words");
        if (!sent) goto done;
        const Py_ssize_t n = PySequence_Fast_GET_SIZE(sent);
        PyObject **items = PySequence_Fast_ITEMS(sent);
        if (k + n + 1 > cap) {
            Py_DECREF(sent);
            PyErr_SetString(PyExc_ValueError, "_kernels.encode: out is too short for the sentences");
            goto done;
        }
        for (Py_ssize_t i = 0; i < n; i++) {
            PyObject *v = PyDict_GetItemWithError(index, items[i]);
            if (v == NULL) {
                if (PyErr_Occurred()) { Py_DECREF(sent); goto done; }
                out[k++] = unk;
            } else {
                long long id = PyLong_AsLongLong(v);
                if (id == -1 && PyErr_Occurred()) { Py_DECREF(sent); goto done; }
                out[k++] = id;
            }
        }
        out[k++] = eos;
        Py_DECREF(sent);
    }
    res = PyLong_FromSsize_t(k);
done:
    Py_XDECREF(outer);
    PyBuffer_Release(&o);
    return res;
}

/* ------------------------------------------------------------------ ARPA files */
/* parse_arpa(text, order, max_order): the n-grams of an ARPA file's text (arpa.py, read_ngrams'
 * fast path), or None where the file is anything but regular; the Python reader then runs and
 * raises its error (or reads a legal file this parser leaves to it: a \N-grams: section before
 * \1-grams:, a word that is not a unigram). It accepts exactly what arpa.py accepts (the rules
 * above its read_ngrams) and gives the same values: fields split on " \t\r", numbers through
 * PyOS_string_to_double (Python's float(), correctly rounded), the same range checks, -99 and
 * below read as log 0, float32 as numpy's astype rounds. order: 0 for the file's, else the top
 * order read (higher sections are only counted and laid out, as arpa.py does).
 * Returns (use_n, words, orders): words the unigrams' words in file order (str), orders[k - 1] =
 * (pos, lp, bw) for k = 1..use_n, bytearrays: pos int32 (n, k) the words' unigram positions, lp
 * float32 log10 p, bw float32 back-off weights (NaN where none) or None at the top order. */

#define IS_SEP(c) ((c) == ' ' || (c) == '\t' || (c) == '\r')

typedef struct { const char *p; Py_ssize_t n; } Tok;

static inline int is_digit(char c) { return c >= '0' && c <= '9'; }

/* Clinger's fast path needs double arithmetic rounded to double (not x87's extended precision) */
#if defined(FLT_EVAL_METHOD) && FLT_EVAL_METHOD == 0
#define FAST_DECIMALS 1
#else
#define FAST_DECIMALS 0
#endif

static const double POW10[23] = {1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14,
                                  1e15, 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/* the number tok as arpa.py's _column takes it, into *out (float64); 0 where it would refuse it
   (C decimal syntax; "-inf" for a log10 probability only; float32 range; a probability <= 0).
   The value is Python's float() of the token: Clinger's fast path where it is exact (at most 15
   significant digits, so the digits are an exact double, and a power of ten up to 1e22, also
   exact: one correctly rounded multiplication or division), else PyOS_string_to_double (float()'s
   own, correctly rounded, routine). */
static int arpa_number(Tok t, int is_lp, double *out) {
    const char *s = t.p, *e = t.p + t.n;
    if (is_lp && t.n == 4 && memcmp(s, "-inf", 4) == 0) { *out = -INFINITY; return 1; }
    const char *q = s;
    int neg = 0;
    if (q < e && (*q == '-' || *q == '+')) neg = *q++ == '-';
    uint64_t mant = 0;
    int sig = 0, frac = 0;  /* significant digits in mant, digits after the point */
    const char *d0 = q;
    for (; q < e && is_digit(*q); q++)
        if (sig || *q != '0') { if (sig < 19) mant = mant * 10 + (uint64_t)(*q - '0'); sig++; }
    int intd = q > d0, fracd = 0;
    if (q < e && *q == '.') {
        q++;
        const char *f0 = q;
        for (; q < e && is_digit(*q); q++, frac++)
            if (sig || *q != '0') { if (sig < 19) mant = mant * 10 + (uint64_t)(*q - '0'); sig++; }
        fracd = q > f0;
    }
    if (!intd && !fracd) return 0;
    long long ex = 0;
    if (q < e && (*q == 'e' || *q == 'E')) {
        q++;
        int xneg = 0;
        if (q < e && (*q == '-' || *q == '+')) xneg = *q++ == '-';
        const char *x0 = q;
        for (; q < e && is_digit(*q); q++)
            if (ex < 100000) ex = ex * 10 + (*q - '0');
        if (q == x0) return 0;
        if (xneg) ex = -ex;
    }
    if (q != e) return 0;
    double v;
    const long long e10 = ex - frac;
    if (sig == 0) {
        v = 0.0;
    } else if (FAST_DECIMALS && sig <= 15 && e10 >= -22 && e10 <= 22) {
        v = e10 >= 0 ? (double)mant * POW10[e10] : (double)mant / POW10[-e10];
    } else {
        char *end = NULL;
        v = PyOS_string_to_double(s, &end, NULL);  /* the token is followed by a separator or NUL */
        if (v == -1.0 && PyErr_Occurred()) { PyErr_Clear(); return 0; }
        if (end != e) return 0;
        neg = 0;
    }
    if (neg) v = -v;
    if (isinf((float)v)) return 0;  /* outside the float32 range (or 1e999) */
    if (is_lp && v > 0) return 0;
    *out = v;
    return 1;
}

static inline uint64_t word_hash(const char *p, Py_ssize_t n) {
    uint64_t h = 0xcbf29ce484222325ULL;  /* FNV-1a */
    for (Py_ssize_t i = 0; i < n; i++) h = (h ^ (unsigned char)p[i]) * 0x100000001b3ULL;
    return h ^ (h >> 29);
}

typedef struct {
    Tok *words;         /* the unigrams' words, file order */
    int32_t *slots;     /* open addressing, -1 empty */
    uint64_t mask;
    Py_ssize_t n;
} WordTable;

static inline int same_bytes(const char *a, const char *b, Py_ssize_t n) {
    for (Py_ssize_t i = 0; i < n; i++)
        if (a[i] != b[i]) return 0;
    return 1;
}

/* the unigram position of word t, -1 where absent; with add, insert it (-2: already there) */
static int32_t word_find(WordTable *wt, Tok t, int add) {
    uint64_t s = word_hash(t.p, t.n) & wt->mask;
    for (;;) {
        const int32_t r = wt->slots[s];
        if (r < 0) break;
        if (wt->words[r].n == t.n && same_bytes(wt->words[r].p, t.p, t.n)) return add ? -2 : r;
        s = (s + 1) & wt->mask;
    }
    if (!add) return -1;
    wt->words[wt->n] = t;
    wt->slots[s] = (int32_t)wt->n;
    return (int32_t)wt->n++;
}

/* the line [p, e) without " \t\r" at either end */
static inline Tok stripped(const char *p, const char *e) {
    while (p < e && IS_SEP(*p)) p++;
    while (e > p && IS_SEP(e[-1])) e--;
    Tok t = {p, e - p};
    return t;
}

/* digits [p, e) as a count (at most 18 of them), -1 otherwise */
static long long parse_count(const char **pp, const char *e) {
    const char *p = *pp;
    long long v = 0;
    int nd = 0;
    while (p < e && is_digit(*p)) {
        if (++nd > 18) return -1;
        v = v * 10 + (*p - '0');
        p++;
    }
    if (!nd) return -1;
    *pp = p;
    return v;
}

/* "ngram K=C" (the stripped line t) into k, c; 0 where it is not one */
static int header_line(Tok t, long long *k, long long *c) {
    const char *p = t.p, *e = t.p + t.n;
    if (t.n < 5 || memcmp(p, "ngram", 5) != 0) return 0;
    p += 5;
    if (p >= e || (*p != ' ' && *p != '\t')) return 0;
    while (p < e && (*p == ' ' || *p == '\t')) p++;
    if ((*k = parse_count(&p, e)) < 0) return 0;
    while (p < e && (*p == ' ' || *p == '\t')) p++;
    if (p >= e || *p != '=') return 0;
    p++;
    while (p < e && (*p == ' ' || *p == '\t')) p++;
    if ((*c = parse_count(&p, e)) < 0) return 0;
    return p == e;
}

/* "\K-grams:" (the stripped line t): K, or -1 */
static long long section_line(Tok t) {
    const char *p = t.p, *e = t.p + t.n;
    if (t.n < 2 || *p != '\\') return -1;
    p++;
    long long k = parse_count(&p, e);
    if (k < 0 || e - p != 7 || memcmp(p, "-grams:", 7) != 0) return -1;
    return k;
}

static inline const char *line_end(const char *p, const char *end) {
    const char *q = memchr(p, '\n', end - p);
    return q ? q : end;
}

static PyObject *parse_arpa(PyObject *self, PyObject *args) {
    PyObject *text;
    int order, max_order;
    if (!PyArg_ParseTuple(args, "Uii", &text, &order, &max_order)) return NULL;
    if (max_order < 1 || max_order > MAX_ORDER) return PyErr_Format(PyExc_ValueError, "parse_arpa: max_order"), NULL;
    Py_ssize_t size;
    const char *buf = PyUnicode_AsUTF8AndSize(text, &size);
    if (!buf) {  /* a lone surrogate (not from a decoded file): the Python reader's business */
        if (!PyErr_ExceptionMatches(PyExc_UnicodeEncodeError)) return NULL;
        PyErr_Clear();
        Py_RETURN_NONE;
    }
    const char *end = buf + size, *p = buf;
    long long declared[MAX_ORDER + 1];
    int seen[MAX_ORDER + 1];
    PyObject *arr[MAX_ORDER + 1][3];
    memset(arr, 0, sizeof arr);
    memset(seen, 0, sizeof seen);
    for (int k = 0; k <= MAX_ORDER; k++) declared[k] = -1;
    WordTable wt = {NULL, NULL, 0, 0};
    PyObject *res = NULL, *words = NULL, *orders = NULL;
    int max_k = 0, use_n = 0, ok = 0;
    /* ---- \data\ and the header */
    for (;;) {
        if (p >= end) goto out;
        const char *le = line_end(p, end);
        Tok s = stripped(p, le);
        p = le + 1;
        if (s.n == 6 && memcmp(s.p, "\\data\\", 6) == 0) break;
    }
    Tok s;
    const char *le;
    for (;;) {
        if (p >= end) goto out;  /* no section, no \end\ */
        le = line_end(p, end);
        s = stripped(p, le);
        if (s.n == 0) { p = le + 1; continue; }
        long long k, c;
        if (!header_line(s, &k, &c)) break;
        if (k < 1 || k > max_order || declared[k] >= 0) goto out;
        declared[k] = c;
        if (k > max_k) max_k = (int)k;
        p = le + 1;
    }
    if (!max_k) goto out;
    for (int k = 1; k <= max_k; k++) {
        if (declared[k] < 0) goto out;
        if (declared[k] > size / (2 * k + 1) + 1) goto out;  /* more entries than the file can hold */
    }
    use_n = order > 0 && order < max_k ? order : max_k;
    /* the arrays, sized from the header (a section with another count is refused) */
    for (int k = 1; k <= use_n; k++) {
        const Py_ssize_t n = (Py_ssize_t)declared[k];
        if (!(arr[k][0] = PyByteArray_FromStringAndSize(NULL, n * k * 4))) goto out;
        if (!(arr[k][1] = PyByteArray_FromStringAndSize(NULL, n * 4))) goto out;
        if (k < use_n && !(arr[k][2] = PyByteArray_FromStringAndSize(NULL, n * 4))) goto out;
    }
    {
        Py_ssize_t n1 = (Py_ssize_t)declared[1], cap = 4;
        if (declared[1] > INT32_MAX / 4) goto out;
        while (cap < 2 * n1) cap <<= 1;
        wt.words = PyMem_Malloc(sizeof(Tok) * (n1 + 1));
        wt.slots = PyMem_Malloc(sizeof(int32_t) * cap);
        if (!wt.words || !wt.slots) { PyErr_NoMemory(); goto out; }
        memset(wt.slots, 0xff, sizeof(int32_t) * cap);
        wt.mask = (uint64_t)cap - 1;
    }
    /* ---- the sections: p is at the first line after the header, non-blank */
    for (;;) {
        /* p: a line that must be a mark (\N-grams: or \end\) */
        if (p >= end) goto out;
        le = line_end(p, end);
        s = stripped(p, le);
        if (s.n == 0 || *s.p != '\\') goto out;
        if (s.n == 5 && memcmp(s.p, "\\end\\", 5) == 0) break;
        long long kk = section_line(s);
        if (kk < 1 || kk > max_k || seen[kk]) goto out;
        const int k = (int)kk;
        seen[k] = 1;
        if (k <= use_n && k > 1 && !seen[1]) goto out;  /* the words are not known yet */
        const int parse = k <= use_n;
        const long long want = declared[k];
        int32_t *pos = parse ? (int32_t *)PyByteArray_AS_STRING(arr[k][0]) : NULL;
        float *lp = parse ? (float *)PyByteArray_AS_STRING(arr[k][1]) : NULL;
        float *bw = parse && arr[k][2] ? (float *)PyByteArray_AS_STRING(arr[k][2]) : NULL;
        long long row = 0;
        p = le + 1;
        for (;;) {
            if (p >= end) goto out;  /* no \end\ */
            le = line_end(p, end);
            const char *q = p;
            while (q < le && IS_SEP(*q)) q++;
            if (q < le && *q == '\\') break;  /* the next mark */
            Tok f[MAX_ORDER + 2];
            int nf = 0;
            while (q < le) {
                if (nf == k + 2) goto out;
                const char *t0 = q;
                while (q < le && !IS_SEP(*q)) q++;
                f[nf].p = t0; f[nf].n = q - t0; nf++;
                while (q < le && IS_SEP(*q)) q++;
            }
            p = le + 1;
            if (nf == 0) continue;
            if (nf < k + 1 || row >= want) goto out;
            if (parse) {
                double v;
                if (!arpa_number(f[0], 1, &v)) goto out;
                lp[row] = v <= -99.0 ? -INFINITY : (float)v;
                if (nf == k + 2) {
                    if (!arpa_number(f[k + 1], 0, &v)) goto out;
                    if (bw) bw[row] = v <= -99.0 ? -INFINITY : (float)v;
                } else if (bw) {
                    bw[row] = NAN;
                }
                for (int j = 0; j < k; j++) {
                    const int32_t w = word_find(&wt, f[1 + j], k == 1);
                    if (w < 0) goto out;  /* a duplicate unigram, or a word that is none */
                    pos[row * k + j] = w;
                }
            }
            row++;
        }
        if (row != want) goto out;
    }
    for (int k = 1; k <= max_k; k++)
        if (!seen[k] && declared[k] != 0) goto out;
    /* ---- the result */
    if (!(words = PyList_New(wt.n))) goto out;
    for (Py_ssize_t i = 0; i < wt.n; i++) {
        PyObject *w = PyUnicode_DecodeUTF8(wt.words[i].p, wt.words[i].n, "strict");
        if (!w) goto out;
        PyList_SET_ITEM(words, i, w);
    }
    if (!(orders = PyList_New(use_n))) goto out;
    for (int k = 1; k <= use_n; k++) {
        PyObject *t = PyTuple_Pack(3, arr[k][0], arr[k][1], arr[k][2] ? arr[k][2] : Py_None);
        if (!t) goto out;
        PyList_SET_ITEM(orders, k - 1, t);
    }
    ok = 1;
    res = Py_BuildValue("(iOO)", use_n, words, orders);
out:
    PyMem_Free(wt.words);
    PyMem_Free(wt.slots);
    for (int k = 0; k <= MAX_ORDER; k++)
        for (int j = 0; j < 3; j++) Py_XDECREF(arr[k][j]);
    Py_XDECREF(words);
    Py_XDECREF(orders);
    if (!ok && !PyErr_Occurred()) Py_RETURN_NONE;
    return res;
}

/* ------------------------------------------------------------------ counting (ngram-count -text) */
/* text_ids(text): the words of SRILM training text as ids, in one pass over its UTF-8 bytes:
 * words split on " \t\r" (SRILM's strtok separators; every other character, a no-break space
 * included, stays inside its word), every line end a 0 ("\n", and the end of a last line that
 * has none), every word its id in order of
 * first occurrence, from 1. Returns (ids, words): ids a bytearray of int32, words the distinct
 * words (str) in id order (words[i] has id i + 1); None where the text has no UTF-8 form (a lone
 * surrogate: the caller's Python path decides). counts.py's count_text builds the sentences. */
static PyObject *text_ids(PyObject *self, PyObject *args) {
    PyObject *text;
    if (!PyArg_ParseTuple(args, "U", &text)) return NULL;
    Py_ssize_t size;
    const char *buf = PyUnicode_AsUTF8AndSize(text, &size);
    if (!buf) {
        if (!PyErr_ExceptionMatches(PyExc_UnicodeEncodeError)) return NULL;
        PyErr_Clear();
        Py_RETURN_NONE;
    }
    const char *p = buf, *end = buf + size;
    Py_ssize_t n_out = 0;  /* words and line ends: the exact size of ids */
    for (const char *q = p; q < end;) {
        if (*q == '\n') { n_out++; q++; continue; }
        if (IS_SEP(*q)) { q++; continue; }
        n_out++;
        while (q < end && *q != '\n' && !IS_SEP(*q)) q++;
    }
    const int open_last = size > 0 && buf[size - 1] != '\n';
    n_out += open_last;
    PyObject *ids = PyByteArray_FromStringAndSize(NULL, n_out * 4), *words = NULL, *res = NULL;
    WordTable wt = {NULL, NULL, 63, 0};
    Py_ssize_t cap = 32;
    if (!ids) return NULL;
    wt.words = PyMem_Malloc(cap * sizeof(Tok));
    wt.slots = PyMem_Malloc((wt.mask + 1) * sizeof(int32_t));
    if (!wt.words || !wt.slots) { PyErr_NoMemory(); goto out; }
    memset(wt.slots, 0xff, (wt.mask + 1) * sizeof(int32_t));
    int32_t *o = (int32_t *)PyByteArray_AS_STRING(ids);
    while (p < end) {
        if (*p == '\n') { *o++ = 0; p++; continue; }
        if (IS_SEP(*p)) { p++; continue; }
        const char *w0 = p;
        while (p < end && *p != '\n' && !IS_SEP(*p)) p++;
        Tok t = {w0, p - w0};
        if (wt.n >= INT32_MAX - 1) { PyErr_SetString(PyExc_OverflowError, "text_ids: more than 2**31 distinct words"); goto out; }
        if (wt.n == cap) {
            Tok *nw = PyMem_Realloc(wt.words, 2 * cap * sizeof(Tok));
            if (!nw) { PyErr_NoMemory(); goto out; }
            wt.words = nw;
            cap *= 2;
        }
        if ((uint64_t)wt.n * 2 >= wt.mask) {  /* keep the table at most half full: rehash into twice the slots */
            const uint64_t mask = wt.mask * 2 + 1;
            int32_t *slots = PyMem_Malloc((mask + 1) * sizeof(int32_t));
            if (!slots) { PyErr_NoMemory(); goto out; }
            memset(slots, 0xff, (mask + 1) * sizeof(int32_t));
            for (Py_ssize_t i = 0; i < wt.n; i++) {
                uint64_t s = word_hash(wt.words[i].p, wt.words[i].n) & mask;
                while (slots[s] >= 0) s = (s + 1) & mask;
                slots[s] = (int32_t)i;
            }
            PyMem_Free(wt.slots);
            wt.slots = slots;
            wt.mask = mask;
        }
        int32_t r = word_find(&wt, t, 0);
        if (r < 0) r = word_find(&wt, t, 1);
        *o++ = r + 1;
    }
    if (open_last) *o++ = 0;
    if (!(words = PyList_New(wt.n))) goto out;
    for (Py_ssize_t i = 0; i < wt.n; i++) {
        PyObject *w = PyUnicode_DecodeUTF8(wt.words[i].p, wt.words[i].n, "strict");
        if (!w) goto out;
        PyList_SET_ITEM(words, i, w);
    }
    res = PyTuple_Pack(2, ids, words);
out:
    PyMem_Free(wt.words);
    PyMem_Free(wt.slots);
    Py_XDECREF(ids);
    Py_XDECREF(words);
    return res;
}

static inline int64_t int_at(const Py_buffer *v, Py_ssize_t i) {
    return v->itemsize == 4 ? ((const int32_t *)v->buf)[i] : ((const int64_t *)v->buf)[i];
}

static int int_arg(PyObject *obj, Py_buffer *v, int writable, const char *fn, const char *what, int sizes) {
    /* sizes: 4, 8 or 12 (either) */
    if (PyObject_GetBuffer(obj, v, PyBUF_C_CONTIGUOUS | (writable ? PyBUF_WRITABLE : 0)) < 0) return -1;
    if (!((v->itemsize == 4 && (sizes & 4)) || (v->itemsize == 8 && (sizes & 8))) || v->len % v->itemsize) {
        PyBuffer_Release(v);
        PyErr_Format(PyExc_TypeError, "%s: %s must be a contiguous %s array", fn, what,
                     sizes == 4 ? "int32" : sizes == 8 ? "64-bit" : "int32 or int64");
        return -1;
    }
    return 0;
}

/* ngram_keys(seq, sent_end, row_prev, k, base, pbits[, per_sentence[, suffix_low]]): the sort keys
 * of the k-grams (k >= 2) of the padded id stream seq (int32, n positions; sent_end[i], int32 or
 * int64, the exclusive end of the sentence of position i; row_prev[i], int32, the row of the
 * (k-1)-gram at i), one for every position i with sent_end[i] - i >= k, in position order: key =
 * row_prev[i] * base + seq[i + k - 1], shifted left by pbits and the position in the low pbits
 * bits (pbits 0: the key alone). Returns a bytearray of uint64 (the caller checked that key and
 * position fit in 64 bits).
 * per_sentence (default 0): sent_end holds one value per sentence instead, the exclusive end of
 * each, ascending, the last one n (the same keys, without an array over the positions).
 * suffix_low (default 0; pbits > 0): the low bits hold row_prev[i + 1], the row of the k-gram
 * without its oldest word, instead of the position (which nothing then needs: ngram_rows reads
 * the suffix rows from them); a value that does not fit in pbits bits is an error. */
static PyObject *ngram_keys(PyObject *self, PyObject *args) {
    PyObject *o_seq, *o_left, *o_prev;
    int k, pbits, per_sentence = 0, suffix_low = 0;
    long long base;
    if (!PyArg_ParseTuple(args, "OOOiLi|pp", &o_seq, &o_left, &o_prev, &k, &base, &pbits, &per_sentence, &suffix_low)) return NULL;
    Py_buffer seq, left, prev;
    PyObject *out = NULL;
    if (int_arg(o_seq, &seq, 0, "ngram_keys", "seq", 4) < 0) return NULL;
    if (int_arg(o_left, &left, 0, "ngram_keys", "sent_end", 12) < 0) { PyBuffer_Release(&seq); return NULL; }
    if (int_arg(o_prev, &prev, 0, "ngram_keys", "row_prev", 4) < 0) { PyBuffer_Release(&seq); PyBuffer_Release(&left); return NULL; }
    const Py_ssize_t n = seq.len / 4, n_left = left.len / left.itemsize;
    if ((per_sentence ? (n_left ? int_at(&left, n_left - 1) != n : n != 0) : n_left != n) || prev.len / 4 != n || k < 2 || base < 1
        || pbits < 0 || pbits > 63 || (suffix_low && pbits == 0)) {
        PyErr_SetString(PyExc_ValueError, "ngram_keys: seq, sent_end and row_prev of one length (per_sentence: sent_end's last value "
                                          "is the length), k >= 2, base >= 1, 0 <= pbits < 64 (> 0 with suffix_low)");
        goto done;
    }
    const int32_t *sq = seq.buf, *rp = prev.buf;
    Py_ssize_t m = 0, s = 0;
    for (Py_ssize_t j = 0; per_sentence && j < n_left; j++)
        if (int_at(&left, j) < (j ? int_at(&left, j - 1) : 0)) {
            PyErr_SetString(PyExc_ValueError, "ngram_keys: per-sentence ends must ascend (from 0) to the length");
            goto done;
        }
    int64_t end = per_sentence && n_left ? int_at(&left, 0) : 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        if (per_sentence) {
            while (i >= end && s + 1 < n_left) end = int_at(&left, ++s);
        } else {
            end = int_at(&left, i);
        }
        m += end - i >= k;
    }
    if (!(out = PyByteArray_FromStringAndSize(NULL, m * 8))) goto done;
    uint64_t *o = (uint64_t *)PyByteArray_AS_STRING(out);
    const uint64_t pmask = pbits ? (1ULL << pbits) - 1 : 0;
    s = 0;
    end = per_sentence && n_left ? int_at(&left, 0) : 0;
    for (Py_ssize_t i = 0; i < n; i++) {
        if (per_sentence) {
            while (i >= end && s + 1 < n_left) end = int_at(&left, ++s);
        } else {
            end = int_at(&left, i);
        }
        if (end - i < k) continue;
        uint64_t low = (uint64_t)(pbits ? i : 0);
        if (suffix_low) {
            const int32_t sfx = rp[i + 1];
            if (sfx < 0 || ((uint64_t)sfx & ~pmask)) {
                Py_CLEAR(out);
                PyErr_SetString(PyExc_ValueError, "ngram_keys: a suffix row that is negative or does not fit in pbits bits");
                goto done;
            }
            low = (uint64_t)sfx;
        }
        *o++ = (((uint64_t)rp[i] * (uint64_t)base + (uint64_t)sq[i + k - 1]) << pbits) | low;
    }
done:
    PyBuffer_Release(&seq);
    PyBuffer_Release(&left);
    PyBuffer_Release(&prev);
    return out;
}

/* ngram_rows(sorted, pbits, positions, row_prev, row): the rows of one order from its sorted keys
 * (ngram_keys' values, sorted; pbits > 0: each holds its position, positions is None; pbits 0:
 * keys alone, positions[j], int64, the position of sorted[j]). Every distinct key is a row, in
 * order. Fills row (int32, n: the row of the n-gram at each position, -1 where none; None: the
 * last order, whose rows per position nothing reads) and returns
 * (keys, counts, suffix): bytearrays of int64 per row; suffix = row_prev[position + 1], the row of
 * the n-gram without its oldest word (the same for every position of one n-gram).
 * row_prev None (then positions and row None too, pbits > 0): the low pbits bits of the sorted
 * values are the suffix rows themselves (ngram_keys' suffix_low). */
static PyObject *ngram_rows(PyObject *self, PyObject *args) {
    PyObject *o_sorted, *o_pos, *o_prev, *o_row;
    int pbits;
    if (!PyArg_ParseTuple(args, "OiOOO", &o_sorted, &pbits, &o_pos, &o_prev, &o_row)) return NULL;
    Py_buffer srt, pos, prev, row;
    int got = 0, have_pos = o_pos != Py_None, have_row = o_row != Py_None, have_prev = o_prev != Py_None;
    PyObject *res = NULL, *arrs[3] = {NULL, NULL, NULL};
    if (int_arg(o_sorted, &srt, 0, "ngram_rows", "sorted", 8) < 0) goto done;
    got = 1;
    if (have_pos && int_arg(o_pos, &pos, 0, "ngram_rows", "positions", 8) < 0) goto done;
    got = 2;
    if (have_prev && int_arg(o_prev, &prev, 0, "ngram_rows", "row_prev", 4) < 0) goto done;
    got = 3;
    if (have_row && int_arg(o_row, &row, 1, "ngram_rows", "row", 4) < 0) goto done;
    got = 4;
    const Py_ssize_t m = srt.len / 8, n = have_prev ? prev.len / 4 : 0;
    if ((have_row && row.len / 4 != n) || pbits < 0 || pbits > 63 || (pbits == 0) != have_pos || (have_pos && pos.len / 8 != m)
        || (!have_prev && (have_pos || have_row || pbits == 0))) {
        PyErr_SetString(PyExc_ValueError, "ngram_rows: row_prev and row of one length; positions (int64, one per key) exactly when pbits is 0; "
                                          "row_prev None (suffix rows in the low bits) only with pbits > 0 and no positions or row");
        goto done;
    }
    const uint64_t *sv = srt.buf;
    const int64_t *pv = have_pos ? pos.buf : NULL;
    const int32_t *rp = have_prev ? prev.buf : NULL;
    int32_t *ro = have_row ? row.buf : NULL;
    const uint64_t pmask = pbits ? (1ULL << pbits) - 1 : 0;
    Py_ssize_t g = 0;
    for (Py_ssize_t j = 0; j < m; j++) g += j == 0 || (sv[j] >> pbits) != (sv[j - 1] >> pbits);
    if (g > INT32_MAX) { PyErr_SetString(PyExc_OverflowError, "ngram_rows: 2**31 rows or more in one order"); goto done; }
    for (int t = 0; t < 3; t++)
        if (!(arrs[t] = PyByteArray_FromStringAndSize(NULL, g * 8))) goto done;
    int64_t *ko = (int64_t *)PyByteArray_AS_STRING(arrs[0]), *co = (int64_t *)PyByteArray_AS_STRING(arrs[1]),
            *so = (int64_t *)PyByteArray_AS_STRING(arrs[2]);
    if (ro) memset(ro, 0xff, (size_t)n * 4);
    g = -1;
    for (Py_ssize_t j = 0; j < m; j++) {
        const uint64_t key = sv[j] >> pbits;
        if (!rp) {  /* the low bits are the suffix row */
            if (g < 0 || (int64_t)key != ko[g]) {
                g++;
                ko[g] = (int64_t)key;
                co[g] = 0;
                so[g] = (int64_t)(sv[j] & pmask);
            }
            co[g]++;
            continue;
        }
        const Py_ssize_t i = pv ? (Py_ssize_t)pv[j] : (Py_ssize_t)(sv[j] & pmask);
        if (i < 0 || i + 1 >= n) { PyErr_SetString(PyExc_ValueError, "ngram_rows: a position outside the stream"); goto done; }
        if (g < 0 || (int64_t)key != ko[g]) {
            g++;
            ko[g] = (int64_t)key;
            co[g] = 0;
            so[g] = rp[i + 1];
        }
        co[g]++;
        if (ro) ro[i] = (int32_t)g;
    }
    res = PyTuple_Pack(3, arrs[0], arrs[1], arrs[2]);
done:
    for (int t = 0; t < 3; t++) Py_XDECREF(arrs[t]);
    if (got >= 4 && have_row) PyBuffer_Release(&row);
    if (got >= 3 && have_prev) PyBuffer_Release(&prev);
    if (got >= 2 && have_pos) PyBuffer_Release(&pos);
    if (got >= 1) PyBuffer_Release(&srt);
    return res;
}

/* ------------------------------------------------------------------ ARPA writing */
/* the "%.7g" strings of float32 values (arpa.py's _fmt: log 0 and anything <= -99 as "-99"), each
   distinct bit pattern formatted once by PyOS_double_to_string (Python's own "%.7g") and kept in
   an open-addressing table (-0 and 0 apart, as "%.7g" writes them apart) */
typedef struct {
    uint32_t *bits;     /* the value's bit pattern per slot */
    uint32_t *off;      /* its string's offset in pool, UINT32_MAX: empty slot */
    unsigned char *len;
    uint64_t mask;
    Py_ssize_t n;
    char *pool;
    size_t pool_len, pool_cap;
} NumCache;

static int numcache_init(NumCache *c) {
    c->mask = 4095;
    c->n = 0;
    c->pool_len = 0;
    c->pool_cap = 1 << 16;
    c->bits = PyMem_Malloc((c->mask + 1) * 4);
    c->off = PyMem_Malloc((c->mask + 1) * 4);
    c->len = PyMem_Malloc(c->mask + 1);
    c->pool = PyMem_Malloc(c->pool_cap);
    if (!c->bits || !c->off || !c->len || !c->pool) { PyErr_NoMemory(); return -1; }
    memset(c->off, 0xff, (c->mask + 1) * 4);
    return 0;
}

static void numcache_free(NumCache *c) {
    PyMem_Free(c->bits);
    PyMem_Free(c->off);
    PyMem_Free(c->len);
    PyMem_Free(c->pool);
}

static inline uint64_t bits_slot(uint32_t b, uint64_t mask) { return ((uint64_t)b * HASH_MULT >> 20) & mask; }

/* the string of v: *p and *n; -1 on an error (set) */
static int numcache_get(NumCache *c, float v, const char **p, Py_ssize_t *n) {
    uint32_t b;
    memcpy(&b, &v, 4);
    uint64_t s = bits_slot(b, c->mask);
    while (c->off[s] != UINT32_MAX) {
        if (c->bits[s] == b) { *p = c->pool + c->off[s]; *n = c->len[s]; return 0; }
        s = (s + 1) & c->mask;
    }
    char tmp[64];
    const char *str = tmp;
    Py_ssize_t len;
    char *owned = NULL;
    if (v == -INFINITY || v <= -99.0f) { str = "-99"; len = 3; }
    else {
        if (!(owned = PyOS_double_to_string((double)v, 'g', 7, 0, NULL))) return -1;
        str = owned;
        len = (Py_ssize_t)strlen(owned);
    }
    if (len > 255) { PyMem_Free(owned); PyErr_SetString(PyExc_ValueError, "arpa_section: a number's text is too long"); return -1; }
    if (c->pool_len + (size_t)len > c->pool_cap) {
        size_t cap = c->pool_cap * 2 + (size_t)len;
        char *np_ = PyMem_Realloc(c->pool, cap);
        if (!np_) { PyMem_Free(owned); PyErr_NoMemory(); return -1; }
        c->pool = np_;
        c->pool_cap = cap;
    }
    if (c->pool_len + (size_t)len >= UINT32_MAX) { PyMem_Free(owned); PyErr_NoMemory(); return -1; }
    memcpy(c->pool + c->pool_len, str, (size_t)len);
    PyMem_Free(owned);
    c->bits[s] = b;
    c->off[s] = (uint32_t)c->pool_len;
    c->len[s] = (unsigned char)len;
    c->pool_len += (size_t)len;
    *p = c->pool + c->off[s];
    *n = len;
    if (++c->n * 2 > (Py_ssize_t)c->mask) {  /* grow: rehash into twice the slots */
        const uint64_t mask = c->mask * 2 + 1;
        uint32_t *bits = PyMem_Malloc((mask + 1) * 4), *off = PyMem_Malloc((mask + 1) * 4);
        unsigned char *ln = PyMem_Malloc(mask + 1);
        if (!bits || !off || !ln) { PyMem_Free(bits); PyMem_Free(off); PyMem_Free(ln); PyErr_NoMemory(); return -1; }
        memset(off, 0xff, (mask + 1) * 4);
        for (uint64_t i = 0; i <= c->mask; i++) {
            if (c->off[i] == UINT32_MAX) continue;
            uint64_t t = bits_slot(c->bits[i], mask);
            while (off[t] != UINT32_MAX) t = (t + 1) & mask;
            bits[t] = c->bits[i];
            off[t] = c->off[i];
            ln[t] = c->len[i];
        }
        PyMem_Free(c->bits);
        PyMem_Free(c->off);
        PyMem_Free(c->len);
        c->bits = bits;
        c->off = off;
        c->len = ln;
        c->mask = mask;
    }
    return 0;
}

typedef struct { char *p; size_t n, cap; } Out;

static inline int out_put(Out *o, const char *s, size_t n) {
    if (o->n + n > o->cap) {
        size_t cap = o->cap * 2 + n + 4096;
        char *q = PyMem_Realloc(o->p, cap);
        if (!q) { PyErr_NoMemory(); return -1; }
        o->p = q;
        o->cap = cap;
    }
    memcpy(o->p + o->n, s, n);
    o->n += n;
    return 0;
}

/* arpa_section(ids, k, words, lp, bow): the lines "lp<TAB>w1 w2 ... wk[<TAB>bow]\n" of one
 * \k-grams: section, in the order of ids (int64, n rows of k word ids, oldest first), as bytes;
 * words: the vocabulary's tokens as bytes (id order); lp, bow: float32 (n), "%.7g" of each, -99
 * for log 0 and below -99; a NaN writes no field (a bow: the n-gram carries none). What
 * arpa.py's line-by-line writer (_arpa_text_lines) writes, byte for byte. */
static PyObject *arpa_section(PyObject *self, PyObject *args) {
    PyObject *o_ids, *words, *o_lp, *o_bow;
    int k;
    if (!PyArg_ParseTuple(args, "OiO!OO", &o_ids, &k, &PyList_Type, &words, &o_lp, &o_bow)) return NULL;
    Py_buffer ids, lp, bow;
    int got = 0;
    PyObject *res = NULL;
    NumCache nc = {0};
    Out o = {NULL, 0, 0};
    if (PyObject_GetBuffer(o_ids, &ids, PyBUF_C_CONTIGUOUS) < 0) return NULL;
    got = 1;
    if (PyObject_GetBuffer(o_lp, &lp, PyBUF_C_CONTIGUOUS) < 0) goto done;
    got = 2;
    if (PyObject_GetBuffer(o_bow, &bow, PyBUF_C_CONTIGUOUS) < 0) goto done;
    got = 3;
    const Py_ssize_t n = lp.len / 4, V = PyList_GET_SIZE(words);
    if (k < 1 || ids.len != n * k * 8 || bow.len != n * 4 || lp.len % 4) {
        PyErr_SetString(PyExc_ValueError, "arpa_section: ids int64 (n, k), lp and bow float32 (n)");
        goto done;
    }
    for (Py_ssize_t w = 0; w < V; w++)
        if (!PyBytes_Check(PyList_GET_ITEM(words, w))) { PyErr_SetString(PyExc_TypeError, "arpa_section: words must be bytes"); goto done; }
    if (numcache_init(&nc) < 0) goto done;
    const int64_t *iv = ids.buf;
    const float *lv = lp.buf, *bv = bow.buf;
    for (Py_ssize_t r = 0; r < n; r++) {
        const char *sp;
        Py_ssize_t sn;
        if (lv[r] == lv[r]) {
            if (numcache_get(&nc, lv[r], &sp, &sn) < 0 || out_put(&o, sp, (size_t)sn) < 0 || out_put(&o, "\t", 1) < 0) goto done;
        }
        for (int j = 0; j < k; j++) {
            const int64_t w = iv[r * k + j];
            if (w < 0 || w >= V) { PyErr_SetString(PyExc_IndexError, "arpa_section: a word id outside the vocabulary"); goto done; }
            PyObject *t = PyList_GET_ITEM(words, w);
            if ((j && out_put(&o, " ", 1) < 0) || out_put(&o, PyBytes_AS_STRING(t), (size_t)PyBytes_GET_SIZE(t)) < 0) goto done;
        }
        if (bv[r] == bv[r]) {
            if (out_put(&o, "\t", 1) < 0 || numcache_get(&nc, bv[r], &sp, &sn) < 0 || out_put(&o, sp, (size_t)sn) < 0) goto done;
        }
        if (out_put(&o, "\n", 1) < 0) goto done;
    }
    res = PyBytes_FromStringAndSize(o.p ? o.p : "", (Py_ssize_t)o.n);
done:
    numcache_free(&nc);
    PyMem_Free(o.p);
    if (got >= 3) PyBuffer_Release(&bow);
    if (got >= 2) PyBuffer_Release(&lp);
    PyBuffer_Release(&ids);
    return res;
}

/* ------------------------------------------------------------------ process memory */
/* return_freed_memory(): make glibc's allocator hand every block of 128 KiB or more back to the
 * system when it is freed (a fixed mmap threshold; by default glibc raises it up to 32 MiB after
 * the first such free, and later blocks of that size stay in the heap, fragmented, after their
 * arrays are gone). For a process of bulk arrays (motionlm-ngram-count) this keeps the peak
 * resident memory near the peak of live arrays, at the price of more page faults. A no-op
 * elsewhere. Returns whether it was applied. */
static PyObject *return_freed_memory(PyObject *self, PyObject *noargs) {
#ifdef __GLIBC__
    if (mallopt(M_MMAP_THRESHOLD, 128 * 1024)) Py_RETURN_TRUE;
#endif
    Py_RETURN_FALSE;
}

static PyMethodDef module_methods[] = {
    {"encode", encode, METH_VARARGS, "encode(sentences, index, unk, eos, out) -> count: token ids, eos after each sentence"},
    {"parse_arpa", parse_arpa, METH_VARARGS, "parse_arpa(text, order, max_order) -> (use_n, words, orders) or None"},
    {"text_ids", text_ids, METH_VARARGS, "text_ids(text) -> (ids, words) or None: a training text's words as int32 ids, 0 a line end"},
    {"return_freed_memory", return_freed_memory, METH_NOARGS, "return_freed_memory() -> bool: glibc gives freed blocks >= 128 KiB back at once"},
    {"arpa_section", arpa_section, METH_VARARGS, "arpa_section(ids, k, words, lp, bow) -> bytes: the lines of one \\k-grams: section"},
    {"ngram_keys", ngram_keys, METH_VARARGS, "ngram_keys(seq, sent_end, row_prev, k, base, pbits[, per_sentence[, suffix_low]]) -> uint64 sort keys of the k-grams"},
    {"ngram_rows", ngram_rows, METH_VARARGS, "ngram_rows(sorted, pbits, positions, row_prev, row) -> (keys, counts, suffix)"},
    {NULL, NULL, 0, NULL},
};

static struct PyModuleDef kernels_module = {
    PyModuleDef_HEAD_INIT, "_ckernels", "The language models' compiled kernels (C; see _ckernels.c and _kernels.py)", -1, module_methods,
};

PyMODINIT_FUNC PyInit__ckernels(void) {
    if (PyType_Ready(&ModelType) < 0) return NULL;
    PyObject *mod = PyModule_Create(&kernels_module);
    if (!mod) return NULL;
    Py_INCREF(&ModelType);
    if (PyModule_AddObject(mod, "Model", (PyObject *)&ModelType) < 0) {
        Py_DECREF(&ModelType);
        Py_DECREF(mod);
        return NULL;
    }
    return mod;
}
