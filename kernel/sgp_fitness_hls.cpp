// Vitis HLS kernel: scores a population of poses against the two label images (paper Eq. 1-3 counts).
// Dataflow: read_poses -> project -> fetch -> accumulate -> write_counts, joined by hls::stream, each loop
// pipelined at II = 1 (one evaluation point per clock through project/fetch). The label images stay in
// on-chip memory (URAM) between calls; only the poses travel per generation. See kernel/README.md.
//
// The arithmetic repeats the CPU reference's, operation by operation (projectTerm / StereoRig::projectSphere
// in double, pointCoordinate in float), so C simulation gives bit-identical counts.
#include <hls_stream.h>

#include <cmath>

#include "sgp_fitness.h"

namespace
{
struct PoseWord
{
  double m[SGP_POSE_SIZE];
};

struct PointReq
{
  int cam;
  int addr;
  unsigned char bit;
  bool valid;
  bool inner;
  bool last;  // last point of this (pose, camera)
};

struct Hit
{
  bool inner_hit;
  bool outer_hit;
  bool last;
};

struct CamCounts
{
  int inner;
  int outer;
};

struct Config
{
  int num_spheres, n_inner, n_outer;
  double P[2][12], centre[2][3];
  int width[2], height[2];
  double sc[SGP_MAX_SPHERES][3], sr[SGP_MAX_SPHERES];
  unsigned char sbit[SGP_MAX_SPHERES];
  float ix[SGP_MAX_POINTS], iy[SGP_MAX_POINTS], ox[SGP_MAX_POINTS], oy[SGP_MAX_POINTS];  // rounded once
};

// On-chip copy of both label images: 2 x 1280 x 800 bytes at most (2 MB: URAM); 640x480 uses 614 KB.
unsigned char label_mem[2][SGP_MAX_WIDTH * SGP_MAX_HEIGHT];

void load_config(const double* config, Config& c)
{
  c.num_spheres = static_cast<int>(config[SGP_CFG_NUM_SPHERES]);
  c.n_inner = static_cast<int>(config[SGP_CFG_N_INNER]);
  c.n_outer = static_cast<int>(config[SGP_CFG_N_OUTER]);
  for (int k = 0; k < 2; ++k)
  {
    const double* cam = config + SGP_CFG_CAM0 + k * SGP_CFG_CAM_SIZE;
    for (int i = 0; i < 12; ++i)
    {
      c.P[k][i] = cam[i];
    }
    for (int i = 0; i < 3; ++i)
    {
      c.centre[k][i] = cam[12 + i];
    }
    c.width[k] = static_cast<int>(cam[15]);
    c.height[k] = static_cast<int>(cam[16]);
  }
  for (int s = 0; s < SGP_MAX_SPHERES; ++s)
  {
    const double* sp = config + SGP_CFG_SPHERES + s * SGP_CFG_SPHERE_SIZE;
    c.sc[s][0] = sp[0];
    c.sc[s][1] = sp[1];
    c.sc[s][2] = sp[2];
    c.sr[s] = sp[3];
    c.sbit[s] = static_cast<unsigned char>(sp[4]);
  }
  for (int i = 0; i < SGP_MAX_POINTS; ++i)
  {
    c.ix[i] = static_cast<float>(config[SGP_CFG_INNER_X + i]);
    c.iy[i] = static_cast<float>(config[SGP_CFG_INNER_Y + i]);
    c.ox[i] = static_cast<float>(config[SGP_CFG_OUTER_X + i]);
    c.oy[i] = static_cast<float>(config[SGP_CFG_OUTER_Y + i]);
  }
}

void load_labels_to_chip(const unsigned char* labels, const Config& c)
{
  int offset = 0;
  for (int k = 0; k < 2; ++k)
  {
    const int n = c.width[k] * c.height[k];
  load_label_loop:
    for (int i = 0; i < n; ++i)
    {
#pragma HLS PIPELINE II = 1
      label_mem[k][i] = labels[offset + i];
    }
    offset += n;
  }
}

void read_poses(const double* poses, int num_poses, hls::stream<PoseWord>& out)
{
read_pose_loop:
  for (int p = 0; p < num_poses; ++p)
  {
#pragma HLS PIPELINE II = 12
    PoseWord w;
    for (int i = 0; i < SGP_POSE_SIZE; ++i)
    {
      w.m[i] = poses[p * SGP_POSE_SIZE + i];
    }
    out.write(w);
  }
}

void project(const Config& c, int num_poses, hls::stream<PoseWord>& in, hls::stream<PointReq>& out)
{
  const int per_sphere = c.n_inner + c.n_outer;
pose_loop:
  for (int p = 0; p < num_poses; ++p)
  {
    const PoseWord w = in.read();
  cam_loop:
    for (int k = 0; k < 2; ++k)
    {
    sphere_loop:
      for (int s = 0; s < c.num_spheres; ++s)
      {
        // Sphere centre in the left frame, then in camera k's image (same operation order as the CPU).
        const double* R = w.m;
        const double px = R[0] * c.sc[s][0] + R[1] * c.sc[s][1] + R[2] * c.sc[s][2] + w.m[9];
        const double py = R[3] * c.sc[s][0] + R[4] * c.sc[s][1] + R[5] * c.sc[s][2] + w.m[10];
        const double pz = R[6] * c.sc[s][0] + R[7] * c.sc[s][1] + R[8] * c.sc[s][2] + w.m[11];
        const double* P = c.P[k];
        const double x = P[0] * px + P[1] * py + P[2] * pz + P[3];
        const double y = P[4] * px + P[5] * py + P[6] * pz + P[7];
        const double z = P[8] * px + P[9] * py + P[10] * pz + P[11];
        const double u = x / z, v = y / z;
        const double dx = px - c.centre[k][0], dy = py - c.centre[k][1], dz = pz - c.centre[k][2];
        const double d2 = dx * dx + dy * dy + dz * dz;
        const double r2 = c.sr[s] * c.sr[s];
        const bool visible = (z > c.sr[s]) && (d2 > r2);
        const double kk = visible ? c.sr[s] / std::sqrt(d2 - r2) : 0.0;
        const double rx = P[0] * kk, ry = P[5] * kk;
        // The point datapath is float (pointCoordinate): one float multiply and two adds per coordinate.
        const float uf = static_cast<float>(u), vf = static_cast<float>(v), rxf = static_cast<float>(rx),
                    ryf = static_cast<float>(ry);
      point_loop:
        for (int i = 0; i < per_sphere; ++i)
        {
#pragma HLS PIPELINE II = 1
          const bool inner = i < c.n_inner;
          const int j = inner ? i : i - c.n_inner;
          const float uu = uf + rxf * (inner ? c.ix[j] : c.ox[j]) + 0.5f;
          const float vv = vf + ryf * (inner ? c.iy[j] : c.oy[j]) + 0.5f;
          PointReq r;
          r.cam = k;
          r.valid = visible && uu >= 0.0f && vv >= 0.0f && uu < static_cast<float>(c.width[k]) &&
                    vv < static_cast<float>(c.height[k]);
          r.addr = r.valid ? static_cast<int>(vv) * c.width[k] + static_cast<int>(uu) : 0;
          r.bit = c.sbit[s];
          r.inner = inner;
          r.last = (s == c.num_spheres - 1) && (i == per_sphere - 1);
          out.write(r);
        }
      }
    }
  }
}

void fetch(int total_points, hls::stream<PointReq>& in, hls::stream<Hit>& out)
{
fetch_loop:
  for (int n = 0; n < total_points; ++n)
  {
#pragma HLS PIPELINE II = 1
    const PointReq r = in.read();
    const bool hit = r.valid && (label_mem[r.cam][r.addr] & r.bit) != 0;
    Hit h;
    h.inner_hit = hit && r.inner;
    h.outer_hit = hit && !r.inner;
    h.last = r.last;
    out.write(h);
  }
}

void accumulate(int total_points, hls::stream<Hit>& in, hls::stream<CamCounts>& out)
{
  int inner = 0, outer = 0;
accumulate_loop:
  for (int n = 0; n < total_points; ++n)
  {
#pragma HLS PIPELINE II = 1
    const Hit h = in.read();
    inner += h.inner_hit;
    outer += h.outer_hit;
    if (h.last)
    {
      out.write(CamCounts{inner, outer});
      inner = 0;
      outer = 0;
    }
  }
}

void write_counts(int num_poses, hls::stream<CamCounts>& in, int* counts)
{
write_loop:
  for (int p = 0; p < num_poses; ++p)
  {
#pragma HLS PIPELINE II = 2
    for (int k = 0; k < 2; ++k)
    {
      const CamCounts c = in.read();
      counts[p * SGP_COUNTS_SIZE + 2 * k] = c.inner;
      counts[p * SGP_COUNTS_SIZE + 2 * k + 1] = c.outer;
    }
  }
}

void score(const Config& c, const double* poses, int* counts, int num_poses)
{
#pragma HLS DATAFLOW
  hls::stream<PoseWord> s_pose("s_pose");
  hls::stream<PointReq> s_point("s_point");
  hls::stream<Hit> s_hit("s_hit");
  hls::stream<CamCounts> s_counts("s_counts");
#pragma HLS STREAM variable = s_point depth = 64
#pragma HLS STREAM variable = s_hit depth = 64
  const int total_points = num_poses * 2 * c.num_spheres * (c.n_inner + c.n_outer);
  read_poses(poses, num_poses, s_pose);
  project(c, num_poses, s_pose, s_point);
  fetch(total_points, s_point, s_hit);
  accumulate(total_points, s_hit, s_counts);
  write_counts(num_poses, s_counts, counts);
}
}  // namespace

extern "C" void sgp_fitness(const double* config, const unsigned char* labels, const double* poses, int* counts,
                            int num_poses, int load_labels)
{
#pragma HLS INTERFACE m_axi port = config offset = slave bundle = gmem0 depth = SGP_CFG_SIZE
#pragma HLS INTERFACE m_axi port = labels offset = slave bundle = gmem1 depth = 2 * SGP_MAX_WIDTH * SGP_MAX_HEIGHT
#pragma HLS INTERFACE m_axi port = poses offset = slave bundle = gmem0 depth = SGP_POSE_SIZE * SGP_MAX_POPULATION
#pragma HLS INTERFACE m_axi port = counts offset = slave bundle = gmem0 depth = SGP_COUNTS_SIZE * SGP_MAX_POPULATION
#pragma HLS INTERFACE s_axilite port = num_poses
#pragma HLS INTERFACE s_axilite port = load_labels
#pragma HLS INTERFACE s_axilite port = return
#pragma HLS BIND_STORAGE variable = label_mem type = ram_2p impl = uram
  static Config cfg;
  load_config(config, cfg);
  if (load_labels)
  {
    load_labels_to_chip(labels, cfg);
  }
  if (num_poses > 0 && num_poses <= SGP_MAX_POPULATION)
  {
    score(cfg, poses, counts, num_poses);
  }
}
