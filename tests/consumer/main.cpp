// One head-on collision through an installed bagnold's soft engine: the measured restitution must
// be the material's (Npb1) to the time step's accuracy. Exit status 0 when it is.
#include <cmath>
#include <cstdio>

#include "common/material.hpp"
#include "engines/soft_particle/pair_collision.hpp"

int main() {
  bagnold::MaterialInput in;
  in.restitution = 0.8;
  in.stiffness = 1e5;
  in.shear_rate = 0.0;
  const bagnold::Material material(in);
  bagnold::soft::PairCollisionSetup setup;
  setup.dt_fraction = 0.001;
  setup.phase = 0.3;
  const auto r = bagnold::soft::simulate_pair_collision(material, setup);
  std::printf("e predicted %.6f measured %.6f\n", r.restitution_predicted, r.restitution_measured);
  return std::abs(r.restitution_measured - 0.8) < 1e-3 ? 0 : 1;
}
