// Pinocchio's C++ algorithms timed on one thread, for same-run comparisons with
// `torqued bench` (see bench/run.sh): RNEA, gravity, CRBA (with the lower
// triangle filled, as torqued returns the whole matrix), nonlinear effects and ABA on a URDF
// model, over 64 distinct random configurations, median of timed rounds; with LINKS, also
// one frame Jacobian (computeJointJacobians + getFrameJacobian of the first link,
// LOCAL_WORLD_ALIGNED) and the placements of every link (forwardKinematics +
// updateFramePlacements). Prints one JSON line.
//
//   pinocchio_bench MODEL.urdf [SECONDS] [fixed|free-flyer] [LINK,LINK,...]
#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody.hpp>

#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace pin = pinocchio;
using Clock = std::chrono::steady_clock;

static double median_ns(const std::function<void(int)> &call, double seconds) {
  const int per_round = 1024;
  int k = 0;
  auto warm_start = Clock::now();
  while (std::chrono::duration<double>(Clock::now() - warm_start).count() < seconds / 4) call(k++);
  std::vector<double> rounds;
  auto start = Clock::now();
  while (std::chrono::duration<double>(Clock::now() - start).count() < seconds || rounds.empty()) {
    auto t0 = Clock::now();
    for (int i = 0; i < per_round; ++i) call(k++);
    rounds.push_back(std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / per_round);
  }
  std::sort(rounds.begin(), rounds.end());
  return rounds[rounds.size() / 2];
}

int main(int argc, char **argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: pinocchio_bench MODEL.urdf [SECONDS] [fixed|free-flyer] [LINK,...]\n");
    return 2;
  }
  double seconds = argc > 2 ? std::stod(argv[2]) : 1.0;
  bool floating = argc > 3 && std::string(argv[3]) == "free-flyer";
  std::vector<std::string> links;
  if (argc > 4) {
    std::stringstream list(argv[4]);
    for (std::string link; std::getline(list, link, ',');) links.push_back(link);
  }
  pin::Model model;
  if (floating)
    pin::urdf::buildModel(argv[1], pin::JointModelFreeFlyer(), model);
  else
    pin::urdf::buildModel(argv[1], model);
  if (floating) {
    // The free-flyer's position is unbounded, and a random configuration within infinite
    // bounds is not finite: the base within ±1 m, as torqued's benchmark inputs.
    model.lowerPositionLimit.head<3>().setConstant(-1.0);
    model.upperPositionLimit.head<3>().setConstant(1.0);
  }
  pin::Data data(model);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  const int sets = 64;
  std::vector<Eigen::VectorXd> q(sets), v(sets), a(sets), tau(sets);
  for (int s = 0; s < sets; ++s) {
    q[s] = pin::randomConfiguration(model);
    v[s] = Eigen::VectorXd::NullaryExpr(model.nv, [&] { return 2.0 * unit(rng); });
    a[s] = Eigen::VectorXd::NullaryExpr(model.nv, [&] { return 5.0 * unit(rng); });
    tau[s] = Eigen::VectorXd::NullaryExpr(model.nv, [&] { return 20.0 * unit(rng); });
  }
  double sink = 0;
  double rnea = median_ns([&](int k) { sink += pin::rnea(model, data, q[k % sets], v[k % sets], a[k % sets])[0]; }, seconds);
  double gravity = median_ns([&](int k) { sink += pin::computeGeneralizedGravity(model, data, q[k % sets])[0]; }, seconds);
  double crba = median_ns([&](int k) {
    pin::crba(model, data, q[k % sets]);
    data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
    sink += data.M(0, 0);
  }, seconds);
  double nle = median_ns([&](int k) { sink += pin::nonLinearEffects(model, data, q[k % sets], v[k % sets])[0]; }, seconds);
  double aba = median_ns([&](int k) { sink += pin::aba(model, data, q[k % sets], v[k % sets], tau[k % sets])[0]; }, seconds);
  double jacobian = 0, placements = 0;
  if (!links.empty()) {
    std::vector<pin::FrameIndex> frames;
    for (const auto &link : links) frames.push_back(model.getFrameId(link, pin::BODY));
    pin::Data::Matrix6x J(6, model.nv);
    jacobian = median_ns([&](int k) {
      J.setZero();
      pin::computeJointJacobians(model, data, q[k % sets]);
      pin::getFrameJacobian(model, data, frames[0], pin::LOCAL_WORLD_ALIGNED, J);
      sink += J(0, 0);
    }, seconds);
    placements = median_ns([&](int k) {
      pin::forwardKinematics(model, data, q[k % sets]);
      pin::updateFramePlacements(model, data);
      for (auto f : frames) sink += data.oMf[f].translation()[0];
    }, seconds);
  }
  std::printf("{\"model\": \"%s\", \"dof\": %d, \"root_joint\": \"%s\", \"rnea_ns\": %.1f, \"gravity_ns\": %.1f, "
              "\"crba_ns\": %.1f, \"nle_ns\": %.1f, \"aba_ns\": %.1f, \"jacobian_ns\": %.1f, "
              "\"placements_ns\": %.1f, \"links\": %d, \"sink\": %g}\n",
              argv[1], model.nv, floating ? "free-flyer" : "fixed", rnea, gravity, crba, nle, aba,
              jacobian, placements, (int)links.size(), sink);
  return 0;
}
