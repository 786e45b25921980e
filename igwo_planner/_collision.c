// Copyright 2026 The igwo_planner Authors
//
// Licensed under the Apache License, Version 2.0 (the "License");
// you may not use this file except in compliance with the License.
// You may obtain a copy of the License at
//
//     http://www.apache.org/licenses/LICENSE-2.0
//
// Unless required by applicable law or agreed to in writing, software
// distributed under the License is distributed on an "AS IS" BASIS,
// WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
// See the License for the specific language governing permissions and
// limitations under the License.

/*
 * igwo_planner._collision: the band walk of collision.py as compiled loops.
 *
 * Same arithmetic as collision._band_counts_numpy, operation for operation, so the counts
 * are bit-identical (tested against it); built without FP contraction (setup.py:
 * -ffp-contract=off) so that no fused multiply-add changes a rounding.  The layout of the prefix-sum tables and of the 8 x 8 block table is
 * collision._Tables's; see collision.py for the method and the proofs.  Buffers are
 * passed in (numpy arrays through the buffer protocol: no numpy headers needed), results
 * are written into caller-allocated arrays, and the GIL is released while the loops run
 * (the planner node plans on a worker thread).
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include "_buffers.h"
#include <math.h>
#include <stdint.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define EPS 1e-9

// floor, min and max as inline arithmetic: without SSE4.1 (the x86-64 baseline this is
// built for) floor() and fmin()/fmax() are libm calls, which make the walk ~40 % slower.  Exact for the finite cell coordinates the walk sees
// (|x| < 2^52); min/max return the first argument on ties, as Python's do.
static inline double floor_of(double x)
{
  const double t = (double)(int64_t)x;
  return t > x ? t - 1.0 : t;
}

static inline double min_of(double a, double b) {return b < a ? b : a;}

static inline double max_of(double a, double b) {return b > a ? b : a;}

// Segment length as sqrt(du^2 + dv^2): within an ulp or two of numpy's hypot (no overflow
// is possible for cell coordinates), and a quarter of the paper setting's walk time
// cheaper than glibc's correctly rounded hypot().
static inline double length_of(double du, double dv) {return sqrt(du * du + dv * dv);}
#define BLOCK_SHIFT 3
#define CHUNK_BANDS 32
#define INNER_BANDS 8
#define MAX_THREADS 4
#define PARALLEL_MIN_CELLS 1e6

typedef struct {
  const int16_t * table;
  const int32_t * blocks;
  Py_ssize_t block_rows;  // blocks.shape[0]
  Py_ssize_t block_cols;  // blocks.shape[1]
  double stride;
  double col_offset;
  double width;  // the map in cells (set by each entry point)
  double height;
} Tables;

// Whether a box of cells may hold a blocked cell (0: certainly none): four lookups in the
// summed-area table of 8 x 8 block counts (collision._block_table), the box widened to
// whole blocks, so a 0 is exact and a 1 only says "walk the bands".
static inline int box_blocked(
  const Tables * t, double band0, double band1, double along0, double along1, int row_mode)
{
  double r0, r1, c0, c1;
  if (row_mode) {
    r0 = band0; r1 = band1; c0 = along0; c1 = along1;
  } else {
    r0 = along0; r1 = along1; c0 = band0; c1 = band1;
  }
  const double last_row = (double)(((t->block_rows - 1) << BLOCK_SHIFT) - 1);
  const double last_col = (double)(((t->block_cols - 1) << BLOCK_SHIFT) - 1);
  const Py_ssize_t i0 = ((Py_ssize_t)min_of(max_of(r0, 0.0), last_row)) >> BLOCK_SHIFT;
  const Py_ssize_t i1 = (((Py_ssize_t)min_of(max_of(r1, 0.0), last_row)) >> BLOCK_SHIFT) + 1;
  const Py_ssize_t j0 = ((Py_ssize_t)min_of(max_of(c0, 0.0), last_col)) >> BLOCK_SHIFT;
  const Py_ssize_t j1 = (((Py_ssize_t)min_of(max_of(c1, 0.0), last_col)) >> BLOCK_SHIFT) + 1;
  const int32_t * b = t->blocks;
  const Py_ssize_t w = t->block_cols;
  return b[i1 * w + j1] - b[i0 * w + j1] - b[i1 * w + j0] + b[i0 * w + j0] > 0;
}

// One band's count: cells lo..hi of the band whose row (or column) starts at base.
static inline int64_t band_count(
  const Tables * t, double base, double lo, double hi, double shift_lo, double shift_hi)
{
  return (int64_t)t->table[(Py_ssize_t)(floor_of(hi + shift_hi) + base)] -
         (int64_t)t->table[(Py_ssize_t)(floor_of(lo + shift_lo) + base)];
}

// Blocked cells one segment touches (cell units, inside the map): the band walk, and for
// segments of CHUNK_BANDS bands or more the exact skipping of chunks whose bounding box
// holds no blocked cell.  With ``any`` set it returns as soon as the count is positive (a
// yes/no collision test: string pulling, the final re-check), a count no longer exact.
static inline int64_t segment(
  const Tables * t, double u0, double v0, double u1, double v1, int any)
{
  const double du = u1 - u0, dv = v1 - v0;
  const int row_mode = fabs(dv) <= fabs(du);
  double band0, band1, along0, along1, ratio0, ratio1, offset;
  if (row_mode) {
    band0 = v0; band1 = v1; along0 = u0; along1 = u1; ratio0 = du; ratio1 = dv; offset = 0.0;
  } else {
    band0 = u0; band1 = u1; along0 = v0; along1 = v1; ratio0 = dv; ratio1 = du;
    offset = t->col_offset;
  }
  const double b0 = min_of(band0, band1);
  const double b1 = max_of(band0, band1);
  const double a0 = band1 < band0 ? along1 : along0;
  const double db = b1 - b0;
  const double band_lo = floor_of(b0 + (-EPS));
  const Py_ssize_t bands = (Py_ssize_t)(floor_of(b1 + EPS) - band_lo) + 1;
  const int flat = db < EPS;
  const double slope = ratio0 / (flat ? 1.0 : ratio1);
  const double low = min_of(along0, along1), high = max_of(along0, along1);
  const double shift_lo = 1.0 - EPS + t->stride;
  const double shift_hi = 2.0 + EPS + t->stride;
  double line = band_lo;
  double prev = min_of(max_of(line - b0, 0.0), db) * slope + a0;
  int64_t total = 0;
  if (bands < CHUNK_BANDS) {
    for (Py_ssize_t k = 0; k < bands; ++k) {
      const double following = line + 1.0;
      const double value = min_of(max_of(following - b0, 0.0), db) * slope + a0;
      const double lo = flat ? low : min_of(prev, value);
      const double hi = flat ? high : max_of(prev, value);
      total += band_count(t, line * t->stride + offset, lo, hi, shift_lo, shift_hi);
      if (any && total) {
        return total;
      }
      prev = value;
      line = following;
    }
    return total;
  }
  if (!box_blocked(t, band_lo, band_lo + (double)(bands - 1), floor_of(low - EPS),
    floor_of(high + EPS), row_mode))
  {
    return 0;
  }
  Py_ssize_t done = 0;
  while (done < bands) {
    const Py_ssize_t count = bands - done < CHUNK_BANDS ? bands - done : CHUNK_BANDS;
    done += count;
    const double end = line + (double)count;
    const double last = min_of(max_of(end - b0, 0.0), db) * slope + a0;
    double lo = flat ? low : min_of(prev, last);
    double hi = flat ? high : max_of(prev, last);
    if (!box_blocked(t, line, end - 1.0, floor_of(lo - EPS), floor_of(hi + EPS), row_mode)) {
      line = end;
      prev = last;
      continue;
    }
    Py_ssize_t inner_done = 0;
    while (inner_done < count) {
      const Py_ssize_t step = count - inner_done < INNER_BANDS ? count - inner_done : INNER_BANDS;
      inner_done += step;
      const double stop = line + (double)step;
      const double stop_value = min_of(max_of(stop - b0, 0.0), db) * slope + a0;
      lo = flat ? low : min_of(prev, stop_value);
      hi = flat ? high : max_of(prev, stop_value);
      if (!box_blocked(t, line, stop - 1.0, floor_of(lo - EPS), floor_of(hi + EPS), row_mode)) {
        line = stop;
        prev = stop_value;
        continue;
      }
      for (Py_ssize_t k = 0; k < step; ++k) {
        const double following = line + 1.0;
        const double value = min_of(max_of(following - b0, 0.0), db) * slope + a0;
        lo = flat ? low : min_of(prev, value);
        hi = flat ? high : max_of(prev, value);
        total += band_count(t, line * t->stride + offset, lo, hi, shift_lo, shift_hi);
        prev = value;
        line = following;
      }
      if (any && total) {
        return total;
      }
    }
  }
  return total;
}

// ---- argument handling -------------------------------------------------------------

// Fill a Tables from the (table, blocks) buffers; 0 with a Python error on a bad layout.
static int tables_from(Tables * t, Py_buffer * table, Py_buffer * blocks, double stride,
  double col_offset)
{
  if (blocks->shape[0] < 2 || blocks->shape[1] < 2 || stride < 1.0 || col_offset < 0.0) {
    PyErr_SetString(PyExc_ValueError, "malformed collision tables");
    return 0;
  }
  t->table = (const int16_t *)table->buf;
  t->blocks = (const int32_t *)blocks->buf;
  t->block_rows = blocks->shape[0];
  t->block_cols = blocks->shape[1];
  t->stride = stride;
  t->col_offset = col_offset;
  return 1;
}

// Whether a cell-unit point lies inside [0, width] x [0, height] (NaN does not): the
// tables are only read in bounds for such points.
static inline int inside(double u, double v, double width, double height)
{
  return u >= 0.0 && u <= width && v >= 0.0 && v <= height;
}

// ---- batches shared over threads ---------------------------------------------------

// One thread's share of a batch: items first, first + step, ... < count (interleaved, since
// a population is ordered, seeded agents first).  Every batch struct starts with one.
typedef struct {
  Py_ssize_t first;
  Py_ssize_t step;
  Py_ssize_t count;
} Share;

// Run ``worker`` over a batch of ``count`` items (a struct of ``size`` bytes starting with a
// Share), split over up to MAX_THREADS threads (the CPUs online) when the map is large
// enough for an item to cost more than a thread's start (PARALLEL_MIN_CELLS: a 4000 x 4000
// map's paths cost ~10 us each, the paper map's ~1 us).  Every item is computed alone, so
// the split changes no result; a thread that cannot be started leaves its share to this
// one.
static void run_shared(void * (*worker)(void *), void * batch, size_t size,
  Py_ssize_t count, const Tables * t)
{
  const long cpus = sysconf(_SC_NPROCESSORS_ONLN);
  Py_ssize_t threads = cpus < 1 ? 1 : cpus > MAX_THREADS ? MAX_THREADS : cpus;
  if (t->width * t->height < PARALLEL_MIN_CELLS || count < 2 * threads) {
    threads = 1;
  }
  unsigned char * parts = threads > 1 ? malloc(size * (size_t)threads) : NULL;
  if (!parts) {  // one thread, or no memory for the shares: run it all here
    Share * whole = (Share *)batch;
    whole->first = 0;
    whole->step = 1;
    whole->count = count;
    worker(whole);
    return;
  }
  pthread_t ids[MAX_THREADS];
  int started[MAX_THREADS] = {0};
  for (Py_ssize_t k = 0; k < threads; ++k) {
    memcpy(parts + size * (size_t)k, batch, size);
    Share * share = (Share *)(parts + size * (size_t)k);
    share->first = k;
    share->step = threads;
    share->count = count;
    if (k > 0) {
      started[k] = pthread_create(&ids[k], NULL, worker, share) == 0;
    }
  }
  worker(parts);
  for (Py_ssize_t k = 1; k < threads; ++k) {
    if (started[k]) {
      pthread_join(ids[k], NULL);
    } else {
      worker(parts + size * (size_t)k);
    }
  }
  free(parts);
}

// Cell-unit coordinate of a world one, clipped onto [0, size] when off the map (NaN -> 0),
// as collision._to_cells computes it.
static inline double to_cell(double x, double origin, double resolution, double size)
{
  const double u = (x - origin) / resolution;
  if (u >= 0.0 && u <= size) {
    return u;
  }
  return isnan(u) ? 0.0 : min_of(max_of(u, 0.0), size);
}

typedef struct {
  Share share;
  const Tables * t;
  const double * frame;  // origin_x, origin_y, resolution, xmin, xmax, ymin, ymax
  const double * p0;  // (n, 2) world metres
  const double * p1;
  int64_t * counts;
  int any;
} SegmentBatch;

// Each segment as collision.segment_obstacle_counts does it in numpy: end points to cell
// units, clipped onto the map, the walk, and one extra contact for an end point outside the
// closed world extent (Grid.contains).
static void * segments_worker(void * arg)
{
  const SegmentBatch * b = (const SegmentBatch *)arg;
  const double * f = b->frame;
  const double width = b->t->width, height = b->t->height;
  for (Py_ssize_t s = b->share.first; s < b->share.count; s += b->share.step) {
    const double x0 = b->p0[2 * s], y0 = b->p0[2 * s + 1];
    const double x1 = b->p1[2 * s], y1 = b->p1[2 * s + 1];
    const int outside = !(x0 >= f[3] && x0 <= f[4] && y0 >= f[5] && y0 <= f[6] &&
      x1 >= f[3] && x1 <= f[4] && y1 >= f[5] && y1 <= f[6]);
    b->counts[s] = segment(b->t, to_cell(x0, f[0], f[2], width),
      to_cell(y0, f[1], f[2], height), to_cell(x1, f[0], f[2], width),
      to_cell(y1, f[1], f[2], height), b->any) + outside;
  }
  return NULL;
}

typedef struct {
  Share share;
  const Tables * t;
  const double * interior;  // (n, dim)
  const double * start;
  const double * goal;
  double * lengths;
  int64_t * counts;
  Py_ssize_t dim;
} PathBatch;

static void * paths_worker(void * arg)
{
  const PathBatch * b = (const PathBatch *)arg;
  const Py_ssize_t points = b->dim / 2;
  const double width = b->t->width, height = b->t->height;
  for (Py_ssize_t i = b->share.first; i < b->share.count; i += b->share.step) {
    double pu = b->start[0], pv = b->start[1], length = 0.0;
    int64_t total = 0;
    int outside = 0;
    for (Py_ssize_t j = 0; j <= points; ++j) {
      double qu, qv;
      if (j < points) {
        qu = b->interior[i * b->dim + 2 * j];
        qv = b->interior[i * b->dim + 2 * j + 1];
        if (!inside(qu, qv, width, height)) {
          outside = 1;
          qu = isnan(qu) ? 0.0 : min_of(max_of(qu, 0.0), width);
          qv = isnan(qv) ? 0.0 : min_of(max_of(qv, 0.0), height);
        }
      } else {
        qu = b->goal[0];
        qv = b->goal[1];
      }
      length += length_of(qu - pu, qv - pv);
      total += segment(b->t, pu, pv, qu, qv, 0);
      pu = qu;
      pv = qv;
    }
    b->lengths[i] = length;
    b->counts[i] = total + outside;
  }
  return NULL;
}

PyDoc_STRVAR(world_segment_counts_doc,
  "world_segment_counts(table, blocks, stride, col_offset, width, height, frame, p0, p1,"
  " out, any)\n\n"
  "Write the blocked-cell count (nO) of each segment ``p0[s] -> p1[s]`` ((S, 2) float64,\n"
  "world metres) into ``out`` (int64, S); with ``any`` true a walk stops at its first\n"
  "blocked cell (out > 0 exactly when it collides, the count a lower bound).  ``frame`` is\n"
  "(origin_x, origin_y, resolution, xmin, xmax, ymin, ymax).  As\n"
  "collision.segment_obstacle_counts does it in numpy: cell units u = (x - origin_x) /\n"
  "resolution, an end point off the map (or not finite) clipped onto it, and a segment with\n"
  "an end point outside the closed world extent counted one extra contact.");

static PyObject * world_segment_counts(PyObject * self, PyObject * args)
{
  (void)self;
  PyObject *table_obj, *blocks_obj, *frame_obj, *p0_obj, *p1_obj, *out_obj;
  double stride, col_offset, width, height;
  int any;
  if (!PyArg_ParseTuple(args, "OOddddOOOOp", &table_obj, &blocks_obj, &stride, &col_offset,
    &width, &height, &frame_obj, &p0_obj, &p1_obj, &out_obj, &any))
  {
    return NULL;
  }
  Py_buffer table, blocks, frame, p0, p1, out;
  PyObject * result = NULL;
  if (!get_buffer(table_obj, &table, "table", "h", 2, 1, 0)) {
    return NULL;
  }
  if (!get_buffer(blocks_obj, &blocks, "blocks", "i", 4, 2, 0)) {
    goto release_table;
  }
  if (!get_buffer(frame_obj, &frame, "frame", "d", 8, 1, 0)) {
    goto release_blocks;
  }
  if (!get_buffer(p0_obj, &p0, "p0", "d", 8, 2, 0)) {
    goto release_frame;
  }
  if (!get_buffer(p1_obj, &p1, "p1", "d", 8, 2, 0)) {
    goto release_p0;
  }
  if (!get_buffer(out_obj, &out, "out", "ql", 8, 1, 1)) {
    goto release_p1;
  }
  Tables t;
  const Py_ssize_t n = p0.shape[0];
  if (frame.shape[0] != 7 || p0.shape[1] != 2 || p1.shape[0] != n || p1.shape[1] != 2 ||
    out.shape[0] != n)
  {
    PyErr_SetString(PyExc_ValueError, "frame must be (7,), p0 and p1 (S, 2), out (S,)");
    goto release_out;
  }
  if (!tables_from(&t, &table, &blocks, stride, col_offset)) {
    goto release_out;
  }
  t.width = width;
  t.height = height;
  SegmentBatch batch = {{0, 1, n}, &t, (const double *)frame.buf, (const double *)p0.buf,
    (const double *)p1.buf, (int64_t *)out.buf, any};
  Py_BEGIN_ALLOW_THREADS
  run_shared(segments_worker, &batch, sizeof batch, n, &t);
  Py_END_ALLOW_THREADS
  result = Py_NewRef(Py_None);
release_out:
  PyBuffer_Release(&out);
release_p1:
  PyBuffer_Release(&p1);
release_p0:
  PyBuffer_Release(&p0);
release_frame:
  PyBuffer_Release(&frame);
release_blocks:
  PyBuffer_Release(&blocks);
release_table:
  PyBuffer_Release(&table);
  return result;
}

PyDoc_STRVAR(path_counts_doc,
  "path_counts(table, blocks, stride, col_offset, interior, start, goal, limits, lengths,"
  " out)\n\n"
  "For each row of ``interior`` ((n, 2k) cell units, x y x y ...), the path start ->\n"
  "interior points -> goal: its length (cells) into ``lengths`` and its nO into ``out``\n"
  "(an interior point off the map, or NaN, is clipped onto it and adds one contact).\n"
  "``limits`` is (width, height); start and goal must lie inside (ValueError otherwise).");

static PyObject * path_counts(PyObject * self, PyObject * args)
{
  (void)self;
  PyObject *table_obj, *blocks_obj, *interior_obj, *start_obj, *goal_obj, *limits_obj;
  PyObject *lengths_obj, *out_obj;
  double stride, col_offset;
  if (!PyArg_ParseTuple(args, "OOddOOOOOO", &table_obj, &blocks_obj, &stride, &col_offset,
    &interior_obj, &start_obj, &goal_obj, &limits_obj, &lengths_obj, &out_obj))
  {
    return NULL;
  }
  Py_buffer table, blocks, interior, start, goal, limits, lengths, out;
  PyObject * result = NULL;
  if (!get_buffer(table_obj, &table, "table", "h", 2, 1, 0)) {
    return NULL;
  }
  if (!get_buffer(blocks_obj, &blocks, "blocks", "i", 4, 2, 0)) {
    goto release_table;
  }
  if (!get_buffer(interior_obj, &interior, "interior", "d", 8, 2, 0)) {
    goto release_blocks;
  }
  if (!get_buffer(start_obj, &start, "start", "d", 8, 1, 0)) {
    goto release_interior;
  }
  if (!get_buffer(goal_obj, &goal, "goal", "d", 8, 1, 0)) {
    goto release_start;
  }
  if (!get_buffer(limits_obj, &limits, "limits", "d", 8, 1, 0)) {
    goto release_goal;
  }
  if (!get_buffer(lengths_obj, &lengths, "lengths", "d", 8, 1, 1)) {
    goto release_limits;
  }
  if (!get_buffer(out_obj, &out, "out", "ql", 8, 1, 1)) {
    goto release_lengths;
  }
  Tables t;
  const Py_ssize_t n = interior.shape[0], dim = interior.shape[1];
  if (dim % 2 || start.shape[0] != 2 || goal.shape[0] != 2 || limits.shape[0] != 2 ||
    lengths.shape[0] != n || out.shape[0] != n)
  {
    PyErr_SetString(PyExc_ValueError,
      "interior must be (n, 2k), start, goal and limits (2,), lengths and out (n,)");
    goto release_out;
  }
  if (!tables_from(&t, &table, &blocks, stride, col_offset)) {
    goto release_out;
  }
  const double * q = (const double *)interior.buf;
  const double * s = (const double *)start.buf;
  const double * g = (const double *)goal.buf;
  const double width = ((const double *)limits.buf)[0];
  const double height = ((const double *)limits.buf)[1];
  t.width = width;
  t.height = height;
  if (!inside(s[0], s[1], width, height) || !inside(g[0], g[1], width, height)) {
    PyErr_SetString(PyExc_ValueError, "start or goal outside the map (or not finite)");
    goto release_out;
  }
  PathBatch batch = {{0, 1, n}, &t, q, s, g, (double *)lengths.buf, (int64_t *)out.buf, dim};
  Py_BEGIN_ALLOW_THREADS
  run_shared(paths_worker, &batch, sizeof batch, n, &t);
  Py_END_ALLOW_THREADS
  result = Py_NewRef(Py_None);
release_out:
  PyBuffer_Release(&out);
release_lengths:
  PyBuffer_Release(&lengths);
release_limits:
  PyBuffer_Release(&limits);
release_goal:
  PyBuffer_Release(&goal);
release_start:
  PyBuffer_Release(&start);
release_interior:
  PyBuffer_Release(&interior);
release_blocks:
  PyBuffer_Release(&blocks);
release_table:
  PyBuffer_Release(&table);
  return result;
}

static PyMethodDef methods[] = {
  {"path_counts", path_counts, METH_VARARGS, path_counts_doc},
  {"world_segment_counts", world_segment_counts, METH_VARARGS, world_segment_counts_doc},
  {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
  PyModuleDef_HEAD_INIT, "_collision",
  "Compiled band walk of igwo_planner.collision (see _collision.c).", -1, methods,
  NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__collision(void)
{
  PyObject * m = PyModule_Create(&module);
  if (m && (PyModule_AddIntConstant(m, "CHUNK_BANDS", CHUNK_BANDS) < 0 ||
    PyModule_AddIntConstant(m, "INNER_BANDS", INNER_BANDS) < 0 ||
    PyModule_AddIntConstant(m, "BLOCK_SHIFT", BLOCK_SHIFT) < 0))
  {
    Py_DECREF(m);
    return NULL;
  }
  return m;
}
