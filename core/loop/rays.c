/* The IR sensor's rays: several rays from one point against the world's geoms, with the same
 * answers as MuJoCo's mj_multiRay (flg_static on, no normals) for every hit within the cutoff,
 * at a fraction of its cost in worlds of many geoms.
 *
 * mj_multiRay culls geoms by angles it computes with eight atan2 pairs per geom near the
 * point; here a geom is culled once per call by its bounding sphere against the cutoff, then
 * per ray by that ray's finite segment against the geom's bounding sphere and its box, which
 * costs a few multiplications. What survives is intersected by MuJoCo's own per-geom functions
 * (mju_rayGeom, mj_rayHfield, mj_rayMesh), so the distances are MuJoCo's to the bit. */
#include <math.h>

#include "loop.h"

/* mj_ray's rules for the geoms a ray ignores: the excluded body, invisible geoms (alpha 0 of
 * the geom, or of its material), and groups the mask leaves out. Static geoms are seen. */
static int ignored(const mjModel* m, int g, const unsigned char* groups, int bodyexclude) {
  if (m->geom_bodyid[g] == bodyexclude) return 1;
  int material = m->geom_matid[g];
  if (material < 0 && m->geom_rgba[4 * g + 3] == 0) return 1;
  if (material >= 0 && m->mat_rgba[4 * material + 3] == 0) return 1;
  int group = m->geom_group[g];
  group = group < 0 ? 0 : (group > mjNGROUP - 1 ? mjNGROUP - 1 : group);
  return groups[group] == 0;
}

/* 0 when the segment pnt + t vec, 0 <= t <= length (vec of unit length), surely misses the
 * geom's bounding sphere or its bounding box; 1 when it may hit the geom. */
static int may_hit(const mjModel* m, const mjData* d, int g, const mjtNum* pnt,
                   const mjtNum* vec, mjtNum length) {
  const mjtNum rbound = m->geom_rbound[g];
  if (rbound <= 0) return 1; /* a plane: unbounded */
  const mjtNum* centre = d->geom_xpos + 3 * g;
  const mjtNum w[3] = {centre[0] - pnt[0], centre[1] - pnt[1], centre[2] - pnt[2]};
  const mjtNum along = w[0] * vec[0] + w[1] * vec[1] + w[2] * vec[2];
  if (along < -rbound || along > length + rbound) return 0;
  const mjtNum nearest = along < 0 ? 0 : (along > length ? length : along);
  mjtNum gap2 = 0;
  for (int k = 0; k < 3; k++) {
    mjtNum gap = w[k] - nearest * vec[k];
    gap2 += gap * gap;
  }
  if (gap2 > rbound * rbound) return 0;
  /* the box (centre offset, half sizes) in the geom's frame: the slab test on the segment */
  const mjtNum* mat = d->geom_xmat + 9 * g;
  const mjtNum* box = m->geom_aabb + 6 * g;
  mjtNum low = 0, high = length;
  for (int axis = 0; axis < 3; axis++) {
    mjtNum start = 0, direction = 0; /* the segment in the box's frame, along this axis */
    for (int k = 0; k < 3; k++) {
      start -= mat[3 * k + axis] * w[k];
      direction += mat[3 * k + axis] * vec[k];
    }
    start -= box[axis];
    const mjtNum half = box[3 + axis];
    if (fabs(direction) < mjMINVAL) {
      if (start < -half || start > half) return 0;
      continue;
    }
    mjtNum t1 = (-half - start) / direction, t2 = (half - start) / direction;
    if (t1 > t2) {
      mjtNum swap = t1;
      t1 = t2;
      t2 = swap;
    }
    low = t1 > low ? t1 : low;
    high = t2 < high ? t2 : high;
    if (low > high) return 0;
  }
  return 1;
}

static mjtNum intersect(const mjModel* m, const mjData* d, int g, const mjtNum pnt[3],
                        const mjtNum vec[3]) {
  switch (m->geom_type[g]) {
    case mjGEOM_HFIELD: return mj_rayHfield(m, d, g, pnt, vec, NULL);
    case mjGEOM_MESH: return mj_rayMesh(m, d, g, pnt, vec, NULL);
    default:
      return mju_rayGeom(d->geom_xpos + 3 * g, d->geom_xmat + 9 * g, m->geom_size + 3 * g, pnt,
                         vec, m->geom_type[g], NULL);
  }
}

void ltr_cast_rays(const mjModel* m, mjData* d, const mjtNum* pnt, const mjtNum* vec,
                   int nray, const unsigned char* groups, int bodyexclude, mjtNum cutoff,
                   mjtNum* dist) {
  mj_markStack(d);
  int* near = mj_stackAllocInt(d, m->ngeom > 0 ? m->ngeom : 1);
  int count = 0;
  for (int g = 0; g < m->ngeom; g++) { /* geoms within the cutoff of the point */
    if (ignored(m, g, groups, bodyexclude)) continue;
    if (m->geom_type[g] == mjGEOM_SDF) { /* no public ray function: MuJoCo's own casting */
      mj_freeStack(d);
      mj_multiRay(m, d, pnt, vec, groups, 1, bodyexclude, NULL, dist, NULL, nray, cutoff);
      return;
    }
    const mjtNum rbound = m->geom_rbound[g];
    if (rbound > 0) {
      const mjtNum* c = d->geom_xpos + 3 * g;
      const mjtNum dx = c[0] - pnt[0], dy = c[1] - pnt[1], dz = c[2] - pnt[2];
      const mjtNum reach = cutoff + rbound;
      if (dx * dx + dy * dy + dz * dz > reach * reach) continue;
    }
    near[count++] = g;
  }
  for (int i = 0; i < nray; i++) {
    const mjtNum* v = vec + 3 * i;
    mjtNum best = -1;
    for (int k = 0; k < count; k++) {
      const int g = near[k];
      if (!may_hit(m, d, g, pnt, v, cutoff)) continue;
      const mjtNum x = intersect(m, d, g, pnt, v);
      if (x >= 0 && (best < 0 || x < best)) best = x;
    }
    dist[i] = best;
  }
  mj_freeStack(d);
}
