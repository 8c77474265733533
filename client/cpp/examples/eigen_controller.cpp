// eigen_controller.cpp: computed-torque tracking of a joint trajectory with Eigen, the
// controller's torques from torqued (M(q) and the nonlinear effects), the robot simulated by
// torqued's forward dynamics.
//
//   torqued serve --model panda &
//   ./eigen_controller [MODEL [INSTANCE]]
//
// Prints the worst tracking error over two simulated seconds at 1 kHz; exits 1 if the error
// grows past 1e-2 rad (the controller or the answers would be wrong).
#include <Eigen/Dense>
#include <cmath>
#include <cstdio>

#include "torqued.hpp"

int main(int argc, char** argv) {
    const std::string model_name = argc > 1 ? argv[1] : "panda";
    const std::string instance = argc > 2 ? argv[2] : "";
    try {
        torqued::Client client(instance);
        torqued::Model robot = client.model(model_name);
        const Eigen::Index n = Eigen::Index(robot.dof());
        if (robot.nq() != robot.dof()) {
            std::fprintf(stderr, "this example drives a fixed-base arm\n");
            return 1;
        }
        Eigen::VectorXd q = Eigen::VectorXd::Zero(n), qd = Eigen::VectorXd::Zero(n);
        Eigen::VectorXd tau(n), nle(n), qdd(n), target(n), target_d(n), target_dd(n);
        Eigen::MatrixXd mass(n, n);
        const double dt = 1e-3, kp = 400.0, kd = 40.0;
        double worst = 0.0;
        for (int k = 0; k < 2000; k++) {
            const double t = k * dt;
            for (Eigen::Index i = 0; i < n; i++) {
                const double w = 1.0 + 0.1 * double(i);
                target[i] = 0.3 * std::sin(w * t);
                target_d[i] = 0.3 * w * std::cos(w * t);
                target_dd[i] = -0.3 * w * w * std::sin(w * t);
            }
            if (k == 0) { q = target; qd = target_d; }
            // tau = M(q) (q̈* + kd ė + kp e) + C(q, q̇) q̇ + g(q)
            robot.mass_matrix(q, mass);
            robot.nle(q, qd, nle);
            tau = mass * (target_dd + kd * (target_d - qd) + kp * (target - q)) + nle;
            // The plant: q̈ = FD(q, q̇, tau), semi-implicit Euler.
            robot.forward(q, qd, tau, qdd);
            qd += dt * qdd;
            q += dt * qd;
            worst = std::max(worst, (q - target).cwiseAbs().maxCoeff());
        }
        std::printf("model %s (nv %ld): worst tracking error %.3e rad over 2000 steps\n",
                    model_name.c_str(), long(n), worst);
        return worst < 1e-2 ? 0 : 1;
    } catch (const torqued::Error& e) {
        std::fprintf(stderr, "%s (configuration %lld, field '%s')\n", e.what(), e.configuration(),
                     e.field().c_str());
        return 1;
    }
}
