/* The genetic search's operators in plain C, one source for every backend: the CPU GA (C++), the OpenCL GA
 * kernel (sgp_ga.cl) and the Vitis HLS GA (sgp_ga_hls.cpp) compile this same file, so a population bred on
 * any of them is bit-identical for the same seed. Only +, -, *, / and sqrt (correctly rounded in IEEE double
 * on every target) and integer operations are used; no libm call whose last bit could differ. Build every
 * includer with floating-point contraction off (-ffp-contract=off; OpenCL: #pragma OPENCL FP_CONTRACT OFF).
 *
 * Random numbers: Philox4x32-10 (Salmon et al., "Parallel random numbers: as easy as 1, 2, 3", SC 2011),
 * keyed by the seed, with the counter (draw block, individual, generation, run): every individual of every
 * generation has its own stream, so the work-items of a device breed their children independently.
 *
 * Genome: 6 genes of bits_per_gene bits (x, y, z, n1, n2, n3 over a search space, see GeneticSearch). */
#ifndef SGP_GA_H
#define SGP_GA_H

#ifdef __OPENCL_VERSION__
typedef uint sgp_u32;
typedef ulong sgp_u64;
#define SGP_GLOBAL __global
#else
#include <math.h>
#include <stdint.h>
typedef uint32_t sgp_u32;
typedef uint64_t sgp_u64;
#define SGP_GLOBAL
#endif

#define SGP_GENES 6
#define SGP_GA_MAX_BITS 180 /* 6 genes x 30 bits */
#define SGP_GA_MAX_ANCHORS 16
#define SGP_HLS_GA_MAX_POP 1024 /* the HLS GA's BRAM population and sort-network width */

/* The GA's integer configuration (sgp_u32[SGP_GU_SIZE]). */
#define SGP_GU_POPULATION 0
#define SGP_GU_ELITE 1
#define SGP_GU_BITS 2
#define SGP_GU_TOTAL_BITS 3
#define SGP_GU_IMMIGRANTS 4 /* the last `immigrants` children of each generation are random genomes */
#define SGP_GU_PARENTS 5    /* children descend from the best `parents` individuals */
#define SGP_GU_NUM_ANCHORS 6
#define SGP_GU_MUTATE 7 /* 0: no bit mutation */
#define SGP_GU_KEY0 8
#define SGP_GU_KEY1 9
#define SGP_GU_GENE_MAX 10
#define SGP_GU_FLIP 16 /* [k], k = 1..total_bits: a gap between flips is >= k iff a draw < this (2^32 (1-p)^k) */
#define SGP_GU_SIZE (SGP_GU_FLIP + SGP_GA_MAX_BITS + 4)

/* The GA's real configuration (double[SGP_GD_SIZE]). */
#define SGP_GD_CROSSOVER 0
#define SGP_GD_ANCHOR_RATE 1
#define SGP_GD_ANCHOR_TAN 2 /* tan(anchor_max_angle / 2): the turn's half-angle tangent is uniform below it */
#define SGP_GD_ANCHORS 3    /* x, y, z per anchor, object frame */
#define SGP_GD_SIZE (SGP_GD_ANCHORS + 3 * SGP_GA_MAX_ANCHORS)

/* A search space (double[SGP_SPACE_SIZE]): lo[6], hi[6], then 1 for frustum mode (genes 0, 1 are x/z, y/z). */
#define SGP_SPACE_LO 0
#define SGP_SPACE_HI 6
#define SGP_SPACE_FRUSTUM 12
#define SGP_SPACE_SIZE 13

/* What a device GA writes per request (doubles, one read at the end): per level, at the level's offset,
 * the generations run, the best fitness per generation (generations + 1 slots) and the best genome per
 * generation; after the last level the final population (sorted, 6 genes each), its fitness and the best
 * individual's 4 counts. */
#define SGP_GA_LEVEL_OUT_SIZE(generations) (1 + 7 * ((generations) + 1))
#define SGP_GA_FINAL_OUT_SIZE(population) (7 * (population) + 4)
/* What goes in per request (doubles): the space, then the seeds' genes. */
#define SGP_GA_RUN_IN_SIZE(population) (SGP_SPACE_SIZE + 6 * (population))

/* ---- Philox4x32-10 ---- */
typedef struct
{
  sgp_u32 key0, key1;
  sgp_u32 ctr[4];
  sgp_u32 buf[4];
  int left;
} sgp_rng;

static inline void sgp_philox4x32_10(const sgp_u32 ctr_in[4], sgp_u32 key0, sgp_u32 key1, sgp_u32 out[4])
{
  sgp_u32 c0 = ctr_in[0], c1 = ctr_in[1], c2 = ctr_in[2], c3 = ctr_in[3];
  for (int round = 0; round < 10; ++round)
  {
    const sgp_u64 p0 = (sgp_u64)0xD2511F53u * (sgp_u64)c0;
    const sgp_u64 p1 = (sgp_u64)0xCD9E8D57u * (sgp_u64)c2;
    const sgp_u32 n0 = (sgp_u32)(p1 >> 32) ^ c1 ^ key0;
    const sgp_u32 n1 = (sgp_u32)p1;
    const sgp_u32 n2 = (sgp_u32)(p0 >> 32) ^ c3 ^ key1;
    const sgp_u32 n3 = (sgp_u32)p0;
    c0 = n0;
    c1 = n1;
    c2 = n2;
    c3 = n3;
    key0 += 0x9E3779B9u;
    key1 += 0xBB67AE85u;
  }
  out[0] = c0;
  out[1] = c1;
  out[2] = c2;
  out[3] = c3;
}

/* The stream of one individual in one generation of one run. */
static inline void sgp_rng_init(sgp_rng* r, sgp_u32 key0, sgp_u32 key1, sgp_u32 run, sgp_u32 generation,
                                sgp_u32 individual)
{
  r->key0 = key0;
  r->key1 = key1;
  r->ctr[0] = 0u;
  r->ctr[1] = individual;
  r->ctr[2] = generation;
  r->ctr[3] = run;
  r->left = 0;
}

static inline sgp_u32 sgp_u32_draw(sgp_rng* r)
{
  if (r->left == 0)
  {
    sgp_philox4x32_10(r->ctr, r->key0, r->key1, r->buf);
    r->ctr[0] += 1u;
    r->left = 4;
  }
  r->left -= 1;
  return r->buf[3 - r->left];
}

/* Uniform in [0, 1) with 53 random bits: exact in double everywhere. */
static inline double sgp_uniform(sgp_rng* r)
{
  const sgp_u64 hi = (sgp_u64)sgp_u32_draw(r);
  const sgp_u64 lo = (sgp_u64)sgp_u32_draw(r);
  return (double)((hi << 21) | (lo >> 11)) * (1.0 / 9007199254740992.0);
}

/* Uniform in {0, ..., n - 1}. */
static inline sgp_u32 sgp_below(sgp_rng* r, sgp_u32 n) { return (sgp_u32)(((sgp_u64)sgp_u32_draw(r) * n) >> 32); }

/* ---- Quaternions (w, x, y, z) and poses ---- */
static inline void sgp_quat_normalize(double q[4])
{
  const double n = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  if (n > 0.0)
  {
    const double s = sqrt(n);
    q[0] = q[0] / s;
    q[1] = q[1] / s;
    q[2] = q[2] / s;
    q[3] = q[3] / s;
  }
}

/* Row-major rotation matrix of the normalized q: what every fitness backend projects with. */
static inline void sgp_quat_matrix(const double q_in[4], double R[9])
{
  double q[4] = {q_in[0], q_in[1], q_in[2], q_in[3]};
  sgp_quat_normalize(q);
  const double tx = 2.0 * q[1], ty = 2.0 * q[2], tz = 2.0 * q[3];
  const double twx = tx * q[0], twy = ty * q[0], twz = tz * q[0];
  const double txx = tx * q[1], txy = ty * q[1], txz = tz * q[1];
  const double tyy = ty * q[2], tyz = tz * q[2], tzz = tz * q[3];
  R[0] = 1.0 - (tyy + tzz);
  R[1] = txy - twz;
  R[2] = txz + twy;
  R[3] = txy + twz;
  R[4] = 1.0 - (txx + tzz);
  R[5] = tyz - twx;
  R[6] = txz - twy;
  R[7] = tyz + twx;
  R[8] = 1.0 - (txx + tyy);
}

/* Gene value of an integer gene. */
static inline double sgp_gene_value(const double* space, int i, sgp_u32 g, sgp_u32 gene_max)
{
  return space[SGP_SPACE_LO + i] + (space[SGP_SPACE_HI + i] - space[SGP_SPACE_LO + i]) * (double)g / (double)gene_max;
}

/* Genome -> position t and quaternion q (w >= 0; a vector part beyond the unit ball is scaled onto it). */
static inline void sgp_decode(const double* space, const sgp_u32 g[SGP_GENES], sgp_u32 gene_max, double t[3],
                              double q[4])
{
  double v[SGP_GENES];
  for (int i = 0; i < SGP_GENES; ++i)
  {
    v[i] = sgp_gene_value(space, i, g[i], gene_max);
  }
  const double z = v[2];
  if (space[SGP_SPACE_FRUSTUM] != 0.0)
  {
    t[0] = v[0] * z;
    t[1] = v[1] * z;
  }
  else
  {
    t[0] = v[0];
    t[1] = v[1];
  }
  t[2] = z;
  const double n2 = v[3] * v[3] + v[4] * v[4] + v[5] * v[5];
  if (n2 >= 1.0)
  {
    const double s = sqrt(n2);
    q[0] = 0.0;
    q[1] = v[3] / s;
    q[2] = v[4] / s;
    q[3] = v[5] / s;
  }
  else
  {
    q[0] = sqrt(1.0 - n2);
    q[1] = v[3];
    q[2] = v[4];
    q[3] = v[5];
  }
}

/* Pose -> genome, each gene clamped into the space and rounded to the nearest level (halves away from 0). */
static inline void sgp_encode(const double* space, const double t[3], const double q_in[4], sgp_u32 gene_max,
                              sgp_u32 g[SGP_GENES])
{
  double q[4] = {q_in[0], q_in[1], q_in[2], q_in[3]};
  sgp_quat_normalize(q);
  const double sign = q[0] < 0.0 ? -1.0 : 1.0;
  double v[SGP_GENES] = {t[0], t[1], t[2], sign * q[1], sign * q[2], sign * q[3]};
  if (space[SGP_SPACE_FRUSTUM] != 0.0 && t[2] > 0.0)
  {
    v[0] = t[0] / t[2];
    v[1] = t[1] / t[2];
  }
  for (int i = 0; i < SGP_GENES; ++i)
  {
    const double lo = space[SGP_SPACE_LO + i], hi = space[SGP_SPACE_HI + i];
    double x = lo < v[i] ? v[i] : lo;
    x = x < hi ? x : hi;
    const double span = hi - lo;
    const double f = span > 0.0 ? (x - lo) / span : 0.0;
    const double y = f * (double)gene_max;
    double r = floor(y);
    if (y - r >= 0.5)
    {
      r += 1.0;
    }
    g[i] = (sgp_u32)r;
  }
}

/* ---- Operators ---- */

/* A random genome whose orientation genes lie in the unit ball (drawn again up to 15 times: half of the cube
 * [-1, 1]^3 lies outside it and would decode to 180-degree turns). */
static inline void sgp_random_genome(sgp_rng* r, const double* space, sgp_u32 gene_max, sgp_u32 g[SGP_GENES])
{
  for (int i = 0; i < SGP_GENES; ++i)
  {
    g[i] = sgp_u32_draw(r) & gene_max;
  }
  for (int attempt = 0; attempt < 16; ++attempt)
  {
    double n2 = 0.0;
    for (int i = 3; i < SGP_GENES; ++i)
    {
      const double v = sgp_gene_value(space, i, g[i], gene_max);
      n2 += v * v;
    }
    if (n2 <= 1.0)
    {
      break;
    }
    for (int i = 3; i < SGP_GENES; ++i)
    {
      g[i] = sgp_u32_draw(r) & gene_max;
    }
  }
}

/* What a child of the generation is made from, drawn before any genome is read (a device fetches the two
 * parents, then calls sgp_make_child). */
typedef struct
{
  sgp_u32 parent; /* rank of the parent among the sorted population (< parents) */
  sgp_u32 other;  /* rank of the second parent of a crossover */
  int anchored;   /* 1: an anchored turn of the parent instead of crossover and mutation */
  int crossover;
  sgp_u32 mask; /* bit g set: gene g comes from the other parent */
} sgp_child_plan;

static inline sgp_child_plan sgp_plan_child(sgp_rng* r, SGP_GLOBAL const sgp_u32* gu, SGP_GLOBAL const double* gd)
{
  sgp_child_plan p;
  const sgp_u32 parents = gu[SGP_GU_PARENTS];
  p.parent = sgp_below(r, parents);
  const double a = sgp_uniform(r);
  p.anchored = gu[SGP_GU_NUM_ANCHORS] > 0u && a < gd[SGP_GD_ANCHOR_RATE];
  p.crossover = sgp_uniform(r) < gd[SGP_GD_CROSSOVER];
  p.other = sgp_below(r, parents);
  p.mask = sgp_u32_draw(r) & 63u;
  return p;
}

/* The gap to the next flipped bit: P(gap >= k) = (1 - mutation_rate)^k, by bisection in the threshold table. */
static inline int sgp_flip_gap(sgp_rng* r, SGP_GLOBAL const sgp_u32* gu)
{
  const int total = (int)gu[SGP_GU_TOTAL_BITS];
  const sgp_u32 x = sgp_u32_draw(r);
  int gap = 0;
  for (int step = 128; step > 0; step >>= 1)
  {
    if (gap + step <= total && x < gu[SGP_GU_FLIP + gap + step])
    {
      gap += step;
    }
  }
  return gap;
}

/* Turns the pose of `g` about one anchor (a sphere centre, which stays in place) by a random rotation. */
static inline void sgp_anchored_turn(sgp_rng* r, SGP_GLOBAL const sgp_u32* gu, SGP_GLOBAL const double* gd,
                                     const double* space, sgp_u32 g[SGP_GENES])
{
  const sgp_u32 gene_max = gu[SGP_GU_GENE_MAX];
  double t[3], q[4], R[9];
  sgp_decode(space, g, gene_max, t, q);
  sgp_quat_matrix(q, R);
  const sgp_u32 k = sgp_below(r, gu[SGP_GU_NUM_ANCHORS]);
  const double ax = gd[SGP_GD_ANCHORS + 3 * k], ay = gd[SGP_GD_ANCHORS + 3 * k + 1],
               az = gd[SGP_GD_ANCHORS + 3 * k + 2];
  const double pivot[3] = {R[0] * ax + R[1] * ay + R[2] * az + t[0], R[3] * ax + R[4] * ay + R[5] * az + t[1],
                           R[6] * ax + R[7] * ay + R[8] * az + t[2]};
  double axis[3];
  axis[0] = sgp_uniform(r) - 0.5;
  axis[1] = sgp_uniform(r) - 0.5;
  axis[2] = sgp_uniform(r) - 0.5;
  const double len2 = axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2];
  if (len2 > 1e-18)
  {
    const double len = sqrt(len2);
    axis[0] = axis[0] / len;
    axis[1] = axis[1] / len;
    axis[2] = axis[2] / len;
  }
  else
  {
    axis[0] = 0.0;
    axis[1] = 0.0;
    axis[2] = 1.0;
  }
  /* A turn by 2 atan(s) about the axis: the quaternion (1, s axis) / sqrt(1 + s^2), no trigonometry. */
  const double s = sgp_uniform(r) * gd[SGP_GD_ANCHOR_TAN];
  const double c = 1.0 / sqrt(1.0 + s * s);
  const double u[4] = {c, s * c * axis[0], s * c * axis[1], s * c * axis[2]};
  double nq[4];
  nq[0] = u[0] * q[0] - (u[1] * q[1] + u[2] * q[2] + u[3] * q[3]);
  nq[1] = u[0] * q[1] + q[0] * u[1] + (u[2] * q[3] - u[3] * q[2]);
  nq[2] = u[0] * q[2] + q[0] * u[2] + (u[3] * q[1] - u[1] * q[3]);
  nq[3] = u[0] * q[3] + q[0] * u[3] + (u[1] * q[2] - u[2] * q[1]);
  sgp_quat_normalize(nq);
  double U[9];
  sgp_quat_matrix(u, U);
  const double d[3] = {t[0] - pivot[0], t[1] - pivot[1], t[2] - pivot[2]};
  const double nt[3] = {pivot[0] + (U[0] * d[0] + U[1] * d[1] + U[2] * d[2]),
                        pivot[1] + (U[3] * d[0] + U[4] * d[1] + U[5] * d[2]),
                        pivot[2] + (U[6] * d[0] + U[7] * d[1] + U[8] * d[2])};
  sgp_encode(space, nt, nq, gene_max, g);
}

/* The child of `plan`: `child` holds the first parent's genome on entry, `other` the second's. */
static inline void sgp_make_child(sgp_rng* r, const sgp_child_plan* plan, SGP_GLOBAL const sgp_u32* gu,
                                  SGP_GLOBAL const double* gd, const double* space, sgp_u32 child[SGP_GENES],
                                  const sgp_u32 other[SGP_GENES])
{
  if (plan->anchored)
  {
    sgp_anchored_turn(r, gu, gd, space, child);
    return;
  }
  if (plan->crossover)
  {
    for (int g = 0; g < SGP_GENES; ++g)
    {
      if ((plan->mask >> g) & 1u)
      {
        child[g] = other[g];
      }
    }
  }
  if (gu[SGP_GU_MUTATE] == 0u)
  {
    return;
  }
  /* Each bit flips with probability mutation_rate, independently, drawn as geometric gaps between flips. */
  const int total = (int)gu[SGP_GU_TOTAL_BITS];
  const int bits = (int)gu[SGP_GU_BITS];
  for (int pos = sgp_flip_gap(r, gu); pos < total; pos += 1 + sgp_flip_gap(r, gu))
  {
    child[pos / bits] ^= 1u << (pos % bits);
  }
}

/* Fitness from counts (paper Eq. 3): the mean over both cameras of (inner hits - outer hits) / points. */
static inline double sgp_fitness_value(int in0, int out0, int points0, int in1, int out1, int points1)
{
  const double f0 = points0 > 0 ? (double)(in0 - out0) / (double)points0 : 0.0;
  const double f1 = points1 > 0 ? (double)(in1 - out1) / (double)points1 : 0.0;
  return 0.5 * (f0 + f1);
}

/* The population's order: higher fitness first, ties by index (a stable sort, and a bitonic network's key). */
static inline int sgp_ranks_before(double fa, sgp_u32 ia, double fb, sgp_u32 ib)
{
  return fa > fb || (fa == fb && ia < ib);
}

#ifndef __OPENCL_VERSION__
#ifdef __cplusplus
extern "C"
{
#endif
  /* The Vitis HLS GA kernel (sgp_ga_hls.cpp): one search level; the layout of every buffer is above. */
  void sgp_ga(const double* config, const unsigned char* labels, const sgp_u32* gu, const double* gd,
              const double* run_in, int num_seeds, int carry, sgp_u32 run, int generations, double stop_fitness,
              int points, double* out, int level_out, int final_out);
#ifdef __cplusplus
}
#endif
#endif

#endif
