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
 * igwo_planner.planning._grid_search: the seed's grid search and free-space components.
 *
 * The search graph is implicit: a move (dc, dr) from a cell is allowed when every cell of
 * its footprint (the closed cells its centre-to-centre segment meets, offsets from the
 * move's source) is free and the target is on the map; the reverse move from c is allowed
 * exactly when the forward one is from its target.  Checking the footprint on the fly
 * costs a few byte reads per move and no memory, where a precomputed mask per move and
 * cell cost one byte per cell per move (16 per cell at 32 directions).  A move costs its
 * length plus, with a cost field v and a scale s, s * sum_k len_k * v[cell_k] over the
 * footprint (len_k: the length of the segment inside cell k); with v >= 0 the
 * straight-line distance stays a consistent A* heuristic.  Per query the search holds up
 * to 9 bytes per cell (g as double, one byte of closed flag and parent move), touched
 * only where it explores.  The GIL is
 * released while searching and labelling.
 */

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include "_buffers.h"
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
  double f;
  double g;
  int32_t node;
} Entry;

typedef struct {
  Entry * items;
  Py_ssize_t size;
  Py_ssize_t capacity;
} Heap;

// Order: smaller f first; on a tie the deeper entry (larger g), which keeps A* from
// widening over the many equal-f nodes of open space.
static inline int before(const Entry * a, const Entry * b)
{
  return a->f < b->f || (a->f == b->f && a->g > b->g);
}

static int heap_push(Heap * h, Entry e)
{
  if (h->size == h->capacity) {
    Py_ssize_t capacity = h->capacity ? 2 * h->capacity : 1024;
    Entry * items = realloc(h->items, (size_t)capacity * sizeof(Entry));
    if (!items) {
      return 0;
    }
    h->items = items;
    h->capacity = capacity;
  }
  Py_ssize_t i = h->size++;
  while (i > 0) {
    Py_ssize_t parent = (i - 1) / 2;
    if (!before(&e, &h->items[parent])) {
      break;
    }
    h->items[i] = h->items[parent];
    i = parent;
  }
  h->items[i] = e;
  return 1;
}

static Entry heap_pop(Heap * h)
{
  Entry top = h->items[0];
  Entry last = h->items[--h->size];
  Py_ssize_t i = 0;
  for (;;) {
    Py_ssize_t child = 2 * i + 1;
    if (child >= h->size) {
      break;
    }
    if (child + 1 < h->size && before(&h->items[child + 1], &h->items[child])) {
      ++child;
    }
    if (!before(&h->items[child], &last)) {
      break;
    }
    h->items[i] = h->items[child];
    i = child;
  }
  if (h->size > 0) {
    h->items[i] = last;
  }
  return top;
}

PyDoc_STRVAR(shortest_doc,
  "shortest(blocked, moves, first, cells, lengths, source, target, targets, values, scale)\n\n"
  "Shortest path over the grid's moves, as bytes of int64 node ids (row * width + col)\n"
  "from source to the end, or None when no path exists.  ``blocked`` (H, W) uint8/bool:\n"
  "the cells no move may touch.  ``moves`` (M, 2) int32: the half-moves (dc, dr), their\n"
  "reverses implied; move m's footprint is ``cells[first[m]:first[m + 1]]`` ((F, 2) int32\n"
  "offsets (dc, dr) from its source, inside the move's bounding box; ``first`` (M + 1,)\n"
  "int32) with ``lengths`` (F,) float64 the segment's length inside each.  With\n"
  "``targets`` None: A* to node ``target``; else ``targets`` is an (H, W) mask and the\n"
  "search (Dijkstra) ends at the nearest node in it.  ``values`` None or an (H, W) uint8 or\n"
  "float32 cost field (>= 0): a move costs its length + scale * sum(lengths * values) over\n"
  "its footprint; None or scale 0 give the plain lengths.");

// A node's state byte: the CLOSED bit once popped (its g is final); the low bits 0 while
// not reached (its g not yet written), SOURCE for the source, else 1 + the directed move
// (0 .. 2M - 1) that reached it.  0 = not reached lets both arrays come from calloc: the
// system maps their pages as the search first writes them, so a search holds memory for
// the part of the map it explores, not 9 bytes for every cell.
#define CLOSED 0x80
#define SOURCE 0x7F
#define MOVE_OF(state) (((state) & ~CLOSED) - 1)

// Whether the footprint cells at ``base`` + offsets are all free.
static inline int footprint_free(const uint8_t * blocked, Py_ssize_t base,
  const Py_ssize_t * offset, Py_ssize_t begin, Py_ssize_t end)
{
  for (Py_ssize_t f = begin; f < end; ++f) {
    if (blocked[base + offset[f]]) {
      return 0;
    }
  }
  return 1;
}

// sum_k lengths[k] * values[base + offset[k]] over a footprint (uint8 or float32 values).
static inline double footprint_cost(const uint8_t * v8, const float * v32, Py_ssize_t base,
  const Py_ssize_t * offset, const double * lengths, Py_ssize_t begin, Py_ssize_t end)
{
  double sum = 0.0;
  for (Py_ssize_t f = begin; f < end; ++f) {
    const Py_ssize_t cell = base + offset[f];
    sum += lengths[f] * (v8 ? (double)v8[cell] : (double)v32[cell]);
  }
  return sum;
}

// Get an (H, W) cost field of uint8 or float32 values; 0 with a TypeError otherwise.
static int get_values(PyObject * obj, Py_buffer * view, int * is_float)
{
  if (get_buffer(obj, view, "values", "B", 1, 2, 0)) {
    *is_float = 0;
    return 1;
  }
  PyErr_Clear();
  if (get_buffer(obj, view, "values", "f", 4, 2, 0)) {
    *is_float = 1;
    return 1;
  }
  PyErr_Clear();
  PyErr_SetString(PyExc_TypeError,
    "values: expected a C-contiguous 2-d array of uint8 or float32 values");
  return 0;
}

// Check the move table: every footprint offset inside its move's bounding box (so that a
// move whose two ends are on the map reads only cells on the map), ``first`` ascending.
static int moves_valid(const int32_t * move, Py_ssize_t count, const int32_t * first,
  Py_ssize_t first_size, const int32_t * cell, Py_ssize_t cells, Py_ssize_t lengths)
{
  if (count < 1 || 2 * count >= SOURCE || first_size != count + 1 || first[0] != 0 ||
    first[count] != cells || lengths != cells)
  {
    return 0;
  }
  for (Py_ssize_t m = 0; m < count; ++m) {
    if (first[m + 1] < first[m]) {
      return 0;
    }
    const int32_t dc = move[2 * m], dr = move[2 * m + 1];
    for (Py_ssize_t f = first[m]; f < first[m + 1]; ++f) {
      const int32_t c = cell[2 * f], r = cell[2 * f + 1];
      if (c < (dc < 0 ? dc : 0) || c > (dc > 0 ? dc : 0) || r < (dr < 0 ? dr : 0) ||
        r > (dr > 0 ? dr : 0))
      {
        return 0;
      }
    }
  }
  return 1;
}

static PyObject * shortest(PyObject * self, PyObject * args)
{
  (void)self;
  PyObject *blocked_obj, *moves_obj, *first_obj, *cells_obj, *lengths_obj, *targets_obj;
  PyObject * values_obj;
  Py_ssize_t source, target;
  double scale;
  if (!PyArg_ParseTuple(args, "OOOOOnnOOd", &blocked_obj, &moves_obj, &first_obj,
    &cells_obj, &lengths_obj, &source, &target, &targets_obj, &values_obj, &scale))
  {
    return NULL;
  }
  const int with_targets = targets_obj != Py_None, with_values = values_obj != Py_None;
  Py_buffer blocked_view, moves, first, cells, lengths, targets, values;
  int values_float = 0;
  PyObject * result = NULL;
  const BufferSpec specs[] = {
    {blocked_obj, &blocked_view, "blocked", "B?", 1, 2, 0},
    {moves_obj, &moves, "moves", "i", 4, 2, 0},
    {first_obj, &first, "first", "i", 4, 1, 0},
    {cells_obj, &cells, "cells", "i", 4, 2, 0},
    {lengths_obj, &lengths, "lengths", "d", 8, 1, 0},
    {with_targets ? targets_obj : NULL, &targets, "targets", "B?", 1, 2, 0},
  };
  if (!get_buffers(specs, ARRAY_LEN(specs))) {
    return NULL;
  }
  if (with_values && !get_values(values_obj, &values, &values_float)) {
    release_buffers(specs, ARRAY_LEN(specs));
    return NULL;
  }
  const Py_ssize_t height = blocked_view.shape[0], width = blocked_view.shape[1];
  const Py_ssize_t n = width * height;
  if (n > INT32_MAX || source < 0 || source >= n ||
    (!with_targets && (target < 0 || target >= n)))
  {
    PyErr_SetString(PyExc_ValueError, "bad grid size, source or target");
    goto release;
  }
  if ((with_targets && (targets.shape[0] != height || targets.shape[1] != width)) ||
    (with_values && (values.shape[0] != height || values.shape[1] != width)))
  {
    PyErr_SetString(PyExc_ValueError, "targets and values must have the shape of blocked");
    goto release;
  }
  if (!isfinite(scale) || scale < 0.0) {
    PyErr_SetString(PyExc_ValueError, "scale must be finite and >= 0");
    goto release;
  }
  const Py_ssize_t count = moves.shape[0];
  const int32_t * move = (const int32_t *)moves.buf;
  const int32_t * cell = (const int32_t *)cells.buf;
  if (moves.shape[1] != 2 || cells.shape[1] != 2 ||
    !moves_valid(move, count, (const int32_t *)first.buf, first.shape[0], cell,
    cells.shape[0], lengths.shape[0]))
  {
    PyErr_SetString(PyExc_ValueError, "moves must be (M, 2), first (M + 1,) from 0 to F, "
      "cells (F, 2) inside each move's box, lengths (F,)");
    goto release;
  }
  const int32_t * begin = (const int32_t *)first.buf;
  const uint8_t * blocked = (const uint8_t *)blocked_view.buf;
  const uint8_t * goal = with_targets ? (const uint8_t *)targets.buf : NULL;
  const double * length = (const double *)lengths.buf;
  const int costed = with_values && scale > 0.0;
  const uint8_t * v8 = costed && !values_float ? (const uint8_t *)values.buf : NULL;
  const float * v32 = costed && values_float ? (const float *)values.buf : NULL;
  double * g = calloc((size_t)n, sizeof(double));  // read only where state says reached
  uint8_t * state = calloc((size_t)n, 1);
  double * weight = malloc((size_t)count * sizeof(double));
  Py_ssize_t * delta = malloc((size_t)count * sizeof(Py_ssize_t));
  Py_ssize_t * offset = malloc((size_t)(cells.shape[0] ? cells.shape[0] : 1) *
    sizeof(Py_ssize_t));
  Heap heap = {NULL, 0, 0};
  Py_ssize_t found = -1;
  int out_of_memory = !g || !state || !weight || !delta || !offset;
  Py_BEGIN_ALLOW_THREADS
  if (!out_of_memory) {
    for (Py_ssize_t m = 0; m < count; ++m) {
      const double dc = move[2 * m], dr = move[2 * m + 1];
      weight[m] = sqrt(dc * dc + dr * dr);
      delta[m] = (Py_ssize_t)move[2 * m + 1] * width + move[2 * m];
    }
    for (Py_ssize_t f = 0; f < cells.shape[0]; ++f) {
      offset[f] = (Py_ssize_t)cell[2 * f + 1] * width + cell[2 * f];
    }
    const double tx = (double)(target % width), ty = (double)(target / width);
    g[source] = 0.0;
    state[source] = SOURCE;
    Entry first_entry = {0.0, 0.0, (int32_t)source};
    if (!goal) {
      const double dx = (double)(source % width) - tx, dy = (double)(source / width) - ty;
      first_entry.f = sqrt(dx * dx + dy * dy);
    }
    out_of_memory = !heap_push(&heap, first_entry);
    while (!out_of_memory && heap.size > 0) {
      const Entry e = heap_pop(&heap);
      const Py_ssize_t node = e.node;
      if ((state[node] & CLOSED) || e.g > g[node]) {
        continue;
      }
      state[node] |= CLOSED;
      if (goal ? goal[node] != 0 : node == target) {
        found = node;
        break;
      }
      const Py_ssize_t col = node % width, row = node / width;
      for (Py_ssize_t m = 0; m < 2 * count && !out_of_memory; ++m) {
        const Py_ssize_t k = m % count;
        const Py_ssize_t sign = m < count ? 1 : -1;
        const Py_ssize_t nc = col + sign * move[2 * k], nr = row + sign * move[2 * k + 1];
        if (nc < 0 || nc >= width || nr < 0 || nr >= height) {
          continue;
        }
        const Py_ssize_t next = nr * width + nc;
        // the forward move's source: this node, or for a reverse move its target
        const Py_ssize_t base = sign > 0 ? node : next;
        if ((state[next] & CLOSED) ||
          !footprint_free(blocked, base, offset, begin[k], begin[k + 1]))
        {
          continue;
        }
        double cost = e.g + weight[k];
        if (costed) {
          cost = e.g + (weight[k] + scale * footprint_cost(v8, v32, base, offset, length,
            begin[k], begin[k + 1]));
        }
        if (!state[next] || cost < g[next]) {
          g[next] = cost;
          state[next] = (uint8_t)(m + 1);
          double h = 0.0;
          if (!goal) {
            const double dx = (double)nc - tx, dy = (double)nr - ty;
            h = sqrt(dx * dx + dy * dy);
          }
          Entry step = {cost + h, cost, (int32_t)next};
          out_of_memory = !heap_push(&heap, step);
        }
      }
    }
  }
  Py_END_ALLOW_THREADS
  if (out_of_memory) {
    PyErr_NoMemory();
  } else if (found < 0) {
    result = Py_NewRef(Py_None);
  } else {
    // walk back along the recorded moves: node - sign * delta of the move that reached it
    Py_ssize_t steps = 1;
    for (Py_ssize_t node = found; node != source; ++steps) {
      const int m = MOVE_OF(state[node]);
      node -= (m < count ? 1 : -1) * delta[m % count];
    }
    result = PyBytes_FromStringAndSize(NULL, steps * (Py_ssize_t)sizeof(int64_t));
    if (result) {
      int64_t * chain = (int64_t *)PyBytes_AS_STRING(result);
      Py_ssize_t node = found;
      for (Py_ssize_t i = steps - 1; i >= 0; --i) {
        chain[i] = node;
        if (i > 0) {
          const int m = MOVE_OF(state[node]);
          node -= (m < count ? 1 : -1) * delta[m % count];
        }
      }
    }
  }
  free(heap.items);
  free(offset);
  free(delta);
  free(weight);
  free(state);
  free(g);
release:
  if (with_values) {
    PyBuffer_Release(&values);
  }
  release_buffers(specs, ARRAY_LEN(specs));
  return result;
}

// A FIFO of node ids that grows when full: a breadth-first front on a grid is about a
// component's perimeter, so a queue of one entry per cell (64 MB at 4000 x 4000) is
// mostly never touched.
typedef struct {
  int32_t * items;
  Py_ssize_t head;
  Py_ssize_t size;
  Py_ssize_t capacity;  // a power of two
} Queue;

static int queue_push(Queue * q, int32_t node)
{
  if (q->size == q->capacity) {
    const Py_ssize_t capacity = q->capacity ? 2 * q->capacity : 4096;
    int32_t * items = malloc((size_t)capacity * sizeof(int32_t));
    if (!items) {
      return 0;
    }
    for (Py_ssize_t i = 0; i < q->size; ++i) {
      items[i] = q->items[(q->head + i) & (q->capacity - 1)];
    }
    free(q->items);
    q->items = items;
    q->head = 0;
    q->capacity = capacity;
  }
  q->items[(q->head + q->size++) & (q->capacity - 1)] = node;
  return 1;
}

static int32_t queue_pop(Queue * q)
{
  const int32_t node = q->items[q->head];
  q->head = (q->head + 1) & (q->capacity - 1);
  --q->size;
  return node;
}

PyDoc_STRVAR(label4_doc,
  "label4(blocked, labels) -> int\n\n"
  "Label the 4-connected components of the cells of ``blocked`` ((H, W) bool/uint8) that\n"
  "are 0 into ``labels`` ((H, W) uint8, uint16 or int32, written): 0 for blocked cells,\n"
  "1.. in raster order of each component's first cell, as scipy.ndimage.label does;\n"
  "return the count, or -1 (labels unusable) when it does not fit the labels' type.");

// Label storage of one of three widths: a map of a few components labels in one byte a
// cell instead of four, and the caller retries wider only when the count overflows.
typedef struct {
  void * data;
  int width;  // bytes per label
} Labels;

static inline int32_t label_at(const Labels * l, Py_ssize_t i)
{
  return l->width == 1 ? ((uint8_t *)l->data)[i] :
         l->width == 2 ? ((uint16_t *)l->data)[i] : ((int32_t *)l->data)[i];
}

static inline void set_label(const Labels * l, Py_ssize_t i, int32_t value)
{
  if (l->width == 1) {
    ((uint8_t *)l->data)[i] = (uint8_t)value;
  } else if (l->width == 2) {
    ((uint16_t *)l->data)[i] = (uint16_t)value;
  } else {
    ((int32_t *)l->data)[i] = value;
  }
}

static PyObject * label4(PyObject * self, PyObject * args)
{
  (void)self;
  PyObject *blocked_obj, *labels_obj;
  if (!PyArg_ParseTuple(args, "OO", &blocked_obj, &labels_obj)) {
    return NULL;
  }
  Py_buffer blocked_view, labels_view;
  if (!get_buffer(blocked_obj, &blocked_view, "blocked", "B?", 1, 2, 0)) {
    return NULL;
  }
  int ok = 0;
  for (int k = 0; k < 3 && !ok; ++k) {
    static const char * formats[3] = {"B", "H", "i"};
    ok = get_buffer(labels_obj, &labels_view, "labels", formats[k], (Py_ssize_t)1 << k, 2, 1);
    if (!ok) {
      PyErr_Clear();
    }
  }
  if (!ok) {
    PyErr_SetString(PyExc_TypeError,
      "labels: expected a C-contiguous writable 2-d uint8, uint16 or int32 array");
    PyBuffer_Release(&blocked_view);
    return NULL;
  }
  PyObject * result = NULL;
  const Py_ssize_t height = blocked_view.shape[0], width = blocked_view.shape[1];
  const Py_ssize_t n = width * height;
  if (labels_view.shape[0] != height || labels_view.shape[1] != width || n > INT32_MAX) {
    PyErr_SetString(PyExc_ValueError, "labels must have the shape of blocked");
    goto release;
  }
  const uint8_t * blocked = (const uint8_t *)blocked_view.buf;
  const Labels label = {labels_view.buf, (int)labels_view.itemsize};
  const int32_t most = label.width == 1 ? UINT8_MAX : label.width == 2 ? UINT16_MAX :
    INT32_MAX;
  Queue queue = {NULL, 0, 0, 0};
  int32_t components = 0;
  int out_of_memory = 0, overflow = 0;
  Py_BEGIN_ALLOW_THREADS
  memset(label.data, 0, (size_t)n * (size_t)label.width);
  for (Py_ssize_t seed = 0; seed < n && !out_of_memory && !overflow; ++seed) {
    if (blocked[seed] || label_at(&label, seed)) {
      continue;
    }
    if (components == most) {
      overflow = 1;
      break;
    }
    set_label(&label, seed, ++components);
    out_of_memory = !queue_push(&queue, (int32_t)seed);
    while (queue.size > 0 && !out_of_memory) {
      const Py_ssize_t node = queue_pop(&queue);
      const Py_ssize_t col = node % width, row = node / width;
      const Py_ssize_t next[4] = {
        col > 0 ? node - 1 : -1, col + 1 < width ? node + 1 : -1,
        row > 0 ? node - width : -1, row + 1 < height ? node + width : -1};
      for (int k = 0; k < 4 && !out_of_memory; ++k) {
        if (next[k] >= 0 && !blocked[next[k]] && !label_at(&label, next[k])) {
          set_label(&label, next[k], components);
          out_of_memory = !queue_push(&queue, (int32_t)next[k]);
        }
      }
    }
  }
  Py_END_ALLOW_THREADS
  free(queue.items);
  if (out_of_memory) {
    PyErr_NoMemory();
  } else {
    result = PyLong_FromLong(overflow ? -1 : components);
  }
release:
  PyBuffer_Release(&labels_view);
  PyBuffer_Release(&blocked_view);
  return result;
}

static PyMethodDef methods[] = {
  {"shortest", shortest, METH_VARARGS, shortest_doc},
  {"label4", label4, METH_VARARGS, label4_doc},
  {NULL, NULL, 0, NULL},
};

static struct PyModuleDef module = {
  PyModuleDef_HEAD_INIT, "_grid_search",
  "Grid search and free-space components of igwo_planner.planning.seeding.", -1, methods,
  NULL, NULL, NULL, NULL,
};

PyMODINIT_FUNC PyInit__grid_search(void)
{
  return PyModule_Create(&module);
}
