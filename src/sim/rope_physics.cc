#include "tangled/sim/rope_physics.h"

#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <sstream>

namespace tangled::sim {
namespace {

// MuJoCo reports problems through two global hooks. The default error hook waits for
// Enter on stdin, so both are replaced once: a warning is recorded for the thread that
// is stepping (checked after every call), an error is thrown at once.
thread_local std::string g_mujoco_warning;

void OnMujocoWarning(const char* message) {
  if (g_mujoco_warning.empty()) g_mujoco_warning = message ? message : "(no message)";
}

[[noreturn]] void OnMujocoError(const char* message) {
  throw SimulationError(std::string("MuJoCo error: ") + (message ? message : "(no message)"));
}

void InstallMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_warning = OnMujocoWarning;
    mju_user_error = OnMujocoError;
  });
}

std::string Num(double v) {
  std::ostringstream s;
  s.precision(9);
  s << v;
  return s.str();
}

constexpr int kNumGrippers = 2;

}  // namespace

void PhysicsOptions::Validate() const {
  auto fail = [](const std::string& field, double v, const std::string& need) {
    throw Error("PhysicsOptions::" + field + " = " + Num(v) + "; must be " + need);
  };
  if (!(timestep_s > 0 && timestep_s <= 0.01)) fail("timestep_s", timestep_s, "in (0, 0.01]");
  if (solver_iterations < 1) fail("solver_iterations", solver_iterations, ">= 1");
  if (!(bend_stability_margin >= 1)) fail("bend_stability_margin", bend_stability_margin, ">= 1");
  if (!(bend_lead_steps >= 0 && bend_lead_steps <= 2)) fail("bend_lead_steps", bend_lead_steps, "in [0, 2]");
  if (!(linear_drag_per_s >= 0)) fail("linear_drag_per_s", linear_drag_per_s, ">= 0");
  if (!(angular_drag_per_s >= 0)) fail("angular_drag_per_s", angular_drag_per_s, ">= 0");
  if (!(explosion_speed_mps > 0)) fail("explosion_speed_mps", explosion_speed_mps, "> 0");
}

struct RopePhysics::Impl {
  mjModel* model = nullptr;
  mjData* data = nullptr;
  std::vector<int> link_body;       // body id of each link
  std::vector<double> link_mass;    // kg
  std::vector<Vec3> link_inertia;   // diagonal inertia in the link frame (kg m^2)
  double bend_k = 0;                // N m / rad between consecutive links
  double bend_c = 0;                // N m s / rad
  std::vector<Vec3> rest_rotation;  // rest relative rotation of links i, i+1 (rad)
  int gripper_body[kNumGrippers] = {-1, -1};
  int gripper_mocap[kNumGrippers] = {-1, -1};
  int gripper_eq[kNumGrippers] = {-1, -1};
  double grasp_s[kNumGrippers] = {0, 0};
  bool failed = false;
  std::string failure;
  // Which rope this is, for its saved states (an address can be reused by the next rope).
  std::uint64_t serial = NextSerial();

  static std::uint64_t NextSerial() {
    static std::atomic<std::uint64_t> next{1};
    return next++;
  }

  ~Impl() {
    if (data) mj_deleteData(data);
    if (model) mj_deleteModel(model);
  }
};

RopePhysics::RopePhysics(const RopeParameters& rope, const Polyline3& joints_W,
                         const PhysicsOptions& options)
    : rope_(rope), options_(options), impl_(std::make_unique<Impl>()) {
  options_.Validate();
  InstallMujocoHandlers();
  if (joints_W.size() < 4) throw Error("rope centreline has " + std::to_string(joints_W.size()) +
                                       " joint points; at least 4 are needed");
  for (const Vec3& p : joints_W) {
    if (!p.allFinite()) throw Error("rope centreline has a non-finite point");
  }
  num_links_ = static_cast<int>(joints_W.size()) - 1;
  double total = 0;
  double shortest = 1e300, longest = 0;
  for (int i = 0; i < num_links_; ++i) {
    const double l = (joints_W[i + 1] - joints_W[i]).norm();
    total += l;
    shortest = std::min(shortest, l);
    longest = std::max(longest, l);
  }
  link_length_m_ = total / num_links_;
  if (!(shortest > 0) || longest > 1.05 * shortest) {
    throw Error("rope centreline links are unequal (" + Num(shortest) + " to " + Num(longest) +
                " m); resample it to equal links first");
  }

  const double r = 0.5 * rope_.diameter_m;
  const double l = link_length_m_;
  const double dt = options_.timestep_s;
  const double mass = rope_.linear_density_kg_per_m * l;
  // Solid-cylinder inertia, with the transverse (bending) axes raised for stability of
  // the explicit bend spring (see PhysicsOptions::bend_stability_margin).
  const double k = rope_.bending_stiffness_Nm2 / l;
  const double axial = 0.5 * mass * r * r;
  const double transverse_true = mass * (3 * r * r + l * l) / 12.0;
  const double transverse = std::max(transverse_true, options_.bend_stability_margin * k * dt * dt);
  // The axial axis also takes the damping torques; keep it from being tiny.
  const double axial_used = std::max(axial, transverse);
  impl_->bend_k = k;
  // Two links bending against each other: reduced inertia transverse / 2.
  impl_->bend_c = 2.0 * rope_.bending_damping_ratio * std::sqrt(k * 0.5 * transverse);

  std::ostringstream x;
  const double tc = 2 * dt;  // constraint time constant: the stiffest MuJoCo allows safely
  x << "<mujoco model=\"rope\">\n"
    << "<compiler angle=\"radian\" inertiafromgeom=\"false\"/>\n"
    << "<option timestep=\"" << Num(dt) << "\" solver=\"Newton\" cone=\"pyramidal\" iterations=\""
    << options_.solver_iterations << "\" tolerance=\"1e-6\" gravity=\"0 0 -9.81\"/>\n"
    << "<size njmax=\"" << 16 * num_links_ + 100 << "\" nconmax=\"" << 4 * num_links_ + 20
    << "\"/>\n"
    << "<default><geom condim=\"3\" solref=\"" << Num(tc) << " 1\" solimp=\"0.95 0.99 0.0005\""
    << " friction=\"" << Num(rope_.friction) << " 0.005 0.0001\"/>"
    << "<equality solref=\"" << Num(tc) << " 1\"/></default>\n"
    << "<worldbody>\n"
    // The table's own friction is low so that MuJoCo's max() rule picks the rope's.
    << "<geom name=\"table\" type=\"plane\" size=\"3 3 0.1\" friction=\"0.1 0.005 0.0001\"/>\n";
  for (int i = 0; i < num_links_; ++i) {
    const Vec3 c = 0.5 * (joints_W[i] + joints_W[i + 1]);
    const Vec3 axis = (joints_W[i + 1] - joints_W[i]).normalized();
    const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitX(), axis);
    x << "<body name=\"L" << i << "\" pos=\"" << Num(c.x()) << " " << Num(c.y()) << " "
      << Num(c.z()) << "\" quat=\"" << Num(q.w()) << " " << Num(q.x()) << " " << Num(q.y())
      << " " << Num(q.z()) << "\"><freejoint/>"
      << "<inertial pos=\"0 0 0\" mass=\"" << Num(mass) << "\" diaginertia=\""
      << Num(axial_used) << " " << Num(transverse) << " " << Num(transverse) << "\"/>"
      << "<geom type=\"capsule\" size=\"" << Num(r) << " " << Num(0.5 * l) << "\" fromto=\""
      << Num(-0.5 * l) << " 0 0 " << Num(0.5 * l) << " 0 0\"/></body>\n";
  }
  for (int g = 0; g < kNumGrippers; ++g) {
    x << "<body name=\"G" << g << "\" mocap=\"true\" pos=\"" << (g == 0 ? -1 : 1)
      << " 0 1\"><site size=\"0.005\"/></body>\n";
  }
  x << "</worldbody>\n<contact>\n";
  for (int i = 0; i + 1 < num_links_; ++i) {
    x << "<exclude body1=\"L" << i << "\" body2=\"L" << i + 1 << "\"/>";
    if (i + 2 < num_links_) x << "<exclude body1=\"L" << i << "\" body2=\"L" << i + 2 << "\"/>";
    x << "\n";
  }
  x << "</contact>\n<equality>\n";
  for (int i = 0; i + 1 < num_links_; ++i) {
    x << "<connect body1=\"L" << i << "\" body2=\"L" << i + 1 << "\" anchor=\"" << Num(0.5 * l)
      << " 0 0\"/>\n";
  }
  for (int g = 0; g < kNumGrippers; ++g) {
    // Softer than the rope's own joints so a grasp does not jerk the rope.
    x << "<weld name=\"grip" << g << "\" body1=\"G" << g << "\" body2=\"L0\" active=\"false\""
      << " solref=\"" << Num(2 * tc) << " 1\"/>\n";
  }
  x << "</equality>\n</mujoco>\n";
  const std::string xml = x.str();

  // mj_loadXML reads a file; give it one in a virtual file system instead of the disk.
  auto vfs = std::make_unique<mjVFS>();
  mj_defaultVFS(vfs.get());
  const char* name = "rope.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), name, static_cast<int>(xml.size())) != 0) {
    throw SimulationError("cannot create the in-memory MuJoCo model file");
  }
  const int file = mj_findFileVFS(vfs.get(), name);
  std::memcpy(vfs->filedata[file], xml.data(), xml.size());
  char error[1000] = "";
  g_mujoco_warning.clear();
  impl_->model = mj_loadXML(name, vfs.get(), error, sizeof(error));
  mj_deleteVFS(vfs.get());
  if (!impl_->model) throw SimulationError(std::string("MuJoCo refused the rope model: ") + error);
  impl_->data = mj_makeData(impl_->model);
  if (!impl_->data) throw SimulationError("MuJoCo could not allocate the rope's data");
  mjModel* m = impl_->model;
  for (int i = 0; i < num_links_; ++i) {
    const int id = mj_name2id(m, mjOBJ_BODY, std::string("L").append(std::to_string(i)).c_str());
    TANGLED_CHECK(id >= 0, "rope link body missing");
    impl_->link_body.push_back(id);
    impl_->link_mass.push_back(m->body_mass[id]);
    impl_->link_inertia.emplace_back(m->body_inertia[3 * id], m->body_inertia[3 * id + 1],
                                     m->body_inertia[3 * id + 2]);
  }
  for (int g = 0; g < kNumGrippers; ++g) {
    impl_->gripper_body[g] = mj_name2id(m, mjOBJ_BODY, std::string("G").append(std::to_string(g)).c_str());
    impl_->gripper_mocap[g] = m->body_mocapid[impl_->gripper_body[g]];
    impl_->gripper_eq[g] = mj_name2id(m, mjOBJ_EQUALITY, ("grip" + std::to_string(g)).c_str());
    TANGLED_CHECK(impl_->gripper_mocap[g] >= 0 && impl_->gripper_eq[g] >= 0, "gripper missing");
  }
  mj_forward(m, impl_->data);
  CheckState("building the model");
  // The rope's rest shape is its laid shape, lifts over crossings included: a rest shape
  // flattened onto the table made every lift a bent spring pushing down onto the strand
  // below, which kicked stiff ropes (manila, hose) into sliding, and their strands ended
  // side by side or on top of each other. Gravity and the plastic memory drape them.
  std::vector<Eigen::Matrix3d> rot(num_links_);
  for (int i = 0; i < num_links_; ++i) {
    Vec3 axis = joints_W[i + 1] - joints_W[i];
    if (axis.norm() < 1e-9) axis = Vec3::UnitX();
    rot[i] = Eigen::Quaterniond::FromTwoVectors(Vec3::UnitX(), axis.normalized()).toRotationMatrix();
  }
  impl_->rest_rotation.resize(std::max(num_links_ - 1, 0));
  for (int i = 0; i + 1 < num_links_; ++i) {
    impl_->rest_rotation[i] = rope_.plastic_relaxation_s > 0 ? RelativeRotation(i, rot) : Vec3::Zero();
  }
}

RopePhysics::~RopePhysics() = default;

double RopePhysics::time_s() const { return impl_->data->time; }

Vec3 RopePhysics::RelativeRotation(int i, const std::vector<Eigen::Matrix3d>& rot) const {
  Eigen::Quaterniond q(rot[i].transpose() * rot[i + 1]);
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const Vec3 v = q.vec();
  const double sin_half = v.norm();
  if (sin_half < 1e-12) return 2.0 * v;
  return (2.0 * std::atan2(sin_half, q.w()) / sin_half) * v;
}

void RopePhysics::ApplyBendingAndDrag() {
  const mjModel* m = impl_->model;
  mjData* d = impl_->data;
  const int n = num_links_;
  std::vector<Eigen::Matrix3d> rot(n);
  std::vector<Vec3> omega_W(n);
  mju_zero(d->xfrc_applied, 6 * m->nbody);
  for (int i = 0; i < n; ++i) {
    const int body = impl_->link_body[i];
    const int jnt = m->body_jntadr[body];
    const mjtNum* q = d->qpos + m->jnt_qposadr[jnt];
    const mjtNum* v = d->qvel + m->jnt_dofadr[jnt];
    Eigen::Quaterniond quat(q[3], q[4], q[5], q[6]);
    quat.normalize();
    rot[i] = quat.toRotationMatrix();
    // Free joint: linear velocity in the world frame, angular in the body frame.
    const Vec3 omega_B(v[3], v[4], v[5]);
    omega_W[i] = rot[i] * omega_B;
    mjtNum* f = d->xfrc_applied + 6 * body;
    const Vec3 vel_W(v[0], v[1], v[2]);
    const Vec3 drag = -options_.linear_drag_per_s * impl_->link_mass[i] * vel_W;
    const Vec3 tdrag_B = -options_.angular_drag_per_s *
                         impl_->link_inertia[i].cwiseProduct(omega_B);
    const Vec3 tdrag_W = rot[i] * tdrag_B;
    for (int k = 0; k < 3; ++k) {
      f[k] += drag[k];
      f[3 + k] += tdrag_W[k];
    }
  }
  // Bend (and twist) springs on the relative rotation of consecutive links, measured in
  // link i's frame as a rotation vector, against a rest value that itself relaxes toward
  // the current one (plastic memory: a rope keeps the shape it was laid in).
  const double relax = std::min(1.0, options_.timestep_s / std::max(rope_.plastic_relaxation_s, 1e-9));
  const bool plastic = rope_.plastic_relaxation_s > 0;
  for (int i = 0; i + 1 < n; ++i) {
    const Vec3 r = RelativeRotation(i, rot);
    Vec3& rest = impl_->rest_rotation[i];
    const Vec3 w_rel_W = omega_W[i + 1] - omega_W[i];
    // The spring acts on the rotation predicted bend_lead_steps ahead (see PhysicsOptions).
    const double lead = options_.bend_lead_steps * options_.timestep_s;
    const Vec3 torque_W = rot[i] * (-impl_->bend_k * (r + lead * (rot[i].transpose() * w_rel_W) - rest)) -
                          impl_->bend_c * w_rel_W;
    if (plastic) rest += relax * (r - rest);
    mjtNum* f0 = d->xfrc_applied + 6 * impl_->link_body[i];
    mjtNum* f1 = d->xfrc_applied + 6 * impl_->link_body[i + 1];
    for (int k = 0; k < 3; ++k) {
      f1[3 + k] += torque_W[k];
      f0[3 + k] -= torque_W[k];
    }
  }
}

void RopePhysics::CheckState(const char* where) {
  const mjModel* m = impl_->model;
  const mjData* d = impl_->data;
  std::string problem;
  if (!g_mujoco_warning.empty()) {
    problem = "MuJoCo warning: " + g_mujoco_warning;
    g_mujoco_warning.clear();
  }
  for (int w = 0; problem.empty() && w < mjNWARNING; ++w) {
    if (d->warning[w].number > 0) problem = std::string("MuJoCo warning: ") +
                                            mju_warningText(w, d->warning[w].lastinfo);
  }
  for (int i = 0; problem.empty() && i < m->nq; ++i) {
    if (!std::isfinite(d->qpos[i])) problem = "the rope state became NaN";
  }
  for (int i = 0; problem.empty() && i < m->nv; ++i) {
    if (!std::isfinite(d->qvel[i])) problem = "the rope velocity became NaN";
  }
  if (problem.empty()) {
    const double speed = MaxLinkSpeed();
    if (speed > options_.explosion_speed_mps) {
      problem = "the rope exploded (a link moved at " + Num(speed) + " m/s)";
    }
  }
  if (!problem.empty()) {
    impl_->failed = true;
    impl_->failure = problem + " while " + where + " at t = " + Num(d->time) + " s";
    throw SimulationError(impl_->failure);
  }
}

void RopePhysics::Step(int steps) {
  if (impl_->failed) throw SimulationError("simulation already failed: " + impl_->failure);
  for (int s = 0; s < steps; ++s) {
    ApplyBendingAndDrag();
    mj_step(impl_->model, impl_->data);
    CheckState("stepping");
  }
}

SettleSummary RopePhysics::Settle(const SettleOptions& options) {
  SettleSummary summary;
  const double start = time_s();
  const int chunk = std::max(1, static_cast<int>(std::lround(0.02 / options_.timestep_s)));
  while (true) {
    Step(chunk);
    summary.time_s = time_s() - start;
    summary.max_speed_mps = MaxLinkSpeed();
    if (summary.time_s >= options.min_time_s && summary.max_speed_mps < options.rest_speed_mps) {
      summary.settled = true;
      break;
    }
    if (summary.time_s >= options.max_time_s) break;
  }
  return summary;
}

Polyline3 RopePhysics::JointPoints() const {
  const mjData* d = impl_->data;
  const double h = 0.5 * link_length_m_;
  Polyline3 points(num_links_ + 1);
  auto end_of = [&](int i, double sign) {
    const int body = impl_->link_body[i];
    const Vec3 c(d->xpos[3 * body], d->xpos[3 * body + 1], d->xpos[3 * body + 2]);
    const Vec3 axis(d->xmat[9 * body], d->xmat[9 * body + 3], d->xmat[9 * body + 6]);
    return Vec3(c + sign * h * axis);
  };
  points[0] = end_of(0, -1);
  for (int i = 1; i < num_links_; ++i) points[i] = 0.5 * (end_of(i - 1, +1) + end_of(i, -1));
  points[num_links_] = end_of(num_links_ - 1, +1);
  return points;
}

std::vector<Capsule> RopePhysics::Capsules() const {
  const Polyline3 joints = JointPoints();
  std::vector<Capsule> capsules(num_links_);
  for (int i = 0; i < num_links_; ++i) {
    capsules[i].p0_W = joints[i];
    capsules[i].p1_W = joints[i + 1];
    capsules[i].radius_m = 0.5 * rope_.diameter_m;
    capsules[i].s0_m = i * link_length_m_;
    capsules[i].length_m = link_length_m_;
  }
  return capsules;
}

Vec3 RopePhysics::PointAt(double s_m) const {
  const Polyline3 joints = JointPoints();
  const double u = std::clamp(s_m / link_length_m_, 0.0, static_cast<double>(num_links_));
  const int i = std::min(static_cast<int>(u), num_links_ - 1);
  const double t = u - i;
  return (1 - t) * joints[i] + t * joints[i + 1];
}

double RopePhysics::MaxLinkSpeed() const {
  const mjModel* m = impl_->model;
  const mjData* d = impl_->data;
  double fastest = 0;
  for (int body : impl_->link_body) {
    const mjtNum* v = d->qvel + m->jnt_dofadr[m->body_jntadr[body]];
    fastest = std::max(fastest, std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
  }
  return fastest;
}

void RopePhysics::Attach(int gripper, double s_m) {
  TANGLED_CHECK(gripper >= 0 && gripper < kNumGrippers, "gripper index out of range");
  mjModel* m = impl_->model;
  mjData* d = impl_->data;
  const double u = std::clamp(s_m / link_length_m_, 0.0, num_links_ - 1e-9);
  const int link = static_cast<int>(u);
  const int body = impl_->link_body[link];
  const double x_local = (u - link - 0.5) * link_length_m_;
  mj_kinematics(m, d);
  const Vec3 c(d->xpos[3 * body], d->xpos[3 * body + 1], d->xpos[3 * body + 2]);
  const Vec3 axis(d->xmat[9 * body], d->xmat[9 * body + 3], d->xmat[9 * body + 6]);
  const Vec3 p = c + x_local * axis;
  const int mocap = impl_->gripper_mocap[gripper];
  for (int k = 0; k < 3; ++k) d->mocap_pos[3 * mocap + k] = p[k];
  d->mocap_quat[4 * mocap] = 1;
  d->mocap_quat[4 * mocap + 1] = d->mocap_quat[4 * mocap + 2] = d->mocap_quat[4 * mocap + 3] = 0;
  // Weld data (MuJoCo 2.2.2): anchor in body2's frame [0..2], body1-frame point that must
  // meet it [3..5], body2's orientation relative to body1 [6..9], torque scale [10].
  const int eq = impl_->gripper_eq[gripper];
  m->eq_obj2id[eq] = body;
  mjtNum* data = m->eq_data + mjNEQDATA * eq;
  data[0] = x_local;
  data[1] = data[2] = 0;
  data[3] = data[4] = data[5] = 0;
  for (int k = 0; k < 4; ++k) data[6 + k] = d->xquat[4 * body + k];
  data[10] = 1;
  m->eq_active[eq] = 1;
  impl_->grasp_s[gripper] = (link + (u - link)) * link_length_m_;
}

struct RopePhysics::State {
  std::uint64_t owner = 0;  // Impl::serial of the rope saved
  mjData* data = nullptr;
  // What Attach writes into the model: the grippers' welds.
  std::vector<mjtByte> eq_active;
  std::vector<int> eq_obj2id;
  std::vector<mjtNum> eq_data;
  double grasp_s[kNumGrippers] = {0, 0};
  std::vector<Vec3> rest_rotation;  // the bend springs' plastic memory
  bool failed = false;
  std::string failure;
  ~State() {
    if (data) mj_deleteData(data);
  }
};

std::shared_ptr<const RopePhysics::State> RopePhysics::SaveState() const {
  const mjModel* m = impl_->model;
  auto state = std::make_shared<State>();
  state->owner = impl_->serial;
  state->data = mj_copyData(nullptr, m, impl_->data);
  if (!state->data) throw SimulationError("MuJoCo could not copy the rope's state");
  state->eq_active.assign(m->eq_active, m->eq_active + m->neq);
  state->eq_obj2id.assign(m->eq_obj2id, m->eq_obj2id + m->neq);
  state->eq_data.assign(m->eq_data, m->eq_data + mjNEQDATA * m->neq);
  for (int g = 0; g < kNumGrippers; ++g) state->grasp_s[g] = impl_->grasp_s[g];
  state->rest_rotation = impl_->rest_rotation;
  state->failed = impl_->failed;
  state->failure = impl_->failure;
  return state;
}

void RopePhysics::RestoreState(const State& state) {
  if (state.owner != impl_->serial) throw Error("RopePhysics::RestoreState: the state was saved from another rope");
  mjModel* m = impl_->model;
  g_mujoco_warning.clear();  // a warning of the failure undone is not this state's
  mj_copyData(impl_->data, m, state.data);
  std::copy(state.eq_active.begin(), state.eq_active.end(), m->eq_active);
  std::copy(state.eq_obj2id.begin(), state.eq_obj2id.end(), m->eq_obj2id);
  std::copy(state.eq_data.begin(), state.eq_data.end(), m->eq_data);
  for (int g = 0; g < kNumGrippers; ++g) impl_->grasp_s[g] = state.grasp_s[g];
  impl_->rest_rotation = state.rest_rotation;
  impl_->failed = state.failed;
  impl_->failure = state.failure;
}

void RopePhysics::Detach(int gripper) {
  TANGLED_CHECK(gripper >= 0 && gripper < kNumGrippers, "gripper index out of range");
  impl_->model->eq_active[impl_->gripper_eq[gripper]] = 0;
}

bool RopePhysics::attached(int gripper) const {
  TANGLED_CHECK(gripper >= 0 && gripper < kNumGrippers, "gripper index out of range");
  return impl_->model->eq_active[impl_->gripper_eq[gripper]] != 0;
}

void RopePhysics::SetGripperPosition(int gripper, const Vec3& p_W) {
  TANGLED_CHECK(gripper >= 0 && gripper < kNumGrippers, "gripper index out of range");
  const int mocap = impl_->gripper_mocap[gripper];
  for (int k = 0; k < 3; ++k) impl_->data->mocap_pos[3 * mocap + k] = p_W[k];
}

Vec3 RopePhysics::GripperPosition(int gripper) const {
  TANGLED_CHECK(gripper >= 0 && gripper < kNumGrippers, "gripper index out of range");
  const mjtNum* p = impl_->data->mocap_pos + 3 * impl_->gripper_mocap[gripper];
  return Vec3(p[0], p[1], p[2]);
}

double RopePhysics::GraspError(int gripper) const {
  if (!attached(gripper)) return 0;
  return (PointAt(impl_->grasp_s[gripper]) - GripperPosition(gripper)).norm();
}

double RopePhysics::GraspedArcLength(int gripper) const {
  TANGLED_CHECK(gripper >= 0 && gripper < kNumGrippers, "gripper index out of range");
  return impl_->grasp_s[gripper];
}

}  // namespace tangled::sim
