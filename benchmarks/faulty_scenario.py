#!/usr/bin/env python3
"""Writes a scenario with N faulty objects, each refused by the validator, for timing `limbwave validate`.

    benchmarks/faulty_scenario.py N [MODE] > DIR/faulty.yaml

The limb is assets/limbs/default.yaml, included as ../limbs/default.yaml (so write the file into a
folder beside a `limbs` folder or link, as benchmarks/validate_scaling.sh does; --limb PATH to
change it), in fig2's start pose: the upper arm runs from the shoulder (0, 0) to the elbow
(0.15, -0.2598) m. Object 0 is fig2's ball (a valid target); objects 1..N are small dynamic
obstacles, by MODE:
  limb     inside the upper arm, spread along it (0.24/N m apart, 10 nm in radius: no two overlap);
           one diagnostic each
  ground   below world.ground_z, 1 mm apart along x; one diagnostic each
  mixed    (default) alternately limb and ground
  overlap  all at one point inside the upper arm, 1 cm in radius: each is inside the limb and
           inside every other one (N diagnostics for the limb, N - 1 for the overlaps)
  undecodable  a radius that is not a number ('big'), below the ground; one diagnostic each
"""
import argparse
import sys


def obstacle(i, x, z, radius):
    return (f"  - {{name: o{i}, role: obstacle, shape: {{type: sphere, radius: {radius}}}, mass: 0.01,\n"
            f"     motion: {{type: dynamic, position: [{x:.9f}, {z:.9f}]}}}}\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("n", type=int, help="faulty objects")
    ap.add_argument("mode", nargs="?", default="mixed", choices=["limb", "ground", "mixed", "overlap", "undecodable"])
    ap.add_argument("--limb", default="../limbs/default.yaml", help="limb include path, relative to the output file")
    a = ap.parse_args()
    w = sys.stdout.write
    w(f"# {a.n} faulty objects ({a.mode}), written by benchmarks/faulty_scenario.py\n")
    w("name: faulty\nlimb:\n  include: " + a.limb + "\n")
    w("world: {gravity: 9.81, ground_z: -1.0, duration: 0.6, physics_rate: 1000, control_rate: 100}\n")
    w("objects:\n")
    w("  - {name: ball, role: target, shape: {type: sphere, radius: 0.03}, mass: 0.05,\n"
      "     motion: {type: dynamic, position: [0.58, 0.60]}}\n")
    for i in range(1, a.n + 1):
        limb = a.mode == "limb" or (a.mode == "mixed" and i % 2 == 1)
        if a.mode == "overlap":
            w(obstacle(i, 0.075, -0.1299038, 0.01))
        elif a.mode == "undecodable":
            w(obstacle(i, -10.0 + 0.001 * i, -2.0, "big"))
        elif limb:
            t = 0.1 + 0.8 * i / (a.n + 1)
            w(obstacle(i, 0.15 * t, -0.2598076 * t, 1e-8))
        else:
            w(obstacle(i, -10.0 + 0.001 * i, -2.0, 1e-8))


if __name__ == "__main__":
    main()
