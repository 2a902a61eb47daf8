/* OpenCL GA kernel: one whole search level (all its generations) in one enqueue, as one work-group whose
 * work-items breed and score the individuals (i = local id, step the group size). The population lives in
 * global memory between levels; the sort is a bitonic network over (fitness, index) in local memory. Every
 * operator is kernel/sgp_ga.h, the score is sgp_fitness.cl's: the outcome is the host GA's to the bit. */
#pragma OPENCL EXTENSION cl_khr_fp64 : enable
#pragma OPENCL FP_CONTRACT OFF

#include "sgp_fitness.cl"
#include "sgp_ga.h"

static inline void sgp_ga_load(__global const uint* g, uint out[SGP_GENES])
{
  for (int k = 0; k < SGP_GENES; ++k)
  {
    out[k] = g[k];
  }
}

static inline void sgp_ga_store(__global uint* g, const uint in[SGP_GENES])
{
  for (int k = 0; k < SGP_GENES; ++k)
  {
    g[k] = in[k];
  }
}

/* Scores the genome of individual i into fit[i], cnt[4 i]. */
static inline void sgp_ga_score(__global const double* cfg, __global const uchar* labels, const double* space,
                                uint gene_max, int points, __global const uint* genome, __global double* fit,
                                __global int* cnt)
{
  uint g[SGP_GENES];
  sgp_ga_load(genome, g);
  double t[3], q[4], w[SGP_POSE_SIZE];
  sgp_decode(space, g, gene_max, t, q);
  sgp_quat_matrix(q, w);
  w[9] = t[0];
  w[10] = t[1];
  w[11] = t[2];
  int c[SGP_COUNTS_SIZE];
  sgp_score_pose(cfg, labels, w, c);
  for (int k = 0; k < SGP_COUNTS_SIZE; ++k)
  {
    cnt[k] = c[k];
  }
  *fit = sgp_fitness_value(c[0], c[1], points, c[2], c[3], points);
}

/* Sorts indices 0..n-1 by sgp_ranks_before on fit (n2: the power of two >= n). */
static inline void sgp_ga_sort(__global const double* fit, int n, int n2, __local double* sf, __local uint* si)
{
  const int lid = get_local_id(0), ls = get_local_size(0);
  for (int i = lid; i < n2; i += ls)
  {
    sf[i] = i < n ? fit[i] : -INFINITY;
    si[i] = (uint)i;
  }
  barrier(CLK_LOCAL_MEM_FENCE);
  for (int k = 2; k <= n2; k <<= 1)
  {
    for (int j = k >> 1; j > 0; j >>= 1)
    {
      for (int i = lid; i < n2; i += ls)
      {
        const int l = i ^ j;
        if (l > i)
        {
          const int first_up = (i & k) == 0;
          const int l_first = sgp_ranks_before(sf[l], si[l], sf[i], si[i]);
          if (first_up ? l_first : !l_first)
          {
            const double tf = sf[i];
            sf[i] = sf[l];
            sf[l] = tf;
            const uint ti = si[i];
            si[i] = si[l];
            si[l] = ti;
          }
        }
      }
      barrier(CLK_LOCAL_MEM_FENCE);
    }
  }
}

__kernel void sgp_ga_level(__global const double* cfg, __global const uchar* labels, __global const uint* gu,
                           __global const double* gd, __global const double* run_in, const int num_seeds,
                           const int carry, const uint run, const int generations, const double stop_fitness,
                           const int points, __global uint* pop, __global double* fit, __global int* cnt,
                           __global double* out, const int level_out, const int final_out, const int n2,
                           __local double* sf, __local uint* si)
{
  const int lid = get_local_id(0), ls = get_local_size(0);
  const int n = (int)gu[SGP_GU_POPULATION];
  const int elite = (int)gu[SGP_GU_ELITE];
  const int immigrants = (int)gu[SGP_GU_IMMIGRANTS];
  const uint gene_max = gu[SGP_GU_GENE_MAX];
  const uint key0 = gu[SGP_GU_KEY0], key1 = gu[SGP_GU_KEY1];
  double space[SGP_SPACE_SIZE];
  for (int k = 0; k < SGP_SPACE_SIZE; ++k)
  {
    space[k] = run_in[k];
  }

  /* The starting population: the previous level's final one, or the seeds topped up with random genomes. */
  int cur = 0;
  for (int i = lid; i < n; i += ls)
  {
    uint g[SGP_GENES];
    if (carry)
    {
      for (int k = 0; k < SGP_GENES; ++k)
      {
        g[k] = (uint)out[final_out + 6 * i + k];
      }
    }
    else if (i < num_seeds)
    {
      for (int k = 0; k < SGP_GENES; ++k)
      {
        g[k] = (uint)run_in[SGP_SPACE_SIZE + 6 * i + k];
      }
    }
    else
    {
      sgp_rng r;
      sgp_rng_init(&r, key0, key1, run, 0u, (uint)i);
      sgp_random_genome(&r, space, gene_max, g);
    }
    sgp_ga_store(pop + 6 * i, g);
  }
  barrier(CLK_GLOBAL_MEM_FENCE);
  for (int i = lid; i < n; i += ls)
  {
    sgp_ga_score(cfg, labels, space, gene_max, points, pop + 6 * i, fit + i, cnt + 4 * i);
  }
  barrier(CLK_GLOBAL_MEM_FENCE);
  sgp_ga_sort(fit, n, n2, sf, si);
  if (lid == 0)
  {
    out[level_out + 1] = sf[0];
    for (int k = 0; k < SGP_GENES; ++k)
    {
      out[level_out + 1 + (generations + 1) + k] = (double)pop[6 * si[0] + k];
    }
  }

  int done = 0;
  for (int gen = 1; gen <= generations && sf[0] < stop_fitness; ++gen)
  {
    const int nxt = 1 - cur;
    __global uint* from = pop + cur * 6 * n;
    __global uint* to = pop + nxt * 6 * n;
    for (int i = lid; i < n; i += ls)
    {
      if (i < elite)
      {
        const uint s = si[i];
        for (int k = 0; k < SGP_GENES; ++k)
        {
          to[6 * i + k] = from[6 * s + k];
        }
        fit[nxt * n + i] = fit[cur * n + s];
        for (int k = 0; k < 4; ++k)
        {
          cnt[4 * (nxt * n + i) + k] = cnt[4 * (cur * n + s) + k];
        }
        continue;
      }
      sgp_rng r;
      sgp_rng_init(&r, key0, key1, run, (uint)gen, (uint)i);
      uint child[SGP_GENES];
      if (i >= n - immigrants)
      {
        sgp_random_genome(&r, space, gene_max, child);
      }
      else
      {
        const sgp_child_plan plan = sgp_plan_child(&r, gu, gd);
        uint other[SGP_GENES];
        sgp_ga_load(from + 6 * si[plan.parent], child);
        sgp_ga_load(from + 6 * si[plan.other], other);
        sgp_make_child(&r, &plan, gu, gd, space, child, other);
      }
      sgp_ga_store(to + 6 * i, child);
    }
    barrier(CLK_GLOBAL_MEM_FENCE | CLK_LOCAL_MEM_FENCE);
    for (int i = lid; i < n; i += ls)
    {
      if (i >= elite)
      {
        sgp_ga_score(cfg, labels, space, gene_max, points, to + 6 * i, fit + nxt * n + i, cnt + 4 * (nxt * n + i));
      }
    }
    barrier(CLK_GLOBAL_MEM_FENCE);
    cur = nxt;
    sgp_ga_sort(fit + cur * n, n, n2, sf, si);
    if (lid == 0)
    {
      out[level_out + 1 + gen] = sf[0];
      for (int k = 0; k < SGP_GENES; ++k)
      {
        out[level_out + 1 + (generations + 1) + 6 * gen + k] = (double)pop[cur * 6 * n + 6 * si[0] + k];
      }
    }
    done = gen;
  }

  /* The final population, sorted, for the host and for the next level. */
  __global const uint* last = pop + cur * 6 * n;
  barrier(CLK_GLOBAL_MEM_FENCE);
  for (int i = lid; i < n; i += ls)
  {
    const uint s = si[i];
    for (int k = 0; k < SGP_GENES; ++k)
    {
      out[final_out + 6 * i + k] = (double)last[6 * s + k];
    }
    out[final_out + 6 * n + i] = fit[cur * n + s];
  }
  if (lid == 0)
  {
    out[level_out] = (double)done;
    for (int k = 0; k < 4; ++k)
    {
      out[final_out + 7 * n + k] = (double)cnt[4 * (cur * n + si[0]) + k];
    }
  }
}
