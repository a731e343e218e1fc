// Uses the installed headers and libraries: IK of a point, one H2 lattice, a scenario from text.
#include <limbwave/lattice.hpp>
#include <limbwave/sim/scenario_io.hpp>

#include <cstdio>

int main() {
  const limbwave::LimbModel m;
  const limbwave::IkResult ik = limbwave::inverse_kinematics(m, limbwave::Vec2(0.4, 0.2), 0.0);
  const limbwave::Lattice lat(m, {limbwave::Space::H2, 20, 1, 0.0});
  const auto res = limbwave::sim::load_scenario_text(
      "name: c\nobjects:\n  - name: ball\n    role: target\n    shape: {type: sphere, radius: 0.03}\n"
      "    motion: {type: dynamic, position: [0.5, 0.5]}\n",
      "consumer");
  std::printf("ik %s, %zu cells, scenario %s\n", limbwave::ik_status_name(ik.status), lat.count_open(),
              res.ok() ? "ok" : res.report().c_str());
  return ik.ok() && lat.count_open() > 0 && res.ok() ? 0 : 1;
}
