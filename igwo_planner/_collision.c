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
#define PARALLEL_MIN_SEGMENTS 256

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
// holds no blocked cell.  The walk returns as soon as the count exceeds ``budget`` (0: a
// yes/no collision test, as string pulling and the final re-check ask; NO_BUDGET: the
// exact count), with a count that is then only known to exceed it.
#define NO_BUDGET INT64_MAX

static inline int64_t segment(
  const Tables * t, double u0, double v0, double u1, double v1, int64_t budget)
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
      if (total > budget) {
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
      if (total > budget) {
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
// map's paths cost ~10 us each, the paper map's ~1 us) and the batch has at least
// ``min_count`` items (a thread's start and join cost about as much as a few dozen
// segments, the typical batch of string pulling).  Every item is computed alone, so the
// split changes no result; a thread that cannot be started leaves its share to this one.
static void run_shared(void * (*worker)(void *), void * batch, size_t size,
  Py_ssize_t count, Py_ssize_t min_count, const Tables * t)
{
  const long cpus = sysconf(_SC_NPROCESSORS_ONLN);
  Py_ssize_t threads = cpus < 1 ? 1 : cpus > MAX_THREADS ? MAX_THREADS : cpus;
  if (t->width * t->height < PARALLEL_MIN_CELLS || count < 2 * threads || count < min_count) {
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

// One world segment as collision.segment_obstacle_counts does it in numpy: end points to
// cell units, clipped onto the map, the walk, and one extra contact for an end point outside
// the closed world extent (Grid.contains).  ``f`` is the frame of world_segment_counts.
static inline int64_t world_segment(
  const Tables * t, const double * f, const double * p0, const double * p1, int64_t budget)
{
  const double x0 = p0[0], y0 = p0[1], x1 = p1[0], y1 = p1[1];
  const int outside = !(x0 >= f[3] && x0 <= f[4] && y0 >= f[5] && y0 <= f[6] &&
    x1 >= f[3] && x1 <= f[4] && y1 >= f[5] && y1 <= f[6]);
  return segment(t, to_cell(x0, f[0], f[2], t->width), to_cell(y0, f[1], f[2], t->height),
    to_cell(x1, f[0], f[2], t->width), to_cell(y1, f[1], f[2], t->height), budget) +
    outside;
}

static void * segments_worker(void * arg)
{
  const SegmentBatch * b = (const SegmentBatch *)arg;
  for (Py_ssize_t s = b->share.first; s < b->share.count; s += b->share.step) {
    b->counts[s] = world_segment(b->t, b->frame, b->p0 + 2 * s, b->p1 + 2 * s,
      b->any ? 0 : NO_BUDGET);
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
  const double * limits;  // NULL, or per path: no more walking once the count exceeds
  double limit_per_cell;   // limits[i] - limit_per_cell * the path's length (cells)
  Py_ssize_t dim;
} PathBatch;

// The count limit of a path: floor(base - per_cell * length) within [0, COUNT_LIMIT_MAX],
// in the same double arithmetic as collision.count_limits (its Python twin).
#define COUNT_LIMIT_MAX 4611686018427387904.0

static inline int64_t count_limit(double base, double per_cell, double length)
{
  const double cap = base - per_cell * length;
  return cap <= 0.0 ? 0 : cap >= COUNT_LIMIT_MAX ? (int64_t)COUNT_LIMIT_MAX :
         (int64_t)floor_of(cap);
}

// The point j of path i (cell units) as the walk takes it: interior points clipped onto
// the map (NaN -> 0), ``*outside`` set for one that was off it; j == points: the goal.
static inline void path_point(const PathBatch * b, Py_ssize_t i, Py_ssize_t j,
  Py_ssize_t points, double * u, double * v, int * outside)
{
  if (j == points) {
    *u = b->goal[0];
    *v = b->goal[1];
    return;
  }
  const double width = b->t->width, height = b->t->height;
  double qu = b->interior[i * b->dim + 2 * j], qv = b->interior[i * b->dim + 2 * j + 1];
  if (!inside(qu, qv, width, height)) {
    *outside = 1;
    qu = isnan(qu) ? 0.0 : min_of(max_of(qu, 0.0), width);
    qv = isnan(qv) ? 0.0 : min_of(max_of(qv, 0.0), height);
  }
  *u = qu;
  *v = qv;
}

static void * paths_worker(void * arg)
{
  const PathBatch * b = (const PathBatch *)arg;
  const Py_ssize_t points = b->dim / 2;
  for (Py_ssize_t i = b->share.first; i < b->share.count; i += b->share.step) {
    double pu = b->start[0], pv = b->start[1], length = 0.0, qu, qv;
    int outside = 0;
    for (Py_ssize_t j = 0; j <= points; ++j) {  // the length first: the limit needs it
      path_point(b, i, j, points, &qu, &qv, &outside);
      length += length_of(qu - pu, qv - pv);
      pu = qu;
      pv = qv;
    }
    const int64_t limit = b->limits ?
      count_limit(b->limits[i], b->limit_per_cell, length) : NO_BUDGET;
    int64_t total = 0;
    pu = b->start[0];
    pv = b->start[1];
    for (Py_ssize_t j = 0; j <= points && total <= limit; ++j) {
      path_point(b, i, j, points, &qu, &qv, &outside);
      total += segment(b->t, pu, pv, qu, qv, limit - total);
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
  const BufferSpec specs[] = {
    {table_obj, &table, "table", "h", 2, 1, 0},
    {blocks_obj, &blocks, "blocks", "i", 4, 2, 0},
    {frame_obj, &frame, "frame", "d", 8, 1, 0},
    {p0_obj, &p0, "p0", "d", 8, 2, 0},
    {p1_obj, &p1, "p1", "d", 8, 2, 0},
    {out_obj, &out, "out", "ql", 8, 1, 1},
  };
  if (!get_buffers(specs, ARRAY_LEN(specs))) {
    return NULL;
  }
  Tables t;
  const Py_ssize_t n = p0.shape[0];
  if (frame.shape[0] != 7 || p0.shape[1] != 2 || p1.shape[0] != n || p1.shape[1] != 2 ||
    out.shape[0] != n)
  {
    PyErr_SetString(PyExc_ValueError, "frame must be (7,), p0 and p1 (S, 2), out (S,)");
    goto release;
  }
  if (!tables_from(&t, &table, &blocks, stride, col_offset)) {
    goto release;
  }
  t.width = width;
  t.height = height;
  SegmentBatch batch = {{0, 1, n}, &t, (const double *)frame.buf, (const double *)p0.buf,
    (const double *)p1.buf, (int64_t *)out.buf, any};
  Py_BEGIN_ALLOW_THREADS
  run_shared(segments_worker, &batch, sizeof batch, n, PARALLEL_MIN_SEGMENTS, &t);
  Py_END_ALLOW_THREADS
  result = Py_NewRef(Py_None);
release:
  release_buffers(specs, ARRAY_LEN(specs));
  return result;
}

PyDoc_STRVAR(path_counts_doc,
  "path_counts(table, blocks, stride, col_offset, interior, start, goal, limits, lengths,"
  " out)\n\n"
  "For each row of ``interior`` ((n, 2k) cell units, x y x y ...), the path start ->\n"
  "interior points -> goal: its length (cells) into ``lengths`` and its nO into ``out``\n"
  "(an interior point off the map, or NaN, is clipped onto it and adds one contact).\n"
  "``limits`` is (width, height); start and goal must lie inside (ValueError otherwise).\n"
  "With ``count_limits`` (float64, n, not NaN) and ``limit_per_cell``, the walk of row i\n"
  "stops once its count exceeds floor(count_limits[i] - limit_per_cell * its length), at\n"
  "least 0: ``out[i]`` is then a count above that limit, not nO (the length stays exact).");

static PyObject * path_counts(PyObject * self, PyObject * args)
{
  (void)self;
  PyObject *table_obj, *blocks_obj, *interior_obj, *start_obj, *goal_obj, *limits_obj;
  PyObject *lengths_obj, *out_obj, *count_limits_obj = Py_None;
  double stride, col_offset, limit_per_cell = 0.0;
  if (!PyArg_ParseTuple(args, "OOddOOOOOO|Od", &table_obj, &blocks_obj, &stride, &col_offset,
    &interior_obj, &start_obj, &goal_obj, &limits_obj, &lengths_obj, &out_obj,
    &count_limits_obj, &limit_per_cell))
  {
    return NULL;
  }
  Py_buffer table, blocks, interior, start, goal, limits, lengths, out, count_limits;
  const int limited = count_limits_obj != Py_None;
  PyObject * result = NULL;
  const BufferSpec specs[] = {
    {table_obj, &table, "table", "h", 2, 1, 0},
    {blocks_obj, &blocks, "blocks", "i", 4, 2, 0},
    {interior_obj, &interior, "interior", "d", 8, 2, 0},
    {start_obj, &start, "start", "d", 8, 1, 0},
    {goal_obj, &goal, "goal", "d", 8, 1, 0},
    {limits_obj, &limits, "limits", "d", 8, 1, 0},
    {lengths_obj, &lengths, "lengths", "d", 8, 1, 1},
    {out_obj, &out, "out", "ql", 8, 1, 1},
    {limited ? count_limits_obj : NULL, &count_limits, "count_limits", "d", 8, 1, 0},
  };
  if (!get_buffers(specs, ARRAY_LEN(specs))) {
    return NULL;
  }
  Tables t;
  const Py_ssize_t n = interior.shape[0], dim = interior.shape[1];
  if (dim % 2 || start.shape[0] != 2 || goal.shape[0] != 2 || limits.shape[0] != 2 ||
    lengths.shape[0] != n || out.shape[0] != n || (limited && count_limits.shape[0] != n))
  {
    PyErr_SetString(PyExc_ValueError, "interior must be (n, 2k), start, goal and limits "
      "(2,), lengths, out and count_limits (n,)");
    goto release;
  }
  const double * caps = limited ? (const double *)count_limits.buf : NULL;
  for (Py_ssize_t i = 0; caps && i < n; ++i) {
    if (isnan(caps[i])) {
      PyErr_SetString(PyExc_ValueError, "count_limits must not be NaN");
      goto release;
    }
  }
  if (isnan(limit_per_cell)) {
    PyErr_SetString(PyExc_ValueError, "limit_per_cell must not be NaN");
    goto release;
  }
  if (!tables_from(&t, &table, &blocks, stride, col_offset)) {
    goto release;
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
    goto release;
  }
  PathBatch batch = {{0, 1, n}, &t, q, s, g, (double *)lengths.buf, (int64_t *)out.buf, caps,
    limit_per_cell, dim};
  Py_BEGIN_ALLOW_THREADS
  run_shared(paths_worker, &batch, sizeof batch, n, 0, &t);
  Py_END_ALLOW_THREADS
  result = Py_NewRef(Py_None);
release:
  release_buffers(specs, ARRAY_LEN(specs));
  return result;
}

PyDoc_STRVAR(first_free_detours_doc,
  "first_free_detours(table, blocks, stride, col_offset, width, height, frame, a, b, via,"
  " order, out)\n\n"
  "For each row i of ``order`` ((k, c) int64, candidate numbers 0..c-1 in the order to try"
  "\n"
  "them), write into ``out[i]`` (int64, k) the first candidate j whose detour a[i] ->\n"
  "via[i * c + j] <- b[i] ((k, 2), (k * c, 2) float64, world metres) is collision-free\n"
  "(the segments a -> via and b -> via as segment_obstacle_counts sees them), or -1.  A walk stops\n"
  "at its first blocked cell and the candidates after the first free one are not walked:\n"
  "the answer of testing all of them and taking the first free in that order.");

static PyObject * first_free_detours(PyObject * self, PyObject * args)
{
  (void)self;
  PyObject *table_obj, *blocks_obj, *frame_obj, *a_obj, *b_obj, *via_obj, *order_obj;
  PyObject *out_obj;
  double stride, col_offset, width, height;
  if (!PyArg_ParseTuple(args, "OOddddOOOOOO", &table_obj, &blocks_obj, &stride, &col_offset,
    &width, &height, &frame_obj, &a_obj, &b_obj, &via_obj, &order_obj, &out_obj))
  {
    return NULL;
  }
  Py_buffer table, blocks, frame, a, b, via, order, out;
  PyObject * result = NULL;
  const BufferSpec specs[] = {
    {table_obj, &table, "table", "h", 2, 1, 0},
    {blocks_obj, &blocks, "blocks", "i", 4, 2, 0},
    {frame_obj, &frame, "frame", "d", 8, 1, 0},
    {a_obj, &a, "a", "d", 8, 2, 0},
    {b_obj, &b, "b", "d", 8, 2, 0},
    {via_obj, &via, "via", "d", 8, 2, 0},
    {order_obj, &order, "order", "ql", 8, 2, 0},
    {out_obj, &out, "out", "ql", 8, 1, 1},
  };
  if (!get_buffers(specs, ARRAY_LEN(specs))) {
    return NULL;
  }
  Tables t;
  const Py_ssize_t k = order.shape[0], c = order.shape[1];
  if (frame.shape[0] != 7 || a.shape[0] != k || a.shape[1] != 2 || b.shape[0] != k ||
    b.shape[1] != 2 || via.shape[0] != k * c || via.shape[1] != 2 || out.shape[0] != k)
  {
    PyErr_SetString(PyExc_ValueError,
      "frame must be (7,), a and b (k, 2), via (k * c, 2), order (k, c), out (k,)");
    goto release;
  }
  if (!tables_from(&t, &table, &blocks, stride, col_offset)) {
    goto release;
  }
  t.width = width;
  t.height = height;
  const int64_t * rank = (const int64_t *)order.buf;
  for (Py_ssize_t i = 0; i < k * c; ++i) {
    if (rank[i] < 0 || rank[i] >= c) {
      PyErr_SetString(PyExc_ValueError, "order holds a candidate number outside 0..c-1");
      goto release;
    }
  }
  const double * f = (const double *)frame.buf;
  const double * pa = (const double *)a.buf;
  const double * pb = (const double *)b.buf;
  const double * pv = (const double *)via.buf;
  int64_t * found = (int64_t *)out.buf;
  Py_BEGIN_ALLOW_THREADS
  for (Py_ssize_t i = 0; i < k; ++i) {
    found[i] = -1;
    for (Py_ssize_t j = 0; j < c; ++j) {
      const double * v = pv + 2 * (i * c + rank[i * c + j]);
      if (!world_segment(&t, f, pa + 2 * i, v, 0) && !world_segment(&t, f, pb + 2 * i, v, 0)) {
        found[i] = rank[i * c + j];
        break;
      }
    }
  }
  Py_END_ALLOW_THREADS
  result = Py_NewRef(Py_None);
release:
  release_buffers(specs, ARRAY_LEN(specs));
  return result;
}

PyDoc_STRVAR(last_free_doc,
  "last_free(table, blocks, stride, col_offset, width, height, frame, origin, targets)\n\n"
  "Return the largest s for which the segment origin -> targets[s] ((2,), (S, 2) float64,\n"
  "world metres) is collision-free (as segment_obstacle_counts sees it), or -1.  Targets\n"
  "are walked from the last one down and the walk stops at the first free one.");

static PyObject * last_free(PyObject * self, PyObject * args)
{
  (void)self;
  PyObject *table_obj, *blocks_obj, *frame_obj, *origin_obj, *targets_obj;
  double stride, col_offset, width, height;
  if (!PyArg_ParseTuple(args, "OOddddOOO", &table_obj, &blocks_obj, &stride, &col_offset,
    &width, &height, &frame_obj, &origin_obj, &targets_obj))
  {
    return NULL;
  }
  Py_buffer table, blocks, frame, origin, targets;
  PyObject * result = NULL;
  const BufferSpec specs[] = {
    {table_obj, &table, "table", "h", 2, 1, 0},
    {blocks_obj, &blocks, "blocks", "i", 4, 2, 0},
    {frame_obj, &frame, "frame", "d", 8, 1, 0},
    {origin_obj, &origin, "origin", "d", 8, 1, 0},
    {targets_obj, &targets, "targets", "d", 8, 2, 0},
  };
  if (!get_buffers(specs, ARRAY_LEN(specs))) {
    return NULL;
  }
  Tables t;
  if (frame.shape[0] != 7 || origin.shape[0] != 2 || targets.shape[1] != 2) {
    PyErr_SetString(PyExc_ValueError, "frame must be (7,), origin (2,), targets (S, 2)");
    goto release;
  }
  if (!tables_from(&t, &table, &blocks, stride, col_offset)) {
    goto release;
  }
  t.width = width;
  t.height = height;
  const double * f = (const double *)frame.buf;
  const double * p = (const double *)origin.buf;
  const double * q = (const double *)targets.buf;
  Py_ssize_t last = targets.shape[0] - 1;
  Py_BEGIN_ALLOW_THREADS
  while (last >= 0 && world_segment(&t, f, p, q + 2 * last, 0)) {
    --last;
  }
  Py_END_ALLOW_THREADS
  result = PyLong_FromSsize_t(last);
release:
  release_buffers(specs, ARRAY_LEN(specs));
  return result;
}

static PyMethodDef methods[] = {
  {"first_free_detours", first_free_detours, METH_VARARGS, first_free_detours_doc},
  {"last_free", last_free, METH_VARARGS, last_free_doc},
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
