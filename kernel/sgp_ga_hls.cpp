// Vitis HLS kernel: one whole search level of the GA on the FPGA (the paper's next step), beside the fitness
// pipeline of sgp_fitness_hls.cpp, which it calls for every generation's scoring. Stages per generation:
//   breed (RNG + selection + crossover + mutation, pipelined over the children)
//   -> decode (genome -> R, t: the pose words the fitness pipeline reads)
//   -> score (sgp_fitness's dataflow, II = 1 per evaluation point, the label images in URAM)
//   -> rank (a bitonic sorting network over (fitness, index) in BRAM).
// The population lives in BRAM for the whole level; per level only the scalars come in (s_axilite) and the
// result area goes out (one m_axi burst). Every operator is kernel/sgp_ga.h, the same C the host GA and the
// OpenCL GA run, so C simulation (backend hls_ga_csim) breeds the host GA's populations to the bit.
#include <cmath>

#include "sgp_fitness.h"
#include "sgp_ga.h"

namespace
{
// The population of the level in BRAM (ping-pong) and its ranking.
sgp_u32 ga_pop[2][SGP_HLS_GA_MAX_POP][SGP_GENES];
double ga_fit[2][SGP_HLS_GA_MAX_POP];
int ga_cnt[2][SGP_HLS_GA_MAX_POP][4];
double sort_fit[SGP_HLS_GA_MAX_POP];
sgp_u32 sort_idx[SGP_HLS_GA_MAX_POP];
double pose_words[SGP_HLS_GA_MAX_POP * SGP_POSE_SIZE];
int counts_words[SGP_HLS_GA_MAX_POP * SGP_COUNTS_SIZE];

// Decode [first, n) into pose words (R row-major, t): what the fitness pipeline reads.
void decode_stage(const double* space, sgp_u32 gene_max, int cur, int first, int n)
{
decode_loop:
  for (int i = first; i < n; ++i)
  {
#pragma HLS PIPELINE II = 4
    double t[3], q[4], R[9];
    sgp_decode(space, ga_pop[cur][i], gene_max, t, q);
    sgp_quat_matrix(q, R);
    double* w = pose_words + (i - first) * SGP_POSE_SIZE;
    for (int k = 0; k < 9; ++k)
    {
      w[k] = R[k];
    }
    w[9] = t[0];
    w[10] = t[1];
    w[11] = t[2];
  }
}

void score_stage(const double* config, const unsigned char* labels, const double* space, sgp_u32 gene_max, int points,
                 int cur, int first, int n, int load_labels)
{
  decode_stage(space, gene_max, cur, first, n);
  sgp_fitness(config, labels, pose_words, counts_words, n - first, load_labels);
score_loop:
  for (int i = first; i < n; ++i)
  {
#pragma HLS PIPELINE II = 1
    const int* c = counts_words + (i - first) * SGP_COUNTS_SIZE;
    for (int k = 0; k < 4; ++k)
    {
      ga_cnt[cur][i][k] = c[k];
    }
    ga_fit[cur][i] = sgp_fitness_value(c[0], c[1], points, c[2], c[3], points);
  }
}

// Bitonic sorting network over n2 (a power of two) slots, padding last: log2(n2)(log2(n2)+1)/2 stages of
// n2/2 independent compare-exchanges (unrolled by 4 on the board).
void rank_stage(int cur, int n, int n2)
{
sort_init:
  for (int i = 0; i < n2; ++i)
  {
#pragma HLS PIPELINE II = 1
    sort_fit[i] = i < n ? ga_fit[cur][i] : -HUGE_VAL;
    sort_idx[i] = (sgp_u32)i;
  }
sort_k:
  for (int k = 2; k <= n2; k <<= 1)
  {
  sort_j:
    for (int j = k >> 1; j > 0; j >>= 1)
    {
    sort_i:
      for (int i = 0; i < n2; ++i)
      {
#pragma HLS PIPELINE II = 1
#pragma HLS DEPENDENCE variable = sort_fit inter false
#pragma HLS DEPENDENCE variable = sort_idx inter false
        const int l = i ^ j;
        if (l > i)
        {
          const int first_up = (i & k) == 0;
          const int l_first = sgp_ranks_before(sort_fit[l], sort_idx[l], sort_fit[i], sort_idx[i]);
          if (first_up ? l_first : !l_first)
          {
            const double tf = sort_fit[i];
            sort_fit[i] = sort_fit[l];
            sort_fit[l] = tf;
            const sgp_u32 ti = sort_idx[i];
            sort_idx[i] = sort_idx[l];
            sort_idx[l] = ti;
          }
        }
      }
    }
  }
}

void breed_stage(const sgp_u32* gu, const double* gd, const double* space, sgp_u32 run, int gen, int cur, int n)
{
  const int nxt = 1 - cur;
  const int elite = (int)gu[SGP_GU_ELITE], immigrants = (int)gu[SGP_GU_IMMIGRANTS];
breed_loop:
  for (int i = 0; i < n; ++i)
  {
#pragma HLS PIPELINE II = 8
    if (i < elite)
    {
      const sgp_u32 s = sort_idx[i];
      for (int k = 0; k < SGP_GENES; ++k)
      {
        ga_pop[nxt][i][k] = ga_pop[cur][s][k];
      }
      ga_fit[nxt][i] = ga_fit[cur][s];
      for (int k = 0; k < 4; ++k)
      {
        ga_cnt[nxt][i][k] = ga_cnt[cur][s][k];
      }
      continue;
    }
    sgp_rng r;
    sgp_rng_init(&r, gu[SGP_GU_KEY0], gu[SGP_GU_KEY1], run, (sgp_u32)gen, (sgp_u32)i);
    sgp_u32 child[SGP_GENES];
    if (i >= n - immigrants)
    {
      sgp_random_genome(&r, space, gu[SGP_GU_GENE_MAX], child);
    }
    else
    {
      const sgp_child_plan plan = sgp_plan_child(&r, gu, gd);
      sgp_u32 other[SGP_GENES];
      for (int k = 0; k < SGP_GENES; ++k)
      {
        child[k] = ga_pop[cur][sort_idx[plan.parent]][k];
        other[k] = ga_pop[cur][sort_idx[plan.other]][k];
      }
      sgp_make_child(&r, &plan, gu, gd, space, child, other);
    }
    for (int k = 0; k < SGP_GENES; ++k)
    {
      ga_pop[nxt][i][k] = child[k];
    }
  }
}

void record(double* out, int level_out, int generations, int gen, int cur)
{
  out[level_out + 1 + gen] = sort_fit[0];
  for (int k = 0; k < SGP_GENES; ++k)
  {
    out[level_out + 1 + (generations + 1) + 6 * gen + k] = (double)ga_pop[cur][sort_idx[0]][k];
  }
}
}  // namespace

extern "C" void sgp_ga(const double* config, const unsigned char* labels, const sgp_u32* gu, const double* gd,
                       const double* run_in, int num_seeds, int carry, sgp_u32 run, int generations,
                       double stop_fitness, int points, double* out, int level_out, int final_out)
{
#pragma HLS INTERFACE m_axi port = config offset = slave bundle = gmem0 depth = SGP_CFG_SIZE
#pragma HLS INTERFACE m_axi port = labels offset = slave bundle = gmem1 depth = 2 * SGP_MAX_WIDTH * SGP_MAX_HEIGHT
#pragma HLS INTERFACE m_axi port = gu offset = slave bundle = gmem0 depth = SGP_GU_SIZE
#pragma HLS INTERFACE m_axi port = gd offset = slave bundle = gmem0 depth = SGP_GD_SIZE
#pragma HLS INTERFACE m_axi port = run_in offset = slave bundle = gmem0 depth = SGP_GA_RUN_IN_SIZE(1024)
#pragma HLS INTERFACE m_axi port = out offset = slave bundle = gmem0 depth = 65536
#pragma HLS INTERFACE s_axilite port = num_seeds
#pragma HLS INTERFACE s_axilite port = carry
#pragma HLS INTERFACE s_axilite port = run
#pragma HLS INTERFACE s_axilite port = generations
#pragma HLS INTERFACE s_axilite port = stop_fitness
#pragma HLS INTERFACE s_axilite port = points
#pragma HLS INTERFACE s_axilite port = level_out
#pragma HLS INTERFACE s_axilite port = final_out
#pragma HLS INTERFACE s_axilite port = return
  const int n = (int)gu[SGP_GU_POPULATION];
  const sgp_u32 gene_max = gu[SGP_GU_GENE_MAX];
  int n2 = 1;
  while (n2 < n)
  {
    n2 <<= 1;
  }
  double space[SGP_SPACE_SIZE];
  for (int k = 0; k < SGP_SPACE_SIZE; ++k)
  {
    space[k] = run_in[k];
  }
  // The starting population: the previous level's (still in BRAM: its final ranking), or seeds and random.
  int cur = 0;
init_loop:
  for (int i = 0; i < n; ++i)
  {
    if (carry)
    {
      for (int k = 0; k < SGP_GENES; ++k)
      {
        ga_pop[1][i][k] = (sgp_u32)out[final_out + 6 * i + k];
      }
    }
    else if (i < num_seeds)
    {
      for (int k = 0; k < SGP_GENES; ++k)
      {
        ga_pop[1][i][k] = (sgp_u32)run_in[SGP_SPACE_SIZE + 6 * i + k];
      }
    }
    else
    {
      sgp_rng r;
      sgp_rng_init(&r, gu[SGP_GU_KEY0], gu[SGP_GU_KEY1], run, 0u, (sgp_u32)i);
      sgp_random_genome(&r, space, gene_max, ga_pop[1][i]);
    }
  }
copy_loop:
  for (int i = 0; i < n; ++i)
  {
    for (int k = 0; k < SGP_GENES; ++k)
    {
      ga_pop[0][i][k] = ga_pop[1][i][k];
    }
  }
  // Every level brings its own labels (a dilated copy, then the exact ones): loaded on chip once per level.
  score_stage(config, labels, space, gene_max, points, cur, 0, n, 1);
  rank_stage(cur, n, n2);
  record(out, level_out, generations, 0, cur);
  int done = 0;
generation_loop:
  for (int gen = 1; gen <= generations && sort_fit[0] < stop_fitness; ++gen)
  {
    breed_stage(gu, gd, space, run, gen, cur, n);
    cur = 1 - cur;
    score_stage(config, labels, space, gene_max, points, cur, (int)gu[SGP_GU_ELITE], n, 0);
    rank_stage(cur, n, n2);
    record(out, level_out, generations, gen, cur);
    done = gen;
  }
final_loop:
  for (int i = 0; i < n; ++i)
  {
    const sgp_u32 s = sort_idx[i];
    for (int k = 0; k < SGP_GENES; ++k)
    {
      out[final_out + 6 * i + k] = (double)ga_pop[cur][s][k];
    }
    out[final_out + 6 * n + i] = ga_fit[cur][s];
  }
  out[level_out] = (double)done;
  for (int k = 0; k < 4; ++k)
  {
    out[final_out + 7 * n + k] = (double)ga_cnt[cur][sort_idx[0]][k];
  }
}
