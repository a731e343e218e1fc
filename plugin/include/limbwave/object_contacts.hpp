// Contacts between the objects in a prediction: a ball's ballistic flight that meets a bar, a box
// or another ball is knocked off its parabola (a kinematic bar sweeping into a falling ball pushes
// it along; a ball falling onto a static bar bounces off it). predict() flies every dynamic body
// alone; this module flies the dynamic spheres together with everything else and, where one meets
// something, replaces its motion by the predicted path with the knock in it.
//
// Model (the rigid-body impulse Bullet's solver applies at a contact, without its penetration
// recovery): between contacts a sphere flies the closed-form parabola; a contact is the first
// instant the sphere's centre comes within its radius of the other body's surface (found on steps of
// `dt` and refined by bisection to 1 µs), while they approach along the surface normal n there.
//   normal:   v_rel·n → −e v_rel·n, with e the product of the two restitutions (Bullet's default
//             combination); the other body's point velocity is v + ω × r (fixed: 0); against a
//             fixed or kinematic body (infinite mass) only the sphere changes, against another
//             sphere both change by J/m along n, J = −(1 + e) v_rel·n / (1/m1 + 1/m2);
//   friction: the tangential relative velocity of a sphere and an infinite-mass body is reduced by
//             at most μ|Δv_n| (Coulomb, μ the product of the frictions) and at most 2/7 of itself
//             (a solid sphere that starts rolling without slipping keeps 5/7); none between spheres.
// The ground, dynamic bodies other than spheres and a sphere's spin are left out: a ball on the
// ground is lost, and a falling bar is flown alone as before. A knocked sphere's motion becomes a
// kinematic waypoint path (limbwave::Motion) from the prediction's instant to `horizon`, one
// waypoint every `sample` seconds and one at each contact (linear between: the chord of a parabola
// over 2 ms is 5 µm from it); spheres that meet nothing keep their exact parabola, so a scene without
// contacts is predicted exactly as before.
#pragma once

#include <vector>

#include "limbwave/scenario.hpp"

namespace limbwave {

struct ContactPrediction {
  double horizon = 1.0;   ///< how far ahead contacts are looked for, s
  double dt = 0.001;      ///< step of the contact search, s (a 6 cm ball crosses a 1 cm bar in > 1 step below 70 m/s)
  double sample = 0.002;  ///< waypoint spacing of a knocked sphere's path, s
  int max_contacts = 16;  ///< contacts resolved per sphere, at most (a ball resting in a corner would chatter)
};

struct PredictedContacts {
  std::vector<Object> objects;  ///< the input objects, knocked spheres with their new paths
  int contacts = 0;             ///< contacts resolved over the horizon
  double first = -1;            ///< time of the first one, s (−1: none)
};

/// The objects (anchored at the same instant, see advance()) with every dynamic sphere's motion
/// replaced by the path with its contacts when it meets another object within opt.horizon; gravity
/// g in m/s² along −z.
PredictedContacts predict_object_contacts(const std::vector<Object>& objects, double g, const ContactPrediction& opt = {});

}  // namespace limbwave
