/* The controller plugin ABI of limbwave: a plain C interface, versioned, with status codes.
 *
 * A controller is a shared library exporting one function, LW_CONTROLLER_ENTRY, that returns a
 * pointer to a static lw_controller_api. The host (sim/) checks abi_version, creates one instance
 * per trial from the scene (the scenario as JSON text, SI units and radians, without the
 * simulator's own damping and motor gains: controller_scene_json_text in
 * limbwave/scenario_json.hpp) and a config string (a JSON object, "{}" by default), then calls
 * step() at the control rate with an observation and receives a joint command. No C++ type or
 * exception crosses this boundary; a failing call returns a negative status and last_error()
 * says why.
 *
 * Conventions (README.md, "Conventions and outcomes"): angles counter-clockwise in the x–z plane, x right, z up; joints are
 * (shoulder = angle of the upper arm from +x, elbow θ = interior angle in [0, π], wrist α relative
 * to the forearm, then each finger joint relative to the segment before it; a limb has 2 to
 * LW_MAX_JOINTS joints, as many as segments). The command's targets are applied by the joint motors every physics step until
 * the next control tick (position target advanced by the velocity target in between).
 */
#ifndef LIMBWAVE_CONTROLLER_ABI_H
#define LIMBWAVE_CONTROLLER_ABI_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Version 2 appended lw_controller_api::flags and lw_command::plan_note; version 3 appended
 * lw_observation::rollout and rollout_ctx (LW_FLAG_PHYSICS_ROLLOUT); version 4 appended the
 * n-joint fields (n_joints, q_all, qd_all of lw_observation and lw_command) for limbs of other
 * than 3 segments. The host still loads version-2 and -3 plugins, for 3-segment limbs only
 * (neither reads the new fields). */
#define LW_CONTROLLER_ABI_VERSION 4u
/* The most joints a limb has (limbwave::kMaxSegments). */
#define LW_MAX_JOINTS 5
#define LW_CONTROLLER_ENTRY "limbwave_controller_api"

/* Status codes of create/step. */
#define LW_OK 0
#define LW_ERROR (-1)     /* the controller failed; last_error() has the reason */
#define LW_BAD_INPUT (-2) /* the scene or config is unusable; last_error() says which field */

#define LW_ROLE_TARGET 0
#define LW_ROLE_OBSTACLE 1
#define LW_SHAPE_SPHERE 0
#define LW_SHAPE_BOX 1
#define LW_SHAPE_CAPSULE 2
#define LW_SHAPE_POLYGON 3
#define LW_MOTION_DYNAMIC 0
#define LW_MOTION_STATIC 1
#define LW_MOTION_KINEMATIC 2

/* lw_controller_api::flags. */
/* create() receives the scene with every dynamic object's motion replaced by its future as the
 * physics will play it without the limb (which is what happens until the limb touches something):
 * a kinematic waypoint path with one waypoint per physics step, and each target's lost_at set to
 * the instant the trial would call it lost. For oracles, which may know the future; a controller
 * that sets it is not comparable with the others. */
#define LW_FLAG_PHYSICS_FUTURE 1u
/* Since version 3: every observation carries lw_observation::rollout, with which the controller
 * asks what its own commands would do: the host plays them in a fresh copy of the trial's world
 * (rebuilt and replayed with every command given so far, so it is in exactly the trial's present
 * state) and reports the outcome by the trial's own rules. For oracles, which may know how their
 * motors will follow a plan; a controller that sets it is not comparable with the others. */
#define LW_FLAG_PHYSICS_ROLLOUT 2u

/* lw_rollout_result::outcome. */
#define LW_ROLLOUT_NONE 0     /* nothing decided before the trial's duration ran out */
#define LW_ROLLOUT_CAUGHT 1   /* the hand touched a target, nothing else touched the limb */
#define LW_ROLLOUT_COLLIDED 2 /* a forbidden contact (any object on the arm, an obstacle on the hand) */
#define LW_ROLLOUT_MISSED 3   /* every target went out of play */

typedef struct lw_rollout_result {
  int32_t outcome; /* LW_ROLLOUT_* */
  double time;     /* s since the trial started, when it was decided (the duration for NONE) */
  int32_t link;    /* 0 upper arm, 1 forearm, 2 hand, 3… fingers: the decisive contact's link; -1 if none */
  int32_t object;  /* index into the scene's objects (-2 the ground); -1 if none */
} lw_rollout_result;

/* Plays n commands, command k (q[Jk..Jk+J−1], qd[Jk..Jk+J−1] with J = lw_observation::n_joints,
 * 3 before version 4; as in lw_command) applied at control tick k from the observation's instant on, then holds the last position (velocity target 0), and
 * fills out. LW_OK, or LW_BAD_INPUT (n < 1, a non-finite value); valid during the step call only. */
typedef int32_t (*lw_rollout_fn)(void* ctx, int32_t n, const double* q, const double* qd, lw_rollout_result* out);

/* One object as observed (ground truth, or noisy where the scenario says so). */
typedef struct lw_object_obs {
  int32_t id;              /* index into the scene's objects */
  int32_t role;            /* LW_ROLE_* */
  int32_t shape;           /* LW_SHAPE_* (dimensions are in the scene) */
  int32_t motion;          /* LW_MOTION_* */
  int32_t visible;         /* 0: missing from this observation (dropped); the fields below are stale */
  double position[2];      /* x, z of the body origin, m */
  double angle;            /* rad */
  double velocity[2];      /* m/s */
  double angular_velocity; /* rad/s */
} lw_object_obs;

typedef struct lw_observation {
  double t;         /* s since the trial started (the time this observation describes) */
  double q[3];      /* joint angles, rad */
  double qd[3];     /* joint speeds, rad/s */
  int32_t n_objects;
  const lw_object_obs* objects; /* (n_objects), valid during the call */
  /* Since version 3: the physics rollout (LW_FLAG_PHYSICS_ROLLOUT), NULL for other controllers;
   * call it as rollout(rollout_ctx, ...) during this step only. */
  lw_rollout_fn rollout;
  void* rollout_ctx;
  /* Since version 4: the limb's number of joints (= segments, 2 … LW_MAX_JOINTS) and every joint's
   * angle and speed; q and qd above repeat the first three (0 where the limb has no such joint). */
  int32_t n_joints;
  double q_all[LW_MAX_JOINTS];  /* rad; entries from n_joints on are 0 */
  double qd_all[LW_MAX_JOINTS]; /* rad/s */
} lw_observation;

typedef struct lw_command {
  double q[3];      /* joint position targets, rad */
  double qd[3];     /* joint velocity targets, rad/s */
  double tau[3];    /* reserved: feed-forward torques, N·m. The joint motors are position/velocity */
  int32_t use_tau;  /* servos and this host applies no torques: a command with use_tau != 0 ends the
                       trial as controller-error rather than being followed without them */
  /* Planning report, so the trial records every plan (zero when nothing was planned). */
  int32_t planned;         /* 1 if a plan was computed during this call */
  double plan_ms;          /* its wall time, ms */
  int32_t plan_ok;         /* 1 if that plan found a way to a target */
  double plan_contact_time;/* planned contact time of the plan being followed, s (NaN if none) */
  /* The hand-tip path being followed, for pictures: (n_path × 2) x, z in m; owned by the plugin,
   * valid until the next call. n_path = 0 if none. */
  int32_t n_path;
  const double* path;
  /* Since version 2: what the plan computed during this call says beyond plan_ok — why it found
   * no way to a target, or what is doubtful about the one it found (one sentence, NUL-terminated,
   * owned by the plugin, valid until the next call); NULL or "" when there is nothing to say. */
  const char* plan_note;
  /* Since version 4: targets for every joint. When n_joints > 0 (it must then equal the
   * observation's), q_all and qd_all are the command and q, qd are ignored; when 0, q and qd
   * command a 3-joint limb as before (the host refuses that for a limb of other than 3 joints). */
  int32_t n_joints;
  double q_all[LW_MAX_JOINTS];  /* rad */
  double qd_all[LW_MAX_JOINTS]; /* rad/s */
} lw_command;

typedef struct lw_controller_api {
  uint32_t abi_version;    /* LW_CONTROLLER_ABI_VERSION the plugin was built with */
  const char* name;        /* e.g. "gcm-h3" */
  const char* description; /* one line */
  int32_t dof;             /* 3: every joint of the limb moves; 2: a rigid wrist, the host locks the
                              wrist at planner.alpha_star (limbs with a hand only) */
  /* Returns a new instance, or NULL with a message in err (err_len bytes, NUL-terminated). */
  void* (*create)(const char* scene_json, const char* config_json, char* err, size_t err_len);
  /* Fills cmd from obs; LW_OK or a negative status. */
  int32_t (*step)(void* self, const lw_observation* obs, lw_command* cmd);
  /* The reason of the last failure of this instance ("" if none); valid until the next call. */
  const char* (*last_error)(void* self);
  void (*destroy)(void* self);
  uint32_t flags;          /* LW_FLAG_* (since version 2) */
} lw_controller_api;

typedef const lw_controller_api* (*lw_controller_entry_fn)(void);

#ifdef __cplusplus
}
#endif

#endif /* LIMBWAVE_CONTROLLER_ABI_H */
