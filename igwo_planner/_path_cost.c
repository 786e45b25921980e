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
 * igwo_planner._path_cost: the exact line integral of path_cost.py as compiled loops.
 *
 * For a segment in cell units, the sum over the closed cells it crosses of (length inside
 * the cell) x rate[value of the cell], where ``rate`` is a 256-entry table indexed by the
 * cell's uint8 value (path_cost.rate_table folds the weight and the unknown cost in).  The
 * walk steps from cell to cell at the segment's crossings of the grid lines (a crossing
 * through a corner steps both ways at once, so the two cells that only touch the corner
 * get no length); a segment lying exactly on a grid line is the one case where a stretch
 * borders two cells, and it is charged once at the larger of the two rates (the edge rule
 * of path_cost.py).  The numpy reference there sorts the crossings instead of walking
 * them; both agree to rounding (tested).  Points are clipped onto the map first: the
 * planner never needs the integral of a path that leaves the map (it collides), only a
 * bounded walk.  The GIL is released while the loops run.
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include "_buffers.h"
#include <math.h>
#include <stdint.h>

typedef struct
{
  const uint8_t * values;  // (height, width), row 0 at the map's origin
  const double * rate;  // 256 entries
  Py_ssize_t width, height;
} Field;

// floor as inline arithmetic (without SSE4.1, the x86-64 baseline, floor() is a libm
// call), exact for the clipped cell coordinates the walk sees.
static inline double floor_of(double x)
{
  const double t = (double)(int64_t)x;
  return t > x ? t - 1.0 : t;
}

static inline double clip(double x, double high)
{
  if (!(x >= 0.0)) {  // NaN too
    return 0.0;
  }
  return x > high ? high : x;
}

static inline double rate_at(const Field * f, Py_ssize_t col, Py_ssize_t row)
{
  return f->rate[f->values[row * f->width + col]];
}

// A segment lying on the grid line ``line`` (a column boundary when ``vertical``): walk the
// cells along it and charge each stretch at the larger rate of the cells on its two sides
// (one side only on the map's border).
static double along_line(const Field * f, int vertical, double line, double from, double to)
{
  const Py_ssize_t across = vertical ? f->width : f->height;
  const Py_ssize_t along = vertical ? f->height : f->width;
  const Py_ssize_t k = (Py_ssize_t)line;
  double lo = from < to ? from : to, hi = from < to ? to : from, acc = 0.0;
  Py_ssize_t i = (Py_ssize_t)floor_of(lo);
  if (i >= along) {
    i = along - 1;
  }
  for (; i < along && (double)i < hi; ++i) {
    const double a = lo > (double)i ? lo : (double)i;
    const double b = hi < (double)(i + 1) ? hi : (double)(i + 1);
    if (b <= a) {
      continue;
    }
    double best = 0.0;
    int any = 0;
    for (Py_ssize_t side = k - 1; side <= k; ++side) {
      if (side < 0 || side >= across) {
        continue;
      }
      const double r = vertical ? rate_at(f, side, i) : rate_at(f, i, side);
      if (!any || r > best) {
        best = r;
        any = 1;
      }
    }
    acc += (b - a) * best;
  }
  return acc;
}

// The cell a segment starting at p and heading d leaves from: on a grid line, the one on
// the side it heads to.
static inline Py_ssize_t first_cell(double p, double d, Py_ssize_t size)
{
  const double down = floor_of(p);
  Py_ssize_t c = (Py_ssize_t)(d < 0.0 && down == p ? p - 1.0 : down);
  if (c < 0) {
    c = 0;
  }
  return c >= size ? size - 1 : c;
}

static double segment_integral(const Field * f, double x0, double y0, double x1, double y1)
{
  const double w = (double)f->width, h = (double)f->height;
  x0 = clip(x0, w);
  y0 = clip(y0, h);
  x1 = clip(x1, w);
  y1 = clip(y1, h);
  const double dx = x1 - x0, dy = y1 - y0;
  if (dx == 0.0 && dy == 0.0) {
    return 0.0;
  }
  if (dx == 0.0 && x0 == floor_of(x0)) {
    return along_line(f, 1, x0, y0, y1);
  }
  if (dy == 0.0 && y0 == floor_of(y0)) {
    return along_line(f, 0, y0, x0, x1);
  }
  const double length = sqrt(dx * dx + dy * dy);
  const Py_ssize_t width = f->width, height = f->height;
  Py_ssize_t col = first_cell(x0, dx, width), row = first_cell(y0, dy, height);
  const Py_ssize_t step_col = dx > 0.0 ? 1 : -1, step_row = dy > 0.0 ? 1 : -1;
  // t of the next column / row line crossed, and the t between two of them
  double tx = dx != 0.0 ? ((double)(col + (dx > 0.0)) - x0) / dx : INFINITY;
  double ty = dy != 0.0 ? ((double)(row + (dy > 0.0)) - y0) / dy : INFINITY;
  const double step_tx = dx != 0.0 ? 1.0 / fabs(dx) : INFINITY;
  const double step_ty = dy != 0.0 ? 1.0 / fabs(dy) : INFINITY;
  const uint8_t * values = f->values;
  const double * rate = f->rate;
  Py_ssize_t index = row * width + col;
  double t = 0.0, acc = 0.0;
  // Each step crosses a grid line, so a segment takes at most |dx| + |dy| + 2 of them; the
  // bound only guards against a rounding that would otherwise never reach t = 1.
  const double most = fabs(dx) + fabs(dy) + 4.0;
  for (double steps = 0.0; steps < most; steps += 1.0) {
    const double next = tx < ty ? tx : ty;
    if (next >= 1.0) {
      acc += (1.0 - t) * rate[values[index]];
      break;
    }
    if (next > t) {
      acc += (next - t) * rate[values[index]];
      t = next;
    }
    // a crossing through a corner steps both ways at once (the two other cells get none);
    // a step off the map can only be rounding at the segment's far end: stop there
    if (tx == next) {
      col += step_col;
      tx += step_tx;
      index += step_col;
    }
    if (ty == next) {
      row += step_row;
      ty += step_ty;
      index += step_row * width;
    }
    if (col < 0 || col >= width || row < 0 || row >= height) {
      break;
    }
  }
  return acc * length;
}

static int field_from(Field * f, Py_buffer * values, Py_buffer * rate)
{
  if (rate->shape[0] != 256) {
    PyErr_SetString(PyExc_ValueError, "rate must have 256 entries (one per uint8 value)");
    return 0;
  }
  f->values = (const uint8_t *)values->buf;
  f->rate = (const double *)rate->buf;
  f->height = values->shape[0];
  f->width = values->shape[1];
  if (f->width == 0 || f->height == 0) {
    PyErr_SetString(PyExc_ValueError, "values must be a non-empty (height, width) array");
    return 0;
  }
  return 1;
}

PyDoc_STRVAR(segment_integrals_doc,
  "segment_integrals(values, rate, p0, p1, out)\n\n"
  "For each row of the (n, 2) cell-unit arrays p0, p1: the integral along p0 -> p1 of\n"
  "rate[values[cell]] (cells x rate) into out (n,).  values is (height, width) uint8,\n"
  "rate (256,) float64; points are clipped onto the map.");

static PyObject * segment_integrals(PyObject * self, PyObject * args)
{
  (void)self;
  PyObject *values_obj, *rate_obj, *p0_obj, *p1_obj, *out_obj;
  if (!PyArg_ParseTuple(args, "OOOOO", &values_obj, &rate_obj, &p0_obj, &p1_obj, &out_obj)) {
    return NULL;
  }
  Py_buffer values, rate, p0, p1, out;
  PyObject * result = NULL;
  const BufferSpec specs[] = {
    {values_obj, &values, "values", "B", 1, 2, 0},
    {rate_obj, &rate, "rate", "d", 8, 1, 0},
    {p0_obj, &p0, "p0", "d", 8, 2, 0},
    {p1_obj, &p1, "p1", "d", 8, 2, 0},
    {out_obj, &out, "out", "d", 8, 1, 1},
  };
  if (!get_buffers(specs, ARRAY_LEN(specs))) {
    return NULL;
  }
  Field f;
  const Py_ssize_t n = p0.shape[0];
  if (p0.shape[1] != 2 || p1.shape[0] != n || p1.shape[1] != 2 || out.shape[0] != n) {
    PyErr_SetString(PyExc_ValueError, "p0 and p1 must be (n, 2) and out (n,)");
    goto release;
  }
  if (!field_from(&f, &values, &rate)) {
    goto release;
  }
  const double * a = (const double *)p0.buf;
  const double * b = (const double *)p1.buf;
  double * o = (double *)out.buf;
  Py_BEGIN_ALLOW_THREADS
  for (Py_ssize_t i = 0; i < n; ++i) {
    o[i] = segment_integral(&f, a[2 * i], a[2 * i + 1], b[2 * i], b[2 * i + 1]);
  }
  Py_END_ALLOW_THREADS
  result = Py_NewRef(Py_None);
release:
  release_buffers(specs, ARRAY_LEN(specs));
  return result;
}

PyDoc_STRVAR(path_integrals_doc,
  "path_integrals(values, rate, interior, start, goal, out)\n\n"
  "For each row of interior ((n, 2k) cell units, x y x y ...), the path start -> interior\n"
  "points -> goal: the sum of its segments' integrals (see segment_integrals) into out.");

static PyObject * path_integrals(PyObject * self, PyObject * args)
{
  (void)self;
  PyObject *values_obj, *rate_obj, *interior_obj, *start_obj, *goal_obj, *out_obj;
  if (!PyArg_ParseTuple(args, "OOOOOO", &values_obj, &rate_obj, &interior_obj, &start_obj,
    &goal_obj, &out_obj))
  {
    return NULL;
  }
  Py_buffer values, rate, interior, start, goal, out;
  PyObject * result = NULL;
  const BufferSpec specs[] = {
    {values_obj, &values, "values", "B", 1, 2, 0},
    {rate_obj, &rate, "rate", "d", 8, 1, 0},
    {interior_obj, &interior, "interior", "d", 8, 2, 0},
    {start_obj, &start, "start", "d", 8, 1, 0},
    {goal_obj, &goal, "goal", "d", 8, 1, 0},
    {out_obj, &out, "out", "d", 8, 1, 1},
  };
  if (!get_buffers(specs, ARRAY_LEN(specs))) {
    return NULL;
  }
  Field f;
  const Py_ssize_t n = interior.shape[0], dim = interior.shape[1];
  if (dim % 2 || start.shape[0] != 2 || goal.shape[0] != 2 || out.shape[0] != n) {
    PyErr_SetString(PyExc_ValueError, "interior must be (n, 2k), start and goal (2,), out (n,)");
    goto release;
  }
  if (!field_from(&f, &values, &rate)) {
    goto release;
  }
  const double * q = (const double *)interior.buf;
  const double * s = (const double *)start.buf;
  const double * g = (const double *)goal.buf;
  double * o = (double *)out.buf;
  Py_BEGIN_ALLOW_THREADS
  for (Py_ssize_t i = 0; i < n; ++i) {
    const double * row = q + i * dim;
    double px = s[0], py = s[1], acc = 0.0;
    for (Py_ssize_t j = 0; j < dim; j += 2) {
      acc += segment_integral(&f, px, py, row[j], row[j + 1]);
      px = row[j];
      py = row[j + 1];
    }
    o[i] = acc + segment_integral(&f, px, py, g[0], g[1]);
  }
  Py_END_ALLOW_THREADS
  result = Py_NewRef(Py_None);
release:
  release_buffers(specs, ARRAY_LEN(specs));
  return result;
}

static PyMethodDef methods[] = {
  {"segment_integrals", segment_integrals, METH_VARARGS, segment_integrals_doc},
  {"path_integrals", path_integrals, METH_VARARGS, path_integrals_doc},
  {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
  PyModuleDef_HEAD_INIT, "_path_cost",
  "Compiled line integral of igwo_planner.path_cost (see _path_cost.c).", -1, methods,
  NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__path_cost(void)
{
  return PyModule_Create(&module);
}
