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
 * Why here and not scipy: scipy.ndimage and scipy.sparse.csgraph cost ~0.5 s to import,
 * and a CSR graph of the moves costs more to build than the search that uses it; a
 * first plan should cost about what the next one does (issue 12, part 2).  The graph is
 * implicit: seeding.py computes, with numpy, one mask per half-move (dc, dr) saying from
 * which cells that move is collision-free (it sweeps only free cells, the target is on the
 * map); the reverse move from cell c is allowed exactly when the forward one is from its
 * target.  Moves cost their Euclidean length, so the straight-line distance is a
 * consistent A* heuristic.  The GIL is released while searching.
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
  "shortest(masks, moves, width, height, source, target, targets)\n\n"
  "Shortest path over the grid's moves, as bytes of int64 node ids (row * width + col)\n"
  "from source to the end, or None when no path exists.  ``masks`` (M, width * height)\n"
  "uint8/bool says from which cells each half-move ``moves[m] = (dc, dr)`` (int32) is\n"
  "allowed.  With ``targets`` None: A* to node ``target``; else ``targets`` is a\n"
  "(width * height,) mask and the search (Dijkstra) ends at the nearest node in it.");

static PyObject * shortest(PyObject * self, PyObject * args)
{
  (void)self;
  PyObject *masks_obj, *moves_obj, *targets_obj;
  Py_ssize_t width, height, source, target;
  if (!PyArg_ParseTuple(args, "OOnnnnO", &masks_obj, &moves_obj, &width, &height, &source,
    &target, &targets_obj))
  {
    return NULL;
  }
  const Py_ssize_t n = width * height;
  if (width <= 0 || height <= 0 || n > INT32_MAX || source < 0 || source >= n ||
    (targets_obj == Py_None && (target < 0 || target >= n)))
  {
    PyErr_SetString(PyExc_ValueError, "bad grid size, source or target");
    return NULL;
  }
  Py_buffer masks, moves, targets;
  int with_targets = targets_obj != Py_None;
  if (!get_buffer(masks_obj, &masks, "masks", "B?", 1, 2, 0)) {
    return NULL;
  }
  if (!get_buffer(moves_obj, &moves, "moves", "i", 4, 2, 0)) {
    PyBuffer_Release(&masks);
    return NULL;
  }
  if (with_targets && !get_buffer(targets_obj, &targets, "targets", "B?", 1, 1, 0)) {
    PyBuffer_Release(&moves);
    PyBuffer_Release(&masks);
    return NULL;
  }
  PyObject * result = NULL;
  const Py_ssize_t count = moves.shape[0];
  if (moves.shape[1] != 2 || masks.shape[0] != count || masks.shape[1] != n ||
    (with_targets && targets.shape[0] != n))
  {
    PyErr_SetString(PyExc_ValueError, "masks must be (M, width * height), moves (M, 2)");
    goto release;
  }
  const uint8_t * mask = (const uint8_t *)masks.buf;
  const int32_t * move = (const int32_t *)moves.buf;
  const uint8_t * goal = with_targets ? (const uint8_t *)targets.buf : NULL;
  double * g = malloc((size_t)n * sizeof(double));
  int32_t * parent = malloc((size_t)n * sizeof(int32_t));
  uint8_t * closed = calloc((size_t)n, 1);
  double * weight = malloc((size_t)(count ? count : 1) * sizeof(double));
  Heap heap = {NULL, 0, 0};
  Py_ssize_t found = -1;
  int out_of_memory = !g || !parent || !closed || !weight;
  Py_BEGIN_ALLOW_THREADS
  if (!out_of_memory) {
    for (Py_ssize_t m = 0; m < count; ++m) {
      const double dc = move[2 * m], dr = move[2 * m + 1];
      weight[m] = sqrt(dc * dc + dr * dr);
    }
    for (Py_ssize_t i = 0; i < n; ++i) {
      g[i] = INFINITY;
    }
    const double tx = (double)(target % width), ty = (double)(target / width);
    g[source] = 0.0;
    parent[source] = (int32_t)source;
    Entry first = {0.0, 0.0, (int32_t)source};
    if (!goal) {
      const double dx = (double)(source % width) - tx, dy = (double)(source / width) - ty;
      first.f = sqrt(dx * dx + dy * dy);
    }
    out_of_memory = !heap_push(&heap, first);
    while (!out_of_memory && heap.size > 0) {
      const Entry e = heap_pop(&heap);
      const Py_ssize_t node = e.node;
      if (closed[node] || e.g > g[node]) {
        continue;
      }
      closed[node] = 1;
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
        // forward: allowed from this node; reverse: allowed from the target back to here
        if (!mask[k * n + (sign > 0 ? node : next)] || closed[next]) {
          continue;
        }
        const double cost = e.g + weight[k];
        if (cost < g[next]) {
          g[next] = cost;
          parent[next] = (int32_t)node;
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
    Py_ssize_t length = 1;
    for (Py_ssize_t node = found; node != source; node = parent[node]) {
      ++length;
    }
    result = PyBytes_FromStringAndSize(NULL, length * (Py_ssize_t)sizeof(int64_t));
    if (result) {
      int64_t * chain = (int64_t *)PyBytes_AS_STRING(result);
      Py_ssize_t i = length - 1;
      for (Py_ssize_t node = found; ; node = parent[node]) {
        chain[i--] = node;
        if (node == source) {
          break;
        }
      }
    }
  }
  free(heap.items);
  free(weight);
  free(closed);
  free(parent);
  free(g);
release:
  if (with_targets) {
    PyBuffer_Release(&targets);
  }
  PyBuffer_Release(&moves);
  PyBuffer_Release(&masks);
  return result;
}

PyDoc_STRVAR(label4_doc,
  "label4(free, labels) -> int\n\n"
  "Label the 4-connected components of the True cells of ``free`` ((H, W) bool/uint8)\n"
  "into ``labels`` ((H, W) int32, written): 0 for blocked cells, 1.. in raster order of\n"
  "each component's first cell, as scipy.ndimage.label does; return the count.");

static PyObject * label4(PyObject * self, PyObject * args)
{
  (void)self;
  PyObject *free_obj, *labels_obj;
  if (!PyArg_ParseTuple(args, "OO", &free_obj, &labels_obj)) {
    return NULL;
  }
  Py_buffer free_view, labels_view;
  if (!get_buffer(free_obj, &free_view, "free", "B?", 1, 2, 0)) {
    return NULL;
  }
  if (!get_buffer(labels_obj, &labels_view, "labels", "i", 4, 2, 1)) {
    PyBuffer_Release(&free_view);
    return NULL;
  }
  PyObject * result = NULL;
  const Py_ssize_t height = free_view.shape[0], width = free_view.shape[1];
  const Py_ssize_t n = width * height;
  if (labels_view.shape[0] != height || labels_view.shape[1] != width || n > INT32_MAX) {
    PyErr_SetString(PyExc_ValueError, "labels must have the shape of free");
    goto release;
  }
  const uint8_t * is_free = (const uint8_t *)free_view.buf;
  int32_t * label = (int32_t *)labels_view.buf;
  int32_t * queue = malloc((size_t)(n ? n : 1) * sizeof(int32_t));
  if (!queue) {
    PyErr_NoMemory();
    goto release;
  }
  int32_t components = 0;
  Py_BEGIN_ALLOW_THREADS
  memset(label, 0, (size_t)n * sizeof(int32_t));
  for (Py_ssize_t seed = 0; seed < n; ++seed) {
    if (!is_free[seed] || label[seed]) {
      continue;
    }
    label[seed] = ++components;
    Py_ssize_t head = 0, tail = 0;
    queue[tail++] = (int32_t)seed;
    while (head < tail) {
      const Py_ssize_t node = queue[head++];
      const Py_ssize_t col = node % width, row = node / width;
      const Py_ssize_t next[4] = {
        col > 0 ? node - 1 : -1, col + 1 < width ? node + 1 : -1,
        row > 0 ? node - width : -1, row + 1 < height ? node + width : -1};
      for (int k = 0; k < 4; ++k) {
        if (next[k] >= 0 && is_free[next[k]] && !label[next[k]]) {
          label[next[k]] = components;
          queue[tail++] = (int32_t)next[k];
        }
      }
    }
  }
  Py_END_ALLOW_THREADS
  free(queue);
  result = PyLong_FromLong(components);
release:
  PyBuffer_Release(&labels_view);
  PyBuffer_Release(&free_view);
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
