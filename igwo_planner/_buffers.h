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
 * The one argument check of the C extensions (_collision.c, _path_cost.c, _band_chords.c,
 * planning/_grid_search.c):
 * numpy arrays come in through the buffer protocol (no numpy headers at build time), and
 * a wrong dtype, shape or layout is a TypeError naming the argument, never a wrong read.
 */

#ifndef IGWO_PLANNER__BUFFERS_H_
#define IGWO_PLANNER__BUFFERS_H_

#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <string.h>

// Get a C-contiguous buffer of ``ndim`` dimensions whose items are ``itemsize`` bytes of one
// of the struct format characters in ``formats`` (numpy spells int64 'l' on LP64, 'q'
// elsewhere; bool is '?'); set a TypeError and return 0 otherwise (nothing held).
static inline int get_buffer(PyObject * obj, Py_buffer * view, const char * name,
  const char * formats, Py_ssize_t itemsize, int ndim, int writable)
{
  const int flags = PyBUF_C_CONTIGUOUS | PyBUF_FORMAT | (writable ? PyBUF_WRITABLE : 0);
  if (PyObject_GetBuffer(obj, view, flags) < 0) {
    PyErr_Format(PyExc_TypeError, "%s: a C-contiguous%s array is required", name,
      writable ? " writable" : "");
    return 0;
  }
  const char * format = view->format ? view->format : "B";
  if (*format == '<' || *format == '=' || *format == '@' || *format == '|') {
    ++format;
  }
  if (view->itemsize != itemsize || view->ndim != ndim || format[0] == '\0' ||
    format[1] != '\0' || !strchr(formats, format[0]))
  {
    PyErr_Format(PyExc_TypeError,
      "%s: expected a %d-d array of format '%s' (%zd-byte items), got %d-d '%s'", name,
      ndim, formats, itemsize, view->ndim, format);
    PyBuffer_Release(view);
    return 0;
  }
  return 1;
}

// One argument of an entry point: the object, where its buffer goes, and what get_buffer
// checks.  A NULL ``obj`` is an optional argument not given: its view stays empty.
typedef struct
{
  PyObject * obj;
  Py_buffer * view;
  const char * name;
  const char * formats;
  Py_ssize_t itemsize;
  int ndim;
  int writable;
} BufferSpec;

#define ARRAY_LEN(array) ((int)(sizeof(array) / sizeof((array)[0])))

// Release the views of the first ``count`` specs, last first.
static inline void release_buffers(const BufferSpec * specs, int count)
{
  for (int i = count - 1; i >= 0; --i) {
    if (specs[i].obj != NULL) {
      PyBuffer_Release(specs[i].view);
    }
  }
}

// Get every spec's buffer in order (get_buffer); on the first refusal release the ones
// already held and return 0 (the TypeError set), so that an entry point needs one release
// (release_buffers) on every way out after this succeeded.
static inline int get_buffers(const BufferSpec * specs, int count)
{
  for (int i = 0; i < count; ++i) {
    if (specs[i].obj == NULL) {
      memset(specs[i].view, 0, sizeof(Py_buffer));
    } else if (!get_buffer(specs[i].obj, specs[i].view, specs[i].name, specs[i].formats,
      specs[i].itemsize, specs[i].ndim, specs[i].writable))
    {
      release_buffers(specs, i);
      return 0;
    }
  }
  return 1;
}

#endif  // IGWO_PLANNER__BUFFERS_H_
