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
 * igwo_planner._band_chords: whether chords keep clear of their band's boundary, by a walk
 * over the cells of band_chords.BoundaryIndex's grid.
 *
 * The predicate per (chord, boundary segment) is band_chords.near_numpy's, operation for
 * operation (built without FP contraction, setup.py: -ffp-contract=off), so the answers
 * equal those of the numpy reference band_chords.clear_numpy, which tests every segment of
 * the problem; the grid only skips segments that cannot be near (each is listed in every
 * cell its eps-thickened supercover touches, and a chord walks its own, thickened alike).
 * See band_chords.py for the method and why it is conservative.  Arrays come in through
 * the buffer protocol (no numpy headers), the result goes into a caller-allocated bool
 * array, and the GIL is released while the loop runs.
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include "_buffers.h"
#include <math.h>
#include <stdint.h>

// Chords whose rise is at most this many cells take their whole x-range in every row they
// touch (as band_chords._cells_touched does): no division by a vanishing rise.
#define FLAT_RISE 1e-9

static inline double min_of(double a, double b) {return b < a ? b : a;}

static inline double max_of(double a, double b) {return b > a ? b : a;}

static inline double clamp_of(double x, double lo, double hi) {return min_of(max_of(x, lo), hi);}

// Squared distance from p to the segment u -> v: band_chords._distance2.
static inline double distance2(
  double px, double py, double ux, double uy, double vx, double vy)
{
  const double ex = vx - ux, ey = vy - uy;
  const double wx = px - ux, wy = py - uy;
  const double length2 = ex * ex + ey * ey;
  double t = length2 > 0.0 ? (wx * ex + wy * ey) / length2 : 0.0;
  t = min_of(max_of(t, 0.0), 1.0);
  const double rx = wx - t * ex, ry = wy - t * ey;
  return rx * rx + ry * ry;
}

// Twice the signed area of the triangle a, b, p: band_chords._orientation.
static inline double orientation(
  double ax, double ay, double bx, double by, double px, double py)
{
  return (bx - ax) * (py - ay) - (by - ay) * (px - ax);
}

static inline int opposite(double first, double second)
{
  return (first > 0.0 && second < 0.0) || (first < 0.0 && second > 0.0);
}

// Whether chord c (x0, y0, x1, y1) comes within eps of segment s or crosses it:
// band_chords.near_numpy.  ``reach`` is the chord's box widened by eps (x0, y0, x1, y1).
static inline int near(const double * c, const double * reach, const double * s, double eps2)
{
  const double ax = c[0], ay = c[1], bx = c[2], by = c[3];
  const double cx = s[0], cy = s[1], dx = s[2], dy = s[3];
  if (max_of(cx, dx) < reach[0] || max_of(cy, dy) < reach[1] || min_of(cx, dx) > reach[2] ||
    min_of(cy, dy) > reach[3])
  {
    return 0;
  }
  if (distance2(cx, cy, ax, ay, bx, by) <= eps2 || distance2(dx, dy, ax, ay, bx, by) <= eps2 ||
    distance2(ax, ay, cx, cy, dx, dy) <= eps2 || distance2(bx, by, cx, cy, dx, dy) <= eps2)
  {
    return 1;
  }
  return opposite(orientation(ax, ay, bx, by, cx, cy), orientation(ax, ay, bx, by, dx, dy)) &&
         opposite(orientation(cx, cy, dx, dy, ax, ay), orientation(cx, cy, dx, dy, bx, by));
}

typedef struct {
  const double * segments;  // (S, 4)
  Py_ssize_t n_segments;
  const double * box;  // (P, 4): x0, y0, x1, y1 of each boundary, widened by eps
  const double * frame;  // (P, 3): grid origin x, y and 1 / cell side
  const int64_t * shape;  // (P, 2): columns, rows
  const int64_t * cell_first;  // (P,)
  const int64_t * cell_start;  // (cells + 1,): each cell's first entry of items
  Py_ssize_t n_cells;
  const int64_t * items;  // segment numbers, cell by cell
  Py_ssize_t n_items;
  double eps;
} Index;

// Whether chord c of problem p keeps clear of its boundary; a cell list that points
// outside the arrays sets *malformed (the answer is then 0).
static int chord_clear(const Index * ix, Py_ssize_t p, const double * c, int * malformed)
{
  const double * box = ix->box + 4 * p;
  for (int end = 0; end < 2; ++end) {
    const double x = c[2 * end], y = c[2 * end + 1];
    if (!(x >= box[0] && x <= box[2] && y >= box[1] && y <= box[3])) {
      return 0;  // outside the boundary's box (or NaN): not in the band
    }
  }
  const double * f = ix->frame + 3 * p;
  const double inverse = f[2];
  const double columns = (double)ix->shape[2 * p], rows = (double)ix->shape[2 * p + 1];
  const int64_t width = ix->shape[2 * p], base = ix->cell_first[p];
  const double u0 = (c[0] - f[0]) * inverse, v0 = (c[1] - f[1]) * inverse;
  const double u1 = (c[2] - f[0]) * inverse, v1 = (c[3] - f[1]) * inverse;
  const double margin = ix->eps * inverse;
  const double eps2 = ix->eps * ix->eps;
  const double reach[4] = {min_of(c[0], c[2]) - ix->eps, min_of(c[1], c[3]) - ix->eps,
    max_of(c[0], c[2]) + ix->eps, max_of(c[1], c[3]) + ix->eps};
  const double v_low = min_of(v0, v1), v_high = max_of(v0, v1);
  const double dv = v1 - v0;
  const int sloped = fabs(dv) > FLAT_RISE;
  const double slope = sloped ? (u1 - u0) / dv : 0.0;
  const int64_t row_low = (int64_t)clamp_of(floor(v_low - margin), 0.0, rows - 1.0);
  const int64_t row_high = (int64_t)clamp_of(floor(v_high + margin), 0.0, rows - 1.0);
  for (int64_t row = row_low; row <= row_high; ++row) {
    double u_low, u_high;
    if (sloped) {
      const double below = clamp_of((double)row - margin, v_low, v_high);
      const double above = clamp_of((double)row + 1.0 + margin, v_low, v_high);
      const double at_below = u0 + (below - v0) * slope;
      const double at_above = u0 + (above - v0) * slope;
      u_low = min_of(at_below, at_above) - margin;
      u_high = max_of(at_below, at_above) + margin;
    } else {
      u_low = min_of(u0, u1) - margin;
      u_high = max_of(u0, u1) + margin;
    }
    const int64_t col_low = (int64_t)clamp_of(floor(u_low), 0.0, columns - 1.0);
    const int64_t col_high = (int64_t)clamp_of(floor(u_high), 0.0, columns - 1.0);
    for (int64_t col = col_low; col <= col_high; ++col) {
      const int64_t cell = base + row * width + col;
      const int64_t first = ix->cell_start[cell], last = ix->cell_start[cell + 1];
      if (first < 0 || last < first || last > ix->n_items) {
        *malformed = 1;
        return 0;
      }
      for (int64_t k = first; k < last; ++k) {
        const int64_t s = ix->items[k];
        if (s < 0 || s >= ix->n_segments) {
          *malformed = 1;
          return 0;
        }
        if (near(c, reach, ix->segments + 4 * s, eps2)) {
          return 0;
        }
      }
    }
  }
  return 1;
}

// Check what the walk indexes with: every problem's grid inside the cell list, a finite
// frame, positive cell sides; 0 with a ValueError otherwise.
static int grids_sound(const Index * ix, Py_ssize_t problems)
{
  for (Py_ssize_t p = 0; p < problems; ++p) {
    const int64_t columns = ix->shape[2 * p], rows = ix->shape[2 * p + 1];
    const int64_t base = ix->cell_first[p];
    const double * f = ix->frame + 3 * p;
    if (columns < 1 || rows < 1 || columns > INT32_MAX || rows > INT32_MAX || base < 0 ||
      base > ix->n_cells || columns * rows > ix->n_cells - base || !isfinite(f[0]) ||
      !isfinite(f[1]) || !isfinite(f[2]) || !(f[2] > 0.0))
    {
      PyErr_Format(PyExc_ValueError, "malformed boundary index (problem %zd's grid)", p);
      return 0;
    }
  }
  return 1;
}

PyDoc_STRVAR(clear_doc,
  "clear(segments, box, frame, shape, cell_first, cell_start, items, problem, chords, eps,"
  " out)\n\n"
  "Write into ``out`` (bool, N) whether each chord ``chords[k]`` ((N, 4) float64: x0, y0,\n"
  "x1, y1) keeps farther than ``eps`` from every boundary segment of problem\n"
  "``problem[k]`` (int64) and has both ends in its ``box``: band_chords.BoundaryIndex's\n"
  "arrays (segments (S, 4), box (P, 4), frame (P, 3) float64; shape (P, 2), cell_first\n"
  "(P,), cell_start (cells + 1,), items int64).  A problem number outside 0..P-1 or a\n"
  "malformed index is a ValueError, a wrong dtype or shape a TypeError.");

static PyObject * clear(PyObject * self, PyObject * args)
{
  (void)self;
  PyObject *segments_obj, *box_obj, *frame_obj, *shape_obj, *cell_first_obj,
    *cell_start_obj, *items_obj, *problem_obj, *chords_obj, *out_obj;
  double eps;
  if (!PyArg_ParseTuple(args, "OOOOOOOOOdO", &segments_obj, &box_obj, &frame_obj,
    &shape_obj, &cell_first_obj, &cell_start_obj, &items_obj, &problem_obj, &chords_obj,
    &eps, &out_obj))
  {
    return NULL;
  }
  Py_buffer segments, box, frame, shape, cell_first, cell_start, items, problem, chords, out;
  PyObject * result = NULL;
  const BufferSpec specs[] = {
    {segments_obj, &segments, "segments", "d", 8, 2, 0},
    {box_obj, &box, "box", "d", 8, 2, 0},
    {frame_obj, &frame, "frame", "d", 8, 2, 0},
    {shape_obj, &shape, "shape", "ql", 8, 2, 0},
    {cell_first_obj, &cell_first, "cell_first", "ql", 8, 1, 0},
    {cell_start_obj, &cell_start, "cell_start", "ql", 8, 1, 0},
    {items_obj, &items, "items", "ql", 8, 1, 0},
    {problem_obj, &problem, "problem", "ql", 8, 1, 0},
    {chords_obj, &chords, "chords", "d", 8, 2, 0},
    {out_obj, &out, "out", "?", 1, 1, 1},
  };
  if (!get_buffers(specs, ARRAY_LEN(specs))) {
    return NULL;
  }
  const Py_ssize_t problems = box.shape[0], n = problem.shape[0];
  if (segments.shape[1] != 4 || box.shape[1] != 4 || frame.shape[0] != problems ||
    frame.shape[1] != 3 || shape.shape[0] != problems || shape.shape[1] != 2 ||
    cell_first.shape[0] != problems || cell_start.shape[0] < 1 || chords.shape[0] != n ||
    chords.shape[1] != 4 || out.shape[0] != n)
  {
    PyErr_SetString(PyExc_ValueError, "segments must be (S, 4), box (P, 4), frame (P, 3), "
      "shape (P, 2), cell_first (P,), chords (N, 4), out and problem (N,)");
    goto release;
  }
  if (!(eps >= 0.0) || !isfinite(eps)) {
    PyErr_SetString(PyExc_ValueError, "eps must be a finite number >= 0");
    goto release;
  }
  const Index ix = {
    (const double *)segments.buf, segments.shape[0], (const double *)box.buf,
    (const double *)frame.buf, (const int64_t *)shape.buf, (const int64_t *)cell_first.buf,
    (const int64_t *)cell_start.buf, cell_start.shape[0] - 1, (const int64_t *)items.buf,
    items.shape[0], eps,
  };
  if (!grids_sound(&ix, problems)) {
    goto release;
  }
  const int64_t * owner = (const int64_t *)problem.buf;
  for (Py_ssize_t k = 0; k < n; ++k) {
    if (owner[k] < 0 || owner[k] >= problems) {
      PyErr_Format(PyExc_ValueError, "problem[%zd] = %lld is not in 0..%zd", k,
        (long long)owner[k], problems - 1);
      goto release;
    }
  }
  const double * ends = (const double *)chords.buf;
  char * answer = (char *)out.buf;
  int malformed = 0;
  Py_BEGIN_ALLOW_THREADS
  for (Py_ssize_t k = 0; k < n && !malformed; ++k) {
    answer[k] = (char)chord_clear(&ix, (Py_ssize_t)owner[k], ends + 4 * k, &malformed);
  }
  Py_END_ALLOW_THREADS
  if (malformed) {
    PyErr_SetString(PyExc_ValueError, "malformed boundary index (a cell list outside it)");
    goto release;
  }
  result = Py_NewRef(Py_None);
release:
  release_buffers(specs, ARRAY_LEN(specs));
  return result;
}

static PyMethodDef methods[] = {
  {"clear", clear, METH_VARARGS, clear_doc},
  {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
  PyModuleDef_HEAD_INIT, "_band_chords",
  "Compiled chord-clear-of-boundary test of igwo_planner.band_chords (see _band_chords.c).",
  -1, methods, NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__band_chords(void)
{
  return PyModule_Create(&module);
}
