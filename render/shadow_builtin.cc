#include "render/shadow_builtin.h"

#include <iomanip>
#include <numbers>
#include <sstream>

#include "core/error.h"
#include "render/joint_values.h"

namespace transteleop {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

// Writes URDF elements; numbers with 17 significant digits so the text round-trips exactly.
class UrdfText {
 public:
  UrdfText() { xml_ << std::setprecision(17); }

  void begin_link(const std::string& name) { xml_ << "  <link name=\"" << name << "\">\n"; }
  void end_link() { xml_ << "  </link>\n"; }
  void empty_link(const std::string& name) { xml_ << "  <link name=\"" << name << "\"/>\n"; }

  // <visual> with a box (size in m) at xyz/rpy in the link frame.
  void box(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy, const Eigen::Vector3d& size) {
    visual(xyz, rpy, str_of("<box size=\"", size.x(), " ", size.y(), " ", size.z(), "\"/>"));
  }
  void cylinder(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy, double radius,
                double length) {
    visual(xyz, rpy, str_of("<cylinder radius=\"", radius, "\" length=\"", length, "\"/>"));
  }
  void sphere(const Eigen::Vector3d& xyz, double radius) {
    visual(xyz, Eigen::Vector3d::Zero(), str_of("<sphere radius=\"", radius, "\"/>"));
  }
  // A capsule along the link's z axis from z0 to z1 (m): URDF has no capsule, so a cylinder
  // between the two centres and a sphere on each end.
  void capsule_z(double z0, double z1, double radius) {
    cylinder(Eigen::Vector3d(0, 0, 0.5 * (z0 + z1)), Eigen::Vector3d::Zero(), radius, z1 - z0);
    sphere(Eigen::Vector3d(0, 0, z0), radius);
    sphere(Eigen::Vector3d(0, 0, z1), radius);
  }

  // A moving joint (type revolute) or, with axis = 0, a fixed one.
  void joint(const std::string& name, const std::string& parent, const std::string& child,
             const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy, const Eigen::Vector3d& axis,
             double lower, double upper) {
    const bool fixed = axis.isZero();
    xml_ << "  <joint name=\"" << name << "\" type=\"" << (fixed ? "fixed" : "revolute")
         << "\">\n    <parent link=\"" << parent << "\"/>\n    <child link=\"" << child
         << "\"/>\n    <origin xyz=\"" << vec(xyz) << "\" rpy=\"" << vec(rpy) << "\"/>\n";
    if (!fixed) {
      xml_ << "    <axis xyz=\"" << vec(axis) << "\"/>\n    <limit lower=\"" << lower
           << "\" upper=\"" << upper << "\" effort=\"2.0\" velocity=\"2.0\"/>\n";
    }
    xml_ << "  </joint>\n";
  }
  void fixed_joint(const std::string& name, const std::string& parent, const std::string& child,
                   const Eigen::Vector3d& xyz) {
    joint(name, parent, child, xyz, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0, 0);
  }

  void raw(const std::string& text) { xml_ << text; }
  std::string text() const { return xml_.str(); }

 private:
  template <typename... Parts>
  std::string str_of(const Parts&... parts) {
    std::ostringstream os;
    os << std::setprecision(17);
    (os << ... << parts);
    return os.str();
  }
  std::string vec(const Eigen::Vector3d& v) { return str_of(v.x(), " ", v.y(), " ", v.z()); }
  void visual(const Eigen::Vector3d& xyz, const Eigen::Vector3d& rpy, const std::string& geometry) {
    xml_ << "    <visual>\n      <origin xyz=\"" << vec(xyz) << "\" rpy=\"" << vec(rpy)
         << "\"/>\n      <geometry>" << geometry << "</geometry>\n    </visual>\n";
  }

  std::ostringstream xml_;
};

using V = Eigen::Vector3d;

// Phalanx lengths (m), between consecutive joint axes, and the fingertip beyond the distal joint.
constexpr double kProximalLength = 0.045;
constexpr double kMiddleLength = 0.025;
constexpr double kDistalLength = 0.026;
constexpr double kThumbProximalLength = 0.038;
constexpr double kThumbMiddleLength = 0.032;
constexpr double kThumbDistalLength = 0.0275;

// The three phalanges of a finger (FF, MF, RF, LF) below its knuckle link.
void add_finger_phalanges(UrdfText* u, const std::string& f /* "ff" */,
                          const std::string& F /* "FF" */) {
  const std::string p = "rh_" + f;
  u->begin_link(p + "knuckle");
  u->sphere(V(0, 0, 0), 0.0085);
  u->end_link();
  u->begin_link(p + "proximal");
  u->capsule_z(0.0, kProximalLength, 0.0100);
  u->end_link();
  u->joint("rh_" + F + "J3", p + "knuckle", p + "proximal", V(0, 0, 0), V(0, 0, 0), V(1, 0, 0),
           -15 * kDeg, 90 * kDeg);
  u->begin_link(p + "middle");
  u->capsule_z(0.0, kMiddleLength, 0.0090);
  u->end_link();
  u->joint("rh_" + F + "J2", p + "proximal", p + "middle", V(0, 0, kProximalLength), V(0, 0, 0),
           V(1, 0, 0), 0.0, 90 * kDeg);
  // The real distal (with its pad) reaches 6 mm beyond the fingertip frame, to z = 0.032.
  u->begin_link(p + "distal");
  u->capsule_z(0.0, 0.032 - 0.0085, 0.0085);
  u->end_link();
  u->joint("rh_" + F + "J1", p + "middle", p + "distal", V(0, 0, kMiddleLength), V(0, 0, 0),
           V(1, 0, 0), 0.0, 90 * kDeg);
  u->empty_link(p + "tip");
  u->fixed_joint("rh_" + F + "tip", p + "distal", p + "tip", V(0, 0, kDistalLength));
}

}  // namespace

std::string shadow_e_right_urdf() {
  UrdfText u;
  u.raw(
      "<?xml version=\"1.0\"?>\n"
      "<!-- transteleop built-in right Shadow hand E: E3M5 kinematics and limits, project-made "
      "geometry. -->\n<robot name=\"shadow_e_right_builtin\">\n");

  // Forearm: a cylinder along z up to the wrist (the real housing is ~0.135 m across).
  u.begin_link("rh_forearm");
  u.cylinder(V(0, 0, 0.100), V(0, 0, 0), 0.0625, 0.200);
  u.end_link();

  // Wrist link: the block between the two wrist axes.
  u.begin_link("rh_wrist");
  u.box(V(0.0025, 0, 0.012), V(0, 0, 0), V(0.064, 0.030, 0.046));
  u.end_link();
  u.joint("rh_WRJ2", "rh_forearm", "rh_wrist", V(0, -0.010, 0.21301), V(0, 0, 0), V(0, 1, 0),
          -30 * kDeg, 10 * kDeg);

  // Palm: the knuckles sit at z 0.095..0.099; the little finger's metacarpal is a link of its own.
  u.begin_link("rh_palm");
  u.box(V(0, -0.002, 0.048), V(0, 0, 0), V(0.084, 0.026, 0.100));
  u.end_link();
  u.joint("rh_WRJ1", "rh_wrist", "rh_palm", V(0, 0, 0.034), V(0, 0, 0), V(1, 0, 0), -40 * kDeg,
          28 * kDeg);

  // First, middle and ring fingers: J4 abduction at the knuckle (FF and MF about -y, RF +y).
  const struct {
    const char* f;
    const char* F;
    V knuckle_xyz;
    V j4_axis;
  } fingers[] = {{"ff", "FF", V(0.033, 0, 0.095), V(0, -1, 0)},
                 {"mf", "MF", V(0.011, 0, 0.099), V(0, -1, 0)},
                 {"rf", "RF", V(-0.011, 0, 0.095), V(0, 1, 0)}};
  // Joints are written root to tip (J4 before J3 ...) because URDF order is coordinate order.
  for (const auto& finger : fingers) {
    const std::string p = std::string("rh_") + finger.f;
    u.joint(std::string("rh_") + finger.F + "J4", "rh_palm", p + "knuckle", finger.knuckle_xyz,
            V(0, 0, 0), finger.j4_axis, -20 * kDeg, 20 * kDeg);
    add_finger_phalanges(&u, finger.f, finger.F);
  }

  // Little finger: LFJ5 tilts the metacarpal (a frame pitched by -0.9599 rad about y) about its
  // x axis; LFJ4 pitches back by +0.9599 so the knuckle frame is parallel to the palm at q = 0.
  constexpr double kMetacarpalPitch = 0.9599;
  const V lf_knuckle_in_metacarpal(0.05397275, 0.0, 0.03779463);
  u.begin_link("rh_lfmetacarpal");
  // A block from the LFJ5 axis to the knuckle, kept upright in the palm's orientation.
  u.box(0.5 * lf_knuckle_in_metacarpal, V(0, kMetacarpalPitch, 0), V(0.020, 0.022, 0.062));
  u.end_link();
  u.joint("rh_LFJ5", "rh_palm", "rh_lfmetacarpal", V(-0.033, 0, 0.02071),
          V(0, -kMetacarpalPitch, 0), V(1, 0, 0), 0.0, 45 * kDeg);
  u.joint("rh_LFJ4", "rh_lfmetacarpal", "rh_lfknuckle", lf_knuckle_in_metacarpal,
          V(0, kMetacarpalPitch, 0), V(0, 1, 0), -20 * kDeg, 20 * kDeg);
  add_finger_phalanges(&u, "lf", "LF");

  // Thumb: THJ5 rotates the base about -z of a frame turned (-pi/4, 0, -pi/2) from the palm;
  // THJ4 and THJ3 bend about y, THJ2 and THJ1 about x.
  u.begin_link("rh_thbase");
  u.sphere(V(0, 0, 0), 0.011);
  u.end_link();
  u.joint("rh_THJ5", "rh_palm", "rh_thbase", V(0.034, -0.00858, 0.029), V(-kPi / 4, 0, -kPi / 2),
          V(0, 0, -1), -60 * kDeg, 60 * kDeg);
  u.begin_link("rh_thproximal");
  u.capsule_z(0.0, kThumbProximalLength, 0.0120);
  u.end_link();
  u.joint("rh_THJ4", "rh_thbase", "rh_thproximal", V(0, 0, 0), V(0, 0, 0), V(0, 1, 0), 0.0,
          70 * kDeg);
  u.empty_link("rh_thhub");
  u.joint("rh_THJ3", "rh_thproximal", "rh_thhub", V(0, 0, kThumbProximalLength), V(0, 0, 0),
          V(0, 1, 0), -12 * kDeg, 12 * kDeg);
  u.begin_link("rh_thmiddle");
  u.capsule_z(0.0, kThumbMiddleLength, 0.0110);
  u.end_link();
  u.joint("rh_THJ2", "rh_thhub", "rh_thmiddle", V(0, 0, 0), V(0, 0, 0), V(1, 0, 0), -40 * kDeg,
          40 * kDeg);
  u.begin_link("rh_thdistal");
  u.capsule_z(0.0, 0.035 - 0.0095, 0.0095);  // reaches z = 0.035 like the real one
  u.end_link();
  u.joint("rh_THJ1", "rh_thmiddle", "rh_thdistal", V(0, 0, kThumbMiddleLength), V(0, 0, 0),
          V(1, 0, 0), -15 * kDeg, 90 * kDeg);
  u.empty_link("rh_thtip");
  u.fixed_joint("rh_thtip", "rh_thdistal", "rh_thtip", V(0, 0, kThumbDistalLength));

  u.raw("</robot>\n");
  return u.text();
}

std::vector<std::string> shadow_release_joint_names() {
  std::vector<std::string> names;
  for (const char* finger : {"FF", "LF", "MF", "RF", "TH"}) {
    const std::string f(finger);
    const int first = (f == "LF" || f == "TH") ? 5 : 4;
    for (int j = first; j >= 1; --j) names.push_back("rh_" + f + "J" + std::to_string(j));
  }
  return names;
}

ReleaseJointLimits shadow_release_joint_limits() {
  const std::vector<std::string> names = shadow_release_joint_names();
  ReleaseJointLimits limits{Eigen::VectorXd(22), Eigen::VectorXd(22)};
  for (int i = 0; i < 22; ++i) {
    const std::string joint = names[i].substr(3);  // "FFJ4"
    double lower = 0.0, upper = 1.571;             // J3, J2, J1 of FF/MF/RF/LF
    if (joint.ends_with("J4") && !joint.starts_with("TH")) lower = -0.349, upper = 0.349;
    if (joint == "LFJ5") lower = 0.0, upper = 0.785;
    if (joint == "THJ5") lower = -1.047, upper = 1.047;
    if (joint == "THJ4") lower = 0.0, upper = 1.222;
    if (joint == "THJ3") lower = -0.209, upper = 0.209;
    if (joint == "THJ2") lower = -0.524, upper = 0.524;
    if (joint == "THJ1") lower = 0.0, upper = 1.571;
    limits.lower_rad[i] = lower;
    limits.upper_rad[i] = upper;
  }
  return limits;
}

Eigen::VectorXd shadow_q_from_release(const RobotModel& model,
                                      const Eigen::Ref<const Eigen::VectorXd>& joints_rad) {
  if (joints_rad.size() != 22) {
    throw Error(str("Shadow release joint vector has ", joints_rad.size(),
                    " values; expected 22 (FFJ4..FFJ1, LFJ5..LFJ1, MFJ4..MFJ1, RFJ4..RFJ1, "
                    "THJ5..THJ1)"));
  }
  const std::vector<std::string> names = shadow_release_joint_names();
  Eigen::VectorXd q = neutral_configuration(model);
  for (int i = 0; i < 22; ++i) q[model.dof_index(names[i])] = joints_rad[i];
  return q;
}

Eigen::VectorXd shadow_release_from_q(const RobotModel& model,
                                      const Eigen::Ref<const Eigen::VectorXd>& q) {
  TT_CHECK(q.size() == model.num_dofs(), "q has ", q.size(), " values, model has ",
           model.num_dofs());
  const std::vector<std::string> names = shadow_release_joint_names();
  Eigen::VectorXd joints(22);
  for (int i = 0; i < 22; ++i) joints[i] = q[model.dof_index(names[i])];
  return joints;
}

std::vector<std::string> shadow_keypoint_link_names() {
  std::vector<std::string> names = {"rh_wrist"};
  for (const char* f : {"th", "ff", "mf", "rf", "lf"}) {
    for (const char* part : {"tip", "middle", "proximal"}) {
      names.push_back(std::string("rh_") + f + part);
    }
  }
  return names;
}

std::vector<std::string> shadow_fingertip_link_names() {
  return {"rh_thtip", "rh_fftip", "rh_mftip", "rh_rftip", "rh_lftip"};
}

}  // namespace transteleop
