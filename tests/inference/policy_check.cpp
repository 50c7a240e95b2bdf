// Runs the C++ policy on inputs written by test_policy.py (raw float32 files) and writes its
// outputs next to them, for the PyTorch reference to compare.
// usage: policy_check WEIGHTS DIR
#include <cstdio>
#include <fstream>
#include <iostream>
#include <vector>

#include "omnidp/inference/policy.hpp"

using omnidp::inference::Matrix;

static std::vector<float> read_floats(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read " + path);
  std::vector<float> v;
  float x;
  while (f.read(reinterpret_cast<char*>(&x), 4)) v.push_back(x);
  return v;
}

static void write_floats(const std::string& path, const float* data, size_t n) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(n * 4));
}

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: policy_check WEIGHTS DIR\n";
    return 2;
  }
  try {
    const auto policy = omnidp::inference::Policy::load(argv[1]);
    const auto& c = policy.config();
    const std::string dir = argv[2];
    const auto p = read_floats(dir + "/points.f32"), s = read_floats(dir + "/state.f32"),
               n = read_floats(dir + "/noise.f32");
    const Matrix points = Eigen::Map<const Matrix>(p.data(), c.frames * c.points, 3);
    const Matrix noise = Eigen::Map<const Matrix>(n.data(), c.horizon, c.action_dim);
    const Eigen::VectorXf g = policy.global_cond(points, s);
    write_floats(dir + "/global.cpp.f32", g.data(), static_cast<size_t>(g.size()));
    const Matrix d = policy.denoise(noise, 50, g);
    write_floats(dir + "/denoise.cpp.f32", d.data(), static_cast<size_t>(d.size()));
    const Matrix a = policy.sample(points, s, noise);
    write_floats(dir + "/sample.cpp.f32", a.data(), static_cast<size_t>(a.size()));
  } catch (const std::exception& e) {
    std::cerr << "policy_check: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
