/* Layout of the buffers the fitness kernels exchange with the host, shared by the Vitis HLS kernel, the
 * OpenCL kernel (via -D defines of the same numbers) and the host packing code. Plain C: no host types. */
#ifndef SGP_FITNESS_H
#define SGP_FITNESS_H

#define SGP_MAX_WIDTH 1280
#define SGP_MAX_HEIGHT 800
#define SGP_MAX_SPHERES 8
#define SGP_MAX_POINTS 64 /* per area (inner or outer) and sphere */
#define SGP_MAX_POPULATION 8192

/* config[] (doubles): header, two cameras, spheres, offsets. */
#define SGP_CFG_NUM_SPHERES 0
#define SGP_CFG_N_INNER 1
#define SGP_CFG_N_OUTER 2
#define SGP_CFG_CAM0 3 /* each camera: P[12], optical centre[3], width, height */
#define SGP_CFG_CAM_SIZE 17
#define SGP_CFG_SPHERES (SGP_CFG_CAM0 + 2 * SGP_CFG_CAM_SIZE) /* each: cx, cy, cz, radius, colour bit */
#define SGP_CFG_SPHERE_SIZE 5
#define SGP_CFG_INNER_X (SGP_CFG_SPHERES + SGP_CFG_SPHERE_SIZE * SGP_MAX_SPHERES)
#define SGP_CFG_INNER_Y (SGP_CFG_INNER_X + SGP_MAX_POINTS)
#define SGP_CFG_OUTER_X (SGP_CFG_INNER_Y + SGP_MAX_POINTS)
#define SGP_CFG_OUTER_Y (SGP_CFG_OUTER_X + SGP_MAX_POINTS)
#define SGP_CFG_SIZE (SGP_CFG_OUTER_Y + SGP_MAX_POINTS)

/* poses[] (doubles): per individual the rotation matrix row-major, then t: R00 R01 R02 R10 ... R22 tx ty tz. */
#define SGP_POSE_SIZE 12
/* counts[] (int32): per individual inner hits and outer hits of the left, then of the right camera. */
#define SGP_COUNTS_SIZE 4

#ifndef __OPENCL_VERSION__
#ifdef __cplusplus
extern "C"
{
#endif
  /* The Vitis HLS kernel (sgp_fitness_hls.cpp). labels: left then right label image, row-major bytes, each
   * width x height of its camera; read into on-chip memory when load_labels != 0 (once per frame). */
  void sgp_fitness(const double* config, const unsigned char* labels, const double* poses, int* counts, int num_poses,
                   int load_labels);
#ifdef __cplusplus
}
#endif
#endif /* __OPENCL_VERSION__ */

#endif
