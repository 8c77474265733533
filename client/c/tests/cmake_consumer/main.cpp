// The README's five lines: gravity torques of a running torqued's panda.
#include <cstdio>
#include <vector>
#include "torqued.hpp"

int main() {
    torqued::Client client;                      // $TORQUED_INSTANCE, or "torqued"
    torqued::Model panda = client.model("panda");
    std::vector<double> q(panda.nq(), 0.0), tau(panda.dof());
    panda.gravity(q, tau);                       // throws torqued::Error on failure
    for (double t : tau) std::printf("%.6f ", t);
    std::printf("\n");
}
