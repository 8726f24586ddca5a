"""A native contact filter that spares MuJoCo's narrowphase the pairs that cannot touch.

A peg in a bore of 16 facets (hole.py) passes MuJoCo's bounding-sphere and box tests with
every facet, and each facet costs a GJK call (mjc_Convex) although only the two to five
facets the peg leans on touch it: in the reduced bench scene that was a third of mj_step.
This filter (MuJoCo's mjcb_contactfilter, in C) first applies MuJoCo's own contype /
conaffinity test, then a separating-plane test: a box and a cylinder, capsule, sphere or
box are apart when the other shape lies wholly beyond one of the box's face planes, the
box grown by the pair's margin plus a thousand times the collider's tolerance (1 µm at
settings.CCD_TOLERANCE_M; at least 1 µm); for a cylinder or capsule only the part of it
within the box's other two slabs (grown the same) counts. Such a pair would give MuJoCo
no contact (a contact needs a distance below the margin, and the collider errs by its
tolerance), so skipping it leaves the contacts, their order and every bit of the
simulation as they were: only the time changes. tools/trial_identity.py checks it.

The filter is compiled once (the C compiler `cc`, MuJoCo's headers from its Python
package) into the user's cache ($XDG_CACHE_HOME/tal, else ~/.cache/tal; a private
temporary directory when that cannot be written), keyed by its source and MuJoCo's
version. Without a compiler, or with TAL_CONTACT_FILTER=0, MuJoCo runs its own filter:
the same results, slower. The callback is process-wide: it serves every model in the
process alike.
"""
from __future__ import annotations

import ctypes
import hashlib
import os
import shutil
import subprocess
import tempfile

import mujoco

SOURCE = r"""
#include <math.h>
#include <mujoco/mujoco.h>

static mjtNum dot3(const mjtNum a[3], const mjtNum b[3]) { return a[0]*b[0] + a[1]*b[1] + a[2]*b[2]; }

/* the geom's axis j in the world: column j of its xmat */
static void axis(const mjData* d, int g, int j, mjtNum out[3]) {
  const mjtNum* R = d->geom_xmat + 9*g;
  out[0] = R[j]; out[1] = R[3 + j]; out[2] = R[6 + j];
}

/* Box b against geom g: 1 when g lies wholly beyond one of b's face planes, b grown by gap
   on every side; 0 when that cannot be shown (or g is not a sphere, capsule, cylinder, box). */
static int apart(const mjModel* m, const mjData* d, int b, int g, mjtNum gap) {
  int type = m->geom_type[g];
  if (type != mjGEOM_SPHERE && type != mjGEOM_CAPSULE && type != mjGEOM_CYLINDER && type != mjGEOM_BOX) {
    return 0;
  }
  const mjtNum* sb = m->geom_size + 3*b;
  const mjtNum* sg = m->geom_size + 3*g;
  mjtNum c[3], e[3][3], a[3] = {0, 0, 0};
  for (int k = 0; k < 3; k++) c[k] = d->geom_xpos[3*g + k] - d->geom_xpos[3*b + k];
  for (int j = 0; j < 3; j++) axis(d, b, j, e[j]);
  int round = type == mjGEOM_CAPSULE || type == mjGEOM_CYLINDER;
  if (round) axis(d, g, 2, a);
  mjtNum r = sg[0], h = round ? sg[1] : 0.0;
  for (int i = 0; i < 3; i++) {
    mjtNum lo = -h, hi = h, an = dot3(a, e[i]);
    if (round) {
      /* the part of the axis whose disc (cylinder) or ball (capsule) may reach into the box's
         slabs along its other two axes, grown by gap and widened against rounding */
      for (int j = 0; j < 3 && lo <= hi; j++) {
        if (j == i) continue;
        mjtNum aj = dot3(a, e[j]), cj = dot3(c, e[j]);
        mjtNum rim = type == mjGEOM_CAPSULE ? r : r * sqrt(fmax(0.0, 1.0 - aj*aj));
        mjtNum half = sb[j] + gap + rim + 1e-9;
        if (fabs(aj) < 1e-12) {
          if (fabs(cj) > half) return 1;       /* the whole shape is beyond that slab */
          continue;
        }
        mjtNum t0 = (-half - cj) / aj, t1 = (half - cj) / aj;
        if (t0 > t1) { mjtNum t = t0; t0 = t1; t1 = t; }
        lo = fmax(lo, t0 - 1e-9);
        hi = fmin(hi, t1 + 1e-9);
      }
      if (lo > hi) return 1;                   /* no part of it within those slabs */
    }
    /* the (clipped) shape's reach along the face normal e[i], and its centre's distance */
    mjtNum mid = 0.5 * (lo + hi), half_len = 0.5 * (hi - lo), reach;
    mjtNum ci = dot3(c, e[i]) + mid * an;
    if (type == mjGEOM_SPHERE) {
      reach = r;
    } else if (type == mjGEOM_CAPSULE) {
      reach = half_len * fabs(an) + r;
    } else if (type == mjGEOM_CYLINDER) {
      reach = half_len * fabs(an) + r * sqrt(fmax(0.0, 1.0 - an*an));
    } else {
      mjtNum u[3];
      reach = 0.0;
      for (int k = 0; k < 3; k++) { axis(d, g, k, u); reach += sg[k] * fabs(dot3(u, e[i])); }
    }
    if (fabs(ci) - reach - sb[i] > gap) return 1;
  }
  return 0;
}

int tal_contact_filter(const mjModel* m, mjData* d, int g1, int g2) {
  /* MuJoCo's own filter first (a user filter replaces it) */
  if (!(m->geom_contype[g1] & m->geom_conaffinity[g2]) && !(m->geom_contype[g2] & m->geom_conaffinity[g1])) {
    return 1;
  }
  if (mjENABLED(mjENBL_OVERRIDE)) return 0;
  /* a clearance a thousand times the collider's tolerance (1 um at the cell's 1e-9 m) */
  mjtNum gap = fmax(m->geom_margin[g1], m->geom_margin[g2]) + fmax(1e-6, 1000.0 * m->opt.ccd_tolerance);
  if (m->geom_type[g1] == mjGEOM_BOX && apart(m, d, g1, g2, gap)) return 1;
  if (m->geom_type[g2] == mjGEOM_BOX && apart(m, d, g2, g1, gap)) return 1;
  return 0;
}
"""

_FILTER_TYPE = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_int)
_state: dict = {}


def _build() -> str | None:
    """The compiled filter's path (built now if not cached), or None when it cannot be built."""
    include = os.path.join(os.path.dirname(mujoco.__file__), "include")
    cc = shutil.which("cc") or shutil.which("gcc")
    if not cc or not os.path.isfile(os.path.join(include, "mujoco", "mujoco.h")):
        return None
    key = hashlib.sha256((SOURCE + mujoco.__version__ + include).encode()).hexdigest()[:16]
    cache = os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"), "tal")
    try:
        os.makedirs(cache, mode=0o700, exist_ok=True)
    except OSError:
        cache = tempfile.mkdtemp(prefix="tal_filter_")        # private (0700), this process's
    out = os.path.join(cache, f"contact_filter_{key}.so")
    if os.path.isfile(out):
        return out
    with tempfile.TemporaryDirectory() as tmp:
        src = os.path.join(tmp, "filter.c")
        with open(src, "w", encoding="utf-8") as f:
            f.write(SOURCE)
        so = os.path.join(tmp, "filter.so")
        try:
            subprocess.run([cc, "-O2", "-shared", "-fPIC", "-I", include, "-o", so, src, "-lm"],
                           check=True, capture_output=True, timeout=120)
        except (OSError, subprocess.SubprocessError):
            return None
        part = f"{out}.{os.getpid()}"
        try:
            shutil.copyfile(so, part)
            os.replace(part, out)        # atomic: parallel workers may build it at once
        except OSError:
            return None
    return out


def install() -> bool:
    """Put the filter in MuJoCo's mjcb_contactfilter (once per process); whether it is in."""
    if "on" in _state:
        return _state["on"]
    _state["on"] = False
    if os.environ.get("TAL_CONTACT_FILTER", "1") == "0" or mujoco.get_mjcb_contactfilter() is not None:
        return False
    path = _build()
    if path is None:
        return False
    try:
        lib = ctypes.CDLL(path)
        fn = ctypes.cast(lib.tal_contact_filter, _FILTER_TYPE)
    except (OSError, AttributeError):
        return False
    _state["lib"], _state["fn"] = lib, fn           # kept: MuJoCo holds only the pointer
    mujoco.set_mjcb_contactfilter(fn)
    _state["on"] = True
    return True
