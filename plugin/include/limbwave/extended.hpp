// Extended objects (paper §III-B): which limb configurations touch which objects at time t.
// Limb segments are capsules of the limb radius; objects are FCL shapes (sphere, box, capsule,
// convex polygon extruded along y) posed by the motion prediction. A configuration is *target*
// when only the hand (or a finger beyond it) touches a target, *obstacle* when anything else
// touches, *free* otherwise. Limbs of any number of segments.
#pragma once

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "limbwave/geometry2d.hpp"
#include "limbwave/lattice.hpp"
#include "limbwave/prediction.hpp"

namespace limbwave {

enum class CellClass : uint8_t { free = 0, target = 1, obstacle = 2 };
const char* cell_class_name(CellClass c);

/// Object id used for touches of the ground plane.
inline constexpr int kGroundObject = -2;

enum class Narrowphase { fcl, fast };

struct ExtendedOptions {
  double obstacle_margin = 0.0;  ///< the limb is inflated by this against obstacles (and against
                                 ///< targets for the upper arm and forearm), m
  double target_margin = 0.0;    ///< the hand is inflated by this against targets, m
  double ground_z = -std::numeric_limits<double>::infinity();  ///< limb below this is an obstacle
  Narrowphase narrowphase = Narrowphase::fast;  ///< fast: exact 2-D closed forms; fcl: fcl::collide
  /// Clearance against a moving object grows by its speed × time_slack (s), for every segment
  /// except the hand against a target. The FCL path ignores it (its capsules are built once).
  double time_slack = 0.0;
};

struct Touch {
  CellClass cls = CellClass::free;
  int object = -1;  ///< object that decided the class (kGroundObject for the ground), −1 if free
};

/// One object touching one segment.
struct SegmentTouch {
  int object;
  Segment segment;
  bool operator==(const SegmentTouch&) const = default;
};

class ExtendedObjects {
 public:
  /// `objects` are anchored at this planner's time 0 (see advance()); g in m/s².
  ExtendedObjects(const LimbModel& model, std::vector<Object> objects, double g, ExtendedOptions opt = {});
  ~ExtendedObjects();
  ExtendedObjects(const ExtendedObjects&) = delete;
  ExtendedObjects& operator=(const ExtendedObjects&) = delete;

  /// Poses every object at time t (s). A target is absent from its lost time on.
  void set_time(double t);
  double time() const { return t_; }
  const std::vector<Object>& objects() const { return objects_; }
  bool present(int i) const;
  const PlacedShape& placed(int i) const;
  /// Union of the present objects' bounds, inflated by the largest limb radius; empty if none.
  bool any_present() const;
  /// Whether some target is present now or later (false once every target is lost).
  bool target_ahead() const;

  /// Class of one configuration at the current time. Culls by bounds first.
  Touch classify(const LimbPose& p) const;
  /// The part of classify() that does not depend on α: the first object touching the upper arm
  /// (shoulder–elbow) or forearm (elbow–wrist), every object counting as an obstacle there, and
  /// the ground; −1 when none.
  int arm_touch(const Vec2& elbow, const Vec2& wrist) const;
  /// The hand (wrist–tip) part: obstacle touch (object id) wins over target touch.
  Touch hand_touch(const Vec2& wrist, const Vec2& tip) const;
  /// The same for every segment beyond the wrist of a limb of any size (the hand and its fingers):
  /// an obstacle touching any of them, or the ground under any, wins over a target touching one.
  /// For 3 segments it is hand_touch(wrist, tip).
  Touch distal_touch(const LimbPose& p) const;
  /// False when no present object (nor the ground) can touch a hand of any angle at this wrist:
  /// every object is farther than the length beyond the wrist (hand and fingers) + its bounding
  /// radius + the inflated limb radius.
  bool hand_may_touch(const Vec2& wrist) const;
  /// How long the arm and hand stay clear, for the wave's front queries: a time until which a limb
  /// whose shoulder, elbow and wrist lie in `arm_box` has arm_touch() = −1 and hand_may_touch()
  /// = false for certain (from the objects' speed bounds, at most kClearAhead ahead); time() when
  /// that cannot be promised now.
  double clear_until(const Aabb2& arm_box) const;
  static constexpr double kClearAhead = 0.05;  ///< s

  /// Every (object, segment) pair in contact, in object then segment order (tests, pictures).
  std::vector<SegmentTouch> touches(const LimbPose& p) const;
  /// Smallest distance between the limb surface and any present obstacle (and, for the upper arm
  /// and forearm, any target), less each object's speed allowance (time_slack), m; negative values
  /// are clamped to 0. +inf without objects.
  double clearance(const LimbPose& p) const;

  const ExtendedOptions& options() const { return opt_; }
  void set_narrowphase(Narrowphase n) { opt_.narrowphase = n; }

 private:
  struct Posed;
  bool touching(const Vec2& a, const Vec2& b, Segment s, int obj, double radius) const;
  /// Hand length plus the largest inflated limb radius: the reach hand_may_touch() and
  /// clear_until() test against (it covers the upper arm's and forearm's radius too).
  double hand_reach() const;
  double limb_radius(Segment s, Role r) const;

  LimbModel model_;
  std::vector<Object> objects_;
  std::vector<double> lost_;
  std::vector<double> vconst_;  // speed bounds of fixed and kinematic objects, m/s
  double g_;
  ExtendedOptions opt_;
  double t_ = 0;
  std::vector<Posed> posed_;
  struct FclLimb;
  std::unique_ptr<FclLimb> fcl_limb_;
};

/// Class of every lattice cell at time t: cls and obj are resized to lattice.size() (flat,
/// nz × ny × nx); cells that are not open stay free with obj −1.
void rasterise(const Lattice& lat, ExtendedObjects& ext, double t, std::vector<uint8_t>& cls,
               std::vector<int16_t>& obj);

}  // namespace limbwave
