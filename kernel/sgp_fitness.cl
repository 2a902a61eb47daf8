/* OpenCL fitness kernel: one work-item per individual (sgp_score_pose is also the GA kernel's score). Same counts as the CPU reference: the arithmetic is
 * the reference's (projection in double, point coordinates in float), in the same order, with contraction
 * into FMA switched off. Layout: sgp_fitness.h. */
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#pragma OPENCL FP_CONTRACT OFF

#ifndef SGP_FITNESS_CL
#define SGP_FITNESS_CL
#include "sgp_fitness.h"

/* Hits of one area's points of one sphere: pointCoordinate, (c + r * o) + 0.5 in float from the double centre,
 * radius and offset. Branch-free (a point outside the image reads pixel 0 and does not count), so the
 * compiler can vectorize it over the points. */
static inline int sgp_count_area(__global const uchar* img, int width, int height, uchar bit, float uf, float vf,
                                 float rxf, float ryf, __global const double* ox, __global const double* oy, int n)
{
  const float fw = (float)width, fh = (float)height;
  int hits = 0;
  for (int j = 0; j < n; ++j)
  {
    const float uu = uf + rxf * (float)ox[j] + 0.5f;
    const float vv = vf + ryf * (float)oy[j] + 0.5f;
    const int in = (uu >= 0.0f) & (vv >= 0.0f) & (uu < fw) & (vv < fh);
    const int at = in ? (int)vv * width + (int)uu : 0;
    const uchar label = img[at];
    hits += in & ((label & bit) != 0);
  }
  return hits;
}

/* The counts of one pose w (R row-major, t) into out[SGP_COUNTS_SIZE]: what both the fitness kernel and the GA
 * kernel (sgp_ga.cl) score with. */
static inline void sgp_score_pose(__global const double* cfg, __global const uchar* labels, const double* w, int* out)
{
  const int num_spheres = (int)cfg[SGP_CFG_NUM_SPHERES];
  const int n_inner = (int)cfg[SGP_CFG_N_INNER];
  const int n_outer = (int)cfg[SGP_CFG_N_OUTER];
  /* Every (camera, sphere) first, branch-free (the compiler vectorizes the double divides and roots), then
   * the points of the valid ones. */
  float uf[2 * SGP_MAX_SPHERES], vf[2 * SGP_MAX_SPHERES], rxf[2 * SGP_MAX_SPHERES], ryf[2 * SGP_MAX_SPHERES];
  int valid[2 * SGP_MAX_SPHERES];
  for (int q = 0; q < 2 * num_spheres; ++q)
  {
    const int k = q < num_spheres ? 0 : 1, s = q - k * num_spheres;
    __global const double* cam = cfg + SGP_CFG_CAM0 + k * SGP_CFG_CAM_SIZE;
    __global const double* sp = cfg + SGP_CFG_SPHERES + s * SGP_CFG_SPHERE_SIZE;
    const double px = w[0] * sp[0] + w[1] * sp[1] + w[2] * sp[2] + w[9];
    const double py = w[3] * sp[0] + w[4] * sp[1] + w[5] * sp[2] + w[10];
    const double pz = w[6] * sp[0] + w[7] * sp[1] + w[8] * sp[2] + w[11];
    const double x = cam[0] * px + cam[1] * py + cam[2] * pz + cam[3];
    const double y = cam[4] * px + cam[5] * py + cam[6] * pz + cam[7];
    const double z = cam[8] * px + cam[9] * py + cam[10] * pz + cam[11];
    const double dx = px - cam[12], dy = py - cam[13], dz = pz - cam[14];
    const double d2 = dx * dx + dy * dy + dz * dz;
    const double r2 = sp[3] * sp[3];
    const int ok = (z > sp[3]) & (d2 > r2);
    const double zz = ok ? z : 1.0, rr = ok ? d2 - r2 : 1.0;
    const double kk = sp[3] / sqrt(rr);
    valid[q] = ok;
    uf[q] = (float)(x / zz);
    vf[q] = (float)(y / zz);
    rxf[q] = (float)(cam[0] * kk);
    ryf[q] = (float)(cam[5] * kk);
  }
  int label_offset = 0;
  for (int k = 0; k < 2; ++k)
  {
    __global const double* cam = cfg + SGP_CFG_CAM0 + k * SGP_CFG_CAM_SIZE;
    const int width = (int)cam[15], height = (int)cam[16];
    __global const uchar* img = labels + label_offset;
    int inner_hits = 0, outer_hits = 0;
    for (int s = 0; s < num_spheres; ++s)
    {
      const int q = k * num_spheres + s;
      if (!valid[q])
      {
        continue;
      }
      const uchar bit = (uchar)cfg[SGP_CFG_SPHERES + s * SGP_CFG_SPHERE_SIZE + 4];
      inner_hits += sgp_count_area(img, width, height, bit, uf[q], vf[q], rxf[q], ryf[q], cfg + SGP_CFG_INNER_X,
                                   cfg + SGP_CFG_INNER_Y, n_inner);
      outer_hits += sgp_count_area(img, width, height, bit, uf[q], vf[q], rxf[q], ryf[q], cfg + SGP_CFG_OUTER_X,
                                   cfg + SGP_CFG_OUTER_Y, n_outer);
    }
    out[2 * k] = inner_hits;
    out[2 * k + 1] = outer_hits;
    label_offset += width * height;
  }
}

__kernel void sgp_fitness(__global const double* cfg, __global const uchar* labels, __global const double* poses,
                          __global int* counts, const int num_poses)
{
  const int p = get_global_id(0);
  if (p >= num_poses)
  {
    return;
  }
  double w[SGP_POSE_SIZE];
  for (int i = 0; i < SGP_POSE_SIZE; ++i)
  {
    w[i] = poses[p * SGP_POSE_SIZE + i];
  }
  int c[SGP_COUNTS_SIZE];
  sgp_score_pose(cfg, labels, w, c);
  for (int i = 0; i < SGP_COUNTS_SIZE; ++i)
  {
    counts[p * SGP_COUNTS_SIZE + i] = c[i];
  }
}
#endif
