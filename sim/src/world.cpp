#include "limbwave/sim/world.hpp"

#include <btBulletCollisionCommon.h>
#include <btBulletDynamicsCommon.h>

#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointMotor.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>

// Our doubles go straight into Bullet: a float Bullet would round every input to 7 digits (and a
// header/library precision mismatch links and computes garbage; CMakeLists.txt takes the define from
// pkg-config's bullet-float64). The free-fall test in
// tests/test_world.cpp catches the mismatch at run time; this catches the headers at compile time.
static_assert(sizeof(btScalar) == sizeof(double), "limbwave needs Bullet built with BT_USE_DOUBLE_PRECISION");

namespace limbwave::sim {

namespace {

const btVector3 kAxis(0, -1, 0);  // counter-clockwise in (x right, z up) is a positive turn about −y

btVector3 v3(const Vec2& p) { return {p.x(), 0.0, p.y()}; }
Vec2 v2(const btVector3& p) { return {p.x(), p.z()}; }

btTransform pose_of(const Vec2& position, double angle) {
  return btTransform(btQuaternion(kAxis, angle), v3(position));
}

// Counter-clockwise angle of a body's x axis in the x–z plane, rad.
double angle_of(const btMatrix3x3& r) { return std::atan2(r[2][0], r[0][0]); }

constexpr int kSolverIterations = 100;
constexpr double kSolverResidual = 1e-16;

// Identifies a collision object for the contact report (set through setUserIndex).
constexpr int kLimbUserIndex = -100;
constexpr int kNoUserIndex = -1;

// The convex polygon moved inwards by `m` along every edge normal (counter-clockwise input).
std::vector<Vec2> inset_polygon(const std::vector<Vec2>& p, double m) {
  const size_t n = p.size();
  std::vector<Vec2> normal(n);  // inward unit normal of edge i → i+1
  for (size_t i = 0; i < n; ++i) {
    const Vec2 e = p[(i + 1) % n] - p[i];
    normal[i] = Vec2(-e.y(), e.x()).normalized();
  }
  std::vector<Vec2> out(n);
  for (size_t i = 0; i < n; ++i) {
    const Vec2& a = normal[(i + n - 1) % n];
    const Vec2& b = normal[i];
    // The corner where both edges, each shifted by m, meet.
    out[i] = p[i] + m * (a + b) / (1.0 + a.dot(b));
  }
  return out;
}

// Smallest distance from the vertex centroid to an edge line: how far the polygon can be inset.
double polygon_inradius_bound(const std::vector<Vec2>& p) {
  Vec2 c = Vec2::Zero();
  for (const Vec2& v : p) c += v;
  c /= static_cast<double>(p.size());
  double r = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < p.size(); ++i) {
    const Vec2 e = p[(i + 1) % p.size()] - p[i];
    const Vec2 n = Vec2(-e.y(), e.x()).normalized();
    r = std::min(r, n.dot(c - p[i]));
  }
  return r;
}

void check_scenario(const Scenario& s) {
  if (const std::string m = s.limb.check(); !m.empty()) throw std::invalid_argument("limb: " + m);
  if (!(s.world.physics_rate > 0) || !std::isfinite(s.world.physics_rate))
    throw std::invalid_argument("world.physics_rate must be > 0");
  for (int i = 0; i < s.limb.segments; ++i)
    if (!(s.limb.mass[i] > 0)) throw std::invalid_argument("limb link masses must be > 0");
  if (s.initial.size() != s.limb.segments)
    throw std::invalid_argument("the initial pose has " + std::to_string(s.initial.size()) + " joint angles, the limb " +
                                std::to_string(s.limb.segments) + " joints");
  for (size_t i = 0; i < s.objects.size(); ++i) {
    const Object& o = s.objects[i];
    const std::string who = "object " + std::to_string(i) + " (" + o.name + "): ";
    if (o.motion.type == MotionType::dynamic && !(o.mass > 0)) throw std::invalid_argument(who + "dynamic mass must be > 0");
    const Shape& sh = o.shape;
    switch (sh.type) {
      case ShapeType::sphere:
      case ShapeType::capsule:
        if (!(sh.radius > 0)) throw std::invalid_argument(who + "radius must be > 0");
        if (sh.type == ShapeType::capsule && !(sh.length >= 0)) throw std::invalid_argument(who + "length must be >= 0");
        break;
      case ShapeType::box:
        if (!(sh.size.x() > 0 && sh.size.y() > 0 && sh.depth > 0)) throw std::invalid_argument(who + "box extents must be > 0");
        break;
      case ShapeType::polygon:
        if (sh.vertices.size() < 3 || !(sh.depth > 0) || !(polygon_inradius_bound(sh.vertices) > 0))
          throw std::invalid_argument(who + "polygon needs >= 3 counter-clockwise vertices and depth > 0");
        break;
    }
  }
}

// Bullet 3.24's btMultiBodyJointLimitConstraint adds its row only once the joint is at or past
// the limit, so a joint arriving at speed v overshoots by up to v·dt before ERP pulls it back
// (measured: 0.85° for an elbow slammed into its stop at 45 rad/s). This one adds a row whenever
// the joint could reach the limit within the step (kMaxJointSpeed) and asks for a separating speed
// of at least −gap/dt: the joint may close the gap in this step but not cross it (a speculative
// contact). Far from the limit the unilateral clamp (impulse ≥ 0) leaves the row inactive.
// Past the limit (gap < 0) it behaves like Bullet's: back out at ERP per step.
class SpeculativeJointLimit final : public btMultiBodyJointLimitConstraint {
 public:
  using btMultiBodyJointLimitConstraint::btMultiBodyJointLimitConstraint;

  void createConstraintRows(btMultiBodyConstraintArray& rows, btMultiBodyJacobianData& data,
                            const btContactSolverInfo& info) override {
    if (m_numDofsFinalized != m_jacSizeBoth) finalizeMultiDof();
    const btScalar q = m_bodyA->getJointPos(m_linkA);
    setPosition(0, q - m_lowerBound);
    setPosition(1, m_upperBound - q);
    for (int row = 0; row < getNumRows(); ++row) {
      const btScalar gap = getPosition(row);
      if (gap > kMaxJointSpeed * info.m_timeStep) continue;  // out of reach in this step
      btMultiBodySolverConstraint& c = rows.expandNonInitializing();
      c.m_orgConstraint = this;
      c.m_orgDofIndex = row;
      c.m_multiBodyA = m_bodyA;
      c.m_multiBodyB = m_bodyB;
      const btVector3 zero(0, 0, 0);
      // Fills the Jacobian row, its effective mass and limits [0, max]; returns the separating speed.
      const btScalar rel_vel = fillMultiBodyConstraint(c, data, jacobianA(row), jacobianB(row), zero, zero, zero, zero,
                                                       0, info, 0, m_maxAppliedImpulse);
      const btVector3 axis = btScalar(row ? -1 : 1) *
                             quatRotate(m_bodyA->getLink(m_linkA).m_cachedWorldTransform.getRotation(),
                                        m_bodyA->getLink(m_linkA).m_axes[0].m_topVec);
      c.m_contactNormal1.setZero();
      c.m_contactNormal2.setZero();
      c.m_relpos1CrossNormal = axis;
      c.m_relpos2CrossNormal = -axis;
      const btScalar wanted = gap > 0 ? -gap / info.m_timeStep : -gap * info.m_erp / info.m_timeStep;
      c.m_rhs = (wanted - rel_vel) * c.m_jacDiagABInv;
      c.m_rhsPenetration = 0;
    }
  }

  /// Rows are made when a joint this fast (rad/s) would reach the limit within the step; the elbow
  /// driven into its stop by its full 50 N·m motor arrives at 45 rad/s.
  static constexpr btScalar kMaxJointSpeed = 100;
};

}  // namespace

struct World::Impl {
  Scenario s;
  bool with_limb = true;
  bool rigid = false;
  double wrist_angle = 0;
  double dt = 1e-3;
  int steps = 0;
  int n = 3;  // segments

  // Declaration order is destruction order reversed: the Bullet world dies after every body was
  // removed from it (~Impl) and before the dispatcher/broadphase it uses; shapes outlive bodies.
  std::unique_ptr<btDefaultCollisionConfiguration> config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btBroadphaseInterface> broadphase;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::unique_ptr<btMultiBody> limb;
  std::array<std::unique_ptr<btMultiBodyLinkCollider>, kMaxSegments> colliders;
  std::vector<std::unique_ptr<btMultiBodyConstraint>> limits;
  std::array<std::unique_ptr<btMultiBodyJointMotor>, kMaxSegments> motors;  // [2] empty with a rigid wrist
  std::unique_ptr<btRigidBody> ground;
  std::vector<std::unique_ptr<btRigidBody>> bodies;  // one per Scenario::objects entry
  std::vector<ContactEvent> contacts;
  JointVec target_q, target_qd;  // planner convention
  int target_step = 0;  // step count when the targets were set

  Impl(const Scenario& sc, bool rigid_wrist, double wrist, bool limb_too = true)
      : s(sc), with_limb(limb_too), rigid(rigid_wrist), wrist_angle(wrist) {
    check_scenario(s);
    dt = 1.0 / s.world.physics_rate;
    n = s.limb.segments;
    if (rigid && n < 3) throw std::invalid_argument("a rigid wrist needs a limb with a hand (this one has 2 segments)");
    try {
      build();
    } catch (...) {
      release();  // ~Impl does not run for a half-built Impl, and members die before the world
      throw;
    }
  }

  void build() {
    config = std::make_unique<btDefaultCollisionConfiguration>();
    dispatcher = std::make_unique<btCollisionDispatcher>(config.get());
    broadphase = std::make_unique<btDbvtBroadphase>();
    solver = std::make_unique<btMultiBodyConstraintSolver>();
    world = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher.get(), broadphase.get(), solver.get(), config.get());
    // Before any body is added: addRigidBody copies the world's gravity into each body.
    world->setGravity(btVector3(0, 0, -s.world.gravity));
    // Bullet's 10 sequential-impulse sweeps leave the three coupled motor rows unconverged: a
    // motor then holds a static offset where its kp pull balances the residual (measured 1.4e-4
    // rad at the elbow of a near-straight arm; 1.5e-7 rad with 100 sweeps). Sweeps stop early once
    // an iteration changes the impulses by less than 1e-8 N·s (residual 1e-16 N²s²).
    world->getSolverInfo().m_numIterations = kSolverIterations;
    world->getSolverInfo().m_leastSquaresResidualThreshold = kSolverResidual;

    if (with_limb) build_limb();
    build_ground();
    for (size_t i = 0; i < s.objects.size(); ++i) build_object(static_cast<int>(i));
  }

  ~Impl() { release(); }

  // Takes every object out of the Bullet world; deleting one still in it is a use-after-free.
  void release() {
    if (!world) return;
    for (auto& c : limits) world->removeMultiBodyConstraint(c.get());
    for (auto& m : motors)
      if (m) world->removeMultiBodyConstraint(m.get());
    for (auto& c : colliders)
      if (c) world->removeCollisionObject(c.get());
    if (limb) world->removeMultiBody(limb.get());
    for (auto& b : bodies) world->removeRigidBody(b.get());
    if (ground) world->removeRigidBody(ground.get());
    limits.clear();
    for (auto& m : motors) m.reset();
    for (auto& c : colliders) c.reset();
    limb.reset();
    bodies.clear();
    ground.reset();
    world.reset();
  }

  btCollisionShape* keep(btCollisionShape* shape) {
    shapes.emplace_back(shape);
    return shape;
  }

  void build_limb() {
    const LimbModel& m = s.limb;
    const LimbPhysics& ph = s.physics;
    const double r = m.radius;
    // The base is fixed at the shoulder: its mass and inertia never enter the dynamics.
    limb = std::make_unique<btMultiBody>(n, 1.0, btVector3(1, 1, 1), /*fixedBase=*/true, /*canSleep=*/false);
    limb->setBaseWorldTransform(btTransform::getIdentity());
    for (int i = 0; i < n; ++i) {
      const double L = m.length[static_cast<size_t>(i)], mass = m.mass[static_cast<size_t>(i)];
      const double transverse = mass * (3 * r * r + L * L) / 12;
      const btVector3 inertia(mass * r * r / 2, transverse, transverse);
      // Link frames sit at the link centre with x along the link; at joint angle 0 a link continues
      // its parent's direction, so the zero rotation is the identity everywhere.
      const btVector3 parent_com_to_pivot(i == 0 ? 0.0 : m.length[static_cast<size_t>(i - 1)] / 2, 0, 0);
      const btVector3 pivot_to_com(L / 2, 0, 0);
      if (i == 2 && rigid) {
        // Bullet's revolute rotParentToThis is q(axis, −angle) · zero rotation; a fixed link takes
        // the same rotation for its constant angle.
        limb->setupFixed(i, mass, inertia, i - 1, btQuaternion(kAxis, -wrist_angle), parent_com_to_pivot, pivot_to_com);
      } else {
        limb->setupRevolute(i, mass, inertia, i - 1, btQuaternion::getIdentity(), kAxis, parent_com_to_pivot,
                            pivot_to_com, /*disableParentCollision=*/true);
      }
    }
    limb->finalizeMultiDof();  // before joint positions, colliders, constraints and motors
    limb->setHasSelfCollision(false);
    limb->setCanSleep(false);
    limb->setLinearDamping(ph.joint_damping);
    limb->setAngularDamping(ph.joint_damping);
    limb->setUseGyroTerm(false);

    const JointVec qb = to_bullet(s.initial);
    for (int i = 0; i < n; ++i) {
      if (!driven(i)) continue;
      limb->setJointPos(i, qb[i]);
      limb->setJointVel(i, 0.0);
    }

    world->addMultiBody(limb.get());
    for (int i = 0; i < n; ++i) {
      auto col = std::make_unique<btMultiBodyLinkCollider>(limb.get(), i);
      col->setCollisionShape(keep(new btCapsuleShapeX(r, m.length[static_cast<size_t>(i)])));
      col->setRestitution(1.0);
      col->setFriction(1.0);
      col->setUserIndex(kLimbUserIndex);
      col->setActivationState(DISABLE_DEACTIVATION);
      limb->getLink(i).m_collider = col.get();
      world->addCollisionObject(col.get(), btBroadphaseProxy::DefaultFilter, btBroadphaseProxy::AllFilter);
      colliders[static_cast<size_t>(i)] = std::move(col);
    }
    // Colliders start where the joints are, not at the origin (the first step's contacts see them).
    btAlignedObjectArray<btQuaternion> world_to_local;
    btAlignedObjectArray<btVector3> local_origin;
    limb->updateCollisionObjectWorldTransforms(world_to_local, local_origin);

    // Joint limits, in Bullet's angles.
    for (int i = 0; i < n; ++i) {
      if (!driven(i)) continue;
      double lo = m.limits[static_cast<size_t>(i)].lo, hi = m.limits[static_cast<size_t>(i)].hi;
      if (i == 0 && lo <= -kPi + 1e-12 && hi >= kPi - 1e-12) continue;  // a full turn: nothing to stop
      if (i == 1) std::tie(lo, hi) = std::pair(kPi - hi, kPi - lo);
      limits.push_back(std::make_unique<SpeculativeJointLimit>(limb.get(), i, lo, hi));
      limits.back()->finalizeMultiDof();  // else Bullet allocates it lazily at its first solve
      world->addMultiBodyConstraint(limits.back().get());
    }
    // Motors; the initial targets hold the initial pose against gravity from the first step.
    for (int i = 0; i < n; ++i) {
      if (!driven(i)) continue;
      motors[static_cast<size_t>(i)] =
          std::make_unique<btMultiBodyJointMotor>(limb.get(), i, 0, 0.0, s.limb.torque_limit[i] * dt);
      // Now, not lazily at the first solve: getAppliedImpulse() reads an array that only exists
      // after it (a world queried before any solve dereferenced null).
      motors[static_cast<size_t>(i)]->finalizeMultiDof();
      world->addMultiBodyConstraint(motors[static_cast<size_t>(i)].get());
    }
    set_targets(s.initial, JointVec::Zero(n));
  }

  void build_ground() {
    auto* shape = keep(new btStaticPlaneShape(btVector3(0, 0, 1), s.world.ground_z));
    btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, shape);
    info.m_restitution = 1.0;
    info.m_friction = 1.0;
    ground = std::make_unique<btRigidBody>(info);
    ground->setUserIndex(kGroundObject);
    world->addRigidBody(ground.get());
  }

  btCollisionShape* make_shape(const Shape& sh) {
    switch (sh.type) {
      case ShapeType::sphere: return keep(new btSphereShape(sh.radius));
      case ShapeType::capsule: return keep(new btCapsuleShapeZ(sh.radius, sh.length));
      case ShapeType::box: {
        const btVector3 half(sh.size.x() / 2, sh.depth / 2, sh.size.y() / 2);
        auto* b = new btBoxShape(half);
        // setMargin keeps the outer half extents (the margin is inside a box).
        b->setMargin(std::min(kShapeMargin, 0.25 * half[half.minAxis()]));
        return keep(b);
      }
      case ShapeType::polygon: {
        // A hull's margin is added outside its points: shrink the prism by it first.
        const double margin = std::min({kShapeMargin, 0.25 * polygon_inradius_bound(sh.vertices), 0.25 * sh.depth});
        auto* hull = new btConvexHullShape();
        for (const Vec2& v : inset_polygon(sh.vertices, margin))
          for (const double y : {-sh.depth / 2 + margin, sh.depth / 2 - margin})
            hull->addPoint(btVector3(v.x(), y, v.y()), false);
        hull->recalcLocalAabb();
        hull->setMargin(margin);
        return keep(hull);
      }
    }
    return keep(new btSphereShape(sh.radius));
  }

  void build_object(int i) {
    const Object& o = s.objects[static_cast<size_t>(i)];
    btCollisionShape* shape = make_shape(o.shape);
    const ObjectState st = predict(o, 0.0, s.world.gravity);
    const bool dynamic = o.motion.type == MotionType::dynamic;
    btVector3 inertia(0, 0, 0);
    if (dynamic) shape->calculateLocalInertia(o.mass, inertia);
    btRigidBody::btRigidBodyConstructionInfo info(dynamic ? o.mass : 0.0, nullptr, shape, inertia);
    info.m_startWorldTransform = pose_of(st.position, st.angle);
    info.m_restitution = o.restitution;
    info.m_friction = o.friction;
    info.m_linearDamping = 0;
    info.m_angularDamping = 0;
    auto body = std::make_unique<btRigidBody>(info);
    body->setUserIndex(i);
    body->setFlags(body->getFlags() & ~BT_ENABLE_GYROSCOPIC_FORCE_IMPLICIT_BODY);
    if (dynamic) {
      body->setLinearFactor(btVector3(1, 0, 1));
      body->setAngularFactor(btVector3(0, 1, 0));
      body->setActivationState(DISABLE_DEACTIVATION);
      body->setLinearVelocity(v3(st.velocity));
      body->setAngularVelocity(st.angular_velocity * kAxis);
    } else if (o.motion.type == MotionType::kinematic) {
      // Before addRigidBody, which files kinematic bodies with the static ones (no static–kinematic pairs).
      body->setCollisionFlags(body->getCollisionFlags() | btCollisionObject::CF_KINEMATIC_OBJECT);
      body->setActivationState(DISABLE_DEACTIVATION);
      body->setLinearVelocity(v3(st.velocity));
      body->setAngularVelocity(st.angular_velocity * kAxis);
      body->setInterpolationLinearVelocity(body->getLinearVelocity());
      body->setInterpolationAngularVelocity(body->getAngularVelocity());
    }
    body->setInterpolationWorldTransform(body->getWorldTransform());
    world->addRigidBody(body.get());
    bodies.push_back(std::move(body));
  }

  // Whether link i's joint moves (a rigid wrist's hand is a fixed link).
  bool driven(int i) const { return !(rigid && i == 2); }

  // Planner angles → Bullet's: only the elbow differs (π − θ).
  static JointVec to_bullet(const JointVec& q) {
    JointVec b = q;
    b[1] = kPi - q[1];
    return b;
  }

  void set_targets(const JointVec& q, const JointVec& qd) {
    if (q.size() != n || qd.size() != n)
      throw std::invalid_argument("joint targets for " + std::to_string(q.size()) + " and " + std::to_string(qd.size()) +
                                  " joints, the limb has " + std::to_string(n));
    target_q = q;
    target_qd = qd;
    target_step = steps;
  }

  // The position target of the step about to run: the commanded pose moved on at the commanded
  // velocity since the command. Bullet's motor asks for kp·(target − q)/dt + the velocity target,
  // which follows a moving target with no lag only if the target moves; a held position target
  // with a non-zero velocity target instead makes the limb overshoot and be pulled back every
  // control period (measured: the shoulder swinging between ±80 N·m in a 2 rad/s sweep).
  void apply_targets() {
    const double since = (steps - target_step) * dt;
    const JointVec qb = to_bullet(target_q + target_qd * since);
    JointVec vb = target_qd;
    vb[1] = -target_qd[1];
    for (int i = 0; i < n; ++i) {
      if (!driven(i)) continue;
      motors[static_cast<size_t>(i)]->setPositionTarget(qb[i], s.physics.kp);
      motors[static_cast<size_t>(i)]->setVelocityTarget(vb[i], s.physics.kd);
    }
  }

  void move_kinematic(double t_next) {
    for (size_t i = 0; i < bodies.size(); ++i) {
      if (s.objects[i].motion.type != MotionType::kinematic) continue;
      btRigidBody& b = *bodies[i];
      const ObjectState st = predict(s.objects[i], t_next, s.world.gravity);
      // saveKinematicState turns (interpolation pose → pose) over dt into the velocity the solver uses.
      b.setInterpolationWorldTransform(b.getWorldTransform());
      b.setWorldTransform(pose_of(st.position, st.angle));
    }
  }

  // Who a collision object is: a limb link, an object, or the ground.
  struct Who {
    int link = -1;
    int object = kNoUserIndex;
  };
  static Who who(const btCollisionObject* o) {
    if (const auto* l = btMultiBodyLinkCollider::upcast(o)) return {l->m_link, kLimbUserIndex};
    return {-1, o->getUserIndex()};
  }

  void collect_contacts() {
    contacts.clear();
    const int n = dispatcher->getNumManifolds();
    for (int k = 0; k < n; ++k) {
      const btPersistentManifold* man = dispatcher->getManifoldByIndexInternal(k);
      if (man->getNumContacts() == 0) continue;
      const Who a = who(man->getBody0()), b = who(man->getBody1());
      ContactEvent proto;
      if (a.link >= 0 && b.link < 0 && b.object != kNoUserIndex) {
        proto.link = a.link;
        proto.object = b.object;
      } else if (b.link >= 0 && a.link < 0 && a.object != kNoUserIndex) {
        proto.link = b.link;
        proto.object = a.object;
      } else if (a.link < 0 && b.link < 0 && (a.object == kGroundObject) != (b.object == kGroundObject)) {
        const int other = a.object == kGroundObject ? b.object : a.object;
        if (other < 0 || s.objects[static_cast<size_t>(other)].role != Role::target) continue;
        proto.object = kGroundObject;
        proto.target = other;
      } else {
        continue;  // object–object: physics, not an event
      }
      for (int p = 0; p < man->getNumContacts(); ++p) {
        const btManifoldPoint& pt = man->getContactPoint(p);
        const double imp = pt.getAppliedImpulse(), dist = pt.getDistance();
        if (!(imp > 0 || dist <= kContactDistance)) continue;
        const Vec2 where = v2((pt.getPositionWorldOnA() + pt.getPositionWorldOnB()) * 0.5);
        auto it = std::find_if(contacts.begin(), contacts.end(), [&](const ContactEvent& e) {
          return e.link == proto.link && e.object == proto.object && e.target == proto.target;
        });
        if (it == contacts.end()) {
          ContactEvent e = proto;
          e.impulse = imp;
          e.distance = dist;
          e.point = where;
          contacts.push_back(e);
          continue;
        }
        // Strongest point by impulse (the closer one on a tie, e.g. before the solver pushes).
        if (imp > it->impulse || (imp == it->impulse && dist < it->distance)) {
          it->impulse = imp;
          it->point = where;
        }
        it->distance = std::min(it->distance, dist);
      }
    }
    std::sort(contacts.begin(), contacts.end(), [](const ContactEvent& x, const ContactEvent& y) {
      return std::tie(x.link, x.object, x.target) < std::tie(y.link, y.object, y.target);
    });
  }

  ObjectState object(int i) const {
    const btRigidBody& b = *bodies.at(static_cast<size_t>(i));
    const btTransform& tr = b.getWorldTransform();
    ObjectState st;
    st.position = v2(tr.getOrigin());
    st.angle = angle_of(tr.getBasis());
    st.velocity = v2(b.getLinearVelocity());
    st.angular_velocity = -b.getAngularVelocity().y();
    return st;
  }
};

World::World(const Scenario& s, bool rigid_wrist, double wrist_angle)
    : impl_(std::make_unique<Impl>(s, rigid_wrist, wrist_angle)) {}
World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

void World::set_joint_targets(const JointVec& q, const JointVec& qd) { impl_->set_targets(q, qd); }

World World::objects_only(const Scenario& s) {
  World w;
  w.impl_ = std::make_unique<Impl>(s, false, 0.0, false);
  return w;
}

void World::step() {
  Impl& w = *impl_;
  w.move_kinematic((w.steps + 1) * w.dt);
  if (w.with_limb) w.apply_targets();
  // maxSubSteps = 0: exactly one internal step of dt (the default of 1 would step at a fixed 1/60 s).
  w.world->stepSimulation(w.dt, 0);
  ++w.steps;
  w.collect_contacts();
}

double World::time() const { return impl_->steps * impl_->dt; }
int World::steps() const { return impl_->steps; }

JointVec World::q() const {
  const Impl& w = *impl_;
  if (!w.with_limb) return w.s.initial;
  const btMultiBody& b = *w.limb;
  JointVec q = JointVec::Zero(w.n);
  for (int i = 0; i < w.n; ++i) q[i] = w.driven(i) ? b.getJointPos(i) : w.wrist_angle;
  q[1] = kPi - q[1];
  return q;
}

JointVec World::qd() const {
  const Impl& w = *impl_;
  if (!w.with_limb) return JointVec::Zero(w.n);
  const btMultiBody& b = *w.limb;
  JointVec v = JointVec::Zero(w.n);
  for (int i = 0; i < w.n; ++i) v[i] = w.driven(i) ? b.getJointVel(i) : 0.0;
  v[1] = -v[1];
  return v;
}

JointVec World::applied_torque() const {
  const Impl& w = *impl_;
  JointVec t = JointVec::Zero(w.n);
  if (!w.with_limb) return t;
  for (int i = 0; i < w.n; ++i)
    if (w.driven(i)) t[i] = w.motors[static_cast<size_t>(i)]->getAppliedImpulse(0) / w.dt;
  t[1] = -t[1];
  return t;
}

LimbPose World::link_pose() const {
  const Impl& w = *impl_;
  if (!w.with_limb) return forward_kinematics(w.s.limb, w.s.initial);
  // Each joint is where its link starts; the tip is where the last link ends.
  std::array<Vec2, kMaxSegments + 1> point{};
  std::array<double, kMaxSegments> angle{};
  for (int i = 0; i < w.n; ++i) {
    const btTransform& tr = w.colliders[static_cast<size_t>(i)]->getWorldTransform();
    const btVector3 u = tr.getBasis().getColumn(0);  // the link's direction (capsule axis)
    const double half = w.s.limb.length[static_cast<size_t>(i)] / 2;
    point[static_cast<size_t>(i)] = v2(tr.getOrigin() - u * half);
    if (i + 1 == w.n) point[static_cast<size_t>(w.n)] = v2(tr.getOrigin() + u * half);
    angle[static_cast<size_t>(i)] = angle_of(tr.getBasis());
  }
  return LimbPose::chain(w.n, point, angle);
}

ObjectState World::object(int i) const { return impl_->object(i); }

const std::vector<ContactEvent>& World::contacts() const { return impl_->contacts; }

uint64_t World::state_hash() const {
  uint64_t h = 14695981039346656037ull;
  auto mix = [&h](double v) {
    unsigned char bytes[sizeof v];
    std::memcpy(bytes, &v, sizeof v);
    for (unsigned char c : bytes) {
      h ^= c;
      h *= 1099511628211ull;
    }
  };
  mix(time());
  const JointVec a = q(), b = qd();
  for (Eigen::Index i = 0; i < a.size(); ++i) mix(a[i]);
  for (Eigen::Index i = 0; i < b.size(); ++i) mix(b[i]);
  for (size_t i = 0; i < impl_->bodies.size(); ++i) {
    const ObjectState st = impl_->object(static_cast<int>(i));
    mix(st.position.x());
    mix(st.position.y());
    mix(st.angle);
    mix(st.velocity.x());
    mix(st.velocity.y());
    mix(st.angular_velocity);
  }
  return h;
}

const Scenario& World::scenario() const { return impl_->s; }
bool World::rigid_wrist() const { return impl_->rigid; }

}  // namespace limbwave::sim
