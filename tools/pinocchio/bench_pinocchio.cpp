// Pinocchio side of `bench_rbd --vs-pinocchio`: times the same algorithms as quad_model on the
// same Go1 model and the same configurations, with the same method (each sample is the mean of a
// batch of consecutive calls over consecutive configurations), and prints one JSON line.
//
// Built header-only (with -O3 -march=native) by bench_rbd; the model comes from Pinocchio's text
// serialization written by the Python binding, because the wheel's prebuilt URDF parser cannot be
// linked into a -march=native build safely (Eigen's alignment differs between the two).
//
// Usage: bench_pinocchio MODEL.txt CONFIGS.txt SAMPLES BATCH
//   CONFIGS.txt: first line N, then N lines of q (19) v (18) a (18) in Pinocchio's joint order,
//   then 4 foot frame names.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <string>
#include <vector>

#include "pinocchio/multibody.hpp"
#include "pinocchio/algorithm/center-of-mass.hpp"
#include "pinocchio/algorithm/crba.hpp"
#include "pinocchio/algorithm/frames.hpp"
#include "pinocchio/algorithm/jacobian.hpp"
#include "pinocchio/algorithm/kinematics.hpp"
#include "pinocchio/algorithm/rnea.hpp"
#include "pinocchio/serialization.hpp"

namespace pin = pinocchio;

struct Stats {
  double p50, p99, max;
};

static Stats percentiles(std::vector<double> s) {
  std::sort(s.begin(), s.end());
  auto rank = [&](double p) {
    size_t k = static_cast<size_t>(std::ceil(p / 100.0 * s.size()));
    k = std::min(std::max<size_t>(k, 1), s.size());
    return s[k - 1];
  };
  return {rank(50.0), rank(99.0), s.back()};
}

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s MODEL.txt CONFIGS.txt SAMPLES BATCH\n", argv[0]);
    return 2;
  }
  pin::Model model;
  model.loadFromText(argv[1]);
  pin::Data data(model);
  std::ifstream in(argv[2]);
  size_t n = 0;
  in >> n;
  std::vector<Eigen::VectorXd> qs(n, Eigen::VectorXd(model.nq)), vs(n, Eigen::VectorXd(model.nv)), as(n, Eigen::VectorXd(model.nv));
  for (size_t i = 0; i < n; ++i) {
    for (int k = 0; k < model.nq; ++k) in >> qs[i][k];
    for (int k = 0; k < model.nv; ++k) in >> vs[i][k];
    for (int k = 0; k < model.nv; ++k) in >> as[i][k];
  }
  std::vector<pin::FrameIndex> feet;
  for (int f = 0; f < 4; ++f) {
    std::string name;
    in >> name;
    feet.push_back(model.getFrameId(name));
  }
  if (!in || n == 0) {
    std::fprintf(stderr, "bench_pinocchio: cannot read %s\n", argv[2]);
    return 1;
  }
  const size_t samples = std::stoul(argv[3]);
  const size_t batch = std::stoul(argv[4]);
  Eigen::Matrix<double, 3, Eigen::Dynamic> jac = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, model.nv);
  Eigen::Matrix<double, 6, Eigen::Dynamic> frame_jac = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, model.nv);
  double sink = 0.0;

  auto run = [&](const char* name, const std::function<void(size_t)>& f) {
    std::vector<double> s;
    s.reserve(samples);
    size_t idx = 0;
    for (size_t w = 0; w < 2000; ++w) f(w % n);  // warm-up
    for (size_t k = 0; k < samples; ++k) {
      auto t0 = std::chrono::steady_clock::now();
      for (size_t b = 0; b < batch; ++b) f((idx + b) % n);
      auto t1 = std::chrono::steady_clock::now();
      idx = (idx + batch) % n;
      s.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count() / batch);
    }
    Stats st = percentiles(s);
    std::printf("\"%s\":{\"p50_us\":%.4f,\"p99_us\":%.4f,\"max_us\":%.4f}", name, st.p50, st.p99, st.max);
  };

  std::printf("{\"bench\":\"pinocchio\",\"version\":\"%s\",", PINOCCHIO_VERSION);
  run("rnea", [&](size_t i) { sink += pin::rnea(model, data, qs[i], vs[i], as[i])[2]; });
  std::printf(",");
  run("crba", [&](size_t i) { sink += pin::crba(model, data, qs[i], pin::Convention::LOCAL)(0, 7); });
  std::printf(",");
  run("crba_world", [&](size_t i) { sink += pin::crba(model, data, qs[i], pin::Convention::WORLD)(0, 7); });
  std::printf(",");
  run("joint_jacobians", [&](size_t i) { sink += pin::computeJointJacobians(model, data, qs[i])(0, 7); });
  std::printf(",");
  run("foot_jacobians", [&](size_t i) {
    pin::computeJointJacobians(model, data, qs[i]);
    for (auto f : feet) {
      frame_jac.setZero();
      pin::getFrameJacobian(model, data, f, pin::LOCAL_WORLD_ALIGNED, frame_jac);
      jac = frame_jac.topRows<3>();
      sink += jac(0, 7);
    }
  });
  std::printf(",");
  run("com", [&](size_t i) { sink += pin::centerOfMass(model, data, qs[i], false)[2]; });
  // Order-independent checksums over all states, so bench_rbd can confirm both sides computed
  // the same quantities on the same states (a permutation mistake would change them).
  double sum_rnea = 0.0, sum_crba = 0.0, sum_com = 0.0;
  for (size_t i = 0; i < n; ++i) {
    sum_rnea += pin::rnea(model, data, qs[i], vs[i], as[i]).cwiseAbs().sum();
    Eigen::MatrixXd m = pin::crba(model, data, qs[i]);
    m.triangularView<Eigen::StrictlyLower>() = m.transpose().triangularView<Eigen::StrictlyLower>();
    sum_crba += m.cwiseAbs().sum();
    sum_com += pin::centerOfMass(model, data, qs[i], false).cwiseAbs().sum();
  }
  std::printf(",\"checksum\":{\"rnea\":%.17g,\"crba\":%.17g,\"com\":%.17g}", sum_rnea, sum_crba, sum_com);
  std::printf(",\"sink\":%g}\n", sink > 0 ? 1.0 : 0.0);
  return 0;
}
